//! The tensile stage in the pipeline: DEM targets from the seed's tables, Eq. 4 with and
//! without the micro stage's Taylor factor, a known-answer curve file through the scene,
//! creep summaries against Table 5, the calibration targets (Table 14 or Tables 2–4), the
//! report section, and scene and input errors.

#[path = "common/noisy_curve.rs"]
mod noisy_curve;

use std::fs;
use std::path::Path;

use matpipe::pipeline::{normalise, Configured, Dep, Engine, ReportContext, RunContext, RunOptions, Scene, Stage};
use matpipe::report::Block;
use matpipe::tensile::TensileStage;
use matpipe::Result;

/// Stand-in for the micro stage: writes a Taylor factor.
struct FakeMicro;
impl Stage for FakeMicro {
    fn name(&self) -> &'static str {
        "micro"
    }
    fn summary(&self) -> &'static str {
        "fake micro"
    }
    fn deps(&self) -> &'static [Dep] {
        &[]
    }
    fn configure(&self, _scene: &Scene) -> Result<Configured> {
        Ok(Configured { params: normalise(&serde_json::json!({})), inputs: vec![] })
    }
    fn run(&self, _cfg: &Configured, ctx: &mut RunContext<'_>) -> Result<()> {
        matpipe::io::write_json(&ctx.out_dir.join("results.json"), &serde_json::json!({"taylor_factor": 2.9}))
    }
    fn report(&self, _ctx: &ReportContext<'_>) -> Result<Vec<Block>> {
        Ok(vec![])
    }
}

fn registry() -> Vec<Box<dyn Stage>> {
    vec![Box::new(FakeMicro), Box::new(TensileStage), Box::new(matpipe::report::ReportStage)]
}

const E: f64 = 150e9;

/// A known-answer curve file in MPa and percent with a metadata line, a blank cell and an
/// unloading segment: E = 150 GPa, proportional limit 200 MPa, Voce to 400 MPa, fracture.
fn write_curve(path: &Path) {
    let mut s = String::from("# specimen K1, synthetic\nstrain_pct\tstress_MPa\n");
    let f = |e: f64| if e <= 200e6 / E { E * e } else { 200e6 + 200e6 * (1.0 - (-(e - 200e6 / E) / 0.01).exp()) };
    for i in 0..4000 {
        let e = i as f64 * 2.5e-5;
        s.push_str(&format!("{}\t{}\n", 100.0 * e, f(e) / 1e6));
        if i == 2000 {
            for j in 1..20 {
                s.push_str(&format!("{}\t{}\n", 100.0 * (e - j as f64 * 1e-5), (f(e) - E * j as f64 * 1e-5) / 1e6));
            }
            s.push_str(&format!("{}\tNaN\n", 100.0 * e));
        }
    }
    s.push_str(&format!("{}\t{}\n", 100.0 * 0.1, 5.0));
    fs::write(path, s).unwrap();
}

/// Type-C serrations (8 MPa drops every 0.2 % strain from 0.5 % strain) on linear
/// hardening after a 200 MPa proportional limit, in Pa and fraction.
fn write_serrated(path: &Path) {
    let mut s = String::from("e,s\n");
    for i in 0..6000 {
        let e = i as f64 * 1e-5;
        let base = if e <= 200e6 / E { E * e } else { 200e6 + 2e9 * (e - 200e6 / E) };
        let ser = if e > 0.005 {
            let phi = ((e - 0.005) / 0.002).fract();
            if phi < 0.03 {
                -8e6 * phi / 0.03
            } else if phi < 0.33 {
                -8e6 * (1.0 - (phi - 0.03) / 0.3)
            } else {
                0.0
            }
        } else {
            0.0
        };
        s.push_str(&format!("{e},{}\n", base + ser));
    }
    fs::write(path, s).unwrap();
}

