//! The `compare-models` step: its typed input as `compare-models` arguments; the
//! models' differences as the step's result.

use crate::cli::{Global, args_at_defaults};
use crate::cmd::compare_models::{self, Args};
use crate::report::steps::{CompareModelsInput, StepResult};

pub fn args(c: &CompareModelsInput) -> anyhow::Result<Args> {
    let mut a: Args = args_at_defaults(&["--format", "json"])?;
    if let Some(n) = c.n {
        a.n = n as usize;
    }
    a.out = c.out.clone().into();
    Ok(a)
}

pub fn run(a: &Args, g: &Global) -> anyhow::Result<(u8, StepResult)> {
    let f = compare_models::run(a, g)?;
    Ok((f.exit, StepResult::CompareModels(f.result)))
}
