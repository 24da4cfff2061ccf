//! The `[fit_sensors]` step: one `fit-sensors` run over the calibration session,
//! writing the calibration the log steps use ([`CALIBRATION`]); its checks are the
//! fits' RMS residuals (deg) against `sensor_fit_rms_deg`.

use super::super::campaign::{MachineChoice, Tolerances};
use super::super::checks::{Check, check, finite};
use super::super::run::{RunOutcome, StepOutcome};
use super::{Planner, StepInput, StepResult, StepSpec, opt, spec, tail};

pub const ID: &str = "fit-sensors";
pub const TITLE: &str = "Sensor calibration (fit-sensors)";
/// The file `fit-sensors` writes, relative to the report folder.
pub const CALIBRATION: &str = "calibration.toml";

/// What a `fit-sensors` run is given (paths relative to the report folder).
#[derive(Debug, Clone, PartialEq)]
pub struct FitSensorsInput {
    pub session: String,
    pub map: Option<String>,
    pub machine: Option<String>,
    pub pressure_spec: Option<String>,
    pub degree: Option<u32>,
    pub tape_error_mm: Option<f64>,
    pub sheet: Option<String>,
    /// The calibration written (replacing one there).
    pub out: String,
    pub report_dir: String,
}

impl FitSensorsInput {
    pub fn command_line(&self) -> Vec<String> {
        let mut a = vec!["fit-sensors".to_string(), self.session.clone()];
        a.extend(opt("--map", self.map.clone()));
        a.extend(opt("--machine", self.machine.clone()));
        a.extend(opt("--pressure-spec", self.pressure_spec.clone()));
        a.extend(opt("--degree", self.degree.map(|d| d.to_string())));
        a.extend(opt(
            "--tape-error-mm",
            self.tape_error_mm.map(|d| d.to_string()),
        ));
        a.extend(opt("--sheet", self.sheet.clone()));
        a.extend(["--out".into(), self.out.clone(), "--force".into()]);
        a.extend(tail("--report-dir", &self.report_dir));
        a
    }
}

pub fn plan(p: &Planner) -> anyhow::Result<Option<StepSpec>> {
    let c = p.campaign;
    let Some(fs) = &c.raw.fit_sensors else {
        return Ok(None);
    };
    let input = StepInput::FitSensors(FitSensorsInput {
        session: p.input(&fs.session),
        map: p.map_of(&fs.session),
        machine: p.machine_of(MachineChoice::Campaign),
        pressure_spec: fs.pressure_spec.as_deref().map(|f| p.input(f)),
        degree: fs.degree,
        tape_error_mm: fs.tape_error_mm,
        sheet: fs.sheet.clone(),
        out: CALIBRATION.into(),
        report_dir: ID.into(),
    });
    let note = format!("calibration written to {CALIBRATION} in this folder");
    let run = spec(ID, fs.session.clone(), input, ID, vec![], note);
    Ok(Some(StepSpec {
        id: ID,
        title: TITLE,
        runs: vec![run],
    }))
}

pub fn checks(s: &StepOutcome, r: &RunOutcome, t: &Tolerances, out: &mut Vec<Check>) {
    let cal = match &r.result {
        Some(StepResult::FitSensors(c)) => Some(c),
        _ => None,
    };
    let fits = [
        ("boom_angle", cal.and_then(|c| c.boom_angle.as_ref())),
        (
            "bellcrank_angle",
            cal.and_then(|c| c.bellcrank_angle.as_ref()),
        ),
    ];
    let present = fits.iter().any(|(_, f)| f.is_some());
    for (a, fit) in fits {
        if present && fit.is_none() {
            continue;
        }
        let value = fit.and_then(|f| finite(f.rms_residual_deg));
        out.push(check(
            s,
            r,
            format!("{} fit: RMS residual", a.replace('_', " ")),
            "deg",
            (value, vec![format!("/calibration/{a}/rms_residual_deg")]),
            t.sensor_fit_rms_deg,
        ));
    }
}
