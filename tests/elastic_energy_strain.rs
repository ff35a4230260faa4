//! Energy–strain fits (seed Eq. 9–18) on energies generated from a known cubic
//! stiffness with third-order elastic constants and noise: library, CSV, CLI and a
//! folder of VASP runs.

use std::fs;
use std::path::Path;
use std::process::Command;

use matpipe::elastic::energy_strain::{fit_cubic, fit_cubic_located, EnergyPoint, FitOptions, StrainMode};
use matpipe::elastic::io::{read_energies, EV};
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};

/// Second- and third-order constants of a cubic crystal, Pa (Brugger convention).
struct Crystal {
    c11: f64,
    c12: f64,
    c44: f64,
    c111: f64,
    c112: f64,
    c123: f64,
    c144: f64,
    c155: f64,
    c456: f64,
}

const NI20CR: Crystal = Crystal {
    c11: 284.1e9,
    c12: 164.1e9,
    c44: 131.7e9,
    c111: -2040e9,
    c112: -1310e9,
    c123: 80e9,
    c144: -320e9,
    c155: -760e9,
    c456: -40e9,
};

impl Crystal {
    /// Strain energy density W(η) for the Lagrangian strain η (Voigt, engineering shears).
    fn w(&self, e: [f64; 6]) -> f64 {
        let [e1, e2, e3, e4, e5, e6] = e;
        let w2 = 0.5 * self.c11 * (e1 * e1 + e2 * e2 + e3 * e3)
            + self.c12 * (e1 * e2 + e2 * e3 + e3 * e1)
            + 0.5 * self.c44 * (e4 * e4 + e5 * e5 + e6 * e6);
        let w3 = self.c111 / 6.0 * (e1.powi(3) + e2.powi(3) + e3.powi(3))
            + self.c112 / 2.0 * (e1 * e1 * (e2 + e3) + e2 * e2 * (e1 + e3) + e3 * e3 * (e1 + e2))
            + self.c123 * e1 * e2 * e3
            + self.c144 / 2.0 * (e1 * e4 * e4 + e2 * e5 * e5 + e3 * e6 * e6)
            + self.c155 / 2.0 * (e1 * (e5 * e5 + e6 * e6) + e2 * (e4 * e4 + e6 * e6) + e3 * (e4 * e4 + e5 * e5))
            + self.c456 * e4 * e5 * e6;
        w2 + w3
    }
    /// Energy of the reference cell V0 deformed by F = I + ε; returns (V, E).
    fn energy(&self, v0: f64, eps: [[f64; 3]; 3]) -> (f64, f64) {
        let mut f = eps;
        for (i, row) in f.iter_mut().enumerate() {
            row[i] += 1.0;
        }
        let mut c = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                for k in 0..3 {
                    c[i][j] += f[k][i] * f[k][j];
                }
            }
        }
        let eta = |i: usize, j: usize| 0.5 * (c[i][j] - if i == j { 1.0 } else { 0.0 });
        let voigt = [eta(0, 0), eta(1, 1), eta(2, 2), 2.0 * eta(1, 2), 2.0 * eta(0, 2), 2.0 * eta(0, 1)];
        let det = f[0][0] * (f[1][1] * f[2][2] - f[1][2] * f[2][1]) - f[0][1] * (f[1][0] * f[2][2] - f[1][2] * f[2][0])
            + f[0][2] * (f[1][0] * f[2][1] - f[1][1] * f[2][0]);
        (v0 * det, v0 * self.w(voigt))
    }
}

/// Permute a strain tensor so that its special axis (z in Eq. 13/16) is `axis`.
fn along(eps: [[f64; 3]; 3], axis: usize) -> [[f64; 3]; 3] {
    let p = [(axis + 1) % 3, (axis + 2) % 3, axis];
    let mut o = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            o[p[i]][p[j]] = eps[i][j];
        }
    }
    o
}

