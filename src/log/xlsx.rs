//! Spreadsheets (.xlsx, .xlsm, .xls, .ods) into a [`Log`] with calamine.
//!
//! Every sheet, or only `--sheet NAME`; each channel's group is its sheet. In each
//! sheet the first row of numbers is the data; the row above it is the header (or a
//! units row with the header above it). Excel date/time cells become seconds since
//! the column's first value, the first date-time kept as the start time. Errors name
//! the cell in A1 form (calamine counts rows and columns from 0).

use std::collections::BTreeMap;
use std::io::Cursor;

use anyhow::bail;
use calamine::{Data, Ods, Range, Reader, Xls, Xlsx};

use super::{Channel, Log, LogFormat, ReadOptions, XAxis, split_unit};
use crate::units::Unit;

/// A cell's position in A1 form from calamine's 0-based (row, column).
pub fn a1(row: u32, col: u32) -> String {
    let mut c = col + 1;
    let mut letters = Vec::new();
    while c > 0 {
        let r = (c - 1) % 26;
        letters.push(b'A' + r as u8);
        c = (c - 1) / 26;
    }
    letters.reverse();
    format!("{}{}", String::from_utf8_lossy(&letters), row + 1)
}

/// A column's letters (A, B, ..., AA).
fn letters(col: u32) -> String {
    let s = a1(0, col);
    s.trim_end_matches('1').to_string()
}

enum Cell {
    Blank,
    Num(f64),
    /// Excel serial days (date-time) or a duration in days.
    Date {
        days: f64,
        dated: bool,
    },
    Bad(String),
}

fn text_number(s: &str) -> Option<f64> {
    let t = s.trim();
    fast_float2::parse::<f64, _>(t).ok().or_else(|| {
        if t.contains(',') && !t.contains('.') {
            fast_float2::parse::<f64, _>(t.replace(',', ".")).ok()
        } else {
            None
        }
    })
}

fn cell(d: &Data) -> Cell {
    match d {
        Data::Empty => Cell::Blank,
        Data::Int(i) => Cell::Num(*i as f64),
        Data::Float(f) => Cell::Num(*f),
        // A boolean is not a measurement: reported as such, never read as 0/1.
        Data::Bool(b) => Cell::Bad(format!("{} (a boolean)", if *b { "TRUE" } else { "FALSE" })),
        Data::DateTime(dt) => Cell::Date {
            days: dt.as_f64(),
            dated: dt.is_datetime() && dt.as_f64() >= 1.0,
        },
        Data::DateTimeIso(s) => match iso_days(s) {
            Some((days, dated)) => Cell::Date { days, dated },
            None => Cell::Bad(s.clone()),
        },
        Data::DurationIso(s) => match duration_days(s) {
            Some(days) => Cell::Date { days, dated: false },
            None => Cell::Bad(s.clone()),
        },
        Data::String(s) if s.trim().is_empty() => Cell::Blank,
        Data::String(s) => match text_number(s) {
            Some(v) => Cell::Num(v),
            None => Cell::Bad(s.clone()),
        },
        Data::Error(e) => Cell::Bad(format!("{e}")),
    }
}

/// ODS ISO date-times (`2024-05-01T12:00:00.5`, `12:00:00`) as Excel-like days since
/// 1899-12-30 (dated) or a fraction of a day.
fn iso_days(s: &str) -> Option<(f64, bool)> {
    let (date, time) = match s.split_once('T') {
        Some((d, t)) => (Some(d), t),
        None if s.contains(':') => (None, s),
        None => (Some(s), "00:00:00"),
    };
    let mut tp = time.split(':');
    let h: f64 = tp.next()?.parse().ok()?;
    let m: f64 = tp.next()?.parse().ok()?;
    let sec: f64 = tp.next().unwrap_or("0").parse().ok()?;
    let frac = (h * 3600.0 + m * 60.0 + sec) / 86_400.0;
    match date {
        None => Some((frac, false)),
        Some(d) => {
            let mut dp = d.split('-');
            let y: i64 = dp.next()?.parse().ok()?;
            let mo: u32 = dp.next()?.parse().ok()?;
            let da: u32 = dp.next()?.parse().ok()?;
            let days =
                super::csv::days_from_civil(y, mo, da) - super::csv::days_from_civil(1899, 12, 30);
            Some((days as f64 + frac, true))
        }
    }
}

