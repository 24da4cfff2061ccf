//! Motion of the generalised coordinates from a log (docs/model.md §18): cylinder
//! extensions (m), their rates (m/s) and accelerations (m/s^2) by a Savitzky-Golay
//! differentiator, a local quartic fitted by least squares over a centred window in
//! time (jittered or blank samples allowed). Near a log's ends (or a gap) the window
//! would be one-sided, where a quartic's derivatives amplify the noise many times
//! (the spikes the force figures showed at both ends of each lift): a sample gets
//! derivatives only when finite samples reach at least 3/4 of the half window on both
//! sides ([`SIDE_FRACTION`]), else NaN (the tests bound the noise gain there to 2x
//! the centred window's).
//!
//! With gyro/IMU channels in the log (roles `boom_rate`, `bellcrank_rate` in deg/s,
//! `boom_accel` in deg/s^2; [`Gyro`]) the rates and accelerations come from them
//! instead ([`prepare_with`], module `gyro`), and [`Prepared::source`] says which.
//!
//! The window: the angle noise (0.02 deg) gives ~0.25 mm on an extension; a
//! quartic's second derivative over +-0.3 s at 50 Hz has a noise gain of ~45 /
//! unit (the tests check it against the closed form), ~0.011 m/s^2 per sample,
//! averaged over a weighing window to ~0.005 m/s^2 (~1 % of a 3 s lift's peak
//! acceleration). A lift of 3 s or longer has its content below ~1 Hz, where the
//! quartic passes it with a bias below 1 % of the peak acceleration (measured on a
//! minimum-jerk lift in the tests); a cubic over the same window leaves ~2.5 % at the
//! start and stop, where the jerk is largest. Longer windows smear the start and
//! stop of a lift; shorter ones let the noise through.

use crate::calibrate::samples::Samples;
use crate::machine::Machine;
use crate::math::Real;
use crate::model::dynamics::Motion;

/// Coefficients of the local polynomial (a quartic).
const D: usize = 5;

/// The default half-width (s) of the differentiator's window (see the module doc).
pub const DEFAULT_HALF_WINDOW_S: Real = 0.3;

/// A sample gets derivatives only where finite samples reach this fraction of the half
/// window on both sides (a one-sided quartic amplifies the noise many times).
pub const SIDE_FRACTION: Real = 0.75;

mod gyro;
pub use gyro::{BELLCRANK_RATE, BOOM_ACCEL, BOOM_RATE, Gyro, MotionSource, STEP_RAD, prepare_with};

/// Value, rate and acceleration of a signal at each sample.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Derivatives {
    pub value: Vec<Real>,
    pub rate: Vec<Real>,
    pub accel: Vec<Real>,
    /// Variance of `rate` per unit variance of white noise on `x` (1/s^2):
    /// (A^T A)^-1_11 / h^2.
    pub rate_gain: Vec<Real>,
    /// Variance of `accel` per unit variance of white noise on `x` (1/s^4): the sum of
    /// the squared acceleration weights, 4 (A^T A)^-1_22 / h^4.
    pub accel_gain: Vec<Real>,
    /// Weight of the sample itself in `value` ((A^T A)^-1_00, the leverage): the
    /// residual x - value has variance (1 - leverage) sigma^2 under white noise.
    pub leverage: Vec<Real>,
}

