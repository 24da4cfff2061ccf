//! LabVIEW .lvm text reader (Writer_Version 2 "LabVIEW Measurement" files).
//!
//! An LVM file is a file header (`LabVIEW Measurement` ... `***End_of_Header***`),
//! then one or more segments: a segment header (`Channels`, `Samples`, `Date`, `Time`,
//! `Y_Unit_Label`, `X_Dimension`, `X0`, `Delta_X`, ... `***End_of_Header***`), a name
//! row and data rows. Cell `j` of a segment-header line belongs to data column `j`
//! (column 0 holds the tag, and the X column below it).
//!
//! What the reader does with that:
//! - `X_Columns One`: one X channel (`X_Value`), every Y channel has
//!   `XAxis::Channel(x)`; `Multi`: an X column before each Y column, each Y channel
//!   points at its own X channel (`X_Value`, `X_Value 1`, ...); `No`: no X column,
//!   `XAxis::Uniform { x0: X0, dx: Delta_X }`. Where there is an X column it is trusted
//!   over `X0`/`Delta_X` and `Samples`.
//! - Segments with the same channel names are concatenated (also data blocks that
//!   follow one header, `Multi_Headings No`); segments with other names add channels.
//! - Blanks are NaN; a short row pads with NaN. The `Comment` column is text: it goes
//!   into `Log.properties["Comment"]` as `text: rows a-b, c` (0-based sample indices),
//!   and is a label channel `Comment` (`Comment 1`, ... for later blocks) sample for
//!   sample with its block's channels.
//! - Tab or comma separators (`Separator`), decimal comma (`Decimal_Separator ,`, in
//!   header values too), UTF-8 or else Windows-1252, CRLF or LF, a file without any
//!   header (data rows, perhaps after a name row).
//! - Units: `Y_Unit_Label` becomes `Channel.unit` as written (no conversion here); X
//!   channels of `X_Dimension Time` get the unit `s` (LabVIEW writes time in seconds).
//!   The file header's `Date`/`Time` (local time, no zone) become `Log.start_time`.

mod segment;

use super::{Channel, Log, LogFormat, XAxis};
use std::borrow::Cow;
use std::collections::{BTreeMap, HashMap, HashSet};

/// A reason an .lvm file cannot be read; every message names the file and line.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LvmError {
    #[error("{file}: the file is empty, expected an LVM header or data rows")]
    Empty { file: String },
    #[error(
        "{file}: line {line}, column {column} (channel \"{channel}\"): expected a number, found \"{value}\""
    )]
    NotANumber {
        file: String,
        line: usize,
        column: usize,
        channel: String,
        value: String,
    },
    #[error("{file}: line {line}: {what}")]
    Format {
        file: String,
        line: usize,
        what: String,
    },
}

/// Reads a whole .lvm file held in `bytes`; `source` names it in messages.
pub fn read_lvm(bytes: &[u8], source: &str) -> Result<Log, LvmError> {
    let text = decode(bytes);
    let text = text.strip_prefix('\u{feff}').unwrap_or(&text);
    if text.trim().is_empty() {
        return Err(LvmError::Empty {
            file: source.to_string(),
        });
    }
    Reader::new(source, text).run()
}

/// UTF-8 when valid, otherwise Windows-1252 (LabVIEW writes the system code page).
fn decode(bytes: &[u8]) -> Cow<'_, str> {
    match std::str::from_utf8(bytes) {
        Ok(s) => Cow::Borrowed(s),
        Err(_) => {
            let (text, _, _) = encoding_rs::WINDOWS_1252.decode(bytes);
            text
        }
    }
}

fn new_channel(name: String, unit: Option<String>, x: XAxis) -> Channel {
    Channel {
        name,
        group: None,
        unit,
        values: Vec::new(),
        x,
        properties: BTreeMap::new(),
    }
}

fn new_log(
    source: &str,
    channels: Vec<Channel>,
    start_time: Option<String>,
    properties: BTreeMap<String, String>,
    warnings: Vec<String>,
) -> Log {
    Log {
        source: source.to_string(),
        format: LogFormat::Lvm,
        channels,
        labels: Vec::new(),
        start_time,
        properties,
        warnings,
    }
}

