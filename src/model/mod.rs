//! The implement models. They know nothing of files or the command line.
//!
//! - [`kinematics`]: analytical forward and inverse kinematics (docs/model.md §4, §5)
//! - [`statics`]: analytical static forces, hinge reactions, the external-force
//!   estimate, optionally with the link and cylinder masses in closed form (docs/model.md §6, §7, §9)
//! - [`numerical`]: the independent numerical cross-check (constraint solver + virtual work, docs/model.md §8)
//! - [`summary`]: a pose, its forces and an estimate as `pose`, `forces` and
//!   `estimate` print them (JSON structs, text tables)
//! - [`weigh()`]: the payload mass and its horizontal offset from the two cylinder
//!   forces, without the load-at-P assumption (docs/model.md §17), both models

pub mod dynamics;
pub mod kinematics;
pub mod linkage_row;
pub mod numerical;
pub mod pins;
pub mod statics;
pub mod summary;
pub mod weigh;

use crate::machine::Machine;
use crate::math::{Real, Vec2};

pub use kinematics::{Pose, Unreachable};
pub use pins::{PIN_NAMES, Pins};
pub use weigh::{Weighing, forces_with_point_load, weigh};

/// Which model answers a question.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ModelKind {
    /// Closed-form triangles and body-by-body statics (docs/model.md §4-7).
    #[default]
    Analytical,
    /// Newton constraint solver and virtual work (docs/model.md §8).
    Numerical,
}

impl ModelKind {
    /// The name on the command line and in outputs.
    pub fn name(self) -> &'static str {
        match self {
            ModelKind::Analytical => "analytical",
            ModelKind::Numerical => "numerical",
        }
    }
}

/// What a static analysis carries besides the three main bodies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Options {
    /// Include the link mass and the cylinders' case and rod masses.
    pub minor_masses: bool,
}

/// The reaction at every hinge (N, chassis frame): the force that the body on the
/// chassis side of the pin applies to the body on the bucket side (docs/model.md §6);
/// at A and B the sum over all lift cylinders.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Reactions(pub Pins);

impl std::ops::Deref for Reactions {
    type Target = Pins;
    fn deref(&self) -> &Pins {
        &self.0
    }
}

impl Reactions {
    /// What the implement puts on the chassis: -(O + A + C).
    pub fn on_chassis(&self) -> Vec2 {
        -(self.o + self.a + self.c)
    }
}

/// Static cylinder forces at a pose (N). Cylinder forces are hydraulic (axial, between
/// case and rod), positive = pushing; the link force is positive in tension.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Forces {
    /// Sum over all lift cylinders.
    pub lift_total: Real,
    pub tilt: Real,
    pub link_tension: Real,
    pub reactions: Reactions,
}

impl Forces {
    /// The force of one lift cylinder (N).
    pub fn lift_per_cylinder(&self, m: &Machine) -> Real {
        self.lift_total / m.lift.count as Real
    }
    /// Piston-side pressure (Pa) per lift cylinder that holds the force with the rod side at zero.
    pub fn lift_holding_pressure(&self, m: &Machine) -> Real {
        self.lift_per_cylinder(m) / m.lift.piston_area()
    }
    /// Piston-side pressure (Pa) per tilt cylinder that holds the force with the rod side at zero.
    pub fn tilt_holding_pressure(&self, m: &Machine) -> Real {
        self.tilt / m.tilt.count as Real / m.tilt.piston_area()
    }
}

/// The external force at P found from the cylinder forces (docs/model.md §7).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// External force (Fx, Fz) at P (N), in addition to the bucket's weight.
    pub force: Vec2,
    /// sin of the angle between O->H and H->P; the estimate is singular at 0.
    pub obs: Real,
    pub link_tension: Real,
    pub reactions: Reactions,
}

impl Estimate {
    /// Payload (kg) the external force stands for: its component along gravity / g
    /// (= -Fz / g on level ground; positive for a load in the bucket).
    pub fn payload_kg(&self, m: &Machine) -> Real {
        let g = m.gravity_vector();
        self.force.dot(&g) / g.norm_squared()
    }
}

/// An error from a model: an unreachable pose or a solver that failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    #[error(transparent)]
    Unreachable(#[from] Unreachable),
    #[error("numerical model: {0}")]
    Solver(String),
}

/// The pose by the chosen model (with the analytical model's reachability checks).
pub fn pose(m: &Machine, kind: ModelKind, l1ex: Real, l2ex: Real) -> Result<Pose, ModelError> {
    match kind {
        ModelKind::Analytical => Ok(kinematics::forward(m, l1ex, l2ex)?),
        ModelKind::Numerical => numerical::pose(m, l1ex, l2ex),
    }
}

/// Static forces at a pose by the chosen model, with external force `ext` (N) at P.
pub fn forces(
    m: &Machine,
    kind: ModelKind,
    opts: Options,
    pose: &Pose,
    ext: Vec2,
) -> Result<Forces, ModelError> {
    match kind {
        ModelKind::Analytical => Ok(statics::forces(m, pose, ext, opts)),
        ModelKind::Numerical => numerical::forces(m, pose, ext, opts),
    }
}

/// External-force estimate at a pose from the total lift force and the tilt force (N).
pub fn estimate(
    m: &Machine,
    kind: ModelKind,
    opts: Options,
    pose: &Pose,
    lift_total: Real,
    tilt: Real,
) -> Result<Estimate, ModelError> {
    match kind {
        ModelKind::Analytical => Ok(statics::estimate(m, pose, lift_total, tilt, opts)),
        ModelKind::Numerical => numerical::estimate(m, pose, lift_total, tilt, opts),
    }
}
