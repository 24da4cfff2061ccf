//! The `chassis` step: its typed input as `chassis` arguments; the pin loads'
//! summary as the step's result.

use super::{model, path};
use crate::cli::{Global, args_at_defaults};
use crate::cmd::chassis::{self, Args};
use crate::report::steps::{ChassisInput, StepResult};

pub fn args(c: &ChassisInput) -> anyhow::Result<Args> {
    let l = &c.log;
    let mut a: Args = args_at_defaults(&["-", "--format", "json"])?;
    a.log = l.log.clone().into();
    a.input.map = path(&l.map);
    a.input.calibration = path(&l.calibration);
    a.model.model = model(&c.model, a.model.model)?;
    a.model.masses.no_minor_masses = c.minor_masses == Some(false);
    a.reference_cycles = c.reference_cycles;
    a.out = Some(l.out.clone().into());
    Ok(a)
}

pub fn run(a: &Args, g: &Global) -> anyhow::Result<(u8, StepResult)> {
    let f = chassis::run(a, g)?;
    Ok((f.exit, StepResult::Chassis(Box::new(f.result))))
}
