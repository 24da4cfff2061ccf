//! Tests of the in-motion weigher: a clean lift weighed to the kilogram, and each
//! rejection rule on a lift built to break it.

use super::*;
use crate::calibrate::dynamics::Selection;
use crate::calibrate::dynamics_file::{FitSummary, Window};
use crate::math::v2;
use crate::model::dynamics::{Motion, NB};

const FR: Friction = Friction {
    coulomb_extend_n: 1200.0,
    coulomb_retract_n: 1000.0,
    load_share: 0.015,
    viscous_n_s_per_m: 3000.0,
};

fn dynamics_file(m: &Machine, accel_max: Real, l1_max: Real) -> DynamicsFile {
    let mut inertia = dy::slender_inertia(m);
    inertia[0] = 1500.0;
    inertia[2] = 650.0;
    let np = 11;
    DynamicsFile {
        schema: 1,
        table: "test".into(),
        model: "analytical".into(),
        machine: m.name.clone(),
        bodies: dy::BODY_NAMES.iter().map(|s| s.to_string()).collect(),
        inertia_kg_m2: inertia.to_vec(),
        lift_friction: FR,
        tilt_friction: FR,
        selection: Selection::default(),
        half_window_s: 0.25,
        window: Window {
            l1ex_min_m: 0.15,
            l1ex_max_m: l1_max,
            rate_max_m_per_s: 0.6,
            accel_max_m_per_s2: accel_max,
        },
        fit: FitSummary {
            lifts: 6,
            rows_lift: 1000,
            rows_tilt: 100,
            residual_rms_lift_n: 900.0,
            residual_rms_tilt_n: 1500.0,
            rank: np,
            condition: 10.0,
            parameters: vec![String::new(); np],
            estimate: vec![0.0; np],
            standard_error: vec![0.0; np],
            covariance: vec![vec![0.0; np]; np],
        },
        weights: Vec::new(),
        unidentified: Vec::new(),
    }
}

/// Minimum-jerk segments of the lift cylinder [(from, to, duration)], tilt held;
/// forces from the model with a 2000 kg load at (0.7, 0.35) m and the friction FR
/// (the tilt cylinder at rest, its friction the memory of a curl before), plus
/// `extra(t)` N on the lift cylinder (a contact).
fn lift_log(m: &Machine, segs: &[(Real, Real, Real)], extra: &dyn Fn(Real) -> Real) -> Prepared {
    let d = dynamics_file(m, 10.0, 0.8);
    let load = dy::payload_params(2000.0, v2(0.7, 0.35), 2000.0 * 0.09);
    let mut p = Prepared::default();
    let mut t0 = 0.0;
    // A curl before: the tilt cylinder slides outwards for 1 s.
    for i in 0..50 {
        let t = i as Real / 50.0;
        p.time.push(t);
        p.motion.push(Motion {
            q: [segs[0].0, 0.3 + 0.05 * t],
            qd: [0.0, 0.05],
            qdd: [0.0, 0.0],
        });
        p.force[0].push(Real::NAN);
        p.force[1].push(Real::NAN);
        t0 = t + 0.02;
    }
    for &(a, b, dur) in segs {
        let n = (dur * 50.0) as usize;
        for i in 0..n {
            let x = i as Real / n as Real;
            let dd = b - a;
            let mo = Motion {
                q: [a + dd * x * x * x * (10.0 - 15.0 * x + 6.0 * x * x), 0.35],
                qd: [dd * 30.0 * x * x * (1.0 - x) * (1.0 - x) / dur, 0.0],
                qdd: [
                    dd * (60.0 * x - 180.0 * x * x + 120.0 * x * x * x) / (dur * dur),
                    0.0,
                ],
            };
            let s = dy::state(m, ModelKind::Analytical, &mo).unwrap();
            let f = dy::regressor(m, &s).forces(&d.inertia(), &load);
            let per = f[0] / 2.0 + extra(t0);
            let v = mo.qd[0];
            let hyd = if v > 0.0 {
                (per + FR.coulomb_extend_n + FR.viscous_n_s_per_m * v) / (1.0 - FR.load_share)
            } else if v < 0.0 {
                (per - FR.coulomb_retract_n + FR.viscous_n_s_per_m * v) / (1.0 + FR.load_share)
            } else {
                per
            };
            // Tilt at rest after sliding outwards: + (Coulomb + share |F|).
            let tilt = (f[1] + FR.coulomb_extend_n) / (1.0 - FR.load_share);
            p.time.push(t0);
            p.motion.push(mo);
            p.force[0].push(hyd);
            p.force[1].push(tilt);
            t0 += 0.02;
        }
    }
    p
}

