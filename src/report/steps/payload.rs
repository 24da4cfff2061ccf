//! The `[payload]` step: one `payload` run per log, the continuous loading-cycle
//! logs then the push test; its checks are informative counts (cycles found, or the
//! push test's contact peaks of Fx).

use super::super::campaign::Tolerances;
use super::super::checks::{Check, Verdict, check};
use super::super::run::{RunOutcome, StepOutcome};
use super::validate::LogInput;
use super::{Planner, StepInput, StepResult, StepSpec, minor_masses_flag, opt, tail};

pub const ID: &str = "payload";
pub const TITLE: &str = "Payload, cycles and push test (payload)";

/// What a payload run looks at, the tail of its label: continuous loading cycles
/// (checked by the cycles found) or a push test (by its horizontal-force peaks).
pub const CYCLES_RUN: &str = "continuous cycles";
pub const PUSH_RUN: &str = "push test";

/// What a `payload` run is given.
#[derive(Debug, Clone, PartialEq)]
pub struct PayloadInput {
    pub log: LogInput,
    pub model: Option<String>,
    /// false: `--no-minor-masses`; default (None) with them.
    pub minor_masses: Option<bool>,
    /// `--dynamics FILE`: the lifts weighed in motion (`[payload] lifts`).
    pub dynamics: Option<String>,
}

impl PayloadInput {
    pub fn command_line(&self) -> Vec<String> {
        let mut a = self.log.head("payload");
        a.extend(opt("--model", self.model.clone()));
        a.extend(minor_masses_flag(self.minor_masses));
        a.extend(opt("--dynamics", self.dynamics.clone()));
        a.extend(tail("--out", &self.log.out));
        a
    }
}

pub fn plan(p: &Planner) -> anyhow::Result<Option<StepSpec>> {
    let Some(pl) = &p.campaign.raw.payload else {
        return Ok(None);
    };
    let choice = pl.machine.unwrap_or(p.default_estimate);
    let logs: Vec<(&str, String)> = pl
        .cycles
        .iter()
        .map(|l| (l, CYCLES_RUN))
        .chain(pl.push.iter().map(|l| (l, PUSH_RUN)))
        .map(|(l, what)| (l.as_str(), format!("{l} ({what})")))
        .collect();
    let mut runs = p.per_log(ID, &logs, choice, |log| {
        StepInput::Payload(PayloadInput {
            log,
            model: pl.model.clone(),
            minor_masses: pl.minor_masses,
            dynamics: None,
        })
    });
    runs.extend(super::dynamics::lift_runs(p, ID, pl.model.clone()));
    Ok(Some(StepSpec {
        id: ID,
        title: TITLE,
        runs,
    }))
}

pub fn checks(s: &StepOutcome, r: &RunOutcome, t: &Tolerances, out: &mut Vec<Check>) {
    if r.spec
        .label
        .ends_with(&format!("({})", super::dynamics::LIFTS_RUN))
    {
        return super::dynamics::lift_checks(s, r, t, out);
    }
    let a = match &r.result {
        Some(StepResult::Payload(a)) => Some(a),
        _ if !r.ran() => None,
        _ => return,
    };
    // A push test is about its peaks; continuous cycles about the loads they carry
    // (their Fx "peaks" may be friction read near the singular curve, see the run's
    // page).
    let push = r.spec.label.ends_with(&format!("({PUSH_RUN})"));
    let (what, pointer, v) = if push {
        (
            "contact peaks of Fx",
            "/peaks/count",
            a.map(|a| a.contacts.len()),
        )
    } else {
        (
            "loading cycles found",
            "/cycle_count",
            a.map(|a| a.cycles.len()),
        )
    };
    let mut c = check(
        s,
        r,
        format!("{}: {what}", r.spec.label),
        "",
        (v.map(|n| n as f64), vec![pointer.into()]),
        None,
    );
    // A log where the bucket dug (contact samples) holds loading cycles to weigh:
    // finding none is a failure, not information. A log without any contact (a lift
    // or tilt cycle with the bucket in the air) has nothing to weigh.
    if let Some(a) = a
        && !push
        && v == Some(0)
    {
        let contact = a.weigh.contact.iter().filter(|&&x| x).count();
        if contact > 0 {
            c.verdict = Verdict::Fail;
            c.note = Some(format!(
                "the bucket was in contact at {contact} samples, yet no loading cycle was found"
            ));
        } else {
            c.note = Some("no contact sample in the log: nothing to weigh".into());
        }
    }
    out.push(c);
}
