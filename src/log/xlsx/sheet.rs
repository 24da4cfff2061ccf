//! One sheet's rows into channels: the data rows found by [`crate::log::layout`]
//! (a row with a text cell in a label column is data, never the header), the
//! header and units rows above them, number columns (booleans in them become
//! blanks, counted), label columns (text, TRUE/FALSE) and date columns (seconds
//! since their first value, the first date-time kept as the start time).

use std::collections::BTreeMap;

use anyhow::bail;
use calamine::{Data, Range};

use super::cells::{Cell, EXCEL_UNIX_DAYS, cell, class, label_text};
use super::{a1, letters};
use crate::log::layout::{self, ColumnKind};
use crate::log::{Channel, LabelChannel, Labels, Log, XAxis, split_unit};
use crate::units::Unit;

/// Cells a sheet read past, for one warning each: booleans in number columns and
/// formulas without a cached value (both read as blanks).
#[derive(Debug, Default)]
pub(super) struct Tally {
    pub(super) bools: usize,
    /// The first boolean's cell and channel.
    pub(super) first_bool: Option<(String, String)>,
    pub(super) uncached: usize,
    pub(super) first_uncached: Option<String>,
}

impl Tally {
    pub(super) fn boolean(&mut self, cell: String, channel: &str) {
        self.bools += 1;
        self.first_bool
            .get_or_insert_with(|| (cell, channel.to_string()));
    }

    pub(super) fn uncached(&mut self, cell: String) {
        self.uncached += 1;
        self.first_uncached.get_or_insert(cell);
    }

    /// Takes the formula count of `from` (counted apart from the cells).
    pub(super) fn set_uncached(&mut self, from: Tally) {
        self.uncached = from.uncached;
        self.first_uncached = from.first_uncached;
    }

    /// Why a sheet without numbers was skipped, with the formulas that had no
    /// cached value if there were any (a sheet of never-calculated formulas).
    pub(super) fn explain(&self, why: &str) -> String {
        match &self.first_uncached {
            Some(at) => format!(
                "{why} ({} formula cell(s) without a cached value, the first at {at}: never calculated; open and save the file in a spreadsheet program)",
                self.uncached
            ),
            None => why.to_string(),
        }
    }

    /// The warnings, naming the sheet, the count and the first cell.
    pub(super) fn warnings(&self, source: &str, sheet: &str) -> Vec<String> {
        let mut out = Vec::new();
        if let Some((at, ch)) = &self.first_bool {
            out.push(format!(
                "{source}: sheet \"{sheet}\": {} boolean cell(s) (TRUE/FALSE) in number columns read as blanks, the first at {at} (channel \"{ch}\")",
                self.bools
            ));
        }
        if let Some(at) = &self.first_uncached {
            out.push(format!(
                "{source}: sheet \"{sheet}\": {} formula cell(s) without a cached value (never calculated: open and save the file in a spreadsheet program) read as blanks, the first at {at}",
                self.uncached
            ));
        }
        out
    }
}

/// What `read_sheet` added.
pub(super) struct Sheet {
    /// Index of its first channel in `Log::channels`.
    pub(super) first: usize,
    /// The absolute (0-based) column of each of its channels.
    pub(super) cols: Vec<u32>,
    /// Whether each channel's column was blank in the rows read (text further down
    /// makes it a label channel).
    pub(super) unknown: Vec<bool>,
    /// Index of its first label channel in `Log::labels`, and their columns.
    pub(super) first_label: usize,
    pub(super) label_cols: Vec<u32>,
    /// The absolute (0-based) row of the first sample.
    pub(super) data_row: u32,
    /// Samples read so far (after trailing blank rows).
    pub(super) rows: usize,
    pub(super) tally: Tally,
}

/// Marks a channel as holding date-times (`dated`) or durations.
pub(super) fn sheet_dated(log: &mut Log, i: usize, dated: bool) {
    log.channels[i]
        .properties
        .entry(DATED.into())
        .or_insert_with(|| if dated { "1" } else { "0" }.into());
}

/// Internal property: the channel holds Excel dates (1) or durations (0).
const DATED: &str = "\u{0}dated";

/// Gives the sheet's channels and labels one length (`rows`, if given), turns
/// date columns into seconds since their first value (keeping the start time)
/// and adds the sheet's warnings.
pub(super) fn finish_sheet(log: &mut Log, sheet: &Sheet, name: &str, rows: Option<usize>) {
    for j in sheet.first_label..sheet.first_label + sheet.label_cols.len() {
        if let Some(n) = rows {
            log.labels[j].labels.resize(n);
        }
    }
    for i in sheet.first..sheet.first + sheet.cols.len() {
        let ch = &mut log.channels[i];
        if let Some(n) = rows {
            ch.values.resize(n, f64::NAN);
        }
        let Some(d) = ch.properties.remove(DATED) else {
            continue;
        };
        let t0 = ch
            .values
            .iter()
            .copied()
            .find(|v| v.is_finite())
            .unwrap_or(0.0);
        let start = if d == "1" {
            crate::log::csv::iso(t0 - EXCEL_UNIX_DAYS * 86_400.0)
        } else {
            crate::log::csv::time_of_day_text(t0)
        };
        for v in ch.values.iter_mut() {
            *v -= t0;
        }
        ch.properties.insert("start_time".into(), start.clone());
        ch.unit = Some("s".into());
        if log.start_time.is_none() {
            log.start_time = Some(start);
        }
    }
    let source = log.source.clone();
    log.warnings.extend(sheet.tally.warnings(&source, name));
}

