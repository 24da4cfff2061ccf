//! Rigid-body dynamics of the implement (docs/model.md §18): the
//! cylinder forces that move it, by d'Alembert over every body,
//!   f_i = sum_b [ m_b (a_b - g) . dr_b/dL_i + I_b phi_b'' dphi_b/dL_i ],
//! written linear in what calibration lifts identify (each body's moment of inertia
//! about its CoG, the payload's mass, first moment and inertia about H), plus the
//! actuator friction of docs/model.md §18.
//!
//! Generalised coordinates q = (L1ex, L2ex) (m), so f_1 is the total lift force (all
//! lift cylinders) and f_2 the tilt force, both hydraulic (between case and rod),
//! positive = pushing. Bodies: boom, bellcrank, bucket, link, and each cylinder's case
//! (on its base pin) and rod (on its rod-end pin), masses and CoGs from the machine
//! file (per-cylinder masses times `count`). The payload is a body fixed in the
//! bucket: mass m at Q = H + R(theta_bkt) q_b, q_b in the bucket frame from H.
//!
//! Jacobians dr/dL_i and the velocity-product terms (d/dt J) q' are central finite
//! differences of the position functions of either model with a step of
//! [`STEP_M`]; the tests show them within 1e-7 of the closed form (far below the
//! 0.5 bar ~ 1 kN noise of a measured force). Frames: chassis, x forward, z up;
//! angles counter-clockwise; SI units.

use crate::machine::{Cylinder, Machine};
use crate::math::{Real, Vec2, angle_of, rotate, v2, wrap};
use crate::model::numerical::{self, positions};
use crate::model::{ModelError, ModelKind, Pose, kinematics};

/// The finite-difference step of the Jacobians (m of cylinder extension). The
/// truncation error is ~h^2/6 of the third derivative (~1e-9 relative), the
/// round-off of the second differences ~1e-15 m / h^2 (~1e-7 of a velocity-product
/// term that is itself a few % of g).
pub const STEP_M: Real = 1e-4;

/// The bodies of the dynamic model, in regressor order.
pub const BODY_NAMES: [&str; 8] = [
    "boom",
    "bellcrank",
    "bucket",
    "link",
    "lift case",
    "lift rod",
    "tilt case",
    "tilt rod",
];
/// Index of the bucket in [`BODY_NAMES`].
pub const BUCKET: usize = 2;
/// Number of bodies.
pub const NB: usize = 8;

/// The motion of the two generalised coordinates at one instant: extensions (m),
/// rates (m/s) and accelerations (m/s^2), [lift, tilt].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Motion {
    pub q: [Real; 2],
    pub qd: [Real; 2],
    pub qdd: [Real; 2],
}

/// Position (CoG, m) and angle (rad) of every body, and the bucket pin H.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Place {
    r: [Vec2; NB],
    phi: [Real; NB],
    h: Vec2,
}

/// Kinematics of one point/body: value, Jacobian columns d/dL_i, velocity and
/// acceleration.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PointKin {
    pub r: Vec2,
    pub j: [Vec2; 2],
    pub v: Vec2,
    pub a: Vec2,
}

/// Kinematics of one body's angle.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AngleKin {
    pub phi: Real,
    pub j: [Real; 2],
    pub omega: Real,
    pub alpha: Real,
}

/// Every body's CoG and angle kinematics at one instant, the bucket pin H, and the pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State {
    pub pose: Pose,
    pub cog: [PointKin; NB],
    pub angle: [AngleKin; NB],
    pub h: PointKin,
}

/// The masses (kg) of the bodies in [`BODY_NAMES`] order, from the machine file.
pub fn masses(m: &Machine) -> [Real; NB] {
    let (nl, nt) = (m.lift.count as Real, m.tilt.count as Real);
    [
        m.boom.mass,
        m.bellcrank.mass,
        m.bucket.mass,
        m.link_mass,
        m.lift.case_mass * nl,
        m.lift.rod_mass * nl,
        m.tilt.case_mass * nt,
        m.tilt.rod_mass * nt,
    ]
}

