//! `inspect`'s stage: what a log holds (format, sheets/groups, channels with units
//! and their roles under the channel map, samples, rate, duration, min/mean/max per
//! channel in the file's own units, blanks, gaps and flags) as a typed [`Report`]
//! (its JSON is that struct) and its text table. Statistics are in the file's units;
//! time in s.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Serialize;

use crate::log::checks::{ChannelStats, Rail, TimeCheck, channel_stats, time_check};
use crate::log::map::Frame;
use crate::log::{self, Channel, Log, LogFormat, XAxis};
use crate::units::Unit;

#[derive(Debug, Serialize)]
pub struct ChannelReport {
    pub name: String,
    pub group: Option<String>,
    /// The unit label as found in the file.
    pub unit: Option<String>,
    /// Whether loadercal converts that unit (else it is a label only).
    pub unit_known: bool,
    pub role: Option<String>,
    #[serde(flatten)]
    pub stats: ChannelStats,
}

/// A label (text) channel: how many samples hold a text, the distinct texts.
#[derive(Debug, Serialize)]
pub struct LabelReport {
    pub name: String,
    pub group: Option<String>,
    pub role: Option<String>,
    pub samples: usize,
    /// Samples that hold a text (the others are blank).
    pub filled: usize,
    pub distinct: usize,
    /// The first distinct texts (at most 5), in order of appearance.
    pub texts: Vec<String>,
}

#[derive(Debug, Serialize)]
pub struct MapReport {
    /// The map file, "header names", or None when it could not be applied.
    pub used: Option<String>,
    /// role -> the log's column.
    pub roles: BTreeMap<String, String>,
    /// Why the map could not be applied (inspect goes on without it).
    pub error: Option<String>,
}

#[derive(Debug, Serialize)]
pub struct TimeReport {
    /// Where time came from.
    pub source: String,
    #[serde(flatten)]
    pub check: TimeCheck,
}

#[derive(Debug, Serialize)]
pub struct Report {
    pub source: String,
    pub format: LogFormat,
    pub groups: Vec<String>,
    pub start_time: Option<String>,
    pub map: MapReport,
    pub time: Option<TimeReport>,
    pub channels: Vec<ChannelReport>,
    /// Text columns, kept as labels (not numbers).
    pub labels: Vec<LabelReport>,
    pub flags: Vec<String>,
    pub warnings: Vec<String>,
    pub properties: BTreeMap<String, String>,
}

/// What `data` (read from `path`) holds, with the roles under `map` (else the map
/// found beside the log, else the header names). An explicit map that does not apply
/// is an error; a map found by name that does not apply is reported and left out.
pub fn inspect(data: &Log, path: &Path, map: Option<&Path>) -> anyhow::Result<Report> {
    let mut warnings = reader_warnings(data);
    let (frame, map_report) = map_report(data, path, map, &mut warnings)?;
    // Roles per channel: match the frame's columns back to the log's channels.
    let role_of = |name: &str| -> Option<String> {
        frame.as_ref()?;
        let names: Vec<&str> = map_report
            .roles
            .iter()
            .filter(|(_, col)| **col == name)
            .map(|(r, _)| r.as_str())
            .collect();
        (!names.is_empty()).then(|| names.join(", "))
    };
    let labels = label_reports(data, role_of);
    let mut flags = Vec::new();
    // The time check (a median of the steps) beside the channels' statistics.
    let (channels, time) = rayon::join(
        || channel_reports(data, &role_of, &mut flags),
        || time_report(data, frame.as_ref()),
    );
    if let Some(t) = &time {
        time_flags(data, t, &mut flags);
    }
    let mut groups: Vec<String> = Vec::new();
    for c in &data.channels {
        if let Some(gr) = &c.group
            && !groups.contains(gr)
        {
            groups.push(gr.clone());
        }
    }
    Ok(Report {
        source: data.source.clone(),
        format: data.format,
        groups,
        start_time: data
            .start_time
            .clone()
            .or_else(|| frame.as_ref().and_then(|f| f.start_time.clone())),
        map: map_report,
        time,
        channels,
        labels,
        flags,
        warnings,
        properties: data.properties.clone(),
    })
}

