//! The `payload` step: its typed input as `payload` arguments for one log; the
//! log's analysis, or with `--dynamics` its lifts weighed in motion, as the result.

use super::{model, path};
use crate::cli::{Global, args_at_defaults};
use crate::cmd::payload::{self, Args};
use crate::cmd::payload_dynamics;
use crate::report::steps::{PayloadInput, StepResult};

pub fn args(p: &PayloadInput) -> anyhow::Result<Args> {
    let l = &p.log;
    let mut a: Args = args_at_defaults(&["-", "--format", "json"])?;
    a.logs = vec![l.log.clone().into()];
    a.input.map = path(&l.map);
    a.input.calibration = path(&l.calibration);
    a.model.model = model(&p.model, a.model.model)?;
    a.model.masses.no_minor_masses = p.minor_masses == Some(false);
    a.motion.dynamics = path(&p.dynamics);
    a.out = Some(l.out.clone().into());
    Ok(a)
}

pub fn run(a: &Args, g: &Global) -> anyhow::Result<(u8, StepResult)> {
    if a.motion.dynamics.is_some() {
        let f = payload_dynamics::run_logs(a, &a.logs, g)?;
        return Ok((f.exit, StepResult::Lifts(Box::new(f.result))));
    }
    let f = payload::run(a, g)?;
    let analysis =
        f.result.into_iter().next().ok_or_else(|| {
            anyhow::anyhow!("payload: a report step runs one log without --dynamics")
        })?;
    Ok((f.exit, StepResult::Payload(Box::new(analysis))))
}
