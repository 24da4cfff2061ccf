//! The `[pile]` step: one `pile` run (digging forces along a bucket trajectory);
//! its check is the payload check |F3 - rho g V| / (rho g V) at the end (a ratio)
//! against `pile_payload_check_rel`.

use super::super::campaign::{MachineChoice, Tolerances};
use super::super::checks::{Check, check, finite};
use super::super::run::{RunOutcome, StepOutcome};
use super::{Planner, StepInput, StepResult, StepSpec, opt, spec, tail};

pub const ID: &str = "pile";
pub const TITLE: &str = "Work-pile digging forces (pile)";

/// What a `pile` run is given.
#[derive(Debug, Clone, PartialEq)]
pub struct PileInput {
    pub machine: Option<String>,
    pub params: Option<String>,
    pub trajectory: Option<String>,
    pub out: String,
}

impl PileInput {
    pub fn command_line(&self) -> Vec<String> {
        let mut a = vec!["pile".to_string()];
        a.extend(opt("--machine", self.machine.clone()));
        a.extend(opt("--params", self.params.clone()));
        a.extend(opt("--trajectory", self.trajectory.clone()));
        a.extend(tail("--out", &self.out));
        a
    }
}

pub fn plan(p: &Planner) -> anyhow::Result<Option<StepSpec>> {
    let Some(pl) = &p.campaign.raw.pile else {
        return Ok(None);
    };
    let choice = pl.machine.unwrap_or(MachineChoice::Campaign);
    let input = StepInput::Pile(PileInput {
        machine: p.machine_of(choice),
        params: pl.params.as_deref().map(|f| p.input(f)),
        trajectory: pl.trajectory.as_deref().map(|f| p.input(f)),
        out: ID.into(),
    });
    let label = pl
        .params
        .clone()
        .unwrap_or_else(|| "bundled pile parameters".into());
    let needs = p.needs(false, choice);
    let run = spec(ID, label, input, ID, needs, p.machine_note(choice));
    Ok(Some(StepSpec {
        id: ID,
        title: TITLE,
        runs: vec![run],
    }))
}

pub fn checks(s: &StepOutcome, r: &RunOutcome, t: &Tolerances, out: &mut Vec<Check>) {
    let v = match &r.result {
        Some(StepResult::Pile(Some(p))) => finite(p.payload_check_rel_diff),
        _ => None,
    };
    out.push(check(
        s,
        r,
        "payload check: |F3 - rho g V| / (rho g V) at the end".into(),
        "",
        (v, vec!["/payload_check_rel_diff".into()]),
        t.pile_payload_check_rel,
    ));
}
