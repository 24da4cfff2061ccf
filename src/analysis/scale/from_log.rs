//! The payload a scale-test log shows: the CoG-independent estimate (docs/model.md
//! §17) through the payload pipeline ([`crate::analysis::weighing`]), every still
//! window off the ground weighed as its own carry (the empty bucket's too); the
//! longest one is the log's payload (kg), with its standard uncertainty
//! `payload_u_kg` (k = 1) and budget.

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::{Context, bail};
use serde::Serialize;

use crate::analysis::carry::Budget;
use crate::analysis::payload::Settings;
use crate::analysis::weighing::{self, Analysis};
use crate::calibrate::samples::Samples;
use crate::console::Note;
use crate::machine::Machine;
use crate::model::{ModelKind, Options};

/// A payload estimated from a log: a mass (kg) with its standard uncertainty (k = 1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LogEstimate {
    pub kg: f64,
    pub u_kg: f64,
    pub budget: Option<Budget>,
    /// The load's horizontal offset from P (m); None when m < 3 u.
    pub load_dx_m: Option<f64>,
    /// The carry window weighed (s).
    pub start_s: f64,
    pub end_s: f64,
}

/// What is done with each log read, its samples and their analysis (e.g. a check
/// plot drawn); the row index of the table, the log as the table names it.
pub type OnLog<'a> = dyn FnMut(usize, &str, &Samples, &Analysis) -> anyhow::Result<()> + 'a;

/// The log's payload and the notes for stderr (the reader's, and which window);
/// `on_log` sees the samples and their analysis first (row `row`, the log `name`).
pub fn estimate(
    path: &Path,
    m: &Machine,
    kind: ModelKind,
    opts: Options,
    calibration: Option<&Path>,
    st: &Settings,
    (row, name, on_log): (usize, &str, &mut OnLog<'_>),
) -> anyhow::Result<(LogEstimate, Vec<Note>)> {
    let (samples, mut notes) =
        crate::calibrate::samples::load_samples(path, None, calibration, m, false)?;
    let a = weighing::analyse(m, kind, opts, &samples, st, f64::NEG_INFINITY)?;
    on_log(row, name, &samples, &a)?;
    let c = match a.cycles.as_slice() {
        [] => {
            let why: Vec<&str> = a
                .rejected
                .iter()
                .filter_map(|c| c.rejected.map(|r| r.name()))
                .collect();
            bail!(
                "no carry window: {} steady windows, {} of them off the ground (L1ex >= {} m) and out of contact{}; the payload is read in a still window after the bucket leaves the pile",
                a.windows.len(),
                a.carry_windows,
                st.min_l1ex_m,
                if why.is_empty() {
                    String::new()
                } else {
                    format!(", rejected: {}", why.join(", "))
                }
            )
        }
        [c] => c,
        cs => {
            // The longest still window: a short hold in the pile reads its push as
            // a load (at one pose a push and a load give the same two forces).
            let c = cs
                .iter()
                .max_by_key(|c| c.samples)
                .expect("two or more cycles");
            notes.push(Note::warning(format!(
                "{}: {} carry windows; the scale test uses the longest ({:.2}-{:.2} s)",
                path.display(),
                cs.len(),
                c.start_s,
                c.end_s
            )));
            c
        }
    };
    let est = LogEstimate {
        kg: c.payload_kg,
        u_kg: c.uncertainty.total_kg,
        budget: Some(c.payload_budget),
        load_dx_m: c.load_dx_m,
        start_s: c.start_s,
        end_s: c.end_s,
    };
    Ok((est, notes))
}

/// The payload of every row of `t` that names a log (relative to the folder of the
/// table file `table`), by row index, and the notes for stderr; the logs weighed
/// with `model` and the bundled payload settings; `on_log` sees each log's samples
/// and analysis.
pub fn estimate_rows(
    t: &super::Table,
    table: &Path,
    m: &Machine,
    model: super::export::LogModel,
    calibration: Option<&Path>,
    on_log: &mut OnLog<'_>,
) -> anyhow::Result<(BTreeMap<usize, LogEstimate>, Vec<Note>)> {
    let dir = table.parent().unwrap_or(Path::new(""));
    let st = crate::analysis::payload::Defaults::bundled().payload;
    let mut logs = BTreeMap::new();
    let mut notes = Vec::new();
    for (i, r) in t.rows.iter().enumerate() {
        let Some(log) = &r.log else { continue };
        let (kind, opts) = (model.model, model.options());
        let (est, n) = estimate(
            &dir.join(log),
            m,
            kind,
            opts,
            calibration,
            &st,
            (i, log, on_log),
        )
        .with_context(|| format!("{}: {} (test \"{}\"): log {log}", t.source, r.at, r.test))?;
        notes.extend(n);
        logs.insert(i, est);
    }
    Ok((logs, notes))
}