/// Savitzky-Golay (local quartic) value, first and second derivatives of `x` at each
/// time of `time` (s), over +-`half_s`; NaN samples are skipped, and a sample with
/// fewer than 10 finite neighbours, or whose finite neighbours do not reach
/// [`SIDE_FRACTION`] of the half window on both sides (a log's ends, a gap), gives NaN.
pub fn savitzky_golay(time: &[Real], x: &[Real], half_s: Real) -> Derivatives {
    let n = time.len();
    let mut out = Derivatives {
        value: vec![Real::NAN; n],
        rate: vec![Real::NAN; n],
        accel: vec![Real::NAN; n],
        rate_gain: vec![Real::NAN; n],
        accel_gain: vec![Real::NAN; n],
        leverage: vec![Real::NAN; n],
    };
    let (mut lo, mut hi) = (0usize, 0usize);
    for i in 0..n {
        let tc = time[i];
        if !tc.is_finite() {
            continue;
        }
        while lo < n && time[lo] < tc - half_s {
            lo += 1;
        }
        if hi < i {
            hi = i;
        }
        while hi + 1 < n && time[hi + 1] <= tc + half_s {
            hi += 1;
        }
        // Normal equations of the quartic in u = (t - tc) / half_s.
        let mut a = [[0.0; D]; D];
        let mut b = [0.0; D];
        let mut count = 0;
        let (mut first, mut last) = (Real::INFINITY, Real::NEG_INFINITY);
        for k in lo..=hi {
            let (t, v) = (time[k], x[k]);
            if !(t.is_finite() && v.is_finite()) {
                continue;
            }
            first = first.min(t);
            last = last.max(t);
            let u = (t - tc) / half_s;
            let p = [1.0, u, u * u, u * u * u, u * u * u * u];
            for r in 0..D {
                b[r] += p[r] * v;
                for c in 0..D {
                    a[r][c] += p[r] * p[c];
                }
            }
            count += 1;
        }
        let reach = SIDE_FRACTION * half_s;
        if count < 2 * D || first > tc - reach || last < tc + reach {
            continue;
        }
        let m = nalgebra::SMatrix::<Real, D, D>::from_fn(|r, c| a[r][c]);
        let Some(ch) = m.cholesky() else {
            continue;
        };
        let sol = ch.solve(&nalgebra::SVector::<Real, D>::from(b));
        let inv = ch.inverse();
        out.value[i] = sol[0];
        out.rate[i] = sol[1] / half_s;
        out.accel[i] = 2.0 * sol[2] / (half_s * half_s);
        out.rate_gain[i] = inv[(1, 1)] / (half_s * half_s);
        out.accel_gain[i] = 4.0 * inv[(2, 2)] / half_s.powi(4);
        out.leverage[i] = if x[i].is_finite() { inv[(0, 0)] } else { 0.0 };
    }
    out
}

/// A log prepared for the dynamic model: per sample the motion of (L1ex, L2ex) and
/// the measured hydraulic force of ONE cylinder of each actuator (N, push positive).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Prepared {
    pub time: Vec<Real>,
    pub motion: Vec<Motion>,
    /// [lift, tilt] per-cylinder hydraulic force (N); NaN where a pressure is blank.
    pub force: [Vec<Real>; 2],
    /// Per sample, the covariance ((m/s^2)^2) of the noise the differentiator leaves
    /// on the accelerations [lift, tilt] (empty: none known): the extensions' white
    /// noise (estimated by [`extension_noise`]) times the filter's gain. The fit
    /// uses it to remove the bias this noise gives (docs/model.md §18).
    pub accel_cov: Vec<[[Real; 2]; 2]>,
    /// The differentiator's half window (s; 0 for exact derivatives): a rate stays
    /// above a threshold this long after the motion stopped.
    pub half_window_s: Real,
    /// Where the rates and accelerations came from (differentiator or gyro channels).
    pub source: MotionSource,
}

impl Prepared {
    /// The acceleration-noise covariance of sample `k` (zero when none is known).
    pub fn accel_cov(&self, k: usize) -> [[Real; 2]; 2] {
        self.accel_cov.get(k).copied().unwrap_or_default()
    }
}

/// The variance of the white noise on one signal `x` from the residuals of its local
/// quartics `d` (as [`extension_noise`] for one signal); 0 when nothing is known.
pub fn white_noise(x: &[Real], d: &Derivatives) -> Real {
    let (mut s, mut w) = (0.0, 0.0);
    for (k, &v) in x.iter().enumerate() {
        let r = v - d.value[k];
        if r.is_finite() && d.leverage[k].is_finite() {
            s += r * r;
            w += 1.0 - d.leverage[k];
        }
    }
    if w > 0.0 { s / w } else { 0.0 }
}

/// The covariance (m^2) of the white noise on the two extensions, from the residuals
/// of the local quartics: E[(x - value)^2] = (1 - leverage) sigma^2 at each sample, so
/// sigma_jl^2 = sum r_j r_l / sum (1 - leverage) over samples where both are finite.
/// A smooth motion leaves the quartic residuals far below the sensors' noise (a
/// minimum-jerk lift of 0.73 m in 3.2 s: 0.03 mm over +-0.3 s).
pub fn extension_noise(x: [&[Real]; 2], d: [&Derivatives; 2]) -> [[Real; 2]; 2] {
    let mut s = [[0.0; 2]; 2];
    let mut w = 0.0;
    for k in 0..x[0].len() {
        let r = [x[0][k] - d[0].value[k], x[1][k] - d[1].value[k]];
        if !(r[0].is_finite() && r[1].is_finite()) {
            continue;
        }
        for j in 0..2 {
            for l in 0..2 {
                s[j][l] += r[j] * r[l];
            }
        }
        w += 1.0 - 0.5 * (d[0].leverage[k] + d[1].leverage[k]);
    }
    if w <= 0.0 {
        return [[0.0; 2]; 2];
    }
    s.map(|row| row.map(|v| v / w))
}

