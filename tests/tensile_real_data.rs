//! Every measured curve shipped in data/tensile/ loads through the default scene's column
//! and unit declarations and yields properties in the range expected for its material.

use std::path::Path;

use matpipe::pipeline::Scene;
use matpipe::tensile::analysis::{analyse_curve, CurveSummary};
use matpipe::tensile::curve::Curve;
use matpipe::tensile::reader::load_curve;
use matpipe::tensile::stage::Params;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn default_params() -> Params {
    let names = ["elastic", "micro", "tensile", "calibrate", "dem", "xcheck", "report"];
    let scene = Scene::load(&root().join("pipeline/nimonic75.toml"), root(), &names).unwrap();
    scene.section("tensile").unwrap()
}

/// (E GPa, 0.2 % yield MPa, UTS MPa, fracture strain) ranges per file.
struct Expect {
    e: (f64, f64),
    y: (f64, f64),
    uts: (f64, f64),
    ef: (f64, f64),
}

fn expected(file: &str) -> Expect {
    // Al 6061-T6: E ≈ 69 GPa at room temperature, falling with temperature; yield
    // 240–300 MPa and UTS 290–330 MPa at room temperature (handbook), strongly lower at
    // 200–300 °C. AISI 1045 normalized: E ≈ 200 GPa, yield 400–550 MPa, UTS ≈ 740 MPa.
    if file.contains("CA-RD-01") || file.contains("NM-LT-03") {
        Expect { e: (62.0, 78.0), y: (240.0, 320.0), uts: (290.0, 340.0), ef: (0.08, 0.25) }
    } else if file.contains("100C") {
        Expect { e: (58.0, 75.0), y: (230.0, 300.0), uts: (260.0, 320.0), ef: (0.1, 0.4) }
    } else if file.contains("200C") {
        Expect { e: (52.0, 72.0), y: (180.0, 250.0), uts: (190.0, 260.0), ef: (0.1, 0.5) }
    } else if file.contains("300C") {
        Expect { e: (40.0, 65.0), y: (50.0, 120.0), uts: (60.0, 140.0), ef: (0.1, 0.6) }
    } else if file.contains("Steel_1045") {
        Expect { e: (170.0, 230.0), y: (400.0, 560.0), uts: (700.0, 770.0), ef: (0.2, 0.35) }
    } else {
        panic!("no expected range for {file}: add one")
    }
}

fn within(name: &str, what: &str, v: f64, (lo, hi): (f64, f64)) {
    assert!(v >= lo && v <= hi, "{name}: {what} = {v} outside [{lo}, {hi}]");
}

#[test]
fn every_shipped_curve_file_is_in_the_default_scene() {
    let p = default_params();
    for sub in ["al6061_sandia", "steel1045"] {
        for entry in std::fs::read_dir(root().join("data/tensile").join(sub)).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|x| x == "csv") {
                let rel = path.strip_prefix(root()).unwrap().to_string_lossy().into_owned();
                assert!(p.curves.iter().any(|c| c.file == rel), "{rel} is not analysed by the default scene");
            }
        }
    }
}

#[test]
fn real_curves_load_and_give_plausible_properties() {
    let p = default_params();
    assert_eq!(p.curves.len(), 6);
    for c in &p.curves {
        let loaded = load_curve(&root().join(&c.file), &c.columns).unwrap();
        let curve = Curve::loading_envelope(&loaded.strain, &loaded.stress_pa, loaded.time_s.as_deref()).unwrap();
        let a = analyse_curve(&curve, &p.analysis).unwrap();
        let s: CurveSummary = a.summary();
        let x = expected(&c.file);
        within(&c.name, "E (GPa)", s.E_GPa, x.e);
        within(&c.name, "yield (MPa)", s.yield_0p2_MPa.unwrap(), x.y);
        within(&c.name, "UTS (MPa)", s.uts_MPa, x.uts);
        within(&c.name, "fracture strain", s.fracture_strain.unwrap(), x.ef);
        assert!(s.r2_max > 0.99, "{}: R² {}", c.name, s.r2_max);
        assert!(s.proportional_limit_MPa < s.uts_MPa);
        assert!(s.uniform_elongation < s.fracture_strain.unwrap());
        // the data's README states the maximum stress: UTS must match it to 0.1 %
        if let Some(r) = c.reference.get("uts_MPa") {
            assert!((s.uts_MPa / r - 1.0).abs() < 1e-3, "{}: UTS {} vs stated {}", c.name, s.uts_MPa, r);
        }
    }
}

#[test]
fn metadata_line_and_preload_cycle_of_the_nm_file_are_handled() {
    let p = default_params();
    let c = p.curves.iter().find(|c| c.file.contains("NM-LT-03")).unwrap();
    let loaded = load_curve(&root().join(&c.file), &c.columns).unwrap();
    assert_eq!(loaded.metadata, vec!["{'temperature':533.0699999999999, 'direction':'R11' }".to_string()]);
    assert_eq!(loaded.lines[0], 3);
    let curve = Curve::loading_envelope(&loaded.strain, &loaded.stress_pa, None).unwrap();
    // the file loads to ~10 ksi, unloads and reloads before the test proper
    assert!(curve.unloading_segments >= 1 && curve.removed > 5, "{} {}", curve.unloading_segments, curve.removed);
}

#[test]
fn steel_geometry_row_gives_the_stated_area_and_a_luders_plateau() {
    let p = default_params();
    let c = p.curves.iter().find(|c| c.file.contains("Steel_1045")).unwrap();
    let loaded = load_curve(&root().join(&c.file), &c.columns).unwrap();
    // peak load 29.43 kN on π/4 · 7.13² mm² = 737 MPa (README)
    let max = loaded.stress_pa.iter().cloned().fold(0.0, f64::max);
    assert!((max / 1e6 - 29.43e3 / (std::f64::consts::PI / 4.0 * 7.13 * 7.13)).abs() < 0.5);
    let curve = Curve::loading_envelope(&loaded.strain, &loaded.stress_pa, loaded.time_s.as_deref()).unwrap();
    let a = analyse_curve(&curve, &p.analysis).unwrap();
    // normalized medium-carbon steel: yield-point elongation (Lüders) of about 1 %
    let pl = a.plateau.expect("Lüders plateau");
    assert!(pl.range() > 0.005 && pl.range() < 0.02, "{}", pl.range());
    assert!((a.measured_rate_per_s.unwrap() - 1.3e-3).abs() < 0.3e-3);
}