/// A nominal moment of inertia (kg m^2) about each body's CoG, for bodies the lifts
/// cannot identify: the link as a slender bar (m L^2 / 12), a cylinder case or rod as
/// a slender bar twice its CoG distance long (m d^2 / 3); 0 for the three main bodies.
pub fn slender_inertia(m: &Machine) -> [Real; NB] {
    let ms = masses(m);
    [
        0.0,
        0.0,
        0.0,
        ms[3] * m.link_length.powi(2) / 12.0,
        ms[4] * m.lift.case_cog.powi(2) / 3.0,
        ms[5] * m.lift.rod_cog.powi(2) / 3.0,
        ms[6] * m.tilt.case_cog.powi(2) / 3.0,
        ms[7] * m.tilt.rod_cog.powi(2) / 3.0,
    ]
}

/// A pose without reachability checks (finite differences step past the strokes).
fn raw_pose(m: &Machine, kind: ModelKind, l1ex: Real, l2ex: Real) -> Result<Pose, ModelError> {
    let fail = || ModelError::Solver(format!("at L1ex {l1ex:.4} m, L2ex {l2ex:.4} m: open loop"));
    match kind {
        ModelKind::Analytical => {
            let boom = kinematics::solve_boom(m, l1ex).ok_or_else(fail)?;
            kinematics::solve_linkage(m, &boom, l2ex).map_err(|_| fail())
        }
        ModelKind::Numerical => {
            let s = positions::solve(
                m,
                m.lift.length(l1ex),
                m.tilt.length(l2ex),
                positions::Start::Nominal,
            )
            .map_err(|e| ModelError::Solver(e.to_string()))?;
            Ok(numerical::pose_of(m, &s.angles, l1ex, l2ex))
        }
    }
}

/// CoG of a cylinder's case and rod and the axis angle.
fn cylinder_parts(c: &Cylinder, base: Vec2, end: Vec2) -> (Vec2, Vec2, Real) {
    let axis = end - base;
    let u = axis / axis.norm();
    (base + u * c.case_cog, end - u * c.rod_cog, angle_of(axis))
}

fn place(m: &Machine, p: &Pose) -> Place {
    let link_cog = p.f + (p.g - p.f) * m.link_cog_fraction;
    let (lc, lr, la) = cylinder_parts(&m.lift, p.a, p.b);
    let (tc, tr, ta) = cylinder_parts(&m.tilt, p.c, p.d);
    Place {
        r: [p.t, p.k, p.p, link_cog, lc, lr, tc, tr],
        phi: [
            p.theta_boom,
            p.phi,
            p.theta_bkt,
            angle_of(p.g - p.f),
            la,
            la,
            ta,
            ta,
        ],
        h: p.h,
    }
}

