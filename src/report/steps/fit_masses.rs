//! The `[fit_masses]` step: one `fit-masses` run over the steady logs (those of
//! `[validate]` by default), writing the corrected machine ([`CORRECTED`]); its
//! checks are the lift and tilt RMS residuals after the correction (N) against
//! `fit_masses_after_rms_n`.

use anyhow::bail;

use super::super::campaign::{Input, MachineChoice, Tolerances};
use super::super::checks::{Check, check, finite};
use super::super::run::{RunOutcome, StepOutcome};
use super::{Planner, StepInput, StepResult, StepSpec, opt, spec, tail};

pub const ID: &str = "fit-masses";
pub const TITLE: &str = "Mass and CoG correction (fit-masses)";
/// The file `fit-masses` writes, relative to the report folder.
pub const CORRECTED: &str = "corrected-machine.toml";

/// What a `fit-masses` run is given.
#[derive(Debug, Clone, PartialEq)]
pub struct FitMassesInput {
    pub logs: Vec<String>,
    pub map: Option<String>,
    pub calibration: Option<String>,
    pub machine: Option<String>,
    /// `--params`, as the campaign writes it (comma-separated).
    pub params: Option<String>,
    pub model: Option<String>,
    pub mass_tolerance: Option<f64>,
    pub cog_box_m: Option<f64>,
    /// The corrected machine written (replacing one there).
    pub out: String,
    pub report_dir: String,
}

impl FitMassesInput {
    pub fn command_line(&self) -> Vec<String> {
        let mut a = vec!["fit-masses".to_string()];
        a.extend(self.logs.iter().cloned());
        a.extend(opt("--map", self.map.clone()));
        a.extend(opt("--calibration", self.calibration.clone()));
        a.extend(opt("--machine", self.machine.clone()));
        a.extend(opt("--params", self.params.clone()));
        a.extend(opt("--model", self.model.clone()));
        a.extend(opt(
            "--mass-tolerance",
            self.mass_tolerance.map(|v| v.to_string()),
        ));
        a.extend(opt("--cog-box", self.cog_box_m.map(|v| v.to_string())));
        a.extend(["--out".into(), self.out.clone(), "--force".into()]);
        a.extend(tail("--report-dir", &self.report_dir));
        a
    }
}

pub fn plan(p: &Planner) -> anyhow::Result<Option<StepSpec>> {
    let c = p.campaign;
    let raw = &c.raw;
    let Some(fm) = &raw.fit_masses else {
        return Ok(None);
    };
    let logs = fm
        .logs
        .clone()
        .or_else(|| raw.validate.as_ref().map(|v| v.logs.clone()))
        .unwrap_or_default();
    let maps: Vec<Option<&Input>> = logs.iter().map(|l| c.maps.get(l)).collect();
    if maps.iter().any(|m| *m != maps[0]) {
        bail!(
            "{}: [fit_masses] takes one channel map for all its logs, but [maps] gives them different ones",
            c.file.display()
        );
    }
    let input = StepInput::FitMasses(FitMassesInput {
        logs: logs.iter().map(|l| p.input(l)).collect(),
        map: maps.first().copied().flatten().map(|m| p.rel(m)),
        calibration: p.calibration(),
        machine: p.machine_of(MachineChoice::Campaign),
        params: fm.params.clone(),
        model: fm.model.clone(),
        mass_tolerance: fm.mass_tolerance,
        cog_box_m: fm.cog_box_m,
        out: CORRECTED.into(),
        report_dir: ID.into(),
    });
    let note = format!(
        "{}; corrected machine written to {CORRECTED} in this folder",
        p.machine_note(MachineChoice::Campaign)
    );
    let needs = p.needs(true, MachineChoice::Campaign);
    let run = spec(ID, logs.join(", "), input, ID, needs, note);
    Ok(Some(StepSpec {
        id: ID,
        title: TITLE,
        runs: vec![run],
    }))
}

pub fn checks(s: &StepOutcome, r: &RunOutcome, t: &Tolerances, out: &mut Vec<Check>) {
    let after = match &r.result {
        Some(StepResult::FitMasses(a)) => Some(a),
        _ => None,
    };
    let rows = [
        ("lift", "lift_rms_n", after.map(|a| a.lift_rms_n)),
        ("tilt", "tilt_rms_n", after.map(|a| a.tilt_rms_n)),
    ];
    for (what, key, v) in rows {
        out.push(check(
            s,
            r,
            format!("{what} RMS residual after the correction, {what} total"),
            "N",
            (v.and_then(finite), vec![format!("/after/{key}")]),
            t.fit_masses_after_rms_n,
        ));
    }
}
