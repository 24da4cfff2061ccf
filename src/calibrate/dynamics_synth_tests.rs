//! fit-dynamics against SYNTHETIC calibration campaigns (synth-dynamics: Lagrange's
//! equations on the numerical model's positions, a separate formulation from the
//! estimator's d'Alembert), with the estimator's own friction law: first noise-free
//! with exact derivatives (the truth to round-off), then through the differentiator,
//! then with noise over 5 seeds (each parameter within 3 standard errors).

use super::*;
use crate::analysis::payload::Samples;
use crate::calibrate::motion::{DEFAULT_HALF_WINDOW_S, prepare};
use crate::math::rad;
use crate::model::dynamics::Motion;
use crate::model::kinematics;
use crate::synth::dynamic::bodies;
use crate::synth::dynamic_plan::{calibration_lifts, calibration_log};
use crate::synth::dynamic_truth::{DynamicTruth, FrictionLaw};

/// The default truth with the estimator's friction law, optionally noise-free and
/// with the minor bodies' radii of gyration set to the estimator's slender-bar values
/// (then the estimator's model is the truth's).
pub(super) fn truth(noise: bool, slender_minor: bool, m: &Machine) -> DynamicTruth {
    let mut t = DynamicTruth::default_truth();
    t.friction.lift.model = FrictionLaw::Estimator;
    t.friction.tilt.model = FrictionLaw::Estimator;
    if !noise {
        t.angle_noise_deg = 0.0;
        t.pressure_noise_bar = 0.0;
        t.angle_resolution_deg = 0.0;
        t.pressure_resolution_bar = 0.0;
    }
    if slender_minor {
        let ms = dy::masses(m);
        let k = dy::slender_inertia(m).map(|i| i.max(0.0));
        let r = &mut t.radius_of_gyration_m;
        let kg = |b: usize| (k[b] / ms[b]).sqrt();
        (r.link, r.lift_case, r.lift_rod, r.tilt_case, r.tilt_rod) =
            (kg(3), kg(4), kg(5), kg(6), kg(7));
    }
    t
}

/// How the lifts' motion is obtained.
#[derive(Clone, Copy, PartialEq)]
pub(crate) enum Derivs {
    /// From the commanded path (exact extensions, rates and accelerations).
    Exact,
    /// From the logged angles through inverse kinematics and the differentiator.
    Differentiated,
    /// From the logged gyro channels (the truth must have `[gyro]`).
    Gyro,
}

/// The gyro channels of a SYNTHETIC log made with `[gyro]` (columns 7-9: deg/s,
/// deg/s, deg/s^2) in SI.
pub(crate) fn gyro_of(table: &crate::synth::Table) -> crate::calibrate::motion::Gyro {
    let col = |j: usize| -> Option<Vec<Real>> {
        (table.columns.len() > j).then(|| table.rows.iter().map(|r| rad(r[j].unwrap())).collect())
    };
    crate::calibrate::motion::Gyro {
        boom_rate: col(7),
        bellcrank_rate: col(8),
        boom_accel: col(9),
    }
}

/// A SYNTHETIC log (angles in deg, pressures in bar) as the analyses see it: the
/// extensions by inverse kinematics, pressures in Pa.
pub(crate) fn samples_of(table: &crate::synth::Table, m: &Machine) -> Samples {
    let col = |j: usize| -> Vec<Real> { table.rows.iter().map(|r| r[j].unwrap()).collect() };
    let (boom, bc) = (col(1), col(2));
    let ext: Vec<_> = (0..boom.len())
        .map(|k| kinematics::inverse(m, rad(boom[k]), rad(bc[k])))
        .collect();
    Samples {
        time: col(0),
        l1ex: ext.iter().map(|e| e.l1ex).collect(),
        l2ex: ext.iter().map(|e| e.l2ex).collect(),
        p: [3, 4, 5, 6].map(|j| col(j).iter().map(|b| b * 1e5).collect()),
        angles: None,
        angle_u: None,
        pressure_u: None,
    }
}

/// The calibration lifts of a truth as the fit sees them.
pub(crate) fn campaign(t: &DynamicTruth, m: &Machine, seed: u64, d: Derivs) -> Vec<Lift> {
    let mut out = Vec::new();
    for c in calibration_lifts(t) {
        let table = calibration_log(t, m, seed, &c).unwrap();
        let col = |j: usize| -> Vec<Real> { table.rows.iter().map(|r| r[j].unwrap()).collect() };
        let time = col(0);
        let p: [Vec<Real>; 4] = [3, 4, 5, 6].map(|j| col(j).iter().map(|b| b * 1e5).collect());
        let data = match d {
            Derivs::Exact => {
                let h = 1e-6;
                let motion = time
                    .iter()
                    .map(|&t| {
                        let (q, qd) = c.path.eval(t);
                        let (a, b) = (c.path.eval(t + h).1, c.path.eval(t - h).1);
                        let qdd = [0, 1].map(|k| (a[k] - b[k]) / (2.0 * h));
                        Motion { q, qd, qdd }
                    })
                    .collect();
                let force = [
                    (0..time.len())
                        .map(|k| m.lift.force_from_pressures(p[0][k], p[1][k]))
                        .collect(),
                    (0..time.len())
                        .map(|k| m.tilt.force_from_pressures(p[2][k], p[3][k]))
                        .collect(),
                ];
                Prepared {
                    time,
                    motion,
                    force,
                    accel_cov: Vec::new(),
                    half_window_s: 0.0,
                    ..Prepared::default()
                }
            }
            Derivs::Differentiated => prepare(m, &samples_of(&table, m), DEFAULT_HALF_WINDOW_S),
            Derivs::Gyro => crate::calibrate::motion::prepare_with(
                m,
                &samples_of(&table, m),
                &gyro_of(&table),
                DEFAULT_HALF_WINDOW_S,
            ),
        };
        out.push(Lift {
            name: c.file.clone(),
            payload_kg: c.load_kg,
            data,
        });
    }
    out
}

