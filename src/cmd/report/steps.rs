//! The report's steps as commands: each typed step input
//! ([`crate::report::steps::StepInput`]) becomes the arguments its command line parses
//! to (the command's clap defaults, then the input's values), and runs that command
//! in this process for its typed result. In `cmd/` because it names every step
//! command's `Args`.

use std::path::PathBuf;

use anyhow::bail;
use clap::ValueEnum;

use crate::cli::{Cli, Command, Global, args_at_defaults};
use crate::cmd;
use crate::model::ModelKind;
use crate::output::Format;
use crate::report::steps::{self, StepInput, StepResult};

fn path(p: &Option<String>) -> Option<PathBuf> {
    p.as_ref().map(PathBuf::from)
}

fn model(m: &Option<String>, default: ModelKind) -> anyhow::Result<ModelKind> {
    match m {
        None => Ok(default),
        Some(s) => ModelKind::from_str(s, false)
            .map_err(|_| anyhow::anyhow!("model {s:?}: expected analytical or numerical")),
    }
}

/// The command a typed step input runs: the same arguments its command line parses
/// to (checked by a test), JSON on stdout, warnings only.
pub fn command_of(input: &StepInput) -> anyhow::Result<Cli> {
    let (machine, command) = match input {
        StepInput::FitSensors(f) => (&f.machine, Command::FitSensors(args_fit_sensors(f)?)),
        StepInput::Validate(v) => (&v.machine, Command::Validate(args_validate(v)?)),
        StepInput::FitMasses(f) => (&f.machine, Command::FitMasses(args_fit_masses(f)?)),
        StepInput::ScaleTest(st) => (&st.machine, Command::ScaleTest(args_scale_test(st)?)),
        StepInput::Payload(p) => (&p.log.machine, Command::Payload(args_payload(p)?)),
        StepInput::FitDynamics(f) => (&f.machine, Command::FitDynamics(args_fit_dynamics(f)?)),
        StepInput::Chassis(c) => (&c.log.machine, Command::Chassis(args_chassis(c)?)),
        StepInput::CompareModels(c) => {
            (&c.machine, Command::CompareModels(args_compare_models(c)?))
        }
        StepInput::Pile(p) => (&p.machine, Command::Pile(args_pile(p)?)),
    };
    Ok(Cli {
        global: Global {
            machine: path(machine),
            quiet: true,
        },
        command,
    })
}

fn args_fit_sensors(f: &steps::FitSensorsInput) -> anyhow::Result<cmd::fit_sensors::Args> {
    let mut a: cmd::fit_sensors::Args = args_at_defaults(&["-"])?;
    a.session = f.session.clone().into();
    a.map = path(&f.map);
    a.pressure_spec = path(&f.pressure_spec);
    if let Some(d) = f.degree {
        let max = crate::calibrate::sensors::MAX_DEGREE;
        match u8::try_from(d) {
            Ok(d) if (1..=max as u8).contains(&d) => a.degree = Some(d),
            _ => bail!("degree {d}: expected 1 to {max}"),
        }
    }
    if let Some(t) = f.tape_error_mm {
        a.tape_error_mm = t;
    }
    a.sheet = f.sheet.clone();
    a.out = Some(f.out.clone().into());
    a.force = true;
    a.report_dir = Some(f.report_dir.clone().into());
    a.format = Format::Json;
    Ok(a)
}

fn args_validate(v: &steps::LogInput) -> anyhow::Result<cmd::validate::Args> {
    let mut a: cmd::validate::Args = args_at_defaults(&["-"])?;
    a.logs = vec![v.log.clone().into()];
    a.input.map = path(&v.map);
    a.input.calibration = path(&v.calibration);
    a.out = Some(v.out.clone().into());
    a.format = Format::Json;
    Ok(a)
}

fn args_fit_masses(f: &steps::FitMassesInput) -> anyhow::Result<cmd::fit_masses::Args> {
    let mut a: cmd::fit_masses::Args = args_at_defaults(&["-", "--out", "-"])?;
    a.logs = f.logs.iter().map(PathBuf::from).collect();
    a.log.map = path(&f.map);
    a.log.calibration = path(&f.calibration);
    if let Some(p) = &f.params {
        a.params = p.split(',').map(String::from).collect();
    }
    a.model = model(&f.model, a.model)?;
    if let Some(t) = f.mass_tolerance {
        a.mass_tolerance = t;
    }
    if let Some(b) = f.cog_box_m {
        a.cog_box = b;
    }
    a.out = f.out.clone().into();
    a.force = true;
    a.report_dir = Some(f.report_dir.clone().into());
    a.format = Format::Json;
    Ok(a)
}

fn args_scale_test(st: &steps::ScaleTestInput) -> anyhow::Result<cmd::scale_test::Args> {
    let mut a: cmd::scale_test::Args = args_at_defaults(&["-"])?;
    a.table = st.table.clone().into();
    a.calibration = path(&st.calibration);
    a.model = model(&st.model, a.model)?;
    a.masses.no_minor_masses = st.minor_masses == Some(false);
    a.scale_accuracy = st.scale_accuracy.clone();
    a.out = Some(st.out.clone().into());
    a.format = crate::analysis::scale::export::TableFormat::Json;
    Ok(a)
}

