//! SYNTHETIC dynamic campaigns (`loadercal synth-dynamics`): calibration lifts with
//! known loads at several speeds and held-out continuous loading cycles, from a
//! [`DynamicTruth`] on a machine. Motions are minimum-jerk moves of (L1ex, L2ex);
//! the cylinder forces come from [`super::lagrange`] (numerical positions, every
//! body's inertia, the payload a body with its own inertia at an offset CoG, a pile
//! and ground force at the cutting edge while digging), plus per-cylinder friction
//! integrated along the motion (Dahl pre-sliding or the estimator's law). Logged:
//! boom and bellcrank angles (deg, noisy) and the four pressures (bar, noisy), at the
//! truth's rate; with the truth's `[gyro]`, also the boom's and bellcrank's angular
//! rates (deg/s) and the boom's angular acceleration (deg/s^2), each with its own
//! bias and noise (a separate noise stream, so the angles and pressures stay the
//! same bytes). Units in the logs: s, deg, bar, deg/s, deg/s^2. Same seed, same bytes.

use anyhow::Context;

use super::campaign::split;
use super::dynamic_truth::{DynamicTruth, FrictionLaw, GyroTruth, TrueFriction};
use super::lagrange::{Bodies, Payload};
use super::{Column, Noise, Table};
use crate::machine::Machine;
use crate::math::{Real, Vec2, deg, v2};
use crate::model::dynamics::masses;
use crate::model::numerical;

pub use super::path::Path;

/// The friction state of one cylinder along a motion.
#[derive(Debug, Clone, Copy)]
struct FrictionState {
    law: FrictionLaw,
    /// The Dahl force (N) now.
    force: Real,
}

impl FrictionState {
    /// Advances the Dahl force over travel `dx` (m) with per-cylinder dynamic force
    /// `f_dyn` (N): F -> c sgn dx + (F - c sgn dx) exp(-|dx| / presliding).
    fn travel(&mut self, fr: &TrueFriction, dx: Real, f_dyn: Real) {
        if self.law != FrictionLaw::Dahl || dx == 0.0 {
            return;
        }
        let (s, c) = if dx > 0.0 {
            (1.0, fr.coulomb_extend_n + fr.load_share * f_dyn.abs())
        } else {
            (-1.0, fr.coulomb_retract_n + fr.load_share * f_dyn.abs())
        };
        let target = s * c;
        let decay = (-dx.abs() / fr.presliding_m.max(1e-9)).exp();
        self.force = target + (self.force - target) * decay;
    }
    /// The hydraulic force (N, per cylinder) for dynamic force `f_dyn` at rate `v`.
    fn hydraulic(&self, fr: &TrueFriction, v: Real, f_dyn: Real) -> Real {
        match self.law {
            FrictionLaw::Dahl => f_dyn + self.force + fr.viscous_n_s_per_m * v,
            FrictionLaw::Estimator => {
                if v == 0.0 {
                    return f_dyn;
                }
                let s = v.signum();
                let c = if v > 0.0 {
                    fr.coulomb_extend_n
                } else {
                    -fr.coulomb_retract_n
                };
                // f = f_dyn + c + mu |f| s + b v, solved for f.
                let x = f_dyn + c + fr.viscous_n_s_per_m * v;
                x / (1.0 - s * fr.load_share * x.signum())
            }
        }
    }
}

/// What a log's motion carries at each time: the payload and the edge force.
pub struct Scenario<'a> {
    pub path: &'a Path,
    pub load: &'a dyn Fn(Real) -> Payload,
    pub ext: &'a dyn Fn(Real, [Real; 2]) -> Vec2,
}

/// The truth of the bodies: machine masses, inertias m k^2.
pub fn bodies<'a>(truth: &DynamicTruth, m: &'a Machine) -> Bodies<'a> {
    let mass = masses(m);
    let k = truth.radius_of_gyration_m.values();
    let mut inertia = [0.0; 8];
    for b in 0..8 {
        inertia[b] = mass[b] * k[b] * k[b];
    }
    Bodies { m, mass, inertia }
}