/// ODS durations (`PT1H2M3.5S`) in days.
fn duration_days(s: &str) -> Option<f64> {
    let rest = s.strip_prefix("PT")?;
    let mut total = 0.0;
    let mut num = String::new();
    for c in rest.chars() {
        match c {
            'H' | 'M' | 'S' => {
                let v: f64 = num.parse().ok()?;
                total += v * match c {
                    'H' => 3600.0,
                    'M' => 60.0,
                    _ => 1.0,
                };
                num.clear();
            }
            _ => num.push(c),
        }
    }
    Some(total / 86_400.0)
}

/// The Excel serial day of 1970-01-01.
const EXCEL_UNIX_DAYS: f64 = 25_569.0;

/// Reads a workbook held in memory.
pub fn read(
    bytes: &[u8],
    source: &str,
    format: LogFormat,
    opts: &ReadOptions,
) -> anyhow::Result<Log> {
    read_from(Cursor::new(bytes), source, format, opts)
}

/// Reads a workbook from a seekable reader (a file: the workbook is not held in memory).
pub fn read_from<RS: std::io::Read + std::io::Seek>(
    cur: RS,
    source: &str,
    format: LogFormat,
    opts: &ReadOptions,
) -> anyhow::Result<Log> {
    let what = match format {
        LogFormat::Xls => "xls workbook",
        LogFormat::Ods => "ods spreadsheet",
        _ => "xlsx workbook",
    };
    let bad =
        |e: String| anyhow::anyhow!("{source}: not a readable {what} (corrupt or truncated?): {e}");
    let mut log = Log {
        source: source.to_string(),
        format,
        channels: Vec::new(),
        start_time: None,
        properties: BTreeMap::new(),
        warnings: Vec::new(),
    };
    let names = match format {
        LogFormat::Xls => {
            let wb = calamine::open_workbook_from_rs::<Xls<_>, _>(cur)
                .map_err(|e| bad(e.to_string()))?;
            ranges(wb, opts, source, &mut log)?
        }
        LogFormat::Ods => {
            let wb = calamine::open_workbook_from_rs::<Ods<_>, _>(cur)
                .map_err(|e| bad(e.to_string()))?;
            ranges(wb, opts, source, &mut log)?
        }
        _ => {
            let wb = calamine::open_workbook_from_rs::<Xlsx<_>, _>(cur)
                .map_err(|e| bad(e.to_string()))?;
            streamed(wb, opts, source, &mut log)?
        }
    };
    if log.channels.is_empty() {
        bail!(
            "{source}: no data: no sheet holds a column of numbers (sheets: {})",
            names.join(", ")
        );
    }
    Ok(log)
}

/// The sheets to read: `--sheet` (which must exist) or every one.
fn wanted(
    names: &[String],
    opts: &ReadOptions,
    source: &str,
    log: &mut Log,
) -> anyhow::Result<Vec<String>> {
    let list: Vec<String> = names.iter().map(|n| format!("\"{n}\"")).collect();
    log.properties.insert("sheets".into(), list.join(", "));
    match &opts.sheet {
        Some(s) if !names.iter().any(|n| n == s) => {
            bail!(
                "{source}: no sheet \"{s}\" (the workbook has: {})",
                list.join(", ")
            )
        }
        Some(s) => Ok(vec![s.clone()]),
        None => Ok(names.to_vec()),
    }
}

fn empty_sheet(
    source: &str,
    name: &str,
    why: &str,
    opts: &ReadOptions,
    log: &mut Log,
) -> anyhow::Result<()> {
    if opts.sheet.is_some() {
        bail!("{source}: sheet \"{name}\" {why}");
    }
    log.warnings
        .push(format!("{source}: sheet \"{name}\" {why}; skipped"));
    Ok(())
}

/// Whole sheets as ranges (.xls, .ods).
fn ranges<R, RS>(
    mut wb: R,
    opts: &ReadOptions,
    source: &str,
    log: &mut Log,
) -> anyhow::Result<Vec<String>>
where
    R: Reader<RS>,
    RS: std::io::Read + std::io::Seek,
    R::Error: std::fmt::Display,
{
    let names = wb.sheet_names();
    for n in wanted(&names, opts, source, log)? {
        let r = wb.worksheet_range(&n).map_err(|e| {
            anyhow::anyhow!("{source}: sheet \"{n}\" cannot be read (corrupt?): {e}")
        })?;
        match read_sheet(source, &n, &r, log)? {
            SheetResult::Read(sheet) => finish_sheet(log, &sheet, None),
            SheetResult::Empty(why) => empty_sheet(source, &n, why, opts, log)?,
        }
    }
    Ok(names)
}

