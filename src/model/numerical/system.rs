//! Statics of the numerical model: the whole mechanism as eight planar rigid bodies
//! in Cartesian coordinates (x, z, rotation) with 24 constraint equations, and the
//! equilibrium of all of them together by virtual work with the constraint
//! Jacobian: `Phi_q^T lambda = -Q`.
//!
//! Bodies: boom (origin O), bellcrank (origin E), link (origin F, x along F -> G),
//! bucket (origin H), lift case (origin A) and rod (origin B), tilt case (origin C)
//! and rod (origin D); cylinder frames have x along base -> rod end. The lift bodies
//! carry all `count` cylinders. Joints: revolute pins written as
//! `Phi = r_X(bucket-side body) - r_X(chassis-side body)`, so each multiplier pair is
//! the force the chassis-side body applies to the bucket-side one (docs/model.md §6);
//! each cylinder is a translational joint (same rotation, no offset across the axis)
//! plus a driving constraint `u . (r_rod - r_case) = L`, whose multiplier is the
//! hydraulic force between case and rod (N, positive = push).

use nalgebra::{SMatrix, SVector};

use crate::machine::Machine;
use crate::math::{Real, Vec2, rotate, v2};

use super::positions::Angles;

/// Coordinates: 8 bodies x (x, z, rotation).
pub const N: usize = 24;
pub type Mat = SMatrix<Real, N, N>;
pub type Vector = SVector<Real, N>;

pub const BOOM: usize = 0;
pub const BELLCRANK: usize = 1;
pub const LINK: usize = 2;
pub const BUCKET: usize = 3;
pub const LIFT_CASE: usize = 4;
pub const LIFT_ROD: usize = 5;
pub const TILT_CASE: usize = 6;
pub const TILT_ROD: usize = 7;

/// Constraint rows whose multipliers are the reactions (x, z) and the cylinder forces.
pub mod row {
    pub const O: usize = 0;
    pub const A: usize = 2;
    pub const B: usize = 4;
    pub const LIFT_ANGLE: usize = 6;
    pub const LIFT_PERP: usize = 7;
    pub const LIFT: usize = 8;
    pub const C: usize = 9;
    pub const D: usize = 11;
    pub const TILT_ANGLE: usize = 13;
    pub const TILT_PERP: usize = 14;
    pub const TILT: usize = 15;
    pub const E: usize = 16;
    pub const F: usize = 18;
    pub const G: usize = 20;
    pub const H: usize = 22;
}

/// A rigid body: origin (chassis frame), rotation, weight (N) and CoG (body frame).
#[derive(Debug, Clone, Copy)]
pub struct Body {
    pub r: Vec2,
    pub theta: Real,
    pub weight: Vec2,
    pub cog: Vec2,
}

impl Body {
    /// A body-frame point in the chassis frame.
    #[inline]
    pub fn at(&self, s: Vec2) -> Vec2 {
        self.r + rotate(s, self.theta)
    }
}

/// The eight bodies at a solved configuration.
#[derive(Debug, Clone, Copy)]
pub struct System {
    pub bodies: [Body; 8],
    /// Driven lengths (m) of the lift and tilt cylinders.
    pub l1: Real,
    pub l2: Real,
}

/// Builds the bodies from the joint coordinates; `minor` gives the link and the
/// cylinders their weights (else they are weightless).
pub fn build(m: &Machine, q: &Angles, l1: Real, l2: Real, minor: bool) -> System {
    let g = m.gravity_vector();
    let minor_w = |mass: Real| if minor { g * mass } else { Vec2::zeros() };
    let boom = Body {
        r: m.o,
        theta: q.boom,
        weight: g * m.boom.mass,
        cog: m.boom.cog,
    };
    let e = boom.at(m.boom_e);
    let h = boom.at(m.boom_h);
    let bellcrank = Body {
        r: e,
        theta: q.bellcrank,
        weight: g * m.bellcrank.mass,
        cog: m.bellcrank.cog,
    };
    let link = Body {
        r: bellcrank.at(m.bc_f),
        theta: q.link,
        weight: minor_w(m.link_mass),
        cog: v2(m.link_cog_fraction * m.link_length, 0.0),
    };
    let bucket = Body {
        r: h,
        theta: q.bucket,
        weight: g * m.bucket.mass,
        cog: m.bucket.cog,
    };
    let cyl = |base: Vec2, axis: Real, len: Real, c: &crate::machine::Cylinder| {
        let n = c.count as Real;
        let case = Body {
            r: base,
            theta: axis,
            weight: minor_w(c.case_mass * n),
            cog: v2(c.case_cog, 0.0),
        };
        let rod = Body {
            r: case.at(v2(len, 0.0)),
            theta: axis,
            weight: minor_w(c.rod_mass * n),
            cog: v2(-c.rod_cog, 0.0),
        };
        (case, rod)
    };
    let (lift_case, lift_rod) = cyl(m.a, q.lift_axis, l1, &m.lift);
    let (tilt_case, tilt_rod) = cyl(m.c, q.tilt_axis, l2, &m.tilt);
    System {
        bodies: [
            boom, bellcrank, link, bucket, lift_case, lift_rod, tilt_case, tilt_rod,
        ],
        l1,
        l2,
    }
}

/// A revolute pin: body-frame point `si` of body `i` (bucket side) on point `sj` of
/// body `j` (chassis side; `None` = the chassis, with `sj` in the chassis frame).
struct Pin {
    row: usize,
    i: usize,
    si: Vec2,
    j: Option<usize>,
    sj: Vec2,
}

