//! Weighing without the load-at-P assumption (docs/model.md §17).
//!
//! Out of contact the payload is a vertical force m g at an unknown point Q fixed
//! in the bucket. With the cylinder lengths q = (L1, L2) as generalised
//! coordinates, virtual work gives the cylinder forces (total lift force for i = 1)
//!
//!   f_i = f_i0 + m g dQ_up/dL_i,   dQ_up/dL_i = dP_up/dL_i + dx dtheta_bkt/dL_i,
//!
//! "up" being against gravity (the chassis z axis on level ground; with a pitched
//! chassis, minus the gravity direction), dx the load's offset from P along the
//! horizontal h (perpendicular to gravity, forward positive: h = x on level
//! ground), and f_i0 the forces with an empty bucket (every body's weight, the link
//! and cylinders included with `minor_masses`). The two equations are linear in
//! (m, m dx); their matrix S (N/kg and N/(kg m)) has determinant
//! g^2 dH_up/dL1 dtheta_bkt/dL2 (dH/dL2 = 0), far from singular over the workspace.
//! Two forces give the two unknowns exactly: there is no per-sample residual.
//!
//! The two models find S independently:
//! - analytical: by superposition through the body-by-body statics (the virtual-work
//!   identity: a unit weight at P and at P + h, minus the empty bucket);
//! - numerical: from the Newton solution's constraint Jacobian (dq/dL_i solves
//!   Phi_q dq = e_i, the driver row of cylinder i), i.e. the positions' derivatives.
//!
//! Units: kg, m, N, rad; forces positive = pushing.

use nalgebra::{Matrix2, Vector2};

use crate::machine::Machine;
use crate::math::{Real, Vec2, rotate, v2};
use crate::model::numerical::{self, system};
use crate::model::{Forces, ModelError, ModelKind, Options, Pose, statics};

/// The payload at one pose from the two cylinder forces (docs/model.md §17).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Weighing {
    /// Payload mass (kg); positive for a load in the bucket.
    pub mass: Real,
    /// The load's horizontal offset from P (m), perpendicular to gravity, forward
    /// positive; undetermined (NaN) when `mass` is 0.
    pub dx: Real,
    /// First moment m dx (kg m): the second unknown, defined for any mass.
    pub moment: Real,
    /// The sensitivity, f - f0 = S [m, m dx]: rows lift, tilt; columns N/kg, N/(kg m).
    pub sens: Matrix2<Real>,
    /// S^-1: row 0 is dm/df_i (kg/N), row 1 d(m dx)/df_i (kg m/N).
    pub inv: Matrix2<Real>,
    /// Kinematic determinant dH_up/dL1 * dtheta_bkt/dL2 (rad/m) = det S / g^2.
    pub det_kin: Real,
    /// Forces with an empty bucket (N): total lift, tilt.
    pub f0: Vector2<Real>,
    /// The measured forces the estimate came from (N): total lift, tilt.
    pub f: Vector2<Real>,
}

impl Weighing {
    /// dm/df_lift, dm/df_tilt (kg/N): propagates force (pressure) uncertainties.
    pub fn mass_gradient(&self) -> [Real; 2] {
        [self.inv[(0, 0)], self.inv[(0, 1)]]
    }
    /// d(dx)/df_lift, d(dx)/df_tilt (m/N) at this solution (unbounded as m -> 0).
    pub fn dx_gradient(&self) -> [Real; 2] {
        let row = |j: usize| (self.inv[(1, j)] - self.dx * self.inv[(0, j)]) / self.mass;
        [row(0), row(1)]
    }
}

/// The gravity direction's unit "up" and the horizontal h (forward) of `m`'s chassis.
pub fn up_and_horizontal(m: &Machine) -> (Vec2, Vec2) {
    let g = m.gravity_vector();
    let up = -g / g.norm();
    (up, v2(up.y, -up.x))
}

/// The sensitivity S and the empty-bucket forces f0 at `pose`.
fn sensitivity(
    m: &Machine,
    kind: ModelKind,
    pose: &Pose,
    opts: Options,
) -> Result<(Matrix2<Real>, Vector2<Real>, Real), ModelError> {
    match kind {
        ModelKind::Analytical => Ok(analytical_sensitivity(m, pose, opts)),
        ModelKind::Numerical => numerical_sensitivity(m, pose, opts),
    }
}

