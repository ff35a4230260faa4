//! LAMMPS runs of the xcheck stage: the Ni99 0 K constants against the published
//! values, agreement of the energy and stress routes, error reporting, the direct
//! command. Skipped with a message when LAMMPS is not installed (scripts/setup.sh).

use std::path::{Path, PathBuf};
use std::time::Duration;

use matpipe::xcheck::cells::Cell;
use matpipe::xcheck::elastic_md::{replica, zero_k, Job, MdOptions, ZeroKOptions};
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

/// C11 of an unrelaxed FCC cell of lattice parameter `a` (Å) from the 0 K stress route,
/// σ_xx(+ε) − σ_xx(−ε) over 2ε with ε = 0.001, Pa.
fn static_c11(l: &Lammps, pot: &str, a: f64, dir: &Path) -> f64 {
    let j = job(l, pot, dir);
    let e = 0.001;
    let fs: Vec<_> = [-e, e].iter().map(|x| nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(1.0 + x, 1.0, 1.0))).collect();
    let (st, _) = j.strain_states(&Cell::fcc(3, a).unwrap(), &fs, &format!("c11_{pot}_{a}")).unwrap();
    (st[1].2[(0, 0)] - st[0].2[(0, 0)]) / (2.0 * e)
}

/// The finite-temperature decks (NPT, then NVE deformation; pressures in bar, strain
/// from the box) give back the static constants when there is no thermal motion: at 1 K
/// and a small strain range (±0.3 %) the MD route must match the 0 K stress route within
/// 1 %. A bar/GPa slip, a wrong strain reference or a sign error fails this. (Foiles'
/// Ni_u3, whose energy is smooth about equilibrium; Ni99's embedding function changes
/// curvature abruptly at ρ̄ = 1, so its constants depend on the strain range by a few %.)
#[test]
fn md_route_at_1k_matches_the_static_constants() {
    let Some(l) = lammps() else { return };
    let d = tempfile::tempdir().unwrap();
    let j = job(&l, "ni_u3", d.path());
    let (cell, _) = j.relax(&Cell::fcc(3, 3.52).unwrap(), "relax").unwrap();
    let o = MdOptions { equil_steps: 1000, deform_steps: 2000, max_strain: 0.003, ..MdOptions::default() };
    let z = zero_k(&j, &cell, "zk", &ZeroKOptions { all_axes: false, ..Default::default() }).unwrap();
    for axis in 0..3 {
        let r = replica(&j, &cell, 1.0, axis, 7 + axis as u64, &o, &format!("md1k_{axis}")).unwrap();
        for k in 0..3 {
            let (md, st) = (r.c.values()[k], z.stress.values()[k]);
            assert!((md / st - 1.0).abs() < 0.01, "axis {axis}, C[{k}]: MD {:.1} GPa vs static {:.1} GPa", md / 1e9, st / 1e9);
        }
        assert!((r.a_npt_angstrom / z.a0_angstrom - 1.0).abs() < 2e-4, "a(1 K) = {}", r.a_npt_angstrom);
    }
}

/// The state of the finite-temperature runs: the NPT-averaged lattice parameter of Ni99
/// at 300 K is slightly above the 0 K value 3.52 Å (Ni expands by 0.33 % from 0 to
/// 300 K; 108 atoms, 3 replicas). A pressure in the wrong units or sign, or a box not
/// taken from the NPT average, moves it out of this band.
#[test]
fn ni99_npt_lattice_parameter_at_300k_is_slightly_above_3_52() {
    let Some(l) = lammps() else { return };
    let d = tempfile::tempdir().unwrap();
    let j = job(&l, "ni99", d.path());
    let (cell, _) = j.relax(&Cell::fcc(3, 3.52).unwrap(), "relax").unwrap();
    let o = MdOptions { equil_steps: 4000, deform_steps: 1000, ..MdOptions::default() };
    let a: Vec<f64> = (0..3).map(|i| replica(&j, &cell, 300.0, i, 100 + i as u64, &o, &format!("md{i}")).unwrap().a_npt_angstrom).collect();
    let m = a.iter().sum::<f64>() / 3.0;
    assert!(m > 3.524 && m < 3.545, "a(300 K) = {m:.4} Å ({a:?})");
}

/// Finite temperature softens a potential whose constants fall with lattice expansion:
/// Foiles' Ni_u3 (C11 = 233 GPa at 0 K) loses 3–30 GPa of C11 by 300 K (Alers 1960,
/// experiment: −10.4 GPa) and C44 softens too (108 atoms, 3 replicas along x, y, z).
#[test]
fn foiles_u3_c11_and_c44_soften_at_300k() {
    let Some(l) = lammps() else { return };
    let d = tempfile::tempdir().unwrap();
    let j = job(&l, "ni_u3", d.path());
    let (cell, _) = j.relax(&Cell::fcc(3, 3.52).unwrap(), "relax").unwrap();
    let z = zero_k(&j, &cell, "zk", &ZeroKOptions { all_axes: false, ..Default::default() }).unwrap();
    let o = MdOptions::default();
    let reps: Vec<_> = (0..3).map(|i| replica(&j, &cell, 300.0, i, 200 + i as u64, &o, &format!("md{i}")).unwrap()).collect();
    let mean = |k: usize| reps.iter().map(|r| r.c.values()[k]).sum::<f64>() / 3.0;
    let d11 = (mean(0) - z.energy.c11) / 1e9;
    let d44 = (mean(2) - z.energy.c44) / 1e9;
    assert!(d11 < -3.0 && d11 > -30.0, "ΔC11(300 K) = {d11:.1} GPa");
    assert!(d44 < 0.0 && d44 > -30.0, "ΔC44(300 K) = {d44:.1} GPa");
}

/// Why Mishin's Ni99 stiffens with temperature in MD: already at 0 K its C11 rises with
/// lattice expansion (dC11/dP < 0: ≈ 250 GPa at 3.52 Å, 276 GPa at 3.54 Å), whereas
/// Foiles' Ni_u3 behaves like real Ni and softens (233 → 218 GPa). Guards the
/// explanation given in the report and the sign of the stress route.
#[test]
fn ni99_static_c11_rises_with_expansion_unlike_foiles_u3() {
    let Some(l) = lammps() else { return };
    let d = tempfile::tempdir().unwrap();
    let (n0, n1) = (static_c11(&l, "ni99", 3.52, d.path()), static_c11(&l, "ni99", 3.54, d.path()));
    let (u0, u1) = (static_c11(&l, "ni_u3", 3.52, d.path()), static_c11(&l, "ni_u3", 3.54, d.path()));
    assert!((n0 / 249.7e9 - 1.0).abs() < 0.01 && (u0 / 233.3e9 - 1.0).abs() < 0.01, "C11(3.52 Å): ni99 {n0:.4e}, ni_u3 {u0:.4e}");
    assert!(n1 - n0 > 15e9, "ni99: C11(3.54 Å) − C11(3.52 Å) = {:.1} GPa", (n1 - n0) / 1e9);
    assert!(u1 - u0 < -8e9, "ni_u3: C11(3.54 Å) − C11(3.52 Å) = {:.1} GPa", (u1 - u0) / 1e9);
}
