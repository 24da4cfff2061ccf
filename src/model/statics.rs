//! Analytical quasi-static forces (docs/model.md §6), the external-force estimate
//! (docs/model.md §7), and the link and cylinder masses in closed form (the thesis's
//! future work, docs/model.md §16.2).
//!
//! Body by body, each a 3 x 3 system solved by moments about its pivot: bucket
//! (about H) -> bellcrank (about E) -> boom (about O). Signs: cylinder forces push
//! positive, link force is tension positive; reactions follow [`Reactions`]' rule.
//!
//! With `minor_masses` the link is a body with weight (its reaction at G gains a
//! component across the link), and each cylinder is a case on its base pin plus a
//! rod on its rod-end pin: the hydraulic force `f` acts between them, and the pin
//! reaction at the rod end becomes f u + (W_rod . u) u + t n, with t from the
//! moments of both parts' weights about the base pin.

use crate::machine::{Cylinder, Machine};
use crate::math::{Real, Vec2, cross, v2};
use crate::model::{Estimate, Forces, Options, Pins, Pose, Reactions};

/// Unit normal of `u`, rotated a quarter turn counter-clockwise.
fn normal(u: Vec2) -> Vec2 {
    v2(-u.y, u.x)
}

/// The pin force a cylinder from `base` to `end` puts on the body at `end`, minus the
/// hydraulic part f u: what its own weight adds (zero without minor masses).
/// Returns (u, offset) with u the unit vector base -> end.
fn cylinder_offset(cyl: &Cylinder, base: Vec2, end: Vec2, g: Vec2, minor: bool) -> (Vec2, Vec2) {
    let axis = end - base;
    let len = axis.norm();
    let u = axis / len;
    if !minor {
        return (u, Vec2::zeros());
    }
    let n = cyl.count as Real;
    let w_case = g * (cyl.case_mass * n);
    let w_rod = g * (cyl.rod_mass * n);
    let case_cog = u * cyl.case_cog; // from the base
    let rod_cog = axis - u * cyl.rod_cog; // from the base
    // Whole cylinder, moments about the base: cross(axis, r_end) = cross(case, Wc) + cross(rod, Wr)
    // with r_end the force of the cylinder on the body at the end; its normal part t n:
    let t = (cross(case_cog, w_case) + cross(rod_cog, w_rod)) / len;
    // Axial equilibrium of the rod: r_end . u = f + W_rod . u.
    (u, u * w_rod.dot(&u) + normal(u) * t)
}

/// The link's pull on the bucket at G, minus its axial part: the across-link part
/// its own weight adds. Returns (u from G to F, offset).
fn link_offset(m: &Machine, f: Vec2, g_pin: Vec2, g: Vec2, minor: bool) -> (Vec2, Vec2) {
    let len = (f - g_pin).norm();
    let u = (f - g_pin) / len;
    if !minor {
        return (u, Vec2::zeros());
    }
    let w = g * m.link_mass;
    let cog_from_f = (g_pin - f) * m.link_cog_fraction;
    // Link moments about F: cross(G - F, -r_G) + cross(cog - F, W) = 0, r_G = f u + t n.
    // G - F = -len u, so cross(-len u, t n) = -len t: t = -cross(cog - F, W) / len.
    let t = -cross(cog_from_f, w) / len;
    (u, normal(u) * t)
}

/// The weights (N) of the three main bodies, in the chassis frame.
struct Weights {
    boom: Vec2,
    bellcrank: Vec2,
    bucket: Vec2,
    link: Vec2,
}

/// The weights under gravity `g` (`m.gravity_vector()`, passed in: it is a sine and
/// a cosine of the pitch).
fn weights(m: &Machine, g: Vec2, minor: bool) -> Weights {
    Weights {
        boom: g * m.boom.mass,
        bellcrank: g * m.bellcrank.mass,
        bucket: g * m.bucket.mass,
        link: if minor {
            g * m.link_mass
        } else {
            Vec2::zeros()
        },
    }
}

/// Static cylinder forces and every hinge reaction at `pose`, with an external
/// force `ext` (N) at P in addition to the bucket's weight.
pub fn forces(m: &Machine, pose: &Pose, ext: Vec2, opts: Options) -> Forces {
    forces_load_at(m, pose, ext, pose.p, opts)
}

/// Static cylinder forces and every hinge reaction at `pose`, with an external
/// force `ext` (N) acting on the bucket at the chassis-frame point `at` (m), in
/// addition to the bucket's weight (which stays at P).
pub fn forces_load_at(m: &Machine, pose: &Pose, ext: Vec2, at: Vec2, opts: Options) -> Forces {
    let mem = Members::at(m, pose, opts);
    let s = mem.solve(pose, ext, at);
    let (gv, minor) = (mem.gv, opts.minor_masses);
    let r_o = -(s.r_b - s.r_e - s.r_h + mem.w.boom);
    let (r_a, r_c) = (
        cylinder_base(&m.lift, s.r_b, gv, minor),
        cylinder_base(&m.tilt, s.r_d, gv, minor),
    );
    Forces {
        lift_total: s.lift_total,
        tilt: s.tilt,
        link_tension: s.link_tension,
        reactions: Reactions(Pins {
            o: r_o,
            a: r_a,
            b: s.r_b,
            c: r_c,
            d: s.r_d,
            e: s.r_e,
            f: s.r_f,
            g: s.r_g,
            h: s.r_h,
        }),
    }
}

