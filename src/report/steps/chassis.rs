//! The `[chassis]` step: one `chassis` run per log (chassis pin loads over the log,
//! N, and their damage-equivalent ranges); no summary check yet.

use super::validate::LogInput;
use super::{Planner, StepInput, StepSpec, minor_masses_flag, opt, tail};

pub const ID: &str = "chassis";
pub const TITLE: &str = "Chassis pin loads over a log (chassis)";

/// What a `chassis` run is given.
#[derive(Debug, Clone, PartialEq)]
pub struct ChassisInput {
    pub log: LogInput,
    pub model: Option<String>,
    /// false: `--no-minor-masses`; default (None) with them.
    pub minor_masses: Option<bool>,
    pub reference_cycles: Option<f64>,
}

impl ChassisInput {
    pub fn command_line(&self) -> Vec<String> {
        let mut a = self.log.head("chassis");
        a.extend(opt("--model", self.model.clone()));
        a.extend(minor_masses_flag(self.minor_masses));
        a.extend(opt(
            "--reference-cycles",
            self.reference_cycles.map(|v| v.to_string()),
        ));
        a.extend(tail("--out", &self.log.out));
        a
    }
}

pub fn plan(p: &Planner) -> anyhow::Result<Option<StepSpec>> {
    let Some(ch) = &p.campaign.raw.chassis else {
        return Ok(None);
    };
    let choice = ch.machine.unwrap_or(p.default_estimate);
    let logs: Vec<(&str, String)> = ch.logs.iter().map(|l| (l.as_str(), l.clone())).collect();
    let runs = p.per_log(ID, &logs, choice, |log| {
        StepInput::Chassis(ChassisInput {
            log,
            model: ch.model.clone(),
            minor_masses: ch.minor_masses,
            reference_cycles: ch.reference_cycles,
        })
    });
    Ok(Some(StepSpec {
        id: ID,
        title: TITLE,
        runs,
    }))
}
