//! The plan of a SYNTHETIC loading log: [`LoadingSpec`] (the bundled default and a
//! spec file's overrides), checked before anything is generated. Units: SI, with
//! the unit in each key's name.

use std::path::Path as FsPath;

use anyhow::{Context, bail};
use serde::{Deserialize, Serialize};

use crate::math::Real;
use crate::synth::campaign::parse_date;
use crate::synth::truth::Friction;

/// The bundled default spec (every key; a spec file replaces some of them).
pub const DEFAULT_SPEC_TOML: &str =
    include_str!("../../../calibrations/loading-cycles-default.toml");
/// The name the bundled spec is reported under.
pub const DEFAULT_SPEC_PATH: &str = "calibrations/loading-cycles-default.toml (built in)";
/// The pressure span (bar) the nonlinearity bow is spread over.
pub(super) const PRESSURE_SPAN_BAR: Real = 400.0;
/// The most samples a loading log may hold (bounded time and memory).
const MAX_SAMPLES: Real = 2.0e6;

/// The keys of the random and sensor effects of a loading log (0 = off).
pub const NOISE_KEYS: [&str; 9] = [
    "time_jitter_s",
    "time_resolution_s",
    "angle_noise_deg",
    "angle_quantum_deg",
    "pressure_noise_bar",
    "pressure_quantum_bar",
    "pressure_offset_bar",
    "pressure_nonlinearity_bar",
    "carry_drift_m",
];

/// The plan of a loading log (see the bundled `calibrations/loading-cycles-default.toml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoadingSpec {
    pub file: String,
    pub date: String,
    pub start_time: String,
    pub cycles: usize,
    pub sample_rate_hz: Real,
    pub time_jitter_s: Real,
    pub time_resolution_s: Real,
    pub load_kg: [Real; 2],
    pub cog_offset_x_m: [Real; 2],
    pub cog_offset_z_m: [Real; 2],
    pub heap_half_length_m: Real,
    pub slump_m_per_deg: Real,
    pub slump_max_m: Real,
    pub spill_fraction: Real,
    pub dig_l1ex_m: Real,
    pub approach_s: Real,
    pub dig_s: Real,
    pub dig_rise_m: Real,
    pub breakout_s: Real,
    pub breakout_force_n: [Real; 2],
    pub carry_l1ex_m: [Real; 2],
    pub carry_bucket_deg: Real,
    pub carry_s: Real,
    pub carry_drift_m: Real,
    pub dump_l1ex_m: Real,
    pub dump_s: Real,
    pub dump_start_deg: Real,
    pub speed_m_per_s: Real,
    pub pause_s: Real,
    pub angle_unit: AngleUnit,
    pub angle_noise_deg: Real,
    pub angle_quantum_deg: Real,
    pub pressure_noise_bar: Real,
    pub pressure_quantum_bar: Real,
    pub pressure_offset_bar: Real,
    pub pressure_nonlinearity_bar: Real,
    pub rod_back_pressure_bar: Real,
    pub lift_friction: Friction,
    pub tilt_friction: Friction,
    pub stiction_fraction: Real,
}

/// The unit the angle channels are logged in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum AngleUnit {
    #[serde(rename = "deg")]
    Deg,
    #[serde(rename = "V")]
    Volt,
}

impl LoadingSpec {
    /// The bundled default spec.
    pub fn default_spec() -> LoadingSpec {
        LoadingSpec::with_overrides(&toml::Table::new(), DEFAULT_SPEC_PATH)
            .expect("the bundled loading spec is valid")
    }

    /// The bundled spec with the keys of `overrides` replaced; `source` names them in errors.
    pub fn with_overrides(overrides: &toml::Table, source: &str) -> anyhow::Result<LoadingSpec> {
        let mut table: toml::Table =
            toml::from_str(DEFAULT_SPEC_TOML).expect("the bundled loading spec parses");
        for (k, v) in overrides {
            table.insert(k.clone(), v.clone());
        }
        let spec: LoadingSpec = toml::Value::Table(table)
            .try_into()
            .map_err(|e| anyhow::anyhow!("{source}: {}", e.to_string().trim_end()))?;
        spec.check().with_context(|| source.to_string())?;
        Ok(spec)
    }

    /// Reads a spec file (keys replacing the bundled ones).
    pub fn load(path: &FsPath) -> anyhow::Result<LoadingSpec> {
        let name = path.display().to_string();
        let text = crate::input::read_text(path, "the loading spec")?;
        let table: toml::Table = crate::input::parse_toml(&text, &name)?;
        LoadingSpec::with_overrides(&table, &name)
    }

