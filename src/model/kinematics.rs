//! Analytical forward and inverse kinematics (docs/model.md §4 and §5).
//!
//! Forward: every step is a triangle solved as a circle-circle intersection on the
//! branch the mechanism assembles in (B counter-clockwise of O->A, D clockwise of
//! E->C, G clockwise of H->F). Inverse: from the two angle sensors (boom angle and
//! bellcrank angle relative to the boom) to the cylinder extensions.
//!
//! Inputs are extensions in m; angles are radians; points are in the chassis frame.

use std::fmt;

use super::Pins;
use crate::machine::Machine;
use crate::math::{Real, Rot, Vec2, circle_intersection, deg, rotate, wrap};

/// A solved pose of the implement, every point in the chassis frame (m), angles in rad.
/// The pins' positions read as fields of the pose too (`pose.h` is `pose.pins.h`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    pub l1ex: Real,
    pub l2ex: Real,
    /// The nine pins O to H.
    pub pins: Pins,
    /// Boom centre of gravity.
    pub t: Vec2,
    /// Bucket centre of gravity (the external force acts here too).
    pub p: Vec2,
    pub edge: Vec2,
    /// Bellcrank centre of gravity.
    pub k: Vec2,
    /// Boom angle, atan2(H - O).
    pub theta_boom: Real,
    /// Bellcrank frame rotation in the chassis frame.
    pub phi: Real,
    /// Bucket rotation from its flat pose (positive = curl).
    pub theta_bkt: Real,
}

/// The names of the twelve reported points, in report order.
pub const POINT_NAMES: [&str; 12] = [
    "O", "A", "B", "C", "D", "E", "F", "G", "H", "T", "P", "edge",
];

impl std::ops::Deref for Pose {
    type Target = Pins;
    fn deref(&self) -> &Pins {
        &self.pins
    }
}

impl Pose {
    /// Bellcrank angle relative to the boom (rad): 0 = bellcrank frame parallel to the boom frame.
    pub fn bellcrank_rel(&self) -> Real {
        wrap(self.phi - self.theta_boom)
    }
    /// Bucket angle relative to the boom (rad): theta_bkt - theta_boom.
    pub fn bucket_rel(&self) -> Real {
        wrap(self.theta_bkt - self.theta_boom)
    }
    /// The twelve points in [`POINT_NAMES`] order.
    pub fn points(&self) -> [(&'static str, Vec2); 12] {
        let (pins, rest) = (self.pins.values(), [self.t, self.p, self.edge]);
        std::array::from_fn(|k| (POINT_NAMES[k], if k < 9 { pins[k] } else { rest[k - 9] }))
    }
}

/// The boom part of a pose: depends on L1ex only (reused across a sweep's L2ex).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoomPose {
    pub l1ex: Real,
    pub theta_boom: Real,
    pub b: Vec2,
    pub e: Vec2,
    pub h: Vec2,
    pub t: Vec2,
}

/// One condition that makes a pose unreachable, with its numbers.
#[derive(Debug, Clone, PartialEq)]
pub enum Condition {
    /// An extension outside [0, stroke] (m).
    Stroke {
        cylinder: &'static str,
        value: Real,
        stroke: Real,
    },
    /// A triangle that cannot close.
    Triangle { name: &'static str },
    /// The bucket angle relative to the boom beyond a stop (rad).
    Stop {
        value: Real,
        limit: Real,
        dump: bool,
    },
}

impl fmt::Display for Condition {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Condition::Stroke {
                cylinder,
                value,
                stroke,
            } => {
                write!(f, "{cylinder} extension {value:.4} m outside [0, {stroke}]")
            }
            Condition::Triangle { name } => write!(f, "triangle {name} cannot close"),
            Condition::Stop {
                value,
                limit,
                dump: true,
            } => write!(
                f,
                "bucket angle relative to the boom {:.3} deg is below the dump stop {} deg",
                deg(*value),
                round_deg(*limit)
            ),
            Condition::Stop {
                value,
                limit,
                dump: false,
            } => write!(
                f,
                "bucket angle relative to the boom {:.3} deg is above the rollback stop {} deg",
                deg(*value),
                round_deg(*limit)
            ),
        }
    }
}

/// A stop as the machine file wrote it (deg), without the round-off of deg(rad(x)).
fn round_deg(limit: Real) -> Real {
    (deg(limit) * 1e9).round() / 1e9
}

/// Every condition that failed, in the order stroke, triangle, stop.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub struct Unreachable {
    pub conditions: Vec<Condition>,
    /// The bucket angle relative to the boom where the triangles closed (rad).
    pub bucket_rel: Option<Real>,
}

impl fmt::Display for Unreachable {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let parts: Vec<String> = self.conditions.iter().map(|c| c.to_string()).collect();
        write!(f, "pose unreachable: {}", parts.join("; "))
    }
}