pub(super) enum SheetResult {
    Read(Sheet),
    Empty(&'static str),
}

fn text(d: &Data) -> String {
    match d {
        Data::Empty => String::new(),
        other => other.to_string().trim().to_string(),
    }
}

/// The header and units rows above the data row `data`.
fn header_rows(rows: &[&[Data]], data: usize) -> (Option<usize>, Option<usize>) {
    if data == 0 {
        return (None, None);
    }
    let h = data - 1;
    let unitish = |d: &Data| {
        let s = text(d);
        s.is_empty()
            || s.parse::<Unit>().is_ok()
            || (s.starts_with('[') && s.ends_with(']'))
            || (s.starts_with('(') && s.ends_with(')'))
    };
    let units_row = rows[h].iter().all(unitish) && rows[h].iter().any(|d| !text(d).is_empty());
    if units_row && h > 0 {
        (Some(h - 1), Some(h))
    } else {
        (Some(h), None)
    }
}

pub(super) fn read_sheet(
    source: &str,
    sheet: &str,
    range: &Range<Data>,
    log: &mut Log,
) -> anyhow::Result<SheetResult> {
    let Some((r0, c0)) = range.start() else {
        return Ok(SheetResult::Empty("is empty"));
    };
    let (h, w) = range.get_size();
    if h == 0 || w == 0 {
        return Ok(SheetResult::Empty("is empty"));
    }
    let rows: Vec<&[Data]> = range.rows().collect();
    let classes: Vec<Vec<layout::Class>> =
        rows.iter().map(|r| r.iter().map(class).collect()).collect();
    let Some(data) = layout::first_data(&classes, 1) else {
        return Ok(SheetResult::Empty("has no rows of numbers"));
    };
    let (header, units) = header_rows(&rows, data);
    // Trailing rows that are entirely blank are not samples.
    let end = (data..rows.len())
        .rev()
        .find(|&i| rows[i].iter().any(|c| !matches!(cell(c), Cell::Blank)))
        .map_or(data, |i| i + 1);
    let kinds = layout::kinds(&classes[data..end], w);
    let data_row = r0 + data as u32;
    let mut out = Sheet {
        first: log.channels.len(),
        cols: Vec::new(),
        unknown: Vec::new(),
        first_label: log.labels.len(),
        label_cols: Vec::new(),
        data_row,
        rows: end - data,
        tally: Tally::default(),
    };
    for k in 0..w {
        let col = c0 + k as u32;
        let hname = header.map(|hr| text(&rows[hr][k])).unwrap_or_default();
        if hname.is_empty() && kinds[k] == ColumnKind::Unknown {
            continue;
        }
        let name = if hname.is_empty() {
            format!("column {}", letters(col))
        } else {
            hname
        };
        let mut properties = BTreeMap::new();
        properties.insert("first_row".to_string(), (data_row + 1).to_string());
        properties.insert("column".to_string(), letters(col));
        if kinds[k] == ColumnKind::Text {
            let cells = rows[data..end]
                .iter()
                .enumerate()
                .filter_map(|(i, r)| label_text(&r[k]).map(|t| (i, t)));
            log.labels.push(LabelChannel {
                name,
                group: Some(sheet.to_string()),
                labels: Labels::from_cells(end - data, cells),
                properties,
            });
            out.label_cols.push(col);
            continue;
        }
        let mut values = Vec::with_capacity(end - data);
        let mut dated = None;
        for (i, r) in rows[data..end].iter().enumerate() {
            let at = || a1(r0 + (data + i) as u32, col);
            let v = match cell(&r[k]) {
                Cell::Blank => f64::NAN,
                Cell::Num(v) => v,
                Cell::Date { days, dated: d } => {
                    dated.get_or_insert(d);
                    days * 86_400.0
                }
                Cell::Bool => {
                    out.tally.boolean(at(), &name);
                    f64::NAN
                }
                Cell::Bad(v) => bail!(
                    "{source}: sheet \"{sheet}\", cell {} (channel \"{name}\"): expected a number, found {}",
                    at(),
                    crate::input::quote(&v)
                ),
            };
            values.push(v);
        }
        if let Some(d) = dated {
            properties.insert(DATED.into(), if d { "1" } else { "0" }.into());
        }
        let unit = match units {
            Some(ur) => {
                let s = text(&rows[ur][k]);
                let s = s
                    .trim_start_matches(['[', '('])
                    .trim_end_matches([']', ')'])
                    .trim()
                    .to_string();
                (!s.is_empty()).then_some(s)
            }
            None => split_unit(&name).1.map(str::to_string),
        };
        log.channels.push(Channel {
            name,
            group: Some(sheet.to_string()),
            unit,
            values,
            x: XAxis::None,
            properties,
        });
        out.cols.push(col);
        out.unknown.push(kinds[k] == ColumnKind::Unknown);
    }
    if out.cols.is_empty() && out.label_cols.is_empty() {
        return Ok(SheetResult::Empty("has no columns"));
    }
    Ok(SheetResult::Read(out))
}
