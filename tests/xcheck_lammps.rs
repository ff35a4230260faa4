//! LAMMPS runs of the xcheck stage: the Ni99 0 K constants against the published
//! values, agreement of the energy and stress routes, error reporting, the direct
//! command. Skipped with a message when LAMMPS is not installed (scripts/setup.sh).

use std::path::{Path, PathBuf};
use std::time::Duration;

use matpipe::xcheck::cells::Cell;
use matpipe::xcheck::elastic_md::{zero_k, Job, ZeroKOptions};
use matpipe::xcheck::lammps::{Lammps, MISSING};
use matpipe::xcheck::potentials;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn lammps() -> Option<Lammps> {
    let l = Lammps::find(&root());
    if l.is_none() {
        eprintln!("SKIPPED: {MISSING}");
    }
    l
}

fn job<'a>(l: &'a Lammps, pot: &str, dir: &Path) -> Job<'a> {
    let pot = potentials::by_name(pot).unwrap();
    let files = pot.resolve(&root(), l.potentials_dir.as_deref()).unwrap();
    Job { lmp: l, pot, files, dir: dir.to_path_buf(), timeout: Duration::from_secs(300) }
}

/// Mishin et al., PRB 59, 3393 (1999), Table: C11 = 247, C12 = 147, C44 = 125 GPa;
/// a0 = 3.52 Å, E_coh = 4.45 eV. Both routes within 1 %, and within their errors of each other.
#[test]
fn ni99_zero_k_constants_match_mishin_1999_and_routes_agree() {
    let Some(l) = lammps() else { return };
    let d = tempfile::tempdir().unwrap();
    let j = job(&l, "ni99", d.path());
    let z = zero_k(&j, &Cell::fcc(2, 3.52).unwrap(), "ni", &ZeroKOptions::default()).unwrap();
    assert!((z.a0_angstrom - 3.52).abs() < 0.005, "a0 = {}", z.a0_angstrom);
    assert!((z.e_atom_ev + 4.45).abs() < 0.01, "E = {}", z.e_atom_ev);
    let want = [247e9, 147e9, 125e9];
    for (route, c) in [("energy", z.energy), ("stress", z.stress)] {
        for (k, (v, w)) in c.values().iter().zip(want).enumerate() {
            assert!((v / w - 1.0).abs() < 0.01, "{route} route C[{k}] = {:.2} GPa, published {:.0}", v / 1e9, w / 1e9);
        }
    }
    for k in 0..3 {
        let (a, b) = (z.energy.values()[k], z.stress.values()[k]);
        let tol = 3.0 * (z.energy.errors()[k].powi(2) + z.stress.errors()[k].powi(2)).sqrt() + 0.005 * a.abs();
        assert!((a - b).abs() < tol, "C[{k}]: energy {a:.4e} vs stress {b:.4e} (tol {tol:.2e})");
    }
}

/// The Foiles potentials are cubic and stable; their constants differ from Ni99's.
#[test]
fn foiles_u3_is_born_stable_and_distinct_from_ni99() {
    let Some(l) = lammps() else { return };
    let d = tempfile::tempdir().unwrap();
    let z = zero_k(&job(&l, "ni_u3", d.path()), &Cell::fcc(2, 3.52).unwrap(), "ni", &ZeroKOptions { all_axes: false, ..Default::default() }).unwrap();
    let c = z.energy;
    assert!(c.c11 > c.c12 && c.c11 + 2.0 * c.c12 > 0.0 && c.c44 > 0.0, "{c:?}");
    assert!((c.c11 - 247e9).abs() > 2e9 || (c.c44 - 125e9).abs() > 2e9, "{c:?}");
}

#[test]
fn lammps_error_is_reported_with_the_log_lines() {
    let Some(l) = lammps() else { return };
    let d = tempfile::tempdir().unwrap();
    let deck = "units metal\natom_style atomic\nlattice fcc 3.52\nregion b block 0 1 0 1 0 1\ncreate_box 1 b\ncreate_atoms 1 box\nmass 1 58.69\npair_style eam/alloy\npair_coeff * * no_such_file.eam.alloy Ni\nrun 0\n";
    let e = l.run(d.path(), "bad", deck, Duration::from_secs(60)).unwrap_err().to_string();
    assert!(e.contains("no_such_file.eam.alloy") && e.contains("log.bad") && e.contains("pair_coeff"), "{e}");
    assert!(d.path().join("in.bad").is_file() && d.path().join("log.bad").is_file());
}

#[test]
fn cli_lammps_elastic_json_gives_the_ni99_constants() {
    if lammps().is_none() {
        return;
    }
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_matpipe"))
        .args(["xcheck", "lammps-elastic", "--potential", "ni99", "--atoms", "32", "--json", "--root-dir"])
        .arg(root())
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["atoms"], 32);
    for (k, w) in [("C11_GPa", 247.0), ("C12_GPa", 147.0), ("C44_GPa", 125.0)] {
        let x = v[k].as_f64().unwrap();
        assert!((x / w - 1.0).abs() < 0.01, "{k} = {x}");
        assert!(v["stderr"][k].as_f64().unwrap() >= 0.0);
    }
    assert!(v["wall_s"].as_f64().unwrap() > 0.0);
    let bad = std::process::Command::new(env!("CARGO_BIN_EXE_matpipe"))
        .args(["xcheck", "lammps-elastic", "--potential", "ni00"])
        .output()
        .unwrap();
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("ni99"));
}