/// Solves the boom triangle O-A-B for extension `l1ex` (no stroke check).
pub fn solve_boom(m: &Machine, l1ex: Real) -> Option<BoomPose> {
    let l1 = m.lift.length(l1ex);
    // B counter-clockwise of the ray O->A: cross(A - O, B - O) > 0.
    let b = circle_intersection(m.o, m.boom_b.norm(), m.a, l1, true)?;
    // The boom's rotation: its body-frame B onto the solved B.
    let r = Rot::between(m.boom_b, b - m.o);
    Some(BoomPose {
        l1ex,
        theta_boom: r.angle(),
        b,
        e: m.o + r.apply(m.boom_e),
        h: m.o + r.apply(m.boom_h),
        t: m.o + r.apply(m.boom.cog),
    })
}

/// Completes a pose from a solved boom and the tilt extension (no stroke or stop check).
/// `Err` names the triangle that cannot close. The triangles of
/// [`linkage_row::Row`](super::linkage_row::Row), for one extension.
pub fn solve_linkage(m: &Machine, boom: &BoomPose, l2ex: Real) -> Result<Pose, &'static str> {
    super::linkage_row::Row::new(m, *boom).solve(l2ex)
}

/// Forward kinematics with every reachability check (docs/model.md §4).
///
/// ```
/// use loadercal::{machine::Machine, model::kinematics};
/// let m = Machine::reference();
/// let pose = kinematics::forward(&m, 0.3, 0.32).unwrap();
/// // theta_boom = atan2(H - O): the boom pin H lies on the boom frame's x axis.
/// let h = pose.h - pose.o;
/// approx::assert_relative_eq!(pose.theta_boom, h.y.atan2(h.x), epsilon = 1e-12);
/// ```
pub fn forward(m: &Machine, l1ex: Real, l2ex: Real) -> Result<Pose, Unreachable> {
    let mut conditions = Vec::new();
    if !(0.0..=m.lift.stroke).contains(&l1ex) || !l1ex.is_finite() {
        conditions.push(Condition::Stroke {
            cylinder: "lift",
            value: l1ex,
            stroke: m.lift.stroke,
        });
    }
    if !(0.0..=m.tilt.stroke).contains(&l2ex) || !l2ex.is_finite() {
        conditions.push(Condition::Stroke {
            cylinder: "tilt",
            value: l2ex,
            stroke: m.tilt.stroke,
        });
    }
    let pose = match solve_boom(m, l1ex) {
        None => {
            conditions.push(Condition::Triangle { name: "O-A-B" });
            None
        }
        Some(boom) => match solve_linkage(m, &boom, l2ex) {
            Ok(p) => Some(p),
            Err(name) => {
                conditions.push(Condition::Triangle { name });
                None
            }
        },
    };
    let bucket_rel = pose.map(|p| p.bucket_rel());
    conditions.extend(bucket_rel.and_then(|rel| stop_condition(m, rel)));
    match pose {
        Some(p) if conditions.is_empty() => Ok(p),
        _ => Err(Unreachable {
            conditions,
            bucket_rel,
        }),
    }
}

/// Whether the pose solved from a boom pose passes the stops (used by sweeps).
pub fn within_stops(m: &Machine, pose: &Pose) -> bool {
    let rel = pose.bucket_rel();
    rel >= m.dump_stop && rel <= m.rollback_stop
}

/// Cylinder extensions (m) from the two angle sensors (docs/model.md §5).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Extensions {
    pub l1ex: Real,
    pub l2ex: Real,
}

/// Inverse kinematics: boom angle (chassis-boom, rad) and bellcrank angle relative to
/// the boom (rad) to the cylinder extensions. No reachability check: feed the result
/// to [`forward`] for that.
pub fn inverse(m: &Machine, theta_boom: Real, bellcrank_rel: Real) -> Extensions {
    let b = m.o + rotate(m.boom_b, theta_boom);
    let e = m.o + rotate(m.boom_e, theta_boom);
    let d = e + rotate(m.bc_d, theta_boom + bellcrank_rel);
    Extensions {
        l1ex: (b - m.a).norm() - m.lift.closed_length,
        l2ex: (d - m.c).norm() - m.tilt.closed_length,
    }
}

/// Whether the link can assemble at some pose of a grid over the stroke rectangle
/// (a machine-file validity check; poses where it cannot are merely unreachable).
/// `None` when the linkage assembles somewhere in the stroke range, else the
/// triangle that never closes: `O-A-B` (the boom never reaches B), `C-E-D` (the
/// tilt cylinder never reaches D), `H-F-G` (the link).
pub fn assembly_failure(m: &Machine) -> Option<&'static str> {
    if link_assembles_somewhere(m) {
        return None;
    }
    let n = 32;
    let booms: Vec<BoomPose> = (0..=n)
        .filter_map(|i| solve_boom(m, m.lift.stroke * i as Real / n as Real))
        .collect();
    if booms.is_empty() {
        return Some("O-A-B");
    }
    let tilt_closes = booms.iter().any(|b| {
        (0..=n).any(|j| solve_linkage(m, b, m.tilt.stroke * j as Real / n as Real) != Err("C-E-D"))
    });
    Some(if tilt_closes { "H-F-G" } else { "C-E-D" })
}