/// The true parameters in the fit's order (3 inertias, the test weight's m q_x, m q_z,
/// J_H, then lift and tilt friction).
pub(super) fn true_parameters(t: &DynamicTruth, m: &Machine, fit: &Fit) -> Vec<Real> {
    let b = bodies(t, m);
    let mut v = vec![b.inertia[0], b.inertia[1], b.inertia[2]];
    let c = &t.calibration;
    for &w in &fit.weights {
        let p = dy::payload_params(
            w,
            crate::math::v2(c.weight_cog_m[0], c.weight_cog_m[1]),
            w * c.weight_radius_of_gyration_m.powi(2),
        );
        v.extend_from_slice(&p[1..]);
    }
    for f in [&t.friction.lift, &t.friction.tilt] {
        v.extend_from_slice(&[
            f.coulomb_extend_n,
            f.coulomb_retract_n,
            f.load_share,
            f.viscous_n_s_per_m,
        ]);
    }
    v
}

fn report(fit: &Fit, truth: &[Real]) -> String {
    let mut s = String::new();
    for (i, n) in fit.names.iter().enumerate() {
        s.push_str(&format!(
            "{n:<40} {:>12.4} truth {:>12.4} se {:>10.4} ({:+.2} se)\n",
            fit.estimate[i],
            truth[i],
            fit.se[i],
            (fit.estimate[i] - truth[i]) / fit.se[i]
        ));
    }
    s
}

#[test]
fn noise_free_lifts_with_exact_derivatives_give_the_truth() {
    // The estimator's model is the truth's (friction law, slender minor bodies): with
    // exact rates and accelerations every parameter comes back to round-off of the
    // two formulations (1e-6 relative, the lagrange module's test) and of the
    // logged pressures (shortest round-trip text).
    let m = Machine::reference();
    let t = truth(false, true, &m);
    let lifts = campaign(&t, &m, 1, Derivs::Exact);
    let (fit, _) = fit(&m, ModelKind::Analytical, &lifts, &Selection::default()).unwrap();
    let want = true_parameters(&t, &m, &fit);
    let text = report(&fit, &want);
    for (i, n) in fit.names.iter().enumerate() {
        // Relative 1e-4 of the parameter, or 0.05 kg m^2 / 0.05 N / 1e-6 of a share.
        let floor = if n.contains("share") { 1e-6 } else { 0.05 };
        let tol = (1e-4 * want[i].abs()).max(floor);
        assert!((fit.estimate[i] - want[i]).abs() < tol, "{n}\n{text}");
    }
    assert!(
        fit.residual_rms_n[0] < 5.0 && fit.residual_rms_n[1] < 5.0,
        "{text}"
    );
}

#[test]
fn noise_free_lifts_through_the_differentiator_lose_little() {
    // The same lifts with the motion from the logged angles (inverse kinematics, the
    // quartic Savitzky-Golay over +-0.3 s): what the differentiator costs. Measured:
    // boom 1568.4 vs 1565.6, bellcrank 28.6 vs 30.7, bucket 673.9 vs 673.9 kg m^2
    // (the noisy fits' standard errors are 800, 540, 140), tilt Coulomb +6 and +9 N,
    // viscous -1.3 %; residuals 0.9 N lift, 7.8 N tilt (the noise is ~930 and ~1590 N).
    // Before samples were required to keep sliding for a half window, the filter's
    // smeared stops (a rate above threshold after the cylinder stopped, where the
    // friction is no longer sliding) cost the tilt Coulomb -100 N and viscous +25 %.
    let m = Machine::reference();
    let t = truth(false, true, &m);
    let lifts = campaign(&t, &m, 1, Derivs::Differentiated);
    let (fit, _) = fit(&m, ModelKind::Analytical, &lifts, &Selection::default()).unwrap();
    let want = true_parameters(&t, &m, &fit);
    let text = report(&fit, &want);
    for (i, n) in fit.names.iter().enumerate() {
        let tol = if n.starts_with("inertia") {
            5.0 // kg m^2: under 1 % of the noisy standard errors
        } else if n.contains("share") {
            2e-4
        } else if n.contains("viscous") {
            0.03 * want[i]
        } else if n.contains("Coulomb") {
            0.015 * want[i]
        } else {
            1.0 // kg m, kg m^2 of the test weight (the noisy SEs: 10-70)
        };
        assert!((fit.estimate[i] - want[i]).abs() < tol, "{n}\n{text}");
    }
    assert!(
        fit.residual_rms_n[0] < 10.0 && fit.residual_rms_n[1] < 20.0,
        "{text}"
    );
}

