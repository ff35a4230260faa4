//! The `calibrate` stage end to end on small assemblies: a reachable target (the seed's
//! Table 9 constants) is calibrated, every output is written and the report reads it;
//! bad upstream data is refused naming the file and field.

use std::collections::BTreeMap;
use std::fs;
use std::path::Path;

use matpipe::calibrate::CalibrateStage;
use matpipe::pipeline::{ReportContext, RunContext, Scene, Stage};
use matpipe::report::Block;

const KNOWN: &[&str] = &["elastic", "calibrate", "report"];

fn scene(root: &Path, table: &str) -> Scene {
    let text = format!("[scene]\nname = \"t\"\nstages = [\"elastic\", \"calibrate\"]\nseed = 3\n[calibrate]\n{table}\n");
    Scene::parse(&text, &root.join("pipeline/t.toml"), root, KNOWN).unwrap()
}

fn fixture(target: &str) -> tempfile::TempDir {
    let d = tempfile::tempdir().unwrap();
    let root = d.path();
    fs::create_dir_all(root.join("pipeline")).unwrap();
    fs::create_dir_all(root.join("data/calibrate")).unwrap();
    fs::copy(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("data/calibrate/cubic_crystals.csv"),
        root.join("data/calibrate/cubic_crystals.csv"),
    )
    .unwrap();
    fs::create_dir_all(root.join("elastic")).unwrap();
    fs::write(root.join("elastic/results.json"), target).unwrap();
    d
}

const SMALL: &str = "elements = 500\nmax_runs = 3\ntol = 0.02\nsteps = 500\nspheres = 40\ntensor_elements = 500\n\
mrv_elements = [300, 500]\nreproducibility_seeds = 2\ndomain_samples = 60\ndomain_dem_samples = 3\ndomain_dem_elements = 200\n";

fn run(root: &Path, sc: &Scene) -> matpipe::Result<std::path::PathBuf> {
    let st = CalibrateStage;
    let cfg = st.configure(sc)?;
    let out = root.join("out");
    fs::create_dir_all(&out).unwrap();
    let mut up = BTreeMap::new();
    up.insert("elastic", root.join("elastic"));
    let mut ctx = RunContext { stage: "calibrate", out_dir: out.clone(), upstream: up, previous: None, scene: sc, threads: 1, seed: 3, quiet: true };
    st.run(&cfg, &mut ctx)?;
    Ok(out)
}