const END_OF_HEADER: &str = "***End_of_Header***";
/// Segment-header tags whose cells belong to single channels.
const PER_CHANNEL_TAGS: &[&str] = &[
    "Samples",
    "Date",
    "Time",
    "Y_Unit_Label",
    "X_Dimension",
    "X0",
    "Delta_X",
];

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum XMode {
    /// `X_Columns No` (column 0 is present but empty).
    No,
    /// `X_Columns One`.
    One,
    /// `X_Columns Multi`.
    Multi,
    /// A file without header and without an `X_Value` column.
    Absent,
}

/// What one data column holds (indices into `Reader::channels`).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Col {
    Value(usize),
    Comment,
    Ignore,
}

/// Channels filled by one or more segments with the same names.
#[derive(Debug)]
struct Block {
    /// Y channel names as the name row gives them (the key for concatenation).
    key: Vec<String>,
    cols: Vec<Col>,
    /// Log channel indices of this block, X channels first as they appear.
    members: Vec<usize>,
    rows: usize,
    /// Comment text -> runs of rows (start, end inclusive).
    comments: BTreeMap<String, Vec<(usize, usize)>>,
    /// Where the block was announced (for the comment property's key).
    ordinal: usize,
    /// Data rows whose extra cells beyond the layout were ignored.
    extra_cells_line: Option<usize>,
}

/// A segment header as read, before its name row.
#[derive(Debug, Default)]
struct SegHeader {
    line: usize,
    channels: Option<usize>,
    /// tag -> cells (cell 0 is the tag itself).
    tags: Vec<(String, Vec<String>)>,
}

struct Reader<'a> {
    source: &'a str,
    lines: Vec<&'a str>,
    pos: usize,
    sep: char,
    decimal_comma: bool,
    mode: XMode,
    channels: Vec<Channel>,
    blocks: Vec<Block>,
    current: Option<usize>,
    properties: BTreeMap<String, String>,
    warnings: Vec<String>,
    start_time: Option<String>,
    /// Samples announced by the current segment header and rows read since it.
    samples_expected: Option<(usize, usize, usize)>, // (samples, header line, segment number)
    rows_since_header: usize,
    segments: usize,
    /// Channel names in use, and the next LabVIEW suffix to try for a name.
    taken: HashSet<String>,
    suffix: HashMap<String, usize>,
    /// Blocks by their Y channel names and X layout.
    block_of: HashMap<(Vec<String>, XMode), usize>,
    text_len: usize,
    cells_stored: usize,
    cells_budget: usize,
}

impl<'a> Reader<'a> {
    fn new(source: &'a str, text: &'a str) -> Self {
        let lines = text
            .split('\n')
            .map(|l| l.strip_suffix('\r').unwrap_or(l))
            .collect();
        Reader {
            source,
            lines,
            pos: 0,
            sep: '\t',
            decimal_comma: false,
            mode: XMode::One,
            channels: Vec::new(),
            blocks: Vec::new(),
            current: None,
            properties: BTreeMap::new(),
            warnings: Vec::new(),
            start_time: None,
            samples_expected: None,
            rows_since_header: 0,
            segments: 0,
            taken: HashSet::new(),
            suffix: HashMap::new(),
            block_of: HashMap::new(),
            text_len: text.len(),
            cells_stored: 0,
            cells_budget: 4 * text.len() + 1_000_000,
        }
    }

    fn format_err(&self, line: usize, what: impl Into<String>) -> LvmError {
        LvmError::Format {
            file: self.source.to_string(),
            line,
            what: what.into(),
        }
    }

    fn run(mut self) -> Result<Log, LvmError> {
        let first = self.lines[0].trim_start_matches('\u{feff}');
        if first.trim_end_matches(['\t', ',', ' ']).trim() == "LabVIEW Measurement" {
            self.read_file_header()?;
            self.read_body()?;
        } else {
            self.read_headerless()?;
        }
        self.finish_segment();
        self.finish_comments();
        let labels = self.comment_labels();
        let mut log = new_log(
            self.source,
            self.channels,
            self.start_time,
            self.properties,
            self.warnings,
        );
        log.labels = labels;
        Ok(log)
    }

