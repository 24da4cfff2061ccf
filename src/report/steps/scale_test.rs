//! The `[scale_test]` step: one `scale-test` run over the four-point scale table
//! (estimated vs weighed mass); its checks are each estimator's largest |error| of
//! the loaded rows (%) against `scale_test_max_abs_error_pct`.

use super::super::campaign::Tolerances;
use super::super::checks::{Check, Verdict, check, finite, with_keys};
use super::super::run::{RunOutcome, StepOutcome};
use super::{Planner, StepInput, StepResult, StepSpec, minor_masses_flag, opt, spec, tail};

pub const ID: &str = "scale-test";
pub const TITLE: &str = "Four-point scale test (scale-test)";

/// What a `scale-test` run is given.
#[derive(Debug, Clone, PartialEq)]
pub struct ScaleTestInput {
    pub table: String,
    pub calibration: Option<String>,
    pub machine: Option<String>,
    pub model: Option<String>,
    /// false: `--no-minor-masses`; default (None) with them.
    pub minor_masses: Option<bool>,
    pub scale_accuracy: Option<String>,
    pub out: String,
}

impl ScaleTestInput {
    pub fn command_line(&self) -> Vec<String> {
        let mut a = vec!["scale-test".to_string(), self.table.clone()];
        a.extend(opt("--calibration", self.calibration.clone()));
        a.extend(opt("--machine", self.machine.clone()));
        a.extend(opt("--model", self.model.clone()));
        a.extend(minor_masses_flag(self.minor_masses));
        a.extend(opt("--scale-accuracy", self.scale_accuracy.clone()));
        a.extend(tail("--out", &self.out));
        a
    }
}

pub fn plan(p: &Planner) -> anyhow::Result<Option<StepSpec>> {
    let Some(st) = &p.campaign.raw.scale_test else {
        return Ok(None);
    };
    let choice = st.machine.unwrap_or(p.default_estimate);
    let input = StepInput::ScaleTest(ScaleTestInput {
        table: p.input(&st.table),
        calibration: p.calibration(),
        machine: p.machine_of(choice),
        model: st.model.clone(),
        minor_masses: st.minor_masses,
        scale_accuracy: st.scale_accuracy.clone(),
        out: ID.into(),
    });
    let needs = p.needs(true, choice);
    let note = p.machine_note(choice);
    let run = spec(ID, st.table.clone(), input, ID, needs, note);
    Ok(Some(StepSpec {
        id: ID,
        title: TITLE,
        runs: vec![run],
    }))
}

pub fn checks(s: &StepOutcome, r: &RunOutcome, t: &Tolerances, out: &mut Vec<Check>) {
    let est = match &r.result {
        Some(StepResult::ScaleTest(x)) => x.summary.estimators.as_slice(),
        _ => &[],
    };
    let found: Vec<String> = est.iter().map(|e| e.estimator.clone()).collect();
    for name in with_keys(found, t.scale_test_max_abs_error_pct.keys(), &[]) {
        let idx = est.iter().position(|e| e.estimator == name);
        let pointer = match idx {
            Some(i) => format!("/summary/estimators/{i}/max_abs_error_pct"),
            None => format!("/summary/estimators/{name}/max_abs_error_pct"),
        };
        let value = idx.and_then(|i| est[i].max_abs_error_pct).and_then(finite);
        let mut c = check(
            s,
            r,
            format!("estimator {name}: largest |error| of the loaded rows"),
            "%",
            (value, vec![pointer]),
            t.scale_test_max_abs_error_pct.get(&name).copied(),
        );
        if idx.is_none() && c.verdict == Verdict::Fail {
            c.note = Some(format!("the scale table has no estimator {name:?}"));
        }
        out.push(c);
    }
}
