//! The truth's inverse dynamics for SYNTHETIC dynamic campaigns: cylinder forces by
//! Lagrange's equations, f_i = d/dt dT/dq'_i - dT/dq_i + dV/dq_i - F_ext . dX/dq_i,
//! with q = (L1ex, L2ex) and every position from the numerical model's Newton solver.
//! T and V are summed over every body (masses from the machine, I = m k^2 from the
//! truth's radii of gyration) and the payload (a body with its own inertia fixed in
//! the bucket). Independent of `model::dynamics` (d'Alembert with the analytical
//! kinematics): it shares only the machine and the numerical positions.
//! Time derivatives are central differences along the path (dt = 1e-3 s), the
//! Jacobians central differences in q (1e-5 m); both errors are below 0.01 N.

use crate::machine::Machine;
use crate::math::{Real, Vec2, angle_of, rotate, wrap};
use crate::model::numerical::{self, positions};

/// Number of bodies with the payload.
const N: usize = 9;

/// The payload: mass (kg), CoG in the bucket frame from H (m), moment of inertia about
/// its CoG (kg m^2).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Payload {
    pub mass: Real,
    pub cog: Vec2,
    pub inertia: Real,
}

/// The dynamic truth of a machine: masses and inertias of the eight bodies.
pub struct Bodies<'a> {
    pub m: &'a Machine,
    pub mass: [Real; 8],
    pub inertia: [Real; 8],
}

/// Positions (CoG) and angles of every body and the payload, and the cutting edge.
struct Coords {
    r: [Vec2; N],
    phi: [Real; N],
    edge: Vec2,
    angles: positions::Angles,
}

fn coords(
    m: &Machine,
    q: [Real; 2],
    load: &Payload,
    start: positions::Start,
) -> anyhow::Result<Coords> {
    let s = positions::solve(m, m.lift.length(q[0]), m.tilt.length(q[1]), start).map_err(|e| {
        anyhow::anyhow!(
            "truth positions at L1ex {:.4}, L2ex {:.4} m: {e}",
            q[0],
            q[1]
        )
    })?;
    let p = numerical::pose_of(m, &s.angles, q[0], q[1]);
    let cyl = |c: &crate::machine::Cylinder, base: Vec2, end: Vec2| {
        let u = (end - base).normalize();
        (base + u * c.case_cog, end - u * c.rod_cog)
    };
    let (lc, lr) = cyl(&m.lift, p.a, p.b);
    let (tc, tr) = cyl(&m.tilt, p.c, p.d);
    let a = &s.angles;
    Ok(Coords {
        r: [
            p.t,
            p.k,
            p.p,
            p.f + (p.g - p.f) * m.link_cog_fraction,
            lc,
            lr,
            tc,
            tr,
            p.h + rotate(load.cog, a.bucket),
        ],
        phi: [
            a.boom,
            a.bellcrank,
            a.bucket,
            angle_of(p.g - p.f),
            a.lift_axis,
            a.lift_axis,
            a.tilt_axis,
            a.tilt_axis,
            a.bucket,
        ],
        edge: p.edge,
        angles: s.angles,
    })
}

/// Jacobians of every CoG and angle, and of the edge, at q.
struct Jac {
    r: [[Vec2; 2]; N],
    phi: [[Real; 2]; N],
    edge: [Vec2; 2],
    at: Coords,
}

fn jac(m: &Machine, q: [Real; 2], load: &Payload) -> anyhow::Result<Jac> {
    let h = 1e-5;
    let at = coords(m, q, load, positions::Start::Nominal)?;
    let near = positions::Start::From(at.angles);
    let mut r = [[Vec2::zeros(); 2]; N];
    let mut phi = [[0.0; 2]; N];
    let mut edge = [Vec2::zeros(); 2];
    for i in 0..2 {
        let (mut qp, mut qm) = (q, q);
        qp[i] += h;
        qm[i] -= h;
        let (p, n) = (coords(m, qp, load, near)?, coords(m, qm, load, near)?);
        for b in 0..N {
            r[b][i] = (p.r[b] - n.r[b]) / (2.0 * h);
            phi[b][i] = wrap(p.phi[b] - n.phi[b]) / (2.0 * h);
        }
        edge[i] = (p.edge - n.edge) / (2.0 * h);
    }
    Ok(Jac { r, phi, edge, at })
}

