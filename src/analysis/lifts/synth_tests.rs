//! In-motion weighing end to end on a SYNTHETIC campaign made for it, with parameters
//! other than the demo's (the issue's held-out test): synth-dynamics' truth (Lagrange,
//! Dahl friction, each load a body with its own inertia at its own CoG, 50 Hz, 0.5 bar,
//! 0.02 deg) -> fit-dynamics on empty and 3000 kg lifted up and down at 3.2, 5 and
//! 7 s -> 12 held-out lifts of 3-7 s weighed against their truth.

use super::*;
use crate::calibrate::dynamics::synth_tests::{Derivs, campaign, gyro_of, samples_of};
use crate::calibrate::dynamics::{Selection, identified};
use crate::calibrate::motion::{DEFAULT_HALF_WINDOW_S, prepare};
use crate::synth::dynamic_plan;
use crate::synth::dynamic_truth::{DynamicTruth, GyroTruth};

/// A truth unlike the default one: other radii of gyration, friction, test-weight
/// CoG, loads, CoG offsets, lift times; short gaps (a short log).
fn other_truth() -> DynamicTruth {
    let mut t = DynamicTruth::default_truth();
    let r = &mut t.radius_of_gyration_m;
    (r.boom, r.bellcrank, r.bucket, r.link) = (0.92, 0.37, 0.81, 0.45);
    let f = &mut t.friction.lift;
    (f.coulomb_extend_n, f.coulomb_retract_n, f.load_share) = (1850.0, 1250.0, 0.024);
    (f.viscous_n_s_per_m, f.presliding_m) = (3100.0, 0.002);
    let f = &mut t.friction.tilt;
    (f.coulomb_extend_n, f.coulomb_retract_n, f.load_share) = (1150.0, 650.0, 0.011);
    f.viscous_n_s_per_m = 3600.0;
    t.calibration.weight_cog_m = [0.57, 0.43];
    let l = &mut t.loading;
    l.payload_kg = vec![
        1100.0, 4600.0, 2950.0, 3750.0, 1650.0, 4250.0, 2400.0, 3150.0, 1950.0, 4950.0, 2700.0,
        3450.0,
    ];
    l.cog_offset_m = vec![
        [-0.12, 0.07],
        [0.2, 0.02],
        [0.05, -0.08],
        [-0.25, 0.1],
        [0.15, 0.12],
        [-0.05, -0.04],
        [0.22, 0.05],
        [-0.18, -0.02],
        [0.08, 0.1],
        [0.0, 0.0],
        [-0.1, 0.14],
        [0.12, -0.06],
    ];
    l.lift_s = vec![4.6, 3.1, 6.9, 3.6, 5.4, 4.1, 6.2, 3.3, 5.0, 6.6, 3.9, 5.8];
    l.gap_s = vec![4.0; 12];
    (l.payload_cog_m, l.payload_radius_of_gyration_m) = ([0.6, 0.36], 0.32);
    t
}

#[test]
fn twelve_held_out_lifts_are_weighed_within_the_issues_limits() {
    // The issue's limits: all 12 found, each within max(1 %, 20 kg), at least 8 within
    // max(0.5 %, 10 kg), at least 90 % within 2u. Measured (seed 7): every lift within
    // -7.7..+5.0 kg (worst 0.45 % on 1100 kg), 12 of 12 within 2u, mean -0.8 kg.
    let m = Machine::reference();
    let t = other_truth();
    let seed = 7;
    let lifts = campaign(&t, &m, seed, Derivs::Differentiated);
    let table = std::path::Path::new("other-truth-calibration-synthetic.csv");
    let sel = Selection::default();
    let kind = ModelKind::Analytical;
    let id = identified(&m, kind, lifts, sel, DEFAULT_HALF_WINDOW_S, table).unwrap();
    let (log, truths) = dynamic_plan::loading(&t, &m, seed).unwrap();
    let p = prepare(&m, &samples_of(&log, &m), DEFAULT_HALF_WINDOW_S);
    let st = Settings {
        truck_gap_s: 120.0,
        payload_gyration_m: 0.3,
    };
    let got = weigh(&m, kind, &id.file, &p, &st);
    let mut text = String::new();
    let (mut fine, mut within_2u) = (0, 0);
    for (l, tr) in got.iter().zip(&truths) {
        let truth = tr.payload.mass;
        let e = l.payload_kg.map(|p| p - truth).unwrap_or(Real::NAN);
        let u = l.payload_u_kg.unwrap_or(Real::NAN);
        text.push_str(&format!(
            "{truth:6.0} kg: {e:+7.1} kg (u {u:5.1}) {:?}\n",
            l.quality.rejected
        ));
        fine += (e.abs() <= (0.005 * truth).max(10.0)) as usize;
        within_2u += (e.abs() <= 2.0 * u) as usize;
    }
    assert_eq!(got.len(), 12, "{text}");
    for (l, tr) in got.iter().zip(&truths) {
        // Each lift's window lies inside its true lift.
        assert!(
            l.start_s >= tr.start_s - 0.5 && l.end_s <= tr.end_s + 0.5,
            "{text}"
        );
        let e = l.payload_kg.expect("weighed") - tr.payload.mass;
        assert!(e.abs() <= (0.01 * tr.payload.mass).max(20.0), "{text}");
    }
    assert!(fine >= 8, "{fine} of 12 within max(0.5 %, 10 kg)\n{text}");
    assert!(within_2u >= 11, "{within_2u} of 12 within 2u\n{text}");
}