/// Rows read as a range before the layout is fixed; the rest are streamed.
const HEAD_ROWS: u32 = 200;

/// .xlsx sheets cell by cell: the first rows as a range (header detection), the
/// rest straight into the columns, so no whole-sheet range is held in memory.
fn streamed<RS>(
    mut wb: Xlsx<RS>,
    opts: &ReadOptions,
    source: &str,
    log: &mut Log,
) -> anyhow::Result<Vec<String>>
where
    RS: std::io::Read + std::io::Seek,
{
    let names = wb.sheet_names();
    let corrupt = |n: &str, e: calamine::XlsxError| {
        anyhow::anyhow!("{source}: sheet \"{n}\" cannot be read (corrupt?): {e}")
    };
    for n in wanted(&names, opts, source, log)? {
        let mut cells = wb.worksheet_cells_reader(&n).map_err(|e| corrupt(&n, e))?;
        let mut head: Vec<calamine::Cell<Data>> = Vec::new();
        let mut pending = None;
        let mut first_row = None;
        while let Some(c) = cells.next_cell().map_err(|e| corrupt(&n, e))? {
            let (r, _) = c.get_position();
            let f = *first_row.get_or_insert(r);
            let cell = calamine::Cell::new(c.get_position(), Data::from(c.get_value().clone()));
            if r >= f + HEAD_ROWS {
                pending = Some(cell);
                break;
            }
            head.push(cell);
        }
        let range = Range::from_sparse(head)
            .map_err(|e| anyhow::anyhow!("{source}: sheet \"{n}\": {e}"))?;
        let sheet = match read_sheet(source, &n, &range, log)? {
            SheetResult::Read(sheet) => sheet,
            SheetResult::Empty(why) if pending.is_none() => {
                empty_sheet(source, &n, why, opts, log)?;
                continue;
            }
            SheetResult::Empty(_) => {
                // No numbers in the first rows: read the whole sheet the plain way.
                drop(cells);
                let r = wb.worksheet_range(&n).map_err(|e| corrupt(&n, e))?;
                match read_sheet(source, &n, &r, log)? {
                    SheetResult::Read(sheet) => finish_sheet(log, &sheet, None),
                    SheetResult::Empty(why) => empty_sheet(source, &n, why, opts, log)?,
                }
                continue;
            }
        };
        drop(range);
        // Stream the rest into the sheet's columns.
        let index: BTreeMap<u32, usize> = sheet
            .cols
            .iter()
            .enumerate()
            .map(|(i, &c)| (c, sheet.first + i))
            .collect();
        let mut last = sheet.data_row + sheet.rows as u32;
        let mut unheaded: Option<String> = None;
        let mut next = pending;
        while let Some(c) = next {
            let (r, col) = c.get_position();
            let v = match cell(c.get_value()) {
                Cell::Blank => None,
                Cell::Num(v) => Some(v),
                Cell::Date { days, dated } => {
                    if let Some(i) = index.get(&col) {
                        sheet_dated(log, *i, dated);
                    }
                    Some(days * 86_400.0)
                }
                Cell::Bad(v) => {
                    let name = index.get(&col).map_or_else(
                        || format!("column {}", letters(col)),
                        |&i| log.channels[i].name.clone(),
                    );
                    bail!(
                        "{source}: sheet \"{n}\", cell {} (channel \"{name}\"): expected a number, found \"{v}\"",
                        a1(r, col)
                    );
                }
            };
            if let Some(v) = v {
                match index.get(&col) {
                    Some(&i) => {
                        let at = (r - sheet.data_row) as usize;
                        let vals = &mut log.channels[i].values;
                        if vals.len() < at {
                            vals.resize(at, f64::NAN);
                        }
                        vals.push(v);
                        last = last.max(r + 1);
                    }
                    None if unheaded.is_none() => unheaded = Some(a1(r, col)),
                    None => {}
                }
            }
            next = cells
                .next_cell()
                .map_err(|e| corrupt(&n, e))?
                .map(|c| calamine::Cell::new(c.get_position(), Data::from(c.get_value().clone())));
        }
        if let Some(at) = unheaded {
            log.warnings.push(format!(
                "{source}: sheet \"{n}\": values from cell {at} on lie in a column with no header and no value in the first {HEAD_ROWS} rows; ignored"
            ));
        }
        finish_sheet(log, &sheet, Some((last - sheet.data_row) as usize));
    }
    Ok(names)
}