/// Every body's kinematics for a motion, by central differences of the positions.
pub fn state(m: &Machine, kind: ModelKind, mo: &Motion) -> Result<State, ModelError> {
    let [l1, l2] = mo.q;
    let h = STEP_M;
    let at = |d1: Real, d2: Real| -> Result<Place, ModelError> {
        Ok(place(m, &raw_pose(m, kind, l1 + d1, l2 + d2)?))
    };
    let pose = raw_pose(m, kind, l1, l2)?;
    let c = place(m, &pose);
    let (p1, m1, p2, m2) = (at(h, 0.0)?, at(-h, 0.0)?, at(0.0, h)?, at(0.0, -h)?);
    let (pp, pm, mp, mm) = (at(h, h)?, at(h, -h)?, at(-h, h)?, at(-h, -h)?);
    let [v1, v2] = mo.qd;
    let [a1, a2] = mo.qdd;
    // Value, Jacobian and acceleration of a scalar or vector coordinate from its nine
    // samples: a = J qdd + qd^T Hess qd.
    let point = |f: &dyn Fn(&Place) -> Vec2| -> PointKin {
        let (fc, f1p, f1m, f2p, f2m) = (f(&c), f(&p1), f(&m1), f(&p2), f(&m2));
        let j = [(f1p - f1m) / (2.0 * h), (f2p - f2m) / (2.0 * h)];
        let h11 = (f1p - fc * 2.0 + f1m) / (h * h);
        let h22 = (f2p - fc * 2.0 + f2m) / (h * h);
        let h12 = (f(&pp) - f(&pm) - f(&mp) + f(&mm)) / (4.0 * h * h);
        PointKin {
            r: fc,
            j,
            v: j[0] * v1 + j[1] * v2,
            a: j[0] * a1 + j[1] * a2 + h11 * (v1 * v1) + h22 * (v2 * v2) + h12 * (2.0 * v1 * v2),
        }
    };
    let angle = |f: &dyn Fn(&Place) -> Real| -> AngleKin {
        let fc = f(&c);
        let d = |p: &Place| wrap(f(p) - fc);
        let (d1p, d1m, d2p, d2m) = (d(&p1), d(&m1), d(&p2), d(&m2));
        let j = [(d1p - d1m) / (2.0 * h), (d2p - d2m) / (2.0 * h)];
        let h11 = (d1p + d1m) / (h * h);
        let h22 = (d2p + d2m) / (h * h);
        let h12 = (d(&pp) - d(&pm) - d(&mp) + d(&mm)) / (4.0 * h * h);
        AngleKin {
            phi: fc,
            j,
            omega: j[0] * v1 + j[1] * v2,
            alpha: j[0] * a1 + j[1] * a2 + h11 * v1 * v1 + h22 * v2 * v2 + 2.0 * h12 * v1 * v2,
        }
    };
    let mut cog = [PointKin::default(); NB];
    let mut ang = [AngleKin::default(); NB];
    for b in 0..NB {
        cog[b] = point(&|p: &Place| p.r[b]);
        ang[b] = angle(&|p: &Place| p.phi[b]);
    }
    Ok(State {
        pose,
        cog,
        angle: ang,
        h: point(&|p: &Place| p.h),
    })
}

/// The generalised forces of a motion, linear in the inertia and payload parameters:
/// f = known + sum_b inertia\[b\] I_b + payload . (m, m q_x, m q_z, J_H) (N).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Regressor {
    /// From the machine file's masses: sum_b m_b (a_b - g) . dr_b/dL_i (total lift, tilt).
    pub known: [Real; 2],
    /// Per body: phi_b'' dphi_b/dL_i, the coefficient of its inertia I_b (kg m^2).
    pub inertia: [[Real; NB]; 2],
    /// The payload's coefficients of (m kg, m q_x kg m, m q_z kg m, J_H kg m^2), q in
    /// the bucket frame from H, J_H its moment of inertia about H.
    pub payload: [[Real; 4]; 2],
}

impl Regressor {
    /// The forces (N) [total lift, tilt] for body inertias `inertia` (kg m^2) and a
    /// payload `payload` = (m, m q_x, m q_z, J_H).
    pub fn forces(&self, inertia: &[Real; NB], payload: &[Real; 4]) -> [Real; 2] {
        let mut f = self.known;
        for (i, fi) in f.iter_mut().enumerate() {
            *fi += (0..NB)
                .map(|b| self.inertia[i][b] * inertia[b])
                .sum::<Real>();
            *fi += (0..4)
                .map(|k| self.payload[i][k] * payload[k])
                .sum::<Real>();
        }
        f
    }
}

/// The payload parameters of a point mass `mass` (kg) at `q_b` (bucket frame from H,
/// m) with its own moment of inertia `inertia` (kg m^2) about its CoG.
pub fn payload_params(mass: Real, q_b: Vec2, inertia: Real) -> [Real; 4] {
    [
        mass,
        mass * q_b.x,
        mass * q_b.y,
        inertia + mass * q_b.norm_squared(),
    ]
}

