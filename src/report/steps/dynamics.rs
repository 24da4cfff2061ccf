//! The `[dynamics]` step (docs/model.md §18): one `fit-dynamics` run on the
//! campaign's calibration table (empty bucket and known weights lifted up and down at
//! several speeds), writing `dynamics.toml` into the report folder with its figures
//! (friction force against rate per actuator, measured vs modelled lift force over
//! each calibration lift). The `[payload]` step weighs its `lifts` logs in motion with
//! that file ([`lift_runs`]). Checks: the fit residual (N per cylinder, the larger of
//! lift and tilt) against `dynamics_residual_rms_n`; per in-motion log with a
//! SYNTHETIC truth, the truth lifts not weighed within max(1 % of reading, 20 kg)
//! against `payload_lifts_outside_1pct_20kg` (lifts), and for information the lifts
//! within 2 u and the largest |error| (kg).

use serde::Deserialize;

use super::super::campaign::{MachineChoice, RawCampaign, Tolerances};
use super::super::checks::{Check, check, finite, largest};
use super::super::run::{RunOutcome, StepOutcome};
use super::payload::PayloadInput;
use super::{Need, Planner, RunSpec, StepInput, StepResult, StepSpec, opt, spec, tail};
use crate::analysis::lifts::Weighed;
use crate::calibrate::dynamics_report::FitReport;
use crate::format::{Digits, Unit};
use crate::table::{Cell, Table};

pub const ID: &str = "dynamics";
pub const TITLE: &str = "Inertia and friction from calibration lifts (fit-dynamics)";
/// The file `fit-dynamics` writes, relative to the report folder.
pub const DYNAMICS: &str = "dynamics.toml";
/// What an in-motion payload run looks at, the tail of its label.
pub const LIFTS_RUN: &str = "lifts weighed in motion";

/// `[dynamics]` as written in the campaign.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawDynamics {
    /// The calibration table (csv: `log` relative to the table, `payload [kg]`).
    pub table: String,
    /// `--model`: analytical (default) or numerical.
    pub model: Option<String>,
    /// Default `campaign`: the machine the lifts were made on (the lifts of
    /// `[payload]` are weighed with the same one).
    pub machine: Option<MachineChoice>,
}

/// The campaign's problems with this step, one line each: a model that is not one,
/// in-motion lifts without the step, its tolerances without it.
pub fn campaign_problems(raw: &RawCampaign, out: &mut Vec<String>) {
    let lifts = raw.payload.as_ref().map_or(0, |p| p.lifts.len());
    if let Some(d) = &raw.dynamics
        && let Some(m) = &d.model
        && !["analytical", "numerical"].contains(&m.as_str())
    {
        out.push(format!(
            "[dynamics] model {m:?}: expected analytical or numerical"
        ));
    }
    if raw.dynamics.is_none() {
        if lifts > 0 {
            out.push("[payload] lifts are weighed in motion with the [dynamics] step's file; add [dynamics] table = \"...\"".into());
        }
        if raw.tolerances.dynamics_residual_rms_n.is_some() {
            out.push("[tolerances] dynamics_residual_rms_n: the campaign has no [dynamics] step, so this check could never run; add the step or remove the tolerance".into());
        }
    }
    if lifts == 0 && raw.tolerances.payload_lifts_outside_1pct_20kg.is_some() {
        out.push("[tolerances] payload_lifts_outside_1pct_20kg: the campaign has no [payload] lifts, so this check could never run; add them or remove the tolerance".into());
    }
    if let Some(p) = &raw.payload {
        for (i, l) in p.lifts.iter().enumerate() {
            if p.lifts[..i].contains(l) {
                out.push(format!("[payload] lifts: {l:?} is listed twice"));
            }
        }
    }
}

/// What a `fit-dynamics` run is given.
#[derive(Debug, Clone, PartialEq)]
pub struct FitDynamicsInput {
    pub table: String,
    pub machine: Option<String>,
    pub model: Option<String>,
    /// The dynamics file written (replacing one there).
    pub out: String,
    pub report_dir: String,
}

impl FitDynamicsInput {
    pub fn command_line(&self) -> Vec<String> {
        let mut a = vec!["fit-dynamics".to_string(), self.table.clone()];
        a.extend(opt("--machine", self.machine.clone()));
        a.extend(opt("--model", self.model.clone()));
        a.extend(["--out".into(), self.out.clone(), "--force".into()]);
        a.extend(tail("--report-dir", &self.report_dir));
        a
    }
}

