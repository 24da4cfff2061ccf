//! Rates and accelerations from gyro/IMU channels (docs/model.md §18): roles
//! `boom_rate` (the boom angle's rate, deg/s or rad/s), `bellcrank_rate` (the rate of
//! the bellcrank angle as the `bellcrank_angle` role logs it, relative to the boom:
//! a gyro on the bellcrank body reads `boom_rate + bellcrank_rate`, subtract the
//! boom's before logging) and `boom_accel` (the boom angle's acceleration, deg/s^2).
//! Signs as the angles': counter-clockwise positive (the boom rising).
//!
//! Per angle coordinate j (boom, bellcrank):
//! - the rate: the gyro channel less its bias, else the Savitzky-Golay rate of the
//!   angle;
//! - the acceleration: `boom_accel` less its bias (boom only), else the Savitzky-Golay
//!   derivative of the gyro rate (one derivative of a rate, not two of an angle: ~15x
//!   less noise at the synth's 0.05 deg/s against 0.02 deg), else the angle's second
//!   derivative.
//!
//! Bias: a gyro reads a constant offset (and drifts slowly); the mean of (gyro - the
//! angle's differentiated rate) over the whole log estimates it (the differentiated
//! rate is unbiased over motions that start and end at rest) and is removed; likewise
//! for `boom_accel` against the differentiated rate. The estimate is in
//! [`MotionSource`]. Then through the kinematics, q = L(theta):
//!   q' = J omega,  q'' = J alpha + d^2/ds^2 L(theta + s omega)|_0,
//! J and the second directional derivative by central differences of
//! [`kinematics::inverse`] over [`STEP_RAD`]. The accelerations' noise covariance (for
//! the fit's bias compensation) is J diag(var alpha_j) J^T, each channel's white-noise
//! variance estimated from the residuals of its local quartics.

use anyhow::bail;
use serde::Serialize;

use super::{Derivatives, Prepared, forces, prepare, savitzky_golay, white_noise};
use crate::calibrate::samples::Samples;
use crate::log::{Frame, Role};
use crate::machine::Machine;
use crate::math::{Real, deg};
use crate::model::dynamics::Motion;
use crate::model::kinematics;
use crate::units::Quantity;

/// The roles of the gyro/IMU channels (deg/s, deg/s, deg/s^2).
pub const BOOM_RATE: &str = "boom_rate";
pub const BELLCRANK_RATE: &str = "bellcrank_rate";
pub const BOOM_ACCEL: &str = "boom_accel";

/// The finite-difference step (rad) of the kinematics' Jacobian: truncation ~1e-9
/// relative, round-off of the second differences ~1e-16 m / 1e-8 rad^2 (1e-8 of the
/// velocity-product term).
pub const STEP_RAD: Real = 1e-4;

/// The gyro/IMU channels of a log, SI (rad/s, rad/s^2), NaN for blanks.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Gyro {
    pub boom_rate: Option<Vec<Real>>,
    pub bellcrank_rate: Option<Vec<Real>>,
    pub boom_accel: Option<Vec<Real>>,
}

impl Gyro {
    /// No gyro channel at all.
    pub fn is_empty(&self) -> bool {
        self.boom_rate.is_none() && self.bellcrank_rate.is_none() && self.boom_accel.is_none()
    }

    /// The gyro channels a mapped log has (roles [`BOOM_RATE`], [`BELLCRANK_RATE`],
    /// [`BOOM_ACCEL`]); a channel in the wrong kind of unit is an error naming it.
    pub fn from_frame(frame: &Frame) -> anyhow::Result<Gyro> {
        let col = |role: &str, q: Quantity, want: &str| -> anyhow::Result<Option<Vec<Real>>> {
            let Some(c) = frame.get(&Role::Extra(role.to_string())) else {
                return Ok(None);
            };
            if c.unit.quantity() != q {
                bail!(
                    "{}: channel \"{}\" ({role}) is in {}; expected {want}",
                    frame.source,
                    c.column,
                    c.unit
                );
            }
            Ok(Some(c.values.clone()))
        };
        Ok(Gyro {
            boom_rate: col(BOOM_RATE, Quantity::AngularRate, "deg/s or rad/s")?,
            bellcrank_rate: col(BELLCRANK_RATE, Quantity::AngularRate, "deg/s or rad/s")?,
            boom_accel: col(
                BOOM_ACCEL,
                Quantity::AngularAcceleration,
                "deg/s^2 or rad/s^2",
            )?,
        })
    }
}

