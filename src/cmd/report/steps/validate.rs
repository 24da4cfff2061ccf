//! The `validate` step (the nominal and the corrected machine): its typed input as
//! `validate` arguments for one log; that log's validation as the step's result.

use super::path;
use crate::cli::{Global, args_at_defaults};
use crate::cmd::validate::{self, Args};
use crate::report::steps::{LogInput, StepResult};

pub fn args(v: &LogInput) -> anyhow::Result<Args> {
    let mut a: Args = args_at_defaults(&["-", "--format", "json"])?;
    a.logs = vec![v.log.clone().into()];
    a.input.map = path(&v.map);
    a.input.calibration = path(&v.calibration);
    a.out = Some(v.out.clone().into());
    Ok(a)
}

pub fn run(a: &Args, g: &Global) -> anyhow::Result<(u8, StepResult)> {
    let f = validate::run(a, g)?;
    let v = f.result.into_iter().next();
    let v = v.ok_or_else(|| anyhow::anyhow!("validate: a report step runs one log"))?;
    Ok((f.exit, StepResult::Validate(Box::new(v))))
}
