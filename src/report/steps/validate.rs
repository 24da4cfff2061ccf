//! The `[validate]` step and its second pass with the corrected machine: one
//! `validate` run per log (measured vs model cylinder forces, N); checks are each
//! model's RMS (N) and RMS relative to the measured RMS (%) against
//! `validate_rms_n`/`_pct` (`validate_corrected_rms_n`/`_pct` for the second pass).

use super::super::campaign::{MachineChoice, Tolerances};
use super::super::checks::{Check, check, finite, with_keys};
use super::super::run::{RunOutcome, StepOutcome};
use super::{Planner, StepInput, StepResult, StepSpec, opt, tail};

pub const ID: &str = "validate";
pub const TITLE: &str = "Steady-state validation (validate)";
pub const CORRECTED_ID: &str = "validate-corrected";
pub const CORRECTED_TITLE: &str = "Validation with the corrected machine (validate --machine)";

/// What a `validate`, `payload` or `chassis` run over one log is given.
#[derive(Debug, Clone, PartialEq)]
pub struct LogInput {
    pub log: String,
    pub map: Option<String>,
    pub calibration: Option<String>,
    pub machine: Option<String>,
    /// The output folder.
    pub out: String,
}

impl LogInput {
    /// `command LOG --map .. --calibration .. --machine ..` (the options given).
    pub fn head(&self, command: &str) -> Vec<String> {
        let mut a = vec![command.to_string(), self.log.clone()];
        a.extend(opt("--map", self.map.clone()));
        a.extend(opt("--calibration", self.calibration.clone()));
        a.extend(opt("--machine", self.machine.clone()));
        a
    }

    /// The `validate` command line.
    pub fn command_line(&self, command: &str) -> Vec<String> {
        let mut a = self.head(command);
        a.extend(tail("--out", &self.out));
        a
    }
}

fn runs(
    p: &Planner,
    step: &'static str,
    logs: &[String],
    choice: MachineChoice,
) -> Vec<super::RunSpec> {
    let logs: Vec<(&str, String)> = logs.iter().map(|l| (l.as_str(), l.clone())).collect();
    p.per_log(step, &logs, choice, StepInput::Validate)
}

pub fn plan(p: &Planner) -> anyhow::Result<Option<StepSpec>> {
    let Some(v) = &p.campaign.raw.validate else {
        return Ok(None);
    };
    Ok(Some(StepSpec {
        id: ID,
        title: TITLE,
        runs: runs(p, ID, &v.logs, MachineChoice::Campaign),
    }))
}

/// The second pass, with the machine fit-masses corrected (when it runs and the
/// campaign does not turn it off).
pub fn plan_corrected(p: &Planner) -> anyhow::Result<Option<StepSpec>> {
    let raw = &p.campaign.raw;
    let (Some(v), Some(_)) = (&raw.validate, &raw.fit_masses) else {
        return Ok(None);
    };
    if !v.again_with_corrected.unwrap_or(true) {
        return Ok(None);
    }
    Ok(Some(StepSpec {
        id: CORRECTED_ID,
        title: CORRECTED_TITLE,
        runs: runs(p, CORRECTED_ID, &v.logs, MachineChoice::Corrected),
    }))
}

pub fn checks(s: &StepOutcome, r: &RunOutcome, t: &Tolerances, out: &mut Vec<Check>) {
    let (tn, tp) = if s.step == CORRECTED_ID {
        (&t.validate_corrected_rms_n, &t.validate_corrected_rms_pct)
    } else {
        (&t.validate_rms_n, &t.validate_rms_pct)
    };
    let v = match &r.result {
        Some(StepResult::Validate(v)) => Some(v),
        _ => None,
    };
    let ran: Vec<String> = match v {
        Some(_) => vec!["analytical".into(), "numerical".into()],
        None => vec![],
    };
    let models = with_keys(
        ran,
        tn.keys().chain(tp.keys()),
        &["analytical", "numerical"],
    );
    for m in models {
        let summary = v.and_then(|v| match m.as_str() {
            "analytical" => Some(&v.analytical),
            "numerical" => Some(&v.numerical),
            _ => None,
        });
        out.push(check(
            s,
            r,
            format!("{}: {m} RMS (measured - model), per cylinder", r.spec.label),
            "N",
            (
                summary.and_then(|x| finite(x.rms_n)),
                vec![format!("/models/{m}/rms_n")],
            ),
            tn.get(&m).copied(),
        ));
        out.push(check(
            s,
            r,
            format!(
                "{}: {m} RMS (measured - model) / RMS measured, per cylinder",
                r.spec.label
            ),
            "%",
            (
                summary.and_then(|x| finite(x.rms_pct)),
                vec![format!("/models/{m}/rms_pct")],
            ),
            tp.get(&m).copied(),
        ));
    }
}
