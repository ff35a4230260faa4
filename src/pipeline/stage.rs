//! The [`Stage`] trait: what every pipeline stage declares and does.
//!
//! A stage is configured from its scene table ([`Stage::configure`]: checks the keys,
//! resolves input files, returns *normalised* parameters — defaults filled in, a
//! canonical JSON form — so that reformatting a scene changes nothing), runs into a
//! fresh staging folder ([`Stage::run`]), and contributes a report section read back
//! from its outputs ([`Stage::report`]), so the report works equally for stages that
//! ran now and stages that were fresh.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Duration;

use indicatif::{ProgressBar, ProgressStyle};

use super::scene::Scene;
use crate::error::Result;
use crate::report::Block;

/// A dependency on another stage's outputs.
#[derive(Debug, Clone, Copy)]
pub struct Dep {
    /// Upstream stage name.
    pub stage: &'static str,
    /// If `true` the scene must list the upstream stage; if `false` the upstream is
    /// used only when the scene lists it (e.g. tensile uses micro's Taylor factor
    /// when there is a map, else 3.06).
    pub required: bool,
}

/// What [`Stage::configure`] returns.
#[derive(Debug, Clone)]
pub struct Configured {
    /// Normalised parameters: hashed for the cache, handed back to [`Stage::run`].
    pub params: serde_json::Value,
    /// Input files read by the stage (absolute), hashed for the cache.
    pub inputs: Vec<PathBuf>,
}

/// Everything a running stage may use.
pub struct RunContext<'a> {
    /// Stage name.
    pub stage: &'static str,
    /// Staging folder: write every output here; the engine moves it into place
    /// atomically when `run` returns `Ok`.
    pub out_dir: PathBuf,
    /// Output folders of the upstream stages present in the scene.
    pub upstream: BTreeMap<&'static str, PathBuf>,
    /// This stage's last committed output folder, if any (read only). A stage may
    /// reuse an expensive result from it when the result's own content key (a hash of
    /// everything it depends on) matches; the engine never copies anything forward.
    pub previous: Option<PathBuf>,
    /// The scene.
    pub scene: &'a Scene,
    /// Worker threads of the pool the stage runs in.
    pub threads: usize,
    /// Master seed from the scene.
    pub seed: u64,
    /// No progress bars or notes (tests).
    pub quiet: bool,
}

impl RunContext<'_> {
    /// Output folder of upstream stage `name`, if the scene has it.
    pub fn upstream_dir(&self, name: &str) -> Option<&Path> {
        self.upstream.get(name).map(|p| p.as_path())
    }

    /// A progress bar of `len` steps (hidden when quiet or not on a terminal).
    pub fn progress(&self, len: u64, msg: &str) -> ProgressBar {
        if self.quiet {
            return ProgressBar::hidden();
        }
        let pb = ProgressBar::new(len);
        pb.set_style(
            ProgressStyle::with_template("  {msg:30} [{bar:30}] {pos}/{len} {elapsed_precise} eta {eta}")
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
        );
        pb.set_message(format!("{}: {msg}", self.stage));
        pb.enable_steady_tick(Duration::from_millis(200));
        pb
    }

    /// A one-line note to the user (stdout), e.g. "xcheck: LAMMPS not found, ...".
    pub fn note(&self, msg: &str) {
        if !self.quiet {
            println!("  {}: {msg}", self.stage);
        }
    }
}

/// What the report asks of a stage.
pub struct ReportContext<'a> {
    /// The stage's final output folder.
    pub out_dir: &'a Path,
    /// The scene.
    pub scene: &'a Scene,
}

/// A pipeline stage.
pub trait Stage: Send + Sync {
    /// Unique name (also the scene table and the CLI subcommand).
    fn name(&self) -> &'static str;
    /// One-line description for `matpipe dag` and the README.
    fn summary(&self) -> &'static str;
    /// Upstream stages.
    fn deps(&self) -> &'static [Dep];
    /// Check the scene table and return normalised parameters and input files.
    fn configure(&self, scene: &Scene) -> Result<Configured>;
    /// Compute: read inputs and upstream outputs, write outputs into `ctx.out_dir`.
    fn run(&self, cfg: &Configured, ctx: &mut RunContext<'_>) -> Result<()>;
    /// The stage's report section, built from its outputs. Images are given as paths
    /// inside `ctx.out_dir`.
    fn report(&self, ctx: &ReportContext<'_>) -> Result<Vec<Block>>;
    /// `true` for stages whose output is the report itself (run last, see everything).
    fn is_report(&self) -> bool {
        false
    }
}

/// Normalise parameters: serialise a parsed (defaults-filled) parameter struct to
/// canonical JSON (object keys sorted).
pub fn normalise<T: serde::Serialize>(params: &T) -> serde_json::Value {
    // serde_json's Map is a BTreeMap (no `preserve_order`), so keys come out sorted.
    serde_json::to_value(params).unwrap_or(serde_json::Value::Null)
}
