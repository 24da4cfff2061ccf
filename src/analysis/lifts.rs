//! In-motion weighing (docs/model.md §18, `payload --dynamics`): every lift (the boom
//! rising in one motion, out of contact) weighed with the cylinder forces corrected
//! for the identified friction and inertia, and the payload's own inertia in the
//! estimate: over the weighing window the per-sample equations
//!   n_i (F_i - friction_i) - known_i - sum_b I_b c_ib - J_H p_i3 = p_i . (m, m q_x, m q_z)
//! (both actuators; q in the bucket frame from H) are solved by weighted least squares,
//! J_H = m (|q|^2 + k^2) iterated. A cylinder at rest keeps the friction of its last
//! sliding direction (pre-sliding memory). Rejections, each with its reason:
//! `reversal` (the boom stopped or reversed within the lift), `acceleration` (most of
//! the window beyond the identified acceleration), `stroke end`, `contact` (residual
//! beyond 3x the identification's), `short` (window under 0.5 s).
//! Units: s, m, kg, N (forces per cylinder as measured, totals in the equations).

use nalgebra::{Matrix3, Vector3};
use serde::Serialize;

use crate::calibrate::dynamics::known_force;
use crate::calibrate::dynamics_file::DynamicsFile;
use crate::calibrate::motion::{Prepared, travel_since_rest};
use crate::machine::Machine;
use crate::math::Real;
use crate::math::effective_samples;
use crate::model::dynamics::{self as dy, Friction};
use crate::model::{ModelKind, Options};

/// Settings of the weigher.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// Consecutive lifts with no gap longer than this (s) are one truck.
    pub truck_gap_s: Real,
    /// Radius of gyration (m) assumed for a load about its CoG (J_H = m (|q|^2 + k^2)).
    pub payload_gyration_m: Real,
}

/// The standard uncertainty budget of one lift (kg).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct Budget {
    pub noise_kg: Real,
    /// From the identified parameters' covariance (correlated between lifts).
    pub identification_kg: Real,
    /// A cylinder at rest: its friction within the stiction band.
    pub stiction_kg: Real,
    /// The load's own radius of gyration (+-50 %).
    pub payload_inertia_kg: Real,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WindowOut {
    pub start_s: Real,
    pub end_s: Real,
    pub l1ex_from_m: Real,
    pub l1ex_to_m: Real,
    pub samples: usize,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Quality {
    /// Why the lift was not weighed; None when it was.
    pub rejected: Option<String>,
    pub residual_rms_lift_n: Real,
    pub residual_rms_tilt_n: Real,
    /// The load's CoG found (bucket frame from H, m).
    pub cog_x_m: Real,
    pub cog_z_m: Real,
}

/// One lift weighed (or rejected).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Lift {
    pub start_s: Real,
    pub end_s: Real,
    pub payload_kg: Option<Real>,
    pub payload_u_kg: Option<Real>,
    pub budget: Budget,
    pub quasi_static_kg: Option<Real>,
    pub window: Option<WindowOut>,
    pub quality: Quality,
    /// dm/dtheta (kg per parameter unit), for correlated sums.
    #[serde(skip)]
    pub gradient: Vec<Real>,
}