/// Volume, tetragonal (Eq. 13) and orthorhombic (Eq. 16) series with energy noise
/// `noise_j`; `axes` strain directions for the strain modes. `soft[a]` scales
/// C′ of axis a (broken cubic symmetry, SQS-like) through an added δ² term, and an
/// odd δ³ term of the same size tests the polynomial's odd coefficients.
fn generate(cr: &Crystal, axes: &[usize], soft: [f64; 3], noise_j: f64, seed: u64) -> Vec<EnergyPoint> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let nd = Normal::new(0.0, noise_j).unwrap();
    let v0 = 32.0 * 10.93e-30; // 32-atom SQS
    let e0 = -190.0 * EV;
    let mut pts = Vec::new();
    for i in -5..=5 {
        let s = 0.004 * i as f64;
        let (v, e) = cr.energy(v0, [[s, 0.0, 0.0], [0.0, s, 0.0], [0.0, 0.0, s]]);
        pts.push(EnergyPoint { mode: StrainMode::Volume, axis: 0, strain: s, volume_m3: v, energy_j: e0 + e + nd.sample(&mut rng) });
    }
    for &a in axes {
        for i in -6..=6 {
            let d = 0.005 * i as f64;
            let (v, e) = cr.energy(v0, along([[d, 0.0, 0.0], [0.0, -d, 0.0], [0.0, 0.0, d * d / (1.0 - d * d)]], a));
            let extra = 2.0 * v0 * soft[a] * d * d + 0.3 * v0 * soft[a].abs() * d.powi(3) * 10.0;
            pts.push(EnergyPoint { mode: StrainMode::Tetragonal, axis: a, strain: d, volume_m3: v, energy_j: e0 + e + extra + nd.sample(&mut rng) });
            let (v, e) = cr.energy(v0, along([[0.0, d, 0.0], [d, 0.0, 0.0], [0.0, 0.0, d * d / (1.0 - d * d)]], a));
            pts.push(EnergyPoint { mode: StrainMode::Orthorhombic, axis: a, strain: d, volume_m3: v, energy_j: e0 + e + nd.sample(&mut rng) });
        }
    }
    pts
}

fn within(name: &str, got: f64, se: f64, want: f64, k: f64) {
    assert!(se > 0.0, "{name}: no error estimate");
    assert!((got - want).abs() < k * se, "{name}: {:.3} ± {:.3} GPa, true {:.3} GPa", got * 1e-9, se * 1e-9, want * 1e-9);
}

#[test]
fn cubic_stiffness_with_third_order_terms_and_noise_is_recovered_within_errors() {
    let cr = &NI20CR;
    let b = (cr.c11 + 2.0 * cr.c12) / 3.0;
    let truth = [b, 0.5 * (cr.c11 - cr.c12), cr.c44, cr.c11, cr.c12];
    let names = ["B", "C'", "C44", "C11", "C12"];
    let mut z2 = [0.0; 5];
    let n = 40;
    for seed in 1..=n {
        let pts = generate(cr, &[0], [0.0; 3], 0.2e-3 * EV, seed);
        let f = fit_cubic(&pts, &FitOptions { convergence: false, ..FitOptions::default() }).unwrap();
        let got = [f.b, f.cprime, f.c44, f.c11, f.c12];
        for k in 0..5 {
            // 6–8 degrees of freedom: z follows Student's t, so 5σ is a 99.9 %+ bound.
            within(names[k], got[k].value, got[k].stderr, truth[k], 5.0);
            z2[k] += ((got[k].value - truth[k]) / got[k].stderr).powi(2);
        }
        // The error estimates are not vacuous: well under 1 %.
        assert!(f.c11.stderr < 0.01 * cr.c11 && f.c44.stderr < 0.01 * cr.c44);
        // Birch–Murnaghan is a different E(V) form: close to B, reported beside it.
        assert!((f.b_bm3.value / b - 1.0).abs() < 0.02, "{}", f.b_bm3.value);
    }
    // Calibration: the rms of (value − truth)/stderr is that of Student's t (≈ 1.1–1.25),
    // neither over- nor under-stated errors.
    for k in 0..5 {
        let rms = (z2[k] / n as f64).sqrt();
        assert!((0.7..1.6).contains(&rms), "{}: rms z = {rms}", names[k]);
    }
}

#[test]
fn quadratic_fit_over_a_wide_range_is_biased_and_the_convergence_table_shows_it() {
    let pts = generate(&NI20CR, &[0], [0.0; 3], 0.0, 1);
    let q = fit_cubic(&pts, &FitOptions { poly_order: 2, ..FitOptions::default() }).unwrap();
    let f = fit_cubic(&pts, &FitOptions::default()).unwrap();
    let c44 = NI20CR.c44;
    assert!((f.c44.value / c44 - 1.0).abs() < 1e-4, "{}", f.c44.value);
    assert!((q.c44.value / c44 - 1.0).abs() > 10.0 * (f.c44.value / c44 - 1.0).abs());
    // Rows exist for several orders and strain ranges, and order 2 moves the most.
    let rows: Vec<_> = f.convergence.iter().filter(|r| r.quantity == "C44").collect();
    assert!(rows.iter().any(|r| r.order == 2) && rows.iter().any(|r| r.order == 6));
    let dev = |o: usize| rows.iter().filter(|r| r.order == o).map(|r| (r.value / c44 - 1.0).abs()).fold(0.0, f64::max);
    assert!(dev(2) > dev(4));
    assert!(f.convergence_summary.iter().all(|c| c.converged), "{:?}", f.convergence_summary);
}