/// Per seed, how many standard errors each parameter is from the truth, on noisy
/// campaigns (0.02 deg, 0.5 bar) whose minor bodies' radii are the default truth's,
/// not the estimator's slender bars (worth +17 kg m^2 on the boom noise-free, 0.02 SE).
fn noisy_seeds(seeds: &[u64]) -> (Vec<Vec<Real>>, String) {
    let m = Machine::reference();
    let t = truth(true, false, &m);
    let mut text = String::new();
    let z = seeds
        .iter()
        .map(|&s| {
            let lifts = campaign(&t, &m, s, Derivs::Differentiated);
            let (fit, _) = fit(&m, ModelKind::Analytical, &lifts, &Selection::default()).unwrap();
            let want = true_parameters(&t, &m, &fit);
            text.push_str(&format!("seed {s}\n{}", report(&fit, &want)));
            (0..want.len())
                .map(|i| (fit.estimate[i] - want[i]) / fit.se[i])
                .collect()
        })
        .collect();
    (z, text)
}

fn within_three_se(seeds: &[u64]) {
    let (z, text) = noisy_seeds(seeds);
    for row in &z {
        assert!(row.iter().all(|v| v.abs() < 3.0), "{text}");
    }
    // No parameter off by more than 1 SE with the same sign on every seed (the
    // bias this fit had before its noise compensation: the three main inertias
    // 2.6-4.9 SE off, same sign over 5 seeds).
    for i in 0..z[0].len() {
        let same = z.iter().all(|r| r[i] > 1.0) || z.iter().all(|r| r[i] < -1.0);
        assert!(!same, "parameter {i} biased\n{text}");
    }
}

#[test]
fn noisy_campaigns_give_every_parameter_within_three_standard_errors() {
    // Two seeds by default; the five with --ignored. Measured over seeds 1-5:
    // every parameter within 1.8 SE (boom -0.71..+1.24, bellcrank -1.08..+0.69,
    // bucket -1.00..+0.71).
    within_three_se(&[1, 2]);
}

#[test]
#[ignore = "five noisy campaigns (~1 min in the dev profile); run with --ignored"]
fn noisy_campaigns_over_five_seeds() {
    within_three_se(&[1, 2, 3, 4, 5]);
}

/// Fits a Dahl-friction campaign (the default truth: pre-sliding friction the
/// estimator does not model) of seed `s` and returns, per held-out calibration lift of
/// seed `s + 100`, its RMS cylinder-force residual over the sliding samples as a
/// multiple of the pressure noise's force (0.5 bar on both chambers of one cylinder:
/// 928 N lift, 1591 N tilt) [lift, tilt].
fn dahl_held_out(s: u64) -> Vec<[Real; 2]> {
    let m = Machine::reference();
    let t = DynamicTruth::default_truth();
    let noise = [&m.lift, &m.tilt]
        .map(|c| c.piston_area().hypot(c.annulus_area()) * t.pressure_noise_bar * 1e5);
    let lifts = campaign(&t, &m, s, Derivs::Differentiated);
    let sel = Selection::default();
    let (fit, _) = fit(&m, ModelKind::Analytical, &lifts, &sel).unwrap();
    let held = campaign(&t, &m, s + 100, Derivs::Differentiated);
    (0..held.len())
        .map(|l| {
            let one = &held[l..=l];
            let regs = vec![regressors(&m, ModelKind::Analytical, &one[0].data)];
            let mut ss = [0.0; 2];
            let mut n = [0.0; 2];
            for r in rows(&m, one, &regs, &fit.weights, &sel) {
                let e = crate::calibrate::dynamics_solve::residual(&r, &fit.estimate);
                ss[r.actuator] += e * e;
                n[r.actuator] += 1.0;
            }
            [0, 1].map(|i| (ss[i] / n[i]).sqrt() / noise[i])
        })
        .collect()
}

#[test]
fn dahl_friction_held_out_residual_is_within_one_and_a_half_times_the_noise() {
    // Measured over seeds 1-5 (all six lifts together): 1.16-1.23 x the noise on the
    // lift, 1.01-1.09 on the tilt; the angle noise through the accelerations adds
    // ~580 N to the lift's 928 N of pressure noise (sqrt(928^2 + 580^2) = 1.18 x).
    let r = dahl_held_out(1);
    for (l, v) in r.iter().enumerate() {
        assert!(v[0] < 1.5 && v[1] < 1.5, "lift {l}: {r:?}");
    }
}