/// The machine the dynamics are identified on (and the lifts weighed with).
fn choice(p: &Planner) -> MachineChoice {
    p.campaign
        .raw
        .dynamics
        .as_ref()
        .and_then(|d| d.machine)
        .unwrap_or(MachineChoice::Campaign)
}

pub fn plan(p: &Planner) -> anyhow::Result<Option<StepSpec>> {
    let Some(d) = &p.campaign.raw.dynamics else {
        return Ok(None);
    };
    let choice = choice(p);
    let input = StepInput::FitDynamics(FitDynamicsInput {
        table: p.input(&d.table),
        machine: p.machine_of(choice),
        model: d.model.clone(),
        out: DYNAMICS.into(),
        report_dir: ID.into(),
    });
    let note = format!(
        "{}; dynamics written to {DYNAMICS} in this folder",
        p.machine_note(choice)
    );
    let needs = p.needs(false, choice);
    let run = spec(ID, d.table.clone(), input, ID, needs, note);
    Ok(Some(StepSpec {
        id: ID,
        title: TITLE,
        runs: vec![run],
    }))
}

/// The `[payload]` step's in-motion runs: each `lifts` log weighed with the
/// dynamics file, on the machine the dynamics were identified on, through the log's
/// own channel map (and the calibration beside it, if its angles need one).
pub fn lift_runs(p: &Planner, step: &str, model: Option<String>) -> Vec<RunSpec> {
    let Some(pl) = &p.campaign.raw.payload else {
        return vec![];
    };
    let choice = choice(p);
    let logs: Vec<(&str, String)> = pl
        .lifts
        .iter()
        .map(|l| (l.as_str(), format!("{l} ({LIFTS_RUN})")))
        .collect();
    let mut runs = p.per_log(step, &logs, choice, |mut log| {
        log.calibration = None;
        StepInput::Payload(PayloadInput {
            log,
            model: model.clone(),
            minor_masses: None,
            dynamics: Some(DYNAMICS.into()),
        })
    });
    for r in &mut runs {
        r.needs.retain(|n| *n != Need::Calibration);
        r.needs.push(Need::Dynamics);
        r.note = Some(format!(
            "{}; dynamics: {DYNAMICS} (from fit-dynamics)",
            p.machine_note(choice)
        ));
    }
    runs
}

pub fn checks(s: &StepOutcome, r: &RunOutcome, t: &Tolerances, out: &mut Vec<Check>) {
    let rep = match &r.result {
        Some(StepResult::FitDynamics(f)) => Some(f),
        _ => None,
    };
    let v = rep.and_then(|f| largest([f.residual_rms_lift_n, f.residual_rms_tilt_n]));
    out.push(check(
        s,
        r,
        "fit residual RMS (measured - modelled force), larger of lift and tilt".into(),
        "N",
        (
            v,
            vec!["/residual_rms_lift_n".into(), "/residual_rms_tilt_n".into()],
        ),
        t.dynamics_residual_rms_n,
    ));
}

/// The checks of an in-motion payload run (against the truth beside a SYNTHETIC log).
pub fn lift_checks(s: &StepOutcome, r: &RunOutcome, t: &Tolerances, out: &mut Vec<Check>) {
    let truth = match &r.result {
        Some(StepResult::Lifts(w)) => w.synthetic_truth.as_ref(),
        _ => None,
    };
    let label = &r.spec.label;
    out.push(check(
        s,
        r,
        format!("{label}: lifts off the truth by more than max(1 %, 20 kg)"),
        "lifts",
        (
            truth.map(|t| t.outside_1pct_20kg as f64),
            vec!["/synthetic_truth/outside_1pct_20kg".into()],
        ),
        t.payload_lifts_outside_1pct_20kg,
    ));
    out.push(check(
        s,
        r,
        format!("{label}: largest in-motion |error|"),
        "kg",
        (
            truth.and_then(|t| t.max_abs_error_kg).and_then(finite),
            vec!["/synthetic_truth/max_abs_error_kg".into()],
        ),
        None,
    ));
    out.push(check(
        s,
        r,
        format!("{label}: truth lifts within 2 u"),
        "lifts",
        (
            truth.map(|t| t.within_2u as f64),
            vec!["/synthetic_truth/within_2u".into()],
        ),
        None,
    ));
}

