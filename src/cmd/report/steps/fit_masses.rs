//! The `fit-masses` step: its typed input as `fit-masses` arguments; the residuals
//! after the correction as the step's result.

use std::path::PathBuf;

use super::{model, path};
use crate::cli::{Global, args_at_defaults};
use crate::cmd::fit_masses::{self, Args};
use crate::report::steps::{FitMassesInput, StepResult};

pub fn args(f: &FitMassesInput) -> anyhow::Result<Args> {
    let mut a: Args = args_at_defaults(&["-", "--out", "-", "--format", "json"])?;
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
    Ok(a)
}

pub fn run(a: &Args, g: &Global) -> anyhow::Result<(u8, StepResult)> {
    let f = fit_masses::run(a, g)?;
    Ok((f.exit, StepResult::FitMasses(f.result)))
}
