//! The numerical model (docs/model.md §8): an independent cross-check of the analytical
//! model that also carries the link and the cylinders' masses.
//!
//! Positions: Newton iteration on the loop-closure equations from a good start
//! ([`positions`]), the assembly branch checked after convergence, reachability
//! (strokes, loops that cannot close, dump/rollback stops) checked here.
//! Statics: all eight bodies' equilibrium together, `Phi_q^T lambda = -Q`, with the
//! 24 x 24 constraint Jacobian of the Cartesian model ([`system`]); the Lagrange
//! multipliers are the hinge reactions (docs/model.md §6 convention) and the hydraulic
//! cylinder forces. The inverse problem (external force at P from the cylinder
//! forces) solves the same equations with the cylinder forces known and (Fx, Fz) unknown.
//!
//! Shares only the machine description, the maths helpers and the output types with
//! the analytical model. SI units: m, rad, N.

pub mod positions;
pub mod system;

use crate::machine::Machine;
use crate::math::{Real, Vec2, cross, rotate, v2, wrap};
use crate::model::kinematics::{self, Condition, Unreachable};
use crate::model::{Estimate, Forces, ModelError, Options, Pins, Pose, Reactions};

pub use positions::{Angles, Start};

/// A solved pose with the joint coordinates it came from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Solution {
    pub pose: Pose,
    pub angles: Angles,
    /// Newton iterations over the three loops.
    pub iterations: usize,
}

fn solver_error(l1ex: Real, l2ex: Real, why: impl std::fmt::Display) -> ModelError {
    ModelError::Solver(format!("at L1ex {l1ex:.4} m, L2ex {l2ex:.4} m: {why}"))
}

fn stroke_conditions(m: &Machine, l1ex: Real, l2ex: Real) -> Vec<Condition> {
    let mut c = Vec::new();
    for (cylinder, value, stroke) in [("lift", l1ex, m.lift.stroke), ("tilt", l2ex, m.tilt.stroke)]
    {
        if !(value.is_finite() && (0.0..=stroke).contains(&value)) {
            c.push(Condition::Stroke {
                cylinder,
                value,
                stroke,
            });
        }
    }
    c
}

/// The pose of the solved joint coordinates.
pub fn pose_of(m: &Machine, q: &Angles, l1ex: Real, l2ex: Real) -> Pose {
    let b = m.o + rotate(m.boom_b, q.boom);
    let e = m.o + rotate(m.boom_e, q.boom);
    let h = m.o + rotate(m.boom_h, q.boom);
    Pose {
        l1ex,
        l2ex,
        pins: Pins {
            o: m.o,
            a: m.a,
            b,
            c: m.c,
            d: e + rotate(m.bc_d, q.bellcrank),
            e,
            f: e + rotate(m.bc_f, q.bellcrank),
            g: h + rotate(m.bkt_g, q.bucket),
            h,
        },
        t: m.o + rotate(m.boom.cog, q.boom),
        p: h + rotate(m.bucket.cog, q.bucket),
        edge: h + rotate(m.bkt_edge, q.bucket),
        k: e + rotate(m.bellcrank.cog, q.bellcrank),
        theta_boom: wrap(q.boom),
        phi: wrap(q.bellcrank),
        theta_bkt: wrap(q.bucket),
    }
}

/// Positions for the extensions (m) from `start`, with every reachability check:
/// `Unreachable` lists the failed conditions in the order stroke, triangle, stop.
pub fn solve(m: &Machine, l1ex: Real, l2ex: Real, start: Start) -> Result<Solution, ModelError> {
    let mut conditions = stroke_conditions(m, l1ex, l2ex);
    let solved = if l1ex.is_finite() && l2ex.is_finite() {
        positions::solve(m, m.lift.length(l1ex), m.tilt.length(l2ex), start)
    } else {
        Err(positions::Failure::Open(positions::Loop::Lift))
    };
    let solved = match solved {
        Ok(s) => s,
        Err(positions::Failure::Open(lp)) => {
            if l1ex.is_finite() && l2ex.is_finite() {
                conditions.push(Condition::Triangle {
                    name: lp.triangle(),
                });
            }
            return Err(Unreachable {
                conditions,
                bucket_rel: None,
            }
            .into());
        }
        Err(other) => return Err(solver_error(l1ex, l2ex, other)),
    };
    let pose = pose_of(m, &solved.angles, l1ex, l2ex);
    let rel = wrap(solved.angles.bucket - solved.angles.boom);
    conditions.extend(kinematics::stop_condition(m, rel));
    if !conditions.is_empty() {
        return Err(Unreachable {
            conditions,
            bucket_rel: Some(rel),
        }
        .into());
    }
    Ok(Solution {
        pose,
        angles: solved.angles,
        iterations: solved.iterations,
    })
}