/// What `read_sheet` added.
struct Sheet {
    /// Index of its first channel in `Log::channels`.
    first: usize,
    /// The absolute (0-based) column of each of its channels.
    cols: Vec<u32>,
    /// The absolute (0-based) row of the first sample.
    data_row: u32,
    /// Samples read so far (after trailing blank rows).
    rows: usize,
}

/// Marks a channel as holding date-times (`dated`) or durations.
fn sheet_dated(log: &mut Log, i: usize, dated: bool) {
    log.channels[i]
        .properties
        .entry(DATED.into())
        .or_insert_with(|| if dated { "1" } else { "0" }.into());
}

/// Internal property: the channel holds Excel dates (1) or durations (0).
const DATED: &str = "\u{0}dated";

/// Gives the sheet's channels one length (`rows`, if given) and turns date
/// columns into seconds since their first value, keeping the start time.
fn finish_sheet(log: &mut Log, sheet: &Sheet, rows: Option<usize>) {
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
            super::csv::iso(t0 - EXCEL_UNIX_DAYS * 86_400.0)
        } else {
            let ms = (t0 * 1000.0).round() as i64;
            format!(
                "{:02}:{:02}:{:02}.{:03}",
                ms / 3_600_000,
                ms / 60_000 % 60,
                ms / 1000 % 60,
                ms % 1000
            )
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
}

