//! `fit-dynamics`: the implement's inertia and per-actuator friction identified from
//! calibration lifts with known loads (docs/model.md §18), by linear least squares.
//!
//! Per sample and actuator i that slides (|rate| above `rate_min`, past its
//! pre-sliding travel), the measured hydraulic force of one cylinder is
//!   F_i = (known_i + sum_b I_b c_ib + p_i . (m, m q_x, m q_z, J_H)) / n_i
//!         + Fc_i(dir) + mu_i |F_i| sgn v_i + b_i v_i,
//! with known_i from the machine file's masses ([`crate::model::dynamics`]), the three
//! main bodies' inertias I_b unknown (the link's and cylinders' slender-bar values
//! known), each test weight's first moment (m q_x, m q_z) and inertia J_H about H
//! unknown (its mass known), and the friction unknown. Rows are weighted by each
//! actuator's residual spread (two passes), the covariance scaled by n / n_eff for
//! the residuals' autocorrelation. The SVD of the column-scaled design gives
//! the rank: directions with a singular value below 1e-7 of the largest are not
//! identifiable from the lifts given, are left at zero and named with the lift that
//! would identify them. Units: N, kg, m, s; forces per cylinder.

use serde::{Deserialize, Serialize};

use std::path::Path;

use crate::calibrate::dynamics_file::{DynamicsFile, Window, read_table};
pub use crate::calibrate::dynamics_solve::solve;
use crate::calibrate::motion::{Gyro, Prepared, prepare_with, sliding_ahead, travel_since_rest};
use crate::calibrate::samples::load_samples_framed;
use crate::machine::Machine;
use crate::math::Real;
use crate::model::dynamics::{self as dy, Friction, NB};
use crate::model::{ModelError, ModelKind};

/// Sample selection of the fit (and of weighing windows).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Selection {
    /// A cylinder slides above this extension rate (m/s).
    pub rate_min_m_per_s: Real,
    /// ... and past this much travel since it stood still or reversed (m).
    pub travel_min_m: Real,
}

impl Default for Selection {
    fn default() -> Selection {
        Selection {
            rate_min_m_per_s: 0.02,
            travel_min_m: 0.01,
        }
    }
}

/// One calibration log: its samples prepared, and the known payload (kg).
pub struct Lift {
    pub name: String,
    pub payload_kg: Real,
    pub data: Prepared,
}

/// A sample's regressor and its change per unit acceleration of each coordinate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleRegressor {
    pub at: dy::Regressor,
    pub per_accel: [dy::Regressor; 2],
}

/// The dynamic regressor of every sample of a prepared log (None where a pose fails).
pub fn regressors(m: &Machine, kind: ModelKind, p: &Prepared) -> Vec<Option<SampleRegressor>> {
    p.motion
        .iter()
        .map(|mo| {
            let ok =
                mo.q.iter()
                    .chain(&mo.qd)
                    .chain(&mo.qdd)
                    .all(|v| v.is_finite());
            if !ok {
                return None;
            }
            dy::state(m, kind, mo).ok().map(|s| SampleRegressor {
                at: dy::regressor(m, &s),
                per_accel: [0, 1].map(|j| dy::regressor_accel_slope(m, &s, j)),
            })
        })
        .collect()
}

/// Names of the parameters in order, for `weights` test weights.
pub fn parameter_names(weights: &[Real]) -> Vec<String> {
    let mut v: Vec<String> = ["boom", "bellcrank", "bucket"]
        .iter()
        .map(|b| format!("inertia {b} [kg m^2]"))
        .collect();
    for w in weights {
        v.push(format!("weight {w} kg: m q_x [kg m]"));
        v.push(format!("weight {w} kg: m q_z [kg m]"));
        v.push(format!("weight {w} kg: J_H [kg m^2]"));
    }
    for a in ["lift", "tilt"] {
        v.push(format!("{a}: Coulomb extending [N]"));
        v.push(format!("{a}: Coulomb retracting [N]"));
        v.push(format!("{a}: load share [1]"));
        v.push(format!("{a}: viscous [N s/m]"));
    }
    v
}