/// The tables a dynamics run's section shows in place of the generic tables of its
/// JSON (None for every other run): for `fit-dynamics` the friction laws and the
/// inertias with their standard errors; for an in-motion payload run the per-lift
/// error table against a SYNTHETIC truth (or the lifts without one) and the trucks.
pub fn own_tables(result: Option<&StepResult>) -> Option<Vec<Table>> {
    match result? {
        StepResult::FitDynamics(f) => Some(fit_tables(f)),
        StepResult::Lifts(w) => Some(lift_tables(w)),
        _ => None,
    }
}

/// The identified parameter named `name` and its standard error.
fn parameter(f: &FitReport, name: &str) -> (f64, f64) {
    f.parameters
        .iter()
        .find(|p| p.parameter == name)
        .map_or((f64::NAN, f64::NAN), |p| (p.estimate, p.standard_error))
}

fn fit_tables(f: &FitReport) -> Vec<Table> {
    let sig = Digits::Sig(4);
    let mut fr = Table::new("Friction per cylinder (identified)")
        .col("actuator", "")
        .col("Coulomb extending", "kN")
        .col("Coulomb retracting", "kN")
        .col("share of |F|", "1")
        .col("viscous", "kN s/m")
        .col("friction at +0.1 m/s, F = 100 kN", "kN")
        .col("at -0.1 m/s, F = 100 kN", "kN");
    for (a, law) in [("lift", &f.lift_friction), ("tilt", &f.tilt_friction)] {
        // Forces (N, N s/m) shown in kN; the load share is a pure number.
        let cell_in = |key: &str, unit: Unit| {
            let (v, se) = parameter(f, &format!("{a}: {key}"));
            if se.is_finite() {
                Cell::with_u(v, se, unit)
            } else {
                Cell::num(v, unit, sig)
            }
        };
        let cell = |key: &str| cell_in(key, Unit::KN);
        fr.push(vec![
            Cell::text(a),
            cell("Coulomb extending [N]"),
            cell("Coulomb retracting [N]"),
            cell_in("load share [1]", Unit::One),
            cell("viscous [N s/m]"),
            Cell::num(law.force(0.1, 1e5), Unit::KN, sig),
            Cell::num(law.force(-0.1, 1e5), Unit::KN, sig),
        ]);
    }
    let fr = fr.with_note(
        "F_fr = c_ext [v > 0] - c_ret [v < 0] + share |F| sgn v + viscous v, per cylinder (docs/model.md §18), +- one standard error; the friction figure draws it against the rate with each sliding sample's measured force less the identified dynamics.",
    );
    let mut inertia = Table::new("Inertias about each body's CoG")
        .col("body", "")
        .col("inertia", "kg m^2")
        .col("source", "");
    for (k, b) in f.inertia.iter().enumerate() {
        let (v, se) = parameter(f, &format!("inertia {} [kg m^2]", b.body));
        let (cell, src) = if k < 3 && se.is_finite() {
            (Cell::with_u(v, se, Unit::One), "identified (+- 1 SE)")
        } else {
            (
                Cell::num(b.inertia_kg_m2, Unit::One, sig),
                "slender bar (machine file)",
            )
        };
        inertia.push(vec![Cell::text(b.body.clone()), cell, Cell::text(src)]);
    }
    let motion: Vec<String> = f
        .calibration_lifts
        .iter()
        .map(|l| format!("{}: {}", l.log, l.motion_source.text()))
        .collect();
    let inertia = inertia.with_note(format!(
        "fit residual RMS per cylinder: lift {:.2} kN, tilt {:.2} kN; rank {} of {}. Motion: {}",
        f.residual_rms_lift_n / 1e3,
        f.residual_rms_tilt_n / 1e3,
        f.rank,
        f.parameter_count,
        motion.join("; ")
    ));
    vec![fr, inertia]
}

fn yes_no(v: Option<bool>) -> Cell {
    v.map_or(Cell::Blank, |b| Cell::text(if b { "yes" } else { "NO" }))
}

