//! `matpipe run|status|dag|report`.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{bail, Context};

use matpipe::pipeline::{registry, Engine, Outcome, RunOptions, Scene};

use super::{Cli, Cmd};

/// The default scene, relative to the project root.
pub const DEFAULT_SCENE: &str = "pipeline/nimonic75.toml";

fn find_root(given: &Option<PathBuf>) -> anyhow::Result<PathBuf> {
    if let Some(r) = given {
        return Ok(r.clone());
    }
    let cwd = std::env::current_dir()?;
    for d in cwd.ancestors() {
        if d.join("pipeline").is_dir() && d.join("data").is_dir() {
            return Ok(d.to_path_buf());
        }
    }
    Ok(cwd)
}

fn load(cli: &Cli, reg: &[Box<dyn matpipe::pipeline::Stage>]) -> anyhow::Result<Scene> {
    let root = find_root(&cli.root)?;
    let file = match &cli.scene {
        Some(s) => s.clone(),
        None => root.join(DEFAULT_SCENE),
    };
    if !file.exists() {
        bail!("scene file {} not found (give one with --scene FILE)", file.display());
    }
    let names: Vec<&str> = reg.iter().map(|s| s.name()).collect();
    Ok(Scene::load(&file, &root, &names)?)
}

pub fn dispatch(cli: &Cli) -> anyhow::Result<ExitCode> {
    let reg = registry();
    let scene = load(cli, &reg)?;
    let mut engine = Engine::new(scene, &reg)?;
    engine.quiet = cli.quiet;
    match &cli.cmd {
        Cmd::Run { stages, force, dry_run, threads } => {
            let targets = if stages.is_empty() || (stages.len() == 1 && stages[0] == "all") {
                None
            } else {
                Some(stages.clone())
            };
            let opts = RunOptions { targets, force: *force, dry_run: *dry_run, threads: *threads, only_targets: false };
            println!("scene {} ({})", engine.scene.name, engine.scene.file.display());
            let s = engine.run(&opts)?;
            finish(&engine, &s, *dry_run)
        }
        Cmd::Status => {
            println!("build: {}", matpipe::pipeline::build_id());
            for (name, reasons) in engine.status()? {
                if reasons.is_empty() {
                    println!("{name:10} fresh");
                } else {
                    let why = reasons.iter().map(|r| r.to_string()).collect::<Vec<_>>().join("; ");
                    println!("{name:10} stale: {why}");
                }
            }
            Ok(ExitCode::SUCCESS)
        }
        Cmd::Dag { dot } => {
            if *dot {
                print!("{}", engine.dag_dot()?);
            } else {
                for l in engine.dag_lines()? {
                    println!("{l}");
                }
            }
            Ok(ExitCode::SUCCESS)
        }
        Cmd::Report => {
            if !engine.scene.has_stage("report") {
                bail!("scene {} has no `report` stage in scene.stages", engine.scene.file.display());
            }
            let opts = RunOptions { targets: Some(vec!["report".into()]), force: true, dry_run: false, threads: None, only_targets: true };
            let s = engine.run_only(&opts).context("building the report")?;
            finish(&engine, &s, false)
        }
        _ => unreachable!(),
    }
}

fn finish(engine: &Engine<'_>, s: &matpipe::pipeline::Summary, dry: bool) -> anyhow::Result<ExitCode> {
    let ran = s.ran();
    if dry {
        let n = s.stages.iter().filter(|(_, o)| matches!(o, Outcome::WouldRun(_))).count();
        println!("dry run: {n} stage(s) would run, nothing done");
    } else if ran.is_empty() && !s.failed() {
        println!("nothing to do: every stage is fresh");
    } else {
        println!("ran: {}", if ran.is_empty() { "none".into() } else { ran.join(", ") });
    }
    let rep = engine.reports_dir.join("index.html");
    if !dry && rep.exists() {
        println!("report: {}", display_rel(&rep, &engine.scene.root));
    }
    if s.failed() {
        eprintln!("error: some stages failed or were blocked (see above)");
        return Ok(ExitCode::FAILURE);
    }
    Ok(ExitCode::SUCCESS)
}

fn display_rel(p: &Path, root: &Path) -> String {
    p.strip_prefix(root).unwrap_or(p).display().to_string()
}