/// The parameter layout: 3 inertias, 3 per test weight, 4 friction per actuator.
fn friction_col(weights: usize, i: usize) -> usize {
    3 + 3 * weights + 4 * i
}

/// One row of the design: actuator, value, columns; and the sample it came from.
#[derive(Debug, Clone)]
pub struct Row {
    pub lift: usize,
    pub sample: usize,
    pub actuator: usize,
    pub y: Real,
    pub x: Vec<Real>,
    /// dx / dqdd_j and dy / dqdd_j (the row is affine in the accelerations) and the
    /// covariance of the sample's acceleration noise ((m/s^2)^2): the bias
    /// compensation of [`solve`].
    pub dx: [Vec<Real>; 2],
    pub dy: [Real; 2],
    pub cov: [[Real; 2]; 2],
}

/// The inertia and test-weight columns of a regressor for actuator `i` (per
/// cylinder; friction columns zero), test weight `w` (its index) if any.
fn dynamic_columns(r: &dy::Regressor, i: usize, w: Option<usize>, np: usize, n: Real) -> Vec<Real> {
    let mut x = vec![0.0; np];
    for b in 0..3 {
        x[b] = r.inertia[i][b] / n;
    }
    if let Some(w) = w {
        for j in 0..3 {
            x[3 + 3 * w + j] = r.payload[i][1 + j] / n;
        }
    }
    x
}

/// The known part of a sample's per-cylinder force: masses, slender minor inertias,
/// the known payload mass. Of a regressor's change per unit acceleration, its change
/// (gravity cancels in the difference).
pub fn known_force(m: &Machine, r: &dy::Regressor, i: usize, payload_kg: Real) -> Real {
    let nominal = dy::slender_inertia(m);
    let counts = [m.lift.count as Real, m.tilt.count as Real];
    let minor: Real = (3..NB).map(|b| r.inertia[i][b] * nominal[b]).sum();
    (r.known[i] + minor + r.payload[i][0] * payload_kg) / counts[i]
}

/// The design rows of all lifts.
pub fn rows(
    m: &Machine,
    lifts: &[Lift],
    regs: &[Vec<Option<SampleRegressor>>],
    weights: &[Real],
    sel: &Selection,
) -> Vec<Row> {
    let np = 3 + 3 * weights.len() + 8;
    let counts = [m.lift.count as Real, m.tilt.count as Real];
    let mut out = Vec::new();
    for (l, lift) in lifts.iter().enumerate() {
        let w = weights.iter().position(|&w| w == lift.payload_kg);
        for i in 0..2 {
            let travel = travel_since_rest(&lift.data, i, sel.rate_min_m_per_s);
            let ahead = sliding_ahead(&lift.data, i, sel.rate_min_m_per_s, lift.data.half_window_s);
            for (k, sr) in regs[l].iter().enumerate() {
                let Some(sr) = sr else { continue };
                let r = &sr.at;
                let v = lift.data.motion[k].qd[i];
                let f = lift.data.force[i][k];
                if !f.is_finite() || !ahead[k] || travel[k] < sel.travel_min_m {
                    continue;
                }
                let mut x = dynamic_columns(r, i, w, np, counts[i]);
                let fc = Friction::columns(v, f);
                let c0 = friction_col(weights.len(), i);
                x[c0..c0 + 4].copy_from_slice(&fc);
                out.push(Row {
                    lift: l,
                    sample: k,
                    actuator: i,
                    y: f - known_force(m, r, i, lift.payload_kg),
                    x,
                    dx: sr
                        .per_accel
                        .map(|d| dynamic_columns(&d, i, w, np, counts[i])),
                    dy: sr
                        .per_accel
                        .map(|d| -known_force(m, &d, i, lift.payload_kg)),
                    cov: lift.data.accel_cov(k),
                });
            }
        }
    }
    out
}