fn lift_tables(w: &Weighed) -> Vec<Table> {
    let kg = Digits::Decimals(1);
    let mut out = Vec::new();
    if let Some(t) = &w.synthetic_truth {
        let mut tb = Table::new("Each lift against its SYNTHETIC truth")
            .col("lift", "")
            .col("start", "s")
            .col("end", "s")
            .col("truth", "kg")
            .col("in motion", "kg")
            .col("u", "kg")
            .col("error", "kg")
            .col("error", "% of reading")
            .col("quasi-static", "kg")
            .col("quasi-static error", "kg")
            .col("quasi-static error", "% of reading")
            .col("within 2 u", "")
            .col("within max(1 %, 20 kg)", "")
            .col("within max(0.5 %, 10 kg)", "")
            .col("status", "");
        for r in &t.rows {
            let class = (r.within_1pct_20kg != Some(true)).then_some("fail");
            tb.push_class(
                vec![
                    Cell::count(r.lift),
                    Cell::opt(r.start_s, Unit::S, Digits::Decimals(2)),
                    Cell::opt(r.end_s, Unit::S, Digits::Decimals(2)),
                    Cell::num(r.truth_kg, Unit::Kg, kg),
                    Cell::opt(r.payload_kg, Unit::Kg, kg),
                    Cell::opt(r.payload_u_kg, Unit::Kg, kg),
                    Cell::opt(r.error_kg, Unit::Kg, kg),
                    Cell::opt(r.error_pct_of_reading, Unit::Pct, Digits::Decimals(2)),
                    Cell::opt(r.quasi_static_kg, Unit::Kg, kg),
                    Cell::opt(r.quasi_static_error_kg, Unit::Kg, kg),
                    Cell::opt(
                        r.quasi_static_error_pct_of_reading,
                        Unit::Pct,
                        Digits::Decimals(2),
                    ),
                    yes_no(r.within_2u),
                    yes_no(r.within_1pct_20kg),
                    yes_no(r.within_half_pct_10kg),
                    Cell::text(r.status.clone()),
                ],
                class,
            );
        }
        out.push(tb.with_note(format!(
            "SYNTHETIC truth {}: {} of {} lifts within max(1 % of reading, 20 kg), {} within max(0.5 %, 10 kg), {} within 2 u (u standard, k = 1). Error = payload - truth; quasi-static: the CoG-independent static estimate over the same window (it reads friction and acceleration as payload). The figure lifts-error draws both errors against the payload.",
            t.file, t.within_1pct_20kg, t.lifts, t.within_half_pct_10kg, t.within_2u
        )));
    } else {
        let mut tb = Table::new("Lifts weighed in motion")
            .col("lift", "")
            .col("start", "s")
            .col("end", "s")
            .col("in motion", "kg")
            .col("u", "kg")
            .col("quasi-static", "kg")
            .col("status", "");
        for (i, l) in w.lifts.iter().enumerate() {
            tb.push(vec![
                Cell::count(i + 1),
                Cell::num(l.start_s, Unit::S, Digits::Decimals(2)),
                Cell::num(l.end_s, Unit::S, Digits::Decimals(2)),
                Cell::opt(l.payload_kg, Unit::Kg, kg),
                Cell::opt(l.payload_u_kg, Unit::Kg, kg),
                Cell::opt(l.quasi_static_kg, Unit::Kg, kg),
                Cell::text(
                    l.quality
                        .rejected
                        .clone()
                        .unwrap_or_else(|| "weighed".into()),
                ),
            ]);
        }
        out.push(tb);
    }
    let mut tr = Table::new("Trucks")
        .col("truck", "")
        .col("label", "")
        .col("lifts", "")
        .col("total", "kg")
        .col("u", "kg");
    for (i, t) in w.trucks.iter().enumerate() {
        let lifts: Vec<String> = t.lifts.iter().map(|l| l.to_string()).collect();
        tr.push(vec![
            Cell::count(i + 1),
            Cell::text(t.label.clone().unwrap_or_default()),
            Cell::text(lifts.join(", ")),
            Cell::num(t.total_kg, Unit::Kg, kg),
            Cell::num(t.total_u_kg, Unit::Kg, kg),
        ]);
    }
    out.push(tr.with_note(format!(
        "Grouped by {}; a truck's u sums its lifts' independent terms in quadrature and the identification's as one vector (it does not average out). Motion: {}",
        w.trucks_by,
        w.motion_source.text()
    )));
    out
}
