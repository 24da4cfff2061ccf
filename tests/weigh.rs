//! The CoG-independent weighing (docs/model.md §17) over random
//! poses, loads and load points, both models: forward statics with a point load,
//! weighed back by the same and by the other model (independent derivations: the
//! analytical statics' superposition and the numerical constraint Jacobian).

use std::cell::Cell;

use loadercal::machine::Machine;
use loadercal::model::{ModelKind, Options, forces_with_point_load, pose, weigh};
use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};

const CASES: u32 = 160;

#[test]
fn weigh_inverts_a_point_load_over_random_poses_and_both_models() {
    let m = Machine::reference();
    let mut runner = TestRunner::new(Config {
        cases: CASES,
        ..Config::default()
    });
    let accepted = Cell::new(0u32);
    let strategy = (
        0.0..=1.0f64,
        0.0..=1.0f64,
        0.0..6000.0f64,
        -0.6..0.6f64,
        any::<bool>(),
        any::<bool>(),
    );
    runner
        .run(&strategy, |(u1, u2, mass, dx, numerical, minor)| {
            let (kind, other) = if numerical {
                (ModelKind::Numerical, ModelKind::Analytical)
            } else {
                (ModelKind::Analytical, ModelKind::Numerical)
            };
            let opts = Options {
                minor_masses: minor,
            };
            let p = pose(&m, kind, u1 * m.lift.stroke, u2 * m.tilt.stroke);
            prop_assume!(p.is_ok());
            let p = p.unwrap();
            accepted.set(accepted.get() + 1);
            let f = forces_with_point_load(&m, kind, &p, mass, dx, opts).unwrap();
            for by in [kind, other] {
                let w = weigh(&m, by, &p, f.lift_total, f.tilt, opts).unwrap();
                // Forces of ~1e5 N at round-off 1e-16 relative, through S^-1 (~1e-3 kg/N).
                prop_assert!((w.mass - mass).abs() < 1e-6, "{by:?}: {} vs {mass}", w.mass);
                prop_assert!(
                    (w.moment - mass * dx).abs() < 1e-6,
                    "{by:?}: m dx {}",
                    w.moment
                );
                prop_assert!(w.det_kin > 5.0, "det {}", w.det_kin);
            }
            // The chassis carries the load: Delta (O + A + C)_z = m g.
            let e = forces_with_point_load(&m, kind, &p, 0.0, 0.0, opts).unwrap();
            let up = |f: &loadercal::model::Forces| {
                let r = f.reactions;
                r.o.y + r.a.y + r.c.y
            };
            prop_assert!((up(&f) - up(&e) - mass * m.gravity).abs() < 1e-6);
            Ok(())
        })
        .unwrap();
    // Every one of the configured cases ran on a reachable pose.
    assert_eq!(accepted.get(), CASES);
}
