//! SYNTHETIC field campaigns from a known truth (`loadercal synth`).
//!
//! A [`truth::Truth`] says what the machine really is (masses, sensor curves, noise,
//! friction, sample clock) and what the lab records ([`truth::Campaign`]).
//! [`campaign::generate`] turns it into logs ([`Table`]s: a header row with units and
//! one row per sample) that the writers [`xlsx`], [`csv`] and [`lvm`] render as a
//! LabVIEW logger would, each with its channel map (`<stem>.map.toml`).
//!
//! Physics: quasi-static. The truth forces come from [`truth_forces`] (the numerical
//! model with the link and cylinder masses); friction acts only while a cylinder moves.
//! Signs and frames as in the models: x forward, z up, cylinder forces positive when
//! pushing. Units in the logs: s, V, bar, mm (hand-measured extensions).
//!
//! Determinism: every log draws from its own ChaCha8 stream seeded from the seed and
//! the log's file name, so the same seed gives byte-identical files.

pub mod campaign;
pub mod csv;
pub mod cycles;
pub mod dynamic;
pub mod dynamic_plan;
pub mod dynamic_truth;
pub mod fleet;
pub mod heap;
pub mod lagrange;
pub mod lvm;
pub mod path;
pub mod summary;
pub mod tdms;
pub mod truth;
pub mod xlsx;

use rand_chacha::ChaCha8Rng;
use rand_core::{Rng, SeedableRng};

use crate::machine::Machine;
use crate::math::{Real, Vec2};
use crate::model::{self, Forces, ModelKind, Options, Pose};

pub use campaign::{Output, generate};
pub use truth::{Setup, Truth};

/// Writes generated files (path relative to `dir`, bytes) into `dir`, each atomically.
pub fn write_files(dir: &std::path::Path, files: &[(String, Vec<u8>)]) -> anyhow::Result<()> {
    for (name, bytes) in files {
        crate::output::write_atomic(&dir.join(name), bytes)?;
    }
    Ok(())
}

/// The truth forces at a pose with external force `ext` (N) at P: the numerical
/// model with the minor masses (link and cylinders). The one place that chooses it.
pub fn truth_forces(m: &Machine, pose: &Pose, ext: Vec2) -> anyhow::Result<Forces> {
    let opts = Options { minor_masses: true };
    Ok(model::forces(m, TRUTH_MODEL, opts, pose, ext)?)
}

/// The model the truth forces come from: the numerical model (independent of the
/// analytical one that the analyses mostly use), with the link and cylinder masses.
pub const TRUTH_MODEL: ModelKind = ModelKind::Numerical;

/// A seeded random stream (ChaCha8) with the draws synth needs.
pub struct Noise(ChaCha8Rng);

impl Noise {
    /// The stream for `name` (e.g. a log's file name) under `seed`.
    pub fn new(seed: u64, name: &str) -> Noise {
        // FNV-1a of the name, so each log has its own stream and adding one changes no other.
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for b in name.bytes() {
            h ^= b as u64;
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
        let mut key = [0u8; 32];
        key[..8].copy_from_slice(&seed.to_le_bytes());
        key[8..16].copy_from_slice(&h.to_le_bytes());
        Noise(ChaCha8Rng::from_seed(key))
    }
    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> Real {
        (self.0.next_u64() >> 11) as Real / (1u64 << 53) as Real
    }
    /// Normal with mean 0 and standard deviation `std` (Box-Muller); no draw when `std` is 0.
    pub fn normal(&mut self, std: Real) -> Real {
        if std == 0.0 {
            return 0.0;
        }
        let u1 = 1.0 - self.uniform(); // (0, 1]
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos() * std
    }
    /// True with probability `p`; no draw when `p` is 0.
    pub fn chance(&mut self, p: Real) -> bool {
        p > 0.0 && self.uniform() < p
    }
}

/// `v` rounded to a multiple of `quantum`; unchanged when `quantum` is 0.
pub fn quantise(v: Real, quantum: Real) -> Real {
    if quantum > 0.0 {
        let n = (v / quantum).round();
        // Print-friendly: the multiple as the shortest decimal of its digits.
        let digits = (-quantum.log10()).ceil().max(0.0) as i32 + 2;
        let scale = 10f64.powi(digits);
        ((n * quantum) * scale).round() / scale
    } else {
        v
    }
}

/// One column of a log: header name, unit and the channel-map role it carries.
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    /// The name without the unit, e.g. `Boom Angle`.
    pub name: String,
    /// The unit label, e.g. `V`; empty for a unitless column.
    pub unit: String,
    /// The channel-map role (`boom_angle`, ...), or `None` for the time column and extras.
    pub role: Option<String>,
}