/// The candidate lifts: maximal runs with the lift rate above `rate_min` that raise
/// the boom by at least `min_rise` (m). Returns (first, last, stalled) where stalled
/// marks a run that another run follows or precedes within `join_s`.
fn candidates(
    p: &Prepared,
    rate_min: Real,
    min_rise: Real,
    join_s: Real,
) -> Vec<(usize, usize, bool)> {
    let mut runs = Vec::new();
    let mut start = None;
    for (i, mo) in p.motion.iter().enumerate() {
        let up = mo.qd[0].is_finite() && mo.qd[0] > rate_min;
        match (up, start) {
            (true, None) => start = Some(i),
            (false, Some(s)) => {
                runs.push((s, i - 1));
                start = None;
            }
            _ => {}
        }
    }
    if let Some(s) = start {
        runs.push((s, p.motion.len() - 1));
    }
    let rise = |(a, b): (usize, usize)| p.motion[b].q[0] - p.motion[a].q[0];
    let big: Vec<(usize, usize)> = runs.into_iter().filter(|&r| rise(r) >= min_rise).collect();
    (0..big.len())
        .map(|k| {
            let (a, b) = big[k];
            let near_prev = k > 0 && p.time[a] - p.time[big[k - 1].1] < join_s;
            let near_next = k + 1 < big.len() && p.time[big[k + 1].0] - p.time[b] < join_s;
            (a, b, near_prev || near_next)
        })
        .collect()
}

/// The friction (N per cylinder) and its columns for actuator i at sample k: sliding,
/// or at rest with the memory of the last sliding direction `last`.
fn friction_at(
    fr: &Friction,
    v: Real,
    f: Real,
    sliding: bool,
    last: Real,
) -> (Real, [Real; 4], Real) {
    if sliding {
        (fr.force(v, f), Friction::columns(v, f), 0.0)
    } else if last != 0.0 {
        let c = Friction::columns(last, f);
        let v = fr.force(last, f) - fr.viscous_n_s_per_m * last;
        (v, [c[0], c[1], c[2], 0.0], 0.25 * v.abs())
    } else {
        let band = 0.5 * (fr.coulomb_extend_n + fr.coulomb_retract_n);
        (0.0, [0.0; 4], band / 3f64.sqrt())
    }
}

/// Weighs every lift of a prepared log.
pub fn weigh(
    m: &Machine,
    kind: ModelKind,
    d: &DynamicsFile,
    p: &Prepared,
    st: &Settings,
) -> Vec<Lift> {
    let sel = d.selection;
    let w = d.window;
    let span = w.l1ex_max_m - w.l1ex_min_m;
    let travel = [
        travel_since_rest(p, 0, sel.rate_min_m_per_s),
        travel_since_rest(p, 1, sel.rate_min_m_per_s),
    ];
    let log = LogCtx {
        m,
        kind,
        d,
        p,
        travel: &travel,
    };
    candidates(p, sel.rate_min_m_per_s, 0.25 * span, 2.0)
        .into_iter()
        .map(|(a, b, stalled)| {
            let mut lift = weigh_one(&log, a, b, st);
            if stalled && lift.quality.rejected.is_none() {
                reject(
                    &mut lift,
                    "reversal: the boom stopped or reversed within the lift",
                );
            }
            lift
        })
        .collect()
}

fn reject(l: &mut Lift, why: &str) {
    l.quality.rejected = Some(why.to_string());
    l.payload_kg = None;
    l.payload_u_kg = None;
}

/// The direction (+1, -1) the tilt cylinder last slid in before sample `a`, or 0.
fn last_direction(p: &Prepared, i: usize, a: usize, rate_min: Real) -> Real {
    (0..a)
        .rev()
        .map(|k| p.motion[k].qd[i])
        .find(|v| v.abs() >= rate_min)
        .map(|v| v.signum())
        .unwrap_or(0.0)
}

/// What every lift of one log is weighed with: the machine, the model, the
/// identified dynamics, the prepared motion and each cylinder's travel since rest (m).
struct LogCtx<'a> {
    m: &'a Machine,
    kind: ModelKind,
    d: &'a DynamicsFile,
    p: &'a Prepared,
    travel: &'a [Vec<Real>; 2],
}