/// Whether some pose in the stroke range assembles.
pub fn link_assembles_somewhere(m: &Machine) -> bool {
    let n = 32;
    (0..=n).any(|i| {
        let l1ex = m.lift.stroke * i as Real / n as Real;
        solve_boom(m, l1ex).is_some_and(|boom| {
            (0..=n).any(|j| solve_linkage(m, &boom, m.tilt.stroke * j as Real / n as Real).is_ok())
        })
    })
}

/// The bucket stop that `rel` (the bucket's angle to the boom, rad) passes, if any:
/// below the dump stop or above the rollback stop (docs/model.md §3).
pub(crate) fn stop_condition(m: &Machine, rel: Real) -> Option<Condition> {
    if rel < m.dump_stop {
        Some(Condition::Stop {
            value: rel,
            limit: m.dump_stop,
            dump: true,
        })
    } else if rel > m.rollback_stop {
        Some(Condition::Stop {
            value: rel,
            limit: m.rollback_stop,
            dump: false,
        })
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn inverse_of_forward_is_identity_at_one_pose() {
        let m = Machine::reference();
        let p = forward(&m, 0.41, 0.27).unwrap();
        let ex = inverse(&m, p.theta_boom, p.bellcrank_rel());
        assert_relative_eq!(ex.l1ex, 0.41, epsilon = 1e-12);
        assert_relative_eq!(ex.l2ex, 0.27, epsilon = 1e-12);
    }

    /// The same triangles by angles (the cosine law's acos, atan2 of each side,
    /// the pose assembled from the body angles as the numerical model does): the
    /// formulation the algebraic one replaced.
    fn by_angles(m: &Machine, l1ex: Real, l2ex: Real) -> Option<Pose> {
        use crate::math::{angle_of, v2};
        let meet = |c1: Vec2, r1: Real, c2: Vec2, r2: Real, ccw: bool| {
            let base = c2 - c1;
            let d = base.norm();
            let cos_a = (r1 * r1 + d * d - r2 * r2) / (2.0 * r1 * d);
            if !(-1.0..=1.0).contains(&cos_a) {
                return None;
            }
            let a = cos_a.acos();
            let dir = angle_of(base) + if ccw { a } else { -a };
            Some(c1 + r1 * v2(dir.cos(), dir.sin()))
        };
        let b = meet(m.o, m.boom_b.norm(), m.a, m.lift.length(l1ex), true)?;
        let tb = angle_of(b - m.o) - angle_of(m.boom_b);
        let (e, h) = (m.o + rotate(m.boom_e, tb), m.o + rotate(m.boom_h, tb));
        let d = meet(e, m.bc_d.norm(), m.c, m.tilt.length(l2ex), false)?;
        let phi = angle_of(d - e) - angle_of(m.bc_d);
        let f = e + rotate(m.bc_f, phi);
        let g = meet(h, m.bkt_g.norm(), f, m.link_length, false)?;
        let q = crate::model::numerical::Angles {
            boom: tb,
            bellcrank: phi,
            bucket: angle_of(g - h) - angle_of(m.bkt_g),
            link: angle_of(g - f),
            lift_axis: angle_of(b - m.a),
            tilt_axis: angle_of(d - m.c),
        };
        // The pose of these body angles (the numerical model's assembly).
        Some(crate::model::numerical::pose_of(m, &q, l1ex, l2ex))
    }

    #[test]
    fn the_algebraic_triangles_give_the_poses_of_the_angle_formulation() {
        // Over the stroke rectangle and past it (tilt to 1.5 strokes, where the
        // link stops closing): both formulations close the same triangles on the
        // same branches, every point and angle to round-off.
        let m = Machine::reference();
        let (mut both, mut neither) = (0, 0);
        for i in -2..=22 {
            for j in -2..=22 {
                let l1 = m.lift.stroke * i as Real / 20.0 * 1.2;
                let l2 = m.tilt.stroke * j as Real / 20.0 * 1.5;
                let fast = solve_boom(&m, l1).and_then(|b| solve_linkage(&m, &b, l2).ok());
                let slow = by_angles(&m, l1, l2);
                assert_eq!(fast.is_some(), slow.is_some(), "l1={l1} l2={l2}");
                let (Some(p), Some(q)) = (fast, slow) else {
                    neither += 1;
                    continue;
                };
                both += 1;
                for ((n, x), (_, y)) in p.points().iter().zip(q.points().iter()) {
                    assert!((x - y).norm() < 1e-12, "{n}: {x} vs {y}");
                }
                for (a, b) in [
                    (p.theta_boom, q.theta_boom),
                    (p.phi, q.phi),
                    (p.theta_bkt, q.theta_bkt),
                ] {
                    assert!((a - b).abs() < 1e-12, "l1={l1} l2={l2}: {a} vs {b}");
                }
            }
        }
        assert_eq!(both + neither, 625);
        assert!(
            both > 300 && neither > 50,
            "{both} closed, {neither} did not"
        );
    }

    #[test]
    fn stroke_error_reads_like_the_model_text() {
        let m = Machine::reference();
        let err = forward(&m, 0.9, 0.3).unwrap_err();
        assert_eq!(
            err.to_string(),
            "pose unreachable: lift extension 0.9000 m outside [0, 0.828]"
        );
    }
}
