//! PySCF smoke case: one-atom FCC Al, PBE/GTH, 2×2×2 k-mesh — the DFT energy–strain
//! path end to end (strained lattices → SCF energies → C′ and C44 by Eq. 15/18).
//! Skipped with a message when PySCF is not installed (scripts/setup.sh).

use std::path::PathBuf;
use std::time::Duration;

use matpipe::xcheck::pyscf::{find_python, run_setting, MISSING};
use matpipe::xcheck::stage::smoke_setting;

#[test]
fn pyscf_smoke_runs_the_energy_strain_path_cubic_consistent_with_a_convex_e_of_v() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let Some(py) = find_python(&root) else {
        eprintln!("SKIPPED: {MISSING}");
        return;
    };
    let d = tempfile::tempdir().unwrap();
    let s = smoke_setting();
    let mut calls = 0;
    let script = root.join("scripts/xcheck/pyscf_strain.py");
    let cache = d.path().join("cache");
    let r = run_setting(&py, &script, d.path(), "smoke", &s, Duration::from_secs(1800), Some(&cache), |_, _| calls += 1).unwrap();
    assert!(r.converged && !r.reused);
    // 0, tetragonal, orthorhombic, tetragonal along y, and V(1 ± δ)³.
    assert_eq!(r.scf_runs, 6);
    assert_eq!(calls, 6);
    // Tetragonal strain along x and along y are related by a cube rotation: equal energies
    // (to SCF tolerance, 1e-9 Ha ≈ 4e-27 J; allow 1e-6 Ha).
    assert!(r.symmetry_gap_j < 1e-6 * 4.36e-18, "gap {} J", r.symmetry_gap_j);
    // E(V) is convex about the cell: B > 0, and for Al (experiment 76 GPa) a coarse
    // minimal-basis run lands within a factor 3.
    let b = r.bulk.expect("bulk modulus from the E(V) states");
    assert!(b > 25e9 && b < 230e9, "B = {b:e} Pa");
    assert!(r.pressure.unwrap().is_finite());
    // C′ and C44 come out finite and of elastic size (|C| < 2 TPa), not SCF noise. Their
    // signs are not tested: on a 2×2×2 mesh a metal's C′ is k-sampling noise (for this
    // cell it flips sign between 0.01 and 0.02 Ha of smearing); the Ni study in
    // pipeline/ni-dft-study.toml shows positive constants from 4×4×4 on.
    assert!(r.cprime.0.is_finite() && r.c44.0.is_finite());
    assert!(r.cprime.0.abs() < 2e12 && r.c44.0.abs() < 2e12, "C′ = {:?}, C44 = {:?}", r.cprime, r.c44);
    assert!(d.path().join("smoke.json").is_file() && d.path().join("smoke.out").is_file());
    // The same setting again is read back from the cache: the same energies, hence the
    // same constants bit for bit, and the first run's wall time.
    let again = run_setting(&py, &script, d.path(), "smoke", &s, Duration::from_secs(1800), Some(&cache), |_, _| {}).unwrap();
    assert!(again.reused);
    assert_eq!((again.cprime, again.c44, again.bulk, again.wall_s), (r.cprime, r.c44, r.bulk, r.wall_s));
}
