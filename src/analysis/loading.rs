//! The CoG-independent payload over a log (docs/model.md §17): mass m and the load's
//! horizontal offset dx from P at every sample ([`crate::model::weigh()`]), each with a
//! predicted standard uncertainty, and the contact flags that gate it.
//!
//! Frames and signs: chassis frame, x forward, z up (with a pitched chassis "up" is
//! against gravity and dx is along the horizontal perpendicular to it); dx > 0: the
//! load sits ahead of P. SI inside: kg, m, N, Pa, rad, s.
//!
//! Predicted uncertainty of a sample (k = 1): each cylinder force carries the
//! pressure noise (`pressure_noise_bar`, both chambers, independent), the sensors'
//! accuracy (the pressure spec's `accuracy`) and the holding-friction band at rest
//! (cylinder friction undetermined within +-F_c, F_c = `holding_friction_bar` times
//! the piston area per cylinder: rectangular, u = F_c / sqrt 3); propagated through
//! the 2 x 2 inverse of the weighing equations.
//!
//! Contact (the bucket touches a pile, a rig or the ground): a sample is flagged
//! when, over `smooth_s`, either
//! - the load point leaves the bucket's floor span (heel (0, edge_z) to the cutting
//!   edge, bucket frame, projected on the horizontal) by more than `contact_k` of its
//!   uncertainty (checked on the first moment m dx against m times each end, so it is
//!   defined for a small m too), or the mass is below -`contact_k` u (a load pushes
//!   down; an upward force is a support); or
//! - over a stretch in which theta_bkt changes by more than `fit_rotation_deg`, one
//!   fixed bucket-frame load point fits the samples worse than their noise allows
//!   (chi-square above its 99 % quantile; steady windows are judged by the first
//!   test alone, they hold one pose).
//!
//! Fx at P is never a contact criterion: a load 0.15 m off P reads as 11-16 kN there.

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use crate::analysis::payload::{Samples, smooth};
use crate::analysis::steady::Window;
use crate::machine::Machine;
use crate::math::{Real, rotate, v2};
use crate::model::weigh::up_and_horizontal;
use crate::model::{self, ModelKind, Options, Weighing};

/// Settings of the CoG-independent weighing (defaults in `defaults.toml`, `[weigh]`).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct WeighSettings {
    /// Samples whose predicted standard uncertainty of m exceeds this (kg) are blank.
    pub max_u_kg: f64,
    /// Pressure noise per sample (bar, standard deviation, each chamber) for the
    /// predicted uncertainty and the contact tests.
    pub pressure_noise_bar: f64,
    /// The holding-friction band at rest, F_c per cylinder as a piston-side pressure
    /// (bar) of the lift and of the tilt cylinder: the force is undetermined within
    /// +-F_c (rectangular).
    pub holding_friction_bar: [f64; 2],
    /// The friction of a moving cylinder (Coulomb and viscous at working speeds), as
    /// piston-side bar of a lift and of a tilt cylinder: the band the contact tests
    /// allow on samples where an extension moves (rectangular).
    pub moving_friction_bar: [f64; 2],
    /// A contact: beyond the floor span (or below zero mass) by more than this many
    /// standard uncertainties.
    pub contact_k: f64,
    /// The fixed-load-point fit runs over stretches of this much bucket rotation (deg)
    /// and at least `fit_min_s` long (s).
    pub fit_rotation_deg: f64,
    pub fit_min_s: f64,
    /// Within this (m) of either end of a stroke a cylinder may rest on its end stop
    /// (its force is then not the load's): such carry windows are rejected.
    pub stroke_margin_m: f64,
    /// A dump: the bucket rotates forward by at least this (deg) while m falls.
    pub dump_rotation_deg: f64,
    /// ... within this long (s) after the carry.
    pub dump_search_s: f64,
    /// A loading cycle's carry window may creep: both extensions' rates below this
    /// (m/s) is quasi-static (the steady windows' pressure limits still apply).
    pub carry_rate_m_per_s: f64,
}