impl Column {
    pub fn new(name: &str, unit: &str, role: Option<&str>) -> Column {
        Column {
            name: name.into(),
            unit: unit.into(),
            role: role.map(str::to_string),
        }
    }
    /// The header cell as LabVIEW's Excel export writes it: `Boom Angle [V]`.
    pub fn header(&self) -> String {
        if self.unit.is_empty() {
            self.name.clone()
        } else {
            format!("{} [{}]", self.name, self.unit)
        }
    }
}

/// The file formats synth writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FileFormat {
    Xlsx,
    Csv,
    Lvm,
    Tdms,
}

impl FileFormat {
    /// The format a file name asks for by its extension.
    pub fn from_name(name: &str) -> anyhow::Result<FileFormat> {
        let ext = name
            .rsplit_once('.')
            .map(|(_, e)| e.to_ascii_lowercase())
            .unwrap_or_default();
        match ext.as_str() {
            "xlsx" => Ok(FileFormat::Xlsx),
            "csv" => Ok(FileFormat::Csv),
            "lvm" => Ok(FileFormat::Lvm),
            "tdms" => Ok(FileFormat::Tdms),
            _ => {
                anyhow::bail!("{name}: synth writes .xlsx, .csv, .lvm or .tdms logs, not '.{ext}'")
            }
        }
    }
}

/// A generated log: the time column first, then value columns; `None` = a blank cell.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// The file name, e.g. `lift-synthetic.xlsx`.
    pub file: String,
    /// What the log records, e.g. `steady-state lift sweep`.
    pub title: String,
    pub columns: Vec<Column>,
    pub rows: Vec<Vec<Option<Real>>>,
    /// The log's start (date `YYYY-MM-DD`, time `HH:MM:SS`).
    pub date: String,
    pub time: String,
    /// The nominal sample period (s), for headers that state it (LVM Delta_X).
    pub sample_period_s: Real,
    /// The seed it was made with (for the file notes).
    pub seed: u64,
    /// The commanded still periods (start, end) in s: both extensions constant (the
    /// external load may still change, as in the push test). Empty for the
    /// calibration session. Not written into the file; for tests of window finders.
    pub holds: Vec<(Real, Real)>,
}

impl Table {
    /// The file name without its extension.
    pub fn stem(&self) -> &str {
        self.file
            .rsplit_once('.')
            .map(|(s, _)| s)
            .unwrap_or(&self.file)
    }
    /// The note every file carries: SYNTHETIC, what, how.
    pub fn note(&self) -> String {
        format!(
            "SYNTHETIC data made by loadercal synth (seed {}): {}; not a measurement",
            self.seed, self.title
        )
    }
    /// The file's bytes in its format.
    pub fn render(&self) -> anyhow::Result<Vec<u8>> {
        match FileFormat::from_name(&self.file)? {
            FileFormat::Xlsx => xlsx::write(self),
            FileFormat::Csv => Ok(csv::write(self)),
            FileFormat::Lvm => Ok(lvm::write(self)),
            FileFormat::Tdms => tdms::write(self),
        }
    }
    /// The channel map (schema 1) for this log, as TOML text; it says `synthetic = true`
    /// (the flag [`crate::log::synthetic`] reads first).
    pub fn map_toml(&self) -> String {
        let format = FileFormat::from_name(&self.file).ok();
        // Where a column is: `column = ".."` (xlsx, csv, lvm) or, for TDMS, its group
        // and channel.
        let place = |name: &str| match format {
            Some(FileFormat::Tdms) => format!(
                "group = {}, channel = {}",
                toml_str(tdms::GROUP),
                toml_str(name)
            ),
            _ => format!("column = {}", toml_str(name)),
        };
        let time = &self.columns[0];
        let time_place = match format {
            Some(FileFormat::Lvm) => place(lvm::X_NAME),
            _ => place(&time.name),
        };
        let mut s = format!(
            "# Channel map for {} (SYNTHETIC data made by loadercal synth)\nschema = 1\nsynthetic = true\n\n[time]\n{}\nunit = {}\n\n[channels]\n",
            self.file,
            time_place.replace(", ", "\n"),
            toml_str(&time.unit)
        );
        for c in &self.columns[1..] {
            if let Some(role) = &c.role {
                s.push_str(&format!(
                    "{role} = {{ {}, unit = {} }}\n",
                    place(&c.name),
                    toml_str(&c.unit)
                ));
            }
        }
        s
    }
    /// The map's file name: `<stem>.map.toml`.
    pub fn map_file(&self) -> String {
        format!("{}.map.toml", self.stem())
    }
}