    fn cells(&self, line: &'a str) -> Cells<'a> {
        Cells {
            rest: Some(line),
            sep: self.sep as u8,
        }
    }

    /// The file header, up to and including its `***End_of_Header***`.
    fn read_file_header(&mut self) -> Result<(), LvmError> {
        // The separator first: it is the character after the word `Separator`.
        let end = self.lines.iter().position(|l| l.starts_with(END_OF_HEADER));
        let Some(end) = end else {
            return Err(self.format_err(
                1,
                format!("the file header has no \"{END_OF_HEADER}\" line"),
            ));
        };
        self.sep = if self.lines[0].contains(',') && !self.lines[0].contains('\t') {
            ','
        } else {
            '\t'
        };
        for (i, l) in self.lines[..end].iter().enumerate() {
            if let Some(rest) = l.strip_prefix("Separator") {
                let value = rest.get(1..).unwrap_or("").trim_end_matches(['\t', ',']);
                self.sep = match value.trim() {
                    "Tab" => '\t',
                    "Comma" => ',',
                    other => {
                        return Err(self.format_err(
                            i + 1,
                            format!("Separator is \"{}\", expected Tab or Comma", shorten(other)),
                        ));
                    }
                };
            }
        }
        let mut date = None;
        let mut time = None;
        for i in 1..end {
            let line = self.lines[i];
            let mut cells = self.cells(line);
            let tag = cells.next().unwrap_or("").trim();
            let value = cells.next().unwrap_or("").trim();
            if tag.is_empty() {
                continue;
            }
            match tag {
                "Decimal_Separator" => {
                    self.decimal_comma = match value {
                        "." => false,
                        "," => true,
                        other => {
                            return Err(self.format_err(
                                i + 1,
                                format!(
                                    "Decimal_Separator is \"{}\", expected . or ,",
                                    shorten(other)
                                ),
                            ));
                        }
                    }
                }
                "X_Columns" => {
                    self.mode = match value {
                        "No" => XMode::No,
                        "One" => XMode::One,
                        "Multi" => XMode::Multi,
                        other => {
                            return Err(self.format_err(
                                i + 1,
                                format!(
                                    "X_Columns is \"{}\", expected No, One or Multi",
                                    shorten(other)
                                ),
                            ));
                        }
                    }
                }
                "Date" => date = Some(value.to_string()),
                "Time" => time = Some(value.to_string()),
                _ => {}
            }
            self.properties.insert(tag.to_string(), value.to_string());
        }
        if let (Some(d), Some(t)) = (&date, &time) {
            self.start_time = iso_time(d, t);
        }
        self.pos = end + 1;
        Ok(())
    }

    /// Segments after the file header.
    fn read_body(&mut self) -> Result<(), LvmError> {
        while self.pos < self.lines.len() {
            let line = self.lines[self.pos];
            if self.is_blank(line) {
                self.pos += 1;
                continue;
            }
            if self.looks_like_header(line) {
                self.finish_segment();
                let header = self.read_segment_header()?;
                self.start_segment(header)?;
            } else {
                if self.current.is_none() {
                    // Data without a segment header: lay it out from the first row.
                    self.start_segment(SegHeader {
                        line: self.pos + 1,
                        ..SegHeader::default()
                    })?;
                    continue;
                }
                if self.repeated_name_row(line) {
                    self.finish_segment();
                    self.start_segment(SegHeader {
                        line: self.pos + 1,
                        ..SegHeader::default()
                    })?;
                    continue;
                }
                self.data_row(self.pos)?;
                self.pos += 1;
            }
        }
        Ok(())
    }

    /// A name row without a segment header before it (a data block of a
    /// `Multi_Headings No` file that repeats the names).
    fn repeated_name_row(&self, line: &str) -> bool {
        let first = self.cells(line).next().unwrap_or("").trim();
        first == "X_Value"
            || self.blocks.iter().any(|b| {
                !b.key.is_empty()
                    && self
                        .cells(line)
                        .map(str::trim)
                        .any(|c| b.key.iter().any(|k| k == c))
                    && self.parse_number(first).is_none()
                    && !first.is_empty()
            })
    }

    fn is_blank(&self, line: &str) -> bool {
        // Stops at the first character that is neither a separator nor white space.
        line.chars().all(|c| c == self.sep || c.is_whitespace())
    }

    /// A line that starts a segment header: a non-numeric first cell that is not
    /// data (data rows start with a number, or with an empty cell for `X_Columns No`).
    fn looks_like_header(&self, line: &str) -> bool {
        let first = self.cells(line).next().unwrap_or("").trim();
        if first == END_OF_HEADER {
            return true;
        }
        if !self.is_tag(first) {
            return false;
        }
        // Tag lines only (blank lines aside) up to an End_of_Header line: a name
        // row or a data row on the way means this is not a header.
        for l in self.lines[self.pos..].iter().take(200) {
            if is_end_of_header(l) {
                return true;
            }
            if self.is_blank(l) {
                continue;
            }
            if !self.is_tag(self.cells(l).next().unwrap_or("").trim()) {
                return false;
            }
        }
        false
    }

    /// A first cell that can start a header line: not empty (data rows of
    /// `X_Columns No` start empty), not a number, not the name row's `X_Value`.
    fn is_tag(&self, first: &str) -> bool {
        // Data rows start with a digit, a sign or a point (cheap check first).
        !(first.is_empty()
            || first == "X_Value"
            || first.starts_with(|c: char| c.is_ascii_digit() || matches!(c, '-' | '+' | '.'))
            || self.parse_number(first).is_some())
    }

    fn read_segment_header(&mut self) -> Result<SegHeader, LvmError> {
        let mut header = SegHeader {
            line: self.pos + 1,
            ..SegHeader::default()
        };
        while self.pos < self.lines.len() {
            let line = self.lines[self.pos];
            self.pos += 1;
            if line.starts_with(END_OF_HEADER) {
                return Ok(header);
            }
            let cells: Vec<String> = self.cells(line).map(|c| c.trim().to_string()).collect();
            let tag = cells[0].clone();
            if tag.is_empty() {
                continue;
            }
            if tag == "Channels" {
                let value = cells.get(1).map(String::as_str).unwrap_or("");
                let n = value.parse::<usize>().map_err(|_| {
                    self.format_err(
                        self.pos,
                        format!(
                            "Channels is \"{}\", expected a whole number of channels",
                            shorten(value)
                        ),
                    )
                })?;
                header.channels = Some(n);
            }
            header.tags.push((tag, cells));
        }
        Err(self.format_err(
            header.line,
            format!("the segment header has no \"{END_OF_HEADER}\" line"),
        ))
    }

    /// A file of data rows only, perhaps after a name row.
    fn read_headerless(&mut self) -> Result<(), LvmError> {
        let first = self.lines[0];
        self.sep = if first.contains('\t') {
            '\t'
        } else if first.contains(',') {
            ','
        } else {
            '\t'
        };
        // Decimal comma: tab-separated numbers holding ',' but no '.'.
        if self.sep == '\t' {
            let sample: Vec<&str> = self.lines.iter().take(50).copied().collect();
            let commas = sample.iter().any(|l| l.contains(','));
            let dots = sample.iter().any(|l| l.contains('.'));
            self.decimal_comma = commas && !dots;
        }
        let names_first = first
            .split(self.sep)
            .next()
            .is_some_and(|c| c.trim() == "X_Value");
        self.mode = if names_first {
            XMode::One
        } else {
            XMode::Absent
        };
        self.read_body_from_start()
    }

    fn read_body_from_start(&mut self) -> Result<(), LvmError> {
        self.pos = 0;
        while self.pos < self.lines.len() && self.is_blank(self.lines[self.pos]) {
            self.pos += 1;
        }
        self.start_segment(SegHeader {
            line: self.pos + 1,
            ..SegHeader::default()
        })?;
        while self.pos < self.lines.len() {
            if !self.is_blank(self.lines[self.pos]) {
                self.data_row(self.pos)?;
            }
            self.pos += 1;
        }
        Ok(())
    }

    /// A number in the file's decimal convention (`Inf`, `-Inf`, `NaN` too).
    fn parse_number(&self, cell: &str) -> Option<f64> {
        parse_number(cell, self.decimal_comma)
    }
}

/// The cells of a line split at an ASCII separator (a byte loop: cells are short,
/// so this beats a memchr search per cell).
struct Cells<'a> {
    rest: Option<&'a str>,
    sep: u8,
}

