//! A frame's time axis (s since the first sample) from a channel map: a mapped
//! time column, a sample rate, or found in the log (a `time` column, an x axis);
//! and every role column fitted to it (cut, or padded with blanks).

use std::collections::BTreeMap;

use anyhow::bail;

use super::{
    ChannelMap, ChannelSpec, Column, Role, Selector, TimeSpec, find_channel, normalise,
    resolve_unit,
};
use crate::console::Note;
use crate::log::{Log, XAxis, split_unit};
use crate::units::Unit;

/// The time (s since the first sample) from a mapped time column (seconds when it
/// gives no unit, with a note); its `start_time` property replaces the log's.
pub(super) fn time_column(
    log: &Log,
    spec: &ChannelSpec,
    notes: &mut Vec<Note>,
    start_time: &mut Option<String>,
) -> anyhow::Result<Vec<f64>> {
    let idx = find_channel(log, &spec.selector)?;
    let ch = &log.channels[idx];
    let unit = match resolve_unit(log, &Role::Time, spec, ch, notes) {
        Ok(u) => u,
        Err(_) if spec.unit.is_none() && ch.unit.is_none() => {
            notes.push(Note::warning(format!(
                "{}: time column \"{}\" gives no unit; taking seconds",
                log.source, ch.name
            )));
            Unit::S
        }
        Err(e) => return Err(e),
    };
    if let Some(st) = ch.properties.get("start_time") {
        *start_time = Some(st.clone());
    }
    Ok(relative(&ch.values, unit.to_si()))
}

/// A time found without a `[time]` table, its notes, and the start time it sets
/// (`Some` replaces the log's).
pub(super) struct AutoTime {
    pub values: Vec<f64>,
    pub notes: Vec<Note>,
    pub start_time: Option<Option<String>>,
}

/// The time of a map without a `[time]` table: the log's `time` column, else the
/// mapped channels' own x axis (`first_x`), else any channel's; `longest` is the
/// longest mapped channel (samples).
pub(super) fn auto_time(
    log: &Log,
    map_used: &str,
    first_x: Option<&XAxis>,
    longest: Option<usize>,
) -> anyhow::Result<AutoTime> {
    let named = log
        .channels
        .iter()
        .position(|c| normalise(split_unit(&c.name).0) == "time");
    if let Some(idx) = named {
        let spec = ChannelSpec {
            selector: Selector {
                group: None,
                name: log.channels[idx].name.clone(),
            },
            unit: None,
        };
        let m = ChannelMap {
            time: TimeSpec::Column(spec),
            channels: BTreeMap::new(),
            synthetic: None,
        };
        let (f, notes) = m.apply(log, map_used)?;
        return Ok(AutoTime {
            values: f.time,
            notes,
            start_time: Some(f.start_time),
        });
    }
    let x = first_x.or_else(|| {
        log.channels
            .iter()
            .map(|c| &c.x)
            .find(|x| **x != XAxis::None)
    });
    let n = longest
        .or_else(|| {
            log.channels
                .iter()
                .find(|c| c.x != XAxis::None)
                .map(|c| c.values.len())
        })
        .unwrap_or(0);
    let values = match x {
        Some(XAxis::Uniform { dx, .. }) => (0..n).map(|i| i as f64 * dx).collect(),
        Some(XAxis::Channel(i)) => relative(&log.channels[*i].values, 1.0),
        _ => bail!(
            "{}: no time: the map ({}) has no [time] table, and the log has no `time` column \
             and no x axis; add [time] column = \"...\" or sample_rate_hz = ... to a map",
            log.source,
            map_used
        ),
    };
    Ok(AutoTime {
        values,
        notes: Vec::new(),
        start_time: None,
    })
}

/// Every column cut or padded with blanks to the `n` samples of time (when it keeps
/// values), with a note for each that differs.
pub(super) fn fit_to_time(
    columns: &mut BTreeMap<Role, Column>,
    lens: &BTreeMap<Role, usize>,
    n: usize,
    log: &Log,
    with_values: bool,
    notes: &mut Vec<Note>,
) {
    for (role, c) in columns.iter_mut() {
        let len = lens[role];
        if len < n {
            notes.push(Note::warning(format!(
                "{}: channel \"{}\" ({role}) has {len} samples, time has {n}; the rest are blanks",
                log.source, c.column
            )));
        } else if len > n {
            notes.push(Note::warning(format!(
                "{}: channel \"{}\" ({role}) has {len} samples, time has {n}; the extra ones are dropped",
                log.source, c.column
            )));
        }
        if with_values {
            c.values.resize(n, f64::NAN);
        }
    }
}

/// Values times `factor`, minus the first finite one (time since the first sample).
fn relative(values: &[f64], factor: f64) -> Vec<f64> {
    let t0 = values
        .iter()
        .copied()
        .find(|v| v.is_finite())
        .unwrap_or(0.0);
    values.iter().map(|v| (v - t0) * factor).collect()
}
