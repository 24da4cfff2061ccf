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

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use std::path::Path;

use crate::analysis::motion::{Prepared, prepare, travel_since_rest};
use crate::analysis::payload::effective_samples;
use crate::analysis::weighing::load_samples;
use crate::calibrate::dynamics_file::{DynamicsFile, Window, read_table};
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
        // The residuals are correlated over the differentiator's window (and any
        // unmodelled smooth force): scale the covariance by n / n_eff of the worse
        // actuator (lag-1 autocorrelation of its residual series, in time order).
        let mut inflate: Real = 1.0;
        for i in 0..2 {
            let e: Vec<Real> = rows
                .iter()
                .filter(|r| r.actuator == i)
                .map(|r| r.y - r.x.iter().zip(&theta).map(|(x, t)| x * t).sum::<Real>())
                .collect();
            if e.len() > 2 {
                inflate = inflate.max(e.len() as Real / effective_samples(&e));
            }
        }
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
                    .map(|c| cov_s[(r, c)] * chi2 * inflate / (scale[r] * scale[c]))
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

/// The regressors of every sample of every lift.
pub type Regressors = Vec<Vec<Option<dy::Regressor>>>;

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

/// Reads every log of a calibration table, prepares its motion and fits (the stage
/// behind `fit-dynamics`).
pub fn identify(
    m: &Machine,
    kind: ModelKind,
    table: &Path,
    sel: Selection,
    half_s: Real,
) -> anyhow::Result<Identified> {
    let entries = read_table(table)?;
    let mut lifts = Vec::new();
    for e in &entries {
        let (s, _notes) = load_samples(&e.log, None, None, m, false)?;
        lifts.push(Lift {
            name: e
                .log
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default(),
            payload_kg: e.payload_kg,
            data: prepare(m, &s, half_s),
        });
    }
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

/// The text summary of an identification.
pub fn summary(id: &Identified) -> String {
    let f = &id.fit;
    let mut s = format!(
        "fit-dynamics: {} lifts, {} lift rows, {} tilt rows; rank {} of {}, condition {:.3e}\n\
         residual RMS per cylinder: lift {:.0} N, tilt {:.0} N\n\n{:<44} {:>14} {:>12}\n",
        id.lifts.len(),
        f.rows[0],
        f.rows[1],
        f.rank,
        f.names.len(),
        f.condition,
        f.residual_rms_n[0],
        f.residual_rms_n[1],
        "parameter",
        "estimate",
        "std error"
    );
    for (i, n) in f.names.iter().enumerate() {
        s.push_str(&format!(
            "{:<44} {:>14.5e} {:>12.3e}\n",
            n, f.estimate[i], f.se[i]
        ));
    }
    for w in &id.file.weights {
        s.push_str(&format!(
            "test weight {} kg: CoG ({:.3}, {:.3}) m from H in the bucket frame, J_H {:.0} kg m^2\n",
            w.payload_kg, w.cog_x_m, w.cog_z_m, w.inertia_about_h_kg_m2
        ));
    }
    let mut strong = Vec::new();
    for a in 0..f.names.len() {
        for b in a + 1..f.names.len() {
            let d = (f.covariance[a][a] * f.covariance[b][b]).sqrt();
            if d > 0.0 && (f.covariance[a][b] / d).abs() > 0.95 {
                strong.push(format!(
                    "  {} ~ {}: {:+.3}",
                    f.names[a],
                    f.names[b],
                    f.covariance[a][b] / d
                ));
            }
        }
    }
    if !strong.is_empty() {
        s.push_str("correlations above 0.95 (the lifts tell these apart poorly):\n");
        s.push_str(&strong.join("\n"));
        s.push('\n');
    }
    if f.unidentified.is_empty() {
        s.push_str("every parameter is identifiable from these lifts\n");
    }
    for u in &f.unidentified {
        let parts: Vec<String> = u
            .parameters
            .iter()
            .map(|(n, w)| format!("{w:+.2} {n}"))
            .collect();
        s.push_str(&format!(
            "not identifiable: {} (left at 0); would be: {}\n",
            parts.join(", "),
            u.hint
        ));
    }
    let w = &id.file.window;
    s.push_str(&format!(
        "weighing window supported: L1ex {:.3}..{:.3} m, rate up to {:.3} m/s, acceleration up to {:.3} m/s^2\n",
        w.l1ex_min_m, w.l1ex_max_m, w.rate_max_m_per_s, w.accel_max_m_per_s2
    ));
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::dynamics::Motion;

    /// A minimum-jerk move of the lift cylinder from `a` to `b` in `dur` s at 50 Hz,
    /// tilt held at 0.35 m: exact rates and accelerations.
    fn lift_move(a: Real, b: Real, dur: Real) -> Vec<(Real, Motion)> {
        let n = (dur * 50.0) as usize;
        (0..=n)
            .map(|i| {
                let t = i as Real / 50.0;
                let x = t / dur;
                let d = b - a;
                let mo = Motion {
                    q: [a + d * x * x * x * (10.0 - 15.0 * x + 6.0 * x * x), 0.35],
                    qd: [d * 30.0 * x * x * (1.0 - x) * (1.0 - x) / dur, 0.0],
                    qdd: [
                        d * (60.0 * x - 180.0 * x * x + 120.0 * x * x * x) / (dur * dur),
                        0.0,
                    ],
                };
                (t, mo)
            })
            .collect()
    }

    #[test]
    fn friction_is_identified_from_an_up_down_lift_pair() {
        // An empty bucket lifted and lowered at the same (minimum-jerk) speed, forces
        // made by the model's own dynamics with known inertias and lift friction
        // (noise-free): the fit gives the friction back. Half the up-minus-down force
        // is friction (docs/model.md §18); the speed profile separates Coulomb from
        // viscous, the force level the load share.
        let m = Machine::reference();
        let truth = Friction {
            coulomb_extend_n: 1300.0,
            coulomb_retract_n: 900.0,
            load_share: 0.02,
            viscous_n_s_per_m: 3500.0,
        };
        let inertia = {
            let mut i = dy::slender_inertia(&m);
            i[0] = 1600.0;
            i[1] = 35.0;
            i[2] = 700.0;
            i
        };
        let mut lifts = Vec::new();
        for (name, a, b, dur) in [
            ("up", 0.08, 0.75, 3.5),
            ("down", 0.75, 0.08, 3.5),
            ("up fast", 0.08, 0.75, 2.5),
            ("down fast", 0.75, 0.08, 2.5),
        ] {
            let mv = lift_move(a, b, dur);
            let mut data = Prepared::default();
            for (t, mo) in mv {
                let s = dy::state(&m, ModelKind::Analytical, &mo).unwrap();
                let r = dy::regressor(&m, &s);
                let f = r.forces(&inertia, &[0.0; 4]);
                let per = f[0] / m.lift.count as Real;
                // F = per + Fc + mu |F| s + b v, solved for F (F > 0 here).
                let v = mo.qd[0];
                let sgn = v.signum();
                let c = if v > 0.0 {
                    truth.coulomb_extend_n
                } else if v < 0.0 {
                    -truth.coulomb_retract_n
                } else {
                    0.0
                };
                let hyd = if v == 0.0 {
                    per
                } else {
                    (per + c + truth.viscous_n_s_per_m * v) / (1.0 - sgn * truth.load_share)
                };
                data.time.push(t);
                data.motion.push(mo);
                data.force[0].push(hyd);
                data.force[1].push(f[1]);
            }
            lifts.push(Lift {
                name: name.into(),
                payload_kg: 0.0,
                data,
            });
        }
        let (fit, _) = fit(&m, ModelKind::Analytical, &lifts, &Selection::default()).unwrap();
        let got = fit.friction(0);
        assert!((got.coulomb_extend_n - 1300.0).abs() < 1.0, "{got:?}");
        assert!((got.coulomb_retract_n - 900.0).abs() < 1.0, "{got:?}");
        assert!((got.load_share - 0.02).abs() < 1e-4, "{got:?}");
        assert!((got.viscous_n_s_per_m - 3500.0).abs() < 5.0, "{got:?}");
        // The tilt cylinder never slid: its friction is named as not identifiable.
        assert!(fit.rows[1] == 0);
        assert!(
            fit.unidentified
                .iter()
                .any(|u| u.parameters.iter().any(|p| p.0.starts_with("tilt")))
        );
    }
}
