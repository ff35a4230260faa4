//! Engine behaviour with small test stages: freshness, exact reruns, failure
//! isolation, resuming after a kill, dry runs.

use std::fs;
use std::path::Path;

use matpipe::pipeline::{
    normalise, Configured, Dep, Engine, Outcome, Reason, ReportContext, RunContext, RunOptions, Scene, Stage,
};
use matpipe::report::Block;
use matpipe::Result;
use serde::{Deserialize, Serialize};

/// `src`: reads `input`, writes it repeated `factor` times. `label` does not change output.
struct Src;
#[derive(Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct SrcP {
    input: String,
    #[serde(default = "one")]
    factor: usize,
    #[serde(default)]
    label: String,
}
fn one() -> usize {
    1
}
impl Stage for Src {
    fn name(&self) -> &'static str {
        "src"
    }
    fn summary(&self) -> &'static str {
        "source"
    }
    fn deps(&self) -> &'static [Dep] {
        &[]
    }
    fn configure(&self, scene: &Scene) -> Result<Configured> {
        let p: SrcP = scene.section("src")?;
        let f = scene.input_path("src.input", &p.input)?;
        if p.factor == 0 || p.factor > 100 {
            return Err(scene.error("src.factor", "expected 1 ≤ factor ≤ 100"));
        }
        Ok(Configured { params: normalise(&p), inputs: vec![f] })
    }
    fn run(&self, cfg: &Configured, ctx: &mut RunContext<'_>) -> Result<()> {
        let p: SrcP = serde_json::from_value(cfg.params.clone()).unwrap();
        let s = fs::read_to_string(&cfg.inputs[0]).unwrap();
        fs::write(ctx.out_dir.join("out.txt"), s.repeat(p.factor)).unwrap();
        Ok(())
    }
    fn report(&self, ctx: &ReportContext<'_>) -> Result<Vec<Block>> {
        Ok(vec![Block::Text(fs::read_to_string(ctx.out_dir.join("out.txt")).unwrap())])
    }
}

/// `mid`: uppercases src's output; fails when `fail = true` (after writing a partial file).
struct Mid;
#[derive(Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct MidP {
    #[serde(default)]
    fail: bool,
    #[serde(default)]
    panic: bool,
}
impl Stage for Mid {
    fn name(&self) -> &'static str {
        "mid"
    }
    fn summary(&self) -> &'static str {
        "middle"
    }
    fn deps(&self) -> &'static [Dep] {
        &[Dep { stage: "src", required: true }]
    }
    fn configure(&self, scene: &Scene) -> Result<Configured> {
        let p: MidP = scene.section("mid")?;
        Ok(Configured { params: normalise(&p), inputs: vec![] })
    }
    fn run(&self, cfg: &Configured, ctx: &mut RunContext<'_>) -> Result<()> {
        let p: MidP = serde_json::from_value(cfg.params.clone()).unwrap();
        let up = ctx.upstream_dir("src").unwrap();
        let s = fs::read_to_string(up.join("out.txt")).unwrap();
        fs::write(ctx.out_dir.join("out.txt"), "PARTIAL").unwrap();
        if p.panic {
            panic!("mid exploded");
        }
        if p.fail {
            return Err(matpipe::Error::numerical("mid", "singular fit"));
        }
        fs::write(ctx.out_dir.join("out.txt"), s.to_uppercase()).unwrap();
        Ok(())
    }
    fn report(&self, _ctx: &ReportContext<'_>) -> Result<Vec<Block>> {
        Ok(vec![])
    }
}

/// `leaf`: depends on mid.
struct Leaf;
impl Stage for Leaf {
    fn name(&self) -> &'static str {
        "leaf"
    }
    fn summary(&self) -> &'static str {
        "leaf"
    }
    fn deps(&self) -> &'static [Dep] {
        &[Dep { stage: "mid", required: true }]
    }
    fn configure(&self, _scene: &Scene) -> Result<Configured> {
        Ok(Configured { params: serde_json::json!({}), inputs: vec![] })
    }
    fn run(&self, _cfg: &Configured, ctx: &mut RunContext<'_>) -> Result<()> {
        let s = fs::read_to_string(ctx.upstream_dir("mid").unwrap().join("out.txt")).unwrap();
        fs::write(ctx.out_dir.join("len.txt"), s.len().to_string()).unwrap();
        Ok(())
    }
    fn report(&self, _ctx: &ReportContext<'_>) -> Result<Vec<Block>> {
        Ok(vec![])
    }
}

