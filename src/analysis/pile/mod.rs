//! The work-pile digging-force model (docs/model.md §15): the bucket's cutting edge
//! moves through a linear pile along a trajectory (t, x, z, tilt) and five forces
//! act on the bucket: F1 penetration at the tip (Bekker, and the empirical formula
//! with K tuned to Bekker's peak), F2 under the floor (neglected), F3 = M(t) g the
//! payload, F4 friction on the floor while the material slides, and F5 the passive
//! earth pressure ahead of the bucket (standard Coulomb K_p).
//!
//! Frame: side view, x forward into the pile, z up; the pile's toe is the origin,
//! its face rises to the crest (l_p, h_p), its top is level beyond. Angles in rad
//! inside: zeta (the tilt command, bucket floor to the ground), kappa (direction of
//! the edge's motion, atan2(dz, dx)). Forces are magnitudes in N; SI throughout.
//!
//! Parameters come from a TOML file; the defaults are `calibrations/pile-default.toml`
//! (embedded), and a user file overrides any of its keys.
//!
//! Phases (docs/model.md names them; the boundaries are ours): crowding from entering the
//! pile to the sinkage-depth peak (the edge penetrates), filling from that peak until
//! the tilt command stops rising (the bucket tilts while moving through), rollback
//! from there until the edge leaves the pile upwards.
//!
//! Files: `params.rs` (the parameter file -> validated [`Params`], the pile's
//! surface), `soil.rs` (the force equations F1, F4, F5 and Coulomb's K_p),
//! `trajectory.rs` (the edge's path: the default parabola or a CSV),
//! `simulate.rs` (the run along a trajectory, its phases and summary), `outputs.rs`
//! (the summaries and the series CSV `pile` writes).

pub mod outputs;
mod params;
mod simulate;
mod soil;
mod trajectory;

pub use params::Params;
pub use simulate::{Phase, Phases, Run, Span, Summary, outline_area, simulate};
pub use soil::coulomb_passive;
pub use trajectory::Trajectory;

use crate::machine::BadKey;
use crate::math::Real;

/// The bundled default parameters (a copy of `calibrations/pile-default.toml`).
pub const DEFAULT_TOML: &str = include_str!("../../../calibrations/pile-default.toml");
/// The name the bundled parameters are reported under.
pub const DEFAULT_PATH: &str = "calibrations/pile-default.toml (built in)";
/// Depth below the surface within which the edge counts as on the surface (m).
pub const SURFACE_TOL_M: Real = 1e-6;

/// The angles (deg) of a Coulomb passive coefficient that has no passive state, and
/// the radicand of its square root (docs/model.md §15).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PassiveAngles {
    pub radicand: Real,
    pub phi_deg: Real,
    pub delta_deg: Real,
    pub beta_w_deg: Real,
    pub i_deg: Real,
}

/// A bad parameter set or trajectory, named.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PileError {
    #[error("{file}: {message}")]
    Parse { file: String, message: String },
    /// The file could not be read (the message names it).
    #[error("{message}")]
    Io { file: String, message: String },
    #[error("{file}: missing key `{key}`")]
    Missing { file: String, key: String },
    #[error(transparent)]
    Invalid(#[from] BadKey),
    #[error(
        "{file}: Coulomb passive coefficient K_p: negative radicand {radicand:.6} \
         (sin(phi + delta) sin(phi + i) / (sin(beta_w + delta) sin(beta_w + i)) with phi {phi_deg} deg, \
         delta {delta_deg} deg, beta_w {beta_w_deg} deg, i {i_deg} deg); no passive state for these angles",
        radicand = .at.radicand,
        phi_deg = .at.phi_deg,
        delta_deg = .at.delta_deg,
        beta_w_deg = .at.beta_w_deg,
        i_deg = .at.i_deg
    )]
    NegativeRadicand { file: String, at: PassiveAngles },
    #[error(
        "{file}: Coulomb passive coefficient K_p: radicand {radicand:.6} >= 1 (phi {phi_deg} deg, delta {delta_deg} deg, \
         beta_w {beta_w_deg} deg, i {i_deg} deg): the passive wedge has no solution",
        radicand = .at.radicand,
        phi_deg = .at.phi_deg,
        delta_deg = .at.delta_deg,
        beta_w_deg = .at.beta_w_deg,
        i_deg = .at.i_deg
    )]
    NoPassiveState { file: String, at: PassiveAngles },
    #[error(
        "{file}: key `passive.backfill_slope_deg` = {i_deg}: the backfill slope must be smaller than the friction angle \
         phi = {phi_deg} deg (a slope at or above phi has no passive state)"
    )]
    BackfillSlope {
        file: String,
        i_deg: Real,
        phi_deg: Real,
    },
    #[error("{file}: {message}")]
    Trajectory { file: String, message: String },
    #[error(
        "{file}: the trajectory never enters the pile (the edge is never below the pile surface at x >= 0)"
    )]
    NeverEnters { file: String },
    #[error(
        "{file}: the trajectory ends inside the pile: at t = {t_s} s (x = {x_m} m) the edge is {h_m} m below the \
         surface; it must leave the pile above the surface"
    )]
    EndsInside {
        file: String,
        t_s: Real,
        x_m: Real,
        h_m: Real,
    },
    #[error(
        "cannot tune the empirical K: the empirical F1 per unit K never exceeds zero (largest {peak} N)"
    )]
    NoEmpiricalPeak { peak: Real },
}