/// Per-sample CoG-independent weighing of a log.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct WeighSeries {
    /// Payload (kg); NaN where blank (no pose, a failed model, or u > `max_u_kg`).
    pub mass_kg: Vec<f64>,
    /// First moment m dx (kg m).
    pub moment_kgm: Vec<f64>,
    /// dx (m); NaN where m < 3 u.
    pub dx_m: Vec<f64>,
    /// Predicted standard uncertainty of m (kg, k = 1), one sample at rest.
    pub u_kg: Vec<f64>,
    /// Predicted standard uncertainty (kg) of m averaged over `smooth_s`, with the
    /// moving-friction band where an extension moves.
    pub u_smooth_kg: Vec<f64>,
    /// Bucket angle (rad) of each sample's pose.
    pub theta_bkt: Vec<f64>,
    /// Contact flags (see the module doc).
    pub contact: Vec<bool>,
    /// Samples blanked because u > `max_u_kg`.
    pub ill_conditioned: usize,
    /// The weighing of each sample (None where blank).
    pub weighings: Vec<Option<Weighing>>,
    /// Floor span ends relative to P along the horizontal (m), per sample.
    pub span: Vec<[f64; 2]>,
    /// (P - H) . h per sample (m): P's horizontal lever about the bucket pin.
    pub p_h: Vec<f64>,
}

/// Standard uncertainty (Pa) of each pressure from its sensor's accuracy, [`crate::analysis::payload::PRESSURES`] order.
pub type PressureAccuracy = [f64; 4];

/// Force variances (N^2, total lift and tilt) of one sample: noise, accuracy,
/// holding friction, moving friction.
pub fn force_variances(m: &Machine, st: &WeighSettings, acc: &PressureAccuracy) -> [[f64; 2]; 4] {
    let cyl = [&m.lift, &m.tilt];
    let mut out = [[0.0; 2]; 4];
    for (i, c) in cyl.iter().enumerate() {
        let n = c.count as f64;
        let (ap, aa) = (c.piston_area(), c.annulus_area());
        let sn = st.pressure_noise_bar * 1e5;
        out[0][i] = n * n * (ap * ap + aa * aa) * sn * sn;
        let (up, ur) = (acc[2 * i], acc[2 * i + 1]);
        out[1][i] = n * n * (ap * ap * up * up + aa * aa * ur * ur);
        let fc = st.holding_friction_bar[i] * 1e5 * ap * n;
        out[2][i] = fc * fc / 3.0;
        let fm = st.moving_friction_bar[i] * 1e5 * ap * n;
        out[3][i] = fm * fm / 3.0;
    }
    out
}

/// Variance of a linear combination g . f with independent force variances `var`.
fn var_of(g: [f64; 2], var: [f64; 2]) -> f64 {
    g[0] * g[0] * var[0] + g[1] * g[1] * var[1]
}

/// The floor span's ends (m) relative to P along the horizontal, at a pose.
fn floor_span(m: &Machine, pose: &model::Pose) -> [f64; 2] {
    let (_, h) = up_and_horizontal(m);
    let heel = pose.h + rotate(v2(0.0, m.bkt_edge.y), pose.theta_bkt);
    let a = (heel - pose.p).dot(&h);
    let b = (pose.edge - pose.p).dot(&h);
    [a.min(b), a.max(b)]
}

/// One sample's weighing with what the contact tests need of its pose.
#[derive(Debug, Clone)]
pub struct WeighedAt {
    pub weighing: Weighing,
    pub theta_bkt: f64,
    /// The floor span's ends relative to P along the horizontal (m).
    pub span: [f64; 2],
    /// (P - H) . h (m).
    pub p_h: f64,
}

/// The weighing at a solved pose from the four pressures (Pa); None where the
/// model fails.
pub fn weigh_at_pose(
    m: &Machine,
    kind: ModelKind,
    opts: Options,
    pose: &model::Pose,
    p: [f64; 4],
) -> Option<WeighedAt> {
    let [lift, tilt] = m.cylinder_forces(p);
    let weighing = model::weigh(m, kind, pose, lift, tilt, opts).ok()?;
    Some(WeighedAt {
        weighing,
        theta_bkt: pose.theta_bkt,
        span: floor_span(m, pose),
        p_h: (pose.p - pose.h).dot(&up_and_horizontal(m).1),
    })
}

