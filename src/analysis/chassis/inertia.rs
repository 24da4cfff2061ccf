//! The bodies' inertial loads in the chassis loads (`chassis --dynamics FILE`,
//! docs/model.md §18, §19): by d'Alembert, every body b of the implement carries
//! -m_b a_b at its CoG and the couple -I_b phi_b'' besides its weight; the inertias
//! I_b and the cylinder friction come from a fit-dynamics file, the accelerations
//! from the extensions' Savitzky-Golay derivatives (the file's half window) through
//! the model's kinematics (`model::dynamics::state`).
//!
//! By superposition (the statics are linear in the loads): the reactions are the
//! quasi-static ones of the weights and the external load plus those that hold the
//! inertial loads alone; the external load is estimated from the measured cylinder
//! forces less the friction and less the cylinder forces the inertial loads take.
//! The payload's own inertia is not included (its mass is weighed quasi-statically).
//!
//! Frames and signs: chassis frame, x forward, z up; cylinder forces push positive.
//! SI: m, m/s, m/s^2, kg, kg m^2, N, N m.

use crate::analysis::payload::Samples;
use crate::calibrate::dynamics_file::DynamicsFile;
use crate::calibrate::motion::savitzky_golay;
use crate::machine::Machine;
use crate::math::{Real, Vec2};
use crate::model::dynamics::{self, Friction, Motion, NB};
use crate::model::numerical::{self, Start};
use crate::model::{Forces, ModelError, ModelKind, Options, Reactions};

/// What the inertial loads need from a fit-dynamics file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dynamics {
    /// Moment of inertia about each body's CoG (kg m^2, [`dynamics::BODY_NAMES`] order).
    pub inertia: [Real; NB],
    /// Per-cylinder friction of the lift and tilt actuators.
    pub friction: [Friction; 2],
    /// Savitzky-Golay half window (s) of the rates and accelerations.
    pub half_window_s: Real,
}

impl Dynamics {
    pub fn of_file(d: &DynamicsFile) -> Dynamics {
        Dynamics {
            inertia: d.inertia(),
            friction: [d.lift_friction, d.tilt_friction],
            half_window_s: d.half_window_s,
        }
    }
}

/// The motion of (L1ex, L2ex) at every sample (rates and accelerations from a
/// quartic Savitzky-Golay fit over +-`half_s`).
pub fn motions(s: &Samples, half_s: Real) -> Vec<Motion> {
    let d = [
        savitzky_golay(&s.time, &s.l1ex, half_s),
        savitzky_golay(&s.time, &s.l2ex, half_s),
    ];
    (0..s.time.len())
        .map(|i| Motion {
            q: [s.l1ex[i], s.l2ex[i]],
            qd: [d[0].rate[i], d[1].rate[i]],
            qdd: [d[0].accel[i], d[1].accel[i]],
        })
        .collect()
}

/// The cylinder forces and reactions that hold the bodies' inertial loads alone at
/// motion `mo` (no weights); minor bodies (link, cylinders) only with minor masses.
pub fn inertial_forces(
    m: &Machine,
    kind: ModelKind,
    opts: Options,
    dy: &Dynamics,
    mo: &Motion,
) -> Result<Forces, ModelError> {
    let st = dynamics::state(m, kind, mo)?;
    let mass = dynamics::masses(m);
    // dynamics order (boom, bellcrank, bucket, link, lift case, lift rod, tilt case,
    // tilt rod) -> the numerical system's (boom, bellcrank, link, bucket, ...).
    const TO_SYSTEM: [usize; NB] = [0, 1, 3, 2, 4, 5, 6, 7];
    let mut loads = [(Vec2::zeros(), 0.0); 8];
    for b in 0..NB {
        if b > dynamics::BUCKET && !opts.minor_masses {
            continue;
        }
        loads[TO_SYSTEM[b]] = (-st.cog[b].a * mass[b], -dy.inertia[b] * st.angle[b].alpha);
    }
    let sol = numerical::solve(
        m,
        mo.q[0],
        mo.q[1],
        Start::From(numerical::angles_of(&st.pose)),
    )?;
    numerical::forces_from_body_loads(m, &sol, &loads)
}

/// The cylinder forces (N, total lift and tilt) the bodies' weights and the external
/// load take at a sample: the measured ones less the friction (per cylinder, times
/// the count) and less the inertial part `inertial`.
pub fn static_part(
    m: &Machine,
    dy: &Dynamics,
    mo: &Motion,
    measured: [Real; 2],
    inertial: &Forces,
) -> [Real; 2] {
    let counts = [m.lift.count as Real, m.tilt.count as Real];
    let held = [inertial.lift_total, inertial.tilt];
    [0, 1].map(|k| {
        let per = measured[k] / counts[k];
        measured[k] - dy.friction[k].force(mo.qd[k], per) * counts[k] - held[k]
    })
}

/// a + b, reaction by reaction.
pub fn add(a: &Reactions, b: &Reactions) -> Reactions {
    Reactions(a.zip_with(b, |x, y| x + y))
}
