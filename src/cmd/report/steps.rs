//! The report's steps as commands: each typed step input
//! ([`crate::report::steps::StepInput`]) becomes the arguments its command line parses
//! to (the command's clap defaults, then the input's values), and runs that command
//! in this process for its typed result. In `cmd/` because it names every step
//! command's `Args`. One file per step, as `src/report/steps/`: its input -> its
//! command's `Args` ([`command_of`]), its command's finished run -> the step's
//! typed result ([`dispatch`]).

mod chassis;
mod compare_models;
mod fit_dynamics;
mod fit_masses;
mod fit_sensors;
mod payload;
mod pile;
mod scale_test;
mod validate;

use std::path::PathBuf;

use anyhow::bail;
use clap::ValueEnum;

use crate::cli::{Cli, Command, Global};
use crate::model::ModelKind;
use crate::report::steps::{StepInput, StepResult};

/// An input's optional path.
fn path(p: &Option<String>) -> Option<PathBuf> {
    p.as_ref().map(PathBuf::from)
}

/// An input's `model` as `--model` parses it, else the command's `default`.
fn model(m: &Option<String>, default: ModelKind) -> anyhow::Result<ModelKind> {
    match m {
        None => Ok(default),
        Some(s) => ModelKind::from_str(s, false)
            .map_err(|_| anyhow::anyhow!("model {s:?}: expected analytical or numerical")),
    }
}

/// The command a typed step input runs: the same arguments its command line parses
/// to (checked by a test), JSON on stdout (`--format json`), warnings only.
pub fn command_of(input: &StepInput) -> anyhow::Result<Cli> {
    let (machine, command) = match input {
        StepInput::FitSensors(f) => (&f.machine, Command::FitSensors(fit_sensors::args(f)?)),
        StepInput::Validate(v) => (&v.machine, Command::Validate(validate::args(v)?)),
        StepInput::FitMasses(f) => (&f.machine, Command::FitMasses(fit_masses::args(f)?)),
        StepInput::ScaleTest(st) => (&st.machine, Command::ScaleTest(scale_test::args(st)?)),
        StepInput::Payload(p) => (&p.log.machine, Command::Payload(payload::args(p)?)),
        StepInput::FitDynamics(f) => (&f.machine, Command::FitDynamics(fit_dynamics::args(f)?)),
        StepInput::Chassis(c) => (&c.log.machine, Command::Chassis(chassis::args(c)?)),
        StepInput::CompareModels(c) => {
            (&c.machine, Command::CompareModels(compare_models::args(c)?))
        }
        StepInput::Pile(p) => (&p.machine, Command::Pile(pile::args(p)?)),
    };
    Ok(Cli {
        global: Global {
            machine: path(machine),
            quiet: true,
        },
        command,
    })
}

/// Runs a step's command; its exit status and typed result.
pub fn dispatch(cli: &Cli) -> anyhow::Result<(u8, StepResult)> {
    let g = &cli.global;
    match &cli.command {
        Command::FitSensors(a) => fit_sensors::run(a, g),
        Command::Validate(a) => validate::run(a, g),
        Command::FitMasses(a) => fit_masses::run(a, g),
        Command::ScaleTest(a) => scale_test::run(a, g),
        Command::Payload(a) => payload::run(a, g),
        Command::FitDynamics(a) => fit_dynamics::run(a, g),
        Command::CompareModels(a) => compare_models::run(a, g),
        Command::Pile(a) => pile::run(a, g),
        Command::Chassis(a) => chassis::run(a, g),
        other => bail!("{other:?} is not a report step"),
    }
}
