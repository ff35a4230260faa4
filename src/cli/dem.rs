//! `matpipe dem ...`: direct commands of the DEM engine.

use std::process::ExitCode;

use clap::Subcommand;

use super::dem_anisotropy;

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Cubic-anisotropy commands (analytic model, stiffness tensor).
    #[command(flatten)]
    Anisotropy(dem_anisotropy::Command),
}

pub fn run(cmd: &Command) -> anyhow::Result<ExitCode> {
    match cmd {
        Command::Anisotropy(c) => dem_anisotropy::run(c),
    }
}