/// The weighing at every sample with its predicted uncertainty and contact flags.
/// `steady` windows are exempt from the fixed-load-point fit; `still` says which
/// samples are at rest by their rates (the holding- or the moving-friction band).
/// Tests only: the payload pipeline solves each pose once for the estimate at P and
/// this weighing (`weighing::analyse_with`) and gathers with [`weigh_series_of`].
#[cfg(test)]
#[allow(clippy::too_many_arguments)]
pub fn weigh_series(
    m: &Machine,
    kind: ModelKind,
    opts: Options,
    s: &Samples,
    st: &WeighSettings,
    acc: &PressureAccuracy,
    smooth_s: f64,
    steady: &[Window],
    still: &[bool],
) -> WeighSeries {
    // The samples are independent: weighed in parallel, then gathered in order.
    use rayon::prelude::*;
    let at: Vec<Option<WeighedAt>> = (0..s.time.len())
        .into_par_iter()
        .with_min_len(1024)
        .map(|i| {
            let p = crate::analysis::payload::complete(s, i)?;
            let pose = model::pose(m, kind, s.l1ex[i], s.l2ex[i]).ok()?;
            weigh_at_pose(m, kind, opts, &pose, p)
        })
        .collect();
    weigh_series_of(m, s, st, acc, smooth_s, (steady, still), at)
}

/// The weighing series with its uncertainties and contact flags from the samples'
/// weighings (one per sample, in order; None where blank).
pub fn weigh_series_of(
    m: &Machine,
    s: &Samples,
    st: &WeighSettings,
    acc: &PressureAccuracy,
    smooth_s: f64,
    (steady, still): (&[Window], &[bool]),
    at: Vec<Option<WeighedAt>>,
) -> WeighSeries {
    let n = s.time.len();
    let nan = vec![f64::NAN; n];
    let mut out = WeighSeries {
        mass_kg: nan.clone(),
        moment_kgm: nan.clone(),
        dx_m: nan.clone(),
        u_kg: nan.clone(),
        u_smooth_kg: nan.clone(),
        theta_bkt: nan,
        contact: vec![false; n],
        weighings: vec![None; n],
        span: vec![[f64::NAN; 2]; n],
        p_h: vec![f64::NAN; n],
        ..Default::default()
    };
    let var = force_variances(m, st, acc);
    let total = [
        var[0][0] + var[1][0] + var[2][0],
        var[0][1] + var[1][1] + var[2][1],
    ];
    for (i, r) in at.into_iter().enumerate() {
        let Some(WeighedAt {
            weighing: w,
            theta_bkt,
            span,
            p_h,
        }) = r
        else {
            continue;
        };
        out.theta_bkt[i] = theta_bkt;
        let u = var_of(w.mass_gradient(), total).sqrt();
        out.u_kg[i] = u;
        if u > st.max_u_kg {
            out.ill_conditioned += 1;
            continue;
        }
        out.mass_kg[i] = w.mass;
        out.moment_kgm[i] = w.moment;
        if w.mass > 3.0 * u {
            out.dx_m[i] = w.dx;
        }
        out.span[i] = span;
        out.p_h[i] = p_h;
        out.weighings[i] = Some(w);
    }
    flag_span(s, &mut out, st, &var, smooth_s, still);
    flag_fit(m, s, &mut out, st, &var, steady);
    out
}

/// Contact test 1: the load point beyond the floor span, or a negative mass.
fn flag_span(
    s: &Samples,
    out: &mut WeighSeries,
    st: &WeighSettings,
    var: &[[f64; 2]; 4],
    smooth_s: f64,
    still: &[bool],
) {
    let ((ms, ws), dt) = rayon::join(
        || {
            rayon::join(
                || smooth(&s.time, &out.mass_kg, smooth_s),
                || smooth(&s.time, &out.moment_kgm, smooth_s),
            )
        },
        || median_step(&s.time),
    );
    let n_avg = if dt > 0.0 {
        (smooth_s / dt).max(1.0)
    } else {
        1.0
    };
    for i in 0..out.contact.len() {
        let (Some(w), true) = (&out.weighings[i], ms[i].is_finite()) else {
            continue;
        };
        let f = if still.get(i).copied().unwrap_or(false) {
            2
        } else {
            3
        };
        let v = [
            var[0][0] / n_avg + var[1][0] + var[f][0],
            var[0][1] / n_avg + var[1][1] + var[f][1],
        ];
        let (mi, wi) = (ms[i], ws[i]);
        let g0 = w.mass_gradient();
        out.u_smooth_kg[i] = var_of(g0, v).sqrt();
        if mi < -st.contact_k * out.u_smooth_kg[i] {
            out.contact[i] = true;
            continue;
        }
        let [lo, hi] = out.span[i];
        for (bound, sign) in [(lo, -1.0), (hi, 1.0)] {
            // excess = sign (m dx - m b) > 0 beyond that end.
            let excess = sign * (wi - mi * bound);
            let g = [
                sign * (w.inv[(1, 0)] - bound * w.inv[(0, 0)]),
                sign * (w.inv[(1, 1)] - bound * w.inv[(0, 1)]),
            ];
            if excess > st.contact_k * var_of(g, v).sqrt() {
                out.contact[i] = true;
            }
        }
    }
}