/// The total lift force and the tilt force (N) at `pose` for each (force, point)
/// load of `loads` (as [`forces_load_at`] gives them, the same numbers), the pose's
/// members taken once for all.
pub fn cylinder_forces_load_at<const N: usize>(
    m: &Machine,
    pose: &Pose,
    loads: [(Vec2, Vec2); N],
    opts: Options,
) -> [(Real, Real); N] {
    let mem = Members::at(m, pose, opts);
    loads.map(|(ext, at)| {
        let s = mem.solve(pose, ext, at);
        (s.lift_total, s.tilt)
    })
}

/// What the statics at a pose need that does not depend on the load: gravity, the
/// weights, and each two-pin member's unit vector with its weight offset.
struct Members {
    gv: Vec2,
    w: Weights,
    /// Link: G -> F.
    u_gf: Vec2,
    off_g: Vec2,
    /// Tilt cylinder: C -> D.
    u_cd: Vec2,
    off_d: Vec2,
    /// Lift cylinders: A -> B.
    u_ab: Vec2,
    off_b: Vec2,
}

/// The member forces and pin reactions of one load (the chassis pins' left out).
struct Solved {
    lift_total: Real,
    tilt: Real,
    link_tension: Real,
    r_b: Vec2,
    r_d: Vec2,
    r_e: Vec2,
    r_f: Vec2,
    r_g: Vec2,
    r_h: Vec2,
}

impl Members {
    fn at(m: &Machine, pose: &Pose, opts: Options) -> Members {
        let minor = opts.minor_masses;
        let gv = m.gravity_vector();
        let (u_gf, off_g) = link_offset(m, pose.f, pose.g, gv, minor);
        let (u_cd, off_d) = cylinder_offset(&m.tilt, pose.c, pose.d, gv, minor);
        let (u_ab, off_b) = cylinder_offset(&m.lift, pose.a, pose.b, gv, minor);
        Members {
            gv,
            w: weights(m, gv, minor),
            u_gf,
            off_g,
            u_cd,
            off_d,
            u_ab,
            off_b,
        }
    }

    /// Body by body with external force `ext` at the point `at` and the bucket's
    /// weight at P.
    #[inline]
    fn solve(&self, pose: &Pose, ext: Vec2, at: Vec2) -> Solved {
        let w = &self.w;
        // Bucket about H: cross(G - H, r_G) + cross(P - H, W + F_ext) = 0, r_G = f u_GF + off.
        let (u_gf, off_g) = (self.u_gf, self.off_g);
        let load = w.bucket + ext;
        let gh = pose.g - pose.h;
        let moment = cross(pose.p - pose.h, w.bucket) + cross(at - pose.h, ext);
        let link_tension = -(cross(gh, off_g) + moment) / cross(gh, u_gf);
        let r_g = u_gf * link_tension + off_g;
        let r_h = -(r_g + load);
        // Link: r_F - r_G + W_link = 0.
        let r_f = r_g - w.link;

        // Bellcrank about E: cross(D - E, r_D) - cross(F - E, r_F) + cross(K - E, W) = 0.
        let (u_cd, off_d) = (self.u_cd, self.off_d);
        let de = pose.d - pose.e;
        let tilt = -(cross(de, off_d) - cross(pose.f - pose.e, r_f)
            + cross(pose.k - pose.e, w.bellcrank))
            / cross(de, u_cd);
        let r_d = u_cd * tilt + off_d;
        let r_e = -(r_d - r_f + w.bellcrank);

        // Boom about O: cross(B, r_B) - cross(E, r_E) - cross(H, r_H) + cross(T, W) = 0.
        let (u_ab, off_b) = (self.u_ab, self.off_b);
        let (bo, eo, ho, to) = (
            pose.b - pose.o,
            pose.e - pose.o,
            pose.h - pose.o,
            pose.t - pose.o,
        );
        let lift_total = -(cross(bo, off_b) - cross(eo, r_e) - cross(ho, r_h) + cross(to, w.boom))
            / cross(bo, u_ab);
        let r_b = u_ab * lift_total + off_b;
        Solved {
            lift_total,
            tilt,
            link_tension,
            r_b,
            r_d,
            r_e,
            r_f,
            r_g,
            r_h,
        }
    }
}

/// The base-pin reaction of a cylinder from its rod-end reaction: r_A = r_B - W_case - W_rod.
fn cylinder_base(cyl: &Cylinder, r_end: Vec2, g: Vec2, minor: bool) -> Vec2 {
    if minor {
        r_end - g * ((cyl.case_mass + cyl.rod_mass) * cyl.count as Real)
    } else {
        r_end
    }
}

