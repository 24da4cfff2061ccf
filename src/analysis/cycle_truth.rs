//! The loading cycles of a SYNTHETIC log against the truth synth wrote beside it
//! (`<stem>.truth.toml`, [`LoadingTruth`]): per truth cycle its mass, the payload
//! weighed, the error in kg and in % of the reading, and whether the truth lies
//! within 2 u of it (u the payload's standard uncertainty, k = 1; docs/model.md §17).
//!
//! The truth comes from the file alone, never from the estimator. A truth cycle is
//! matched by time: the weighed cycle whose carry window overlaps the truth's carry,
//! else a rejected cycle whose loaded stretch (to its dump) overlaps it (listed with
//! its reason), else "not found". Units: kg, m, s; error = payload - truth, its
//! percentage of the reading (the payload weighed).

use serde::Serialize;

use crate::analysis::carry::LoadingCycle;
use crate::analysis::payload::Cycle;
use crate::synth::cycles::{CycleTruth, LoadingTruth};

/// The truth synth writes beside a loading log (`<stem>.truth.toml`), if there is
/// one, with its path as written; one that does not read as a loading truth is named
/// in a warning and left out.
pub fn beside(log: &std::path::Path) -> Option<(String, LoadingTruth)> {
    let stem = log.file_stem()?.to_string_lossy().into_owned();
    let path = log.with_file_name(format!("{stem}.truth.toml"));
    let text = std::fs::read_to_string(&path).ok()?;
    match toml::from_str::<LoadingTruth>(&text) {
        Ok(t) => Some((path.display().to_string(), t)),
        Err(e) => {
            crate::console::warn(format!(
                "{}: not a loading-log truth, no truth table: {}",
                path.display(),
                e.message()
            ));
            None
        }
    }
}

/// One truth cycle against what was weighed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TruthRow {
    pub cycle: usize,
    pub truth_kg: f64,
    pub payload_kg: Option<f64>,
    pub error_kg: Option<f64>,
    /// 100 (payload - truth) / payload.
    pub error_pct_of_reading: Option<f64>,
    pub payload_u_kg: Option<f64>,
    /// |error| <= 2 u (k = 1): the truth within the payload's expanded uncertainty.
    pub within_2u: Option<bool>,
    pub truth_load_dx_m: f64,
    pub load_dx_m: Option<f64>,
    /// `weighed`, the rejection reason (`too_short`, ...), or `not_found`.
    pub status: String,
}

/// The table and its counts.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TruthCheck {
    pub note: &'static str,
    /// The truth file (as given).
    pub file: String,
    pub cycles: usize,
    pub weighed: usize,
    pub within_2u: usize,
    /// Weighed cycles that match no truth cycle (a false cycle).
    pub unmatched_weighed: usize,
    pub rows: Vec<TruthRow>,
}

fn overlaps(a0: f64, a1: f64, t: &CycleTruth) -> bool {
    a0 < t.carry_end_s && a1 > t.carry_start_s
}

/// The cycles weighed (`weighed`) and rejected (`rejected`) against `truth`.
pub fn check(
    file: &str,
    truth: &LoadingTruth,
    weighed: &[Cycle],
    rejected: &[LoadingCycle],
) -> TruthCheck {
    let mut used = vec![false; weighed.len()];
    let rows: Vec<TruthRow> = truth
        .cycles
        .iter()
        .map(|t| {
            let hit = weighed
                .iter()
                .enumerate()
                .find(|(k, c)| !used[*k] && overlaps(c.start_s, c.end_s, t));
            let Some((k, c)) = hit else {
                let why = rejected
                    .iter()
                    .find(|r| overlaps(r.loaded_start_s, r.dump_s.unwrap_or(r.loaded_end_s), t))
                    .and_then(|r| r.rejected)
                    .map_or("not_found", |r| r.name());
                return TruthRow {
                    cycle: t.cycle,
                    truth_kg: t.mass_kg,
                    payload_kg: None,
                    error_kg: None,
                    error_pct_of_reading: None,
                    payload_u_kg: None,
                    within_2u: None,
                    truth_load_dx_m: t.load_dx_m,
                    load_dx_m: None,
                    status: why.to_string(),
                };
            };
            used[k] = true;
            let e = c.payload_kg - t.mass_kg;
            let u = c.uncertainty.total_kg;
            TruthRow {
                cycle: t.cycle,
                truth_kg: t.mass_kg,
                payload_kg: Some(c.payload_kg),
                error_kg: Some(e),
                error_pct_of_reading: (c.payload_kg != 0.0).then(|| 100.0 * e / c.payload_kg),
                payload_u_kg: Some(u),
                within_2u: Some(e.abs() <= 2.0 * u),
                truth_load_dx_m: t.load_dx_m,
                load_dx_m: c.load_dx_m,
                status: "weighed".into(),
            }
        })
        .collect();
    TruthCheck {
        note: "SYNTHETIC: the truth synth wrote for this log, not a measurement",
        file: file.to_string(),
        cycles: rows.len(),
        weighed: rows.iter().filter(|r| r.payload_kg.is_some()).count(),
        within_2u: rows.iter().filter(|r| r.within_2u == Some(true)).count(),
        unmatched_weighed: used.iter().filter(|u| !**u).count(),
        rows,
    }
}
