//! `matpipe dem generate|bench --json`: the keys the issue names, and bad input.

use std::process::Command;

fn matpipe(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_matpipe")).args(args).output().unwrap();
    (out.status.success(), String::from_utf8_lossy(&out.stdout).into_owned(), String::from_utf8_lossy(&out.stderr).into_owned())
}

#[test]
fn generate_json_reports_the_assembly() {
    let (ok, out, err) = matpipe(&["dem", "generate", "--elements", "300", "--seed", "4", "--json"]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    for k in ["elements", "bonds", "coordination", "void_fraction", "wall_s"] {
        assert!(v[k].is_number(), "key {k} in {out}");
    }
    let (n, b, z) = (v["elements"].as_f64().unwrap(), v["bonds"].as_f64().unwrap(), v["coordination"].as_f64().unwrap());
    assert!((z - 2.0 * b / n).abs() < 1e-9);
    assert!((v["void_fraction"].as_f64().unwrap() - 0.40).abs() < 0.01);
}

#[test]
fn bench_json_reports_its_timing_keys() {
    let (ok, out, err) = matpipe(&["dem", "bench", "--elements", "2000", "--steps", "20", "--threads", "1", "--json"]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    for k in ["elements", "bonds", "threads", "ns_per_bond_step", "steps_per_s", "wall_s"] {
        assert!(v[k].is_number(), "key {k} in {out}");
    }
    assert_eq!(v["threads"].as_u64(), Some(1));
    let (b, w) = (v["bonds"].as_f64().unwrap(), v["wall_s"].as_f64().unwrap());
    assert!((v["ns_per_bond_step"].as_f64().unwrap() - w * 1e9 / (b * 20.0)).abs() < 1e-6 * w * 1e9 / b);
    // Coordination 7.7 by construction.
    assert!((2.0 * b / v["elements"].as_f64().unwrap() - 7.7).abs() < 0.01);
}

/// `MATPIPE_SIMD` picks the kernels' instruction set, and every level gives the same
/// bits: the bench's final stress is identical for the portable code and the best
/// level of this CPU (AVX-512 or AVX2 where it has them), and the JSON says which ran.
#[test]
fn bench_gives_the_same_bits_at_every_simd_level() {
    let run = |level: Option<&str>| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_matpipe"));
        c.args([
            "dem",
            "bench",
            "--elements",
            "3000",
            "--steps",
            "30",
            "--threads",
            "2",
            "--json",
        ]);
        match level {
            Some(l) => c.env("MATPIPE_SIMD", l),
            None => c.env_remove("MATPIPE_SIMD"),
        };
        let out = c.output().unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        (
            v["simd"].as_str().unwrap().to_string(),
            v["stress_zz_Pa"].as_f64().unwrap(),
        )
    };
    let (best, s_best) = run(None);
    let (portable, s_portable) = run(Some("portable"));
    assert_eq!(portable, "portable");
    assert!(
        ["portable", "avx2", "avx512"].contains(&best.as_str()),
        "{best}"
    );
    assert!(s_best != 0.0, "the bench loads the assembly");
    assert_eq!(
        s_best.to_bits(),
        s_portable.to_bits(),
        "{best}: {s_best:e} against portable {s_portable:e}"
    );
    if best == "avx512" {
        let (avx2, s_avx2) = run(Some("avx2"));
        assert_eq!(avx2, "avx2");
        assert_eq!(s_avx2.to_bits(), s_portable.to_bits());
    }
    // An unknown level is refused with a warning and the detected one used.
    let (fallback, _) = run(Some("sse9"));
    assert_eq!(fallback, best);
}

/// `MATPIPE_PREFETCH` switches the element pass's prefetch of the load records on or
/// off; a hint only, so the bench's final stress has the same bits either way.
#[test]
fn bench_gives_the_same_bits_with_and_without_prefetch() {
    let run = |on: &str| {
        let out = Command::new(env!("CARGO_BIN_EXE_matpipe"))
            .args(["dem", "bench", "--elements", "3000", "--steps", "30", "--threads", "2", "--json"])
            .env("MATPIPE_PREFETCH", on)
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        (v["prefetch"].as_bool().unwrap(), v["stress_zz_Pa"].as_f64().unwrap())
    };
    let ((p1, s1), (p0, s0)) = (run("1"), run("0"));
    assert!(p1 && !p0, "the JSON reports the switch");
    assert!(s1 != 0.0, "the bench loads the assembly");
    assert_eq!(s1.to_bits(), s0.to_bits(), "prefetch on {s1:e}, off {s0:e}");
}

#[test]
fn bench_refuses_a_malformed_assembly_naming_file_and_line() {
    let d = tempfile::tempdir().unwrap();
    std::fs::write(d.path().join("spheres.txt"), "# x y z r\n0 0 0 1e-3\n2e-3 0 0 abc\n").unwrap();
    std::fs::write(d.path().join("bonds.txt"), "0 1\n").unwrap();
    std::fs::write(d.path().join("bench_params.json"), "{}").unwrap();
    let (ok, _, err) = matpipe(&["dem", "bench", "--assembly", d.path().to_str().unwrap(), "--steps", "1"]);
    assert!(!ok);
    assert!(err.contains("spheres.txt") && err.contains("line 3") && err.contains("column 4"), "{err}");
}

/// `--physics-out`: the top grip's reaction force every `--record-every` steps from rest,
/// with the damping off and the step within safety·Δt_crit.
#[test]
fn bench_physics_out_writes_the_grip_force_series() {
    let d = tempfile::tempdir().unwrap();
    let csv = d.path().join("grip.csv");
    let (ok, out, err) = matpipe(&[
        "dem", "bench", "--elements", "2000", "--steps", "40", "--record-every", "20", "--threads", "1", "--no-damping",
        "--physics-out", csv.to_str().unwrap(), "--json",
    ]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["local_damping"].as_f64(), Some(0.0));
    assert_eq!(v["records"].as_u64(), Some(3));
    let (dt, crit) = (v["dt_s"].as_f64().unwrap(), v["dt_critical_s"].as_f64().unwrap());
    assert!(dt > 0.0 && dt <= 0.8 * crit * (1.0 + 1e-12), "dt {dt:e}, critical {crit:e}");
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "step,time_s,grip_force_z_N");
    let steps: Vec<&str> = lines[1..].iter().map(|l| l.split(',').next().unwrap()).collect();
    assert_eq!(steps, ["0", "20", "40"]);
    let last: f64 = lines[3].split(',').nth(2).unwrap().parse().unwrap();
    assert!(last < 0.0 && (last - v["grip_force_z_N"].as_f64().unwrap()).abs() == 0.0, "{text}");
}