/// A direction of the parameters the lifts do not determine.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Unidentified {
    /// The parameters involved, with their weights in the direction (unit scale).
    pub parameters: Vec<(String, Real)>,
    /// What lift would determine it.
    pub hint: String,
}

/// The fit's result.
#[derive(Debug, Clone, PartialEq)]
pub struct Fit {
    pub names: Vec<String>,
    pub estimate: Vec<Real>,
    pub se: Vec<Real>,
    pub covariance: Vec<Vec<Real>>,
    /// Residual RMS per actuator (N, per cylinder) and rows per actuator.
    pub residual_rms_n: [Real; 2],
    pub rows: [usize; 2],
    pub rank: usize,
    /// Largest / smallest kept singular value of the column-scaled design.
    pub condition: Real,
    pub unidentified: Vec<Unidentified>,
    /// Test weights (kg) in parameter order.
    pub weights: Vec<Real>,
    /// The normal equations were corrected for the acceleration noise (false: the
    /// correction would have left them indefinite, plain least squares was used).
    pub noise_compensated: bool,
}

/// The regressors of every sample of every lift.
pub type Regressors = Vec<Vec<Option<SampleRegressor>>>;

/// Identifies the dynamics from calibration lifts.
pub fn fit(
    m: &Machine,
    kind: ModelKind,
    lifts: &[Lift],
    sel: &Selection,
) -> Result<(Fit, Regressors), ModelError> {
    let mut weights: Vec<Real> = Vec::new();
    for l in lifts {
        if l.payload_kg != 0.0 && !weights.contains(&l.payload_kg) {
            weights.push(l.payload_kg);
        }
    }
    let regs: Vec<_> = lifts.iter().map(|l| regressors(m, kind, &l.data)).collect();
    let names = parameter_names(&weights);
    let rows = rows(m, lifts, &regs, &weights, sel);
    Ok((solve(&rows, &names, &weights), regs))
}

impl Fit {
    /// The friction of actuator i (0 lift, 1 tilt).
    pub fn friction(&self, i: usize) -> Friction {
        let c = friction_col(self.weights.len(), i);
        Friction {
            coulomb_extend_n: self.estimate[c],
            coulomb_retract_n: self.estimate[c + 1],
            load_share: self.estimate[c + 2],
            viscous_n_s_per_m: self.estimate[c + 3],
        }
    }
    /// Every body's inertia (kg m^2): identified main bodies, slender minor ones.
    pub fn inertia(&self, m: &Machine) -> [Real; NB] {
        let mut i = dy::slender_inertia(m);
        i[..3].copy_from_slice(&self.estimate[..3]);
        i
    }
}

/// A calibration table identified: the fit, the lifts and their regressors, the file.
pub struct Identified {
    pub fit: Fit,
    pub lifts: Vec<Lift>,
    pub regs: Regressors,
    pub rows: Vec<Row>,
    pub file: DynamicsFile,
}

/// Reads every log of a calibration table, prepares its motion (from its gyro/IMU
/// channels where it has them, else the differentiator) and fits (the stage behind
/// `fit-dynamics`).
pub fn identify(
    m: &Machine,
    kind: ModelKind,
    table: &Path,
    sel: Selection,
    half_s: Real,
) -> anyhow::Result<Identified> {
    let lifts = read_lifts(m, table, half_s)?
        .into_iter()
        .map(|(l, _)| l)
        .collect();
    identified(m, kind, lifts, sel, half_s, table)
}