fn args_payload(p: &steps::PayloadInput) -> anyhow::Result<cmd::payload::Args> {
    let l = &p.log;
    let mut a: cmd::payload::Args = args_at_defaults(&["-"])?;
    a.logs = vec![l.log.clone().into()];
    a.input.map = path(&l.map);
    a.input.calibration = path(&l.calibration);
    a.model.model = model(&p.model, a.model.model)?;
    a.model.masses.no_minor_masses = p.minor_masses == Some(false);
    a.dynamics = path(&p.dynamics);
    a.out = Some(l.out.clone().into());
    a.format = Format::Json;
    Ok(a)
}

fn args_fit_dynamics(
    f: &steps::dynamics::FitDynamicsInput,
) -> anyhow::Result<cmd::fit_dynamics::Args> {
    let mut a: cmd::fit_dynamics::Args = args_at_defaults(&["-", "--out", "-"])?;
    a.table = f.table.clone().into();
    a.model = model(&f.model, a.model)?;
    a.out = f.out.clone().into();
    a.force = true;
    a.report_dir = Some(f.report_dir.clone().into());
    a.format = Format::Json;
    Ok(a)
}

fn args_chassis(c: &steps::ChassisInput) -> anyhow::Result<cmd::chassis::Args> {
    let l = &c.log;
    let mut a: cmd::chassis::Args = args_at_defaults(&["-"])?;
    a.log = l.log.clone().into();
    a.input.map = path(&l.map);
    a.input.calibration = path(&l.calibration);
    a.model.model = model(&c.model, a.model.model)?;
    a.model.masses.no_minor_masses = c.minor_masses == Some(false);
    a.reference_cycles = c.reference_cycles;
    a.out = Some(l.out.clone().into());
    a.format = Format::Json;
    Ok(a)
}

fn args_compare_models(c: &steps::CompareModelsInput) -> anyhow::Result<cmd::compare_models::Args> {
    let mut a: cmd::compare_models::Args = args_at_defaults(&[])?;
    if let Some(n) = c.n {
        a.n = n as usize;
    }
    a.out = c.out.clone().into();
    a.format = Format::Json;
    Ok(a)
}

fn args_pile(p: &steps::PileInput) -> anyhow::Result<cmd::pile::Args> {
    let mut a: cmd::pile::Args = args_at_defaults(&[])?;
    a.params = path(&p.params);
    a.trajectory = path(&p.trajectory);
    a.out = p.out.clone().into();
    a.format = Format::Json;
    Ok(a)
}

/// Runs a step's command; its typed result.
pub fn dispatch(cli: &Cli) -> anyhow::Result<(u8, StepResult)> {
    let g = &cli.global;
    Ok(match &cli.command {
        Command::FitSensors(a) => {
            let f = cmd::fit_sensors::run(a, g)?;
            (f.exit, StepResult::FitSensors(Box::new(f.result)))
        }
        Command::Validate(a) => {
            let f = cmd::validate::run(a, g)?;
            let v = f.result.into_iter().next();
            let v = v.ok_or_else(|| anyhow::anyhow!("validate: a report step runs one log"))?;
            (f.exit, StepResult::Validate(Box::new(v)))
        }
        Command::FitMasses(a) => {
            let f = cmd::fit_masses::run(a, g)?;
            (f.exit, StepResult::FitMasses(f.result))
        }
        Command::ScaleTest(a) => {
            let f = cmd::scale_test::run(a, g)?;
            (f.exit, StepResult::ScaleTest(Box::new(f.result)))
        }
        Command::Payload(a) if a.dynamics.is_some() => {
            // The log of the run is set as `payload` sets it for each of its logs.
            let log = a.logs.first().cloned().unwrap_or_default();
            let f = cmd::payload_dynamics::run(&cmd::payload::Args { log, ..a.clone() }, g)?;
            (f.exit, StepResult::Lifts(Box::new(f.result)))
        }
        Command::FitDynamics(a) => {
            let f = cmd::fit_dynamics::run(a, g)?;
            (f.exit, StepResult::FitDynamics(Box::new(f.result)))
        }
        Command::Payload(a) => {
            let f = cmd::payload::run(a, g)?;
            let analysis = f.result.into_iter().next().ok_or_else(|| {
                anyhow::anyhow!("payload: a report step runs one log without --dynamics")
            })?;
            (f.exit, StepResult::Payload(Box::new(analysis)))
        }
        Command::CompareModels(a) => {
            let f = cmd::compare_models::run(a, g)?;
            (f.exit, StepResult::CompareModels(f.result))
        }
        Command::Pile(a) => {
            let f = cmd::pile::run(a, g)?;
            (f.exit, StepResult::Pile(f.result.map(Box::new)))
        }
        Command::Chassis(a) => {
            let f = cmd::chassis::run(a, g)?;
            (f.exit, StepResult::Chassis(Box::new(f.result)))
        }
        other => bail!("{other:?} is not a report step"),
    })
}
