//! `matpipe calibrate ...`: direct commands of the calibrate stage.

use std::process::ExitCode;

use clap::Subcommand;

#[derive(Subcommand, Debug)]
pub enum Command {}

pub fn run(cmd: &Command) -> anyhow::Result<ExitCode> {
    match *cmd {}
}