#[test]
fn sqs_like_data_is_averaged_over_the_three_100_axes() {
    let soft = [-2e9, 0.0, 2e9]; // C′ of the three axes: 58, 60, 62 GPa
    let pts = generate(&NI20CR, &[0, 1, 2], soft, 0.1e-3 * EV, 5);
    let f = fit_cubic(&pts, &FitOptions::default()).unwrap();
    assert_eq!(f.modes.iter().filter(|m| m.mode == StrainMode::Tetragonal).count(), 3);
    let cp = 0.5 * (NI20CR.c11 - NI20CR.c12);
    within("C' mean", f.cprime.value, f.cprime.stderr, cp, 3.0);
    assert!((f.cprime_axis_spread - 4e9).abs() < 0.2e9, "{}", f.cprime_axis_spread);
    for m in f.modes.iter().filter(|m| m.mode == StrainMode::Tetragonal) {
        within("C' axis", m.modulus.value, m.modulus.stderr, cp + soft[m.axis], 3.0);
    }
}

fn write_csv(path: &Path, pts: &[EnergyPoint]) {
    let mut s = String::from("# generated from known constants\nmode,axis,strain,volume_A3,energy_eV\n");
    for p in pts {
        s.push_str(&format!("{},{},{},{:.10},{:.10}\n", p.mode.name(), p.axis, p.strain, p.volume_m3 * 1e30, p.energy_j / EV));
    }
    fs::write(path, s).unwrap();
}

fn matpipe(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_matpipe")).args(args).output().unwrap();
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stdout).into(), String::from_utf8_lossy(&out.stderr).into())
}

#[test]
fn cli_fit_prints_the_contract_keys_with_errors() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("e.csv");
    write_csv(&p, &generate(&NI20CR, &[0], [0.0; 3], 0.2e-3 * EV, 9));
    let (code, out, err) = matpipe(&["elastic", "fit", "--energies", p.to_str().unwrap(), "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    for k in ["B_GPa", "Cprime_GPa", "C44_GPa", "C11_GPa", "C12_GPa"] {
        let x = v[k].as_f64().unwrap();
        let s = v["stderr"][k].as_f64().unwrap();
        assert!(x.is_finite() && s > 0.0 && s < 0.02 * x, "{k}: {x} ± {s}");
    }
    assert!((v["C11_GPa"].as_f64().unwrap() - 284.1).abs() < 3.0 * v["stderr"]["C11_GPa"].as_f64().unwrap());
    assert!((v["C44_GPa"].as_f64().unwrap() - 131.7).abs() < 3.0 * v["stderr"]["C44_GPa"].as_f64().unwrap());
}

