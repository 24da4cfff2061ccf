//! chassis --dynamics: the bodies' inertial loads in the pin reactions (d'Alembert,
//! docs/model.md §18, §19). The static limit (no motion gives the quasi-static pins),
//! the implement's momentum balance (the chassis pins supply sum m_b a_b), and the
//! cylinder forces of the inertial loads against the dynamic model's regressor (virtual
//! work, an independent derivation), both models.

use loadercal::analysis::chassis::{self as ch, ContactPoint, LoadState, inertia};
use loadercal::machine::Machine;
use loadercal::math::Vec2;
use loadercal::model::dynamics::{self, Friction, Motion, NB};
use loadercal::model::{ModelKind, Options};

const MINOR: Options = Options { minor_masses: true };

/// Inertias of the order of a 16 t loader's (kg m^2; the minor bodies' slender-bar
/// values), and a friction with every term.
fn dynamics_of(m: &Machine) -> inertia::Dynamics {
    let mut i = dynamics::slender_inertia(m);
    i[0] = 2400.0;
    i[1] = 90.0;
    i[2] = 700.0;
    let f = Friction {
        coulomb_extend_n: 900.0,
        coulomb_retract_n: 700.0,
        load_share: 0.02,
        viscous_n_s_per_m: 4000.0,
    };
    inertia::Dynamics {
        inertia: i,
        friction: [f, f],
        half_window_s: 0.3,
    }
}

fn setup(kind: ModelKind) -> ch::Setup {
    ch::Setup {
        kind,
        opts: MINOR,
        contact_point: ContactPoint::Edge,
        min_obs: 0.05,
        dynamics: Some(dynamics_of(&Machine::reference())),
    }
}

/// Pressures (Pa) of a measured state: 160 and 40 bar lift, 90 and 30 bar tilt.
const P: [f64; 4] = [160e5, 40e5, 90e5, 30e5];

#[test]
fn at_rest_the_pins_in_motion_are_the_quasi_static_pins() {
    // Zero rate and acceleration: no inertial load and no friction (Coulomb and load
    // share act only while sliding), so the reactions must be those of `pins_at`.
    let m = Machine::reference();
    for kind in [ModelKind::Analytical, ModelKind::Numerical] {
        let su = setup(kind);
        for state in [LoadState::Carry, LoadState::Contact] {
            let mo = Motion {
                q: [0.3, 0.4],
                ..Default::default()
            };
            let dy = su.dynamics.unwrap();
            let got = ch::pins_in_motion(&m, &su, &dy, &mo, P, state).unwrap();
            let want =
                ch::pins_at(&m, kind, MINOR, 0.3, 0.4, P, state, ContactPoint::Edge).unwrap();
            for ((n, a), (_, b)) in got.reactions.named().iter().zip(want.reactions.named()) {
                assert!(
                    (a - b).norm() < 1e-6 * b.norm().max(1.0),
                    "{kind:?} {state:?} {n}: {a} vs {b}"
                );
            }
            assert_eq!(got.load, want.load);
        }
    }
}