/// The reader's warnings, each naming the log.
fn reader_warnings(data: &Log) -> Vec<String> {
    data.warnings
        .iter()
        .map(|w| {
            if w.starts_with(&data.source) {
                w.clone()
            } else {
                format!("{}: {w}", data.source)
            }
        })
        .collect()
}

/// The frame under the map and the roles table; the map's warnings go to `warnings`.
fn map_report(
    data: &Log,
    path: &Path,
    map: Option<&Path>,
    warnings: &mut Vec<String>,
) -> anyhow::Result<(Option<Frame>, MapReport)> {
    let explicit = map.is_some() || log::find_map(path, None).is_some();
    match log::roles_of(data, path, map) {
        Ok((f, notes)) => {
            warnings.extend(
                notes
                    .into_iter()
                    .filter(|n| n.level == crate::console::Level::Warning)
                    .map(|n| n.text),
            );
            let mut roles: BTreeMap<String, String> = f
                .columns
                .iter()
                .map(|(r, c)| (r.to_string(), c.column.clone()))
                .chain(
                    f.labels
                        .iter()
                        .map(|(r, c)| (r.to_string(), c.column.clone())),
                )
                .collect();
            roles.insert("time".into(), time_source_name(data, path, map));
            let m = MapReport {
                used: Some(f.map_used.clone()),
                roles,
                error: None,
            };
            Ok((Some(f), m))
        }
        Err(e) if explicit => Err(e),
        Err(e) => Ok((
            None,
            MapReport {
                used: None,
                roles: BTreeMap::new(),
                error: Some(format!("{e:#}")),
            },
        )),
    }
}

/// Every numeric channel's statistics; blanks and rails go to `flags`.
fn channel_reports(
    data: &Log,
    role_of: &impl Fn(&str) -> Option<String>,
    flags: &mut Vec<String>,
) -> Vec<ChannelReport> {
    let stats: Vec<ChannelStats> = {
        use rayon::prelude::*;
        data.channels
            .par_iter()
            .map(|c| channel_stats(&c.values))
            .collect()
    };
    let mut channels = Vec::new();
    for (c, s) in data.channels.iter().zip(stats) {
        let label = match &c.group {
            Some(gr) => format!("channel \"{gr}/{}\"", c.name),
            None => format!("channel \"{}\"", c.name),
        };
        if s.blanks > 0 {
            let first = s.first_blank.unwrap_or(0);
            flags.push(format!(
                "{label}: {} blank(s) of {}, the first at sample {first}{}",
                s.blanks,
                s.samples,
                row(c, first)
            ));
        }
        for sat in &s.saturation {
            flags.push(format!(
                "{label}: stuck at its {} {} {} for {} samples, longest run {} from sample {}{}: saturated sensor?",
                if sat.rail == Rail::Max { "maximum" } else { "minimum" },
                num(sat.value),
                c.unit.as_deref().unwrap_or(""),
                sat.samples,
                sat.longest_run,
                sat.first_sample,
                row(c, sat.first_sample)
            ));
        }
        let unit_known = c.unit.as_deref().is_some_and(|u| u.parse::<Unit>().is_ok());
        channels.push(ChannelReport {
            name: c.name.clone(),
            group: c.group.clone(),
            unit: c.unit.clone(),
            unit_known,
            role: role_of(&c.name),
            stats: s,
        });
    }
    channels
}