/// The motion (Savitzky-Golay over +-`half_s` of the extensions) and the per-cylinder
/// forces of a log (gyro channels: [`prepare_with`]).
pub fn prepare(m: &Machine, s: &Samples, half_s: Real) -> Prepared {
    let d = [
        savitzky_golay(&s.time, &s.l1ex, half_s),
        savitzky_golay(&s.time, &s.l2ex, half_s),
    ];
    let n = s.time.len();
    let motion = (0..n)
        .map(|i| Motion {
            q: [s.l1ex[i], s.l2ex[i]],
            qd: [d[0].rate[i], d[1].rate[i]],
            qdd: [d[0].accel[i], d[1].accel[i]],
        })
        .collect();
    let sq = extension_noise([&s.l1ex, &s.l2ex], [&d[0], &d[1]]);
    let accel_cov = (0..n)
        .map(|i| {
            let g = [d[0].accel_gain[i], d[1].accel_gain[i]];
            let mut c = [[0.0; 2]; 2];
            for j in 0..2 {
                for l in 0..2 {
                    let v = sq[j][l] * (g[j] * g[l]).sqrt();
                    c[j][l] = if v.is_finite() { v } else { 0.0 };
                }
            }
            c
        })
        .collect();
    let force = forces(m, s);
    Prepared {
        time: s.time.clone(),
        motion,
        force,
        accel_cov,
        half_window_s: half_s,
        source: MotionSource::differentiator(),
    }
}

/// The per-cylinder hydraulic forces [lift, tilt] (N) of a log's pressures.
pub(crate) fn forces(m: &Machine, s: &Samples) -> [Vec<Real>; 2] {
    let n = s.time.len();
    [
        (0..n)
            .map(|i| m.lift.force_from_pressures(s.p[0][i], s.p[1][i]))
            .collect(),
        (0..n)
            .map(|i| m.tilt.force_from_pressures(s.p[2][i], s.p[3][i]))
            .collect(),
    ]
}

/// Travel (m) of each coordinate since it last stood still (|rate| < `v_rest`) or
/// reversed, per sample: friction has slid past its pre-sliding range once it is large.
pub fn travel_since_rest(p: &Prepared, k: usize, v_rest: Real) -> Vec<Real> {
    let mut out = vec![0.0; p.time.len()];
    let mut acc = 0.0;
    let mut dir = 0.0;
    for i in 1..p.time.len() {
        let v = p.motion[i].qd[k];
        let dq = p.motion[i].q[k] - p.motion[i - 1].q[k];
        if !v.is_finite() || v.abs() < v_rest || v.signum() != dir {
            acc = 0.0;
            dir = if v.is_finite() && v.abs() >= v_rest {
                v.signum()
            } else {
                0.0
            };
        } else if dq.is_finite() {
            acc += dq.abs();
        }
        out[i] = acc;
    }
    out
}

