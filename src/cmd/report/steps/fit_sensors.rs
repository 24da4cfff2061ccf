//! The `fit-sensors` step: its typed input as `fit-sensors` arguments; the
//! calibration it fits as the step's result.

use anyhow::bail;

use super::path;
use crate::cli::{Global, args_at_defaults};
use crate::cmd::fit_sensors::{self, Args};
use crate::report::steps::{FitSensorsInput, StepResult};

pub fn args(f: &FitSensorsInput) -> anyhow::Result<Args> {
    let mut a: Args = args_at_defaults(&["-", "--format", "json"])?;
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
    Ok(a)
}

pub fn run(a: &Args, g: &Global) -> anyhow::Result<(u8, StepResult)> {
    let f = fit_sensors::run(a, g)?;
    Ok((f.exit, StepResult::FitSensors(Box::new(f.result))))
}