/// `side`: independent of src; writes its parameter.
struct Side;
#[derive(Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct SideP {
    #[serde(default)]
    value: f64,
}
impl Stage for Side {
    fn name(&self) -> &'static str {
        "side"
    }
    fn summary(&self) -> &'static str {
        "independent"
    }
    fn deps(&self) -> &'static [Dep] {
        &[]
    }
    fn configure(&self, scene: &Scene) -> Result<Configured> {
        let p: SideP = scene.section("side")?;
        Ok(Configured { params: normalise(&p), inputs: vec![] })
    }
    fn run(&self, cfg: &Configured, ctx: &mut RunContext<'_>) -> Result<()> {
        fs::write(ctx.out_dir.join("v.json"), cfg.params.to_string()).unwrap();
        Ok(())
    }
    fn report(&self, _ctx: &ReportContext<'_>) -> Result<Vec<Block>> {
        Ok(vec![Block::Text("side".into())])
    }
}

fn registry() -> Vec<Box<dyn Stage>> {
    vec![
        Box::new(Src),
        Box::new(Mid),
        Box::new(Leaf),
        Box::new(Side),
        Box::new(matpipe::report::ReportStage),
    ]
}

const SCENE: &str = r#"
[scene]
name = "t"
stages = ["src", "mid", "leaf", "side", "report"]

[src]
input = "data/in.txt"
factor = 2

[side]
value = 1.5
"#;

struct Fixture {
    dir: tempfile::TempDir,
}

impl Fixture {
    fn new() -> Self {
        let dir = tempfile::tempdir().unwrap();
        fs::create_dir_all(dir.path().join("data")).unwrap();
        fs::create_dir_all(dir.path().join("pipeline")).unwrap();
        fs::write(dir.path().join("data/in.txt"), "abc").unwrap();
        let f = Fixture { dir };
        f.scene(SCENE);
        f
    }
    fn root(&self) -> &Path {
        self.dir.path()
    }
    fn scene(&self, text: &str) {
        fs::write(self.root().join("pipeline/t.toml"), text).unwrap();
    }
    fn run_with(&self, opts: RunOptions) -> matpipe::pipeline::Summary {
        let reg = registry();
        let names: Vec<&str> = reg.iter().map(|s| s.name()).collect();
        let scene = Scene::load(&self.root().join("pipeline/t.toml"), self.root(), &names).unwrap();
        let mut e = Engine::new(scene, &reg).unwrap();
        e.quiet = true;
        e.run(&opts).unwrap()
    }
    fn run(&self) -> matpipe::pipeline::Summary {
        self.run_with(RunOptions::default())
    }
    fn read(&self, rel: &str) -> String {
        fs::read_to_string(self.root().join(rel)).unwrap()
    }
}

#[test]
fn first_run_runs_everything_in_order_and_second_run_does_no_work() {
    let f = Fixture::new();
    let s = f.run();
    assert_eq!(s.ran(), vec!["src", "mid", "leaf", "side", "report"]);
    assert_eq!(f.read("runs/t/mid/out.txt"), "ABCABC");
    assert_eq!(f.read("runs/t/leaf/len.txt"), "6");
    assert!(f.root().join("reports/t/index.html").exists());
    assert!(f.read("reports/t/report.md").contains("abcabc"));
    let s = f.run();
    assert!(s.ran().is_empty(), "{:?}", s.stages);
    assert!(s.stages.iter().all(|(_, o)| *o == Outcome::Fresh));
}

#[test]
fn changing_an_input_file_reruns_exactly_the_affected_stages() {
    let f = Fixture::new();
    f.run();
    fs::write(f.root().join("data/in.txt"), "xyz").unwrap();
    let s = f.run();
    assert_eq!(s.ran(), vec!["src", "mid", "leaf", "report"]);
    match s.outcome("src").unwrap() {
        Outcome::Ran { reasons, .. } => assert_eq!(reasons, &vec![Reason::InputChanged("data/in.txt".into())]),
        o => panic!("{o:?}"),
    }
    match s.outcome("mid").unwrap() {
        Outcome::Ran { reasons, .. } => assert_eq!(reasons, &vec![Reason::UpstreamChanged("src".into())]),
        o => panic!("{o:?}"),
    }
    assert_eq!(f.read("runs/t/mid/out.txt"), "XYZXYZ");
}

#[test]
fn changing_a_parameter_reruns_its_stage_and_names_the_key() {
    let f = Fixture::new();
    f.run();
    f.scene(&SCENE.replace("value = 1.5", "value = 2.5"));
    let s = f.run();
    assert_eq!(s.ran(), vec!["side", "report"]);
    match s.outcome("side").unwrap() {
        Outcome::Ran { reasons, .. } => assert_eq!(reasons, &vec![Reason::ParamChanged(vec!["value".into()])]),
        o => panic!("{o:?}"),
    }
}