/// A TOML basic string.
fn toml_str(s: &str) -> String {
    toml::Value::String(s.to_string()).to_string()
}

/// A number as written in text logs: the shortest text that reads back to the same f64.
pub fn fmt_number(v: Real) -> String {
    format!("{v}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_and_name_give_the_same_stream_and_names_differ() {
        let a: Vec<Real> = (0..4).map(|_| Noise::new(1, "lift").uniform()).collect();
        let mut n1 = Noise::new(1, "lift");
        let mut n2 = Noise::new(1, "lift");
        let mut n3 = Noise::new(1, "tilt");
        let x: Vec<Real> = (0..4).map(|_| n1.uniform()).collect();
        let y: Vec<Real> = (0..4).map(|_| n2.uniform()).collect();
        let z: Vec<Real> = (0..4).map(|_| n3.uniform()).collect();
        assert_eq!(x, y);
        assert_ne!(x, z);
        assert!(a.iter().all(|v| (0.0..1.0).contains(v)));
    }

    #[test]
    fn box_muller_has_the_asked_spread() {
        // 20000 draws: the sample std of N(0, 2) lies within 2 % of 2 (its own
        // standard error is 2 / sqrt(2 * 20000) = 0.5 %).
        let mut n = Noise::new(7, "normal");
        let xs: Vec<Real> = (0..20000).map(|_| n.normal(2.0)).collect();
        let mean = xs.iter().sum::<Real>() / xs.len() as Real;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<Real>() / (xs.len() - 1) as Real;
        assert!(mean.abs() < 0.05, "{mean}");
        assert!((var.sqrt() - 2.0).abs() < 0.04, "{}", var.sqrt());
    }

    #[test]
    fn every_map_synth_writes_says_synthetic_in_every_format() {
        // The map's key is the first thing log::synthetic reads: a synthetic log keeps
        // its flag under any name and in a format without metadata (CSV).
        for file in [
            "a-synthetic.xlsx",
            "a-synthetic.csv",
            "a-synthetic.lvm",
            "a-synthetic.tdms",
        ] {
            let t = Table {
                file: file.into(),
                title: "test".into(),
                columns: vec![
                    Column::new("Time", "s", None),
                    Column::new("Lift Piston", "bar", Some("p_lift_piston")),
                ],
                rows: vec![vec![Some(0.0), Some(30.0)], vec![Some(0.05), Some(31.0)]],
                date: "2025-06-02".into(),
                time: "09:14:00".into(),
                sample_period_s: 0.05,
                seed: 1,
                holds: Vec::new(),
            };
            let map = crate::log::map::ChannelMap::from_toml(&t.map_toml()).unwrap();
            assert_eq!(map.synthetic, Some(true), "{file}");
        }
    }

    #[test]
    fn quantise_rounds_to_the_step() {
        // 123.456 bar on a 0.05 bar grid is 123.45 (2469 steps).
        assert_eq!(quantise(123.456, 0.05), 123.45);
        assert_eq!(quantise(1.23456, 0.0), 1.23456);
    }
}