#[test]
fn bad_energy_files_are_refused_naming_file_and_row() {
    let d = tempfile::tempdir().unwrap();
    let good = generate(&NI20CR, &[0], [0.0; 3], 0.0, 1);
    // All-equal strains in the orthorhombic series.
    let mut pts = good.clone();
    for p in pts.iter_mut().filter(|p| p.mode == StrainMode::Orthorhombic) {
        p.strain = 0.01;
    }
    let f = d.path().join("equal.csv");
    write_csv(&f, &pts);
    let (code, _, err) = matpipe(&["elastic", "fit", "--energies", f.to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(err.contains("equal.csv") && err.contains("line") && err.contains("all strains are equal"), "{err}");
    // Unstable lattice: energy falls with tetragonal strain.
    let mut pts = good.clone();
    for p in pts.iter_mut().filter(|p| p.mode == StrainMode::Tetragonal) {
        p.energy_j = -190.0 * EV - 1e-16 * p.strain * p.strain;
    }
    let f = d.path().join("unstable.csv");
    write_csv(&f, &pts);
    let data = read_energies(&f).unwrap();
    let e = fit_cubic_located(&data.points, &FitOptions::default(), Some(&data.origin)).unwrap_err().to_string();
    assert!(e.contains("unstable.csv") && e.contains("line") && e.contains("negative curvature"), "{e}");
    // Fewer points than parameters.
    let pts: Vec<EnergyPoint> = good.iter().copied().filter(|p| p.mode == StrainMode::Volume || p.strain.abs() < 0.006).collect();
    let f = d.path().join("few.csv");
    write_csv(&f, &pts);
    let (code, _, err) = matpipe(&["elastic", "fit", "--energies", f.to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(err.contains("few.csv") && err.contains("need at least"), "{err}");
    // Non-finite value and mixed units.
    let f = d.path().join("nan.csv");
    fs::write(&f, "mode,strain,volume_A3,energy_eV\nvolume,0,349.7,-190\nvolume,0,350.1,inf\n").unwrap();
    let (code, _, err) = matpipe(&["elastic", "fit", "--energies", f.to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(err.contains("nan.csv, line 3") && err.contains("energy_eV"), "{err}");
    let f = d.path().join("mixed.csv");
    fs::write(&f, "mode,strain,volume_A3,energy_eV,energy_J\nvolume,0,349.7,-190,-3e-17\n").unwrap();
    let (code, _, err) = matpipe(&["elastic", "fit", "--energies", f.to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(err.contains("mixed.csv") && err.contains("mixed units"), "{err}");
}

/// A minimal but well-formed vasprun.xml of a finished run (format of VASP 5/6).
fn vasprun(e_ev: f64, v_a3: f64) -> String {
    format!(
        r#"<?xml version="1.0" encoding="ISO-8859-1"?>
<modeling>
 <generator>
  <i name="program" type="string">vasp </i>
  <i name="version" type="string">6.3.2  </i>
 </generator>
 <atominfo>
  <atoms>      32 </atoms>
  <types>       2 </types>
 </atominfo>
 <calculation>
  <scstep>
   <energy>
    <i name="e_fr_energy">   {:16.8} </i>
    <i name="e_wo_entrp">   {:16.8} </i>
    <i name="e_0_energy">   {:16.8} </i>
   </energy>
  </scstep>
  <structure>
   <crystal>
    <i name="volume">   {v_a3:16.8} </i>
   </crystal>
  </structure>
  <energy>
   <i name="e_fr_energy">   {e_ev:16.8} </i>
   <i name="e_wo_entrp">   {e_ev:16.8} </i>
   <i name="e_0_energy">   {e_ev:16.8} </i>
  </energy>
 </calculation>
 <structure name="finalpos" >
  <crystal>
   <varray name="basis" >
    <v>       7.04600000       0.00000000       0.00000000 </v>
   </varray>
   <i name="volume">   {v_a3:16.8} </i>
  </crystal>
 </structure>
</modeling>
"#,
        e_ev + 0.5,
        e_ev + 0.5,
        e_ev + 0.5
    )
}

fn outcar(e_ev: f64, v_a3: f64) -> String {
    format!(
        " vasp.6.3.2 18Feb22 (build Mar 08 2022) complex\n   number of dos      NEDOS =    301   number of ions     NIONS =     32\n  VOLUME and BASIS-vectors are now :\n -----------------------------------------------------------------------------\n  energy-cutoff  :      440.00\n  volume of cell :   {:12.2}\n  FREE ENERGIE OF THE ION-ELECTRON SYSTEM (eV)\n  ---------------------------------------------------\n  free  energy   TOTEN  =   {:18.8} eV\n\n  energy  without entropy=   {:18.8}  energy(sigma->0) =   {:18.8}\n  VOLUME and BASIS-vectors are now :\n  volume of cell :   {v_a3:12.2}\n  FREE ENERGIE OF THE ION-ELECTRON SYSTEM (eV)\n  ---------------------------------------------------\n  free  energy   TOTEN  =   {e_ev:18.8} eV\n\n  energy  without entropy=   {e_ev:18.8}  energy(sigma->0) =   {e_ev:18.8}\n",
        v_a3 * 1.01,
        e_ev + 1.0,
        e_ev + 1.0,
        e_ev + 1.0
    )
}

#[test]
fn a_folder_of_vasp_runs_is_fitted_like_the_csv() {
    let d = tempfile::tempdir().unwrap();
    let pts = generate(&NI20CR, &[0], [0.0; 3], 0.0, 1);
    let mut index = String::from("# runs of a 32-atom SQS\nrun,mode,axis,strain\n");
    for (i, p) in pts.iter().enumerate() {
        let name = format!("run{i:02}");
        let dir = d.path().join(&name);
        fs::create_dir_all(&dir).unwrap();
        // Alternate the two formats; print with the precision VASP uses (1e-8 eV).
        let (e, v) = (p.energy_j / EV, p.volume_m3 * 1e30);
        if i % 2 == 0 {
            fs::write(dir.join("vasprun.xml"), vasprun(e, v)).unwrap();
        } else {
            fs::write(dir.join("OUTCAR"), outcar(e, v)).unwrap();
        }
        index.push_str(&format!("{name},{},{},{}\n", p.mode.name(), p.axis, p.strain));
    }
    fs::write(d.path().join("runs.csv"), index).unwrap();
    let data = read_energies(d.path()).unwrap();
    assert_eq!(data.points.len(), pts.len());
    let f = fit_cubic_located(&data.points, &FitOptions::default(), Some(&data.origin)).unwrap();
    let g = fit_cubic(&pts, &FitOptions::default()).unwrap();
    assert!((f.c11.value / g.c11.value - 1.0).abs() < 1e-3, "{} {}", f.c11.value, g.c11.value);
    assert!((f.c44.value / NI20CR.c44 - 1.0).abs() < 1e-3);
    // A missing run folder is named with the index line.
    fs::remove_dir_all(d.path().join("run03")).unwrap();
    let e = read_energies(d.path()).unwrap_err().to_string();
    assert!(e.contains("runs.csv, line 6") && e.contains("run03"), "{e}");
}