impl Bodies<'_> {
    fn mass_inertia(&self, load: &Payload) -> ([Real; N], [Real; N]) {
        let mut ms = [0.0; N];
        let mut is = [0.0; N];
        ms[..8].copy_from_slice(&self.mass);
        is[..8].copy_from_slice(&self.inertia);
        ms[8] = load.mass;
        is[8] = load.inertia;
        (ms, is)
    }

    /// Kinetic energy and the generalised momenta dT/dq' at (q, q').
    fn kinetic(&self, j: &Jac, qd: [Real; 2], load: &Payload) -> (Real, [Real; 2]) {
        let (ms, is) = self.mass_inertia(load);
        let mut t = 0.0;
        let mut p = [0.0; 2];
        for b in 0..N {
            let v = j.r[b][0] * qd[0] + j.r[b][1] * qd[1];
            let w = j.phi[b][0] * qd[0] + j.phi[b][1] * qd[1];
            t += 0.5 * ms[b] * v.norm_squared() + 0.5 * is[b] * w * w;
            for (i, pi) in p.iter_mut().enumerate() {
                *pi += ms[b] * v.dot(&j.r[b][i]) + is[b] * w * j.phi[b][i];
            }
        }
        (t, p)
    }

    /// The generalised (total hydraulic) forces [lift, tilt] (N) at time t of a motion
    /// `path(t) -> (q, q')`, with the payload and an external force `ext` (N) at the
    /// cutting edge.
    pub fn forces(
        &self,
        path: &dyn Fn(Real) -> ([Real; 2], [Real; 2]),
        t: Real,
        load: &Payload,
        ext: Vec2,
    ) -> anyhow::Result<[Real; 2]> {
        let dt = 1e-3;
        let (q, qd) = path(t);
        let j = jac(self.m, q, load)?;
        let (qa, qda) = path(t + dt);
        let (qb, qdb) = path(t - dt);
        let (_, pa) = self.kinetic(&jac(self.m, qa, load)?, qda, load);
        let (_, pb) = self.kinetic(&jac(self.m, qb, load)?, qdb, load);
        let g = self.m.gravity_vector();
        let (ms, _) = self.mass_inertia(load);
        let h = 1e-4;
        let mut f = [0.0; 2];
        for (i, fi) in f.iter_mut().enumerate() {
            let (mut qp, mut qm) = (q, q);
            qp[i] += h;
            qm[i] -= h;
            let (tp, _) = self.kinetic(&jac(self.m, qp, load)?, qd, load);
            let (tm, _) = self.kinetic(&jac(self.m, qm, load)?, qd, load);
            let dv: Real = (0..N).map(|b| -ms[b] * g.dot(&j.r[b][i])).sum();
            *fi = (pa[i] - pb[i]) / (2.0 * dt) - (tp - tm) / (2.0 * h) + dv - ext.dot(&j.edge[i]);
        }
        let _ = &j.at;
        Ok(f)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::ModelKind;
    use crate::model::dynamics::{self as dy, Motion};
    use approx::assert_relative_eq;

    #[test]
    fn lagrange_truth_agrees_with_the_dalembert_model() {
        // Two independent formulations (Lagrange with numerical positions here,
        // d'Alembert with analytical Jacobians in the model) of the same bodies and an
        // offset payload with its own inertia: the same forces to ~1e-6.
        let m = Machine::reference();
        let mass = dy::masses(&m);
        let mut inertia = [0.0; 8];
        for b in 0..8 {
            inertia[b] = mass[b] * (0.3 + 0.05 * b as Real).powi(2);
        }
        let bodies = Bodies {
            m: &m,
            mass,
            inertia,
        };
        let load = Payload {
            mass: 2600.0,
            cog: crate::math::v2(0.7, 0.3),
            inertia: 500.0,
        };
        let path = |t: Real| {
            let q = [0.4 + 0.2 * (1.7 * t).sin(), 0.3 + 0.1 * (2.3 * t).sin()];
            let qd = [0.34 * (1.7 * t).cos(), 0.23 * (2.3 * t).cos()];
            (q, qd)
        };
        let t = 0.9;
        let f = bodies.forces(&path, t, &load, Vec2::zeros()).unwrap();
        let (q, qd) = path(t);
        let qdd = [
            -0.2 * 1.7 * 1.7 * (1.7 * t).sin(),
            -0.1 * 2.3 * 2.3 * (2.3 * t).sin(),
        ];
        let s = dy::state(&m, ModelKind::Analytical, &Motion { q, qd, qdd }).unwrap();
        let model = dy::regressor(&m, &s).forces(
            &inertia,
            &dy::payload_params(load.mass, load.cog, load.inertia),
        );
        assert_relative_eq!(f[0], model[0], epsilon = 1e-6 * model[0].abs());
        assert_relative_eq!(f[1], model[1], epsilon = 1e-6 * model[0].abs());
    }
}
