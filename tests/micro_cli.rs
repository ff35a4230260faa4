//! The direct commands (`matpipe micro ebsd|taylor|tessellate --json`) and the stage
//! run through the engine on a small scene.

use std::path::Path;
use std::process::Command;

use matpipe::pipeline::{registry::registry, Engine, RunOptions, Scene};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_matpipe"))
}

fn data(rel: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("data/micro").join(rel).to_string_lossy().into_owned()
}

fn json(args: &[&str]) -> serde_json::Value {
    let o = bin().args(args).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

#[test]
fn ebsd_command_prints_the_issue_keys() {
    let f = data("orix_sdss/sdss_ferrite_austenite.ang");
    let v = json(&["micro", "ebsd", "--input", &f, "--phase", "austenite", "--json"]);
    for k in ["grains", "mean_ecd_um", "median_ecd_um", "mean_aspect_ratio", "sigma3_length_fraction", "sigma9_length_fraction", "indexed_fraction", "taylor_factor"] {
        assert!(v[k].is_number(), "{k}: {v}");
    }
    assert!(v["ecd_lognormal"]["mu"].is_number() && v["ecd_lognormal"]["sigma"].as_f64().unwrap() > 0.0);
    let w = json(&["micro", "ebsd", "--input", &f, "--phase", "austenite", "--exclude-twins", "--json"]);
    assert!(w["grains"].as_u64().unwrap() < v["grains"].as_u64().unwrap());
    assert!(w["mean_ecd_um"].as_f64().unwrap() > v["mean_ecd_um"].as_f64().unwrap());
    let o = bin().args(["micro", "ebsd", "--input", &f, "--phase", "bainite"]).output().unwrap();
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("sdss_ferrite_austenite.ang") && e.contains("bainite"), "{e}");
}

#[test]
fn taylor_command_random_and_from_file() {
    let v = json(&["micro", "taylor", "--random", "1500", "--seed", "3", "--json"]);
    assert!((v["M"].as_f64().unwrap() - 3.06).abs() < 0.04, "{v}");
    let d = tempfile::tempdir().unwrap();
    let f = d.path().join("o.csv");
    std::fs::write(&f, "phi1_deg,Phi_deg,phi2_deg\n0,0,0\n90,0,0\n").unwrap();
    let v = json(&["micro", "taylor", "--orientations", f.to_str().unwrap(), "--axis", "0,0,1", "--json"]);
    assert!((v["M"].as_f64().unwrap() - 6f64.sqrt()).abs() < 1e-9, "{v}");
    std::fs::write(&f, "phi1_deg,Phi_deg,phi2_deg\n0,zero,0\n").unwrap();
    let o = bin().args(["micro", "taylor", "--orientations", f.to_str().unwrap()]).output().unwrap();
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("o.csv") && e.contains("line 2") && e.contains("Phi_deg"), "{e}");
}

#[test]
fn tessellate_command_reports_fit_quality() {
    let v = json(&["micro", "tessellate", "--grains", "60", "--ecd-lognormal", "0.5,0.45", "--iterations", "8", "--seed", "2", "--json"]);
    assert_eq!(v["grains"].as_u64(), Some(60));
    let ks = v["ks_distance"].as_f64().unwrap();
    assert!(ks > 0.0 && ks < 0.2, "{v}");
    assert!(v["wall_s"].as_f64().unwrap() > 0.0);
}

#[test]
fn stage_writes_taylor_factor_tables_polycrystal_and_report() {
    let d = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(d.path().join("pipeline")).unwrap();
    let scene = format!(
        "[scene]\nname = \"m\"\nstages = [\"micro\"]\n[micro]\nmap = \"{}\"\nphase = \"austenite\"\ntess_grains = 40\ntess_iterations = 6\ntess_voxels_per_grain = 200\n",
        data("orix_sdss/sdss_ferrite_austenite.ang")
    );
    std::fs::write(d.path().join("pipeline/m.toml"), scene).unwrap();
    let reg = registry();
    let names: Vec<&str> = reg.iter().map(|s| s.name()).collect();
    let sc = Scene::load(&d.path().join("pipeline/m.toml"), d.path(), &names).unwrap();
    let mut e = Engine::new(sc, &reg).unwrap();
    e.quiet = true;
    let s = e.run(&RunOptions::default()).unwrap();
    assert!(!s.failed(), "{:?}", s);
    let out = e.stage_dir("micro");
    let r: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    let m = r["taylor_factor"].as_f64().unwrap();
    assert!(m > 2.6 && m < 3.5);
    for f in ["grains.csv", "grains.parquet", "grains3d.csv", "grains3d.parquet", "polycrystal.json", "misorientation.csv", "fit_history.csv", "ipf_map_x.png", "grain_map.png", "misorientation.png", "pole_figure_111.png", "sections_vs_measured.png"] {
        assert!(out.join(f).exists(), "{f}");
    }
    let pc = matpipe::micro::tessellation::Polycrystal::load(&out.join("polycrystal.json")).unwrap();
    assert_eq!(pc.tess.len(), 40);
    assert!(r["tessellation"]["mdf_l2_after"].as_f64().unwrap() <= r["tessellation"]["mdf_l2_before"].as_f64().unwrap());
    let (sections, _) = e.collect_sections().unwrap();
    let sec = sections.iter().find(|s| s.stage == "micro").unwrap();
    assert!(sec.blocks.iter().any(|b| matches!(b, matpipe::report::Block::Comparisons { .. })));
    assert!(sec.blocks.iter().any(|b| matches!(b, matpipe::report::Block::Image { .. })));
    // bad scene key
    std::fs::write(d.path().join("pipeline/m.toml"), "[scene]\nstages = [\"micro\"]\n[micro]\nthreshold_deg = 90\n").unwrap();
    let sc = Scene::load(&d.path().join("pipeline/m.toml"), d.path(), &names).unwrap();
    let e = Engine::new(sc, &reg).unwrap();
    let err = e.configure_all().unwrap_err().to_string();
    assert!(err.contains("micro.threshold_deg") || err.contains("micro.map"), "{err}");
}
