//! The dynamics file (TOML, schema 1) that `fit-dynamics` writes and `payload
//! --dynamics` reads: every body's inertia (kg m^2), per-actuator friction (N per
//! cylinder), the weighing window the identification supports, the fit's statistics
//! and the parameter covariance (for correlated uncertainty budgets); and the
//! calibration table reader (csv: `log`, `payload [kg]`). Units in key suffixes.

use std::path::{Path, PathBuf};

use anyhow::bail;
use serde::{Deserialize, Serialize};

use crate::calibrate::dynamics::{Fit, Selection, Unidentified};
use crate::math::Real;
use crate::model::dynamics::{BODY_NAMES, Friction, NB};

/// The schema this build writes and reads.
pub const SCHEMA: u32 = 1;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DynamicsFile {
    pub schema: u32,
    /// The calibration table the fit came from.
    pub table: String,
    /// The model that gave the kinematics ("analytical" or "numerical").
    pub model: String,
    /// The machine's name.
    pub machine: String,
    /// The bodies in order and their inertia about the CoG (kg m^2); the first three
    /// identified, the rest slender-bar values.
    pub bodies: Vec<String>,
    pub inertia_kg_m2: Vec<Real>,
    pub lift_friction: Friction,
    pub tilt_friction: Friction,
    pub selection: Selection,
    /// Savitzky-Golay half window (s) of the rates and accelerations.
    pub half_window_s: Real,
    pub window: Window,
    pub fit: FitSummary,
    pub weights: Vec<TestWeight>,
    pub unidentified: Vec<UnidentifiedOut>,
}

/// What the calibration lifts covered: the weighing window must stay inside it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Window {
    pub l1ex_min_m: Real,
    pub l1ex_max_m: Real,
    pub rate_max_m_per_s: Real,
    pub accel_max_m_per_s2: Real,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FitSummary {
    pub lifts: usize,
    pub rows_lift: usize,
    pub rows_tilt: usize,
    pub residual_rms_lift_n: Real,
    pub residual_rms_tilt_n: Real,
    pub rank: usize,
    pub condition: Real,
    pub parameters: Vec<String>,
    pub estimate: Vec<Real>,
    pub standard_error: Vec<Real>,
    pub covariance: Vec<Vec<Real>>,
}

/// A calibration weight: known mass, identified CoG (bucket frame from H) and J_H.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TestWeight {
    pub payload_kg: Real,
    pub cog_x_m: Real,
    pub cog_z_m: Real,
    pub inertia_about_h_kg_m2: Real,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UnidentifiedOut {
    pub parameters: Vec<String>,
    pub direction: Vec<Real>,
    pub hint: String,
}

impl DynamicsFile {
    /// Builds the file from a fit.
    pub fn new(
        fit: &Fit,
        inertia: [Real; NB],
        table: &str,
        model: &str,
        machine: &str,
        sel: Selection,
        half_window_s: Real,
        window: Window,
        lifts: usize,
    ) -> DynamicsFile {
        let weights = fit
            .weights
            .iter()
            .enumerate()
            .map(|(w, &kg)| {
                let c = 3 + 3 * w;
                TestWeight {
                    payload_kg: kg,
                    cog_x_m: fit.estimate[c] / kg,
                    cog_z_m: fit.estimate[c + 1] / kg,
                    inertia_about_h_kg_m2: fit.estimate[c + 2],
                }
            })
            .collect();
        DynamicsFile {
            schema: SCHEMA,
            table: table.to_string(),
            model: model.to_string(),
            machine: machine.to_string(),
            bodies: BODY_NAMES.iter().map(|s| s.to_string()).collect(),
            inertia_kg_m2: inertia.to_vec(),
            lift_friction: fit.friction(0),
            tilt_friction: fit.friction(1),
            selection: sel,
            half_window_s,
            window,
            fit: FitSummary {
                lifts,
                rows_lift: fit.rows[0],
                rows_tilt: fit.rows[1],
                residual_rms_lift_n: fit.residual_rms_n[0],
                residual_rms_tilt_n: fit.residual_rms_n[1],
                rank: fit.rank,
                condition: fit.condition,
                parameters: fit.names.clone(),
                estimate: fit.estimate.clone(),
                standard_error: fit.se.clone(),
                covariance: fit.covariance.clone(),
            },
            weights,
            unidentified: fit.unidentified.iter().map(unid_out).collect(),
        }
    }

