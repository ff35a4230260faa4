//! PySCF smoke case: one-atom FCC Al, PBE/GTH, 2×2×2 k-mesh — the DFT energy–strain
//! path end to end (strained lattices → SCF energies → C′ and C44 by Eq. 15/18).
//! Skipped with a message when PySCF is not installed (scripts/setup.sh).

use std::path::PathBuf;
use std::time::Duration;

use matpipe::xcheck::pyscf::{find_python, run_setting, MISSING};
use matpipe::xcheck::stage::smoke_setting;

#[test]
fn pyscf_smoke_gives_positive_cubic_consistent_constants() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let Some(py) = find_python(&root) else {
        eprintln!("SKIPPED: {MISSING}");
        return;
    };
    let d = tempfile::tempdir().unwrap();
    let s = smoke_setting();
    let mut calls = 0;
    let r = run_setting(&py, &root.join("scripts/xcheck/pyscf_strain.py"), d.path(), "smoke", &s, Duration::from_secs(1800), |_, _| calls += 1).unwrap();
    assert!(r.converged);
    assert_eq!(r.scf_runs, 4);
    assert_eq!(calls, 4);
    assert!(r.cprime.0 > 0.0 && r.c44.0 > 0.0, "C′ = {:?}, C44 = {:?}", r.cprime, r.c44);
    // Tetragonal strain along x and along y are related by a cube rotation: equal energies
    // (to SCF tolerance, 1e-9 Ha ≈ 4e-27 J; allow 1e-6 Ha).
    assert!(r.symmetry_gap_j < 1e-6 * 4.36e-18, "gap {} J", r.symmetry_gap_j);
    // The cell's energy of ΔE ~ 2VCε² with ε = 3 %: moduli of order 10–1000 GPa, not noise.
    assert!(r.cprime.0 > 1e9 && r.cprime.0 < 2e12 && r.c44.0 > 1e9 && r.c44.0 < 2e12);
    assert!(d.path().join("smoke.json").is_file() && d.path().join("smoke.out").is_file());
}