fn fixture(with_micro: bool, extra: &str) -> tempfile::TempDir {
    let d = tempfile::tempdir().unwrap();
    let root = d.path();
    fs::create_dir_all(root.join("data/tensile")).unwrap();
    fs::create_dir_all(root.join("pipeline")).unwrap();
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/tensile");
    for f in [
        "table2_modulus_crss.csv",
        "table3_plateau.csv",
        "table4_fracture.csv",
        "table5_creep_certified.csv",
        "table6_creep_samples.csv",
        "table14_dem_validation.csv",
    ] {
        fs::copy(src.join(f), root.join("data/tensile").join(f)).unwrap();
    }
    write_curve(&root.join("data/tensile/k1.tsv"));
    write_serrated(&root.join("data/tensile/k2.csv"));
    let stages = if with_micro { r#"["micro", "tensile", "report"]"# } else { r#"["tensile", "report"]"# };
    let scene = format!(
        r#"[scene]
name = "t"
stages = {stages}

[tensile]
{extra}

[[tensile.curves]]
name = "k1"
file = "data/tensile/k1.tsv"
material = "synthetic"
strain_rate_per_s = 1e-3
columns = {{ strain_col = "strain_pct", strain_unit = "percent", stress_col = "stress_MPa", stress_unit = "MPa" }}

[[tensile.curves]]
name = "k2"
file = "data/tensile/k2.csv"
material = "synthetic"
strain_rate_per_s = 1e-4
columns = {{ strain_col = "e", strain_unit = "fraction", stress_col = "s", stress_unit = "Pa" }}

[[tensile.creep]]
name = "netl"
file = "data/tensile/table6_creep_samples.csv"
stress_MPa = 160.0
rate_at_h = [400.0]
time_to_strain = [0.02, 0.04]
columns = {{ time_col = "time_h", time_unit = "h", strain_col = "creep_strain", strain_unit = "fraction" }}
"#
    );
    fs::write(root.join("pipeline/t.toml"), scene).unwrap();
    d
}

fn run(root: &Path) -> std::result::Result<serde_json::Value, String> {
    let reg = registry();
    let names: Vec<&str> = reg.iter().map(|s| s.name()).collect();
    let scene = Scene::load(&root.join("pipeline/t.toml"), root, &names).map_err(|e| e.to_string())?;
    let mut e = Engine::new(scene, &reg).map_err(|e| e.to_string())?;
    e.quiet = true;
    let s = e.run(&RunOptions::default()).map_err(|e| e.to_string())?;
    if s.failed() {
        return Err(format!("{:?}", s.stages));
    }
    let txt = fs::read_to_string(root.join("runs/t/tensile/results.json")).unwrap();
    Ok(serde_json::from_str(&txt).unwrap())
}

#[test]
fn targets_from_seed_tables_at_the_target_rate() {
    let d = fixture(false, "");
    let v = run(d.path()).unwrap();
    let t = &v["targets"];
    let close =
        |k: &str, x: f64| assert!((t[k].as_f64().unwrap() - x).abs() < 1e-9 * x.abs().max(1.0), "{k}: {}", t[k]);
    close("E_GPa", 175.62);
    close("proportional_limit_MPa", 212.18);
    close("crss_MPa", 212.18 / (208.84 / 23.1));
    close("yield_0p2_MPa", 220.0);
    close("uts_MPa", (486.68 + 464.8 + 451.49) / 3.0);
    close("failure_strain", (0.25929 + 0.26506 + 0.26548) / 3.0);
    close("strain_rate_per_s", 1.43e-3);
    assert_eq!(v["taylor_factor"].as_f64().unwrap(), 3.06);
}

#[test]
fn table2_crss_column_reproduced_by_eq4_with_seed_numbers() {
    let d = fixture(false, "");
    let v = run(d.path()).unwrap();
    let mf = v["crss_calibration"]["mf"].as_f64().unwrap();
    assert!((mf - 9.04).abs() < 0.005);
    let rows = v["seed_table2_check"].as_array().unwrap();
    assert_eq!(rows.len(), 4);
    for r in rows {
        let (eq4, tab) = (r["crss_eq4_MPa"].as_f64().unwrap(), r["crss_table_MPa"].as_f64().unwrap());
        let rate = r["strain_rate_per_s"].as_f64().unwrap();
        if (rate - 1.43e-2).abs() < 1e-9 {
            // the seed prints 23.40; 216.92/9.04 = 23.99 (misprint, flagged)
            assert!((eq4 - 23.99).abs() < 0.01);
        } else {
            assert!((eq4 - tab).abs() < 0.006, "{rate}: {eq4} vs {tab}");
        }
    }
    assert!(v["warnings"].as_array().unwrap().iter().any(|w| w.as_str().unwrap().contains("misprint")));
}

#[test]
fn micro_taylor_factor_changes_f_not_crss() {
    let a = run(fixture(false, "").path()).unwrap();
    let b = run(fixture(true, "").path()).unwrap();
    assert_eq!(b["taylor_factor"].as_f64().unwrap(), 2.9);
    assert!(b["taylor_source"].as_str().unwrap().contains("micro"));
    let fa = a["crss_calibration"]["strengthening_factor"].as_f64().unwrap();
    let fb = b["crss_calibration"]["strengthening_factor"].as_f64().unwrap();
    assert!((fa * 3.06 - fb * 2.9).abs() < 1e-9);
    assert_eq!(a["curves"][0]["crss_MPa"], b["curves"][0]["crss_MPa"]);
    assert_eq!(a["groups"].as_array().unwrap().len(), 2);
}

#[test]
fn known_answer_curve_through_the_scene_and_report() {
    let d = fixture(false, "");
    let v = run(d.path()).unwrap();
    let c = &v["curves"][0];
    let p = &c["properties"];
    assert!((p["E_GPa"].as_f64().unwrap() / 150.0 - 1.0).abs() < 0.01);
    assert!((p["proportional_limit_MPa"].as_f64().unwrap() - 200.0).abs() < 4.0);
    assert_eq!(c["dropped_rows"].as_u64().unwrap(), 1);
    assert_eq!(p["unloading_segments"].as_u64().unwrap(), 1);
    assert!(p["fracture_strain"].as_f64().is_some());
    assert_eq!(c["metadata"][0].as_str().unwrap(), "# specimen K1, synthetic");
    let crss = c["crss_MPa"].as_f64().unwrap();
    assert!((crss - p["proportional_limit_MPa"].as_f64().unwrap() / (208.84 / 23.1)).abs() < 1e-9);
    // serrated curve: Type C from 0.5 % strain, in the serration map
    let k2 = &v["curves"][1]["properties"]["serrations"];
    assert_eq!(k2["type"].as_str().unwrap(), "C");
    assert!((k2["onset_strain"].as_f64().unwrap() - 0.005).abs() < 1e-4, "{k2}");
    assert!((k2["median_drop_MPa"].as_f64().unwrap() - 8.0).abs() < 0.5);
    let map = v["serration_map"].as_array().unwrap();
    assert!(map.iter().any(|m| m["curve"] == "k2" && m["type"] == "C"));
    assert!(d.path().join("runs/t/tensile/serration_map.png").exists());
    assert!(d.path().join("runs/t/tensile/serrations_k2.png").exists());
    // creep against Table 5 (NETL): 6.2e-5 /h, 320 h, 640 h (extrapolated)
    let cr = &v["creep"][0];
    assert!((cr["rate_at"][0]["rate_per_h"].as_f64().unwrap() / 6.2e-5 - 1.0).abs() < 0.01);
    assert!(!cr["time_to_strain"][0]["extrapolated"].as_bool().unwrap());
    assert!(cr["time_to_strain"][1]["extrapolated"].as_bool().unwrap());
    // outputs and report
    let out = d.path().join("runs/t/tensile");
    for f in [
        "curve_k1.png",
        "r2_k1.png",
        "r2_k1.csv",
        "properties.parquet",
        "groups.csv",
        "creep_netl.png",
        "rate_sensitivity.png",
    ] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    let md = fs::read_to_string(d.path().join("reports/t/report.md")).unwrap();
    assert!(md.contains("DEM targets") && md.contains("seed Table 2") && md.contains("time to 2.00% creep strain"));
}

/// The scene text of a third curve, the noisy stainless-like one, and its file.
fn noisy_entry(root: &Path, modulus: &str) -> String {
    fs::write(root.join("data/tensile/noisy.csv"), noisy_curve::csv(7)).unwrap();
    format!(
        r#"{modulus}

[[tensile.curves]]
name = "noisy"
file = "data/tensile/noisy.csv"
material = "stainless-like"
columns = {{ strain_col = "strain", strain_unit = "fraction", stress_col = "stress_MPa", stress_unit = "MPa" }}
"#
    )
}

#[test]
fn noisy_curve_is_analysed_with_its_modulus_flagged_and_r2_min_in_the_scene() {
    let d = fixture(false, "");
    let scene = d.path().join("pipeline/t.toml");
    let text = fs::read_to_string(&scene).unwrap();
    let with = |modulus: &str| text.replacen("[tensile]
", &format!("[tensile]
{}", noisy_entry(d.path(), modulus)), 1);
    fs::write(&scene, with("")).unwrap();
    let v = run(d.path()).unwrap();
    let noisy = v["curves"].as_array().unwrap().iter().find(|c| c["name"] == "noisy").unwrap();
    let p = &noisy["properties"];
    assert_eq!(p["E_reliable"], serde_json::json!(false), "{p}");
    assert!(p["r2_max"].as_f64().unwrap() < 0.99);
    let (uts, _) = noisy_curve::uts();
    assert!((p["uts_MPa"].as_f64().unwrap() * 1e6 / uts - 1.0).abs() < 0.01);
    assert!(p["yield_0p2_MPa"].as_f64().is_some());
    for k in ["k1", "k2"] {
        let c = v["curves"].as_array().unwrap().iter().find(|c| c["name"] == k).unwrap();
        assert_eq!(c["properties"]["E_reliable"], serde_json::json!(true), "{k}");
    }
    let warned = |v: &serde_json::Value| {
        v["warnings"].as_array().unwrap().iter().any(|w| {
            let w = w.as_str().unwrap();
            w.contains("curve `noisy`") && w.contains("not reliable") && w.contains("r2_min")
        })
    };
    assert!(warned(&v), "{}", v["warnings"]);
    // the calibration targets downstream stages read are untouched
    assert!(v["calibration"]["E_GPa"].as_f64().unwrap() > 0.0);
    let md = fs::read_to_string(d.path().join("reports/t/report.md")).unwrap();
    assert!(md.contains("(unreliable)") && md.contains("curve `noisy`"), "report");
    // the scene's criterion
    fs::write(&scene, with("[tensile.analysis.modulus]\nr2_min = 0.95")).unwrap();
    let v = run(d.path()).unwrap();
    let noisy = v["curves"].as_array().unwrap().iter().find(|c| c["name"] == "noisy").unwrap();
    assert_eq!(noisy["properties"]["E_reliable"], serde_json::json!(true));
    assert!(!warned(&v));
}

#[test]
fn scene_errors_name_the_key() {
    let d = fixture(false, "target_rate_per_s = -1.0");
    let e = run(d.path()).unwrap_err();
    assert!(e.contains("tensile.target_rate_per_s") && e.contains("out of range"), "{e}");
    let d = fixture(false, "colour = 3");
    let e = run(d.path()).unwrap_err();
    assert!(e.contains("colour"), "{e}");
    let d = fixture(false, "target_rate_per_s = 1e-1");
    let e = run(d.path()).unwrap_err();
    assert!(e.contains("target_rate_per_s") && e.contains("Table 2"), "{e}");
}

#[test]
fn missing_unit_is_an_error_naming_the_column() {
    let d = fixture(false, "");
    let p = d.path().join("pipeline/t.toml");
    let s = fs::read_to_string(&p).unwrap().replace(", stress_unit = \"MPa\"", "");
    fs::write(&p, s).unwrap();
    let e = run(d.path()).unwrap_err();
    assert!(e.contains("stress_MPa") && e.contains("stress_unit"), "{e}");
}

fn close(x: &serde_json::Value, want: f64, what: &str) {
    let got = x.as_f64().unwrap_or_else(|| panic!("{what}: not a number: {x}"));
    assert!((got - want).abs() <= 1e-9 * want.abs().max(1.0), "{what}: {got} vs {want}");
}

#[test]
fn calibration_targets_are_the_table14_experiments() {
    let d = fixture(false, "");
    let v = run(d.path()).unwrap();
    let c = &v["calibration"];
    assert_eq!(c["source"], "seed Table 14, Exp 1–3");
    assert_eq!(c["file"], "data/tensile/table14_dem_validation.csv");
    // the seed's printed Exp 1–3 (GPa, MPa, MPa, %), not the Numerical row
    close(&c["E_GPa"], (194.8 + 198.8 + 200.2) / 3.0, "E_GPa");
    close(&c["yield_0p2_MPa"], (227.9 + 218.5 + 218.3) / 3.0, "yield_0p2_MPa");
    close(&c["uts_MPa"], (554.9 + 562.8 + 554.6) / 3.0, "uts_MPa");
    close(&c["failure_strain"], (23.11 + 25.79 + 24.38) / 300.0, "failure_strain");
    assert!(c["proportional_limit_MPa"].is_null(), "{c}");
    let sp = &c["spread"];
    for (k, lo, hi) in [("E_GPa", 194.8, 200.2), ("yield_0p2_MPa", 218.3, 227.9), ("uts_MPa", 554.6, 562.8), ("failure_strain", 0.2311, 0.2579)] {
        close(&sp[k][0], lo, k);
        close(&sp[k][1], hi, k);
    }
    let ex = c["experiments"].as_array().unwrap();
    assert_eq!(ex.iter().map(|e| e["name"].as_str().unwrap()).collect::<Vec<_>>(), ["Exp 1", "Exp 2", "Exp 3"]);
    close(&ex[1]["uts_MPa"], 562.8, "Exp 2 uts_MPa");
    close(&ex[2]["failure_strain"], 0.2438, "Exp 3 failure_strain");
    let n = &c["numerical"];
    close(&n["E_GPa"], 136.2, "Numerical E_GPa");
    close(&n["yield_0p2_MPa"], 222.2, "Numerical yield_0p2_MPa");
    close(&n["uts_MPa"], 544.2, "Numerical uts_MPa");
    close(&n["failure_strain"], 0.2247, "Numerical failure_strain");
    // the Tables 2–4 targets stay as they were, the independent comparison
    close(&v["targets"]["E_GPa"], 175.62, "targets.E_GPa");
    let md = fs::read_to_string(d.path().join("reports/t/report.md")).unwrap();
    assert!(md.contains("Calibration targets") && md.contains("seed Table 14, Exp 1–3") && md.contains("Tables 2–4"), "report");
    // Table 14 is a hashed input of the stage
    let reg = registry();
    let names: Vec<&str> = reg.iter().map(|s| s.name()).collect();
    let scene = Scene::load(&d.path().join("pipeline/t.toml"), d.path(), &names).unwrap();
    let cfg = TensileStage.configure(&scene).unwrap();
    assert!(cfg.inputs.iter().any(|p| p.ends_with("data/tensile/table14_dem_validation.csv")), "{:?}", cfg.inputs);
}

#[test]
fn calibration_can_be_the_tables_2_to_4_targets() {
    let d = fixture(false, "calibration = \"tables2-4\"");
    // Table 14 is then not an input: the stage runs without it
    fs::remove_file(d.path().join("data/tensile/table14_dem_validation.csv")).unwrap();
    let v = run(d.path()).unwrap();
    let c = &v["calibration"];
    assert_eq!(c["source"], "tensile stage, seed Tables 2–4");
    close(&c["E_GPa"], 175.62, "E_GPa");
    close(&c["yield_0p2_MPa"], 220.0, "yield_0p2_MPa");
    close(&c["uts_MPa"], (486.68 + 464.8 + 451.49) / 3.0, "uts_MPa");
    close(&c["failure_strain"], (0.25929 + 0.26506 + 0.26548) / 3.0, "failure_strain");
    close(&c["proportional_limit_MPa"], 212.18, "proportional_limit_MPa");
    // one Table 2 and one Table 3 row: no range; Table 4's three specimens: their range
    assert!(c["spread"]["E_GPa"].is_null() && c["spread"]["yield_0p2_MPa"].is_null(), "{c}");
    close(&c["spread"]["uts_MPa"][0], 451.49, "uts min");
    close(&c["spread"]["uts_MPa"][1], 486.68, "uts max");
    close(&c["spread"]["failure_strain"][0], 0.25929, "failure strain min");
    close(&c["spread"]["failure_strain"][1], 0.26548, "failure strain max");
    assert!(c["experiments"].as_array().unwrap().is_empty() && c["numerical"].is_null(), "{c}");
}

#[test]
fn malformed_table14_names_file_row_and_field() {
    let head = "model,E_GPa,yield_0p2_MPa,uts_MPa,failure_strain_percent\nNumerical,136.2,222.2,544.2,22.47\nExp 1,194.8,227.9,554.9,23.11\n";
    for (rows, line, field) in [
        ("Exp 2,198.8,2l8.5,562.8,25.79\n", "line 4", "field `yield_0p2_MPa`"),
        ("Exp 2,198.8,218.5,562.8,-25.79\n", "line 4", "field `failure_strain_percent`"),
        ("Exp 2,198.8,218.5,562.8,0.2579\nExp 3,200.2,218.3,554.6,2438\n", "line 5", "field `failure_strain_percent`"),
        ("Exp 2,198.8,218.5\n", "line 4", "expected 5 fields"),
        ("Exp one,198.8,218.5,562.8,25.79\n", "line 4", "field `model`"),
        ("Exp 1,198.8,218.5,562.8,25.79\n", "line 4", "given twice"),
    ] {
        let d = fixture(false, "");
        fs::write(d.path().join("data/tensile/table14_dem_validation.csv"), format!("{head}{rows}")).unwrap();
        let e = run(d.path()).unwrap_err();
        assert!(e.contains("table14_dem_validation.csv") && e.contains(line) && e.contains(field), "{rows}: {e}");
    }
    let d = fixture(false, "");
    fs::write(d.path().join("data/tensile/table14_dem_validation.csv"), "model,E_GPa,yield_MPa,uts_MPa,failure_strain_percent\n").unwrap();
    let e = run(d.path()).unwrap_err();
    assert!(e.contains("line 1") && e.contains("field `yield_0p2_MPa`") && e.contains("missing"), "{e}");
}

#[test]
fn calibration_choice_and_table14_path_are_checked_in_the_scene() {
    let d = fixture(false, "calibration = \"bogus\"");
    let e = run(d.path()).unwrap_err();
    assert!(e.contains("tensile.calibration") && e.contains("bogus") && e.contains("tables2-4"), "{e}");
    let d = fixture(false, "table14 = \"data/tensile/none.csv\"");
    let e = run(d.path()).unwrap_err();
    assert!(e.contains("tensile.table14") && e.contains("none.csv"), "{e}");
}
