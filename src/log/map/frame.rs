//! The [`Frame`]: a log seen through a channel map, one [`Column`] per role in SI
//! (V, A, Pa, rad, m, s, kg, N), time in seconds since the first sample; and the
//! unit outputs use for each quantity.

use std::collections::BTreeMap;

use super::Role;
use crate::units::{Quantity, Unit};

/// The unit loadercal writes a quantity in (the README's unit table): time s,
/// angles deg, lengths (extensions) m, pressures bar, forces N, masses kg,
/// voltages V, currents mA, angular rates deg/s and accelerations deg/s^2.
pub fn output_unit(q: Quantity) -> Unit {
    match q {
        Quantity::Voltage => Unit::V,
        Quantity::Current => Unit::MilliA,
        Quantity::Pressure => Unit::Bar,
        Quantity::Angle => Unit::Deg,
        Quantity::Length => Unit::M,
        Quantity::Time => Unit::S,
        Quantity::Mass => Unit::Kg,
        Quantity::Force => Unit::N,
        Quantity::AngularRate => Unit::DegPerS,
        Quantity::AngularAcceleration => Unit::DegPerS2,
    }
}

/// One mapped channel in SI.
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    /// Samples in SI (V, A, Pa, rad, m, s, kg, N); NaN for blanks.
    pub values: Vec<f64>,
    /// The unit the log used (the map's where it gave one).
    pub unit: Unit,
    /// The log's column (channel) name.
    pub column: String,
}

/// A log seen through a channel map: one column per role, all of the same length.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// The log file (for messages).
    pub source: String,
    /// Seconds since the first sample.
    pub time: Vec<f64>,
    /// The absolute start time, if the log gives one (ISO 8601 text).
    pub start_time: Option<String>,
    pub columns: BTreeMap<Role, Column>,
    /// Label (text) channels the map gives a role (`event`), as long as `time`.
    pub labels: BTreeMap<Role, crate::log::LabelColumn>,
    /// The map file used, or "header names".
    pub map_used: String,
    /// Whether the log is SYNTHETIC and what says so ([`crate::log::synthetic`]).
    pub synthetic: crate::log::synthetic::Synthetic,
}

impl Column {
    /// The unit outputs use for this column (see [`output_unit`]).
    pub fn output_unit(&self) -> Unit {
        output_unit(self.unit.quantity())
    }
}

impl Frame {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.time.len()
    }

    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }

    pub fn get(&self, role: &Role) -> Option<&Column> {
        self.columns.get(role)
    }

    /// The column of a role a command needs; the error names the log, the role, the
    /// map and the roles present.
    pub fn require(&self, role: &Role) -> anyhow::Result<&Column> {
        self.columns.get(role).ok_or_else(|| {
            let present: Vec<&str> = self.columns.keys().map(Role::as_str).collect();
            anyhow::anyhow!(
                "{}: no channel for role {role} (map: {}); the mapped roles are: time{}{}",
                self.source,
                self.map_used,
                if present.is_empty() { "" } else { ", " },
                present.join(", ")
            )
        })
    }
}
