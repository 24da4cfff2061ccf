//! `loadercal inspect`: what a log holds: format, sheets/groups, channels with
//! units and their roles under the channel map, samples, rate, duration,
//! min/mean/max per channel in the file's own units, blanks, gaps and flags.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use serde::Serialize;

use crate::cli::Global;
use crate::log::checks::{ChannelStats, Rail, TimeCheck, channel_stats, time_check};
use crate::log::{self, Log, LogFormat, ReadOptions, XAxis};
use crate::output::{Format, print_stdout, to_json};
use crate::units::Unit;

/// The log a command reads and how to read it (shared by the commands that read logs).
#[derive(Debug, Clone, clap::Args)]
pub struct LogArgs {
    /// The log: .xlsx/.xlsm/.xls/.ods, .csv/.tsv/.txt, .lvm or .tdms.
    #[arg(value_name = "LOG")]
    pub log: PathBuf,
    /// Channel map (TOML, schema 1). Default: `<log stem>.map.toml`, else
    /// `channels.toml` beside the log, else header names that are role names
    /// (`p_lift_piston [bar]`).
    #[arg(long, value_name = "MAP")]
    pub map: Option<PathBuf>,
    /// Only this sheet (spreadsheets) or group (TDMS). Default: every one.
    #[arg(long, value_name = "NAME")]
    pub sheet: Option<String>,
}

impl LogArgs {
    pub fn read_options(&self) -> ReadOptions {
        ReadOptions {
            sheet: self.sheet.clone(),
            ..Default::default()
        }
    }
}

/// What a log holds: channels, units, samples, rate, blanks, gaps, flags.
///
/// Statistics are in the units the file gives (a channel's unit label as found);
/// the roles column shows how the channel map (see --map) names them. Flags: blanks,
/// a channel stuck at its minimum or maximum (at least 1 % of the samples, in a run
/// of at least 5), time going backwards, gaps longer than 3 sample periods.
/// Exit status 0 even when there are flags; 2 when the log cannot be read.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub input: LogArgs,
    /// Output format: text (a table) or json (for scripts).
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
    /// Also write a DRAFT channel map drafted from the headers to PATH (TOML; each
    /// role takes the channel named like it, with the file's unit; check it before
    /// use). Refuses to overwrite without --force.
    #[arg(long, value_name = "PATH")]
    pub write_map: Option<PathBuf>,
    /// Overwrite the --write-map file.
    #[arg(long, requires = "write_map")]
    pub force: bool,
}

#[derive(Debug, Serialize)]
struct ChannelReport {
    name: String,
    group: Option<String>,
    /// The unit label as found in the file.
    unit: Option<String>,
    /// Whether loadercal converts that unit (else it is a label only).
    unit_known: bool,
    role: Option<String>,
    #[serde(flatten)]
    stats: ChannelStats,
}

/// A label (text) channel: how many samples hold a text, the distinct texts.
#[derive(Debug, Serialize)]
struct LabelReport {
    name: String,
    group: Option<String>,
    role: Option<String>,
    samples: usize,
    /// Samples that hold a text (the others are blank).
    filled: usize,
    distinct: usize,
    /// The first distinct texts (at most 5), in order of appearance.
    texts: Vec<String>,
}

#[derive(Debug, Serialize)]
struct MapReport {
    /// The map file, "header names", or None when it could not be applied.
    used: Option<String>,
    /// role -> the log's column.
    roles: BTreeMap<String, String>,
    /// Why the map could not be applied (inspect goes on without it).
    error: Option<String>,
}

#[derive(Debug, Serialize)]
struct TimeReport {
    /// Where time came from.
    source: String,
    #[serde(flatten)]
    check: TimeCheck,
}

#[derive(Debug, Serialize)]
struct Report {
    source: String,
    format: LogFormat,
    groups: Vec<String>,
    start_time: Option<String>,
    map: MapReport,
    time: Option<TimeReport>,
    channels: Vec<ChannelReport>,
    /// Text columns, kept as labels (not numbers).
    labels: Vec<LabelReport>,
    flags: Vec<String>,
    warnings: Vec<String>,
    properties: BTreeMap<String, String>,
}

pub fn run(args: &Args, g: &Global) -> anyhow::Result<ExitCode> {
    let data = log::read(&args.input.log, &args.input.read_options())?;
    let report = inspect(&data, &args.input.log, args.input.map.as_deref())?;
    if let Some(path) = &args.write_map {
        write_draft_map(&data, &args.input.log, path, args.force, g)?;
    }
    if !g.quiet {
        for n in &report.warnings {
            crate::message!("loadercal: {n}");
        }
    }
    match args.format {
        Format::Json => print_stdout(&to_json(&report))?,
        Format::Text => print_stdout(&text(&report))?,
    }
    Ok(ExitCode::SUCCESS)
}

/// Drafts a channel map from the headers and writes it (never over the log).
fn write_draft_map(
    data: &Log,
    log_path: &Path,
    path: &Path,
    force: bool,
    g: &Global,
) -> anyhow::Result<()> {
    let same =
        std::fs::canonicalize(path).ok() == std::fs::canonicalize(log_path).ok() && path.exists();
    if same {
        anyhow::bail!(
            "--write-map {} is the log itself; choose another file",
            path.display()
        );
    }
    let d = log::draft::draft(data);
    crate::output::write_new(path, d.to_toml(&data.source).as_bytes(), force)?;
    if !g.quiet {
        eprintln!(
            "loadercal: wrote the DRAFT channel map {} ({} roles mapped{}); check it, then pass --map {} or name it <log stem>.map.toml",
            path.display(),
            d.map.channels.len() + usize::from(!matches!(d.map.time, log::map::TimeSpec::Auto)),
            if d.missing.is_empty() {
                String::new()
            } else {
                format!(
                    ", none found for {}",
                    d.missing
                        .iter()
                        .map(|r| r.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            },
            path.display()
        );
    }
    Ok(())
}

/// The file row of sample `i` of a channel, where the reader knows it.
fn row(ch: &log::Channel, i: usize) -> String {
    match ch
        .properties
        .get("first_row")
        .and_then(|r| r.parse::<usize>().ok())
    {
        Some(r) => format!(" (row {})", r + i),
        None => String::new(),
    }
}

fn inspect(data: &Log, path: &Path, map: Option<&Path>) -> anyhow::Result<Report> {
    let mut warnings: Vec<String> = data
        .warnings
        .iter()
        .map(|w| {
            if w.starts_with(&data.source) {
                w.clone()
            } else {
                format!("{}: {w}", data.source)
            }
        })
        .collect();
    let explicit = map.is_some() || log::find_map(path, None).is_some();
    let (frame, map_report) = match log::roles_of(data, path, map) {
        Ok((f, notes)) => {
            warnings.extend(
                notes
                    .into_iter()
                    .filter(|n| n.starts_with("warning: "))
                    .map(|n| n["warning: ".len()..].to_string()),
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
            (Some(f), m)
        }
        Err(e) if explicit => return Err(e),
        Err(e) => (
            None,
            MapReport {
                used: None,
                roles: BTreeMap::new(),
                error: Some(format!("{e:#}")),
            },
        ),
    };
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
    let stats: Vec<ChannelStats> = {
        use rayon::prelude::*;
        data.channels
            .par_iter()
            .map(|c| channel_stats(&c.values))
            .collect()
    };
    let mut flags = Vec::new();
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
    // Time: the frame's, else the channels' own x axis.
    let time = match &frame {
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
    };
    if let Some(t) = &time {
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
fn num(v: f64) -> String {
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

fn text(r: &Report) -> String {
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
