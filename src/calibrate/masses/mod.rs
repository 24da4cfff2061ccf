//! Mass and centre-of-gravity corrections by (constrained) least squares (docs/model.md §12).
//!
//! With the pose known, the quasi-static cylinder forces are linear in each body's
//! mass m and first moment m*c (CoG times mass, in the body frame): the weight m g
//! acts at pin + R c, so its force is linear in m and its moment linear in m c. The
//! regressor columns come from the model itself by superposition (forces with one
//! unit of one parameter minus forces without it), so any model the facade offers
//! (analytical or numerical, link and cylinder masses included) can serve.
//!
//! Identifiability: a body that turns about a fixed pin (the boom about O) shows
//! only its first moment in the cylinder forces, not m and c apart; the boom is
//! therefore fitted by its first moments with its mass held at nominal. Columns the
//! data cannot tell apart are found by rank (SVD of the column-scaled regressor),
//! held at nominal and named.
//!
//! Units: masses kg, first moments kg m, forces N; parameters are absolute values
//! (nominal + correction).
//!
//! Files: this one (the parameters, samples and bounds), `regression.rs` (the
//! regressor by superposition, the corrected machine), `solve.rs` (SVD and the
//! bounded QP, residual statistics), `windows.rs` (steady windows -> samples),
//! `fit.rs` (the whole fit-masses stage over the windows of several logs), `cog.rs`
//! (each body's CoG in metres with its uncertainty).

mod cog;
mod fit;
pub mod outputs;
mod regression;
mod solve;
mod windows;

pub use cog::CogOut;
pub use fit::{FitOptions, HeldOut, MassFit, ParamOut, Summary, WindowOut, fit};
pub use regression::{Regression, build, build_with, corrected_machine};
pub use solve::{
    BoundedFit, Fit, ResidualStats, residual_after, residual_stats, solve_bounded, solve_unbounded,
};
pub use windows::{WindowRules, WindowSample, log_windows, window_samples, windows_of_logs};

use crate::machine::Machine;
use crate::math::Real;

/// What `fit-masses` appends to the name of the machine it corrects (in brackets),
/// so any result on a machine says which state it was in ([`machine_state`]).
pub const CORRECTED_MARK: &str = "mass-corrected by loadercal fit-masses";

/// `"corrected"` for a machine file written by `fit-masses` (its name carries
/// [`CORRECTED_MARK`]), else `"nominal"`: the state figure titles and file names show.
pub fn machine_state(machine_name: &str) -> &'static str {
    if machine_name.contains(CORRECTED_MARK) {
        "corrected"
    } else {
        "nominal"
    }
}

/// One fitted parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Param {
    /// Boom first moment about O, x component in the boom frame (kg m).
    BoomMx,
    /// Boom first moment about O, z component in the boom frame (kg m).
    BoomMz,
    BellcrankMass,
    BellcrankMx,
    BellcrankMz,
    BucketMass,
    BucketMx,
    BucketMz,
    /// A scale factor on the link and cylinder masses together (1 = nominal).
    MinorScale,
    /// A constant offset of the measured lift force, total (N).
    LiftOffset,
    /// A constant offset of the measured tilt force (N).
    TiltOffset,
}

/// Which body a parameter belongs to (for `--params`).
pub const BODIES: [&str; 5] = ["boom", "bellcrank", "bucket", "minor", "offsets"];

impl Param {
    pub fn name(self) -> &'static str {
        match self {
            Param::BoomMx => "boom.first_moment_x",
            Param::BoomMz => "boom.first_moment_z",
            Param::BellcrankMass => "bellcrank.mass",
            Param::BellcrankMx => "bellcrank.first_moment_x",
            Param::BellcrankMz => "bellcrank.first_moment_z",
            Param::BucketMass => "bucket.mass",
            Param::BucketMx => "bucket.first_moment_x",
            Param::BucketMz => "bucket.first_moment_z",
            Param::MinorScale => "minor.scale",
            Param::LiftOffset => "offset.lift_total",
            Param::TiltOffset => "offset.tilt",
        }
    }
    pub fn unit(self) -> &'static str {
        match self {
            Param::BellcrankMass | Param::BucketMass => "kg",
            Param::MinorScale => "1",
            Param::LiftOffset | Param::TiltOffset => "N",
            _ => "kg m",
        }
    }
    /// The parameters of a body named in `--params`.
    pub fn of_body(body: &str) -> Option<&'static [Param]> {
        Some(match body {
            "boom" => &[Param::BoomMx, Param::BoomMz],
            "bellcrank" => &[Param::BellcrankMass, Param::BellcrankMx, Param::BellcrankMz],
            "bucket" => &[Param::BucketMass, Param::BucketMx, Param::BucketMz],
            "minor" => &[Param::MinorScale],
            "offsets" => &[Param::LiftOffset, Param::TiltOffset],
            _ => return None,
        })
    }
    /// What kind of data would identify it, for the output when it is not identified.
    pub fn hint(self) -> &'static str {
        match self {
            Param::BoomMx | Param::BoomMz => "lift-sweep windows over a wide range of boom angles",
            Param::BellcrankMass => "lift-force windows at several boom angles with the tilt held",
            Param::BellcrankMx | Param::BellcrankMz => {
                "tilt-force windows over a wide range of bellcrank angles"
            }
            Param::BucketMass | Param::BucketMx | Param::BucketMz => {
                "tilt-sweep windows at several bucket angles, at two or more boom heights"
            }
            Param::MinorScale => {
                "windows over the whole lift stroke (the cylinders' weight moment changes with the boom angle)"
            }
            Param::LiftOffset | Param::TiltOffset => {
                "windows at very different force levels of the same cylinder"
            }
        }
    }
}

