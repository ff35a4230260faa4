//! `matpipe dem analytic|stiffness`: cubic bond-stiffness model commands.

use std::process::ExitCode;

use clap::Subcommand;

#[derive(Subcommand, Debug)]
pub enum Command {}

pub fn run(cmd: &Command) -> anyhow::Result<ExitCode> {
    match *cmd {}
}