#[test]
fn table9_target_is_calibrated_and_reported() {
    // C12/C11 = 0.30, C44/C11 = 0.43 (seed Table 9) at C11 = 76 GPa
    let d = fixture(r#"{"target": {"T_K": 300.0, "C11_GPa": 76.0, "C12_GPa": 22.8, "C44_GPa": 32.68}}"#);
    let sc = scene(d.path(), SMALL);
    let out = run(d.path(), &sc).unwrap();
    for f in [
        "results.json", "calibration_steps.csv", "calibration_error.png", "tensor.csv", "mrv.csv", "mrv.png", "domain.png", "domain_dem.csv",
        "slices.csv", "slices_z-gt-1.png", "slices_z-lt-1.png", "slices_equal_anisotropy.png",
    ] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    let r: serde_json::Value = serde_json::from_str(&fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    let c = &r["calibration"];
    // What the calibration has to achieve: the DEM-measured C12/C11 and C44/C11 of the
    // calibrated model within the stage's tol of the target's 22.8/76 and 32.68/76. (C11
    // itself is matched by rescaling k0 with target/measured, so it cannot miss.)
    let tol = c["tol"].as_f64().unwrap();
    assert_eq!(tol, 0.02, "the scene's tol");
    let (c11, c12, c44) = (num(&c["C11_GPa"]), num(&c["C12_GPa"]), num(&c["C44_GPa"]));
    let (r12, r44) = (c12 / c11, c44 / c11);
    let miss = ((r12 - 22.8 / 76.0).powi(2) + (r44 - 32.68 / 76.0).powi(2)).sqrt();
    assert!(miss <= tol, "calibrated DEM ratios ({r12:.4}, {r44:.4}) are {miss:.4} from the target (0.3000, 0.4300), tol {tol}");
    assert_eq!(c["reachable"].as_bool(), Some(true), "{c}");
    // the reported ratios and distance are those of the constants, and of the best run in
    // the per-run table
    assert!((num(&c["dem_ratios"][0]) - r12).abs() < 1e-9 && (num(&c["dem_ratios"][1]) - r44).abs() < 1e-9, "{c}");
    assert!((num(&c["distance"]) - miss).abs() < 1e-9, "distance {} vs {miss}", c["distance"]);
    let steps = read_csv(&out.join("calibration_steps.csv"));
    assert_eq!(steps.len() as u64, c["dem_runs"].as_u64().unwrap());
    let best = steps.iter().map(|s| s["error"]).fold(f64::INFINITY, f64::min);
    assert!((best - miss).abs() < 1e-9, "best run's error {best} vs {miss}");
    for s in &steps {
        let e = ((s["dem_C12_C11"] - 0.3).powi(2) + (s["dem_C44_C11"] - 0.43).powi(2)).sqrt();
        assert!((e - s["error"]).abs() < 1e-9, "run {}: error {} vs recomputed {e}", s["run"], s["error"]);
    }
    // the six-path tensor is cubic within its uncertainty metrics (a few % on 500 elements)
    let t = &r["tensor"];
    // (bound: three times the largest block standard error, see tests/dem_anisotropy_dem.rs)
    let u = t["uncertainty_GPa"]["zero_terms_mean"].as_f64().unwrap();
    let se = &t["standard_error_GPa"];
    let se_max = ["C11", "C12", "C44"].iter().map(|k| se[k].as_f64().unwrap()).fold(0.0, f64::max);
    let c11t = t["cubic_GPa"]["C11"].as_f64().unwrap();
    assert!(u <= 3.0 * se_max && se_max < 0.1 * c11t, "vanishing terms {u} GPa, se {se} of C11 {c11t}");
    // MRV table: the sweep's largest size normalises to one; Table 9 at the calibration size
    let m = &r["mrv"];
    assert_eq!(m["largest_elements"].as_u64(), Some(500));
    let rp = &m["reproducibility"];
    assert_eq!(rp["elements"].as_u64(), Some(500));
    assert_eq!(rp["seeds"].as_array().unwrap().len(), 2);
    // the Table 9 spread against the per-run table: max − min of each ratio over the
    // assembly seeds at the calibration size, recomputed from mrv.csv
    let rows: Vec<_> = read_csv(&out.join("mrv.csv")).into_iter().filter(|x| x["elements_requested"] == 500.0).collect();
    let mut seeds: Vec<u64> = rows.iter().map(|x| x["assembly_seed"] as u64).collect();
    seeds.sort();
    seeds.dedup();
    assert_eq!(seeds.len(), 2, "{seeds:?}");
    for (k, col) in ["C12_C11", "C44_C11"].iter().enumerate() {
        let per_seed: Vec<f64> = seeds.iter().map(|sd| rows.iter().find(|x| x["assembly_seed"] as u64 == *sd).unwrap()[*col]).collect();
        let spread = per_seed.iter().copied().fold(f64::NEG_INFINITY, f64::max) - per_seed.iter().copied().fold(f64::INFINITY, f64::min);
        let reported = num(&rp["ratio_spread"][k]);
        assert!((reported - spread).abs() < 1e-12, "{col}: spread {reported} vs {spread} from mrv.csv");
        // two packings differ (a spread of zero is one assembly measured twice), by no
        // more than the statistics of a difference of two runs allow: K_SE = 5 times
        // √2 × the runs' mean block standard error (see tests/dem_anisotropy_dem.rs)
        let se = num(&rp["mean_ratio_se"][k]);
        assert!(spread > 0.0 && spread <= 5.0 * 2f64.sqrt() * se, "{col}: spread {spread} over seeds {seeds:?}, block se {se}");
    }
    // the domain's DEM samples ran (or were refused with a reason), and the slices carry them
    let dm = &r["domain"];
    let ran: u64 = dm["dem_samples"].as_array().unwrap().iter().map(|f| f["ran"].as_u64().unwrap()).sum();
    assert_eq!(ran as usize + dm["refused"].as_array().unwrap().len(), 6);
    assert!(dm["slices"].as_array().unwrap().iter().all(|s| s["dem_samples"].as_u64().unwrap() >= 1));
    // the imposed bonds with the volumetric term reach the target too, confirmed by six paths
    let v = &r["volumetric"];
    assert!(v["error"].is_null(), "{v}");
    assert!(v["distance"].as_f64().unwrap() < 0.03, "volumetric calibration {v}");
    assert!(out.join("volumetric_steps.csv").exists());
    let rep = CalibrateStage.report(&ReportContext { out_dir: &out, scene: &sc }).unwrap();
    assert!(rep.iter().any(|b| matches!(b, Block::Heading(h) if h.contains("volumetric"))));
    assert!(rep.iter().any(|b| matches!(b, Block::Comparisons { .. })));
    assert!(rep.iter().any(|b| matches!(b, Block::Image { path, .. } if path.to_str() == Some("domain.png"))));
}

fn num(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// A numeric CSV table as one map per row.
fn read_csv(p: &Path) -> Vec<BTreeMap<String, f64>> {
    let text = fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    let mut lines = text.lines();
    let head: Vec<String> = lines.next().unwrap().split(',').map(|s| s.trim().to_owned()).collect();
    lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| head.iter().cloned().zip(l.split(',').map(|x| x.trim().parse::<f64>().unwrap_or(f64::NAN))).collect())
        .collect()
}

#[test]
fn missing_target_field_is_named() {
    let d = fixture(r#"{"target": {"C11_GPa": 76.0, "C12_GPa": 22.8}}"#);
    let sc = scene(d.path(), SMALL);
    let e = run(d.path(), &sc).unwrap_err().to_string();
    assert!(e.contains("results.json") && e.contains("target.C44_GPa"), "{e}");
}

#[test]
fn unstable_target_and_bad_keys_are_refused() {
    let d = fixture(r#"{"target": {"C11_GPa": 76.0, "C12_GPa": 90.0, "C44_GPa": 30.0}}"#);
    let sc = scene(d.path(), SMALL);
    let e = run(d.path(), &sc).unwrap_err().to_string();
    assert!(e.contains("positive definite"), "{e}");
    let sc = scene(d.path(), "elements = 5\n");
    let e = CalibrateStage.configure(&sc).unwrap_err().to_string();
    assert!(e.contains("calibrate.elements"), "{e}");
    let sc = scene(d.path(), "colour = 1\n");
    let e = CalibrateStage.configure(&sc).unwrap_err().to_string();
    assert!(e.contains("calibrate.colour"), "{e}");
    let sc = scene(d.path(), "volumetric_max_runs = 0\n");
    let e = CalibrateStage.configure(&sc).unwrap_err().to_string();
    assert!(e.contains("calibrate.volumetric_max_runs"), "{e}");
}