/// Nominal value of a parameter on machine `m`.
pub fn nominal(m: &Machine, p: Param) -> Real {
    match p {
        Param::BoomMx => m.boom.mass * m.boom.cog.x,
        Param::BoomMz => m.boom.mass * m.boom.cog.y,
        Param::BellcrankMass => m.bellcrank.mass,
        Param::BellcrankMx => m.bellcrank.mass * m.bellcrank.cog.x,
        Param::BellcrankMz => m.bellcrank.mass * m.bellcrank.cog.y,
        Param::BucketMass => m.bucket.mass,
        Param::BucketMx => m.bucket.mass * m.bucket.cog.x,
        Param::BucketMz => m.bucket.mass * m.bucket.cog.y,
        Param::MinorScale => 1.0,
        Param::LiftOffset | Param::TiltOffset => 0.0,
    }
}

/// One steady-state observation: a pose and the measured forces (N), either may be absent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    pub l1ex: Real,
    pub l2ex: Real,
    /// Measured total lift force (N).
    pub lift_total: Option<Real>,
    /// Measured tilt force (N).
    pub tilt: Option<Real>,
    /// Standard uncertainty of the measured lift and tilt force means (N, > 0): the
    /// rows are weighted by 1 / sigma.
    pub sigma: (Real, Real),
}

/// Bounds of the constrained fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    /// Largest correction of a mass, as a fraction of its nominal value.
    pub mass_fraction: Real,
    /// Half-width of the box around the nominal CoG (m) in each body-frame axis.
    pub cog_box_m: Real,
    /// Largest change of the minor-mass scale (fraction).
    pub minor_fraction: Real,
    /// Largest force offset (N).
    pub offset_n: Real,
}

impl Default for Bounds {
    fn default() -> Self {
        Bounds {
            mass_fraction: 0.3,
            cog_box_m: 0.2,
            minor_fraction: 0.5,
            offset_n: 20_000.0,
        }
    }
}

/// The parameters of the bodies `--params` names (boom, bellcrank, bucket, minor,
/// offsets), each once, sorted; an unknown body is an error naming it.
pub fn params_of_bodies(list: &[String]) -> anyhow::Result<Vec<Param>> {
    let mut out: Vec<Param> = Vec::new();
    for body in list {
        let body = body.trim();
        let Some(ps) = Param::of_body(body) else {
            anyhow::bail!(
                "--params: unknown body \"{body}\" (expected one of {})",
                BODIES.join(", ")
            );
        };
        for p in ps {
            if !out.contains(p) {
                out.push(*p);
            }
        }
    }
    out.sort();
    Ok(out)
}

