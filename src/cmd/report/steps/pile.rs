//! The `pile` step: its typed input as `pile` arguments; the simulation's summary
//! as the step's result.

use super::path;
use crate::cli::{Global, args_at_defaults};
use crate::cmd::pile::{self, Args};
use crate::report::steps::{PileInput, StepResult};

pub fn args(p: &PileInput) -> anyhow::Result<Args> {
    let mut a: Args = args_at_defaults(&["--format", "json"])?;
    a.params = path(&p.params);
    a.trajectory = path(&p.trajectory);
    a.out = p.out.clone().into();
    Ok(a)
}

pub fn run(a: &Args, g: &Global) -> anyhow::Result<(u8, StepResult)> {
    let f = pile::run(a, g)?;
    Ok((f.exit, StepResult::Pile(f.result.map(Box::new))))
}