/// Superposition through the closed-form statics: f(unit weight at P) - f0 and
/// f(unit weight at P + h) - f(unit weight at P), per kg and per kg m.
fn analytical_sensitivity(
    m: &Machine,
    pose: &Pose,
    opts: Options,
) -> (Matrix2<Real>, Vector2<Real>, Real) {
    let gv = m.gravity_vector();
    let (_, h) = up_and_horizontal(m);
    let [f0, at_p, at_ph] = statics::cylinder_forces_load_at(
        m,
        pose,
        [(Vec2::zeros(), pose.p), (gv, pose.p), (gv, pose.p + h)],
        opts,
    )
    .map(|(lift, tilt)| Vector2::new(lift, tilt));
    let a = at_p - f0;
    let b = at_ph - at_p;
    let s = Matrix2::new(a[0], b[0], a[1], b[1]);
    (s, f0, s.determinant() / gv.norm_squared())
}

/// The positions' derivatives from the numerical model's constraint Jacobian.
fn numerical_sensitivity(
    m: &Machine,
    pose: &Pose,
    opts: Options,
) -> Result<(Matrix2<Real>, Vector2<Real>, Real), ModelError> {
    let sol = numerical::solve_near(m, pose)?;
    let f = numerical::forces_at(m, &sol, Vec2::zeros(), opts)?;
    let s = numerical::system_at(m, &sol, opts.minor_masses);
    let lu = system::jacobian_t(m, &s).transpose().lu();
    let (up, h) = up_and_horizontal(m);
    let g = m.gravity;
    let bucket = s.bodies[system::BUCKET];
    let arm_p = rotate(bucket.cog, bucket.theta);
    let mut sens = Matrix2::zeros();
    let mut dh_up = [0.0; 2];
    let mut dtheta = [0.0; 2];
    for (i, row) in [system::row::LIFT, system::row::TILT]
        .into_iter()
        .enumerate()
    {
        let mut e = system::Vector::zeros();
        e[row] = 1.0;
        let dq = lu.solve(&e).ok_or_else(|| {
            ModelError::Solver(format!(
                "at L1ex {:.4} m, L2ex {:.4} m: the constraint Jacobian is singular",
                pose.l1ex, pose.l2ex
            ))
        })?;
        let c = 3 * system::BUCKET;
        let dh = v2(dq[c], dq[c + 1]);
        dh_up[i] = dh.dot(&up);
        dtheta[i] = dq[c + 2];
        // dP/dL = dH/dL + dtheta/dL perp(P - H); perp(v) . up = v . h.
        sens[(i, 0)] = g * (dh_up[i] + dtheta[i] * arm_p.dot(&h));
        sens[(i, 1)] = g * dtheta[i];
    }
    let det_kin = dh_up[0] * dtheta[1] - dh_up[1] * dtheta[0];
    Ok((sens, Vector2::new(f.lift_total, f.tilt), det_kin))
}

/// The payload (kg) and its horizontal offset dx (m) from P, from the total lift
/// force and the tilt force (N) at `pose`, by the chosen model (docs/model.md §17).
pub fn weigh(
    m: &Machine,
    kind: ModelKind,
    pose: &Pose,
    lift_total: Real,
    tilt: Real,
    opts: Options,
) -> Result<Weighing, ModelError> {
    let (sens, f0, det_kin) = sensitivity(m, kind, pose, opts)?;
    let inv = sens.try_inverse().ok_or_else(|| {
        ModelError::Solver(format!(
            "at L1ex {:.4} m, L2ex {:.4} m: the weighing equations are singular",
            pose.l1ex, pose.l2ex
        ))
    })?;
    let f = Vector2::new(lift_total, tilt);
    let x = inv * (f - f0);
    let (mass, moment) = (x[0], x[1]);
    Ok(Weighing {
        mass,
        dx: if mass != 0.0 {
            moment / mass
        } else {
            Real::NAN
        },
        moment,
        sens,
        inv,
        det_kin,
        f0,
        f,
    })
}