/// The other truth's campaign of `seed`, fitted and weighed with the motion from
/// `d`: the fit's residual RMS [lift, tilt] (N), each held-out lift's error (kg) and
/// u (kg), and the text of both.
fn fit_and_weigh(t: &DynamicTruth, seed: u64, d: Derivs) -> ([Real; 2], Vec<(Real, Real)>, String) {
    let m = Machine::reference();
    let lifts = campaign(t, &m, seed, d);
    let table = std::path::Path::new("gyro-calibration-synthetic.csv");
    let kind = ModelKind::Analytical;
    let id = identified(
        &m,
        kind,
        lifts,
        Selection::default(),
        DEFAULT_HALF_WINDOW_S,
        table,
    )
    .unwrap();
    let (log, truths) = dynamic_plan::loading(t, &m, seed).unwrap();
    let s = samples_of(&log, &m);
    let p = match d {
        Derivs::Gyro => {
            crate::calibrate::motion::prepare_with(&m, &s, &gyro_of(&log), DEFAULT_HALF_WINDOW_S)
        }
        _ => prepare(&m, &s, DEFAULT_HALF_WINDOW_S),
    };
    let st = Settings {
        truck_gap_s: 120.0,
        payload_gyration_m: 0.3,
    };
    let got = weigh(&m, kind, &id.file, &p, &st);
    assert_eq!(got.len(), truths.len());
    let mut text = format!(
        "fit residual lift {:.0} N, tilt {:.0} N; {}\n",
        id.fit.residual_rms_n[0],
        id.fit.residual_rms_n[1],
        p.source.text()
    );
    let rows: Vec<(Real, Real)> = got
        .iter()
        .zip(&truths)
        .map(|(l, tr)| {
            let e = l.payload_kg.map_or(Real::NAN, |p| p - tr.payload.mass);
            let u = l.payload_u_kg.unwrap_or(Real::NAN);
            text.push_str(&format!(
                "{:6.0} kg: {e:+7.1} kg (u {u:5.1})\n",
                tr.payload.mass
            ));
            (e, u)
        })
        .collect();
    (id.fit.residual_rms_n, rows, text)
}

#[test]
fn gyro_channels_give_the_fit_and_the_weighing_and_beat_the_differentiator() {
    // The other truth with gyro channels (0.05 deg/s noise, +0.15 / -0.10 deg/s bias,
    // 0.5 deg/s^2 and +0.2 deg/s^2 on the acceleration channel: a stream of noise of
    // their own, so the angles and pressures are the same bytes as without them).
    // From the gyros: the biases come back within 0.02 deg/s (0.1 deg/s^2), the
    // issue's limits hold on the 12 held-out lifts, and the lift residual is below
    // the differentiator's on the same logs (the accelerations' noise, ~580 N of the
    // lift's residual through the differentiator, nearly goes). Measured (seed 7):
    // see the printed tables (cargo test -- --nocapture).
    let mut t = other_truth();
    t.gyro = Some(GyroTruth::default_values());
    let m = Machine::reference();
    let (log, _) = dynamic_plan::loading(&t, &m, 7).unwrap();
    let p = crate::calibrate::motion::prepare_with(
        &m,
        &samples_of(&log, &m),
        &gyro_of(&log),
        DEFAULT_HALF_WINDOW_S,
    );
    let src = &p.source;
    assert_eq!(
        (src.boom_rate.as_str(), src.boom_accel.as_str()),
        ("boom_rate", "boom_accel")
    );
    assert_eq!(src.bellcrank_accel, "savitzky_golay(bellcrank_rate)");
    let b = [
        src.boom_rate_bias_deg_per_s.unwrap() - 0.15,
        src.bellcrank_rate_bias_deg_per_s.unwrap() + 0.10,
        src.boom_accel_bias_deg_per_s2.unwrap() - 0.2,
    ];
    assert!(
        b[0].abs() < 0.02 && b[1].abs() < 0.02 && b[2].abs() < 0.1,
        "{b:?}"
    );
    let (res_g, rows_g, text_g) = fit_and_weigh(&t, 7, Derivs::Gyro);
    let (res_d, rows_d, text_d) = fit_and_weigh(&t, 7, Derivs::Differentiated);
    let text = format!("gyro:\n{text_g}differentiator:\n{text_d}");
    println!("{text}");
    let truths = dynamic_plan::loading(&t, &m, 7).unwrap().1;
    let mut fine = 0;
    let mut in_2u = 0;
    for ((e, u), tr) in rows_g.iter().zip(&truths) {
        let kg = tr.payload.mass;
        assert!(e.abs() <= (0.01 * kg).max(20.0), "{text}");
        fine += (e.abs() <= (0.005 * kg).max(10.0)) as usize;
        in_2u += (e.abs() <= 2.0 * u) as usize;
    }
    assert!(
        fine >= 8 && in_2u >= 11,
        "{fine} fine, {in_2u} within 2u\n{text}"
    );
    assert!(res_g[0] < res_d[0], "{text}");
    assert_eq!(rows_d.len(), 12);
}
