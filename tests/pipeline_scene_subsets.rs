//! Scenes that list only some stages run, compute and report only those, and each
//! section says which of its upstream stages the scene supplied: `tensile` + `dem`,
//! and `elastic` + `calibrate` (each with `report`), on small sizes.

#[path = "common/report_check.rs"]
mod report_check;

use std::collections::BTreeSet;
use std::fs;
use std::path::Path;

use matpipe::pipeline::{registry, Engine, Outcome, RunOptions, Scene};

fn copy_data(root: &Path, files: &[&str]) {
    let src = Path::new(env!("CARGO_MANIFEST_DIR"));
    for f in files {
        let to = root.join(f);
        fs::create_dir_all(to.parent().unwrap()).unwrap();
        fs::copy(src.join(f), &to).unwrap_or_else(|e| panic!("{f}: {e}"));
    }
}

/// Run the scene `text` in a fresh project holding `data`; returns the project.
fn run_scene(text: &str, data: &[&str]) -> tempfile::TempDir {
    let d = tempfile::tempdir().unwrap();
    let root = d.path();
    fs::create_dir_all(root.join("pipeline")).unwrap();
    copy_data(root, data);
    fs::write(root.join("pipeline/sub.toml"), text).unwrap();
    let reg = registry();
    let names: Vec<&str> = reg.iter().map(|s| s.name()).collect();
    let scene = Scene::load(&root.join("pipeline/sub.toml"), root, &names).unwrap();
    let mut e = Engine::new(scene, &reg).unwrap();
    e.quiet = true;
    let s = e.run(&RunOptions::default()).unwrap();
    assert!(!s.failed(), "{:?}", s.stages);
    assert!(s.stages.iter().all(|(_, o)| matches!(o, Outcome::Ran { .. })), "{:?}", s.stages);
    d
}

/// The upstream line a section must carry, derived here from the stage's `deps()` and
/// the scene's stage list.
fn expected_upstream(stage: &str, listed: &[&str]) -> String {
    let reg = registry();
    let st = reg.iter().find(|s| s.name() == stage).unwrap();
    if st.deps().is_empty() {
        return "Upstream: none".into();
    }
    let items: Vec<String> = st
        .deps()
        .iter()
        .map(|d| {
            format!(
                "{} ({}, {})",
                d.stage,
                if d.required { "required" } else { "optional" },
                if listed.contains(&d.stage) { "used" } else { "not in this scene" }
            )
        })
        .collect();
    format!("Upstream: {}.", items.join(", "))
}

/// Everything the scene must show: stage folders, sections, upstream lines, links.
fn check_only(root: &Path, listed: &[&str]) -> String {
    let want: BTreeSet<String> = listed.iter().map(|s| s.to_string()).collect();
    let dirs: BTreeSet<String> = fs::read_dir(root.join("runs/sub"))
        .unwrap()
        .map(|e| e.unwrap())
        .filter(|e| e.file_type().unwrap().is_dir())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(dirs, want, "stage folders under runs/sub/");
    let rep = root.join("reports/sub");
    report_check::check_report(&rep);
    let md = fs::read_to_string(rep.join("report.md")).unwrap();
    let html = fs::read_to_string(rep.join("index.html")).unwrap();
    let all: Vec<&str> = registry().iter().map(|s| s.name()).collect();
    let sections: BTreeSet<String> = md
        .lines()
        .filter_map(|l| l.strip_prefix("## "))
        .filter_map(|h| h.split(" — ").next())
        .filter(|s| all.contains(s))
        .map(String::from)
        .collect();
    let want_sections: BTreeSet<String> = listed.iter().filter(|s| **s != "report").map(|s| s.to_string()).collect();
    assert_eq!(sections, want_sections, "sections of report.md");
    for s in &all {
        let in_html = html.contains(&format!("<h2 id=\"{s}\">"));
        assert_eq!(in_html, want_sections.contains(*s), "index.html section of {s}");
    }
    // Figures only of the listed stages.
    if rep.join("img").is_dir() {
        for e in fs::read_dir(rep.join("img")).unwrap() {
            let n = e.unwrap().file_name().to_string_lossy().into_owned();
            assert!(want_sections.contains(&n), "img/{n} of a stage not in the scene");
        }
    }
    // Under each heading, the upstream line.
    for s in &want_sections {
        let start = md.find(&format!("## {s} — ")).unwrap();
        let body = &md[start..];
        let first_para = body.lines().skip(2).next().unwrap_or("");
        let exp = expected_upstream(s, listed);
        assert!(first_para.starts_with(&exp), "{s}: first line {first_para:?}, expected {exp:?}");
    }
    // Summary rows only of listed stages.
    for l in md.lines().skip_while(|l| *l != "## Summary").skip(1).take_while(|l| !l.starts_with("## ")) {
        if let Some(st) = l.strip_prefix("| ").and_then(|r| r.split(" | ").next()) {
            if all.contains(&st) {
                assert!(want_sections.contains(st), "summary row of {st}: {l}");
            }
        }
    }
    md
}