fn weigh_one(log: &LogCtx, a: usize, b: usize, st: &Settings) -> Lift {
    let LogCtx {
        m, d, p, travel, ..
    } = *log;
    let (sel, w) = (d.selection, d.window);
    let mut lift = Lift {
        start_s: p.time[a],
        end_s: p.time[b],
        payload_kg: None,
        payload_u_kg: None,
        budget: Budget::default(),
        quasi_static_kg: None,
        window: None,
        quality: Quality {
            rejected: None,
            residual_rms_lift_n: Real::NAN,
            residual_rms_tilt_n: Real::NAN,
            cog_x_m: Real::NAN,
            cog_z_m: Real::NAN,
        },
        gradient: Vec::new(),
    };
    let in_range: Vec<usize> = (a..=b)
        .filter(|&k| {
            let mo = &p.motion[k];
            mo.q[0] >= w.l1ex_min_m && mo.q[0] <= w.l1ex_max_m && travel[0][k] >= sel.travel_min_m
        })
        .collect();
    let idx: Vec<usize> = in_range
        .iter()
        .copied()
        .filter(|&k| p.motion[k].qdd[0].abs() <= 1.25 * w.accel_max_m_per_s2)
        .filter(|&k| p.force[0][k].is_finite() && p.force[1][k].is_finite())
        .collect();
    if in_range.len() >= 4 && idx.len() * 2 < in_range.len() {
        reject(
            &mut lift,
            "acceleration: most of the window beyond the identified acceleration",
        );
        return lift;
    }
    let dur = idx
        .last()
        .zip(idx.first())
        .map(|(l, f)| p.time[*l] - p.time[*f])
        .unwrap_or(0.0);
    if dur < 0.5 {
        reject(&mut lift, "short: the weighing window lasts under 0.5 s");
        return lift;
    }
    let stroke_margin = 0.005;
    if idx.iter().any(|&k| {
        let q = p.motion[k].q[0];
        q < stroke_margin || q > m.lift.stroke - stroke_margin
    }) {
        reject(
            &mut lift,
            "stroke end: the lift cylinder is within 5 mm of its end",
        );
        return lift;
    }
    let (first, last) = (idx[0], *idx.last().unwrap());
    lift.window = Some(WindowOut {
        start_s: p.time[first],
        end_s: p.time[last],
        l1ex_from_m: p.motion[first].q[0],
        l1ex_to_m: p.motion[last].q[0],
        samples: idx.len(),
    });
    solve_window(log, &idx, a, st, &mut lift);
    lift
}

/// One equation of a weighing window: value, payload columns, weight 1/sigma, the
/// parameter columns (inertia 3, friction of its actuator 4), actuator, at-rest
/// friction uncertainty (N total).
struct Eq {
    y: Real,
    a: [Real; 3],
    jh: Real,
    sigma: Real,
    phi: [Real; 7],
    actuator: usize,
    u_rest: Real,
}

/// Weighted least squares of (m, m q_x, m q_z) with J_H = m (|q|^2 + k^2) iterated;
/// returns the solution and g = d x / d y_r (3 rows per equation).
fn solve_eqs(eqs: &[Eq], k: Real) -> Option<(Vector3<Real>, Vec<Vector3<Real>>)> {
    let mut x = Vector3::zeros();
    let mut jh = 0.0;
    for _ in 0..4 {
        let mut ata = Matrix3::zeros();
        let mut aty = Vector3::zeros();
        for e in eqs {
            let a = Vector3::from(e.a) / e.sigma;
            ata += a * a.transpose();
            aty += a * ((e.y - e.jh * jh) / e.sigma);
        }
        let inv = ata.try_inverse()?;
        x = inv * aty;
        if x[0].abs() < 1e-6 {
            break;
        }
        let q2 = (x[1] * x[1] + x[2] * x[2]) / (x[0] * x[0]);
        jh = x[0] * (q2 + k * k);
    }
    let mut ata = Matrix3::zeros();
    for e in eqs {
        let a = Vector3::from(e.a) / e.sigma;
        ata += a * a.transpose();
    }
    let inv = ata.try_inverse()?;
    let g = eqs
        .iter()
        .map(|e| inv * (Vector3::from(e.a) / (e.sigma * e.sigma)))
        .collect();
    Some((x, g))
}

