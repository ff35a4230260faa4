//! The pipeline engine: dependency order, freshness, atomic commits, failure isolation.
//!
//! For each stage of the scene, in dependency order:
//! 1. if an upstream stage failed or is blocked, the stage is *blocked*;
//! 2. otherwise its freshness is checked against `manifest.json` (see
//!    [`super::manifest`]); a fresh stage is skipped with the reason;
//! 3. a stale stage runs in a rayon pool of the scene's thread count, writing into a
//!    staging folder `runs/<scene>/.staging-<stage>-<pid>`; on success its outputs are
//!    hashed, the manifest is written and the folder replaces the old outputs by
//!    rename; on error or panic the staging folder is removed and the previous good
//!    outputs stay untouched.
//!
//! A lock file `runs/<scene>/.lock` keeps two runs of one scene apart; staging
//! folders left by a killed run are removed by the next run.

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::{Path, PathBuf};
use std::time::Instant;

use super::manifest::{self, diff_keys, Manifest, Reason, MANIFEST};
use super::scene::Scene;
use super::stage::{Configured, ReportContext, RunContext, Stage};
use crate::error::{Error, Result};
use crate::io;
use crate::report::{Section, StageTiming};

/// Crate version recorded in manifests.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// This build's code id: blake3 over the sources that affect results (`src/`,
/// `Cargo.toml`, `Cargo.lock`, included data files; see `build.rs`). Recorded in every
/// manifest; a stage whose manifest records another id is stale ("code changed").
pub const CODE_ID: &str = env!("MATPIPE_CODE_ID");

/// Git revision of this build (`unknown` without git, `-dirty` when a hashed source
/// differed from the commit). Recorded for information; freshness ignores it.
pub const GIT_REV: &str = env!("MATPIPE_GIT_REV");

/// One line naming this build: version, short code id, git revision.
pub fn build_id() -> String {
    format!("matpipe {VERSION}, code {}, git {GIT_REV}", manifest::short(CODE_ID))
}

/// What to run.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Stages named on the command line (`None` = all of the scene).
    pub targets: Option<Vec<String>>,
    /// Rerun the targets even when fresh.
    pub force: bool,
    /// Print the plan only.
    pub dry_run: bool,
    /// Override the scene's thread count.
    pub threads: Option<usize>,
    /// Run only the targets, not their stale upstream stages.
    pub only_targets: bool,
}

/// The outcome for one stage.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// Ran now and succeeded.
    Ran { reasons: Vec<Reason>, wall_s: f64 },
    /// Fresh: skipped.
    Fresh,
    /// Dry run: would run for these reasons.
    WouldRun(Vec<Reason>),
    /// Failed with this message; previous outputs kept.
    Failed(String),
    /// Not run because an upstream stage failed or is blocked.
    Blocked(String),
}

/// Result of [`Engine::run`].
#[derive(Debug, Clone, Default)]
pub struct Summary {
    /// Stage → outcome, in execution order.
    pub stages: Vec<(String, Outcome)>,
}

impl Summary {
    /// Did any stage fail or get blocked?
    pub fn failed(&self) -> bool {
        self.stages.iter().any(|(_, o)| matches!(o, Outcome::Failed(_) | Outcome::Blocked(_)))
    }
    /// Outcome of a stage.
    pub fn outcome(&self, stage: &str) -> Option<&Outcome> {
        self.stages.iter().find(|(s, _)| s == stage).map(|(_, o)| o)
    }
    /// Names of the stages that ran now.
    pub fn ran(&self) -> Vec<&str> {
        self.stages
            .iter()
            .filter(|(_, o)| matches!(o, Outcome::Ran { .. }))
            .map(|(s, _)| s.as_str())
            .collect()
    }
}

/// The engine for one scene.
pub struct Engine<'r> {
    /// The scene.
    pub scene: Scene,
    /// The stage registry.
    pub registry: &'r [Box<dyn Stage>],
    /// `runs/<scene>/`.
    pub runs_dir: PathBuf,
    /// `reports/<scene>/`.
    pub reports_dir: PathBuf,
    /// Suppress progress output.
    pub quiet: bool,
}

