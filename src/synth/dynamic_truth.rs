//! The truth of a SYNTHETIC dynamic campaign (`loadercal synth-dynamics`, TOML): noise,
//! each body's radius of gyration, per-cylinder friction (Dahl pre-sliding or the
//! estimator's own model), the calibration lifts and the held-out loading cycles.
//! Units: SI unless a key's suffix says otherwise; payload CoGs in the bucket frame
//! from H (m). The bundled default is `calibrations/dynamics-truth-default.toml`.

use std::path::Path;

use anyhow::{Context, bail};
use serde::{Deserialize, Serialize};

use crate::math::Real;
use crate::model::dynamics::NB;

/// The bundled default dynamic truth.
pub const DEFAULT_TOML: &str = include_str!("../../calibrations/dynamics-truth-default.toml");
/// The name it is reported under.
pub const DEFAULT_PATH: &str = "calibrations/dynamics-truth-default.toml (built in)";

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DynamicTruth {
    pub sample_rate_hz: Real,
    pub angle_noise_deg: Real,
    pub pressure_noise_bar: Real,
    /// The logger's resolution: each logged angle and pressure rounded to a multiple
    /// of these (0: not rounded; a rounding adds resolution^2 / 12 to the variance).
    #[serde(default)]
    pub angle_resolution_deg: Real,
    #[serde(default)]
    pub pressure_resolution_bar: Real,
    pub rod_back_pressure_bar: Real,
    pub radius_of_gyration_m: Gyration,
    pub friction: FrictionPair,
    pub calibration: CalibrationLifts,
    pub loading: Loading,
    /// Gyro/IMU channels to log beside the angles (none without this table).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gyro: Option<GyroTruth>,
}

/// The gyro/IMU channels a SYNTHETIC log carries: the boom's and the bellcrank's
/// (relative to the boom) angular rates and the boom's angular acceleration, each
/// the true value plus a constant bias and white noise of its own, rounded to the
/// logger's resolution. Units: deg/s, deg/s^2.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GyroTruth {
    pub rate_noise_deg_per_s: Real,
    pub boom_rate_bias_deg_per_s: Real,
    pub bellcrank_rate_bias_deg_per_s: Real,
    pub accel_noise_deg_per_s2: Real,
    pub boom_accel_bias_deg_per_s2: Real,
    /// Resolution of the logged rates (deg/s) and acceleration (deg/s^2); 0: as is.
    pub rate_resolution_deg_per_s: Real,
    pub accel_resolution_deg_per_s2: Real,
}

impl GyroTruth {
    /// The `--gyro` defaults of synth-dynamics: a MEMS gyro's 0.05 deg/s noise at
    /// 50 Hz with biases of +0.15 and -0.10 deg/s, an angular acceleration channel
    /// with 0.5 deg/s^2 noise and +0.2 deg/s^2 bias; 0.001 deg/s and 0.01 deg/s^2
    /// resolution.
    pub fn default_values() -> GyroTruth {
        GyroTruth {
            rate_noise_deg_per_s: 0.05,
            boom_rate_bias_deg_per_s: 0.15,
            bellcrank_rate_bias_deg_per_s: -0.10,
            accel_noise_deg_per_s2: 0.5,
            boom_accel_bias_deg_per_s2: 0.2,
            rate_resolution_deg_per_s: 0.001,
            accel_resolution_deg_per_s2: 0.01,
        }
    }
}

/// Radius of gyration (m) of each body about its CoG.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Gyration {
    pub boom: Real,
    pub bellcrank: Real,
    pub bucket: Real,
    pub link: Real,
    pub lift_case: Real,
    pub lift_rod: Real,
    pub tilt_case: Real,
    pub tilt_rod: Real,
}