/// The window's per-sample equations (both actuators) and the quasi-static
/// masses weighed at the same samples.
fn window_equations(
    log: &LogCtx,
    idx: &[usize],
    a: usize,
    sig_fit: [Real; 2],
) -> (Vec<Eq>, Vec<Real>) {
    let LogCtx {
        m,
        kind,
        d,
        p,
        travel,
    } = *log;
    let sel = d.selection;
    let counts = [m.lift.count as Real, m.tilt.count as Real];
    let fr = [d.lift_friction, d.tilt_friction];
    let inertia = d.inertia();
    let last = [
        last_direction(p, 0, a, sel.rate_min_m_per_s),
        last_direction(p, 1, a, sel.rate_min_m_per_s),
    ];
    let mut eqs = Vec::new();
    let mut qs = Vec::new();
    for &k in idx {
        let mo = &p.motion[k];
        let Ok(s) = dy::state(m, kind, mo) else {
            continue;
        };
        let r = dy::regressor(m, &s);
        for i in 0..2 {
            let f = p.force[i][k];
            let v = mo.qd[i];
            let sliding = v.abs() >= sel.rate_min_m_per_s && travel[i][k] >= sel.travel_min_m;
            let (fric, cols, u_rest) = friction_at(&fr[i], v, f, sliding, last[i]);
            let known = counts[i] * known_force(m, &r, i, 0.0)
                + (0..3).map(|b| r.inertia[i][b] * inertia[b]).sum::<Real>();
            let mut phi = [0.0; 7];
            phi[..3].copy_from_slice(&r.inertia[i][..3]);
            for c in 0..4 {
                phi[3 + c] = counts[i] * cols[c];
            }
            eqs.push(Eq {
                y: counts[i] * (f - fric) - known,
                a: [r.payload[i][0], r.payload[i][1], r.payload[i][2]],
                jh: r.payload[i][3],
                sigma: counts[i] * sig_fit[i],
                phi,
                actuator: i,
                u_rest: counts[i] * u_rest,
            });
        }
        let wq = crate::model::weigh::weigh(
            m,
            kind,
            &s.pose,
            counts[0] * p.force[0][k],
            counts[1] * p.force[1][k],
            Options { minor_masses: true },
        );
        if let Ok(wq) = wq {
            qs.push(wq.mass);
        }
    }
    (eqs, qs)
}

/// The residuals of the solution `x` (J_H from it with gyration `k`): per actuator,
/// per cylinder (N), and of every equation in totals (N).
fn residuals(
    eqs: &[Eq],
    x: &Vector3<Real>,
    k: Real,
    counts: [Real; 2],
) -> ([Vec<Real>; 2], Vec<Real>) {
    let jh = if x[0].abs() > 1e-6 {
        x[0] * ((x[1] * x[1] + x[2] * x[2]) / (x[0] * x[0]) + k * k)
    } else {
        0.0
    };
    let mut res = [Vec::new(), Vec::new()];
    let mut e_tot = Vec::with_capacity(eqs.len());
    for e in eqs {
        let fit = e.a[0] * x[0] + e.a[1] * x[1] + e.a[2] * x[2] + e.jh * jh;
        e_tot.push(e.y - fit);
        res[e.actuator].push((e.y - fit) / counts[e.actuator]);
    }
    (res, e_tot)
}