/// Time: the frame's, else the channels' own x axis.
fn time_report(data: &Log, frame: Option<&Frame>) -> Option<TimeReport> {
    match frame {
        Some(f) => Some(TimeReport {
            source: format!("map ({})", f.map_used),
            check: time_check(&f.time),
        }),
        None => data.channels.iter().find_map(|c| match &c.x {
            XAxis::Uniform { x0: _, dx } => Some(TimeReport {
                source: format!("x axis of \"{}\" (Delta_X {dx} s)", c.name),
                check: time_check(
                    &(0..c.values.len())
                        .map(|i| i as f64 * dx)
                        .collect::<Vec<_>>(),
                ),
            }),
            XAxis::Channel(i) => Some(TimeReport {
                source: format!("x column \"{}\"", data.channels[*i].name),
                check: time_check(&data.channels[*i].values),
            }),
            XAxis::None => None,
        }),
    }
}

/// Time going backwards and gaps, into `flags`.
fn time_flags(data: &Log, t: &TimeReport, flags: &mut Vec<String>) {
    let first_ch = data.channels.first();
    let r = |i: usize| first_ch.map(|c| row(c, i)).unwrap_or_default();
    if let Some(b) = &t.check.backwards {
        flags.push(format!(
            "time goes backwards {} time(s), the first at sample {}{}: t = {} s, a step of {} s",
            b.count,
            b.first_sample,
            r(b.first_sample),
            num(b.first_t_s),
            num(b.worst_step_s)
        ));
    }
    if let Some(gp) = &t.check.gaps {
        flags.push(format!(
            "time has {} gap(s) longer than 3 sample periods of {} s, the first at sample {}{}: t = {} s; the longest {} s",
            gp.count,
            num(t.check.period_s.unwrap_or(f64::NAN)),
            gp.first_sample,
            r(gp.first_sample),
            num(gp.first_t_s),
            num(gp.worst_step_s)
        ));
    }
}

/// The file row of sample `i` of a channel, where the reader knows it.
fn row(ch: &Channel, i: usize) -> String {
    match ch
        .properties
        .get("first_row")
        .and_then(|r| r.parse::<usize>().ok())
    {
        Some(r) => format!(" (row {})", r + i),
        None => String::new(),
    }
}

/// The log's label channels with their roles (`role_of` a column name).
fn label_reports(data: &Log, role_of: impl Fn(&str) -> Option<String>) -> Vec<LabelReport> {
    (data.labels.iter())
        .map(|c| LabelReport {
            name: c.name.clone(),
            group: c.group.clone(),
            role: role_of(&c.name),
            samples: c.labels.len(),
            filled: c.labels.filled(),
            distinct: c.labels.texts.len(),
            texts: c.labels.texts.iter().take(5).cloned().collect(),
        })
        .collect()
}

/// Where the map takes time from, for the roles table.
fn time_source_name(data: &Log, path: &Path, map: Option<&Path>) -> String {
    let m = match log::find_map(path, map) {
        Some(p) => log::ChannelMap::load(&p).ok(),
        None => Some(log::ChannelMap::from_headers(data).0),
    };
    match m.map(|m| m.time) {
        Some(log::map::TimeSpec::Column(s)) => s.selector.name,
        Some(log::map::TimeSpec::SampleRate(hz)) => format!("(sample rate {hz} Hz)"),
        _ => "(x axis)".into(),
    }
}

