//! The analytical linkage of docs/model.md §4 (steps 2 and 3) for one boom pose and many
//! tilt extensions, without trigonometry: each triangle is the algebraic
//! circle-circle intersection (same cosine-law condition, same branches as
//! [`kinematics::solve_linkage`](crate::model::kinematics::solve_linkage)) and each body rotation is the unit complex
//! number that maps its body-frame pin onto the solved pin. One `atan2` per pose
//! gives theta_bkt. The result is the same [`Pose`] to round-off (a unit test
//! checks it), at a fraction of the cost; the sweep runs it 2.56 M times.

use crate::machine::Machine;
use crate::math::{Real, Vec2, v2};
use crate::model::kinematics::BoomPose;
use crate::model::{Pins, Pose};

/// A rotation as (cos, sin).
#[derive(Debug, Clone, Copy)]
struct Rot(Real, Real);

impl Rot {
    /// The rotation that turns `from` onto `to` (|from| = |to|).
    #[inline]
    fn between(from: Vec2, to: Vec2) -> Rot {
        let k = 1.0 / from.norm_squared();
        Rot(
            (from.x * to.x + from.y * to.y) * k,
            (from.x * to.y - from.y * to.x) * k,
        )
    }
    #[inline]
    fn apply(self, v: Vec2) -> Vec2 {
        v2(self.0 * v.x - self.1 * v.y, self.1 * v.x + self.0 * v.y)
    }
}

/// The boom-pose constants of one sweep row.
pub struct Row<'a> {
    m: &'a Machine,
    boom: BoomPose,
    /// Unit vector E -> C, its normal, |CE|, and |ED|^2 + |CE|^2.
    ec_u: Vec2,
    ec_n: Vec2,
    ec_d: Real,
    ed2: Real,
    hg2: Real,
    link2: Real,
}

impl<'a> Row<'a> {
    pub fn new(m: &'a Machine, boom: BoomPose) -> Row<'a> {
        let ec = m.c - boom.e;
        let ec_d = ec.norm();
        let ec_u = ec / ec_d;
        Row {
            m,
            boom,
            ec_u,
            ec_n: v2(-ec_u.y, ec_u.x),
            ec_d,
            ed2: m.bc_d.norm_squared(),
            hg2: m.bkt_g.norm_squared(),
            link2: m.link_length * m.link_length,
        }
    }

    /// The pose at tilt extension `l2ex`; `None` when a triangle cannot close.
    #[inline]
    pub fn pose(&self, l2ex: Real) -> Option<Pose> {
        let (m, b) = (self.m, &self.boom);
        // C-E-D: D at distance |ED| from E and L2 from C, clockwise of E->C.
        let l2 = m.tilt.length(l2ex);
        let a = (self.ed2 - l2 * l2 + self.ec_d * self.ec_d) / (2.0 * self.ec_d);
        let h2 = self.ed2 - a * a;
        if h2.is_nan() || h2 < 0.0 {
            return None;
        }
        let d = b.e + self.ec_u * a - self.ec_n * h2.sqrt();
        let rb = Rot::between(m.bc_d, d - b.e);
        let f = b.e + rb.apply(m.bc_f);
        // H-F-G: G at |HG| from H and the link length from F, clockwise of H->F.
        let hf = f - b.h;
        let hf_d2 = hf.norm_squared();
        let hf_d = hf_d2.sqrt();
        let a = (self.hg2 - self.link2 + hf_d2) / (2.0 * hf_d);
        let h2 = self.hg2 - a * a;
        if h2.is_nan() || h2 < 0.0 {
            return None;
        }
        let u = hf / hf_d;
        let g = b.h + u * a - v2(-u.y, u.x) * h2.sqrt();
        let rk = Rot::between(m.bkt_g, g - b.h);
        Some(Pose {
            l1ex: b.l1ex,
            l2ex,
            pins: Pins {
                o: m.o,
                a: m.a,
                b: b.b,
                c: m.c,
                d,
                e: b.e,
                f,
                g,
                h: b.h,
            },
            t: b.t,
            p: b.h + rk.apply(m.bucket.cog),
            edge: b.h + rk.apply(m.bkt_edge),
            k: b.e + rb.apply(m.bellcrank.cog),
            theta_boom: b.theta_boom,
            phi: rb.1.atan2(rb.0),
            theta_bkt: rk.1.atan2(rk.0),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::kinematics;

    #[test]
    fn same_pose_as_the_triangle_solution_over_a_grid() {
        // The algebraic intersection and kinematics::solve_linkage are the same
        // triangles on the same branches: every point agrees to round-off, and both
        // refuse the same extensions.
        let m = Machine::reference();
        for i in 0..=20 {
            let boom = kinematics::solve_boom(&m, m.lift.stroke * i as Real / 20.0).unwrap();
            let row = Row::new(&m, boom);
            for j in -2..=22 {
                let l2 = m.tilt.stroke * j as Real / 20.0 * 1.5;
                let fast = row.pose(l2);
                let slow = kinematics::solve_linkage(&m, &boom, l2).ok();
                assert_eq!(fast.is_some(), slow.is_some(), "i={i} l2={l2}");
                let (Some(p), Some(q)) = (fast, slow) else {
                    continue;
                };
                for ((n, x), (_, y)) in p.points().iter().zip(q.points().iter()) {
                    assert!((x - y).norm() < 1e-12, "{n}: {x} vs {y}");
                }
                assert!((p.theta_bkt - q.theta_bkt).abs() < 1e-12);
                assert!((p.phi - q.phi).abs() < 1e-12);
                assert!((p.k - q.k).norm() < 1e-12);
            }
        }
    }
}
