//! Log ingest: every file a LabVIEW lab writes, read into one columnar [`Log`]
//! (values as f64, NaN for blanks, units as found in the file), then mapped by a
//! channel map onto roles in SI units ([`map`]).
//!
//! Text columns (an `Event` column of `dump, fast`) are label channels
//! ([`labels`]), kept beside the numeric ones.
//!
//! Readers: [`xlsx`] (calamine: .xlsx/.xlsm/.xls/.ods), [`csv`] (.csv/.tsv/.txt),
//! [`lvm`] (LabVIEW text), [`tdms`] (LabVIEW binary).

pub mod checks;
pub mod csv;
pub mod draft;
pub mod inspect;
pub mod labels;
pub(crate) mod layout;
pub mod lvm;
pub mod map;
pub mod synthetic;
pub mod table;
pub mod tdms;
pub mod xlsx;
pub mod zip_limits;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::bail;

use crate::console::Note;

pub use labels::{LabelChannel, LabelColumn, Labels};
pub use map::{ChannelMap, Column, Frame, Role};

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
    /// Text columns (an `Event` column), kept as labels beside the numeric channels.
    pub labels: Vec<LabelChannel>,
    /// Absolute start time if the file gives one (ISO 8601 text), kept as metadata.
    pub start_time: Option<String>,
    /// File-level properties (LVM header, TDMS root properties).
    pub properties: BTreeMap<String, String>,
    /// Things the reader noticed but could read past (truncated segment, Samples mismatch...).
    pub warnings: Vec<String>,
}

/// At most `max` characters of `text` from a file, for a one-line message: control
/// characters escaped, `...` after a cut (the readers' cells and names).
pub(crate) fn excerpt(text: &str, max: usize) -> String {
    let mut out: String = text
        .chars()
        .take(max)
        .flat_map(|c| {
            let esc: Vec<char> = if c.is_control() {
                c.escape_default().collect()
            } else {
                vec![c]
            };
            esc
        })
        .collect();
    if text.chars().count() > max {
        out.push_str("...");
    }
    out
}

/// How to read a log. Construct with `ReadOptions { sheet, ..Default::default() }`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ReadOptions {
    /// Only this sheet (spreadsheets) or group (TDMS); None: every one.
    pub sheet: Option<String>,
    /// CSV: the field delimiter; None: detected.
    pub delimiter: Option<u8>,
    /// CSV: whether the file has a header row; None: detected.
    pub header: Option<bool>,
}

/// The extensions `read` knows, for messages.
pub const EXTENSIONS: &str = ".xlsx, .xlsm, .xls, .ods, .csv, .tsv, .txt, .lvm or .tdms";

/// Reads a log, choosing the reader by the file's extension.
pub fn read(path: &Path, opts: &ReadOptions) -> anyhow::Result<Log> {
    let source = path.display().to_string();
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    let format = match ext.as_str() {
        "xlsx" | "xlsm" => LogFormat::Xlsx,
        "xls" => LogFormat::Xls,
        "ods" => LogFormat::Ods,
        "csv" | "tsv" | "txt" => LogFormat::Csv,
        "lvm" => LogFormat::Lvm,
        "tdms" => LogFormat::Tdms,
        "" => bail!(
            "{source}: no file extension, so the log format is unknown (expected {EXTENSIONS})"
        ),
        other => bail!("{source}: unknown log format `.{other}` (expected {EXTENSIONS})"),
    };
    if let Some(sheet) = &opts.sheet
        && format == LogFormat::Csv
    {
        bail!(
            "{source}: --sheet {}: a text log has no sheets or groups (only spreadsheets and TDMS files do); leave --sheet out",
            crate::input::quote(sheet)
        );
    }
    let mut log = if matches!(format, LogFormat::Xlsx | LogFormat::Xls | LogFormat::Ods) {
        // Spreadsheets are read from the file (zip members are inflated as needed).
        let (mut file, len) = crate::input::open(path, "the log", crate::input::MAX_LOG_BYTES)?;
        if len == 0 {
            bail!("{source}: the file is empty");
        }
        if format != LogFormat::Xls {
            zip_limits::check(std::io::BufReader::new(&file), &source)?;
            use std::io::Seek;
            file.rewind()
                .map_err(|e| anyhow::anyhow!("cannot read the log '{source}': {e}"))?;
        }
        xlsx::read_from(std::io::BufReader::new(file), &source, format, opts)?
    } else {
        let bytes = crate::input::read(path, "the log", crate::input::MAX_LOG_BYTES)?;
        read_bytes(&bytes, &source, format, opts)?
    };
    if let Some(sheet) = &opts.sheet
        && matches!(format, LogFormat::Lvm | LogFormat::Tdms)
    {
        select_group(&mut log, sheet)?;
    }
    if matches!(format, LogFormat::Xlsx | LogFormat::Xls | LogFormat::Ods) {
        not_numbers_to_blanks(&mut log);
    }
    Ok(log)
}