fn settings() -> Settings {
    Settings {
        truck_gap_s: 120.0,
        payload_gyration_m: 0.3,
    }
}

#[test]
fn a_clean_lift_is_weighed_to_the_kilogram() {
    // Forces made by the model itself with the file's friction and inertia, no noise:
    // the weigher must give 2000 kg back (the J_H assumption k = 0.3 m is the truth's).
    let m = Machine::reference();
    let p = lift_log(&m, &[(0.05, 0.78, 4.0)], &|_| 0.0);
    let d = dynamics_file(&m, 10.0, 0.8);
    let lifts = weigh(&m, ModelKind::Analytical, &d, &p, &settings());
    assert_eq!(lifts.len(), 1);
    let l = &lifts[0];
    assert_eq!(l.quality.rejected, None);
    let kg = l.payload_kg.unwrap();
    assert!((kg - 2000.0).abs() < 1.0, "{kg}");
    assert!(
        (l.quality.cog_x_m - 0.7).abs() < 0.01,
        "{}",
        l.quality.cog_x_m
    );
}

#[test]
fn a_stall_within_the_lift_is_rejected_as_a_reversal() {
    let m = Machine::reference();
    let p = lift_log(
        &m,
        &[(0.05, 0.4, 2.5), (0.4, 0.4, 0.5), (0.4, 0.78, 2.5)],
        &|_| 0.0,
    );
    let d = dynamics_file(&m, 10.0, 0.8);
    let lifts = weigh(&m, ModelKind::Analytical, &d, &p, &settings());
    assert_eq!(lifts.len(), 2);
    for l in &lifts {
        assert!(
            l.quality
                .rejected
                .as_deref()
                .unwrap()
                .starts_with("reversal"),
            "{:?}",
            l.quality
        );
    }
}

#[test]
fn a_pile_force_during_the_lift_is_rejected_as_contact() {
    // 15 kN on each lift cylinder, fading in over the lift: no free load fits it.
    let m = Machine::reference();
    let p = lift_log(&m, &[(0.05, 0.78, 4.0)], &|t| {
        15_000.0 * ((t - 1.0) / 4.0).clamp(0.0, 1.0)
    });
    let d = dynamics_file(&m, 10.0, 0.8);
    let l = &weigh(&m, ModelKind::Analytical, &d, &p, &settings())[0];
    assert!(
        l.quality
            .rejected
            .as_deref()
            .unwrap()
            .starts_with("contact"),
        "{:?}",
        l.quality
    );
}

#[test]
fn a_lift_into_the_stroke_end_is_rejected() {
    let m = Machine::reference();
    let end = m.lift.stroke - 0.001;
    let p = lift_log(&m, &[(0.05, end, 4.0)], &|_| 0.0);
    let d = dynamics_file(&m, 10.0, m.lift.stroke);
    let l = &weigh(&m, ModelKind::Analytical, &d, &p, &settings())[0];
    assert!(
        l.quality
            .rejected
            .as_deref()
            .unwrap()
            .starts_with("stroke end"),
        "{:?}",
        l.quality
    );
}

#[test]
fn a_lift_faster_than_the_identification_is_rejected() {
    // The identification saw at most 0.05 m/s^2; this 2 s lift peaks near 1.05 m/s^2.
    let m = Machine::reference();
    let p = lift_log(&m, &[(0.05, 0.78, 2.0)], &|_| 0.0);
    let d = dynamics_file(&m, 0.05, 0.8);
    let l = &weigh(&m, ModelKind::Analytical, &d, &p, &settings())[0];
    assert!(
        l.quality
            .rejected
            .as_deref()
            .unwrap()
            .starts_with("acceleration"),
        "{:?}",
        l.quality
    );
    let _ = NB;
}

/// A weighed lift from `start` to `end` (s) of `kg` with noise u = 10 kg only.
fn weighed(start: Real, end: Real, kg: Real) -> Lift {
    Lift {
        start_s: start,
        end_s: end,
        payload_kg: Some(kg),
        payload_u_kg: Some(10.0),
        budget: Budget {
            noise_kg: 10.0,
            ..Budget::default()
        },
        quasi_static_kg: None,
        window: None,
        quality: Quality {
            rejected: None,
            residual_rms_lift_n: 0.0,
            residual_rms_tilt_n: 0.0,
            cog_x_m: 0.0,
            cog_z_m: 0.0,
        },
        gradient: Vec::new(),
    }
}