enum SheetResult {
    Read(Sheet),
    Empty(&'static str),
}

fn read_sheet(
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
    let data_like = |r: &[Data]| {
        let mut any = false;
        for c in r {
            match cell(c) {
                Cell::Bad(_) => return false,
                Cell::Blank => {}
                _ => any = true,
            }
        }
        any
    };
    let Some(data) = (0..rows.len()).find(|&i| data_like(rows[i])) else {
        return Ok(SheetResult::Empty("has no rows of numbers"));
    };
    let text = |d: &Data| match d {
        Data::Empty => String::new(),
        other => other.to_string().trim().to_string(),
    };
    let (header, units) = if data == 0 {
        (None, None)
    } else {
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
    };
    // Trailing rows that are entirely blank are not samples.
    let end = (data..rows.len())
        .rev()
        .find(|&i| rows[i].iter().any(|c| !matches!(cell(c), Cell::Blank)))
        .map_or(data, |i| i + 1);
    let data_row = r0 + data as u32;
    let mut out = Sheet {
        first: log.channels.len(),
        cols: Vec::new(),
        data_row,
        rows: end - data,
    };
    for k in 0..w {
        let col = c0 + k as u32;
        let hname = header.map(|hr| text(&rows[hr][k])).unwrap_or_default();
        let has_data = rows[data..end]
            .iter()
            .any(|r| !matches!(cell(&r[k]), Cell::Blank));
        if hname.is_empty() && !has_data {
            continue;
        }
        let name = if hname.is_empty() {
            format!("column {}", letters(col))
        } else {
            hname
        };
        let mut values = Vec::with_capacity(end - data);
        let mut dated = None;
        for (i, r) in rows[data..end].iter().enumerate() {
            let v = match cell(&r[k]) {
                Cell::Blank => f64::NAN,
                Cell::Num(v) => v,
                Cell::Date { days, dated: d } => {
                    dated.get_or_insert(d);
                    days * 86_400.0
                }
                Cell::Bad(v) => bail!(
                    "{source}: sheet \"{sheet}\", cell {} (channel \"{name}\"): expected a number, found \"{v}\"",
                    a1(r0 + (data + i) as u32, col)
                ),
            };
            values.push(v);
        }
        let mut properties = BTreeMap::new();
        properties.insert("first_row".to_string(), (data_row + 1).to_string());
        properties.insert("column".to_string(), letters(col));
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
    }
    if out.cols.is_empty() {
        return Ok(SheetResult::Empty("has no columns"));
    }
    Ok(SheetResult::Read(out))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a1_names_count_from_one_and_letters_roll_over() {
        assert_eq!(a1(0, 0), "A1");
        assert_eq!(a1(16, 3), "D17");
        assert_eq!(a1(0, 25), "Z1");
        assert_eq!(a1(9, 26), "AA10");
        assert_eq!(a1(0, 701), "ZZ1");
        assert_eq!(a1(0, 702), "AAA1");
    }

    fn book(f: impl FnOnce(&mut rust_xlsxwriter::Worksheet)) -> Vec<u8> {
        let mut wb = rust_xlsxwriter::Workbook::new();
        let ws = wb.add_worksheet().set_name("Log").unwrap();
        f(ws);
        wb.save_to_buffer().unwrap()
    }

    #[test]
    fn header_units_dates_and_blanks() {
        let bytes = book(|ws| {
            ws.write(0, 0, "Test 7").unwrap();
            ws.write(2, 0, "Time").unwrap();
            ws.write(2, 1, "Lift Piston [bar]").unwrap();
            let fmt = rust_xlsxwriter::Format::new().set_num_format("yyyy-mm-dd hh:mm:ss.000");
            // 45413.5 is 2024-05-01 12:00; plus 0.5 s.
            ws.write_number_with_format(3, 0, 45413.5, &fmt).unwrap();
            ws.write_number_with_format(4, 0, 45413.5 + 0.5 / 86_400.0, &fmt)
                .unwrap();
            ws.write(3, 1, 12.5).unwrap();
        });
        let log = read(&bytes, "t.xlsx", LogFormat::Xlsx, &ReadOptions::default()).unwrap();
        assert_eq!(log.channels.len(), 2);
        assert_eq!(log.channels[1].unit.as_deref(), Some("bar"));
        assert_eq!(log.channels[1].group.as_deref(), Some("Log"));
        assert_eq!(log.channels[1].values[0], 12.5);
        assert!(log.channels[1].values[1].is_nan());
        let t = &log.channels[0].values;
        assert!((t[1] - 0.5).abs() < 1e-6, "{t:?}");
        assert_eq!(log.start_time.as_deref(), Some("2024-05-01T12:00:00.000"));
        assert_eq!(log.channels[0].properties["first_row"], "4");
    }

    #[test]
    fn a_text_cell_is_named_in_a1_form() {
        let bytes = book(|ws| {
            ws.write(0, 0, "Time").unwrap();
            ws.write(0, 3, "Lift Piston").unwrap();
            for r in 1..20 {
                ws.write(r, 0, f64::from(r)).unwrap();
                ws.write(r, 3, 1.0).unwrap();
            }
            ws.write(16, 3, "n/a").unwrap();
        });
        let e = read(
            &bytes,
            "run03.xlsx",
            LogFormat::Xlsx,
            &ReadOptions::default(),
        )
        .unwrap_err()
        .to_string();
        assert_eq!(
            e,
            "run03.xlsx: sheet \"Log\", cell D17 (channel \"Lift Piston\"): expected a number, found \"n/a\""
        );
    }

    #[test]
    fn long_sheets_stream_past_the_head_rows_with_dates_blanks_and_cell_errors() {
        // 500 samples (more than HEAD_ROWS): time as Excel date-times 0.1 s apart from
        // 2024-05-01 12:00, P = i, a blank P at sample 300 and trailing blank rows.
        let make = |bad: bool| {
            book(|ws| {
                let fmt = rust_xlsxwriter::Format::new().set_num_format("yyyy-mm-dd hh:mm:ss.000");
                ws.write(0, 0, "Time").unwrap();
                ws.write(0, 1, "P [bar]").unwrap();
                for i in 0..500u32 {
                    ws.write_number_with_format(
                        i + 1,
                        0,
                        45413.5 + f64::from(i) * 0.1 / 86_400.0,
                        &fmt,
                    )
                    .unwrap();
                    if i != 300 {
                        ws.write(i + 1, 1, f64::from(i)).unwrap();
                    }
                }
                ws.write_blank(600, 1, &rust_xlsxwriter::Format::new().set_bold())
                    .unwrap();
                if bad {
                    ws.write(451, 1, "over").unwrap();
                }
            })
        };
        let log = read(
            &make(false),
            "long.xlsx",
            LogFormat::Xlsx,
            &ReadOptions::default(),
        )
        .unwrap();
        let (t, p) = (&log.channels[0].values, &log.channels[1].values);
        assert_eq!((t.len(), p.len()), (500, 500));
        assert!((t[499] - 49.9).abs() < 1e-6, "{}", t[499]);
        assert_eq!(p[299], 299.0);
        assert!(p[300].is_nan());
        assert_eq!(p[499], 499.0);
        assert_eq!(log.start_time.as_deref(), Some("2024-05-01T12:00:00.000"));
        let e = read(
            &make(true),
            "long.xlsx",
            LogFormat::Xlsx,
            &ReadOptions::default(),
        )
        .unwrap_err()
        .to_string();
        assert_eq!(
            e,
            "long.xlsx: sheet \"Log\", cell B452 (channel \"P [bar]\"): expected a number, found \"over\""
        );
    }
}
