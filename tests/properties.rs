//! Property tests: identities that must hold at every pose and on any machine.
//! - forward -> inverse kinematics round trip;
//! - forces -> estimate round trip, with zero and random external loads;
//! - the vertical identity O_z + A_z + C_z = total weight + downward external load;
//! - the same on a second machine made by moving every point and mass of the
//!   reference one (so no number of the reference machine can hide in the code).

use loadercal::machine::{Machine, RawMachine};
use loadercal::math::{Vec2, v2};
use loadercal::model::{Options, kinematics, statics};
use proptest::prelude::*;

/// The reference machine with every point moved by up to `s` m and every mass
/// scaled by up to +-20 %, driven by `k` (deterministic per k).
fn moved_machine(k: &[f64; 24]) -> Machine {
    let mut raw: RawMachine = Machine::reference().raw.clone();
    let s = 0.02;
    let mv = |p: &mut [f64; 2], a: f64, b: f64| {
        p[0] += s * a;
        p[1] += s * b;
    };
    mv(&mut raw.chassis.A, k[0], k[1]);
    mv(&mut raw.chassis.C, k[2], k[3]);
    mv(&mut raw.boom.B, k[4], k[5]);
    mv(&mut raw.boom.E, k[6], k[7]);
    mv(&mut raw.boom.cog, k[8], k[9]);
    mv(&mut raw.bellcrank.D, k[10], k[11]);
    mv(&mut raw.bellcrank.F, k[12], k[13]);
    mv(&mut raw.bellcrank.cog, k[14], k[15]);
    mv(&mut raw.bucket.G, k[16], k[17]);
    mv(&mut raw.bucket.cog, k[18], k[19]);
    raw.boom.H[0] += s * k[20];
    raw.boom.mass *= 1.0 + 0.2 * k[21];
    raw.bellcrank.mass *= 1.0 + 0.2 * k[22];
    raw.bucket.mass *= 1.0 + 0.2 * k[23];
    // Stops wide open: the identities hold at any assembled pose.
    raw.stops.bucket_dump_deg = -179.0;
    raw.stops.bucket_rollback_deg = 179.0;
    Machine::from_raw(raw, "moved machine").expect("a slightly moved machine is still valid")
}

fn total_weight(m: &Machine, minor: bool) -> f64 {
    let mut kg = m.boom.mass + m.bellcrank.mass + m.bucket.mass;
    if minor {
        kg += m.link_mass
            + m.lift.count as f64 * (m.lift.case_mass + m.lift.rod_mass)
            + m.tilt.count as f64 * (m.tilt.case_mass + m.tilt.rod_mass);
    }
    kg * m.gravity
}

/// Checks every identity at (u1, u2) in stroke fractions. A pose that does not
/// assemble is rejected with `prop_assume!` (the machine need not assemble
/// everywhere): proptest draws another case, so each test checks its full count of
/// assembled poses, and fails if too many are rejected (max_global_rejects).
fn check_identities(
    m: &Machine,
    u1: f64,
    u2: f64,
    ext: Vec2,
    minor: bool,
) -> Result<(), TestCaseError> {
    let (l1, l2) = (u1 * m.lift.stroke, u2 * m.tilt.stroke);
    let pose = kinematics::forward(m, l1, l2);
    prop_assume!(pose.is_ok(), "the pose does not assemble");
    let pose = pose.unwrap();
    // Inverse kinematics of the sensor angles gives the extensions back.
    let ex = kinematics::inverse(m, pose.theta_boom, pose.bellcrank_rel());
    prop_assert!((ex.l1ex - l1).abs() < 1e-9, "l1ex {} vs {}", ex.l1ex, l1);
    prop_assert!((ex.l2ex - l2).abs() < 1e-9, "l2ex {} vs {}", ex.l2ex, l2);

    let opts = Options {
        minor_masses: minor,
    };
    let f = statics::forces(m, &pose, ext, opts);
    let r = &f.reactions;
    // The chassis carries the implement: O_z + A_z + C_z = weight - F_z.
    let vertical = r.o.y + r.a.y + r.c.y;
    let want = total_weight(m, minor) - ext.y;
    prop_assert!(
        (vertical - want).abs() < 1e-6 * want.abs().max(1.0),
        "vertical {vertical} vs {want}"
    );
    // Horizontal: O_x + A_x + C_x = -F_x.
    prop_assert!((r.o.x + r.a.x + r.c.x + ext.x).abs() < 1e-6 * (1.0 + ext.x.abs()));

    // The inverse problem gives the external load back (away from the singular curve).
    let e = statics::estimate(m, &pose, f.lift_total, f.tilt, opts);
    // Near the singular curve (|obs| <= 0.01) the estimate is ill-conditioned; the
    // zero-load grid test below counts how many poses pass this test.
    if e.obs.abs() > 0.01 {
        prop_assert!(
            (e.force - ext).norm() < 1e-6,
            "estimate {:?} vs {:?} (obs {})",
            e.force,
            ext,
            e.obs
        );
        for ((name, a), (_, b)) in e.reactions.named().iter().zip(r.named().iter()) {
            prop_assert!(
                (a - b).norm() < 1e-6 * (1.0 + b.norm()),
                "reaction {name}: {a:?} vs {b:?}"
            );
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, .. ProptestConfig::default() })]

    #[test]
    fn reference_machine_identities(u1 in 0.0..=1.0f64, u2 in 0.0..=1.0f64, minor in any::<bool>()) {
        check_identities(&Machine::reference(), u1, u2, Vec2::zeros(), minor)?;
    }

    #[test]
    fn reference_machine_with_random_loads(
        u1 in 0.0..=1.0f64, u2 in 0.0..=1.0f64,
        fx in -60e3..60e3f64, fz in -60e3..60e3f64, minor in any::<bool>(),
    ) {
        check_identities(&Machine::reference(), u1, u2, v2(fx, fz), minor)?;
    }

    #[test]
    fn moved_machine_identities(
        k in prop::array::uniform24(-1.0..1.0f64),
        u1 in 0.0..=1.0f64, u2 in 0.0..=1.0f64,
        fx in -60e3..60e3f64, fz in -60e3..60e3f64,
    ) {
        let m = moved_machine(&k);
        check_identities(&m, u1, u2, v2(fx, fz), false)?;
        check_identities(&m, u1, u2, v2(fx, fz), true)?;
    }
}

#[test]
fn zero_load_estimate_is_zero_to_round_off() {
    // docs/model.md §7's consistency check: the thesis saw +-2 N; double precision allows far less.
    let m = Machine::reference();
    let mut worst: f64 = 0.0;
    let (mut assembled, mut checked) = (0, 0);
    for i in 0..=20 {
        for j in 0..=20 {
            let Ok(pose) = kinematics::forward(
                &m,
                m.lift.stroke * i as f64 / 20.0,
                m.tilt.stroke * j as f64 / 20.0,
            ) else {
                continue;
            };
            assembled += 1;
            let f = statics::forces(&m, &pose, Vec2::zeros(), Options::default());
            let e = statics::estimate(&m, &pose, f.lift_total, f.tilt, Options::default());
            if e.obs.abs() > 0.01 {
                worst = worst.max(e.force.norm());
                checked += 1;
            }
        }
    }
    // A filter that skipped every pose would pass on nothing: most of the 21 x 21
    // grid over both strokes assembles and is well conditioned.
    assert!(
        assembled > 441 / 2 && checked > assembled * 3 / 4,
        "{assembled} of 441 grid poses assemble, {checked} well conditioned"
    );
    assert!(
        worst < 1e-6,
        "largest |F| of a zero-load estimate: {worst} N"
    );
}