impl<'a> Iterator for Cells<'a> {
    type Item = &'a str;

    fn next(&mut self) -> Option<&'a str> {
        let s = self.rest?;
        match s.bytes().position(|b| b == self.sep) {
            Some(i) => {
                // `sep` is ASCII, so i and i + 1 are character boundaries.
                self.rest = Some(&s[i + 1..]);
                Some(&s[..i])
            }
            None => {
                self.rest = None;
                Some(s)
            }
        }
    }
}

fn is_end_of_header(line: &str) -> bool {
    line.as_bytes().first() == Some(&b'*') && line.starts_with(END_OF_HEADER)
}

/// `str::trim` with a fast path for cells that start and end in a visible ASCII
/// character (nearly every number).
fn trim(cell: &str) -> &str {
    match (cell.as_bytes().first(), cell.as_bytes().last()) {
        (Some(&a), Some(&z)) if a > b' ' && a < 0x80 && z > b' ' && z < 0x80 => cell,
        _ => cell.trim(),
    }
}

/// Parses a trimmed cell; with a decimal comma, `,` stands for `.` (no allocation).
fn parse_number(cell: &str, decimal_comma: bool) -> Option<f64> {
    if decimal_comma && cell.contains(',') {
        let mut buf = [0u8; 64];
        let bytes = cell.as_bytes();
        if bytes.len() > buf.len() {
            return None;
        }
        for (d, &s) in buf.iter_mut().zip(bytes) {
            *d = if s == b',' { b'.' } else { s };
        }
        let v: f64 = std::str::from_utf8(&buf[..bytes.len()])
            .ok()?
            .parse()
            .ok()?;
        Some(crate::log::mark_nan(v))
    } else {
        cell.parse().ok().map(crate::log::mark_nan)
    }
}