#[test]
fn tensile_and_dem_alone() {
    let scene = r#"
[scene]
name = "sub"
stages = ["tensile", "dem", "report"]
seed = 11
threads = 2

[tensile]

[dem]
elements = 300
growth_steps = 1500
max_relax_steps = 2000
load_steps = 300
hold_steps = 200
bench_elements = []
"#;
    let d = run_scene(
        scene,
        &["data/tensile/table2_modulus_crss.csv", "data/tensile/table3_plateau.csv", "data/tensile/table4_fracture.csv", "data/tensile/table5_creep_certified.csv", "data/tensile/table14_dem_validation.csv"],
    );
    let md = check_only(d.path(), &["tensile", "dem", "report"]);
    // The lines as they read today (dem takes tensile, micro and calibrate, all optional).
    assert!(md.contains("Upstream: micro (optional, not in this scene)."), "{md}");
    let dem = &md[md.find("## dem — ").unwrap()..];
    assert!(dem.contains("tensile (optional, used)") && dem.contains("micro (optional, not in this scene)") && dem.contains("calibrate (optional, not in this scene)"), "{dem}");
    // "used" is true: the dem stage took its modulus from the tensile target.
    let v: serde_json::Value = serde_json::from_str(&fs::read_to_string(d.path().join("runs/sub/dem/results.json")).unwrap()).unwrap();
    let t: serde_json::Value = serde_json::from_str(&fs::read_to_string(d.path().join("runs/sub/tensile/results.json")).unwrap()).unwrap();
    assert_eq!(v["E_target_GPa"].as_f64(), t["targets"]["E_GPa"].as_f64());
}

#[test]
fn elastic_and_calibrate_alone() {
    let scene = r#"
[scene]
name = "sub"
stages = ["elastic", "calibrate", "report"]
seed = 5
threads = 2

[elastic]

[calibrate]
elements = 300
max_runs = 1
tol = 0.05
steps = 300
spheres = 20
tensor_elements = 0
mrv_elements = []
reproducibility_seeds = 0
domain_samples = 40
domain_dem_samples = 0
extensions = false
use_spheres = false
volumetric = false
"#;
    let d = run_scene(
        scene,
        &[
            "data/elastic/table7_dft.csv",
            "data/elastic/ni_alers1960.csv",
            "data/elastic/polycrystal_E_reference.csv",
            "data/calibrate/cubic_crystals.csv",
        ],
    );
    let md = check_only(d.path(), &["elastic", "calibrate", "report"]);
    report_check::browser_check(&d.path().join("reports/sub/index.html"), &d.path().join("shot.png"));
    let cal = &md[md.find("## calibrate — ").unwrap()..];
    assert!(cal.contains("Upstream: elastic (required, used)"), "{cal}");
    assert!(md.contains("Upstream: none"), "elastic is a source stage: {md}");
    // The elastic stage's headline comparisons carry tolerances: they lead the report.
    let summary = &md[md.find("## Summary").unwrap()..md.find("## Run time per stage").unwrap()];
    assert!(summary.contains("| elastic | Ni C11 |") && summary.contains("within 5 %"), "{summary}");
}