#[test]
fn upstream_rerun_with_identical_outputs_does_not_rerun_downstream() {
    let f = Fixture::new();
    f.run();
    f.scene(&SCENE.replace("factor = 2", "factor = 2\nlabel = \"relabelled\""));
    let s = f.run();
    assert_eq!(s.ran(), vec!["src"]);
}

#[test]
fn reformatting_the_scene_reruns_nothing() {
    let f = Fixture::new();
    f.run();
    // Reordered tables and keys, comments, whitespace, a default written out.
    f.scene(
        r#"
# same scene, other layout
[side]
value   =   1.50   # one and a half

[src]
factor = 2
input = "data/in.txt"
label = ""

[scene]
stages = ["src", "mid", "leaf", "side", "report"]
name = "t"
"#,
    );
    let s = f.run();
    assert!(s.ran().is_empty(), "{:?}", s.stages);
}

#[test]
fn failing_stage_keeps_old_outputs_and_blocks_only_its_dependants() {
    let f = Fixture::new();
    f.run();
    let before = f.read("runs/t/mid/out.txt");
    f.scene(&(SCENE.replace("value = 1.5", "value = 3.0") + "\n[mid]\nfail = true\n"));
    let s = f.run();
    assert!(matches!(s.outcome("mid"), Some(Outcome::Failed(m)) if m.contains("singular fit")));
    assert!(matches!(s.outcome("leaf"), Some(Outcome::Blocked(m)) if m.contains("mid")), "{:?}", s.outcome("leaf"));
    assert!(matches!(s.outcome("side"), Some(Outcome::Ran { .. })));
    assert!(s.failed());
    assert_eq!(f.read("runs/t/mid/out.txt"), before, "previous good output must survive");
    assert!(fs::read_dir(f.root().join("runs/t")).unwrap().all(|e| !e.unwrap().file_name().to_string_lossy().starts_with(".staging")));
    assert_eq!(f.read("runs/t/leaf/len.txt"), "6", "blocked stage keeps its outputs");
    fs::write(f.root().join("data/in.txt"), "new").unwrap();
    // The failed stage reruns next time once fixed.
    f.scene(&SCENE.replace("value = 1.5", "value = 3.0"));
    let s = f.run();
    assert!(s.ran().contains(&"mid") && s.ran().contains(&"leaf"));
    assert_eq!(f.read("runs/t/mid/out.txt"), "NEWNEW");
}

#[test]
fn panicking_stage_is_reported_as_failure_not_a_crash() {
    let f = Fixture::new();
    f.scene(&(SCENE.to_string() + "\n[mid]\npanic = true\n"));
    let s = f.run();
    assert!(matches!(s.outcome("mid"), Some(Outcome::Failed(m)) if m.contains("mid exploded")));
    assert!(!f.root().join("runs/t/mid").exists());
}

#[test]
fn killed_run_resumes_where_it_stopped() {
    let f = Fixture::new();
    f.run();
    fs::write(f.root().join("data/in.txt"), "q").unwrap();
    // The state a SIGKILL during `mid` leaves: src committed, mid half-written in staging.
    let s = f.run_with(RunOptions { targets: Some(vec!["src".into()]), only_targets: true, ..Default::default() });
    assert_eq!(s.ran(), vec!["src"]);
    let junk = f.root().join("runs/t/.staging-mid-999999");
    fs::create_dir_all(&junk).unwrap();
    fs::write(junk.join("out.txt"), "PARTIAL").unwrap();
    fs::write(f.root().join("runs/t/.lock"), "999999").unwrap(); // stale lock of the dead process
    let s = f.run();
    assert_eq!(s.ran(), vec!["mid", "leaf", "report"]);
    assert!(!junk.exists());
    assert_eq!(f.read("runs/t/mid/out.txt"), "QQ");
}

#[test]
fn tampered_or_missing_outputs_rerun_their_stage() {
    let f = Fixture::new();
    f.run();
    fs::write(f.root().join("runs/t/side/v.json"), "{}").unwrap();
    let s = f.run();
    match s.outcome("side").unwrap() {
        Outcome::Ran { reasons, .. } => assert_eq!(reasons, &vec![Reason::OutputModified("v.json".into())]),
        o => panic!("{o:?}"),
    }
    fs::remove_file(f.root().join("runs/t/leaf/len.txt")).unwrap();
    let s = f.run();
    assert_eq!(s.ran(), vec!["leaf"]);
}

