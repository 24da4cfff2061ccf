//! Not built yet: the issue that delivers this command replaces this file.
use std::process::ExitCode;

use crate::cli::Global;

#[derive(Debug, clap::Args)]
pub struct Args {}

pub fn run(_args: &Args, _g: &Global) -> anyhow::Result<ExitCode> {
    anyhow::bail!("this command is not built yet")
}
