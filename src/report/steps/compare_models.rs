//! The `[compare_models]` step: one `compare-models` run over the pose grid
//! (analytical vs numerical model); its checks are the largest |numerical -
//! analytical| of the angles (deg) and of the forces without minor masses (N),
//! against `compare_models_max_abs_deg` and `compare_models_max_abs_n`.

use super::super::campaign::{MachineChoice, Tolerances};
use super::super::checks::{Check, check, largest};
use super::super::run::{RunOutcome, StepOutcome};
use super::{Planner, StepInput, StepResult, StepSpec, opt, spec, tail};

pub const ID: &str = "compare-models";
pub const TITLE: &str = "Analytical vs numerical model (compare-models)";

/// What a `compare-models` run is given.
#[derive(Debug, Clone, PartialEq)]
pub struct CompareModelsInput {
    pub machine: Option<String>,
    pub n: Option<u32>,
    pub out: String,
}

impl CompareModelsInput {
    pub fn command_line(&self) -> Vec<String> {
        let mut a = vec!["compare-models".to_string()];
        a.extend(opt("--machine", self.machine.clone()));
        a.extend(opt("--n", self.n.map(|n| n.to_string())));
        a.extend(tail("--out", &self.out));
        a
    }
}

pub fn plan(p: &Planner) -> anyhow::Result<Option<StepSpec>> {
    let Some(cm) = &p.campaign.raw.compare_models else {
        return Ok(None);
    };
    let choice = cm.machine.unwrap_or(MachineChoice::Campaign);
    let input = StepInput::CompareModels(CompareModelsInput {
        machine: p.machine_of(choice),
        n: cm.n,
        out: ID.into(),
    });
    let needs = p.needs(false, choice);
    let note = p.machine_note(choice);
    let run = spec(ID, "model grid".into(), input, ID, needs, note);
    Ok(Some(StepSpec {
        id: ID,
        title: TITLE,
        runs: vec![run],
    }))
}

pub fn checks(s: &StepOutcome, r: &RunOutcome, t: &Tolerances, out: &mut Vec<Check>) {
    let diffs = match &r.result {
        Some(StepResult::CompareModels(d)) => d.as_slice(),
        _ => &[],
    };
    for (unit, tol, what) in [
        ("deg", t.compare_models_max_abs_deg, "angles"),
        ("N", t.compare_models_max_abs_n, "forces, minor masses off"),
    ] {
        let picked: Vec<(usize, f64)> = diffs
            .iter()
            .enumerate()
            .filter(|(_, d)| d.unit == unit && !d.models.contains("with minor masses"))
            .map(|(i, d)| (i, d.max_abs))
            .collect();
        if picked.is_empty() && r.ran() && tol.is_none() {
            continue;
        }
        let pointers = picked
            .iter()
            .map(|(i, _)| format!("/differences/{i}/max_abs"))
            .collect();
        out.push(check(
            s,
            r,
            format!("largest |numerical - analytical|, {what}"),
            unit,
            (largest(picked.iter().map(|p| p.1)), pointers),
            tol,
        ));
    }
}
