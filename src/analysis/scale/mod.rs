//! The four-point truck-scale test (docs/model.md §13): a table of weighings, each a
//! truck-scale reading of the WHOLE machine and the payload that one or more
//! estimators gave for the same load (`soa`: the machine's own payload system;
//! `model`: loadercal's CoG-independent estimate, docs/model.md §17, made from a log
//! or given in the table).
//!
//! Basis: everything is compared as a mass in kg (SI). lb -> kg is `lb * kg_per_lb`
//! (the exact pound, 0.45359237 kg, by default; the thesis used 0.4536), N -> kg is `N / g` (g = 9.81 m/s^2 by
//! default, the thesis's; it enters only for tables in N or kN). Shown payloads are in
//! `--unit` (kg, t or kN); JSON keys stay in kg (`_kg`).
//!
//! The scale is tared by the empty row (the row named `empty`, else the lightest
//! reading): scale payload S = R - R_empty. The scale's accuracy is a limit +-a per
//! reading, taken as a rectangular distribution: u(R) = a / sqrt(3), and
//! u(S) = sqrt(u(R)^2 + u(R_empty)^2) (k = 1). Each estimator's error is given raw
//! (E - S) and empty-tared (E - E_empty - S), in kg, in % of the reading (S; not for
//! the empty row) and in % of the largest scale payload. A straight line E = offset +
//! gain S fitted over the rows gives the estimator's offset and gain with standard
//! errors (from the residuals, and from the stated uncertainties). Two estimators
//! weighed on the same load differ by E_a - E_b, free of the scale; whether that
//! difference (or which is nearer the truth) is resolvable is said per row.
//!
//! The table checks itself (see [`checks`]): a second column of a quantity in another
//! unit, and published payloads or errors (`scale_payload [UNIT]`, `soa_error [%]`,
//! `model_error [UNIT]`), are recomputed; each disagreement beyond the rounding of the
//! values as written is flagged, naming the cell and saying what it would be.
//!
//! Files: [`table`] parses text cells (read by [`crate::log::table`]) into rows,
//! [`evaluate`](mod@evaluate) the per-row errors, [`stats`] the summaries, fits and comparisons,
//! [`checks`] the self-checks, [`export`] the text, Markdown, CSV and JSON outputs,
//! [`from_log`] the payload of a scale-test log.

pub mod checks;
pub mod evaluate;
pub mod export;
pub mod from_log;
pub mod stats;
pub mod table;

use serde::Serialize;

use crate::units::Unit;

pub use evaluate::{EstimatorResult, RowResult, ScaleResult, Summary, evaluate};
pub use from_log::LogEstimate;
pub use table::{Published, Row, Table, Value, decimals_of, is_empty_name, level_of, parse};

/// The conversion conventions (not machine numbers).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Conventions {
    /// Mass of one pound in kg (exact by definition: 0.45359237; the thesis used 0.4536).
    pub kg_per_lb: f64,
    /// Gravitational acceleration in m/s^2 turning forces into masses (thesis: 9.81).
    #[serde(rename = "g_m_per_s2")]
    pub g: f64,
}

impl Default for Conventions {
    fn default() -> Self {
        Conventions {
            kg_per_lb: DEFAULT_KG_PER_LB,
            g: DEFAULT_G,
        }
    }
}

/// The international pound (kg), exact by definition; the same as `units::Unit::Lb`
/// and synth's. The thesis's 0.4536 reads payloads 0.0017 % heavier.
pub const DEFAULT_KG_PER_LB: f64 = 0.453_592_37;
/// The thesis's g (m/s^2).
pub const DEFAULT_G: f64 = 9.81;

/// The units a scale-table column may carry.
pub const TABLE_UNITS: &str = "lb, kg, N or kN";

/// Estimator columns in report order.
pub const ESTIMATORS: [&str; 2] = ["soa", "model"];

/// Coverage factor of the "resolvable" statements (about 95 %).
pub const RESOLVE_K: f64 = 2.0;

impl Conventions {
    /// `v` in `unit` (a mass or a force) as a mass in kg.
    pub fn to_kg(&self, v: f64, unit: Unit) -> f64 {
        match unit {
            Unit::Lb => v * self.kg_per_lb,
            Unit::Kg => v,
            Unit::N => v / self.g,
            Unit::KN => 1000.0 * v / self.g,
            _ => f64::NAN,
        }
    }

    /// A mass in kg expressed in `unit`.
    pub fn from_kg(&self, kg: f64, unit: Unit) -> f64 {
        kg / self.to_kg(1.0, unit)
    }
}

/// The unit payloads are shown in (`--unit`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Shown {
    /// Kilograms.
    #[default]
    Kg,
    /// Tonnes (1000 kg).
    T,
    /// Kilonewtons of weight (kg x g / 1000, g from --g).
    #[value(name = "kN")]
    #[serde(rename = "kN")]
    KN,
}

impl Shown {
    pub fn label(self) -> &'static str {
        match self {
            Shown::Kg => "kg",
            Shown::T => "t",
            Shown::KN => "kN",
        }
    }

    /// A mass (kg) in this unit.
    pub fn of_kg(self, kg: f64, conv: &Conventions) -> f64 {
        match self {
            Shown::Kg => kg,
            Shown::T => kg / 1000.0,
            Shown::KN => conv.from_kg(kg, Unit::KN),
        }
    }

    /// Decimals that show 1 kg.
    pub fn decimals(self) -> usize {
        match self {
            Shown::Kg => 0,
            Shown::T => 3,
            Shown::KN => 3,
        }
    }
}

/// Detection settings of the scale test (from the bundled defaults file).
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ScaleSettings {
    /// An estimator reading above this fraction of its largest value says "loaded":
    /// a lightest row that every estimator calls loaded is not an empty row.
    pub empty_fraction: f64,
    /// A model value in the table and the estimate from its log disagree when they
    /// differ by more than this many standard uncertainties (plus the rounding).
    pub disagree_sigmas: f64,
}

/// Formats `v` with `decimals` digits after the point (3 if unknown).
pub(crate) fn fmt_num(v: f64, decimals: Option<i32>) -> String {
    let d = decimals.unwrap_or(3).clamp(0, 9) as usize;
    format!("{v:.d$}")
}
