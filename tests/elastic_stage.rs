//! The `elastic` stage in a small project: results.json contract (`target`), both
//! readings of the alloy shift, extrapolation flags, the report section, scene checks
//! and energy–strain data given in the scene.

use std::fs;
use std::path::Path;
use std::process::Command;

fn matpipe(root: &Path, args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_matpipe")).args(args).current_dir(root).output().unwrap();
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stdout).into(), String::from_utf8_lossy(&out.stderr).into())
}

fn project(elastic: &str, temperature: f64) -> tempfile::TempDir {
    let d = tempfile::tempdir().unwrap();
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/elastic");
    fs::create_dir_all(d.path().join("data/elastic")).unwrap();
    fs::create_dir_all(d.path().join("pipeline")).unwrap();
    for f in ["table7_dft.csv", "ni_alers1960.csv", "polycrystal_E_reference.csv"] {
        fs::copy(src.join(f), d.path().join("data/elastic").join(f)).unwrap();
    }
    fs::write(
        d.path().join("pipeline/nimonic75.toml"),
        format!("[scene]\nname = \"t\"\nstages = [\"elastic\", \"report\"]\ntemperature_K = {temperature}\n\n[elastic]\n{elastic}\n"),
    )
    .unwrap();
    d
}

fn results(d: &Path) -> serde_json::Value {
    serde_json::from_str(&fs::read_to_string(d.join("runs/t/elastic/results.json")).unwrap()).unwrap()
}

