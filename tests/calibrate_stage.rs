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
    let dist = c["distance"].as_f64().unwrap();
    assert!(dist < 0.05, "calibrated DEM ratios {:?} are {dist} from the target", c["dem_ratios"]);
    // C11 is matched by scaling k0: the scaled constants are the target's to the ratio error
    let c11 = c["C11_GPa"].as_f64().unwrap();
    assert!((c11 - 76.0).abs() < 1e-6 * 76.0, "{c11}");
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
    assert!(rp["ratio_spread"][0].as_f64().unwrap() >= 0.0);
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