/// [`params_of_bodies`], refusing `minor` for the massless-link model (`minor_masses`
/// false: no link and cylinder masses to scale).
pub fn params_for(list: &[String], minor_masses: bool) -> anyhow::Result<Vec<Param>> {
    let params = params_of_bodies(list)?;
    if !minor_masses && params.contains(&Param::MinorScale) {
        anyhow::bail!(
            "--params minor with --no-minor-masses: the massless-link model has no link and cylinder masses to scale; leave out one of the two"
        );
    }
    Ok(params)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec2;
    use crate::model::{self, ModelKind, Options, kinematics};

    fn grid_samples(truth: &Machine) -> Vec<Sample> {
        let mut out = Vec::new();
        for i in 0..6 {
            for j in 0..6 {
                let (l1, l2) = (0.05 + 0.13 * i as Real, 0.05 + 0.1 * j as Real);
                let Ok(p) = kinematics::forward(truth, l1, l2) else {
                    continue;
                };
                let f = model::forces(
                    truth,
                    ModelKind::Analytical,
                    Options { minor_masses: true },
                    &p,
                    Vec2::zeros(),
                )
                .unwrap();
                out.push(Sample {
                    l1ex: l1,
                    l2ex: l2,
                    lift_total: Some(f.lift_total),
                    tilt: Some(f.tilt),
                    sigma: (100.0, 100.0),
                });
            }
        }
        out
    }

    #[test]
    fn a_bucket_without_its_cutting_edge_is_recovered_exactly_without_noise() {
        // Truth: bucket 120 kg lighter and its CoG 30 mm back; noise-free forces from the model.
        let nominal_m = Machine::reference();
        let mut truth = nominal_m.clone();
        truth.bucket.mass -= 120.0;
        truth.bucket.cog.x -= 0.03;
        let samples = grid_samples(&truth);
        let params = [Param::BucketMass, Param::BucketMx, Param::BucketMz];
        let reg = build(&nominal_m, ModelKind::Analytical, &samples, &params).unwrap();
        let fit = solve_unbounded(&reg);
        assert_eq!(fit.fitted.len(), 3, "held: {:?}", fit.held);
        let mass = nominal(&nominal_m, Param::BucketMass) + fit.corrections[0];
        let mx = nominal(&nominal_m, Param::BucketMx) + fit.corrections[1];
        assert!((mass - (1300.0 - 120.0)).abs() < 1e-6, "mass {mass}");
        assert!(
            (mx / mass - (truth.bucket.cog.x)).abs() < 1e-9,
            "cog x {}",
            mx / mass
        );
        // Bounds slack: the QP gives the same answer.
        let b = solve_bounded(&nominal_m, &reg, &fit, &Bounds::default()).unwrap();
        for (u, c) in fit.corrections.iter().zip(&b.corrections) {
            assert!(
                (u - c).abs() < 1e-4 * (1.0 + u.abs()),
                "unbounded {u} vs bounded {c}"
            );
        }
        assert_eq!(b.active, 0);
    }

    #[test]
    fn boom_first_moments_are_identifiable_and_a_bucket_mass_aliases_them() {
        // The boom turns about the fixed pin O, so it is fitted by its first moments.
        // A bucket mass at fixed bucket first moment acts through pin H, a point of the
        // boom: in the lift force it is indistinguishable from a boom first moment m*H_b,
        // and it does not enter the tilt force. The rank test must find that.
        let m = Machine::reference();
        let samples = grid_samples(&m);
        let reg = build(
            &m,
            ModelKind::Analytical,
            &samples,
            &[Param::BoomMx, Param::BoomMz],
        )
        .unwrap();
        let fit = solve_unbounded(&reg);
        assert!(fit.held.is_empty(), "{:?}", fit.held);
        // Noise-free data of the nominal machine: corrections zero to round-off.
        for c in &fit.corrections {
            assert!(c.abs() < 1e-6, "{c}");
        }
        let reg = build(
            &m,
            ModelKind::Analytical,
            &samples,
            &[Param::BoomMx, Param::BoomMz, Param::BucketMass],
        )
        .unwrap();
        let fit = solve_unbounded(&reg);
        assert_eq!(fit.rank, 2, "fitted {:?}, held {:?}", fit.fitted, fit.held);
        assert_eq!(fit.held.len(), 1);
    }

    #[test]
    fn a_single_pose_cannot_identify_three_bucket_parameters() {
        let m = Machine::reference();
        let samples = vec![grid_samples(&m)[7]; 5];
        let reg = build(
            &m,
            ModelKind::Analytical,
            &samples,
            &[Param::BucketMass, Param::BucketMx, Param::BucketMz],
        )
        .unwrap();
        let fit = solve_unbounded(&reg);
        // Two equations (lift and tilt) at one pose: at most rank 2.
        assert!(fit.rank <= 2 && !fit.held.is_empty());
    }

    #[test]
    fn an_active_bound_holds_the_correction_at_the_bound() {
        // Truth: bucket 600 kg lighter; the bound allows at most 10 % (130 kg).
        let nominal_m = Machine::reference();
        let mut truth = nominal_m.clone();
        truth.bucket.mass -= 600.0;
        let samples = grid_samples(&truth);
        let params = [Param::BucketMass, Param::BucketMx, Param::BucketMz];
        let reg = build(&nominal_m, ModelKind::Analytical, &samples, &params).unwrap();
        let fit = solve_unbounded(&reg);
        assert!((fit.corrections[0] + 600.0).abs() < 1e-6);
        let bounds = Bounds {
            mass_fraction: 0.1,
            ..Bounds::default()
        };
        let b = solve_bounded(&nominal_m, &reg, &fit, &bounds).unwrap();
        assert!(
            (b.corrections[0] + 130.0).abs() < 1e-3,
            "{}",
            b.corrections[0]
        );
        assert!(b.active >= 1);
    }
}
