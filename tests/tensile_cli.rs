//! `matpipe tensile analyze|creep`: JSON keys, units declared on the command line, bad
//! input exits non-zero with a message naming the file and column.

use std::path::Path;
use std::process::Command;

fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_matpipe"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

fn data(rel: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("data/tensile").join(rel).to_string_lossy().into_owned()
}

#[test]
fn analyze_json_on_load_and_strain_file() {
    let out = bin()
        .args(["tensile", "analyze", "--input", &data("steel1045/Steel_1045_Normalized_1_Formatted.csv")])
        .args([
            "--strain-col",
            "Strain (mm/mm)",
            "--strain-unit",
            "fraction",
            "--load-col",
            "Load (kN)",
            "--load-unit",
            "kN",
        ])
        .args(["--diameter-col", "Original Diameter (mm)", "--geometry-unit", "mm", "--json"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for k in [
        "E_GPa",
        "proportional_limit_MPa",
        "r2_max",
        "yield_0p2_MPa",
        "uts_MPa",
        "uniform_elongation",
        "fracture_strain",
    ] {
        assert!(v[k].as_f64().is_some(), "key {k} missing: {v}");
    }
    for k in ["count", "onset_strain", "median_drop_MPa", "type"] {
        assert!(v["serrations"].get(k).is_some(), "serrations.{k} missing");
    }
    assert!((v["uts_MPa"].as_f64().unwrap() - 737.1).abs() < 1.0);
}

#[test]
fn analyze_ksi_file_with_metadata_line() {
    let out = bin()
        .args(["tensile", "analyze", "--input", &data("al6061_sandia/cleaned_CA-RD-01.csv")])
        .args(["--strain-col", "engineering_strain", "--strain-unit", "fraction"])
        .args(["--stress-col", "engineering_stress", "--stress-unit", "ksi", "--json"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    // 47.00 ksi stated in the README
    assert!((v["uts_MPa"].as_f64().unwrap() - 47.0 * 6.894757).abs() < 0.5);
}

#[test]
fn missing_unit_and_empty_file_fail_with_clear_messages() {
    let out = bin()
        .args(["tensile", "analyze", "--input", &data("al6061_sandia/cleaned_CA-RD-01.csv")])
        .args(["--strain-col", "engineering_strain", "--strain-unit", "fraction", "--stress-col", "engineering_stress"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("cleaned_CA-RD-01.csv") && err.contains("engineering_stress") && err.contains("stress_unit"),
        "{err}"
    );
    let d = tempfile::tempdir().unwrap();
    let empty = d.path().join("empty.csv");
    std::fs::write(&empty, "").unwrap();
    let out = bin().args(["tensile", "analyze", "--input", empty.to_str().unwrap()]).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("empty"));
    let one = d.path().join("one.csv");
    std::fs::write(&one, "strain,stress\n0.001,200\n").unwrap();
    let out = bin()
        .args([
            "tensile",
            "analyze",
            "--input",
            one.to_str().unwrap(),
            "--strain-unit",
            "fraction",
            "--stress-unit",
            "MPa",
        ])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("usable row"), "{}", String::from_utf8_lossy(&out.stderr));
}

#[test]
fn help_documents_the_options() {
    let out = bin().args(["tensile", "analyze", "--help"]).output().unwrap();
    let h = String::from_utf8_lossy(&out.stdout);
    for o in [
        "--strain-col",
        "--stress-col",
        "--stress-unit",
        "--strain-unit",
        "--load-col",
        "--extension-col",
        "--gauge-length-mm",
        "--area-mm2",
        "--json",
        "ksi",
    ] {
        assert!(h.contains(o), "--help lacks {o}");
    }
}

#[test]
fn creep_json_reproduces_table5_from_table6() {
    let out = bin()
        .args(["tensile", "creep", "--input", &data("table6_creep_samples.csv")])
        .args(["--time-col", "time_h", "--time-unit", "h", "--strain-col", "creep_strain", "--strain-unit", "fraction"])
        .args(["--rate-at-h", "400", "--time-to-strain", "0.02,0.04", "--json"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!((v["rate_at"][0]["rate_per_h"].as_f64().unwrap() - 6.225e-5).abs() < 1e-9);
    assert!((v["time_to_strain"][1]["time_h"].as_f64().unwrap() - 645.0).abs() < 1.0);
    assert_eq!(v["time_to_strain"][1]["extrapolated"], true);
}