/// At most 40 characters of a bad cell for a message.
/// (Control characters escaped, so the message stays one line.)
fn shorten(cell: &str) -> String {
    super::excerpt(cell, 40)
}

/// `2013/02/19` + `09:51:39,197051` -> `2013-02-19T09:51:39.197051` (at most 9
/// fraction digits); None unless the date is `yyyy/mm/dd` and the time `hh:mm:ss`.
fn iso_time(date: &str, time: &str) -> Option<String> {
    let d: Vec<&str> = date.split('/').collect();
    let ok_num = |s: &str, n: usize| s.len() == n && s.bytes().all(|b| b.is_ascii_digit());
    if d.len() != 3 || !ok_num(d[0], 4) || !ok_num(d[1], 2) || !ok_num(d[2], 2) {
        return None;
    }
    let (hms, frac) = match time.find(['.', ',']) {
        Some(i) => (&time[..i], &time[i + 1..]),
        None => (time, ""),
    };
    let t: Vec<&str> = hms.split(':').collect();
    if t.len() != 3 || !t.iter().all(|p| ok_num(p, 2)) {
        return None;
    }
    if !frac.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    let frac = &frac[..frac.len().min(9)];
    let mut s = format!("{}-{}-{}T{}:{}:{}", d[0], d[1], d[2], t[0], t[1], t[2]);
    if !frac.is_empty() {
        s.push('.');
        s.push_str(frac);
    }
    Some(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn iso_time_takes_decimal_comma_and_cuts_to_nanoseconds() {
        // short.lvm's header: Date 2013/02/19, Time 09:51:39,1970510124996275989
        assert_eq!(
            iso_time("2013/02/19", "09:51:39,1970510124996275989").as_deref(),
            Some("2013-02-19T09:51:39.197051012")
        );
        assert_eq!(iso_time("19.02.2013", "09:51:39"), None);
    }

    #[test]
    fn decimal_comma_numbers() {
        assert_eq!(parse_number("3,906250E-5", true), Some(3.90625e-5));
        assert_eq!(parse_number("-Inf", false), Some(f64::NEG_INFINITY));
        assert_eq!(parse_number("1,5", false), None);
    }
}
