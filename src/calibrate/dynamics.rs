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
//! actuator's residual spread (two passes). The SVD of the column-scaled design gives
//! the rank: directions with a singular value below 1e-7 of the largest are not
//! identifiable from the lifts given, are left at zero and named with the lift that
//! would identify them. Units: N, kg, m, s; forces per cylinder.

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::analysis::motion::{Prepared, travel_since_rest};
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

/// The dynamic regressor of every sample of a prepared log (None where a pose fails).
pub fn regressors(m: &Machine, kind: ModelKind, p: &Prepared) -> Vec<Option<dy::Regressor>> {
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
            dy::state(m, kind, mo).ok().map(|s| dy::regressor(m, &s))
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
}

/// The known part of a sample's per-cylinder force: masses, slender minor inertias,
/// the known payload mass.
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
    regs: &[Vec<Option<dy::Regressor>>],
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
            for (k, r) in regs[l].iter().enumerate() {
                let Some(r) = r else { continue };
                let v = lift.data.motion[k].qd[i];
                let f = lift.data.force[i][k];
                if !f.is_finite() || v.abs() < sel.rate_min_m_per_s || travel[k] < sel.travel_min_m
                {
                    continue;
                }
                let mut x = vec![0.0; np];
                for b in 0..3 {
                    x[b] = r.inertia[i][b] / counts[i];
                }
                if let Some(w) = w {
                    for j in 0..3 {
                        x[3 + 3 * w + j] = r.payload[i][1 + j] / counts[i];
                    }
                }
                let fc = Friction::columns(v, f);
                let c0 = friction_col(weights.len(), i);
                x[c0..c0 + 4].copy_from_slice(&fc);
                out.push(Row {
                    lift: l,
                    sample: k,
                    actuator: i,
                    y: f - known_force(m, r, i, lift.payload_kg),
                    x,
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
}

fn hint(name: &str) -> &'static str {
    if name.starts_with("tilt") {
        "move the tilt cylinder both ways (curl and dump) at two or more speeds, boom held"
    } else if name.starts_with("lift") {
        "lift and lower the boom at two or more speeds through the range"
    } else if name.starts_with("weight") {
        "lift the test weight at two speeds with the bucket at two tilt angles"
    } else {
        "add a tilt cycle at two boom heights (separates the bellcrank and bucket inertias from the boom's)"
    }
}

/// Weighted least squares with SVD rank detection.
pub fn solve(rows: &[Row], names: &[String], weights: &[Real]) -> Fit {
    let np = names.len();
    let mut sigma = [1.0; 2];
    let mut result = None;
    for _pass in 0..2 {
        let n = rows.len();
        let a = DMatrix::from_fn(n, np, |r, c| rows[r].x[c] / sigma[rows[r].actuator]);
        let y = DVector::from_fn(n, |r, _| rows[r].y / sigma[rows[r].actuator]);
        let scale: Vec<Real> = (0..np)
            .map(|c| {
                let s = a.column(c).norm();
                if s > 0.0 { s } else { 1.0 }
            })
            .collect();
        let mut as_ = a.clone();
        for c in 0..np {
            as_.column_mut(c).scale_mut(1.0 / scale[c]);
        }
        let svd = as_.svd(true, true);
        let (u, vt) = (svd.u.as_ref().unwrap(), svd.v_t.as_ref().unwrap());
        let smax = svd.singular_values.max();
        let keep: Vec<bool> = svd
            .singular_values
            .iter()
            .map(|&s| s > 1e-7 * smax && s > 0.0)
            .collect();
        let mut z = DVector::zeros(np);
        let mut cov_s = DMatrix::zeros(np, np);
        let mut unid = Vec::new();
        for (j, &k) in keep.iter().enumerate() {
            let vj = vt.row(j).transpose();
            if k {
                let s = svd.singular_values[j];
                z += &vj * (u.column(j).dot(&y) / s);
                cov_s += &vj * vj.transpose() / (s * s);
            } else {
                let mut parts: Vec<(String, Real)> = (0..np)
                    .filter(|&c| vj[c].abs() > 0.05)
                    .map(|c| (names[c].clone(), vj[c]))
                    .collect();
                parts.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()));
                let h = parts.first().map(|p| hint(&p.0)).unwrap_or("");
                unid.push(Unidentified {
                    parameters: parts,
                    hint: h.to_string(),
                });
            }
        }
        let theta: Vec<Real> = (0..np).map(|c| z[c] / scale[c]).collect();
        // Residuals per actuator (unweighted N).
        let mut ss = [0.0; 2];
        let mut cnt = [0usize; 2];
        for r in rows {
            let e = r.y - r.x.iter().zip(&theta).map(|(x, t)| x * t).sum::<Real>();
            ss[r.actuator] += e * e;
            cnt[r.actuator] += 1;
        }
        let rms = [0, 1].map(|i| {
            if cnt[i] > 0 {
                (ss[i] / cnt[i] as Real).sqrt()
            } else {
                0.0
            }
        });
        let rank = keep.iter().filter(|&&k| k).count();
        let dof = (n as Real - rank as Real).max(1.0);
        // Weighted residual variance (1 when the weights are right).
        let chi2: Real = rows
            .iter()
            .map(|r| {
                let e = r.y - r.x.iter().zip(&theta).map(|(x, t)| x * t).sum::<Real>();
                (e / sigma[r.actuator]).powi(2)
            })
            .sum::<Real>()
            / dof;
        let cov: Vec<Vec<Real>> = (0..np)
            .map(|r| {
                (0..np)
                    .map(|c| cov_s[(r, c)] * chi2 / (scale[r] * scale[c]))
                    .collect()
            })
            .collect();
        let se = (0..np).map(|c| cov[c][c].sqrt()).collect();
        let kept: Vec<Real> = svd
            .singular_values
            .iter()
            .zip(&keep)
            .filter(|(_, k)| **k)
            .map(|(s, _)| *s)
            .collect();
        let smin = kept.iter().cloned().fold(Real::INFINITY, Real::min);
        result = Some(Fit {
            names: names.to_vec(),
            estimate: theta,
            se,
            covariance: cov,
            residual_rms_n: rms,
            rows: cnt,
            rank,
            condition: smax / smin,
            unidentified: unid,
            weights: weights.to_vec(),
        });
        for i in 0..2 {
            if rms[i] > 0.0 {
                sigma[i] = rms[i];
            }
        }
    }
    result.expect("two passes ran")
}

/// Identifies the dynamics from calibration lifts.
pub fn fit(
    m: &Machine,
    kind: ModelKind,
    lifts: &[Lift],
    sel: &Selection,
) -> Result<(Fit, Vec<Vec<Option<dy::Regressor>>>), ModelError> {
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