/// The bits of a NaN the text readers give a sample written as `NaN` (a blank is
/// `f64::NAN`), so that [`not_numbers_to_blanks`] can count them.
const NAN_SAMPLE_BITS: u64 = 0x7FF8_0000_0000_4E41;

/// A parsed number, with a NaN marked as a NaN sample (written `NaN`, not blank).
#[inline]
pub(crate) fn mark_nan(v: f64) -> f64 {
    if v.is_nan() {
        f64::from_bits(NAN_SAMPLE_BITS)
    } else {
        v
    }
}

/// Samples of +-inf (an overflowed logger, `inf` in a text log) and of NaN (`NaN`
/// written in a text log or a spreadsheet cell, any NaN in a TDMS file, which has
/// no blanks) become blanks, counted in a warning per channel.
fn not_numbers_to_blanks(log: &mut Log) {
    use rayon::prelude::*;
    let tdms = log.format == LogFormat::Tdms;
    let counts: Vec<(usize, usize)> = log
        .channels
        .par_iter_mut()
        .map(|ch| {
            let (mut inf, mut nan) = (0usize, 0usize);
            for v in &mut ch.values {
                let marked = v.to_bits() == NAN_SAMPLE_BITS || (tdms && v.is_nan());
                if v.is_infinite() || marked {
                    inf += usize::from(v.is_infinite());
                    nan += usize::from(marked);
                    *v = f64::NAN;
                }
            }
            (inf, nan)
        })
        .collect();
    for (ch, (inf, nan)) in log.channels.iter().zip(counts) {
        for (n, what) in [(inf, "infinite"), (nan, "NaN (not-a-number)")] {
            if n > 0 {
                log.warnings.push(format!(
                    "{}: channel \"{}\": {n} {what} value(s) read as blanks",
                    log.source, ch.name
                ));
            }
        }
    }
}

/// Reads a log held in memory (`source` names it in messages).
pub fn read_bytes(
    bytes: &[u8],
    source: &str,
    format: LogFormat,
    opts: &ReadOptions,
) -> anyhow::Result<Log> {
    if bytes.is_empty() {
        bail!("{source}: the file is empty");
    }
    let zip = bytes.starts_with(b"PK\x03\x04");
    let ole = bytes.starts_with(&[0xD0, 0xCF, 0x11, 0xE0]);
    let tdms = bytes.starts_with(b"TDSm");
    let looks = if zip {
        Some("a zip container (xlsx/ods)")
    } else if ole {
        Some("an old Excel (.xls) file")
    } else if tdms {
        Some("a TDMS file")
    } else {
        None
    };
    match format {
        LogFormat::Csv | LogFormat::Lvm if looks.is_some() => {
            bail!(
                "{source}: this is {}, not a text log; check the file extension",
                looks.unwrap_or_default()
            )
        }
        LogFormat::Tdms if !tdms && (zip || ole) => {
            bail!(
                "{source}: this is {}, not a TDMS file; check the file extension",
                looks.unwrap_or_default()
            )
        }
        _ => {}
    }
    let mut log = match format {
        LogFormat::Xlsx | LogFormat::Xls | LogFormat::Ods => {
            xlsx::read(bytes, source, format, opts)
        }
        LogFormat::Csv => csv::read(bytes, source, opts),
        LogFormat::Lvm => read_lvm(bytes, source),
        LogFormat::Tdms => read_tdms(bytes, source),
    }?;
    not_numbers_to_blanks(&mut log);
    Ok(log)
}