/// The uncertainty budget of the mass (kg) and dm/dtheta over the fit's parameters
/// (inertia, friction): noise from the residuals inflated for their autocorrelation
/// (n / n_eff), identification from the fit's covariance, stiction, and the load's
/// radius of gyration +-50 %.
fn window_budget(
    d: &DynamicsFile,
    eqs: &[Eq],
    g: &[Vector3<Real>],
    res: &[Vec<Real>; 2],
    e_tot: &[Real],
    k: Real,
) -> (Budget, Vec<Real>) {
    // Noise: m = sum_r g_r y_r, var from the residuals, inflated for their
    // autocorrelation (n / n_eff).
    let n_eff = effective_samples(&res[0]).min(effective_samples(&res[1]));
    let n = res[0].len().max(1) as Real;
    let var: Real = g.iter().zip(e_tot).map(|(g, e)| (g[0] * e).powi(2)).sum();
    let noise = (var * n / n_eff).sqrt();
    // Identification: dm/dtheta over the fit's parameters (inertia, friction).
    let np = d.fit.parameters.len();
    let nw = d.weights.len();
    let mut grad = vec![0.0; np];
    let mut stiction = 0.0;
    for (r, e) in eqs.iter().enumerate() {
        let gm = g[r][0];
        for b in 0..3 {
            grad[b] -= gm * e.phi[b];
        }
        let c0 = 3 + 3 * nw + 4 * e.actuator;
        for c in 0..4 {
            if c0 + c < np {
                grad[c0 + c] -= gm * e.phi[3 + c];
            }
        }
        stiction += gm * e.u_rest;
    }
    let cov = &d.fit.covariance;
    let mut ident = 0.0;
    for i in 0..np {
        for j in 0..np {
            ident += grad[i] * cov[i][j] * grad[j];
        }
    }
    let inertia_u = match (solve_eqs(eqs, 1.5 * k), solve_eqs(eqs, 0.5 * k)) {
        (Some((a, _)), Some((b, _))) => 0.5 * (a[0] - b[0]).abs(),
        _ => 0.0,
    };
    let budget = Budget {
        noise_kg: noise,
        identification_kg: ident.max(0.0).sqrt(),
        stiction_kg: stiction.abs(),
        payload_inertia_kg: inertia_u,
    };
    (budget, grad)
}

/// Weigh one lift over its window: the equations, their weighted least squares, the
/// quality (residuals, CoG) and the budget; rejected as `short` (singular) or
/// `contact` (residual beyond 3x the identification's).
fn solve_window(log: &LogCtx, idx: &[usize], a: usize, st: &Settings, lift: &mut Lift) {
    let (m, d) = (log.m, log.d);
    let counts = [m.lift.count as Real, m.tilt.count as Real];
    let sig_fit = [d.fit.residual_rms_lift_n, d.fit.residual_rms_tilt_n]
        .map(|s| if s > 0.0 { s } else { 1000.0 });
    let (eqs, qs) = window_equations(log, idx, a, sig_fit);
    if !qs.is_empty() {
        lift.quasi_static_kg = Some(qs.iter().sum::<Real>() / qs.len() as Real);
    }
    let k = st.payload_gyration_m;
    let Some((x, g)) = solve_eqs(&eqs, k) else {
        reject(
            lift,
            "short: the weighing equations are singular over the window",
        );
        return;
    };
    // Residuals and the contact test.
    let (res, e_tot) = residuals(&eqs, &x, k, counts);
    let rms = |v: &[Real]| (v.iter().map(|x| x * x).sum::<Real>() / v.len().max(1) as Real).sqrt();
    lift.quality.residual_rms_lift_n = rms(&res[0]);
    lift.quality.residual_rms_tilt_n = rms(&res[1]);
    lift.quality.cog_x_m = x[1] / x[0];
    lift.quality.cog_z_m = x[2] / x[0];
    let (budget, grad) = window_budget(d, &eqs, &g, &res, &e_tot, k);
    lift.budget = budget;
    let b = &lift.budget;
    lift.payload_kg = Some(x[0]);
    lift.payload_u_kg = Some(
        (b.noise_kg.powi(2)
            + b.identification_kg.powi(2)
            + b.stiction_kg.powi(2)
            + b.payload_inertia_kg.powi(2))
        .sqrt(),
    );
    lift.gradient = grad;
    let limit = 3.0;
    if lift.quality.residual_rms_lift_n > limit * sig_fit[0]
        || lift.quality.residual_rms_tilt_n > limit * sig_fit[1]
    {
        reject(
            lift,
            "contact: the forces do not fit a free load (residual beyond 3x the identification's)",
        );
    }
}