    /// The spec file `path` names, else the bundled default.
    pub fn load_or_default(path: Option<&FsPath>) -> anyhow::Result<LoadingSpec> {
        match path {
            Some(p) => LoadingSpec::load(p),
            None => Ok(LoadingSpec::default_spec()),
        }
    }

    fn check(&self) -> anyhow::Result<()> {
        if !self.file.to_ascii_lowercase().contains("synthetic") {
            bail!(
                "file = \"{}\": a synthetic log's name must say so (e.g. loading-cycles-synthetic.csv)",
                self.file
            );
        }
        crate::synth::FileFormat::from_name(&self.file)?;
        parse_date(&self.date, &self.start_time)?;
        if !(1..=10_000).contains(&self.cycles) {
            bail!("cycles = {}: expected 1 to 10000 cycles", self.cycles);
        }
        let positive = [
            ("sample_rate_hz", self.sample_rate_hz),
            ("dig_s", self.dig_s),
            ("breakout_s", self.breakout_s),
            ("carry_s", self.carry_s),
            ("dump_s", self.dump_s),
            ("speed_m_per_s", self.speed_m_per_s),
            ("heap_half_length_m", self.heap_half_length_m),
        ];
        for (k, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                bail!("{k} = {v}: expected a positive number");
            }
        }
        let nonneg = [
            ("time_jitter_s", self.time_jitter_s),
            ("time_resolution_s", self.time_resolution_s),
            ("slump_m_per_deg", self.slump_m_per_deg),
            ("slump_max_m", self.slump_max_m),
            ("approach_s", self.approach_s),
            ("dig_rise_m", self.dig_rise_m),
            ("carry_drift_m", self.carry_drift_m),
            ("pause_s", self.pause_s),
            ("angle_noise_deg", self.angle_noise_deg),
            ("angle_quantum_deg", self.angle_quantum_deg),
            ("pressure_noise_bar", self.pressure_noise_bar),
            ("pressure_quantum_bar", self.pressure_quantum_bar),
            ("pressure_offset_bar", self.pressure_offset_bar),
            ("rod_back_pressure_bar", self.rod_back_pressure_bar),
            ("lift_friction.coulomb_n", self.lift_friction.coulomb_n),
            ("tilt_friction.coulomb_n", self.tilt_friction.coulomb_n),
            (
                "lift_friction.viscous_n_s_per_m",
                self.lift_friction.viscous_n_s_per_m,
            ),
            (
                "tilt_friction.viscous_n_s_per_m",
                self.tilt_friction.viscous_n_s_per_m,
            ),
        ];
        for (k, v) in nonneg {
            if !(v.is_finite() && v >= 0.0) {
                bail!("{k} = {v}: expected a number >= 0");
            }
        }
        let ranges = [
            ("load_kg", self.load_kg),
            ("cog_offset_x_m", self.cog_offset_x_m),
            ("cog_offset_z_m", self.cog_offset_z_m),
            ("carry_l1ex_m", self.carry_l1ex_m),
        ];
        for (k, [lo, hi]) in ranges {
            if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                bail!("{k} = [{lo}, {hi}]: expected [low, high] with low <= high");
            }
        }
        if self.load_kg[0] < 0.0 {
            bail!("load_kg = {:?}: expected masses >= 0", self.load_kg);
        }
        if !(0.0..0.5).contains(&self.spill_fraction)
            || !(0.0..=1.0).contains(&self.stiction_fraction)
        {
            bail!(
                "spill_fraction = {}, stiction_fraction = {}: expected fractions in [0, 0.5) and [0, 1]",
                self.spill_fraction,
                self.stiction_fraction
            );
        }
        if !self.pressure_nonlinearity_bar.is_finite()
            || self.breakout_force_n.iter().any(|f| !f.is_finite())
        {
            bail!("pressure_nonlinearity_bar and breakout_force_n must be finite numbers");
        }
        let samples = self.cycles as Real * self.cycle_length_bound_s() * self.sample_rate_hz;
        if samples > MAX_SAMPLES {
            bail!(
                "cycles = {} at sample_rate_hz = {}: about {samples:.0} samples, more than the {MAX_SAMPLES:.0} a log may hold",
                self.cycles,
                self.sample_rate_hz
            );
        }
        Ok(())
    }

    /// An upper bound of one cycle's duration (s), for the size check.
    fn cycle_length_bound_s(&self) -> Real {
        // Every move is at most a full stroke (< 1 m) at the speed.
        self.approach_s
            + self.dig_s
            + self.breakout_s
            + self.carry_s
            + self.dump_s
            + self.pause_s
            + 1.0
            + 3.0 / self.speed_m_per_s
    }
}
