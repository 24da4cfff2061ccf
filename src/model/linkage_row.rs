//! The analytical linkage of docs/model.md §4 (steps 2 and 3) for one boom pose and
//! any tilt extension, without trigonometry: each triangle is the algebraic
//! circle-circle intersection (cosine-law condition, the branch the mechanism
//! assembles in) and each body rotation is the unit complex number that maps its
//! body-frame pin onto the solved pin ([`Rot`]). Two `atan2` per pose give phi and
//! theta_bkt. [`kinematics::solve_linkage`](crate::model::kinematics::solve_linkage)
//! is this row for one extension; the sweep keeps a row per boom pose (its
//! constants once) and runs it 2.56 M times. Tested against the angle formulation
//! of the same triangles in `kinematics`' tests.

use crate::machine::Machine;
use crate::math::{Real, Rot, Vec2, v2};
use crate::model::kinematics::BoomPose;
use crate::model::{Pins, Pose};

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
        self.solve(l2ex).ok()
    }

    /// The pose at tilt extension `l2ex`; `Err` names the triangle that cannot
    /// close (`C-E-D`, `H-F-G`).
    #[inline]
    pub fn solve(&self, l2ex: Real) -> Result<Pose, &'static str> {
        let (m, b) = (self.m, &self.boom);
        // C-E-D: D at distance |ED| from E and L2 from C, clockwise of E->C.
        let l2 = m.tilt.length(l2ex);
        let a = (self.ed2 - l2 * l2 + self.ec_d * self.ec_d) / (2.0 * self.ec_d);
        let h2 = self.ed2 - a * a;
        if h2.is_nan() || h2 < 0.0 {
            return Err("C-E-D");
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
            return Err("H-F-G");
        }
        let u = hf / hf_d;
        let g = b.h + u * a - v2(-u.y, u.x) * h2.sqrt();
        let rk = Rot::between(m.bkt_g, g - b.h);
        Ok(Pose {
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
            phi: rb.angle(),
            theta_bkt: rk.angle(),
        })
    }
}