    /// The inertias as an array in body order.
    pub fn inertia(&self) -> [Real; NB] {
        let mut out = [0.0; NB];
        out.copy_from_slice(&self.inertia_kg_m2[..NB]);
        out
    }

    /// The TOML text with its header comment.
    pub fn to_toml(&self, synthetic: bool) -> String {
        let mut s = String::from(
            "# loadercal dynamics (schema 1), written by `loadercal fit-dynamics`: inertia and\n# friction identified from calibration lifts (docs/model.md §18). Forces per cylinder.\n",
        );
        if synthetic {
            s.push_str("# The calibration lifts are SYNTHETIC (made by `loadercal synth-dynamics`), so is this file.\n");
        }
        s.push_str(&toml::to_string(self).expect("the dynamics file serialises"));
        s
    }

    /// Reads and checks a dynamics file.
    pub fn load(path: &Path) -> anyhow::Result<DynamicsFile> {
        let text = crate::input::read_text(path, "the dynamics file")?;
        let f: DynamicsFile = crate::input::parse_toml(&text, &path.display().to_string())?;
        if f.schema != SCHEMA {
            bail!(
                "{}: schema {} is not supported (expected {SCHEMA})",
                path.display(),
                f.schema
            );
        }
        if f.inertia_kg_m2.len() != NB || f.inertia_kg_m2.iter().any(|v| !v.is_finite()) {
            bail!(
                "{}: inertia_kg_m2 has {} values; expected {NB} finite ones ({})",
                path.display(),
                f.inertia_kg_m2.len(),
                BODY_NAMES.join(", ")
            );
        }
        Ok(f)
    }
}

fn unid_out(u: &Unidentified) -> UnidentifiedOut {
    UnidentifiedOut {
        parameters: u.parameters.iter().map(|p| p.0.clone()).collect(),
        direction: u.parameters.iter().map(|p| p.1).collect(),
        hint: u.hint.clone(),
    }
}

/// One row of a calibration table: the log (resolved against the table's folder) and
/// the known payload (kg).
#[derive(Debug, Clone, PartialEq)]
pub struct TableRow {
    pub log: PathBuf,
    pub payload_kg: Real,
}

/// Reads a calibration table (csv): a header with `log` and `payload [kg]` (or
/// `[t]`, `[lb]`), one row per log; `#` lines are comments.
pub fn read_table(path: &Path) -> anyhow::Result<Vec<TableRow>> {
    let text = crate::input::read_text(path, "the calibration table")?;
    let base = path.parent().unwrap_or(Path::new("."));
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
    let Some((_, header)) = lines.next() else {
        bail!(
            "{}: empty table; expected columns `log` and `payload [kg]`",
            path.display()
        );
    };
    let cols: Vec<String> = header
        .split(',')
        .map(|c| c.trim().to_ascii_lowercase())
        .collect();
    let log_col = cols.iter().position(|c| c == "log");
    let pay = cols.iter().position(|c| c.starts_with("payload"));
    let (Some(lc), Some(pc)) = (log_col, pay) else {
        bail!(
            "{}: header `{header}`: expected columns `log` and `payload [kg]`",
            path.display()
        );
    };
    let unit = cols[pc]
        .split_once('[')
        .map(|(_, u)| u.trim_end_matches(']').trim().to_string())
        .unwrap_or_else(|| "kg".into());
    let scale = match unit.as_str() {
        "kg" => 1.0,
        "t" => 1000.0,
        "lb" => 0.453_592_37,
        other => bail!(
            "{}: payload unit [{other}]: expected kg, t or lb",
            path.display()
        ),
    };
    let mut out = Vec::new();
    for (n, line) in lines {
        let cells: Vec<&str> = line.split(',').map(|c| c.trim()).collect();
        let (Some(log), Some(p)) = (cells.get(lc), cells.get(pc)) else {
            bail!(
                "{}: row {}: expected {} cells",
                path.display(),
                n + 1,
                cols.len()
            );
        };
        let v: Real = p
            .parse()
            .ok()
            .filter(|v: &Real| v.is_finite() && *v >= 0.0)
            .ok_or_else(|| {
                anyhow::anyhow!(
                    "{}: row {}, column {}: expected a payload >= 0, found \"{p}\"",
                    path.display(),
                    n + 1,
                    pc + 1
                )
            })?;
        out.push(TableRow {
            log: base.join(log),
            payload_kg: v * scale,
        });
    }
    if out.is_empty() {
        bail!("{}: no calibration lifts listed", path.display());
    }
    Ok(out)
}
