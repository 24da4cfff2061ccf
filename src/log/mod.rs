//! Log ingest: every file a LabVIEW lab writes, read into one columnar [`Log`]
//! (values as f64, NaN for blanks, units as found in the file), then mapped by a
//! channel map onto roles in SI units ([`map`]).
//!
//! Readers: [`xlsx`] (calamine: .xlsx/.xlsm/.xls/.ods), [`csv`] (.csv/.tsv/.txt),
//! [`lvm`] (LabVIEW text), [`tdms`] (LabVIEW binary).

pub mod lvm;
pub mod tdms;

use std::collections::BTreeMap;

/// Which reader a log came through.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum LogFormat {
    Xlsx,
    Xls,
    Ods,
    Csv,
    Lvm,
    Tdms,
}

/// How a channel's samples are placed in time (the x axis as the file gives it).
#[derive(Debug, Clone, PartialEq)]
pub enum XAxis {
    /// No x information of its own (use the log's time column or a sample rate).
    None,
    /// x0 + i * dx (TDMS wf_start_offset/wf_increment, LVM X0/Delta_X).
    Uniform { x0: f64, dx: f64 },
    /// The values of another channel of the log (its index in `Log::channels`),
    /// e.g. an LVM X column.
    Channel(usize),
}

/// One channel (column) of a log.
#[derive(Debug, Clone, PartialEq)]
pub struct Channel {
    /// The name as the file gives it (LVM duplicates get LabVIEW's suffixes ` 1`, ` 2`).
    pub name: String,
    /// Sheet (xlsx/ods), group (TDMS) or None.
    pub group: Option<String>,
    /// The unit label as found in the file (header brackets, LVM/TDMS unit), if any.
    pub unit: Option<String>,
    /// Samples; NaN where the file has a blank.
    pub values: Vec<f64>,
    pub x: XAxis,
    /// Properties the file attaches (TDMS properties, LVM header entries).
    pub properties: BTreeMap<String, String>,
}

/// A whole log file, as read.
#[derive(Debug, Clone, PartialEq)]
pub struct Log {
    /// The file (for messages).
    pub source: String,
    pub format: LogFormat,
    pub channels: Vec<Channel>,
    /// Absolute start time if the file gives one (ISO 8601 text), kept as metadata.
    pub start_time: Option<String>,
    /// File-level properties (LVM header, TDMS root properties).
    pub properties: BTreeMap<String, String>,
    /// Things the reader noticed but could read past (truncated segment, Samples mismatch...).
    pub warnings: Vec<String>,
}