/// The joint coordinates a pose implies (a Newton start next to it).
pub fn angles_of(pose: &Pose) -> Angles {
    let dir = |v: Vec2| v.y.atan2(v.x);
    Angles {
        boom: pose.theta_boom,
        bellcrank: pose.phi,
        bucket: pose.theta_bkt,
        link: dir(pose.g - pose.f),
        lift_axis: dir(pose.b - pose.a),
        tilt_axis: dir(pose.d - pose.c),
    }
}

/// The pose by Newton iteration from the nominal start ([`Start::Nominal`]).
pub fn pose(m: &Machine, l1ex: Real, l2ex: Real) -> Result<Pose, ModelError> {
    Ok(solve(m, l1ex, l2ex, Start::Nominal)?.pose)
}

fn reactions(l: &system::Vector) -> Reactions {
    let at = |r: usize| v2(l[r], l[r + 1]);
    use system::row;
    Reactions(Pins {
        o: at(row::O),
        a: at(row::A),
        b: at(row::B),
        c: at(row::C),
        d: at(row::D),
        e: at(row::E),
        f: at(row::F),
        g: at(row::G),
        h: at(row::H),
    })
}

/// Link tension (N, positive = tension): the G reaction's component along G -> F.
fn link_tension(pose: &Pose, r: &Reactions) -> Real {
    let u = (pose.f - pose.g).normalize();
    r.g.dot(&u)
}

fn singular(sol: &Solution, what: &str) -> ModelError {
    solver_error(
        sol.pose.l1ex,
        sol.pose.l2ex,
        format!("the {what} equations are singular at this pose"),
    )
}

/// Static forces from already solved positions (external force `ext` (N) at P).
pub fn forces_at(
    m: &Machine,
    sol: &Solution,
    ext: Vec2,
    opts: Options,
) -> Result<Forces, ModelError> {
    forces_with_load_at(m, sol, ext, sol.pose.p - sol.pose.h, opts)
}

/// The positions solved again at the extensions of `pose` (from the analytical
/// model, say), with its angles as the Newton start (docs/model.md §8).
pub fn solve_near(m: &Machine, pose: &Pose) -> Result<Solution, ModelError> {
    solve(m, pose.l1ex, pose.l2ex, Start::From(angles_of(pose)))
}

/// The Cartesian system of the bodies at solved positions (docs/model.md §8), the
/// link and cylinder masses included when `minor_masses`.
pub fn system_at(m: &Machine, sol: &Solution, minor_masses: bool) -> system::System {
    system::build(
        m,
        &sol.angles,
        m.lift.length(sol.pose.l1ex),
        m.tilt.length(sol.pose.l2ex),
        minor_masses,
    )
}

/// Static forces from already solved positions with an external force `ext` (N)
/// on the bucket at `arm` (m, chassis-frame axes) from the bucket pin H.
pub fn forces_with_load_at(
    m: &Machine,
    sol: &Solution,
    ext: Vec2,
    arm: Vec2,
    opts: Options,
) -> Result<Forces, ModelError> {
    let s = system_at(m, sol, opts.minor_masses);
    let (fx, fz) = system::load_columns_at(arm);
    let q = system::weights(&s) + fx * ext.x + fz * ext.y;
    hold(m, sol, &s, q, "equilibrium")
}

/// The cylinder forces and hinge reactions (the multipliers of J^T lambda = -q)
/// that hold the generalised loads `q` on the system `s` built at `sol`.
fn hold(
    m: &Machine,
    sol: &Solution,
    s: &system::System,
    q: system::Vector,
    what: &str,
) -> Result<Forces, ModelError> {
    let lambda = system::jacobian_t(m, s)
        .lu()
        .solve(&(-q))
        .ok_or_else(|| singular(sol, what))?;
    let r = reactions(&lambda);
    Ok(Forces {
        lift_total: lambda[system::row::LIFT],
        tilt: lambda[system::row::TILT],
        link_tension: link_tension(&sol.pose, &r),
        reactions: r,
    })
}

