//! Tests of the dynamic model: a hand-worked rotating body, the static limit against
//! the numerical model's virtual work, and the power balance f . q' = dE/dt.

use super::*;
use crate::math::cross;
use crate::model::{Options, forces};
use approx::assert_relative_eq;

fn machine() -> Machine {
    Machine::reference()
}

/// A motion q(t) = q0 + amp sin(w t) of both coordinates, exact rates.
fn sine(t: Real) -> Motion {
    let (q0, amp, w) = ([0.40, 0.30], [0.15, 0.10], [2.1, 2.9]);
    let mut mo = Motion::default();
    for k in 0..2 {
        let s = (w[k] * t).sin();
        let c = (w[k] * t).cos();
        mo.q[k] = q0[k] + amp[k] * s;
        mo.qd[k] = amp[k] * w[k] * c;
        mo.qdd[k] = -amp[k] * w[k] * w[k] * s;
    }
    mo
}

#[test]
fn a_single_rotating_body_needs_its_hand_worked_lift_force() {
    // The boom alone turns about O. With theta as coordinate its generalised force is
    // I_O theta'' + m g (T - O)_x (I_O = I_T + m |T - O|^2, constant, so no velocity
    // term); the lift force is that divided by dL1/dtheta = cross(B - O, u_AB).
    // Prescribe theta, theta', theta''; L1', L1'' follow in closed form from
    // B(theta): L' = u . B', L'' = (|B'|^2 - (u . B')^2) / L + u . B''.
    let m = machine();
    let pose = kinematics::forward(&m, 0.42, 0.3).unwrap();
    let (thd, thdd) = (0.35, -1.2); // rad/s, rad/s^2
    let rb = pose.b - pose.o;
    let bd = v2(-rb.y, rb.x) * thd;
    let bdd = v2(-rb.y, rb.x) * thdd - rb * (thd * thd);
    let ab = pose.b - pose.a;
    let l = ab.norm();
    let u = ab / l;
    let ld = u.dot(&bd);
    let ldd = (bd.norm_squared() - ld * ld) / l + u.dot(&bdd);
    let mo = Motion {
        q: [0.42, 0.3],
        qd: [ld, 0.0],
        qdd: [ldd, 0.0],
    };
    let s = state(&m, ModelKind::Analytical, &mo).unwrap();
    let (mass, i_t) = (m.boom.mass, 2100.0);
    let rt = pose.t - pose.o;
    let i_o = i_t + mass * rt.norm_squared();
    let hand = (i_o * thdd + mass * m.gravity * rt.x) / cross(rb, u);
    let g = m.gravity_vector();
    let model =
        mass * (s.cog[0].a - g).dot(&s.cog[0].j[0]) + i_t * s.angle[0].alpha * s.angle[0].j[0];
    // Finite-difference Jacobians: relative 1e-7 here (~0.01 N of ~100 kN), far
    // below a measured force's noise (0.5 bar on a 140 mm bore: ~770 N).
    assert_relative_eq!(model, hand, max_relative = 1e-7);
    assert_relative_eq!(s.angle[0].alpha, thdd, max_relative = 1e-6);
    assert_relative_eq!(s.angle[0].omega, thd, max_relative = 1e-8);
}

#[test]
fn at_rest_the_forces_are_the_numerical_models_virtual_work() {
    // docs/model.md §18 reduces to §8 at rest: every body's weight, minor masses included,
    // and a point load at P (payload at the bucket CoG) as the external force there.
    let m = machine();
    for (l1, l2) in [(0.1, 0.2), (0.45, 0.37), (0.7, 0.5)] {
        let mo = Motion {
            q: [l1, l2],
            ..Motion::default()
        };
        let s = state(&m, ModelKind::Analytical, &mo).unwrap();
        let r = regressor(&m, &s);
        let opts = Options { minor_masses: true };
        let load = 2500.0;
        let ext = m.gravity_vector() * load;
        let f0 = forces(&m, ModelKind::Numerical, opts, &s.pose, Vec2::zeros()).unwrap();
        let f1 = forces(&m, ModelKind::Numerical, opts, &s.pose, ext).unwrap();
        assert_relative_eq!(r.known[0], f0.lift_total, max_relative = 1e-8);
        assert_relative_eq!(r.known[1], f0.tilt, epsilon = 1e-8 * f0.lift_total.abs());
        let with = r.forces(&[0.0; NB], &payload_params(load, m.bucket.cog, 40.0));
        assert_relative_eq!(with[0], f1.lift_total, max_relative = 1e-8);
        assert_relative_eq!(with[1], f1.tilt, epsilon = 1e-8 * f1.lift_total.abs());
    }
}

