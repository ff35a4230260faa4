//! The plastic calibration (`calibrate::plastic`): the secant iteration finds a model
//! whose dog-bone has given properties, and bad targets are refused with the field.

use matpipe::calibrate::plastic::{calibrate, targets, Knobs, PlasticParams, Properties, Specimen, Targets};
use matpipe::dem::tensile::analysis::analyse;
use matpipe::dem::tensile::{self as dogbone, TensileParams};

fn small_base() -> TensileParams {
    TensileParams {
        elements: 300,
        inertial_number: 1e-3,
        spheres: 20,
        sphere_elements: 20.0,
        records: 400,
        volume_every: 0,
        max_strain: 0.3,
        volumetric: [-0.61, 0.0],
        ..TensileParams::table13()
    }
}

/// Known answer: the properties of the specimen at knobs (s, τ) = (1.25, 0.75) are the
/// targets; from the base model the iteration must bring E, the yield and the UTS
/// within 5 % of them in at most six runs (the knobs themselves need not be unique).
#[test]
fn plastic_calibration_recovers_a_known_model() {
    let base = small_base();
    let star = Knobs { scale: 1.25, strength: 0.75, ..Knobs::default() };
    let run = dogbone::run(&star.apply(&base, false).unwrap(), None, |_, _| {}).unwrap();
    let s = analyse(&run).unwrap();
    let max_strain = run.records.iter().map(|r| r.gauge_strain).fold(0.0, f64::max);
    let truth = Properties { E_Pa: s.E_GPa * 1e9, yield_Pa: s.yield_0p2_MPa.unwrap() * 1e6, uts_Pa: s.uts_MPa * 1e6, failure_strain: s.failure_strain.unwrap_or(max_strain) };
    let t = Targets { properties: truth, proportional_limit_Pa: None, spread: None, numerical: None, source: "known model".into() };
    let p = PlasticParams { elements: 300, inertial_number: 1e-3, max_runs: 6, tol: 0.05, tol_failure: 0.5, carry: false, ..PlasticParams::default() };
    // the small specimen is the base's own (same size, rate and seed)
    let base_same = TensileParams { seed: p.seed, ..base };
    let cal = calibrate(&base_same, &t, &p, &Specimen::Isotropic, |_, m| eprintln!("{m}")).unwrap();
    let b = &cal.runs[cal.best];
    assert!(cal.converged, "not within 5 %: best errors {:?}", b.rel_err);
    assert!(cal.small_runs <= 6);
    for k in 0..3 {
        assert!(b.rel_err[k].abs() <= 0.05, "{}: {:+.3}", Properties::NAMES[k], b.rel_err[k]);
    }
    // the first run is the base model, which is off: the iteration did the work
    assert!(cal.runs[0].merit > 1.0, "the base model already matched: {:?}", cal.runs[0].rel_err);
}

/// The targets file: a missing or malformed `calibration` names the field.
#[test]
fn bad_targets_name_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("results.json");
    std::fs::write(&f, r#"{"targets": {}}"#).unwrap();
    let e = targets::read(&f).unwrap_err().to_string();
    assert!(e.contains("calibration"), "{e}");
    std::fs::write(&f, r#"{"calibration": {"E_GPa": 197.9, "yield_0p2_MPa": 221.6, "uts_MPa": -1, "failure_strain": 0.24}}"#).unwrap();
    let e = targets::read(&f).unwrap_err().to_string();
    assert!(e.contains("calibration.uts_MPa"), "{e}");
    std::fs::write(&f, r#"{"calibration": {"E_GPa": 197.9, "yield_0p2_MPa": 221.6, "uts_MPa": 557.4, "failure_strain": 24.4}}"#).unwrap();
    let e = targets::read(&f).unwrap_err().to_string();
    assert!(e.contains("failure_strain") && e.contains("percent"), "{e}");
    std::fs::write(&f, r#"{"calibration": {"source": "x", "E_GPa": 197.9, "yield_0p2_MPa": 221.6, "uts_MPa": 557.4, "failure_strain": 0.244, "proportional_limit_MPa": null}}"#).unwrap();
    let t = targets::read(&f).unwrap();
    assert!((t.properties.E_Pa - 197.9e9).abs() < 1.0 && t.proportional_limit_Pa.is_none());
}