fn pins(m: &Machine) -> [Pin; 9] {
    let z = Vec2::zeros();
    let pin = |row, i, si, j, sj| Pin { row, i, si, j, sj };
    [
        pin(row::O, BOOM, z, None, m.o),
        pin(row::A, LIFT_CASE, z, None, m.a),
        pin(row::B, BOOM, m.boom_b, Some(LIFT_ROD), z),
        pin(row::C, TILT_CASE, z, None, m.c),
        pin(row::D, BELLCRANK, m.bc_d, Some(TILT_ROD), z),
        pin(row::E, BELLCRANK, z, Some(BOOM), m.boom_e),
        pin(row::F, LINK, z, Some(BELLCRANK), m.bc_f),
        pin(row::G, BUCKET, m.bkt_g, Some(LINK), v2(m.link_length, 0.0)),
        pin(row::H, BUCKET, z, Some(BOOM), m.boom_h),
    ]
}

/// Cylinders: (first of its three rows, case body, rod body, driven length).
fn cylinders(s: &System) -> [(usize, usize, usize, Real); 2] {
    [
        (row::LIFT_ANGLE, LIFT_CASE, LIFT_ROD, s.l1),
        (row::TILT_ANGLE, TILT_CASE, TILT_ROD, s.l2),
    ]
}

#[inline]
fn perp(v: Vec2) -> Vec2 {
    v2(-v.y, v.x)
}

/// The constraint residual Phi(q) (m and rad): zero where the bodies assemble.
pub fn residual(m: &Machine, s: &System) -> Vector {
    let mut phi = Vector::zeros();
    for p in pins(m) {
        let ri = s.bodies[p.i].at(p.si);
        let rj = match p.j {
            Some(j) => s.bodies[j].at(p.sj),
            None => p.sj,
        };
        let d = ri - rj;
        phi[p.row] = d.x;
        phi[p.row + 1] = d.y;
    }
    for (r, c, rod, len) in cylinders(s) {
        let (bc, br) = (&s.bodies[c], &s.bodies[rod]);
        let u = rotate(v2(1.0, 0.0), bc.theta);
        let d = br.r - bc.r;
        phi[r] = br.theta - bc.theta;
        phi[r + 1] = perp(u).dot(&d);
        phi[r + 2] = u.dot(&d) - len;
    }
    phi
}

/// The transposed constraint Jacobian Phi_q^T (coordinates x constraints).
pub fn jacobian_t(m: &Machine, s: &System) -> Mat {
    let mut jt = Mat::zeros();
    for p in pins(m) {
        let mut put = |body: usize, local: Vec2, sign: Real| {
            let w = perp(rotate(local, s.bodies[body].theta)) * sign;
            let c = 3 * body;
            jt[(c, p.row)] += sign;
            jt[(c + 1, p.row + 1)] += sign;
            jt[(c + 2, p.row)] += w.x;
            jt[(c + 2, p.row + 1)] += w.y;
        };
        put(p.i, p.si, 1.0);
        if let Some(j) = p.j {
            put(j, p.sj, -1.0);
        }
    }
    for (r, c, rod, _) in cylinders(s) {
        let (bc, br) = (&s.bodies[c], &s.bodies[rod]);
        let u = rotate(v2(1.0, 0.0), bc.theta);
        let n = perp(u);
        let d = br.r - bc.r;
        let (cc, cr) = (3 * c, 3 * rod);
        // angle: theta_rod - theta_case
        jt[(cr + 2, r)] = 1.0;
        jt[(cc + 2, r)] = -1.0;
        // across the axis: n . d
        jt[(cr, r + 1)] = n.x;
        jt[(cr + 1, r + 1)] = n.y;
        jt[(cc, r + 1)] = -n.x;
        jt[(cc + 1, r + 1)] = -n.y;
        jt[(cc + 2, r + 1)] = -u.dot(&d);
        // driver: u . d - L
        jt[(cr, r + 2)] = u.x;
        jt[(cr + 1, r + 2)] = u.y;
        jt[(cc, r + 2)] = -u.x;
        jt[(cc + 1, r + 2)] = -u.y;
        jt[(cc + 2, r + 2)] = n.dot(&d);
    }
    jt
}

/// Generalised applied forces of the weights (N, N m about each body's origin).
pub fn weights(s: &System) -> Vector {
    let mut q = Vector::zeros();
    for (i, b) in s.bodies.iter().enumerate() {
        let arm = rotate(b.cog, b.theta);
        q[3 * i] = b.weight.x;
        q[3 * i + 1] = b.weight.y;
        q[3 * i + 2] = arm.x * b.weight.y - arm.y * b.weight.x;
    }
    q
}

/// The generalised-force columns of an external force (Fx, Fz) at the bucket CoG P.
pub fn load_columns(s: &System) -> (Vector, Vector) {
    load_columns_at(rotate(s.bodies[BUCKET].cog, s.bodies[BUCKET].theta))
}

/// The generalised-force columns of an external force (Fx, Fz) on the bucket at
/// `arm` (m, chassis-frame axes) from the bucket's origin H.
pub fn load_columns_at(arm: Vec2) -> (Vector, Vector) {
    let c = 3 * BUCKET;
    let mut fx = Vector::zeros();
    let mut fz = Vector::zeros();
    fx[c] = 1.0;
    fx[c + 2] = -arm.y;
    fz[c + 1] = 1.0;
    fz[c + 2] = arm.x;
    (fx, fz)
}
