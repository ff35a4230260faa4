//! The LAMMPS log parser on real logs captured from the stage's own decks
//! (data/xcheck/logs, LAMMPS 22 Jul 2025 - Update 4, Mishin 1999 Ni potential).

use std::path::{Path, PathBuf};

use matpipe::xcheck::elastic_md::parse_replica;
use matpipe::xcheck::fits::line;
use matpipe::xcheck::lammps::{field, Log};

fn log(name: &str) -> (PathBuf, String) {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/xcheck/logs").join(name);
    let t = std::fs::read_to_string(&p).unwrap();
    (p, t)
}

#[test]
fn missing_potential_error_is_reported_with_line_and_context() {
    let (p, t) = log("log.error_missing_potential");
    let e = Log::parse(&t, &p).unwrap_err().to_string();
    assert!(e.contains("line 20"), "{e}");
    assert!(e.contains("cannot open eam/alloy potential file Ni_missing.eam.alloy"), "{e}");
    assert!(e.contains("pair_coeff * * Ni_missing.eam.alloy Ni"), "context lines: {e}");
}

/// Relaxed Ni99 FCC: E = −4.45 eV/atom and a0 = 3.52 Å (Mishin et al. 1999).
#[test]
fn relax_record_gives_mishin_lattice_and_cohesive_energy() {
    let (p, t) = log("log.zero_k_relax_ni99");
    let l = Log::parse(&t, &p).unwrap();
    let r = l.records_of("relax").last().unwrap();
    let n = field(r, "n", &p).unwrap();
    assert_eq!(n, 32.0);
    assert!((field(r, "pe", &p).unwrap() / n + 4.45).abs() < 1e-4);
    assert!((field(r, "lx", &p).unwrap() / 2.0 - 3.52).abs() < 1e-5);
    assert!(l.version.as_deref().unwrap_or("").contains("22 Jul 2025"));
    assert!(!l.thermo.is_empty() && l.thermo[0].columns[0] == "Step");
}

/// 24 strain states (4 strains × uniaxial/shear × 3 axes); the x-uniaxial states
/// ε = −0.002, −0.001, 0.001, 0.002 (ids 0, 2, 4, 6) give C11 and C12 of Ni99.
#[test]
fn stress_states_give_ni99_c11_and_c12() {
    let (p, t) = log("log.zero_k_stress_ni99");
    let l = Log::parse(&t, &p).unwrap();
    let recs: Vec<_> = l.records_of("state").collect();
    assert_eq!(recs.len(), 24);
    assert_eq!(l.thermo.len(), 24);
    let eps = [-0.002, -0.001, 0.001, 0.002];
    let ids = [0usize, 2, 4, 6];
    let sxx: Vec<f64> = ids.iter().map(|&i| -field(recs[i], "pxx", &p).unwrap() * 1e5).collect();
    let syy: Vec<f64> = ids.iter().map(|&i| -field(recs[i], "pyy", &p).unwrap() * 1e5).collect();
    let c11 = line(&eps, &sxx, "t").unwrap().b;
    let c12 = line(&eps, &syy, "t").unwrap().b;
    assert!((c11 / 247e9 - 1.0).abs() < 0.01, "C11 = {c11:e}");
    assert!((c12 / 147e9 - 1.0).abs() < 0.01, "C12 = {c12:e}");
    for r in &recs {
        for k in ["pe", "vol", "pxx", "pyy", "pzz", "pxy", "pxz", "pyz"] {
            assert!(field(r, k, &p).unwrap().is_finite());
        }
    }
}

/// A 32-atom, 300 K replica: NPT (started at 2T = 600 K), then the uniaxial and shear
/// NVE deformations from −1.5 % to +1.5 %, 401 samples each.
#[test]
fn md_replica_log_gives_its_constants() {
    let (p, t) = log("log.md_replica_ni99_32atoms_300K");
    let l = Log::parse(&t, &p).unwrap();
    assert_eq!(l.thermo.len(), 7);
    assert_eq!(l.thermo[0].rows[0][1], 600.0);
    assert_eq!(l.thermo[4].rows.len(), 401);
    assert_eq!(l.thermo[6].columns, ["Step", "Temp", "Xy", "Ly", "Pxy"]);
    let g = l.thermo[6].column("Xy").unwrap();
    let ly = l.thermo[6].column("Ly").unwrap();
    assert!((g[0] / ly[0] + 0.015).abs() < 1e-6 && (g[400] / ly[400] - 0.015).abs() < 1e-6);
    let c = parse_replica(&l, 0, &p).unwrap();
    // Known answer of this log (a small, noisy cell: ±20 GPa).
    for (v, want) in [(c.c11, 293.818e9), (c.c12, 177.207e9), (c.c44, 141.342e9)] {
        assert!((v / want - 1.0).abs() < 1e-4, "{v:e} vs {want:e}");
    }
    assert!(c.se11 > 1e9 && c.se11 < 50e9, "{c:?}");
    assert!(l.loop_time_s > 5.0);
    // Axis 1 needs the y-deformation columns, which this log does not have.
    assert!(parse_replica(&l, 1, &p).is_err());
}