/// Cylinder forces and hinge reactions that hold per-body loads alone (no weights):
/// body i in [`system`] order (boom, bellcrank, link, bucket, lift case, lift rod,
/// tilt case, tilt rod) carries `loads[i].0` (N) at its CoG and the couple
/// `loads[i].1` (N m, counter-clockwise). Used for d'Alembert's inertial loads
/// (docs/model.md §18, §19).
pub fn forces_from_body_loads(
    m: &Machine,
    sol: &Solution,
    loads: &[(Vec2, Real); 8],
) -> Result<Forces, ModelError> {
    let s = system_at(m, sol, true);
    let mut q = system::Vector::zeros();
    for (i, b) in s.bodies.iter().enumerate() {
        let (f, t) = loads[i];
        let arm = crate::math::rotate(b.cog, b.theta);
        q[3 * i] = f.x;
        q[3 * i + 1] = f.y;
        q[3 * i + 2] = cross(arm, f) + t;
    }
    hold(m, sol, &s, q, "body loads")
}

/// Static forces at the extensions of `pose`: the positions are solved again here,
/// from `pose` as the Newton start; `ext` (N) acts at P in addition to the bucket's weight.
pub fn forces(m: &Machine, pose: &Pose, ext: Vec2, opts: Options) -> Result<Forces, ModelError> {
    let sol = solve_near(m, pose)?;
    forces_at(m, &sol, ext, opts)
}

/// The external-force estimate from already solved positions.
pub fn estimate_at(
    m: &Machine,
    sol: &Solution,
    lift_total: Real,
    tilt: Real,
    opts: Options,
) -> Result<Estimate, ModelError> {
    use system::row;
    let s = system_at(m, sol, opts.minor_masses);
    let mut a = system::jacobian_t(m, &s);
    let known = a.column(row::LIFT) * lift_total + a.column(row::TILT) * tilt;
    let rhs = -(system::weights(&s) + known);
    // The driver columns become the unknown external force's columns.
    let (fx, fz) = system::load_columns(&s);
    a.set_column(row::LIFT, &fx);
    a.set_column(row::TILT, &fz);
    let x = a
        .lu()
        .solve(&rhs)
        .ok_or_else(|| singular(sol, "estimate"))?;
    let force = v2(x[row::LIFT], x[row::TILT]);
    let mut lambda = x;
    lambda[row::LIFT] = lift_total;
    lambda[row::TILT] = tilt;
    let r = reactions(&lambda);
    let p = &sol.pose;
    let (oh, hp) = (p.h - p.o, p.p - p.h);
    Ok(Estimate {
        force,
        obs: cross(oh / oh.norm(), hp / hp.norm()),
        link_tension: link_tension(p, &r),
        reactions: r,
    })
}

/// External force (Fx, Fz) at P from the total lift force and the tilt force (N),
/// positions solved again from `pose` as the start.
pub fn estimate(
    m: &Machine,
    pose: &Pose,
    lift_total: Real,
    tilt: Real,
    opts: Options,
) -> Result<Estimate, ModelError> {
    let sol = solve_near(m, pose)?;
    estimate_at(m, &sol, lift_total, tilt, opts)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::kinematics;

    #[test]
    fn cartesian_constraints_hold_at_the_solved_positions() {
        // The Cartesian model is built from the loop-closure solution: its 24
        // constraints must vanish there to round-off (independent formulations agree).
        let m = Machine::reference();
        let sol = solve(&m, 0.31, 0.22, Start::Nominal).unwrap();
        let s = system::build(
            &m,
            &sol.angles,
            m.lift.length(0.31),
            m.tilt.length(0.22),
            true,
        );
        let phi = system::residual(&m, &s);
        assert!(phi.amax() < 1e-12, "{phi}");
    }

    #[test]
    fn positions_match_the_triangle_solution() {
        let m = Machine::reference();
        let a = kinematics::forward(&m, 0.6, 0.4).unwrap();
        let n = pose(&m, 0.6, 0.4).unwrap();
        for ((name, p), (_, q)) in a.points().iter().zip(n.points().iter()) {
            assert!((p - q).norm() < 1e-10, "{name}: {p} vs {q}");
        }
    }

    #[test]
    fn weightless_cylinders_carry_only_axial_force() {
        // Without minor masses each cylinder is a two-force member: A = B, C = D, F = G.
        let m = Machine::reference();
        let sol = solve(&m, 0.2, 0.5, Start::Nominal).unwrap();
        let f = forces_at(&m, &sol, Vec2::zeros(), Options::default()).unwrap();
        let r = f.reactions;
        assert!(
            (r.a - r.b).norm() < 1e-6 && (r.c - r.d).norm() < 1e-6 && (r.f - r.g).norm() < 1e-6
        );
        let u = (sol.pose.b - sol.pose.a).normalize();
        assert!((r.b - u * f.lift_total).norm() < 1e-6);
    }
}