/// Where a prepared log's rates and accelerations came from, per angle coordinate:
/// a channel (`boom_rate`, ...) or `savitzky_golay(<signal>)`; with each gyro
/// channel's removed bias (deg/s, deg/s^2).
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct MotionSource {
    pub boom_rate: String,
    pub bellcrank_rate: String,
    pub boom_accel: String,
    pub bellcrank_accel: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub boom_rate_bias_deg_per_s: Option<Real>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bellcrank_rate_bias_deg_per_s: Option<Real>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub boom_accel_bias_deg_per_s2: Option<Real>,
}

impl MotionSource {
    /// Everything from the differentiator (no gyro channel).
    pub fn differentiator() -> MotionSource {
        MotionSource {
            boom_rate: "savitzky_golay(boom_angle)".into(),
            bellcrank_rate: "savitzky_golay(bellcrank_angle)".into(),
            boom_accel: "savitzky_golay(boom_angle)".into(),
            bellcrank_accel: "savitzky_golay(bellcrank_angle)".into(),
            ..MotionSource::default()
        }
    }

    /// Whether any rate or acceleration came from a gyro/IMU channel.
    pub fn uses_gyro(&self) -> bool {
        self.boom_rate_bias_deg_per_s.is_some()
            || self.bellcrank_rate_bias_deg_per_s.is_some()
            || self.boom_accel_bias_deg_per_s2.is_some()
    }

    /// One line: `rates: ..., accelerations: ...`.
    pub fn text(&self) -> String {
        let bias = |name: &str, v: Option<Real>, unit: &str| {
            v.map(|b| format!(", {name} bias {b:+.3} {unit} removed"))
                .unwrap_or_default()
        };
        format!(
            "rates from {} and {}, accelerations from {} and {}{}{}{}",
            self.boom_rate,
            self.bellcrank_rate,
            self.boom_accel,
            self.bellcrank_accel,
            bias(BOOM_RATE, self.boom_rate_bias_deg_per_s, "deg/s"),
            bias(BELLCRANK_RATE, self.bellcrank_rate_bias_deg_per_s, "deg/s"),
            bias(BOOM_ACCEL, self.boom_accel_bias_deg_per_s2, "deg/s^2"),
        )
    }
}

/// The mean of a - b over samples where both are finite (0 if none).
fn mean_difference(a: &[Real], b: &[Real]) -> Real {
    let (mut s, mut n) = (0.0, 0usize);
    for (x, y) in a.iter().zip(b) {
        if x.is_finite() && y.is_finite() {
            s += x - y;
            n += 1;
        }
    }
    if n > 0 { s / n as Real } else { 0.0 }
}

/// One angle coordinate's rate and acceleration (rad/s, rad/s^2), the variance of the
/// acceleration's noise per sample ((rad/s^2)^2), and their sources and biases.
struct Coordinate {
    rate: Vec<Real>,
    accel: Vec<Real>,
    accel_var: Vec<Real>,
    rate_source: String,
    accel_source: String,
    rate_bias: Option<Real>,
    accel_bias: Option<Real>,
}

/// The rate and acceleration of one angle `theta` from its gyro `rate` and
/// accelerometer `accel` channels where given (names for the sources).
fn coordinate(
    time: &[Real],
    theta: &[Real],
    rate: Option<&Vec<Real>>,
    accel: Option<&Vec<Real>>,
    names: [&str; 3],
    half_s: Real,
) -> Coordinate {
    let [angle, rate_name, accel_name] = names;
    let da = savitzky_golay(time, theta, half_s);
    let sg = |s: &str| format!("savitzky_golay({s})");
    let mut c = Coordinate {
        rate: da.rate.clone(),
        accel: da.accel.clone(),
        accel_var: {
            let s2 = white_noise(theta, &da);
            da.accel_gain.iter().map(|g| s2 * g).collect()
        },
        rate_source: sg(angle),
        accel_source: sg(angle),
        rate_bias: None,
        accel_bias: None,
    };
    let mut dr: Option<Derivatives> = None;
    if let Some(r) = rate {
        let bias = mean_difference(r, &da.rate);
        let omega: Vec<Real> = r.iter().map(|v| v - bias).collect();
        let d = savitzky_golay(time, &omega, half_s);
        let s2 = white_noise(&omega, &d);
        for k in 0..time.len() {
            if omega[k].is_finite() {
                c.rate[k] = omega[k];
            }
            if d.rate[k].is_finite() {
                c.accel[k] = d.rate[k];
                c.accel_var[k] = s2 * d.rate_gain[k];
            }
        }
        c.rate_source = rate_name.to_string();
        c.accel_source = sg(rate_name);
        c.rate_bias = Some(bias);
        dr = Some(d);
    }
    if let Some(a) = accel {
        let reference = dr.as_ref().map_or(&da.accel, |d| &d.rate);
        let bias = mean_difference(a, reference);
        let alpha: Vec<Real> = a.iter().map(|v| v - bias).collect();
        let s2 = white_noise(&alpha, &savitzky_golay(time, &alpha, half_s));
        for k in 0..time.len() {
            if alpha[k].is_finite() {
                c.accel[k] = alpha[k];
                c.accel_var[k] = s2;
            }
        }
        c.accel_source = accel_name.to_string();
        c.accel_bias = Some(bias);
    }
    c
}