/// The conditioning figure of the estimate: sin of the angle between O->H and H->P.
pub fn observability(pose: &Pose) -> Real {
    let oh = pose.h - pose.o;
    let hp = pose.p - pose.h;
    cross(oh / oh.norm(), hp / hp.norm())
}

/// The external force (Fx, Fz) at P from the total lift force and the tilt force (N)
/// (docs/model.md §7): bellcrank first, then boom and bucket together.
pub fn estimate(m: &Machine, pose: &Pose, lift_total: Real, tilt: Real, opts: Options) -> Estimate {
    let minor = opts.minor_masses;
    let mem = Members::at(m, pose, opts);
    let (gv, w) = (mem.gv, &mem.w);

    // Bellcrank about E with f_CD known: unknown link tension f (r_F = f u_GF + off_g - W_link).
    let (u_cd, off_d) = (mem.u_cd, mem.off_d);
    let r_d = u_cd * tilt + off_d;
    let (u_gf, off_g) = (mem.u_gf, mem.off_g);
    let fe = pose.f - pose.e;
    let known = cross(pose.d - pose.e, r_d) - cross(fe, off_g - w.link)
        + cross(pose.k - pose.e, w.bellcrank);
    let link_tension = known / cross(fe, u_gf);
    let r_g = u_gf * link_tension + off_g;
    let r_f = r_g - w.link;
    let r_e = -(r_d - r_f + w.bellcrank);

    // Boom and bucket together: 6 equations in (Fx, Fz, Hx, Hz, Ox, Oz). Eliminating
    // r_H = -(r_G + W_bkt + F) and r_O leaves two moment equations in F:
    //   boom about O:   cross(H, F) = -cross(B, r_B) + cross(E, r_E) - cross(H, r_G + W_bkt) - cross(T, W_boom)
    //   bucket about H: cross(P - H, F) = -cross(G - H, r_G) - cross(P - H, W_bkt)
    let (u_ab, off_b) = (mem.u_ab, mem.off_b);
    let r_b = u_ab * lift_total + off_b;
    let (ho, hp) = (pose.h - pose.o, pose.p - pose.h);
    let alpha = -cross(pose.b - pose.o, r_b) + cross(pose.e - pose.o, r_e)
        - cross(ho, r_g + w.bucket)
        - cross(pose.t - pose.o, w.boom);
    let beta = -cross(pose.g - pose.h, r_g) - cross(hp, w.bucket);
    // [ -H_z  H_x ] [Fx]   [alpha]
    // [ -hp_z hp_x] [Fz] = [beta ]
    let det = -ho.y * hp.x + ho.x * hp.y; // = cross(H - O, P - H)
    let force = v2(
        (alpha * hp.x - ho.x * beta) / det,
        (-ho.y * beta + hp.y * alpha) / det,
    );
    let r_h = -(r_g + w.bucket + force);
    let r_o = -(r_b - r_e - r_h + w.boom);
    Estimate {
        force,
        obs: observability(pose),
        link_tension,
        reactions: Reactions(Pins {
            o: r_o,
            a: cylinder_base(&m.lift, r_b, gv, minor),
            b: r_b,
            c: cylinder_base(&m.tilt, r_d, gv, minor),
            d: r_d,
            e: r_e,
            f: r_f,
            g: r_g,
            h: r_h,
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::kinematics;
    use approx::assert_relative_eq;

    #[test]
    fn estimate_inverts_forces_with_minor_masses() {
        // Round trip: the forces that hold a 10 kN x 20 kN load, fed back, give that load.
        let m = Machine::reference();
        let pose = kinematics::forward(&m, 0.35, 0.3).unwrap();
        let opts = Options { minor_masses: true };
        let ext = v2(10_000.0, -20_000.0);
        let f = forces(&m, &pose, ext, opts);
        let e = estimate(&m, &pose, f.lift_total, f.tilt, opts);
        assert_relative_eq!(e.force.x, ext.x, epsilon = 1e-6);
        assert_relative_eq!(e.force.y, ext.y, epsilon = 1e-6);
        assert_relative_eq!(e.reactions.o.x, f.reactions.o.x, epsilon = 1e-6);
    }

    #[test]
    fn chassis_carries_the_weight_with_minor_masses() {
        // O_z + A_z + C_z = the weight of every body, link and cylinders included.
        let m = Machine::reference();
        let pose = kinematics::forward(&m, 0.5, 0.2).unwrap();
        let f = forces(&m, &pose, Vec2::zeros(), Options { minor_masses: true });
        let r = &f.reactions;
        let total = m.boom.mass
            + m.bellcrank.mass
            + m.bucket.mass
            + m.link_mass
            + m.lift.count as Real * (m.lift.case_mass + m.lift.rod_mass)
            + m.tilt.count as Real * (m.tilt.case_mass + m.tilt.rod_mass);
        assert_relative_eq!(
            r.o.y + r.a.y + r.c.y,
            total * m.gravity,
            max_relative = 1e-12
        );
    }
}