/// The calibration lifts `table` names, each prepared (motion, forces) beside the
/// samples it was read into (for a check plot of the log).
pub fn read_lifts(
    m: &Machine,
    table: &Path,
    half_s: Real,
) -> anyhow::Result<Vec<(Lift, crate::calibrate::samples::Samples)>> {
    let entries = read_table(table)?;
    let mut lifts = Vec::new();
    for e in &entries {
        let (s, _notes, _, frame) = load_samples_framed(&e.log, None, None, m, false)?;
        let gyro = Gyro::from_frame(&frame)?;
        let lift = Lift {
            name: e
                .log
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default(),
            payload_kg: e.payload_kg,
            data: prepare_with(m, &s, &gyro, half_s),
        };
        lifts.push((lift, s));
    }
    Ok(lifts)
}

/// Fits prepared calibration lifts into an [`Identified`] (the fit, its rows, the
/// weighing window the lifts cover and the dynamics file naming `table`).
pub fn identified(
    m: &Machine,
    kind: ModelKind,
    lifts: Vec<Lift>,
    sel: Selection,
    half_s: Real,
    table: &Path,
) -> anyhow::Result<Identified> {
    let (fit, regs) = fit(m, kind, &lifts, &sel)?;
    let rows = rows(m, &lifts, &regs, &fit.weights, &sel);
    let mut w = Window {
        l1ex_min_m: Real::INFINITY,
        l1ex_max_m: Real::NEG_INFINITY,
        rate_max_m_per_s: 0.0,
        accel_max_m_per_s2: 0.0,
    };
    for r in rows.iter().filter(|r| r.actuator == 0) {
        let mo = &lifts[r.lift].data.motion[r.sample];
        w.l1ex_min_m = w.l1ex_min_m.min(mo.q[0]);
        w.l1ex_max_m = w.l1ex_max_m.max(mo.q[0]);
        w.rate_max_m_per_s = w.rate_max_m_per_s.max(mo.qd[0].abs());
        w.accel_max_m_per_s2 = w.accel_max_m_per_s2.max(mo.qdd[0].abs());
    }
    if !w.l1ex_min_m.is_finite() {
        anyhow::bail!(
            "{}: no sample of any lift has the lift cylinder sliding (rate above {} m/s); expected lifts up and down",
            table.display(),
            sel.rate_min_m_per_s
        );
    }
    let file = DynamicsFile::new(
        &fit,
        fit.inertia(m),
        &table.display().to_string(),
        kind.name(),
        &m.name,
        sel,
        half_s,
        w,
        lifts.len(),
    );
    Ok(Identified {
        fit,
        lifts,
        regs,
        rows,
        file,
    })
}

impl Fit {
    /// The column of actuator i's first friction parameter.
    pub fn friction_col(&self, i: usize) -> usize {
        friction_col(self.weights.len(), i)
    }
}

/// The modelled per-cylinder force of actuator `i` at sample `k` (N): the dynamics
/// with the identified inertias and test-weight parameters, plus the friction at the
/// sample's rate and measured force while it slides (|rate| >= `rate_min`; none at rest).
pub fn model_force(
    m: &Machine,
    fit: &Fit,
    r: &dy::Regressor,
    data: &Prepared,
    k: usize,
    i: usize,
    payload_kg: Real,
    rate_min: Real,
) -> Real {
    let counts = [m.lift.count as Real, m.tilt.count as Real];
    let mut f = known_force(m, r, i, payload_kg);
    for b in 0..3 {
        f += r.inertia[i][b] * fit.estimate[b] / counts[i];
    }
    if let Some(w) = fit.weights.iter().position(|&w| w == payload_kg) {
        for j in 0..3 {
            f += r.payload[i][1 + j] * fit.estimate[3 + 3 * w + j] / counts[i];
        }
    }
    let v = data.motion[k].qd[i];
    if v.abs() < rate_min {
        return f; // at rest: anywhere in the stiction band
    }
    f + fit.friction(i).force(v, data.force[i][k])
}

#[cfg(test)]
#[path = "dynamics_synth_tests.rs"]
pub(crate) mod synth_tests;
#[cfg(test)]
#[path = "dynamics_tests.rs"]
mod tests;