/// Per sample, whether coordinate `k` keeps sliding the same way (|rate| >= `v_rest`)
/// for the next `ahead_s` seconds. A smoothing differentiator spreads a stop over its
/// window: its rate stays above a threshold up to a half window after the motion
/// ended, where the friction is no longer the sliding one (docs/model.md §18).
pub fn sliding_ahead(p: &Prepared, k: usize, v_rest: Real, ahead_s: Real) -> Vec<bool> {
    let n = p.time.len();
    let dir = |i: usize| {
        let v = p.motion[i].qd[k];
        if v.is_finite() && v.abs() >= v_rest {
            v.signum()
        } else {
            0.0
        }
    };
    // next_break[i]: the time of the first later sample not sliding in i's direction.
    let mut next_break = vec![Real::INFINITY; n];
    for i in (0..n.saturating_sub(1)).rev() {
        let d = dir(i);
        next_break[i] = if d != 0.0 && dir(i + 1) == d {
            next_break[i + 1]
        } else {
            p.time[i + 1]
        };
    }
    (0..n)
        .map(|i| dir(i) != 0.0 && next_break[i] > p.time[i] + ahead_s)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::Noise;

    #[test]
    fn a_cubic_is_differentiated_exactly_and_the_ends_are_trimmed() {
        // x = 1 + 2t - 3t^2 + 0.5t^3: x' = 2 - 6t + 1.5t^2, x'' = -6 + 3t wherever the
        // window reaches 3/4 of its half width (0.1875 s) on both sides (the quartic
        // fits a cubic exactly); NaN within 0.1875 s of either end (t < 0.19 s: the
        // first 10 samples at 50 Hz, and the last 10).
        let time: Vec<Real> = (0..200).map(|i| i as Real * 0.02).collect();
        let x: Vec<Real> = time
            .iter()
            .map(|t| 1.0 + 2.0 * t - 3.0 * t * t + 0.5 * t * t * t)
            .collect();
        let d = savitzky_golay(&time, &x, 0.25);
        for (i, t) in time.iter().enumerate() {
            if !(10..190).contains(&i) {
                assert!(d.rate[i].is_nan() && d.accel[i].is_nan(), "sample {i}");
                continue;
            }
            assert!((d.rate[i] - (2.0 - 6.0 * t + 1.5 * t * t)).abs() < 1e-9);
            assert!((d.accel[i] - (-6.0 + 3.0 * t)).abs() < 1e-8);
        }
    }

    #[test]
    fn near_the_ends_the_noise_gain_stays_within_twice_the_centred_one() {
        // The trimmed ends: where derivatives are given at all, the acceleration's
        // noise variance per unit of white noise (the filter's sum of squared weights)
        // is at most 2x the centred window's, and the rate's at most 1.5x. A gap of
        // 1 s in the middle is trimmed the same way on both of its sides.
        let h = DEFAULT_HALF_WINDOW_S;
        let time: Vec<Real> = (0..500).map(|i| i as Real * 0.02).collect();
        let x: Vec<Real> = (0..500)
            .map(|i| {
                if (200..250).contains(&i) {
                    Real::NAN
                } else {
                    0.0
                }
            })
            .collect();
        let d = savitzky_golay(&time, &x, h);
        let (ca, cr) = (d.accel_gain[100], d.rate_gain[100]);
        let mut given = 0;
        for i in 0..500 {
            if d.accel[i].is_nan() {
                continue;
            }
            given += 1;
            assert!(
                d.accel_gain[i] <= 2.0 * ca,
                "{i}: {} vs {ca}",
                d.accel_gain[i]
            );
            assert!(
                d.rate_gain[i] <= 1.5 * cr,
                "{i}: {} vs {cr}",
                d.rate_gain[i]
            );
        }
        // 500 samples less the 50 blank, less 12 trimmed at each of the four edges
        // (within 0.225 s = 3/4 of 0.3 s of an edge: 0.00..0.22 s at 50 Hz).
        assert_eq!(given, 500 - 50 - 4 * 12);
    }

    #[test]
    fn sg_noise_gain_and_lift_bias_justify_the_window() {
        // White noise of 1 at 50 Hz: the acceleration's std from the quartic over
        // +-0.3 s (31 samples) is 2 sqrt(C_22) / h^2, C = (A^T A)^-1 of the window's
        // design in u = t / h (~45 per unit of noise, within 10 % here). With 0.25 mm
        // on an extension that is ~0.011 m/s^2 per sample, uncorrelated beyond the
        // window, so a 2 s weighing window averages it to ~0.005 m/s^2.
        let h = DEFAULT_HALF_WINDOW_S;
        let design =
            nalgebra::DMatrix::from_fn(31, 5, |r, c| ((r as Real - 15.0) / 15.0).powi(c as i32));
        let c = (design.transpose() * &design).try_inverse().unwrap();
        let expected = 2.0 * c[(2, 2)].sqrt() / (h * h);
        let time: Vec<Real> = (0..20_000).map(|i| i as Real * 0.02).collect();
        let mut n = Noise::new(5, "sg");
        let x: Vec<Real> = time.iter().map(|_| n.normal(1.0)).collect();
        let d = savitzky_golay(&time, &x, h);
        let a = &d.accel[100..19_900];
        let std = (a.iter().map(|v| v * v).sum::<Real>() / a.len() as Real).sqrt();
        assert!((std / expected - 1.0).abs() < 0.1, "{std} vs {expected}");
        // A minimum-jerk lift of 0.75 m in 3 s (the fastest the weigher is asked to
        // take): the acceleration's bias stays below 1 % of its peak (5.77 d / T^2 =
        // 0.48 m/s^2) away from the first and last 0.3 s.
        let (dist, dur) = (0.75, 3.0);
        let time: Vec<Real> = (0..=150).map(|i| i as Real * 0.02).collect();
        let pos = |t: Real| {
            let s = (t / dur).clamp(0.0, 1.0);
            dist * s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)
        };
        let acc = |t: Real| {
            let s = t / dur;
            dist * (60.0 * s - 180.0 * s * s + 120.0 * s * s * s) / (dur * dur)
        };
        let x: Vec<Real> = time.iter().map(|&t| pos(t)).collect();
        let d = savitzky_golay(&time, &x, DEFAULT_HALF_WINDOW_S);
        let peak = 5.7735 * dist / (dur * dur);
        for i in 15..=135 {
            let e = (d.accel[i] - acc(time[i])).abs();
            assert!(e < 0.01 * peak, "{} at {}", d.accel[i], time[i]);
        }
    }
}