fn median_step(t: &[f64]) -> f64 {
    let mut d: Vec<f64> = t
        .windows(2)
        .map(|w| w[1] - w[0])
        .filter(|d| *d > 0.0)
        .collect();
    if d.is_empty() {
        return 0.0;
    }
    let k = d.len() / 2;
    *d.select_nth_unstable_by(k, f64::total_cmp).1
}

/// The 99 % quantile of chi-square with `dof` degrees of freedom (Wilson-Hilferty).
pub fn chi2_99(dof: f64) -> f64 {
    let z = 2.326_347_874; // standard normal 99 % quantile
    let a = 2.0 / (9.0 * dof);
    dof * (1.0 - a + z * a.sqrt()).powi(3)
}

/// Chi-square of one fixed bucket-frame load point (unknowns m and m q_b, 3) fitted
/// to samples `idx`, with the per-force variances `v`; None with too few samples.
pub fn fixed_point_chi2(
    out: &WeighSeries,
    idx: &[usize],
    h: nalgebra::Vector2<Real>,
    v: [f64; 2],
) -> Option<(f64, usize)> {
    let mut ata = Matrix3::zeros();
    let mut atb = Vector3::zeros();
    let mut rows = Vec::with_capacity(2 * idx.len());
    for &k in idx {
        let Some(w) = &out.weighings[k] else { continue };
        let th = out.theta_bkt[k];
        // m dx = -m (P - H) . h + (R(th) q) . h with q = m q_b: P - H from S itself:
        // column 0 of S is g dP_up/dL, column 1 g dtheta/dL, so with the pose's
        // (P - H) . h = a the model is S [m; m (-a) + w_x c + w_z d].
        let c = rotate(v2(1.0, 0.0), th).dot(&h);
        let d = rotate(v2(0.0, 1.0), th).dot(&h);
        let a = -out.p_h[k];
        let df = w.f - w.f0;
        for r in 0..2 {
            let (s0, s1) = (w.sens[(r, 0)], w.sens[(r, 1)]);
            let row = Vector3::new(s0 + s1 * a, s1 * c, s1 * d) / v[r].sqrt();
            let y = df[r] / v[r].sqrt();
            ata += row * row.transpose();
            atb += row * y;
            rows.push((row, y));
        }
    }
    let dof = rows.len().checked_sub(3)?;
    if dof == 0 {
        return None;
    }
    let x = ata.try_inverse()? * atb;
    let chi2 = rows.iter().map(|(r, y)| (r.dot(&x) - y).powi(2)).sum();
    Some((chi2, dof))
}

/// Contact test 2: over stretches of more than `fit_rotation_deg` of bucket rotation
/// outside the steady windows, one fixed load point must fit within the noise.
fn flag_fit(
    m: &Machine,
    s: &Samples,
    out: &mut WeighSeries,
    st: &WeighSettings,
    var: &[[f64; 2]; 4],
    steady: &[Window],
) {
    let n = s.time.len();
    let mut exempt = vec![false; n];
    for w in steady {
        exempt[w.range()].fill(true);
    }
    // What the noise allows: pressure noise and the holding band (a constant
    // friction over the stretch is close to a fixed load point's own freedom).
    let v = [var[0][0] + var[2][0], var[0][1] + var[2][1]];
    let (_, h) = up_and_horizontal(m);
    let step = st.fit_rotation_deg.to_radians();
    let mut i = 0;
    while i < n {
        if exempt[i] || out.weighings[i].is_none() || out.contact[i] {
            i += 1;
            continue;
        }
        let th0 = out.theta_bkt[i];
        let mut idx = vec![i];
        let mut j = i + 1;
        while j < n && !exempt[j] && !out.contact[j] {
            if out.weighings[j].is_some() {
                idx.push(j);
                if (out.theta_bkt[j] - th0).abs() > step && s.time[j] - s.time[i] >= st.fit_min_s {
                    break;
                }
            }
            j += 1;
        }
        let rotated = idx
            .last()
            .is_some_and(|&k| (out.theta_bkt[k] - th0).abs() > step);
        if rotated
            && let Some((chi2, dof)) = fixed_point_chi2(out, &idx, h, v)
            && chi2 > chi2_99(dof as f64)
        {
            for &k in &idx {
                out.contact[k] = true;
            }
        }
        i = j.max(i + 1);
    }
}
