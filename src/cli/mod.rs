//! Command-line interface (the binary edge: anyhow errors, exit codes).
//!
//! `matpipe run|status|dag|report` drive the pipeline on a scene; one subcommand per
//! stage (`matpipe elastic ...`, `matpipe dem ...`) offers the stage's computations
//! directly, without a scene, with `--json` for machine-readable output.

mod calibrate;
mod dem;
mod dem_anisotropy;
mod dem_polycrystal;
mod dem_tensile;
mod elastic;
mod micro;
mod pipeline;
mod tensile;
mod xcheck;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// `matpipe --version`: the crate version, the build's code id (the source hash stage
/// manifests are keyed on, see build.rs) and its git revision.
const VERSION_LINE: &str =
    concat!(env!("CARGO_PKG_VERSION"), " (code ", env!("MATPIPE_CODE_ID_SHORT"), ", git ", env!("MATPIPE_GIT_REV"), ")");

/// matpipe: ab-initio and laboratory inputs → a calibrated, validated DEM model.
#[derive(Parser, Debug)]
#[command(name = "matpipe", version = VERSION_LINE, about, long_about = None)]
pub struct Cli {
    /// Scene file (default: pipeline/nimonic75.toml under the project root).
    #[arg(long, global = true)]
    pub scene: Option<PathBuf>,
    /// Project root (default: the nearest folder upwards holding `pipeline/`).
    #[arg(long, global = true)]
    pub root: Option<PathBuf>,
    /// Less output (no progress bars).
    #[arg(short, long, global = true)]
    pub quiet: bool,
    #[command(subcommand)]
    pub cmd: Cmd,
}

#[derive(Subcommand, Debug)]
pub enum Cmd {
    /// Run the stale stages of the scene (`all`) or the named stages and their stale upstream.
    Run {
        /// `all` or stage names.
        #[arg(default_value = "all")]
        stages: Vec<String>,
        /// Rerun the named stages (all stages with `all`) even when fresh.
        #[arg(long)]
        force: bool,
        /// Print the plan (what would run and why) and do nothing.
        #[arg(long)]
        dry_run: bool,
        /// Worker threads (default: the scene's `threads`, 0 = all cores).
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Print each stage's state: fresh, stale (and why), never run.
    Status,
    /// Print the stage graph of the scene.
    Dag {
        /// Graphviz DOT instead of text.
        #[arg(long)]
        dot: bool,
    },
    /// Rebuild the report from the outputs that exist (runs no other stage).
    Report,
    /// Elastic constants: energy–strain fits, Wachtman extrapolation.
    #[command(subcommand)]
    Elastic(elastic::Command),
    /// Microstructure: EBSD analysis, Taylor factor, tessellation.
    #[command(subcommand)]
    Micro(micro::Command),
    /// Tensile and creep curve analysis.
    #[command(subcommand)]
    Tensile(tensile::Command),
    /// DEM calibration to target constants.
    #[command(subcommand)]
    Calibrate(calibrate::Command),
    /// The DEM engine: assemblies, benchmarks, stiffness.
    #[command(subcommand)]
    Dem(dem::Command),
    /// Cross-checks with LAMMPS and PySCF.
    #[command(subcommand)]
    Xcheck(xcheck::Command),
}

#[allow(dead_code)]
/// Print a JSON value to stdout (the `--json` convention of every direct command).
pub fn print_json(v: &serde_json::Value) -> anyhow::Result<()> {
    println!("{}", serde_json::to_string_pretty(v)?);
    Ok(())
}

pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let filter = tracing_subscriber::EnvFilter::try_from_env("MATPIPE_LOG")
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new(if cli.quiet { "error" } else { "warn" }));
    let _ = tracing_subscriber::fmt().with_env_filter(filter).with_writer(std::io::stderr).try_init();
    let r = match cli.cmd {
        Cmd::Run { .. } | Cmd::Status | Cmd::Dag { .. } | Cmd::Report => pipeline::dispatch(&cli),
        Cmd::Elastic(ref c) => elastic::run(c),
        Cmd::Micro(ref c) => micro::run(c),
        Cmd::Tensile(ref c) => tensile::run(c),
        Cmd::Calibrate(ref c) => calibrate::run(c),
        Cmd::Dem(ref c) => dem::run(c),
        Cmd::Xcheck(ref c) => xcheck::run(c),
    };
    match r {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