impl Gyration {
    /// In [`crate::model::dynamics::BODY_NAMES`] order.
    pub fn values(&self) -> [Real; NB] {
        [
            self.boom,
            self.bellcrank,
            self.bucket,
            self.link,
            self.lift_case,
            self.lift_rod,
            self.tilt_case,
            self.tilt_rod,
        ]
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrictionPair {
    pub lift: TrueFriction,
    pub tilt: TrueFriction,
}

/// Which friction law a cylinder follows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FrictionLaw {
    /// Pre-sliding (Dahl, first order in travel) plus viscous; keeps its value at rest.
    Dahl,
    /// The estimator's model: Coulomb by direction + share of |hydraulic force| + viscous.
    Estimator,
}

/// The friction of one cylinder (N, per cylinder).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrueFriction {
    pub model: FrictionLaw,
    pub coulomb_extend_n: Real,
    pub coulomb_retract_n: Real,
    pub load_share: Real,
    pub viscous_n_s_per_m: Real,
    /// Travel (m) over which the Dahl force builds up (1/e).
    #[serde(default)]
    pub presliding_m: Real,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibrationLifts {
    pub table: String,
    pub loads_kg: Vec<Real>,
    pub weight_cog_m: [Real; 2],
    pub weight_radius_of_gyration_m: Real,
    pub durations_s: Vec<Real>,
    pub low_m: Real,
    pub high_m: Real,
    pub dig_m: Real,
    pub carry_m: Real,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Loading {
    pub file: String,
    pub truth: String,
    pub payload_kg: Vec<Real>,
    pub cog_offset_m: Vec<[Real; 2]>,
    pub lift_s: Vec<Real>,
    pub gap_s: Vec<Real>,
    pub payload_cog_m: [Real; 2],
    pub payload_radius_of_gyration_m: Real,
    pub ground_l1ex_m: Real,
    pub dig_m: Real,
    pub carry_m: Real,
    pub top_m: Real,
    pub dump_m: Real,
    pub contact_until_m: Real,
    pub pile_force_n: [Real; 2],
}

impl DynamicTruth {
    pub fn default_truth() -> DynamicTruth {
        DynamicTruth::from_toml_str(DEFAULT_TOML, DEFAULT_PATH).expect("the bundled truth is valid")
    }
    pub fn from_toml_str(text: &str, file: &str) -> anyhow::Result<DynamicTruth> {
        let t: DynamicTruth = crate::input::parse_toml(text, file)?;
        t.check().with_context(|| file.to_string())?;
        Ok(t)
    }
    pub fn load(path: &Path) -> anyhow::Result<DynamicTruth> {
        let text = crate::input::read_text(path, "the truth file")?;
        DynamicTruth::from_toml_str(&text, &path.display().to_string())
    }
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a truth serialises")
    }
    fn check(&self) -> anyhow::Result<()> {
        let ok = |x: Real| x.is_finite() && x >= 0.0;
        if !(self.sample_rate_hz.is_finite() && (1.0..=10_000.0).contains(&self.sample_rate_hz)) {
            bail!(
                "sample_rate_hz = {}: expected 1..10000 Hz",
                self.sample_rate_hz
            );
        }
        for (k, v) in [
            ("angle_noise_deg", self.angle_noise_deg),
            ("pressure_noise_bar", self.pressure_noise_bar),
            ("angle_resolution_deg", self.angle_resolution_deg),
            ("pressure_resolution_bar", self.pressure_resolution_bar),
            ("rod_back_pressure_bar", self.rod_back_pressure_bar),
        ] {
            if !ok(v) {
                bail!("{k} = {v}: expected a finite number >= 0");
            }
        }
        if let Some(g) = &self.gyro {
            for (k, v) in [
                ("rate_noise_deg_per_s", g.rate_noise_deg_per_s),
                ("accel_noise_deg_per_s2", g.accel_noise_deg_per_s2),
                ("rate_resolution_deg_per_s", g.rate_resolution_deg_per_s),
                ("accel_resolution_deg_per_s2", g.accel_resolution_deg_per_s2),
            ] {
                if !ok(v) {
                    bail!("[gyro] {k} = {v}: expected a finite number >= 0");
                }
            }
            for (k, v) in [
                ("boom_rate_bias_deg_per_s", g.boom_rate_bias_deg_per_s),
                (
                    "bellcrank_rate_bias_deg_per_s",
                    g.bellcrank_rate_bias_deg_per_s,
                ),
                ("boom_accel_bias_deg_per_s2", g.boom_accel_bias_deg_per_s2),
            ] {
                if !v.is_finite() {
                    bail!("[gyro] {k} = {v}: expected a finite number");
                }
            }
        }
        if self.radius_of_gyration_m.values().iter().any(|&k| !ok(k)) {
            bail!("[radius_of_gyration_m]: expected finite radii >= 0 m");
        }
        let l = &self.loading;
        let n = l.payload_kg.len();
        if l.cog_offset_m.len() != n || l.lift_s.len() != n || l.gap_s.len() != n {
            bail!(
                "[loading]: payload_kg, cog_offset_m, lift_s and gap_s must have the same length (found {}, {}, {}, {})",
                n,
                l.cog_offset_m.len(),
                l.lift_s.len(),
                l.gap_s.len()
            );
        }
        if l.lift_s
            .iter()
            .chain(&self.calibration.durations_s)
            .any(|&d| !(d.is_finite() && d > 0.2))
        {
            bail!("lift durations must be finite and > 0.2 s");
        }
        Ok(())
    }
}
