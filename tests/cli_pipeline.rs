//! The `matpipe` binary: run/status/dag/report on small scenes, exit codes, messages.

use std::fs;
use std::path::Path;
use std::process::Command;

fn matpipe(root: &Path, args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_matpipe"))
        .args(args)
        .current_dir(root)
        .output()
        .expect("run matpipe");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn project(scene: &str) -> tempfile::TempDir {
    let d = tempfile::tempdir().unwrap();
    fs::create_dir_all(d.path().join("pipeline")).unwrap();
    fs::create_dir_all(d.path().join("data")).unwrap();
    fs::write(d.path().join("pipeline/nimonic75.toml"), scene).unwrap();
    d
}

#[test]
fn run_all_then_again_does_no_work_and_says_so() {
    let d = project("[scene]\nname = \"mini\"\nstages = [\"report\"]\n");
    let (code, out, err) = matpipe(d.path(), &["run", "all"]);
    assert_eq!(code, 0, "{out}\n{err}");
    assert!(out.contains("report") && out.contains("no previous outputs"), "{out}");
    assert!(d.path().join("reports/mini/index.html").exists());
    assert!(d.path().join("runs/mini/report/manifest.json").exists());
    let (code, out, _) = matpipe(d.path(), &["run", "all"]);
    assert_eq!(code, 0);
    assert!(out.contains("nothing to do"), "{out}");
    let (code, out, _) = matpipe(d.path(), &["status"]);
    assert_eq!(code, 0);
    assert!(out.contains("report") && out.contains("fresh"), "{out}");
}

#[test]
fn dry_run_prints_plan_and_writes_nothing() {
    let d = project("[scene]\nname = \"mini\"\nstages = [\"report\"]\n");
    let (code, out, _) = matpipe(d.path(), &["run", "--dry-run"]);
    assert_eq!(code, 0);
    assert!(out.contains("would run"), "{out}");
    assert!(!d.path().join("runs/mini/report").exists());
}

#[test]
fn bad_scene_exits_nonzero_naming_file_and_key() {
    let d = project("[scene]\nstages = [\"report\"]\nthreads = \"many\"\n");
    let (code, _, err) = matpipe(d.path(), &["run", "all"]);
    assert_ne!(code, 0);
    assert!(err.contains("nimonic75.toml") && err.contains("scene.threads") && err.contains("expected usize"), "{err}");
    let d = project("[scene]\nstages = [\"reprot\"]\n");
    let (code, _, err) = matpipe(d.path(), &["dag"]);
    assert_ne!(code, 0);
    assert!(err.contains("unknown stage `reprot`"), "{err}");
}

#[test]
fn unknown_target_stage_is_an_error() {
    let d = project("[scene]\nname = \"mini\"\nstages = [\"report\"]\n");
    let (code, _, err) = matpipe(d.path(), &["run", "elastic"]);
    assert_ne!(code, 0);
    assert!(err.contains("elastic") && err.contains("not in scene"), "{err}");
}

#[test]
fn bundled_scenes_parse_and_their_dag_is_ordered() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut scenes: Vec<String> = std::fs::read_dir(root.join("pipeline"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .map(|p| format!("pipeline/{}", p.file_name().unwrap().to_string_lossy()))
        .collect();
    scenes.sort();
    assert!(scenes.len() >= 3, "{scenes:?}");
    for scene in &scenes {
        let scene = scene.as_str();
        let (code, out, err) = matpipe(root, &["--scene", scene, "dag"]);
        assert_eq!(code, 0, "{scene}: {err}");
        // Every stage's parameters pass their checks (the plan configures each stage).
        let (code, _, err) = matpipe(root, &["--scene", scene, "run", "all", "--dry-run"]);
        assert_eq!(code, 0, "{scene}: {err}");
        let lines: Vec<&str> = out.lines().collect();
        assert!(lines.last().unwrap().starts_with("report"), "{out}");
        let pos = |s: &str| lines.iter().position(|l| l.starts_with(s));
        if let (Some(e), Some(c)) = (pos("elastic"), pos("calibrate")) {
            assert!(e < c, "{out}");
        }
    }
}

#[test]
fn version_and_status_name_the_build_and_other_code_is_reported_stale() {
    let short = &matpipe::pipeline::CODE_ID[..12];
    let (code, out, _) = matpipe(Path::new(env!("CARGO_MANIFEST_DIR")), &["--version"]);
    assert_eq!(code, 0);
    assert!(out.contains(env!("CARGO_PKG_VERSION")) && out.contains(&format!("code {short}")), "{out}");
    assert!(out.contains(&format!("git {}", matpipe::pipeline::GIT_REV)), "{out}");
    let d = project("[scene]\nname = \"mini\"\nstages = [\"report\"]\n");
    let (code, out, err) = matpipe(d.path(), &["run", "all"]);
    assert_eq!(code, 0, "{out}\n{err}");
    let (_, out, _) = matpipe(d.path(), &["status"]);
    assert!(out.contains(&format!("build: matpipe {}, code {short}", env!("CARGO_PKG_VERSION"))), "{out}");
    assert!(out.contains("report") && out.contains("fresh") && !out.contains("stale"), "{out}");
    // Outputs of a build of other sources.
    let mp = d.path().join("runs/mini/report/manifest.json");
    let mut m: serde_json::Value = serde_json::from_str(&fs::read_to_string(&mp).unwrap()).unwrap();
    m["code_id"] = serde_json::json!("0".repeat(64));
    fs::write(&mp, serde_json::to_string_pretty(&m).unwrap()).unwrap();
    let (code, out, _) = matpipe(d.path(), &["status"]);
    assert_eq!(code, 0);
    let line = out.lines().find(|l| l.starts_with("report")).unwrap();
    assert!(line.contains("stale: code changed (build 000000000000") && line.contains(short), "{out}");
    let (code, out, _) = matpipe(d.path(), &["run", "all"]);
    assert_eq!(code, 0);
    assert!(out.contains("runs: code changed"), "{out}");
    let (_, out, _) = matpipe(d.path(), &["status"]);
    assert!(!out.contains("stale"), "{out}");
}