fn columns(gyro: bool) -> Vec<Column> {
    let mut c = vec![
        Column::new("Time", "s", None),
        Column::new("Boom Angle", "deg", Some("boom_angle")),
        Column::new("Bellcrank Angle", "deg", Some("bellcrank_angle")),
        Column::new("Lift Piston", "bar", Some("p_lift_piston")),
        Column::new("Lift Rod", "bar", Some("p_lift_rod")),
        Column::new("Tilt Piston", "bar", Some("p_tilt_piston")),
        Column::new("Tilt Rod", "bar", Some("p_tilt_rod")),
    ];
    if gyro {
        c.push(Column::new("Boom Rate", "deg/s", Some("boom_rate")));
        c.push(Column::new(
            "Bellcrank Rate",
            "deg/s",
            Some("bellcrank_rate"),
        ));
        c.push(Column::new("Boom Accel", "deg/s^2", Some("boom_accel")));
    }
    c
}

/// The step (s) of the central differences that give the true angular rates and
/// accelerations: truncation ~(5 ms)^2 / 12 of the fourth derivative (~1e-5 rad/s^2
/// on a 3 s lift), round-off of the solver's ~1e-12 rad positions ~1e-7 rad/s^2.
const GYRO_STEP_S: Real = 0.005;

/// The true boom and bellcrank (relative) angles (rad) at time `t` of a path.
fn angles_at(m: &Machine, path: &Path, t: Real) -> anyhow::Result<[Real; 2]> {
    let (q, _) = path.eval(t);
    let p = numerical::pose(m, q[0], q[1])?;
    Ok([p.theta_boom, p.bellcrank_rel()])
}

/// The logged gyro cells at time `t`: boom rate, bellcrank rate (deg/s), boom
/// acceleration (deg/s^2), true values plus bias and noise.
fn gyro_cells(
    g: &GyroTruth,
    m: &Machine,
    path: &Path,
    t: Real,
    noise: &mut Noise,
) -> anyhow::Result<[Real; 3]> {
    let h = GYRO_STEP_S;
    let (a, b, c) = (
        angles_at(m, path, t - h)?,
        angles_at(m, path, t)?,
        angles_at(m, path, t + h)?,
    );
    let rate = [0, 1].map(|k| deg((c[k] - a[k]) / (2.0 * h)));
    let accel = deg((c[0] - 2.0 * b[0] + a[0]) / (h * h));
    let (qr, qa) = (g.rate_resolution_deg_per_s, g.accel_resolution_deg_per_s2);
    Ok([
        rounded(
            rate[0] + g.boom_rate_bias_deg_per_s + noise.normal(g.rate_noise_deg_per_s),
            qr,
        ),
        rounded(
            rate[1] + g.bellcrank_rate_bias_deg_per_s + noise.normal(g.rate_noise_deg_per_s),
            qr,
        ),
        rounded(
            accel + g.boom_accel_bias_deg_per_s2 + noise.normal(g.accel_noise_deg_per_s2),
            qa,
        ),
    ])
}

