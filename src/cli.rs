//! The command line: clap derive. Each subcommand's arguments live in its own
//! `cmd/<name>.rs` beside its `run`; this file only lists them and dispatches.

use std::ffi::OsString;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use crate::cmd;

/// Wheel-loader field-test logs to calibrations, validated force models and report pages.
///
/// Units: SI inside (m, kg, N, Pa, rad). On the command line and in outputs:
/// extensions in m, angles in deg, forces in N, pressures in bar, masses in kg.
/// Frames: side view, x forward (towards the bucket), z up, angles counter-clockwise
/// positive. Cylinder forces are positive when the cylinder pushes.
///
/// Exit status: 0 all done and every requested check passed; 1 everything ran but a
/// check failed its tolerance; 2 an input or step could not be processed (bad input
/// or flag, NaN/inf, a limit, unreachable pose, an output onto an input), with one
/// line on stderr naming the file, key or flag and the value.
#[derive(Debug, Parser)]
#[command(name = "loadercal", version, max_term_width = 100)]
pub struct Cli {
    #[command(flatten)]
    pub global: Global,
    #[command(subcommand)]
    pub command: Command,
}

/// Options every command takes.
#[derive(Debug, Clone, clap::Args)]
pub struct Global {
    /// Machine description (TOML, schema 1). Default: the bundled reference machine
    /// (a copy of calibrations/reference-16t.toml).
    #[arg(long, global = true, value_name = "PATH")]
    pub machine: Option<PathBuf>,
    /// No progress bars or informational messages on stderr (warnings still show).
    #[arg(long, short, global = true)]
    pub quiet: bool,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    Pose(cmd::pose::Args),
    Forces(cmd::forces::Args),
    Estimate(cmd::estimate::Args),
    Inspect(cmd::inspect::Args),
    Convert(cmd::convert::Args),
    CompareModels(cmd::compare_models::Args),
    Sweep(cmd::sweep::Args),
    Synth(cmd::synth::Args),
    SynthDynamics(cmd::synth_dynamics::Args),
    FitDynamics(cmd::fit_dynamics::Args),
    FitSensors(cmd::fit_sensors::Args),
    Validate(cmd::validate::Args),
    FitMasses(cmd::fit_masses::Args),
    ScaleTest(cmd::scale_test::Args),
    Payload(cmd::payload::Args),
    Chassis(cmd::chassis::Args),
    Pile(cmd::pile::Args),
    Report(cmd::report::Args),
    Init(cmd::init::Args),
    Batch(cmd::batch::Args),
    Fleet(cmd::fleet::Args),
}

/// Parses `args` and runs the command. `Ok` carries the exit status (0 or 1).
pub fn run<I, T>(args: I) -> anyhow::Result<ExitCode>
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let cli = match Cli::try_parse_from(args) {
        Ok(cli) => cli,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            e.print()?;
            return Ok(ExitCode::from(code));
        }
    };
    let g = &cli.global;
    match &cli.command {
        Command::Pose(a) => cmd::pose::run(a, g),
        Command::Forces(a) => cmd::forces::run(a, g),
        Command::Estimate(a) => cmd::estimate::run(a, g),
        Command::Inspect(a) => cmd::inspect::run(a, g),
        Command::Convert(a) => cmd::convert::run(a, g),
        Command::CompareModels(a) => cmd::compare_models::run(a, g).map(|f| ExitCode::from(f.exit)),
        Command::Sweep(a) => cmd::sweep::run(a, g),
        Command::Synth(a) => cmd::synth::run(a, g),
        Command::SynthDynamics(a) => cmd::synth_dynamics::run(a, g),
        Command::FitDynamics(a) => cmd::fit_dynamics::run(a, g).map(|f| ExitCode::from(f.exit)),
        Command::FitSensors(a) => cmd::fit_sensors::run(a, g).map(|f| ExitCode::from(f.exit)),
        Command::Validate(a) => cmd::validate::run(a, g).map(|f| ExitCode::from(f.exit)),
        Command::FitMasses(a) => cmd::fit_masses::run(a, g).map(|f| ExitCode::from(f.exit)),
        Command::ScaleTest(a) => cmd::scale_test::run(a, g).map(|f| ExitCode::from(f.exit)),
        Command::Payload(a) => cmd::payload::run(a, g).map(|f| ExitCode::from(f.exit)),
        Command::Chassis(a) => cmd::chassis::run(a, g).map(|f| ExitCode::from(f.exit)),
        Command::Pile(a) => cmd::pile::run(a, g).map(|f| ExitCode::from(f.exit)),
        Command::Report(a) => cmd::report::run(a, g),
        Command::Init(a) => cmd::init::run(a, g),
        Command::Batch(a) => cmd::batch::run(a, g),
        Command::Fleet(a) => cmd::fleet::run(a, g),
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn clap_definition_is_consistent() {
        use clap::CommandFactory;
        super::Cli::command().debug_assert();
    }
}