#[test]
fn the_inertial_loads_balance_the_implements_momentum_and_match_the_regressor() {
    // A lift accelerating and a tilt decelerating. Newton for the whole implement: the
    // reactions that hold the inertial loads alone sum at the chassis pins to
    // O + A + C = sum_b m_b a_b. The cylinder forces they take must equal the
    // regressor's (d'Alembert by virtual work over the Jacobians, model/dynamics.rs):
    // f(motion) - f(rest at the same pose) with the same inertias, no payload.
    let m = Machine::reference();
    let mo = Motion {
        q: [0.3, 0.4],
        qd: [0.12, -0.05],
        qdd: [0.6, -0.4],
    };
    let rest = Motion {
        q: mo.q,
        ..Default::default()
    };
    for kind in [ModelKind::Analytical, ModelKind::Numerical] {
        let dy = dynamics_of(&m);
        let held = inertia::inertial_forces(&m, kind, MINOR, &dy, &mo).unwrap();
        let st = dynamics::state(&m, kind, &mo).unwrap();
        let mass = dynamics::masses(&m);
        let momentum = (0..NB).fold(Vec2::zeros(), |acc, b| acc + st.cog[b].a * mass[b]);
        let r = &held.reactions;
        let sum = r.o + r.a + r.c;
        assert!(
            (sum - momentum).norm() < 1e-6 * momentum.norm(),
            "{kind:?}: O + A + C {sum} against sum m a {momentum}"
        );
        assert!(momentum.norm() > 1000.0, "{momentum}: the test must move");
        let f_move = dynamics::regressor(&m, &st).forces(&dy.inertia, &[0.0; 4]);
        let st0 = dynamics::state(&m, kind, &rest).unwrap();
        let f_rest = dynamics::regressor(&m, &st0).forces(&dy.inertia, &[0.0; 4]);
        for (k, got) in [held.lift_total, held.tilt].into_iter().enumerate() {
            let want = f_move[k] - f_rest[k];
            assert!(
                (got - want).abs() < 1e-5 * want.abs() + 0.5,
                "{kind:?} cylinder {k}: {got} N against the regressor's {want} N"
            );
        }
    }
}

#[test]
fn in_motion_the_external_load_is_found_without_the_inertia_and_friction() {
    // Pressures made from a known motion: the weights of a 2000 kg point load at P,
    // plus the inertial cylinder forces, plus friction. pins_in_motion must weigh the
    // 2000 kg back (the quasi-static weighing of the same pressures is off by the
    // inertia and friction), and its pins be the quasi-static pins of the load plus
    // the inertial reactions.
    let m = Machine::reference();
    let su = setup(ModelKind::Analytical);
    let dy = su.dynamics.unwrap();
    let mo = Motion {
        q: [0.3, 0.4],
        qd: [0.12, -0.05],
        qdd: [0.6, -0.4],
    };
    let pose = loadercal::model::pose(&m, su.kind, 0.3, 0.4).unwrap();
    let load =
        loadercal::model::forces_with_point_load(&m, su.kind, &pose, 2000.0, 0.0, MINOR).unwrap();
    let held = inertia::inertial_forces(&m, su.kind, MINOR, &dy, &mo).unwrap();
    let mech = [load.lift_total + held.lift_total, load.tilt + held.tilt];
    // Hydraulic force per cylinder h = mech/count + friction(v, h): a fixed point.
    let counts = [m.lift.count as f64, m.tilt.count as f64];
    let hyd: Vec<f64> = (0..2)
        .map(|k| {
            let mut h = mech[k] / counts[k];
            for _ in 0..50 {
                h = mech[k] / counts[k] + dy.friction[k].force(mo.qd[k], h);
            }
            h
        })
        .collect();
    // Rod sides at zero: the piston side alone gives the force.
    let p = [
        hyd[0] / m.lift.piston_area(),
        0.0,
        hyd[1] / m.tilt.piston_area(),
        0.0,
    ];
    let got = ch::pins_in_motion(&m, &su, &dy, &mo, p, LoadState::Carry).unwrap();
    let kg = -got.external.y / m.gravity;
    assert!((kg - 2000.0).abs() < 1e-3, "{kg} kg");
    let quasi = ch::pins_at(
        &m,
        su.kind,
        MINOR,
        0.3,
        0.4,
        p,
        LoadState::Carry,
        ContactPoint::Edge,
    )
    .unwrap();
    let kg_quasi = -quasi.external.y / m.gravity;
    assert!(
        (kg_quasi - 2000.0).abs() > 20.0,
        "the motion must matter: {kg_quasi} kg"
    );
    let want = inertia::add(&load.reactions, &held.reactions);
    for ((n, a), (_, b)) in got.reactions.named().iter().zip(want.named()) {
        assert!((a - b).norm() < 1e-3 * b.norm().max(1.0), "{n}: {a} vs {b}");
    }
}