fn read_lvm(bytes: &[u8], source: &str) -> anyhow::Result<Log> {
    lvm::read_lvm(bytes, source).map_err(|e| with_source(source, e))
}

fn read_tdms(bytes: &[u8], source: &str) -> anyhow::Result<Log> {
    tdms::read_tdms(bytes, source).map_err(|e| with_source(source, e))
}

/// Prefixes a reader's error with the file unless it names it already.
fn with_source(source: &str, err: impl std::fmt::Display) -> anyhow::Error {
    let msg = err.to_string();
    if msg.starts_with(source) {
        anyhow::anyhow!(msg)
    } else {
        anyhow::anyhow!("{source}: {msg}")
    }
}

/// Keeps only the channels of one group (TDMS group, sheet).
fn select_group(log: &mut Log, group: &str) -> anyhow::Result<()> {
    let groups: Vec<String> =
        log.channels
            .iter()
            .filter_map(|c| c.group.clone())
            .fold(Vec::new(), |mut v, g| {
                if !v.contains(&g) {
                    v.push(g);
                }
                v
            });
    if !groups.iter().any(|g| g == group) {
        bail!(
            "{}: no group \"{group}\" (the log has: {})",
            log.source,
            if groups.is_empty() {
                "no groups".to_string()
            } else {
                groups
                    .iter()
                    .map(|g| format!("\"{g}\""))
                    .collect::<Vec<_>>()
                    .join(", ")
            }
        );
    }
    log.channels.retain(|c| c.group.as_deref() == Some(group));
    Ok(())
}

/// Splits a header into its name and bracketed unit: `Lift Piston [bar]` and
/// `Lift Piston (bar)` give (`Lift Piston`, Some(`bar`)). Parentheses count as a
/// unit only when short (at most 10 characters), so `Pressure (absolute sensor)` stays whole.
pub fn split_unit(header: &str) -> (&str, Option<&str>) {
    let h = header.trim();
    for (open, close, max) in [('[', ']', usize::MAX), ('(', ')', 10)] {
        if h.ends_with(close)
            && let Some(i) = h.rfind(open)
        {
            let unit = h[i + 1..h.len() - 1].trim();
            let name = h[..i].trim_end();
            if !name.is_empty() && unit.chars().count() <= max {
                return (name, Some(unit));
            }
        }
    }
    (h, None)
}

/// Makes duplicate column names distinct, in one pass: the second `P [bar]` becomes
/// `P 1 [bar]`, the third `P 2 [bar]` (LabVIEW's suffixes, put before the unit so
/// that the unit stays readable), skipping names the file already uses.
pub fn unique_names(names: &mut [String]) {
    use std::collections::{HashMap, HashSet};
    let mut taken: HashSet<String> = names.iter().cloned().collect();
    let mut seen: HashMap<String, usize> = HashMap::new();
    for k in 0..names.len() {
        let count = seen.entry(names[k].clone()).or_insert(0);
        *count += 1;
        if *count == 1 {
            continue;
        }
        let (base, unit) = split_unit(&names[k]);
        let (base, unit) = (base.to_string(), unit.map(str::to_string));
        let mut i = *count - 1;
        let name = loop {
            let candidate = match &unit {
                Some(u) => format!("{base} {i} [{u}]"),
                None => format!("{base} {i}"),
            };
            if !taken.contains(&candidate) {
                break candidate;
            }
            i += 1;
        };
        *count = i + 1;
        taken.insert(name.clone());
        names[k] = name;
    }
}