/// The extensions [L1ex, L2ex] (m) at angles `th` (rad).
fn ext(m: &Machine, th: [Real; 2]) -> [Real; 2] {
    let e = kinematics::inverse(m, th[0], th[1]);
    [e.l1ex, e.l2ex]
}

/// J = dL/dtheta (m/rad, [extension][angle]) and the velocity-product term
/// d^2/ds^2 L(theta + s omega) at s = 0 (m/s^2).
fn jacobian(m: &Machine, th: [Real; 2], omega: [Real; 2]) -> ([[Real; 2]; 2], [Real; 2]) {
    let h = STEP_RAD;
    let mut j = [[0.0; 2]; 2];
    for a in 0..2 {
        let mut p = th;
        let mut n = th;
        p[a] += h;
        n[a] -= h;
        let (lp, ln) = (ext(m, p), ext(m, n));
        for e in 0..2 {
            j[e][a] = (lp[e] - ln[e]) / (2.0 * h);
        }
    }
    let w = omega[0].hypot(omega[1]);
    let mut c = [0.0; 2];
    if w > 0.0 {
        let s = h / w;
        let at = |k: Real| ext(m, [th[0] + k * s * omega[0], th[1] + k * s * omega[1]]);
        let (lp, l0, ln) = (at(1.0), ext(m, th), at(-1.0));
        for e in 0..2 {
            c[e] = (lp[e] - 2.0 * l0[e] + ln[e]) / (s * s);
        }
    }
    (j, c)
}

