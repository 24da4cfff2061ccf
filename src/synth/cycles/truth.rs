//! The truth of a SYNTHETIC loading log ([`LoadingTruth`], one [`CycleTruth`] per
//! cycle, written as `<stem>.truth.toml`) and the generated log with it
//! ([`LoadingLog`]). Units in the keys' names.

use std::path::Path as FsPath;

use serde::{Deserialize, Serialize};

use crate::math::Real;
use crate::synth::Table;

/// The truth of a loading log (written as `<stem>.truth.toml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoadingTruth {
    pub note: String,
    pub file: String,
    pub seed: u64,
    pub machine: String,
    /// How the truth forces were computed.
    pub model: String,
    pub gravity_m_per_s2: Real,
    pub pitch_deg: Real,
    pub bucket_mass_kg: Real,
    pub bucket_cog_m: [Real; 2],
    pub link_mass_kg: Real,
    /// Per cylinder, and the number of cylinders.
    pub lift_case_mass_kg: Real,
    pub lift_rod_mass_kg: Real,
    pub lift_count: u32,
    pub tilt_case_mass_kg: Real,
    pub tilt_rod_mass_kg: Real,
    pub tilt_count: u32,
    /// Offsets of the lift piston, lift rod, tilt piston and tilt rod sensors (bar).
    pub pressure_offsets_bar: [Real; 4],
    pub pressure_noise_bar: Real,
    pub angle_noise_deg: Real,
    pub friction: bool,
    pub cycles: Vec<CycleTruth>,
}

/// One cycle's truth. The load point is the heap's CoG at the carry's middle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CycleTruth {
    /// 1, 2, ...
    pub cycle: usize,
    /// The carried mass (kg).
    pub mass_kg: Real,
    /// The load's CoG in the bucket frame (m) and its offset from P there.
    pub load_point_bucket_m: [Real; 2],
    pub load_offset_from_p_bucket_m: [Real; 2],
    /// The load's horizontal offset from P (m, perpendicular to gravity, forward
    /// positive) at the carry pose (JSON `load_dx_m` of the estimate).
    pub load_dx_m: Real,
    pub carry_l1ex_m: Real,
    pub carry_l2ex_m: Real,
    pub carry_bucket_deg: Real,
    pub dig_start_s: Real,
    pub breakout_s: Real,
    pub carry_start_s: Real,
    pub carry_end_s: Real,
    pub dump_start_s: Real,
    pub dump_end_s: Real,
    pub end_s: Real,
    /// The contact force at the cutting edge at breakout (N).
    pub breakout_force_n: [Real; 2],
    /// Mass spilled over the lip after breakout (kg).
    pub spilled_kg: Real,
}

/// A generated loading log and its truth.
#[derive(Debug, Clone)]
pub struct LoadingLog {
    pub table: Table,
    pub truth: LoadingTruth,
}

impl LoadingLog {
    /// The truth file's name: `<stem>.truth.toml`.
    pub fn truth_file(&self) -> String {
        format!("{}.truth.toml", self.table.stem())
    }
    /// The truth as TOML text, with a SYNTHETIC header.
    pub fn truth_toml(&self) -> String {
        format!(
            "# SYNTHETIC truth of {} (loadercal synth, seed {}): what the log's machine really carried.\n{}",
            self.table.file,
            self.truth.seed,
            toml::to_string(&self.truth).expect("a truth serialises")
        )
    }
    /// The files to write: the log, its channel map and its truth.
    pub fn files(&self) -> anyhow::Result<Vec<(String, Vec<u8>)>> {
        Ok(vec![
            (self.table.file.clone(), self.table.render()?),
            (self.table.map_file(), self.table.map_toml().into_bytes()),
            (self.truth_file(), self.truth_toml().into_bytes()),
        ])
    }
    /// Writes the files into `dir` (atomically).
    pub fn write(&self, dir: &FsPath) -> anyhow::Result<()> {
        for (name, bytes) in self.files()? {
            crate::output::write_atomic(&dir.join(name), &bytes)?;
        }
        Ok(())
    }
}