/// Labels at 10 Hz over 0..100 s: `cells` (time s, text).
fn events(cells: &[(Real, &str)]) -> (Vec<Real>, crate::log::Labels) {
    let time: Vec<Real> = (0..1000).map(|i| i as Real * 0.1).collect();
    let labels = crate::log::Labels::from_cells(
        time.len(),
        cells.iter().map(|&(t, s)| ((t * 10.0).round() as usize, s)),
    );
    (time, labels)
}

#[test]
fn trucks_follow_the_gap_without_truck_labels() {
    // Lifts at 0, 20, 40 s and 200, 220 s; a gap of 157 s > 120 s splits them into
    // trucks of 3 and 2 lifts, totals 3000 and 2000 kg, u = 10 sqrt(3) and 10 sqrt(2)
    // kg (independent noise in quadrature). Labels without the word truck (`dump`)
    // leave the gap rule in force.
    let m = Machine::reference();
    let d = dynamics_file(&m, 10.0, 0.8);
    let lifts: Vec<Lift> = [0.0, 20.0, 40.0, 200.0, 220.0]
        .iter()
        .map(|&t| weighed(t, t + 3.0, 1000.0))
        .collect();
    let (time, labels) = events(&[(5.0, "dump"), (25.0, "dump, fast")]);
    assert_eq!(TruckEvents::from_labels("Event", &time, &labels), None);
    let t = trucks_by(&lifts, &d, 120.0, None);
    assert_eq!(t.len(), 2);
    assert_eq!(
        (t[0].lifts.clone(), t[1].lifts.clone()),
        (vec![1, 2, 3], vec![4, 5])
    );
    assert_eq!((t[0].total_kg, t[1].total_kg), (3000.0, 2000.0));
    assert!((t[0].total_u_kg - 10.0 * 3f64.sqrt()).abs() < 1e-9);
    assert_eq!(grouped_by(None, 120.0), "gap (--truck-gap-s 120 s)");
}

#[test]
fn truck_labels_override_the_gap() {
    // Six lifts at 0, 10, 20, 30, 40 and 90 s (the 47 s gap is under 120 s: one truck
    // by the gap rule, and a 30 s gap rule would split at it).
    // Names: `truck 1` at 0 s, `Truck 2` at 25 s (held for 3 samples: one label):
    // lifts 1-3 are truck 1, lifts 4-6 truck 2 by name ...
    // ... and the mark `truck full` at 35 s splits truck 2 again: lifts 4 | 5, 6 (a
    // mark starts a new truck at the next lift, the name stays `Truck 2`).
    // The gap is not used with truck labels: 90 s stays with lift 5 under a 30 s gap.
    // A rejected lift (at 50 s) belongs to no truck.
    let m = Machine::reference();
    let d = dynamics_file(&m, 10.0, 0.8);
    let mut lifts: Vec<Lift> = [0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 90.0]
        .iter()
        .map(|&t| weighed(t, t + 3.0, 1000.0))
        .collect();
    lifts[5].payload_kg = None;
    let (time, labels) = events(&[
        (0.0, "truck 1"),
        (5.0, "dump"),
        (25.0, "Truck 2"),
        (25.1, "Truck 2"),
        (25.2, "Truck 2"),
        (35.0, "truck full"),
    ]);
    let ev = TruckEvents::from_labels("Event", &time, &labels).expect("truck labels");
    let t = trucks_by(&lifts, &d, 30.0, Some(&ev));
    let groups: Vec<Vec<usize>> = t.iter().map(|t| t.lifts.clone()).collect();
    assert_eq!(groups, vec![vec![1, 2, 3], vec![4], vec![5, 7]]);
    let names: Vec<Option<&str>> = t.iter().map(|t| t.label.as_deref()).collect();
    assert_eq!(names, [Some("truck 1"), Some("Truck 2"), Some("Truck 2")]);
    assert_eq!(
        grouped_by(Some(&ev), 30.0),
        "event channel \"Event\" (truck labels)"
    );
    // Marks alone (no names): `new truck` at 15 s and 45 s: lifts 1-2 | 3-5 | 7.
    let (time, labels) = events(&[(15.0, "new truck"), (45.0, "NEW TRUCK")]);
    let ev = TruckEvents::from_labels("Event", &time, &labels).unwrap();
    let groups: Vec<Vec<usize>> = trucks_by(&lifts, &d, 1e9, Some(&ev))
        .iter()
        .map(|t| t.lifts.clone())
        .collect();
    assert_eq!(groups, vec![vec![1, 2], vec![3, 4, 5], vec![7]]);
}