fn num(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

#[test]
fn default_scene_gives_nimonic75_at_873_k_with_the_target_contract() {
    let d = project("", 873.15);
    let (code, out, err) = matpipe(d.path(), &["run", "all", "--quiet"]);
    assert_eq!(code, 0, "{out}\n{err}");
    let r = results(d.path());
    let t = &r["target"];
    assert_eq!(num(&t["T_K"]), 873.15);
    assert_eq!(t["reading"], "difference");
    for k in ["C11", "C12", "C44"] {
        let v = num(&t[format!("{k}_GPa")]);
        let ci = t[format!("{k}_ci_GPa")].as_array().unwrap();
        assert!(num(&ci[0]) < v && v < num(&ci[1]), "{k}");
    }
    // "difference" = Ni fit at T + (alloy − Ni) of Table 7.
    let ni = &r["at_temperature"]["base"];
    assert!((num(&t["C11_GPa"]) - num(&ni["C11_GPa"]) - (284.1 - 274.3)).abs() < 1e-9);
    // "replace" = alloy DFT C0 − Ni softening, reported beside it.
    let rep = &r["at_temperature"]["alloy_replace"];
    let w = &r["wachtman"]["C44"];
    let soft = num(&w["C0_GPa"]) - num(&ni["C44_GPa"]);
    assert!((num(&rep["C44_GPa"]) - (131.7 - soft)).abs() < 1e-9);
    // Softened, stable, anisotropic; Hill E between the bounds.
    assert!(num(&t["C11_GPa"]) < 284.1 && num(&t["C44_GPa"]) < 131.7);
    let a = &r["at_temperature"]["alloy_difference"];
    assert_eq!(a["born_stable"], true);
    assert!(num(&a["voigt"]["E_GPa"]) > num(&a["hill"]["E_GPa"]) && num(&a["hill"]["E_GPa"]) > num(&a["reuss"]["E_GPa"]));
    // The polycrystal E lies in the range of the measurements of Tables 2 and 14 (151–200 GPa).
    let eh = num(&t["E_hill_GPa"]);
    assert!((150.0..205.0).contains(&eh), "{eh}");
    // 873 K is beyond the Ni data (760 K): flagged in results and report.
    assert_eq!(t["extrapolated"], true);
    let md = fs::read_to_string(d.path().join("reports/t/report.md")).unwrap();
    assert!(md.contains("xtrapolation") && md.contains("Table 7") && md.contains("Table 14"), "{md}");
    assert!(md.contains("replace") && md.contains("difference"));
    for img in ["wachtman_C11.png", "wachtman_residuals.png", "polycrystal_E.png", "zener_T.png", "poisson100_T.png"] {
        assert!(d.path().join("runs/t/elastic").join(img).exists(), "{img}");
    }
}

#[test]
fn replace_reading_can_be_chosen_and_far_extrapolation_is_flagged() {
    let d = project("alloy_shift = \"replace\"\n", 2000.0);
    let (code, out, err) = matpipe(d.path(), &["run", "all", "--quiet"]);
    assert_eq!(code, 0, "{out}\n{err}");
    let r = results(d.path());
    assert_eq!(r["target"]["reading"], "replace");
    assert_eq!(r["target"]["far_extrapolation"], true);
    assert_eq!(num(&r["target"]["C11_GPa"]), num(&r["at_temperature"]["alloy_replace"]["C11_GPa"]));
    let md = fs::read_to_string(d.path().join("reports/t/report.md")).unwrap();
    assert!(md.contains("Far extrapolation"), "{md}");
}

#[test]
fn scene_errors_name_the_key() {
    let d = project("alloy_shift = \"average\"\n", 873.15);
    let (code, _, err) = matpipe(d.path(), &["run", "all"]);
    assert_ne!(code, 0);
    assert!(err.contains("elastic.alloy_shift"), "{err}");
    let d = project("poly_order = 1\n", 873.15);
    let (code, _, err) = matpipe(d.path(), &["run", "all"]);
    assert_ne!(code, 0);
    assert!(err.contains("elastic.poly_order"), "{err}");
    let d = project("series = \"data/elastic/missing.csv\"\n", 873.15);
    let (code, _, err) = matpipe(d.path(), &["run", "all"]);
    assert_ne!(code, 0);
    assert!(err.contains("elastic.series") && err.contains("file not found"), "{err}");
    let d = project("energies = [{ material = \"Cu\", path = \"data/elastic/table7_dft.csv\" }]\n", 873.15);
    let (code, _, err) = matpipe(d.path(), &["run", "all"]);
    assert_ne!(code, 0);
    assert!(err.contains("elastic.energies[0].material"), "{err}");
}

#[test]
fn energy_strain_data_in_the_scene_replaces_the_table_row() {
    let d = project("energies = [{ material = \"Ni-20Cr\", path = \"data/elastic/sqs.csv\" }]\n", 873.15);
    // Harmonic energies of C11 = 280, C12 = 160, C44 = 130 GPa, tiny deterministic noise.
    let (c11, c12, c44) = (280e9, 160e9, 130e9);
    let v0 = 349.8e-30;
    let ev = 1.602_176_634e-19;
    let mut s = String::from("mode,axis,strain,volume_A3,energy_eV\n");
    for i in -5i32..=5 {
        let x = 0.004 * i as f64;
        let noise = 1e-5 * ((i * 7 % 5) as f64 - 2.0);
        let v = v0 * (1.0 + x).powi(3);
        let b = (c11 + 2.0 * c12) / 3.0;
        s.push_str(&format!("volume,0,{x},{},{}\n", v * 1e30, 0.5 * b / v0 * (v - v0).powi(2) / ev - 190.0 + noise));
        s.push_str(&format!("tetragonal,0,{x},{},{}\n", v0 * 1e30, (c11 - c12) * v0 * x * x / ev - 190.0 + noise));
        s.push_str(&format!("orthorhombic,0,{x},{},{}\n", v0 * 1e30, 2.0 * c44 * v0 * x * x / ev - 190.0 + noise));
    }
    fs::write(d.path().join("data/elastic/sqs.csv"), s).unwrap();
    let (code, out, err) = matpipe(d.path(), &["run", "all", "--quiet"]);
    assert_eq!(code, 0, "{out}\n{err}");
    let r = results(d.path());
    let z = &r["zero_K"]["alloy"];
    assert_eq!(z["fitted"], true);
    assert!((num(&z["C11_GPa"]) - 280.0).abs() < 0.5 && (num(&z["C44_GPa"]) - 130.0).abs() < 0.5, "{z}");
    assert!(num(&z["stderr_GPa"][0]) > 0.0);
    let f = &r["energy_fits"][0];
    assert!((num(&f["B_GPa"]) - 200.0).abs() < 0.5 && num(&f["B_bm3_GPa"]).is_finite());
    assert!(d.path().join("runs/t/elastic/eos_Ni_20Cr.png").exists());
    assert!(d.path().join("runs/t/elastic/convergence_Ni_20Cr.csv").exists());
    let md = fs::read_to_string(d.path().join("reports/t/report.md")).unwrap();
    assert!(md.contains("Energy–strain fits") && md.contains("Birch–Murnaghan"), "{md}");
}
