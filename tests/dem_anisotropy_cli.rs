//! `matpipe dem analytic|stiffness|mrv` and `matpipe calibrate analytic`: JSON keys, known answers,
//! refusal of bad parameters with a non-zero exit.

use std::process::Command;

fn matpipe(args: &[&str]) -> (bool, String, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_matpipe")).args(args).output().unwrap();
    (o.status.success(), String::from_utf8_lossy(&o.stdout).into(), String::from_utf8_lossy(&o.stderr).into())
}

#[test]
fn analytic_isotropic_bonds_give_zener_one_and_a_normalised_tensor() {
    let (ok, out, err) = matpipe(&["dem", "analytic", "--family", "z-gt-1", "--an", "1", "--as", "1", "--ak", "0.3", "--json"]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!((v["zener"].as_f64().unwrap() - 1.0).abs() < 1e-9);
    // closed form: C12/C11 = (1−a_k)/15 / ((1−a_k)/5 + a_k/3)
    let ak: f64 = 0.3;
    let want = (1.0 - ak) / 15.0 / ((1.0 - ak) / 5.0 + ak / 3.0);
    assert!((v["c12_c11"].as_f64().unwrap() - want).abs() < 1e-9);
    assert!((v["C"][0][0].as_f64().unwrap() - 1.0).abs() < 1e-9);
    assert_eq!(v["C"].as_array().unwrap().len(), 6);
}

#[test]
fn analytic_refuses_out_of_range_parameters() {
    let (ok, _, err) = matpipe(&["dem", "analytic", "--family", "z-gt-1", "--an", "1000", "--as", "1", "--ak", "0.3"]);
    assert!(!ok && err.contains("a_n"), "{err}");
    let (ok, _, err) = matpipe(&["dem", "analytic", "--family", "cubic", "--an", "1", "--as", "1", "--ak", "0.3"]);
    assert!(!ok && err.contains("family"), "{err}");
}

#[test]
fn calibrate_analytic_reports_nimonic_as_out_of_reach() {
    // Ni-20Cr at 873 K is about C11 = 222, C12 = 146, C44 = 104 GPa (Z ≈ 2.7)
    let (ok, out, err) = matpipe(&["calibrate", "analytic", "--c11", "222", "--c12", "146", "--c44", "104", "--json"]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    for f in v["families"].as_array().unwrap() {
        assert!(f["distance"].as_f64().unwrap() > 0.1, "{f}");
    }
}

#[test]
fn dem_stiffness_reports_the_documented_keys() {
    let (ok, out, err) = matpipe(&[
        "dem", "stiffness", "--family", "z-gt-1", "--an", "4.31", "--as", "10", "--ak", "0.355", "--elements", "300",
        "--paths", "combined", "--steps", "400", "--spheres", "30", "--json",
    ]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    for k in ["C_GPa", "c12_c11", "c44_c11", "zener", "uncertainty_GPa", "elements", "bonds", "coordination", "wall_s"] {
        assert!(!v[k].is_null(), "missing {k}");
    }
    assert!(v["zener"].as_f64().unwrap() > 1.0);
}

#[test]
fn dem_mrv_normalises_by_the_largest_assembly_and_reports_table9() {
    let args = [
        "dem", "mrv", "--an", "4.31", "--as", "10", "--ak", "0.355", "--sizes", "300,200", "--repro-size", "200", "--repro-seeds", "2",
        "--steps", "300", "--whole", "--json",
    ];
    let (ok, out, err) = matpipe(&args);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let rows = v["rows"].as_array().unwrap();
    // 200 (base seed), 200 (second seed), 300: the reproducibility seed follows its size
    let sizes: Vec<u64> = rows.iter().map(|r| r["elements_requested"].as_u64().unwrap()).collect();
    assert_eq!(sizes, vec![200, 200, 300]);
    for r in rows {
        for k in ["C11_GPa", "c12_c11", "generation_s", "loading_s"] {
            assert!(r[k].as_f64().unwrap() > 0.0, "{k} in {r}");
        }
    }
    let n = v["normalised"].as_array().unwrap();
    assert_eq!(n.len(), 2);
    assert_eq!(n[1]["C11"].as_f64(), Some(1.0));
    let rep = &v["reproducibility"];
    assert_eq!(rep["seeds"].as_array().unwrap().len(), 2);
    assert!(rep["ratio_sd"][0].as_f64().unwrap() >= 0.0);
    // each finished assembly is streamed to stderr
    assert_eq!(err.lines().filter(|l| l.starts_with("mrv-row ")).count(), 3);
    // bad sizes are refused
    let (ok, _, err) = matpipe(&["dem", "mrv", "--an", "1", "--as", "1", "--ak", "0.3", "--sizes", "50"]);
    assert!(!ok && err.contains("100"), "{err}");
}