/// Total energy (J): kinetic from positions differenced in time (independent of the
/// Jacobians), potential m (-g) . r; payload `mass` at `q_b` with inertia `ip`.
fn energy(m: &Machine, t: Real, inertia: &[Real; NB], mass: Real, q_b: Vec2, ip: Real) -> Real {
    let dt = 1e-4;
    let at = |t: Real| {
        let mo = sine(t);
        let pose = raw_pose(m, ModelKind::Analytical, mo.q[0], mo.q[1]).unwrap();
        let q = pose.h + rotate(q_b, pose.theta_bkt);
        (place(m, &pose), q)
    };
    let ((p0, q0), (pp, qp), (pm, qm)) = (at(t), at(t + dt), at(t - dt));
    let g = m.gravity_vector();
    let ms = masses(m);
    let mut e = 0.0;
    for b in 0..NB {
        let v = (pp.r[b] - pm.r[b]) / (2.0 * dt);
        let w = wrap(pp.phi[b] - pm.phi[b]) / (2.0 * dt);
        e += 0.5 * ms[b] * v.norm_squared() + 0.5 * inertia[b] * w * w - ms[b] * g.dot(&p0.r[b]);
    }
    let vq = (qp - qm) / (2.0 * dt);
    let wq = wrap(pp.phi[BUCKET] - pm.phi[BUCKET]) / (2.0 * dt);
    e + 0.5 * mass * vq.norm_squared() + 0.5 * ip * wq * wq - mass * g.dot(&q0)
}

#[test]
fn the_forces_deliver_the_power_the_energy_takes() {
    // f . q' = dE/dt along a moving trajectory of both cylinders (Lagrange's
    // equations imply it), with every body's inertia and an offset payload with its
    // own inertia: checks the accelerations, the velocity products and the payload
    // columns together.
    let m = machine();
    let ms = masses(&m);
    let mut inertia = [0.0; NB];
    for b in 0..NB {
        inertia[b] = ms[b] * 0.35_f64.powi(2);
    }
    let (mass, q_b, ip) = (3200.0, v2(0.8, 0.45), 600.0);
    for t in [0.3, 1.1, 2.0] {
        let mo = sine(t);
        let s = state(&m, ModelKind::Analytical, &mo).unwrap();
        let f = regressor(&m, &s).forces(&inertia, &payload_params(mass, q_b, ip));
        let power = f[0] * mo.qd[0] + f[1] * mo.qd[1];
        let dt = 2e-4;
        let de = (energy(&m, t + dt, &inertia, mass, q_b, ip)
            - energy(&m, t - dt, &inertia, mass, q_b, ip))
            / (2.0 * dt);
        // |power| ~ 1e4 W; the time differences (truncation ~E''' dt^2 / 6) are good to
        // ~1e-7 relative.
        assert_relative_eq!(power, de, epsilon = 1e-6 * power.abs().max(1e3));
    }
}

#[test]
fn both_models_give_the_same_dynamic_forces() {
    let m = machine();
    let mo = sine(0.7);
    let r = |k| regressor(&m, &state(&m, k, &mo).unwrap());
    let (a, n) = (r(ModelKind::Analytical), r(ModelKind::Numerical));
    for i in 0..2 {
        assert_relative_eq!(a.known[i], n.known[i], epsilon = 1e-6 * a.known[0].abs());
        for k in 0..4 {
            assert_relative_eq!(
                a.payload[i][k],
                n.payload[i][k],
                epsilon = 1e-6 * a.payload[i][0].abs().max(1.0)
            );
        }
    }
}

#[test]
fn friction_opposes_the_motion_by_direction_and_vanishes_at_rest() {
    // Extending at 0.2 m/s with 50 kN: 900 + 0.02 * 50000 + 3000 * 0.2 = 2500 N;
    // retracting at -0.2 m/s: -(700 + 1000) - 600 = -2300 N.
    let f = Friction {
        coulomb_extend_n: 900.0,
        coulomb_retract_n: 700.0,
        load_share: 0.02,
        viscous_n_s_per_m: 3000.0,
    };
    assert_relative_eq!(f.force(0.2, 50_000.0), 2500.0, max_relative = 1e-12);
    assert_relative_eq!(f.force(-0.2, 50_000.0), -2300.0, max_relative = 1e-12);
    assert_eq!(f.force(0.0, 50_000.0), 0.0);
}

#[test]
fn the_acceleration_slope_is_the_regressors_change_per_unit_acceleration() {
    // The regressor is affine in (L1ex'', L2ex''): the slope of coordinate j equals
    // the difference of two full states 0.5 m/s^2 apart in that coordinate (each
    // recomputed from its own finite differences), to round-off.
    let m = machine();
    let mo = sine(0.7);
    let s = state(&m, ModelKind::Analytical, &mo).unwrap();
    let r0 = regressor(&m, &s);
    for j in 0..2 {
        let mut mo1 = mo;
        mo1.qdd[j] += 0.5;
        let r1 = regressor(&m, &state(&m, ModelKind::Analytical, &mo1).unwrap());
        let d = regressor_accel_slope(&m, &s, j);
        for i in 0..2 {
            let scale = r0.known[i].abs();
            assert_relative_eq!(
                d.known[i] * 0.5,
                r1.known[i] - r0.known[i],
                epsilon = 1e-9 * scale
            );
            for b in 0..NB {
                let e = r1.inertia[i][b] - r0.inertia[i][b];
                assert_relative_eq!(d.inertia[i][b] * 0.5, e, epsilon = 1e-9);
            }
            for k in 0..4 {
                let e = r1.payload[i][k] - r0.payload[i][k];
                assert_relative_eq!(
                    d.payload[i][k] * 0.5,
                    e,
                    epsilon = 1e-9 * (1.0 + r0.payload[i][k].abs())
                );
            }
        }
    }
}
