//! A curve whose elastic part is too noisy for the R² criterion is analysed, not refused:
//! UTS, elongations and the offset yield against the analytic curve, E flagged
//! unreliable (`E_reliable: false`) with a warning, and `--r2-min` / the scene's
//! `tensile.analysis.modulus.r2_min` setting the criterion, through the library and the CLI.

#[path = "common/noisy_curve.rs"]
mod noisy_curve;

use std::fs;
use std::process::Command;

use matpipe::tensile::analysis::{analyse_curve, analyse_curve_tolerant, AnalysisOptions};
use matpipe::tensile::curve::Curve;

const SEED: u64 = 20240611;

fn rel(a: f64, b: f64) -> f64 {
    (a / b - 1.0).abs()
}

fn options(r2_min: f64) -> AnalysisOptions {
    let mut o = AnalysisOptions::default();
    o.modulus.r2_min = r2_min;
    o
}

#[test]
fn noisy_elastic_part_gives_measured_strength_and_an_unreliable_modulus() {
    let (e, s) = noisy_curve::sample(SEED);
    let c = Curve::loading_envelope(&e, &s, None).unwrap();
    // the premise: the best section is below the default criterion, but not by far
    let strict = analyse_curve(&c, &AnalysisOptions::default()).unwrap_err().to_string();
    assert!(strict.contains("no linear region"), "{strict}");
    let a = analyse_curve_tolerant(&c, &AnalysisOptions::default()).unwrap();
    let r2 = a.modulus.r2_max;
    assert!(r2 > 0.95 && r2 < 0.99, "best R² {r2}");
    let p = a.summary();
    assert!(!p.E_reliable && !a.modulus.reliable);
    // E is the best section's slope: near 193 GPa, within the noise
    assert!(rel(p.E_GPa * 1e9, noisy_curve::E_PA) < 0.1, "E = {} GPa", p.E_GPa);
    let (uts, eu) = noisy_curve::uts();
    assert!((550e6..650e6).contains(&uts), "the curve's UTS {uts}");
    assert!(rel(p.uts_MPa * 1e6, uts) < 0.01, "UTS {} vs {}", p.uts_MPa, uts / 1e6);
    assert!(rel(p.uniform_elongation, eu) < 0.01, "e_u {} vs {eu}", p.uniform_elongation);
    let ef = noisy_curve::sampled_fracture_strain();
    assert!(rel(p.fracture_strain.expect("fracture found"), ef) < 0.01, "e_f {:?} vs {ef}", p.fracture_strain);
    let y = noisy_curve::offset_yield();
    let y_found = p.yield_0p2_MPa.expect("offset yield found") * 1e6;
    assert!(rel(y_found, y) < 0.05, "σ0.2 {} vs {}", y_found / 1e6, y / 1e6);
}

#[test]
fn a_looser_r2_min_accepts_the_same_section() {
    let (e, s) = noisy_curve::sample(SEED);
    let c = Curve::loading_envelope(&e, &s, None).unwrap();
    let flagged = analyse_curve_tolerant(&c, &options(0.99)).unwrap();
    let accepted = analyse_curve(&c, &options(0.95)).unwrap();
    assert!(accepted.modulus.reliable && accepted.summary().E_reliable);
    let (a, b) = (flagged.summary(), accepted.summary());
    assert_eq!(a.E_GPa, b.E_GPa);
    assert_eq!(a.uts_MPa, b.uts_MPa);
    assert_eq!(a.yield_0p2_MPa, b.yield_0p2_MPa);
    // a noise-free curve passes the default criterion
    let (e0, s0): (Vec<f64>, Vec<f64>) = e.iter().map(|&x| (x, noisy_curve::stress(x))).unzip();
    let c0 = Curve::loading_envelope(&e0, &s0, None).unwrap();
    let clean = analyse_curve_tolerant(&c0, &AnalysisOptions::default()).unwrap();
    assert!(clean.modulus.reliable && rel(clean.modulus.e_pa, noisy_curve::E_PA) < 1e-6);
}

fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_matpipe"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

fn analyze(file: &std::path::Path, extra: &[&str]) -> std::process::Output {
    bin()
        .args(["tensile", "analyze", "--input", file.to_str().unwrap()])
        .args(["--strain-col", "strain", "--strain-unit", "fraction", "--stress-col", "stress_MPa", "--stress-unit", "MPa"])
        .args(extra)
        .output()
        .unwrap()
}

#[test]
fn cli_reports_the_flag_and_r2_min_sets_the_criterion() {
    let d = tempfile::tempdir().unwrap();
    let f = d.path().join("noisy_316L.csv");
    fs::write(&f, noisy_curve::csv(SEED)).unwrap();
    let out = analyze(&f, &["--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["E_reliable"], serde_json::json!(false), "{v}");
    let (uts, _) = noisy_curve::uts();
    assert!(rel(v["uts_MPa"].as_f64().unwrap() * 1e6, uts) < 0.01);
    assert!(v["yield_0p2_MPa"].as_f64().is_some());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("warning") && err.contains("noisy_316L.csv") && err.contains("not reliable"), "{err}");
    assert!(v["warnings"][0].as_str().unwrap().contains("--r2-min = 0.99"), "{v}");
    // the text output says it on the E line
    let out = analyze(&f, &[]);
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("UNRELIABLE"));
    // a looser criterion accepts the section: no flag, no warning
    let out = analyze(&f, &["--json", "--r2-min", "0.95"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["E_reliable"], serde_json::json!(true), "{v}");
    assert!(v["warnings"].as_array().unwrap().is_empty());
    assert!(!String::from_utf8_lossy(&out.stderr).contains("warning"));
    // out of range
    let out = analyze(&f, &["--r2-min", "1.5"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--r2-min"));
}