/// A whole log of a scenario: at each sample the truth forces, friction along the
/// motion, pressures and angles with noise.
pub fn log(
    truth: &DynamicTruth,
    m: &Machine,
    seed: u64,
    file: &str,
    title: &str,
    sc: &Scenario,
) -> anyhow::Result<Table> {
    let bodies = bodies(truth, m);
    let mut noise = Noise::new(seed, file);
    let mut gyro_noise = Noise::new(seed, &format!("{file} gyro"));
    let fs = truth.sample_rate_hz;
    let n = (sc.path.now * fs).floor() as usize + 1;
    let back = truth.rod_back_pressure_bar * 1e5;
    let fr = [&truth.friction.lift, &truth.friction.tilt];
    let mut state = [
        FrictionState {
            law: fr[0].model,
            force: 0.0,
        },
        FrictionState {
            law: fr[1].model,
            force: 0.0,
        },
    ];
    let counts = [m.lift.count as Real, m.tilt.count as Real];
    let cyl = [&m.lift, &m.tilt];
    let eval = |t: Real| sc.path.eval(t);
    let mut rows = Vec::with_capacity(n);
    let mut prev_t = 0.0;
    let mut prev_dyn = [0.0; 2];
    for i in 0..n {
        let t = i as Real / fs;
        let (q, qd) = sc.path.eval(t);
        let load = (sc.load)(t);
        let f = bodies
            .forces(&eval, t, &load, (sc.ext)(t, q))
            .with_context(|| format!("{file}: t = {t:.3} s"))?;
        // Friction along the travel since the last sample, in sub-steps.
        let subs = 8;
        for k in 0..2 {
            let f_dyn = f[k] / counts[k];
            let mut x0 = sc.path.eval(prev_t).0[k];
            for s in 1..=subs {
                let ts = prev_t + (t - prev_t) * s as Real / subs as Real;
                let x1 = sc.path.eval(ts).0[k];
                let w = s as Real / subs as Real;
                state[k].travel(fr[k], x1 - x0, prev_dyn[k] * (1.0 - w) + f_dyn * w);
                x0 = x1;
            }
            prev_dyn[k] = f_dyn;
        }
        prev_t = t;
        let pose = numerical::pose(m, q[0], q[1])
            .with_context(|| format!("{file}: t = {t:.3} s: the plan leaves the workspace"))?;
        let (qa, qp) = (truth.angle_resolution_deg, truth.pressure_resolution_bar);
        let mut row = vec![
            Some((t * 1e6).round() / 1e6),
            Some(rounded(
                deg(pose.theta_boom) + noise.normal(truth.angle_noise_deg),
                qa,
            )),
            Some(rounded(
                deg(pose.bellcrank_rel()) + noise.normal(truth.angle_noise_deg),
                qa,
            )),
        ];
        for k in 0..2 {
            let hyd = state[k].hydraulic(fr[k], qd[k], f[k] / counts[k]);
            let (pp, pr) = split(hyd, cyl[k], back);
            row.push(Some(rounded(
                pp / 1e5 + noise.normal(truth.pressure_noise_bar),
                qp,
            )));
            row.push(Some(rounded(
                pr / 1e5 + noise.normal(truth.pressure_noise_bar),
                qp,
            )));
        }
        if let Some(g) = &truth.gyro {
            let cells = gyro_cells(g, m, sc.path, t, &mut gyro_noise)
                .with_context(|| format!("{file}: t = {t:.3} s: the gyro's angles"))?;
            row.extend(cells.map(Some));
        }
        rows.push(row);
    }
    Ok(Table {
        file: file.to_string(),
        title: title.to_string(),
        columns: columns(truth.gyro.is_some()),
        rows,
        date: "2026-05-12".into(),
        time: "09:00:00".into(),
        sample_period_s: 1.0 / fs,
        seed,
        holds: Vec::new(),
    })
}

/// `v` rounded to a multiple of `q` (the logger's resolution; 0: as is). Written as
/// the shortest text of the rounded value, so `1/q` below 1e6 keeps the files short.
fn rounded(v: Real, q: Real) -> Real {
    if q > 0.0 {
        let n = (v / q).round();
        // n / (1/q) prints shorter than n * q (e.g. 0.01 * 3 = 0.030000000000000002).
        let inv = (1.0 / q).round();
        if (inv * q - 1.0).abs() < 1e-12 {
            n / inv
        } else {
            n * q
        }
    } else {
        v
    }
}

/// The payload of a calibration weight or a bucket load: mass at the truth CoG.
pub fn payload(mass: Real, cog: [Real; 2], k: Real) -> Payload {
    Payload {
        mass,
        cog: v2(cog[0], cog[1]),
        inertia: mass * k * k,
    }
}