/// The motion and per-cylinder forces of a log, rates and accelerations from its
/// gyro channels `g` where it has them (see the module doc), else as [`prepare`].
pub fn prepare_with(m: &Machine, s: &Samples, g: &Gyro, half_s: Real) -> Prepared {
    if g.is_empty() {
        return prepare(m, s, half_s);
    }
    let n = s.time.len();
    let angles = match &s.angles {
        Some(a) => a.clone(),
        None => {
            let mut a = [vec![Real::NAN; n], vec![Real::NAN; n]];
            for k in 0..n {
                if let Ok(p) = kinematics::forward(m, s.l1ex[k], s.l2ex[k]) {
                    a[0][k] = p.theta_boom;
                    a[1][k] = p.bellcrank_rel();
                }
            }
            a
        }
    };
    let c = [
        coordinate(
            &s.time,
            &angles[0],
            g.boom_rate.as_ref(),
            g.boom_accel.as_ref(),
            ["boom_angle", BOOM_RATE, BOOM_ACCEL],
            half_s,
        ),
        coordinate(
            &s.time,
            &angles[1],
            g.bellcrank_rate.as_ref(),
            None,
            ["bellcrank_angle", BELLCRANK_RATE, ""],
            half_s,
        ),
    ];
    let mut motion = Vec::with_capacity(n);
    let mut accel_cov = Vec::with_capacity(n);
    for k in 0..n {
        let th = [angles[0][k], angles[1][k]];
        let omega = [c[0].rate[k], c[1].rate[k]];
        let alpha = [c[0].accel[k], c[1].accel[k]];
        let q = [s.l1ex[k], s.l2ex[k]];
        if !(th.iter().chain(&omega).all(|v| v.is_finite())) {
            motion.push(Motion {
                q,
                qd: [Real::NAN; 2],
                qdd: [Real::NAN; 2],
            });
            accel_cov.push([[0.0; 2]; 2]);
            continue;
        }
        let (j, vp) = jacobian(m, th, omega);
        let var =
            [c[0].accel_var[k], c[1].accel_var[k]].map(|v| if v.is_finite() { v } else { 0.0 });
        let mut cov = [[0.0; 2]; 2];
        for e in 0..2 {
            for f in 0..2 {
                cov[e][f] = j[e][0] * j[f][0] * var[0] + j[e][1] * j[f][1] * var[1];
            }
        }
        accel_cov.push(cov);
        motion.push(Motion {
            q,
            qd: [0, 1].map(|e| j[e][0] * omega[0] + j[e][1] * omega[1]),
            qdd: [0, 1].map(|e| j[e][0] * alpha[0] + j[e][1] * alpha[1] + vp[e]),
        });
    }
    Prepared {
        time: s.time.clone(),
        motion,
        force: forces(m, s),
        accel_cov,
        half_window_s: half_s,
        source: MotionSource {
            boom_rate: c[0].rate_source.clone(),
            bellcrank_rate: c[1].rate_source.clone(),
            boom_accel: c[0].accel_source.clone(),
            bellcrank_accel: c[1].accel_source.clone(),
            boom_rate_bias_deg_per_s: c[0].rate_bias.map(deg),
            bellcrank_rate_bias_deg_per_s: c[1].rate_bias.map(deg),
            boom_accel_bias_deg_per_s2: c[0].accel_bias.map(deg),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::machine::Machine;

    #[test]
    fn the_kinematic_jacobian_maps_angle_rates_to_extension_rates() {
        // Along theta(t) = theta0 + w t + a t^2 / 2, L(theta(t)) differentiated in time by
        // central differences (1e-4 s) must equal J w and J a + w^T H w (the chain rule),
        // to ~1e-7 m/s and 1e-5 m/s^2 (the differences' truncation and round-off).
        let m = Machine::reference();
        let (th0, w, a) = ([-0.2, 0.6], [0.15, -0.25], [0.4, 0.3]);
        let at = |t: Real| ext(&m, [0, 1].map(|i| th0[i] + w[i] * t + 0.5 * a[i] * t * t));
        let dt = 1e-4;
        let (lp, l0, ln) = (at(dt), at(0.0), at(-dt));
        let (j, vp) = jacobian(&m, th0, w);
        for e in 0..2 {
            let rate = (lp[e] - ln[e]) / (2.0 * dt);
            let accel = (lp[e] - 2.0 * l0[e] + ln[e]) / (dt * dt);
            let jw = j[e][0] * w[0] + j[e][1] * w[1];
            let ja = j[e][0] * a[0] + j[e][1] * a[1] + vp[e];
            assert!((rate - jw).abs() < 1e-7, "{e}: {rate} vs {jw}");
            assert!((accel - ja).abs() < 1e-5, "{e}: {accel} vs {ja}");
        }
        // The lift cylinder does not depend on the bellcrank: dL1/dpsi = 0.
        assert!(j[0][1].abs() < 1e-12);
    }

    #[test]
    fn a_constant_gyro_bias_is_estimated_and_removed() {
        // theta = 0.3 sin(t) (rad) sampled at 50 Hz for 60 s, the gyro reading the true
        // rate 0.3 cos(t) + 0.01 rad/s: the bias estimate is the mean of gyro - the
        // angle's differentiated rate, 0.01 to ~1e-6 (the quartic's bias on a sine of
        // 1 rad/s over +-0.3 s is ~(0.3)^4 / 5! relative, and averages out).
        let time: Vec<Real> = (0..3000).map(|i| i as Real * 0.02).collect();
        let theta: Vec<Real> = time.iter().map(|t| 0.3 * t.sin()).collect();
        let gyro: Vec<Real> = time.iter().map(|t| 0.3 * t.cos() + 0.01).collect();
        let c = coordinate(&time, &theta, Some(&gyro), None, ["a", "r", "x"], 0.3);
        let b = c.rate_bias.unwrap();
        assert!((b - 0.01).abs() < 1e-5, "{b}");
        for k in 100..2900 {
            assert!((c.rate[k] - 0.3 * time[k].cos()).abs() < 2e-5);
            assert!((c.accel[k] + 0.3 * time[k].sin()).abs() < 1e-4);
        }
        assert_eq!(
            (c.rate_source.as_str(), c.accel_source.as_str()),
            ("r", "savitzky_golay(r)")
        );
    }
}
