//! The `fit-dynamics` step: its typed input as `fit-dynamics` arguments; the fit's
//! report as the step's result.

use super::model;
use crate::cli::{Global, args_at_defaults};
use crate::cmd::fit_dynamics::{self, Args};
use crate::report::steps::StepResult;
use crate::report::steps::dynamics::FitDynamicsInput;

pub fn args(f: &FitDynamicsInput) -> anyhow::Result<Args> {
    let mut a: Args = args_at_defaults(&["-", "--out", "-", "--format", "json"])?;
    a.table = f.table.clone().into();
    a.model = model(&f.model, a.model)?;
    a.out = f.out.clone().into();
    a.force = true;
    a.report_dir = Some(f.report_dir.clone().into());
    Ok(a)
}

pub fn run(a: &Args, g: &Global) -> anyhow::Result<(u8, StepResult)> {
    let f = fit_dynamics::run(a, g)?;
    Ok((f.exit, StepResult::FitDynamics(Box::new(f.result))))
}