/// Forward statics with a vertical point load `mass` (kg) at Q = P + dx h (h the
/// horizontal perpendicular to gravity, forward), every hinge reaction included;
/// the minor masses per `opts`.
pub fn forces_with_point_load(
    m: &Machine,
    kind: ModelKind,
    pose: &Pose,
    mass: Real,
    dx: Real,
    opts: Options,
) -> Result<Forces, ModelError> {
    let (_, h) = up_and_horizontal(m);
    let load = m.gravity_vector() * mass;
    match kind {
        ModelKind::Analytical => Ok(statics::forces_load_at(
            m,
            pose,
            load,
            pose.p + h * dx,
            opts,
        )),
        ModelKind::Numerical => {
            let sol = numerical::solve_near(m, pose)?;
            let arm = sol.pose.p + h * dx - sol.pose.h;
            numerical::forces_with_load_at(m, &sol, load, arm, opts)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::cross;
    use crate::model::{estimate, kinematics, pose};
    use approx::assert_relative_eq;

    const KINDS: [ModelKind; 2] = [ModelKind::Analytical, ModelKind::Numerical];
    const MINOR: Options = Options { minor_masses: true };

    #[test]
    fn a_load_on_the_bucket_pin_by_hand() {
        // Hand calculation: a weight on the bucket pin H passes through the bucket's
        // pivot, so the link tension and the tilt force do not change, and the boom's
        // moments about O give Delta f_lift cross(B - O, u_AB) = m g (H_x - O_x)
        // (level ground). weigh() must return that mass and dx = H_x - P_x.
        let m = Machine::reference();
        let mass = 2000.0;
        for kind in KINDS {
            let p = pose(&m, kind, 0.4, 0.3).unwrap();
            let dx = p.h.x - p.p.x;
            let empty = forces_with_point_load(&m, kind, &p, 0.0, 0.0, MINOR).unwrap();
            let f = forces_with_point_load(&m, kind, &p, mass, dx, MINOR).unwrap();
            let u = (p.b - p.a).normalize();
            let by_hand = mass * m.gravity * (p.h.x - p.o.x) / cross(p.b - p.o, u);
            assert_relative_eq!(f.tilt, empty.tilt, epsilon = 1e-7);
            assert_relative_eq!(
                f.lift_total - empty.lift_total,
                by_hand,
                max_relative = 1e-12
            );
            // The pin H carries the load: the boom pushes the bucket up by m g more.
            assert_relative_eq!(
                f.reactions.h.y - empty.reactions.h.y,
                mass * m.gravity,
                max_relative = 1e-10
            );
            let w = weigh(&m, kind, &p, f.lift_total, f.tilt, MINOR).unwrap();
            assert_relative_eq!(w.mass, mass, max_relative = 1e-11);
            assert_relative_eq!(w.dx, dx, epsilon = 1e-11);
        }
    }

    #[test]
    fn a_load_at_p_weighs_as_the_estimate_at_p() {
        // docs/model.md §17's check: a load at Q = P gives the same m as docs/model.md §7 with
        // Fx = 0, and dx = 0.
        let m = Machine::reference();
        for kind in KINDS {
            let p = pose(&m, kind, 0.25, 0.45).unwrap();
            let f = forces_with_point_load(&m, kind, &p, 3100.0, 0.0, MINOR).unwrap();
            let w = weigh(&m, kind, &p, f.lift_total, f.tilt, MINOR).unwrap();
            let e = estimate(&m, kind, MINOR, &p, f.lift_total, f.tilt).unwrap();
            assert_relative_eq!(e.force.x, 0.0, epsilon = 1e-6);
            assert_relative_eq!(w.mass, e.payload_kg(&m), max_relative = 1e-11);
            assert_relative_eq!(w.dx, 0.0, epsilon = 1e-11);
        }
    }

    #[test]
    fn the_two_models_agree_on_the_sensitivity() {
        // Independent derivations (statics superposition vs the constraint Jacobian)
        // of the same derivatives: equal to round-off, and det in the 12-19 rad/m band
        // docs/model.md §17 states for the reference workspace.
        let m = Machine::reference();
        let p = kinematics::forward(&m, 0.3, 0.35).unwrap();
        let a = weigh(&m, ModelKind::Analytical, &p, 9e4, 2e4, MINOR).unwrap();
        let n = weigh(&m, ModelKind::Numerical, &p, 9e4, 2e4, MINOR).unwrap();
        assert!(
            (a.sens - n.sens).amax() < 1e-8 * a.sens.amax(),
            "{a:?} {n:?}"
        );
        assert_relative_eq!(a.det_kin, n.det_kin, max_relative = 1e-9);
        assert!((12.0..=19.0).contains(&a.det_kin), "{}", a.det_kin);
        assert_relative_eq!(a.mass, n.mass, max_relative = 1e-9);
    }

    #[test]
    fn a_pitched_chassis_weighs_along_gravity() {
        // With pitch the load is along the pitched gravity and dx along the pitched
        // horizontal: the round trip still closes, both models.
        let mut m = Machine::reference();
        m.pitch = 0.08;
        for kind in KINDS {
            let p = pose(&m, kind, 0.5, 0.2).unwrap();
            let f = forces_with_point_load(&m, kind, &p, 1500.0, -0.12, MINOR).unwrap();
            let w = weigh(&m, kind, &p, f.lift_total, f.tilt, MINOR).unwrap();
            assert_relative_eq!(w.mass, 1500.0, max_relative = 1e-10);
            assert_relative_eq!(w.dx, -0.12, epsilon = 1e-10);
        }
    }
}