/// The readable summary.
pub fn text(lifts: &[Lift], trucks: &[Truck]) -> String {
    let mut s = format!(
        "{} lifts found, {} weighed in motion\n{:>4} {:>9} {:>9} {:>11} {:>9} {:>14}  quality\n",
        lifts.len(),
        lifts.iter().filter(|l| l.payload_kg.is_some()).count(),
        "lift",
        "start [s]",
        "end [s]",
        "payload [kg]",
        "u [kg]",
        "static [kg]"
    );
    let f = |v: Option<Real>| v.map(|v| format!("{v:.1}")).unwrap_or_else(|| "-".into());
    for (i, l) in lifts.iter().enumerate() {
        s.push_str(&format!(
            "{:>4} {:>9.2} {:>9.2} {:>11} {:>9} {:>14}  {}\n",
            i + 1,
            l.start_s,
            l.end_s,
            f(l.payload_kg),
            f(l.payload_u_kg),
            f(l.quasi_static_kg),
            l.quality.rejected.as_deref().unwrap_or("ok")
        ));
    }
    for (i, t) in trucks.iter().enumerate() {
        let label = t
            .label
            .as_ref()
            .map(|l| format!(" ({l})"))
            .unwrap_or_default();
        s.push_str(&format!(
            "truck {}{label}: lifts {:?}, total {:.1} kg +- {:.1} kg\n",
            i + 1,
            t.lifts,
            t.total_kg,
            t.total_u_kg
        ));
    }
    s
}

/// What `payload --dynamics` found (also its JSON, `lifts.json`).
#[derive(Debug, Clone, Serialize)]
pub struct Weighed {
    pub log: String,
    pub synthetic: bool,
    pub dynamics: String,
    pub model: ModelKind,
    pub truck_gap_s: f64,
    /// Where the rates and accelerations came from (the differentiator or the log's
    /// gyro/IMU channels, with their removed biases).
    pub motion_source: crate::calibrate::motion::MotionSource,
    /// How the lifts were grouped into trucks: the event channel's truck labels, or
    /// the gap.
    pub trucks_by: String,
    pub lifts: Vec<Lift>,
    pub trucks: Vec<Truck>,
    /// With a SYNTHETIC truth `<stem>.truth.csv` beside the log: each truth lift
    /// against the lift weighed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub synthetic_truth: Option<crate::analysis::lift_truth::LiftTruthCheck>,
}

impl Weighed {
    /// What `payload --dynamics` prints as text: [`text`], where the motion came
    /// from, how the trucks were grouped, and the check against a SYNTHETIC truth.
    pub fn text(&self) -> String {
        let mut t = text(&self.lifts, &self.trucks);
        t.push_str(&format!(
            "motion: {}\ntrucks grouped by {}\n",
            self.motion_source.text(),
            self.trucks_by
        ));
        if let Some(c) = &self.synthetic_truth {
            t.push_str(&format!(
                "SYNTHETIC truth ({}): {} of {} lifts within max(1 % of reading, 20 kg), {} within max(0.5 %, 10 kg), {} within 2 u; largest |error| {} kg (quasi-static {} kg)\n",
                c.file,
                c.within_1pct_20kg,
                c.lifts,
                c.within_half_pct_10kg,
                c.within_2u,
                c.max_abs_error_kg.map_or("-".into(), |e| format!("{e:.1}")),
                c.max_abs_quasi_static_error_kg.map_or("-".into(), |e| format!("{e:.1}")),
            ));
        }
        t
    }
}

mod trucks;
pub use trucks::{Truck, TruckEvents, grouped_by, trucks, trucks_by};

#[cfg(test)]
#[path = "lifts/synth_tests.rs"]
mod synth_tests;
#[cfg(test)]
mod tests;
