//! The `scale-test` step: its typed input as `scale-test` arguments; the scale
//! test's result as the step's.

use super::{model, path};
use crate::cli::{Global, args_at_defaults};
use crate::cmd::scale_test::{self, Args};
use crate::report::steps::{ScaleTestInput, StepResult};

pub fn args(st: &ScaleTestInput) -> anyhow::Result<Args> {
    let mut a: Args = args_at_defaults(&["-", "--format", "json"])?;
    a.table = st.table.clone().into();
    a.calibration = path(&st.calibration);
    a.model = model(&st.model, a.model)?;
    a.masses.no_minor_masses = st.minor_masses == Some(false);
    a.scale_accuracy = st.scale_accuracy.clone();
    a.out = Some(st.out.clone().into());
    Ok(a)
}

pub fn run(a: &Args, g: &Global) -> anyhow::Result<(u8, StepResult)> {
    let f = scale_test::run(a, g)?;
    Ok((f.exit, StepResult::ScaleTest(Box::new(f.result))))
}