/// A number with up to 6 significant digits.
pub fn num(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    if v == 0.0 {
        return "0".into();
    }
    if v != 0.0 && (v.abs() >= 1e7 || v.abs() < 1e-4) {
        return format!("{v:.5e}");
    }
    let digits = (6 - (v.abs().log10().floor() as i32 + 1)).clamp(0, 10) as usize;
    let s = format!("{v:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// The report as text: a header, the channel table, the label channels, the flags.
pub fn text(r: &Report) -> String {
    let mut out = String::new();
    out.push_str(&format!(
        "log: {} ({})\n",
        r.source,
        format!("{:?}", r.format).to_lowercase()
    ));
    if !r.groups.is_empty() {
        let g: Vec<String> = r.groups.iter().map(|g| format!("\"{g}\"")).collect();
        out.push_str(&format!("sheets/groups: {}\n", g.join(", ")));
    }
    if let Some(st) = &r.start_time {
        out.push_str(&format!("start time: {st}\n"));
    }
    match (&r.map.used, &r.map.error) {
        (Some(u), _) => out.push_str(&format!("map: {u}\n")),
        (None, Some(e)) => out.push_str(&format!("map: none ({e})\n")),
        _ => {}
    }
    match &r.time {
        Some(t) => {
            let c = &t.check;
            out.push_str(&format!(
                "time: {} samples, rate {} Hz (period {} s), duration {} s, from {}\n",
                c.samples,
                c.rate_hz.map_or("-".into(), num),
                c.period_s.map_or("-".into(), num),
                c.duration_s.map_or("-".into(), num),
                t.source
            ));
        }
        None => out.push_str("time: none found (give [time] in a channel map)\n"),
    }
    let head = [
        "channel", "group", "unit", "role", "samples", "blanks", "min", "mean", "max",
    ];
    let mut rows: Vec<[String; 9]> = Vec::new();
    for c in &r.channels {
        let opt = |v: Option<f64>| v.map_or("-".to_string(), num);
        let unit = match &c.unit {
            Some(u) if c.unit_known => u.clone(),
            Some(u) => format!("{u} (label)"),
            None => "-".into(),
        };
        rows.push([
            c.name.clone(),
            c.group.clone().unwrap_or_else(|| "-".into()),
            unit,
            c.role.clone().unwrap_or_else(|| "-".into()),
            c.stats.samples.to_string(),
            c.stats.blanks.to_string(),
            opt(c.stats.min),
            opt(c.stats.mean),
            opt(c.stats.max),
        ]);
    }
    let show_group = !r.groups.is_empty();
    let mut w = head.map(|h| h.chars().count());
    for row in &rows {
        for (k, cell) in row.iter().enumerate() {
            w[k] = w[k].max(cell.chars().count());
        }
    }
    let line = |cells: &[String; 9]| -> String {
        let mut s = String::from(" ");
        for (k, cell) in cells.iter().enumerate() {
            if k == 1 && !show_group {
                continue;
            }
            let pad = w[k] - cell.chars().count();
            if k >= 4 {
                s.push_str(&format!(" {}{cell}", " ".repeat(pad)));
            } else {
                s.push_str(&format!(" {cell}{}", " ".repeat(pad)));
            }
        }
        s.trim_end().to_string() + "\n"
    };
    out.push_str(&format!("channels: {}\n", r.channels.len()));
    out.push_str(&line(&head.map(String::from)));
    for row in &rows {
        out.push_str(&line(row));
    }
    if !r.labels.is_empty() {
        out.push_str(&format!("labels (text channels): {}\n", r.labels.len()));
    }
    for l in &r.labels {
        let texts: Vec<String> = l.texts.iter().map(|t| crate::input::quote(t)).collect();
        out.push_str(&format!(
            "  {}{}: {} of {} samples hold a text, {} distinct: {}{}{}\n",
            l.group.as_ref().map_or(String::new(), |g| format!("{g}/")),
            l.name,
            l.filled,
            l.samples,
            l.distinct,
            texts.join(", "),
            if l.distinct > texts.len() {
                ", ..."
            } else {
                ""
            },
            l.role
                .as_ref()
                .map_or(String::new(), |r| format!(" (role {r})"))
        ));
    }
    if r.flags.is_empty() {
        out.push_str("flags: none\n");
    } else {
        out.push_str(&format!("flags: {}\n", r.flags.len()));
        for f in &r.flags {
            out.push_str(&format!("  - {f}\n"));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::num;

    #[test]
    fn numbers_keep_six_significant_digits() {
        assert_eq!(num(12.345678), "12.3457");
        assert_eq!(num(100.0), "100");
        assert_eq!(num(0.0), "0");
        assert_eq!(num(0.05), "0.05");
        assert_eq!(num(-0.5), "-0.5");
        assert_eq!(num(1.5e-6), "1.50000e-6");
    }
}