/// The regressor of a kinematic state (docs/model.md §18).
pub fn regressor(m: &Machine, s: &State) -> Regressor {
    let g = m.gravity_vector();
    let ms = masses(m);
    let mut known = [0.0; 2];
    let mut inertia = [[0.0; NB]; 2];
    let mut payload = [[0.0; 4]; 2];
    let th = &s.angle[BUCKET];
    let rot = |v: Vec2| rotate(v, th.phi);
    let perp = |v: Vec2| v2(-v.y, v.x);
    for i in 0..2 {
        for b in 0..NB {
            known[i] += ms[b] * (s.cog[b].a - g).dot(&s.cog[b].j[i]);
            inertia[i][b] = s.angle[b].alpha * s.angle[b].j[i];
        }
        // Q = H + R q: a_Q = a_H + R (alpha S - omega^2) q, dQ/dL = dH/dL + R S q dth/dL;
        // m (a_Q - g).dQ/dL = m (a_H - g).J_H + (m q) . c + m |q|^2 alpha dth/dL.
        let ah = s.h.a - g;
        let jh = s.h.j[i];
        // (a_H - g) . R S q jth  +  R (alpha S - omega^2) q . J_H, as a linear form in q:
        // the coefficient vector of q_x is the image of e_x, of q_z that of e_z.
        let lin = |e: Vec2| {
            ah.dot(&perp(rot(e))) * th.j[i]
                + (perp(rot(e)) * th.alpha - rot(e) * th.omega.powi(2)).dot(&jh)
        };
        payload[i] = [
            ah.dot(&jh),
            lin(v2(1.0, 0.0)),
            lin(v2(0.0, 1.0)),
            th.alpha * th.j[i],
        ];
    }
    Regressor {
        known,
        inertia,
        payload,
    }
}

/// The change of the regressor per unit acceleration (m/s^2) of coordinate `j`:
/// the regressor is affine in the accelerations (a_b = J_b qdd + velocity terms,
/// alpha_b likewise), so this is exact. The fit needs it to undo the bias that noise
/// on differentiated accelerations gives when it enters both the known forces and the
/// inertia columns (docs/model.md §18).
pub fn regressor_accel_slope(m: &Machine, s: &State, j: usize) -> Regressor {
    let mut s1 = *s;
    for b in 0..NB {
        s1.cog[b].a += s.cog[b].j[j];
        s1.angle[b].alpha += s.angle[b].j[j];
    }
    s1.h.a += s.h.j[j];
    let (r0, r1) = (regressor(m, s), regressor(m, &s1));
    let mut d = r1;
    for i in 0..2 {
        d.known[i] -= r0.known[i];
        for b in 0..NB {
            d.inertia[i][b] -= r0.inertia[i][b];
        }
        for k in 0..4 {
            d.payload[i][k] -= r0.payload[i][k];
        }
    }
    d
}

/// Friction of one actuator (docs/model.md §18), per cylinder (N): Coulomb by direction,
/// a part proportional to the cylinder's |hydraulic force|, viscous.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Friction {
    /// Coulomb force while extending (N, >= 0 opposes the motion).
    pub coulomb_extend_n: Real,
    /// Coulomb force while retracting (N).
    pub coulomb_retract_n: Real,
    /// Share of the cylinder's |hydraulic force| (1).
    pub load_share: Real,
    /// Viscous coefficient (N s/m).
    pub viscous_n_s_per_m: Real,
}

impl Friction {
    /// The regressor of one sample, per cylinder: the coefficients of
    /// (coulomb_extend, coulomb_retract, load_share, viscous) at extension rate `v`
    /// (m/s) and per-cylinder hydraulic force `f_hyd` (N). Zero at rest.
    pub fn columns(v: Real, f_hyd: Real) -> [Real; 4] {
        let s = if v > 0.0 {
            1.0
        } else if v < 0.0 {
            -1.0
        } else {
            0.0
        };
        [
            if v > 0.0 { 1.0 } else { 0.0 },
            if v < 0.0 { -1.0 } else { 0.0 },
            f_hyd.abs() * s,
            v,
        ]
    }
    /// The force (N) the hydraulic force of one cylinder carries on top of the
    /// dynamic force at rate `v` (m/s), with hydraulic force `f_hyd` (N).
    pub fn force(&self, v: Real, f_hyd: Real) -> Real {
        let c = Friction::columns(v, f_hyd);
        c[0] * self.coulomb_extend_n
            + c[1] * self.coulomb_retract_n
            + c[2] * self.load_share
            + c[3] * self.viscous_n_s_per_m
    }
}

#[cfg(test)]
mod tests;