#[test]
fn named_stage_runs_with_its_stale_upstream_only() {
    let f = Fixture::new();
    f.run();
    fs::write(f.root().join("data/in.txt"), "k").unwrap();
    f.scene(&SCENE.replace("value = 1.5", "value = 9.0"));
    let s = f.run_with(RunOptions { targets: Some(vec!["mid".into()]), ..Default::default() });
    assert_eq!(s.ran(), vec!["src", "mid"]);
    // --force on a fresh target reruns just it.
    let s = f.run_with(RunOptions { targets: Some(vec!["mid".into()]), force: true, ..Default::default() });
    assert_eq!(s.ran(), vec!["mid"]);
}

#[test]
fn dry_run_plans_without_touching_anything() {
    let f = Fixture::new();
    let s = f.run_with(RunOptions { dry_run: true, ..Default::default() });
    assert!(s.ran().is_empty());
    assert!(matches!(s.outcome("src"), Some(Outcome::WouldRun(r)) if r == &vec![Reason::NoPreviousRun]));
    assert!(!f.root().join("runs/t/src").exists());
    f.run();
    fs::write(f.root().join("data/in.txt"), "changed").unwrap();
    let s = f.run_with(RunOptions { dry_run: true, ..Default::default() });
    assert!(matches!(s.outcome("mid"), Some(Outcome::WouldRun(r)) if r == &vec![Reason::UpstreamWillRun("src".into())]));
    assert!(matches!(s.outcome("side"), Some(Outcome::Fresh)));
}

#[test]
fn scene_errors_name_file_key_and_expected_form() {
    let f = Fixture::new();
    let reg = registry();
    let names: Vec<&str> = reg.iter().map(|s| s.name()).collect();
    let load = |text: &str| {
        f.scene(text);
        let scene = Scene::load(&f.root().join("pipeline/t.toml"), f.root(), &names)?;
        let e = Engine::new(scene, &reg)?;
        e.configure_all().map(|_| ())
    };
    let e = load(&SCENE.replace("data/in.txt", "data/nope.txt")).unwrap_err().to_string();
    assert!(e.contains("t.toml") && e.contains("src.input") && e.contains("not found"), "{e}");
    let e = load(&SCENE.replace("factor = 2", "factor = \"two\"")).unwrap_err().to_string();
    assert!(e.contains("src.factor") && e.contains("expected usize"), "{e}");
    let e = load(&SCENE.replace("factor = 2", "factor = 1000")).unwrap_err().to_string();
    assert!(e.contains("src.factor") && e.contains("≤ 100"), "{e}");
    let e = load(&SCENE.replace("factor = 2", "factr = 2")).unwrap_err().to_string();
    assert!(e.contains("src.factr") && e.contains("unknown field"), "{e}");
    let e = load(&SCENE.replace("\"src\", \"mid\"", "\"mid\"").replace("[src]\ninput = \"data/in.txt\"\nfactor = 2\n", ""))
        .unwrap_err()
        .to_string();
    assert!(e.contains("needs stage `src`"), "{e}");
}

#[test]
fn report_has_sections_only_for_stages_in_the_scene() {
    let f = Fixture::new();
    f.scene(
        r#"
[scene]
name = "t"
stages = ["side", "report"]
"#,
    );
    f.run();
    let md = f.read("reports/t/report.md");
    assert!(md.contains("## side"), "{md}");
    assert!(!md.contains("## src") && !md.contains("## mid"), "{md}");
    assert!(md.contains("Run time per stage"));
    assert!(!f.root().join("runs/t/src").exists());
}

#[test]
fn republished_report_drops_figures_the_new_report_no_longer_links() {
    let f = Fixture::new();
    f.run();
    // A figure left by an earlier report (names carry the block index, which moves).
    let stale = f.root().join("reports/t/img/src_7_old.png");
    fs::create_dir_all(stale.parent().unwrap()).unwrap();
    fs::write(&stale, b"old").unwrap();
    fs::write(f.root().join("data/in.txt"), "xyz").unwrap();
    let s = f.run();
    assert!(s.ran().contains(&"report"), "{:?}", s.stages);
    assert!(!stale.exists(), "stale figure kept");
    assert!(f.read("reports/t/report.md").contains("xyzxyz"));
}

fn edit_manifest(path: &Path, f: impl FnOnce(&mut serde_json::Map<String, serde_json::Value>)) {
    let mut v: serde_json::Value = serde_json::from_str(&fs::read_to_string(path).unwrap()).unwrap();
    f(v.as_object_mut().unwrap());
    fs::write(path, serde_json::to_string_pretty(&v).unwrap()).unwrap();
}

