//! Tests of fit-dynamics: friction from a constructed up/down lift pair.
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
