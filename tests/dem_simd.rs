//! The kernels' instruction-set level chosen at run time (`dem::simd`): every level this
//! CPU supports gives the portable path's bits for a whole simulation (scalar parallel
//! bonds, 3×3 matrix bonds, the element pass), with the end-load prefetch on or off; a
//! level the CPU lacks or an unknown value of `MATPIPE_SIMD` is refused with a warning
//! and the detected level used.
//!
//! The level is fixed once per process, so each setting runs in a child process: this
//! test binary again, running only the ignored `child_runs_the_kernels` with the
//! setting in its environment; the child writes its level and a digest of the final
//! state to the file named by `MATPIPE_SIMD_TEST_OUT`.

use std::process::Command;

use matpipe::dem::simd::{level, Level};
use matpipe::dem::{Bonds, Elements, SimParams, Simulation};
use nalgebra::{Matrix3, Vector3};
use rand::{Rng, SeedableRng};

const R: f64 = 1e-3;
const N: usize = 10;

/// A 10×10×10 simple-cubic block with axis and face-diagonal bonds, displaced and set
/// moving at random, so that every bond carries force, shear, twist and bending.
fn block(matrix: bool) -> Simulation {
    let mut x = Vec::new();
    for i in 0..N {
        for j in 0..N {
            for k in 0..N {
                x.push(Vector3::new(i as f64, j as f64, k as f64) * 2.0 * R);
            }
        }
    }
    let idx = |i: usize, j: usize, k: usize| (i * N * N + j * N + k) as u32;
    let mut pairs = Vec::new();
    for i in 0..N {
        for j in 0..N {
            for k in 0..N {
                let steps: [(usize, usize, usize); 6] = [(1, 0, 0), (0, 1, 0), (0, 0, 1), (1, 1, 0), (1, 0, 1), (0, 1, 1)];
                for (a, b, c) in steps {
                    if i + a < N && j + b < N && k + c < N {
                        pairs.push((idx(i, j, k), idx(i + a, j + b, k + c)));
                    }
                }
            }
        }
    }
    let mut e = Elements::new(x, vec![R; N * N * N], 8000.0, 1.0);
    let mut b = Bonds::from_pairs(&e, &pairs, 1.0, 2e13, 7e12).unwrap();
    if matrix {
        // anisotropic, positive definite: k_s I + (k_n − k_s) n nᵀ + 0.3 k_s diag(n²)
        b.set_matrix_with(|n| {
            let (kn, ks) = (2e13, 7e12);
            let k = Matrix3::identity() * ks + n * n.transpose() * (kn - ks) + Matrix3::from_diagonal(&n.component_mul(n)) * (0.3 * ks);
            (k, (kn, ks))
        })
        .unwrap();
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let mut u = || rng.gen_range(-1.0..1.0);
    for p in 0..e.len() {
        e.x[p] += Vector3::new(u(), u(), u()) * 2e-7;
        e.v[p] = Vector3::new(u(), u(), u()) * 5e-3;
        e.w[p] = Vector3::new(u(), u(), u()) * 2.0;
    }
    let mut sim = Simulation::new(e, b, SimParams { local_damping: 0.3, ..SimParams::default() });
    sim.update_dt().unwrap();
    sim
}

/// blake3 of the bits of every element's x, v, ω and every bond's force and moment.
fn digest(s: &Simulation) -> String {
    let mut h = blake3::Hasher::new();
    let e = &s.elements;
    for p in 0..e.len() {
        for v in [&e.x[p], &e.v[p], &e.w[p]] {
            for c in v.iter() {
                h.update(&c.to_bits().to_le_bytes());
            }
        }
    }
    for k in 0..s.bonds.len() {
        let st = s.bonds.state.get(k);
        for c in st.force.iter().chain(st.moment.iter()) {
            h.update(&c.to_bits().to_le_bytes());
        }
    }
    h.finalize().to_hex().to_string()
}

/// Run in a child process by the tests below (`--ignored`), never on its own.
#[test]
#[ignore = "run by the SIMD tests in a child process with MATPIPE_SIMD set"]
fn child_runs_the_kernels() {
    let out = std::env::var("MATPIPE_SIMD_TEST_OUT").expect("MATPIPE_SIMD_TEST_OUT names the result file");
    // the refusal of a bad MATPIPE_SIMD is a warning: show it on stderr for the parent
    let _ = tracing_subscriber::fmt().with_writer(std::io::stderr).with_ansi(false).try_init();
    let lv = level();
    let mut text = format!("level {lv:?}\n");
    for matrix in [false, true] {
        let mut s = block(matrix);
        let before = digest(&s);
        let x0 = s.elements.x.clone();
        s.run(300).unwrap();
        let moved = s.elements.x.iter().zip(&x0).map(|(a, b)| (a - b).norm()).fold(0.0, f64::max);
        assert!(moved > 1e-6 * R && s.elements.x.iter().all(|x| x.iter().all(|c| c.is_finite())), "matrix {matrix}: moved {moved}");
        assert_ne!(before, digest(&s));
        text.push_str(&format!("{} {}\n", if matrix { "matrix" } else { "scalar" }, digest(&s)));
    }
    std::fs::write(out, text).unwrap();
}

struct Child {
    level: String,
    scalar: String,
    matrix: String,
    stderr: String,
}

fn child(simd: Option<&str>, prefetch: Option<&str>) -> Child {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("result.txt");
    let mut c = Command::new(std::env::current_exe().unwrap());
    c.args(["child_runs_the_kernels", "--exact", "--ignored", "--nocapture", "--test-threads=1"]).env("MATPIPE_SIMD_TEST_OUT", &out);
    match simd {
        Some(v) => c.env("MATPIPE_SIMD", v),
        None => c.env_remove("MATPIPE_SIMD"),
    };
    match prefetch {
        Some(v) => c.env("MATPIPE_PREFETCH", v),
        None => c.env_remove("MATPIPE_PREFETCH"),
    };
    let o = c.output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "child MATPIPE_SIMD={simd:?} failed:\n{}\n{stderr}", String::from_utf8_lossy(&o.stdout));
    let text = std::fs::read_to_string(&out).unwrap();
    let field = |k: &str| text.lines().find_map(|l| l.strip_prefix(k)).map(|s| s.trim().to_owned()).unwrap_or_else(|| panic!("{k} missing: {text}"));
    Child { level: field("level "), scalar: field("scalar "), matrix: field("matrix "), stderr }
}