fn status(f: &Fixture) -> Vec<(String, Vec<Reason>)> {
    let reg = registry();
    let names: Vec<&str> = reg.iter().map(|s| s.name()).collect();
    let scene = Scene::load(&f.root().join("pipeline/t.toml"), f.root(), &names).unwrap();
    let mut e = Engine::new(scene, &reg).unwrap();
    e.quiet = true;
    e.status().unwrap()
}

#[test]
fn manifests_record_the_code_id_and_the_same_id_leaves_stages_fresh() {
    let f = Fixture::new();
    f.run();
    let m = matpipe::pipeline::Manifest::read(&f.root().join("runs/t/src")).unwrap();
    assert_eq!(m.code_id.as_deref(), Some(matpipe::pipeline::CODE_ID));
    assert_eq!(m.git_rev.as_deref(), Some(matpipe::pipeline::GIT_REV));
    assert_eq!(matpipe::pipeline::CODE_ID.len(), 64, "blake3 hex");
    assert!(matpipe::pipeline::CODE_ID.chars().all(|c| c.is_ascii_hexdigit()));
    // Rewriting the manifest with the same id (another git revision: informational) changes nothing.
    edit_manifest(&f.root().join("runs/t/src/manifest.json"), |m| {
        m.insert("git_rev".into(), "0123456789ab".into());
    });
    assert!(status(&f).iter().all(|(_, r)| r.is_empty()), "{:?}", status(&f));
    assert!(f.run().ran().is_empty());
}

#[test]
fn a_manifest_of_other_code_makes_its_stage_stale_with_code_changed() {
    let f = Fixture::new();
    f.run();
    edit_manifest(&f.root().join("runs/t/src/manifest.json"), |m| {
        m.insert("code_id".into(), "ab".repeat(32).into());
        m.insert("git_rev".into(), "feedc0ffee12".into());
    });
    let st = status(&f);
    let src = &st.iter().find(|(n, _)| n == "src").unwrap().1;
    assert_eq!(src.len(), 1, "{src:?}");
    assert!(matches!(&src[0], Reason::CodeChanged { from: Some((id, rev)), to } if *id == "ab".repeat(32) && rev == "feedc0ffee12" && to == matpipe::pipeline::CODE_ID));
    let text = src[0].to_string();
    assert!(text.starts_with("code changed"), "{text}");
    assert!(text.contains("abababababab") && text.contains(&matpipe::pipeline::CODE_ID[..12]) && text.contains("feedc0ffee12"), "{text}");
    // Only that stage's code is in question: its dependants merely wait for it, the rest is fresh.
    for (n, r) in st.iter().filter(|(n, _)| n != "src") {
        assert!(r.iter().all(|x| matches!(x, Reason::UpstreamWillRun(_))), "{n}: {r:?}");
    }
    assert!(st.iter().find(|(n, _)| n == "side").unwrap().1.is_empty(), "{st:?}");
    // The rerun records this build and, with identical outputs, reruns nothing below it.
    let s = f.run();
    assert_eq!(s.ran(), vec!["src"]);
    match s.outcome("src").unwrap() {
        Outcome::Ran { reasons, .. } => assert!(matches!(reasons.as_slice(), [Reason::CodeChanged { .. }]), "{reasons:?}"),
        o => panic!("{o:?}"),
    }
    let m = matpipe::pipeline::Manifest::read(&f.root().join("runs/t/src")).unwrap();
    assert_eq!(m.code_id.as_deref(), Some(matpipe::pipeline::CODE_ID));
}

#[test]
fn a_manifest_from_before_code_ids_is_read_and_stale() {
    let f = Fixture::new();
    f.run();
    edit_manifest(&f.root().join("runs/t/side/manifest.json"), |m| {
        m.remove("code_id");
        m.remove("git_rev");
    });
    let m = matpipe::pipeline::Manifest::read(&f.root().join("runs/t/side")).expect("old manifest still parses");
    assert_eq!(m.code_id, None);
    assert!(m.outputs.contains_key("v.json"));
    let st = status(&f);
    let side = &st.iter().find(|(n, _)| n == "side").unwrap().1;
    assert!(matches!(side.as_slice(), [Reason::CodeChanged { from: None, .. }]), "{side:?}");
    assert!(side[0].to_string().starts_with("code changed"), "{}", side[0]);
    let s = f.run();
    assert_eq!(s.ran(), vec!["side"], "{:?}", s.stages);
}