impl<'r> Engine<'r> {
    /// Build the engine; checks that required upstream stages are in the scene.
    pub fn new(scene: Scene, registry: &'r [Box<dyn Stage>]) -> Result<Self> {
        let runs_dir = scene.root.join("runs").join(&scene.name);
        let reports_dir = scene.root.join("reports").join(&scene.name);
        let e = Engine { scene, registry, runs_dir, reports_dir, quiet: false };
        for s in &e.scene.meta.stages {
            let st = e.stage(s)?;
            for d in st.deps() {
                if d.required && !e.scene.has_stage(d.stage) {
                    return Err(e.scene.error(
                        "scene.stages",
                        format!("stage `{s}` needs stage `{}`; add it to scene.stages", d.stage),
                    ));
                }
            }
        }
        e.order()?;
        Ok(e)
    }

    fn is_report_stage(&self, name: &str) -> bool {
        self.stage(name).map(|s| s.is_report()).unwrap_or(false)
    }

    fn stage(&self, name: &str) -> Result<&dyn Stage> {
        self.registry
            .iter()
            .find(|s| s.name() == name)
            .map(|b| b.as_ref())
            .ok_or_else(|| Error::stage(name, "no such stage"))
    }

    /// Upstream stages of `name` that are in the scene (report: every other stage).
    pub fn upstream_of(&self, name: &str) -> Result<Vec<&'static str>> {
        let st = self.stage(name)?;
        if st.is_report() {
            return Ok(self
                .order()?
                .into_iter()
                .filter(|s| *s != name && !self.stage(s).map(|x| x.is_report()).unwrap_or(false))
                .collect());
        }
        Ok(st.deps().iter().map(|d| d.stage).filter(|d| self.scene.has_stage(d)).collect())
    }

    /// The scene's stages in dependency order (ties broken by registry order; report last).
    pub fn order(&self) -> Result<Vec<&'static str>> {
        let names: Vec<&'static str> = self
            .registry
            .iter()
            .map(|s| s.name())
            .filter(|n| self.scene.has_stage(n))
            .collect();
        let mut done: Vec<&'static str> = Vec::new();
        let mut left: Vec<&'static str> = names.iter().copied().filter(|n| !self.is_report_stage(n)).collect();
        while !left.is_empty() {
            let pos = left.iter().position(|n| {
                self.stage(n)
                    .map(|s| s.deps())
                    .unwrap_or(&[])
                    .iter()
                    .filter(|d| self.scene.has_stage(d.stage))
                    .all(|d| done.contains(&d.stage))
            });
            match pos {
                Some(i) => done.push(left.remove(i)),
                None => {
                    return Err(self.scene.error(
                        "scene.stages",
                        format!("stage dependencies form a cycle among: {}", left.join(", ")),
                    ))
                }
            }
        }
        done.extend(names.iter().copied().filter(|n| self.is_report_stage(n)));
        Ok(done)
    }

    /// Output folder of a stage.
    pub fn stage_dir(&self, name: &str) -> PathBuf {
        self.runs_dir.join(name)
    }

    fn input_key(&self, p: &Path) -> String {
        p.strip_prefix(&self.scene.root).unwrap_or(p).to_string_lossy().replace('\\', "/")
    }

    fn input_hashes(&self, cfg: &Configured) -> Result<BTreeMap<String, String>> {
        let mut m = BTreeMap::new();
        for p in &cfg.inputs {
            m.insert(self.input_key(p), io::hash_file(p)?);
        }
        Ok(m)
    }

    /// Why `name` would run now (empty = fresh). `upstream_digest` gives the current
    /// outputs digest of each upstream stage (`None` = it will rerun / has no outputs).
    fn staleness(
        &self,
        name: &str,
        cfg: &Configured,
        upstream_digest: &BTreeMap<String, Option<String>>,
    ) -> Result<Vec<Reason>> {
        let dir = self.stage_dir(name);
        let Some(m) = Manifest::read(&dir) else {
            return Ok(vec![Reason::NoPreviousRun]);
        };
        let mut r = Vec::new();
        if m.matpipe_version != VERSION {
            r.push(Reason::VersionChanged { from: m.matpipe_version.clone(), to: VERSION.into() });
        }
        if m.code_id.as_deref() != Some(CODE_ID) {
            let from = m.code_id.clone().map(|id| (id, m.git_rev.clone().unwrap_or_else(|| "unknown".into())));
            r.push(Reason::CodeChanged { from, to: CODE_ID.into() });
        }
        if m.params_hash != manifest::params_hash(&cfg.params) {
            r.push(Reason::ParamChanged(diff_keys(&m.params, &cfg.params)));
        }
        let now = self.input_hashes(cfg)?;
        for (k, h) in &now {
            match m.inputs.get(k) {
                None => r.push(Reason::InputAdded(k.clone())),
                Some(old) if old != h => r.push(Reason::InputChanged(k.clone())),
                _ => {}
            }
        }
        for k in m.inputs.keys() {
            if !now.contains_key(k) {
                r.push(Reason::InputRemoved(k.clone()));
            }
        }
        let ups: BTreeSet<&String> = upstream_digest.keys().collect();
        let recorded: BTreeSet<&String> = m.upstream.keys().collect();
        if ups != recorded {
            r.push(Reason::UpstreamSetChanged);
        }
        for (u, d) in upstream_digest {
            match d {
                None => r.push(Reason::UpstreamWillRun(u.clone())),
                Some(d) if m.upstream.get(u) != Some(d) => r.push(Reason::UpstreamChanged(u.clone())),
                _ => {}
            }
        }
        for (rel, h) in &m.outputs {
            let p = dir.join(rel);
            if !p.exists() {
                r.push(Reason::OutputMissing(rel.clone()));
            } else if io::hash_file(&p)? != *h {
                r.push(Reason::OutputModified(rel.clone()));
            }
        }
        Ok(r)
    }

    /// Configure every scene stage (all scene errors surface before anything runs).
    pub fn configure_all(&self) -> Result<BTreeMap<&'static str, Configured>> {
        let mut m = BTreeMap::new();
        for n in self.order()? {
            m.insert(n, self.stage(n)?.configure(&self.scene)?);
        }
        Ok(m)
    }

    fn selection(&self, targets: &Option<Vec<String>>, only: bool) -> Result<BTreeSet<&'static str>> {
        let order = self.order()?;
        let Some(t) = targets else {
            return Ok(order.into_iter().collect());
        };
        let mut sel = BTreeSet::new();
        let mut stack: Vec<&'static str> = Vec::new();
        for name in t {
            let n = crate::names::resolve("stage", name, &order).map_err(|e| {
                Error::stage(name, format!("{e} (not in scene {})", self.scene.file.display()))
            })?;
            stack.push(n);
        }
        while let Some(n) = stack.pop() {
            if sel.insert(n) && !only {
                stack.extend(self.upstream_of(n)?);
            }
        }
        Ok(sel)
    }

    fn lock(&self) -> Result<LockGuard> {
        fs::create_dir_all(&self.runs_dir).map_err(|e| Error::io(&self.runs_dir, e))?;
        let p = self.runs_dir.join(".lock");
        if let Ok(s) = fs::read_to_string(&p) {
            let pid: u32 = s.trim().parse().unwrap_or(0);
            let alive = pid != 0 && pid != std::process::id() && Path::new(&format!("/proc/{pid}")).exists();
            if alive {
                return Err(Error::stage(
                    "pipeline",
                    format!("another matpipe run (pid {pid}) holds {}; wait for it or remove the file", p.display()),
                ));
            }
        }
        io::atomic_write(&p, std::process::id().to_string().as_bytes())?;
        // Staging folders of a killed run: remove.
        if let Ok(rd) = fs::read_dir(&self.runs_dir) {
            for e in rd.flatten() {
                let n = e.file_name().to_string_lossy().into_owned();
                if n.starts_with(".staging-") || n.starts_with(".old-") {
                    let _ = fs::remove_dir_all(e.path());
                }
            }
        }
        Ok(LockGuard(p))
    }

    /// Run (or plan, with `dry_run`) the pipeline.
    pub fn run(&self, opts: &RunOptions) -> Result<Summary> {
        let order = self.order()?;
        let sel = self.selection(&opts.targets, opts.only_targets)?;
        let cfgs = self.configure_all()?;
        let _lock = if opts.dry_run { None } else { Some(self.lock()?) };
        let threads = opts.threads.unwrap_or(self.scene.meta.threads);
        let threads = if threads == 0 {
            std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1)
        } else {
            threads
        };
        let forced: BTreeSet<&str> = if !opts.force {
            BTreeSet::new()
        } else {
            match &opts.targets {
                None => sel.iter().copied().collect(),
                Some(t) => t.iter().map(|s| s.as_str()).collect(),
            }
        };

        let mut summary = Summary::default();
        // Current outputs digest per stage (None: will run in a dry run / missing).
        let mut digests: BTreeMap<&'static str, Option<String>> = BTreeMap::new();
        for name in order {
            let ups = self.upstream_of(name)?;
            if !sel.contains(name) {
                // Not selected: its current outputs stand as they are.
                digests.insert(name, Manifest::read(&self.stage_dir(name)).map(|m| m.outputs_digest));
                continue;
            }
            let st = self.stage(name)?;
            let cfg = &cfgs[name];
            let bad_up = ups.iter().find(|u| {
                matches!(summary.outcome(u), Some(Outcome::Failed(_)) | Some(Outcome::Blocked(_)))
            });
            if let Some(u) = bad_up {
                let msg = format!("upstream `{u}` did not complete");
                self.say(&format!("{name:10} blocked: {msg}"));
                summary.stages.push((name.to_string(), Outcome::Blocked(msg)));
                digests.insert(name, None);
                continue;
            }
            let mut up_digest = BTreeMap::new();
            for u in &ups {
                let d = match digests.get(u) {
                    Some(d) => d.clone(),
                    None => Manifest::read(&self.stage_dir(u)).map(|m| m.outputs_digest),
                };
                up_digest.insert(u.to_string(), d);
            }
            let mut reasons = self.staleness(name, cfg, &up_digest)?;
            if forced.contains(name) {
                reasons.insert(0, Reason::Forced);
            }
            if reasons.is_empty() {
                self.say(&format!("{name:10} fresh, skipped (inputs, parameters and upstream unchanged)"));
                summary.stages.push((name.to_string(), Outcome::Fresh));
                digests.insert(name, Manifest::read(&self.stage_dir(name)).map(|m| m.outputs_digest));
                continue;
            }
            let why = reasons.iter().map(|r| r.to_string()).collect::<Vec<_>>().join("; ");
            if opts.dry_run {
                self.say(&format!("{name:10} would run: {why}"));
                summary.stages.push((name.to_string(), Outcome::WouldRun(reasons)));
                digests.insert(name, None);
                continue;
            }
            self.say(&format!("{name:10} runs: {why}"));
            let up_known: BTreeMap<String, String> =
                up_digest.into_iter().map(|(k, v)| (k, v.unwrap_or_default())).collect();
            match self.execute(st, cfg, threads, &up_known) {
                Ok(m) => {
                    self.say(&format!("{name:10} done in {:.2} s ({} threads)", m.wall_s, m.threads));
                    digests.insert(name, Some(m.outputs_digest.clone()));
                    summary.stages.push((name.to_string(), Outcome::Ran { reasons, wall_s: m.wall_s }));
                }
                Err(e) => {
                    let msg = e.to_string();
                    self.say(&format!("{name:10} FAILED: {msg}\n{:10} previous outputs (if any) kept; dependent stages blocked", ""));
                    digests.insert(name, None);
                    summary.stages.push((name.to_string(), Outcome::Failed(msg)));
                }
            }
            if st.is_report() && matches!(summary.outcome(name), Some(Outcome::Ran { .. })) {
                self.publish_report()?;
            }
        }
        // A fresh report whose published copy went missing: publish again.
        if !opts.dry_run {
            if let Some((n, Outcome::Fresh)) = summary.stages.iter().find(|(n, _)| self.stage(n).map(|s| s.is_report()).unwrap_or(false)) {
                let _ = n;
                self.publish_report()?;
            }
        }
        Ok(summary)
    }

    /// Run only the targets (their upstream outputs are used as they are).
    pub fn run_only(&self, opts: &RunOptions) -> Result<Summary> {
        let mut o = opts.clone();
        o.only_targets = true;
        self.run(&o)
    }

    fn say(&self, s: &str) {
        if !self.quiet {
            println!("{s}");
        }
    }

    fn execute(
        &self,
        st: &dyn Stage,
        cfg: &Configured,
        threads: usize,
        upstream_digests: &BTreeMap<String, String>,
    ) -> Result<Manifest> {
        let name = st.name();
        let staging = self.runs_dir.join(format!(".staging-{name}-{}", std::process::id()));
        if staging.exists() {
            fs::remove_dir_all(&staging).map_err(|e| Error::io(&staging, e))?;
        }
        fs::create_dir_all(&staging).map_err(|e| Error::io(&staging, e))?;
        let upstream: BTreeMap<&'static str, PathBuf> =
            self.upstream_of(name)?.into_iter().map(|u| (u, self.stage_dir(u))).collect();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| Error::stage(name, format!("cannot build thread pool: {e}")))?;
        let t0 = Instant::now();
        let result = {
            let mut ctx = RunContext {
                stage: name,
                out_dir: staging.clone(),
                upstream,
                previous: Some(self.stage_dir(name)).filter(|d| d.is_dir()),
                scene: &self.scene,
                threads,
                seed: self.scene.meta.seed,
                quiet: self.quiet,
            };
            let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                pool.install(|| {
                    if st.is_report() {
                        self.run_report(st, cfg, &mut ctx)
                    } else {
                        st.run(cfg, &mut ctx)
                    }
                })
            }));
            match r {
                Ok(r) => r,
                Err(p) => {
                    let msg = p
                        .downcast_ref::<String>()
                        .cloned()
                        .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                        .unwrap_or_else(|| "panic".into());
                    Err(Error::stage(name, format!("internal error (panic): {msg}")))
                }
            }
        };
        let wall_s = t0.elapsed().as_secs_f64();
        if let Err(e) = result {
            let _ = fs::remove_dir_all(&staging);
            return Err(e);
        }
        let outputs = manifest::hash_outputs(&staging)?;
        let m = Manifest {
            stage: name.to_string(),
            matpipe_version: VERSION.into(),
            code_id: Some(CODE_ID.into()),
            git_rev: Some(GIT_REV.into()),
            params: cfg.params.clone(),
            params_hash: manifest::params_hash(&cfg.params),
            inputs: self.input_hashes(cfg)?,
            upstream: upstream_digests.clone(),
            outputs_digest: manifest::outputs_digest(&outputs),
            outputs,
            wall_s,
            threads,
            finished_unix_s: std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map(|d| d.as_secs())
                .unwrap_or(0),
        };
        io::write_json(&staging.join(MANIFEST), &m)?;
        // Swap into place: old → .old-*, staging → final, remove old.
        let fin = self.stage_dir(name);
        let old = self.runs_dir.join(format!(".old-{name}-{}", std::process::id()));
        if fin.exists() {
            fs::rename(&fin, &old).map_err(|e| Error::io(&fin, e))?;
        }
        fs::rename(&staging, &fin).map_err(|e| Error::io(&fin, e))?;
        if old.exists() {
            let _ = fs::remove_dir_all(&old);
        }
        Ok(m)
    }

    /// Gather the sections and timings for the report stage, then let it render.
    fn run_report(&self, st: &dyn Stage, cfg: &Configured, ctx: &mut RunContext<'_>) -> Result<()> {
        let (sections, timings) = self.collect_sections()?;
        crate::report::render(&self.scene, &sections, &timings, cfg, &ctx.out_dir)?;
        let _ = st;
        Ok(())
    }

    /// Report sections of every scene stage that has outputs, and the stage timings.
    pub fn collect_sections(&self) -> Result<(Vec<Section>, Vec<StageTiming>)> {
        let mut sections = Vec::new();
        let mut timings = Vec::new();
        for name in self.order()? {
            let st = self.stage(name)?;
            if st.is_report() {
                continue;
            }
            let dir = self.stage_dir(name);
            let Some(m) = Manifest::read(&dir) else { continue };
            timings.push(StageTiming { stage: name.to_string(), wall_s: m.wall_s, threads: m.threads });
            let mut blocks = vec![crate::report::Block::Text(crate::report::upstream_line(st.deps(), &self.scene))];
            match st.report(&ReportContext { out_dir: &dir, scene: &self.scene }) {
                Ok(b) => blocks.extend(b),
                Err(e) => blocks.push(crate::report::Block::Warning(format!("could not build this section: {e}"))),
            }
            sections.push(Section { stage: name.to_string(), title: st.summary().to_string(), blocks, dir });
        }
        Ok((sections, timings))
    }

    /// Copy `runs/<scene>/report/*` to `reports/<scene>/`, each file atomically, in an
    /// order that keeps the published report whole at every moment: first the figures
    /// (`img/`), then `report.md`, then `index.html`, and only then the figures of an
    /// earlier publish that the new documents no longer link are removed. A reader sees
    /// the old documents with their figures or the new ones with theirs.
    pub fn publish_report(&self) -> Result<()> {
        let Some(rep) = self.order()?.into_iter().find(|n| self.stage(n).map(|s| s.is_report()).unwrap_or(false)) else {
            return Ok(());
        };
        let src = self.stage_dir(rep);
        let mut ordered: Vec<PathBuf> = io::list_files(&src)?.into_iter().filter(|r| r.to_string_lossy() != MANIFEST).collect();
        let rank = |r: &Path| match r.to_string_lossy().as_ref() {
            "index.html" => 2,
            "report.md" => 1,
            _ => 0,
        };
        ordered.sort_by_key(|r| rank(r));
        for rel in &ordered {
            let from = src.join(rel);
            let to = self.reports_dir.join(rel);
            let bytes = fs::read(&from).map_err(|e| Error::io(&from, e))?;
            if fs::read(&to).ok().as_deref() != Some(bytes.as_slice()) {
                io::atomic_write(&to, &bytes)?;
            }
        }
        // Figures of an earlier report that this one no longer has are removed (after the
        // new documents are in place), so `img/` holds exactly what they link.
        let img = self.reports_dir.join("img");
        if img.is_dir() {
            // An unreadable new img/ is an error, not an empty set (that would delete every figure).
            let keep: std::collections::BTreeSet<_> = io::list_files(&src.join("img"))?.into_iter().collect();
            for rel in io::list_files(&img)? {
                if !keep.contains(&rel) {
                    let f = img.join(&rel);
                    fs::remove_file(&f).map_err(|e| Error::io(&f, e))?;
                }
            }
            remove_empty_dirs(&img);
        }
        Ok(())
    }

    /// One line per scene stage: fresh, stale (with reasons) or never run.
    pub fn status(&self) -> Result<Vec<(String, Vec<Reason>)>> {
        let cfgs = self.configure_all()?;
        let mut out = Vec::new();
        let mut digests: BTreeMap<&'static str, Option<String>> = BTreeMap::new();
        for name in self.order()? {
            let mut up = BTreeMap::new();
            for u in self.upstream_of(name)? {
                up.insert(u.to_string(), digests.get(u).cloned().flatten());
            }
            let r = self.staleness(name, &cfgs[name], &up)?;
            digests.insert(
                name,
                if r.is_empty() { Manifest::read(&self.stage_dir(name)).map(|m| m.outputs_digest) } else { None },
            );
            out.push((name.to_string(), r));
        }
        Ok(out)
    }

    /// The DAG as text lines: `stage  <- upstream...   summary`.
    pub fn dag_lines(&self) -> Result<Vec<String>> {
        let mut v = Vec::new();
        for name in self.order()? {
            let st = self.stage(name)?;
            let ups = self.upstream_of(name)?;
            let deps = if ups.is_empty() { "(source)".to_string() } else { format!("<- {}", ups.join(", ")) };
            v.push(format!("{name:10} {deps:40} {}", st.summary()));
        }
        Ok(v)
    }

    /// Graphviz DOT of the DAG.
    pub fn dag_dot(&self) -> Result<String> {
        let mut s = format!("digraph \"{}\" {{\n  rankdir=LR;\n", self.scene.name);
        for name in self.order()? {
            s.push_str(&format!("  \"{name}\";\n"));
            for u in self.upstream_of(name)? {
                s.push_str(&format!("  \"{u}\" -> \"{name}\";\n"));
            }
        }
        s.push_str("}\n");
        Ok(s)
    }
}

/// Remove the empty folders below `dir` (not `dir` itself); best effort.
fn remove_empty_dirs(dir: &Path) {
    if let Ok(rd) = fs::read_dir(dir) {
        for e in rd.flatten() {
            let p = e.path();
            if e.file_type().map(|t| t.is_dir()).unwrap_or(false) {
                remove_empty_dirs(&p);
                let _ = fs::remove_dir(&p); // fails, harmlessly, when not empty
            }
        }
    }
}

struct LockGuard(PathBuf);
impl Drop for LockGuard {
    fn drop(&mut self) {
        let _ = fs::remove_file(&self.0);
    }
}