/// A log seen through a channel map, with the notes (which map, warnings) for stderr.
///
/// The map is `map` if given, else `<log stem>.map.toml` beside the log, else
/// `channels.toml` beside the log, else header names matching role names.
pub fn load_frame(
    log: &Path,
    map: Option<&Path>,
    opts: &ReadOptions,
) -> anyhow::Result<(Frame, Vec<Note>)> {
    let data = read(log, opts)?;
    let mut notes: Vec<Note> = data
        .warnings
        .iter()
        .map(|w| Note::warning(with_source(&data.source, w).to_string()))
        .collect();
    let (frame, more) = frame_of(&data, log, map)?;
    notes.extend(more);
    Ok((frame, notes))
}

/// The map file that applies to a log (see [`load_frame`]); None: header names.
pub fn find_map(log: &Path, map: Option<&Path>) -> Option<PathBuf> {
    if let Some(m) = map {
        return Some(m.to_path_buf());
    }
    let dir = log.parent().unwrap_or(Path::new(""));
    let stem = log
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    [
        dir.join(format!("{stem}.map.toml")),
        dir.join("channels.toml"),
    ]
    .into_iter()
    .find(|p| p.is_file())
}

/// Applies the map that applies to `path` (see [`load_frame`]) to an already read log.
pub fn frame_of(data: &Log, path: &Path, map: Option<&Path>) -> anyhow::Result<(Frame, Vec<Note>)> {
    frame_with(data, path, map, true)
}

/// Like [`frame_of`], with every check, but the role columns hold no values (see
/// [`ChannelMap::apply_roles`]).
pub fn roles_of(data: &Log, path: &Path, map: Option<&Path>) -> anyhow::Result<(Frame, Vec<Note>)> {
    frame_with(data, path, map, false)
}

fn frame_with(
    data: &Log,
    path: &Path,
    map: Option<&Path>,
    with_values: bool,
) -> anyhow::Result<(Frame, Vec<Note>)> {
    let mut notes = Vec::new();
    let (map, used) = match find_map(path, map) {
        Some(p) => {
            let m = ChannelMap::load(&p)?;
            notes.push(Note::info(format!("using the channel map {}", p.display())));
            (m, p.display().to_string())
        }
        None => {
            let (m, n) = ChannelMap::from_headers(data);
            notes.push(Note::info(format!(
                "no channel map for {} (no --map, {}.map.toml or channels.toml beside it): matching header names to roles",
                data.source,
                path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default()
            )));
            notes.extend(n);
            (m, "header names".to_string())
        }
    };
    let (frame, n) = if with_values {
        map.apply(data, &used)?
    } else {
        map.apply_roles(data, &used)?
    };
    notes.extend(n);
    Ok((frame, notes))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn units_in_headers_split_off() {
        assert_eq!(
            split_unit("Lift Piston [bar]"),
            ("Lift Piston", Some("bar"))
        );
        assert_eq!(
            split_unit(" Lift Piston (bar) "),
            ("Lift Piston", Some("bar"))
        );
        assert_eq!(
            split_unit("Pressure (absolute sensor)"),
            ("Pressure (absolute sensor)", None)
        );
        assert_eq!(split_unit("Time"), ("Time", None));
        assert_eq!(split_unit("[bar]"), ("[bar]", None));
    }

    #[test]
    fn duplicate_names_get_distinct_suffixes_before_their_unit() {
        // Three `P [bar]` and a file that already has a `P 1 [bar]`.
        let mut names: Vec<String> = ["P [bar]", "P [bar]", "P 1 [bar]", "P [bar]", "T", "T"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        unique_names(&mut names);
        assert_eq!(
            names,
            ["P [bar]", "P 2 [bar]", "P 1 [bar]", "P 3 [bar]", "T", "T 1"]
        );
        for n in &names[..4] {
            assert_eq!(split_unit(n).1, Some("bar"), "{n}");
        }
    }
}