/// What the CPU has, asked directly (not through `dem::simd`).
fn cpu_has_avx2_fma() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    false
}

#[test]
fn every_supported_level_gives_the_portable_bits() {
    let portable = child(Some("portable"), None);
    assert_eq!(portable.level, "Portable");
    let best = if cpu_has_avx2_fma() { "Avx2" } else { "Portable" };
    assert_eq!(format!("{:?}", Level::detected()), best, "detection");
    // no MATPIPE_SIMD: the best level, the portable bits
    let default = child(None, None);
    assert_eq!(default.level, best);
    assert!(default.scalar == portable.scalar && default.matrix == portable.matrix, "default ({best}) and portable differ");
    if cpu_has_avx2_fma() {
        for pf in ["0", "1"] {
            let a = child(Some("avx2"), Some(pf));
            assert_eq!(a.level, "Avx2");
            assert_eq!(a.scalar, portable.scalar, "AVX2 scalar bonds (prefetch {pf}) differ from portable");
            assert_eq!(a.matrix, portable.matrix, "AVX2 matrix bonds (prefetch {pf}) differ from portable");
        }
        let p1 = child(Some("portable"), Some("1"));
        assert!(p1.scalar == portable.scalar && p1.matrix == portable.matrix, "prefetch changed the portable bits");
    } else {
        // a level this CPU lacks: refused with a warning, the detected level used
        let a = child(Some("avx2"), None);
        assert_eq!(a.level, "Portable");
        assert!(a.stderr.contains("MATPIPE_SIMD=avx2: this CPU does not support Avx2; using Portable"), "{}", a.stderr);
        eprintln!("this CPU has no AVX2+FMA: only the portable kernels ran");
    }
}

#[test]
fn unknown_or_unsupported_levels_are_refused_with_a_warning() {
    let best = if cpu_has_avx2_fma() { "Avx2" } else { "Portable" };
    let reference = child(Some("portable"), None);
    // no AVX-512 path is kept: `avx512` is not a level, nor is a typo
    for bad in ["avx512", "sse4", ""] {
        let c = child(Some(bad), None);
        assert_eq!(c.level, best, "MATPIPE_SIMD={bad:?}");
        assert!(c.stderr.contains(&format!("MATPIPE_SIMD={bad} is not one of portable, avx2; using {best}")), "MATPIPE_SIMD={bad:?}: {}", c.stderr);
        assert!(c.scalar == reference.scalar && c.matrix == reference.matrix, "MATPIPE_SIMD={bad:?} changed the results");
    }
    // accepted values warn about nothing
    let ok = child(Some(" Portable "), None);
    assert_eq!(ok.level, "Portable");
    assert!(!ok.stderr.contains("MATPIPE_SIMD"), "{}", ok.stderr);
}
