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
        Data::Bool(b) => Cell::Num(f64::from(u8::from(*b))),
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
    let cur = Cursor::new(bytes);
    let what = match format {
        LogFormat::Xls => "xls workbook",
        LogFormat::Ods => "ods spreadsheet",
        _ => "xlsx workbook",
    };
    let bad =
        |e: String| anyhow::anyhow!("{source}: not a readable {what} (corrupt or truncated?): {e}");
    let sheets: Vec<(String, Range<Data>)> = match format {
        LogFormat::Xls => all_sheets(
            calamine::open_workbook_from_rs::<Xls<_>, _>(cur).map_err(|e| bad(e.to_string()))?,
            opts,
            source,
        )?,
        LogFormat::Ods => all_sheets(
            calamine::open_workbook_from_rs::<Ods<_>, _>(cur).map_err(|e| bad(e.to_string()))?,
            opts,
            source,
        )?,
        _ => all_sheets(
            calamine::open_workbook_from_rs::<Xlsx<_>, _>(cur).map_err(|e| bad(e.to_string()))?,
            opts,
            source,
        )?,
    };
    let mut log = Log {
        source: source.to_string(),
        format,
        channels: Vec::new(),
        start_time: None,
        properties: BTreeMap::new(),
        warnings: Vec::new(),
    };
    let names: Vec<String> = sheets.iter().map(|(n, _)| format!("\"{n}\"")).collect();
    log.properties.insert("sheets".into(), names.join(", "));
    let explicit = opts.sheet.is_some();
    for (name, range) in &sheets {
        match read_sheet(source, name, range, &mut log)? {
            SheetResult::Read => {}
            SheetResult::Empty(why) if explicit => bail!("{source}: sheet \"{name}\" {why}"),
            SheetResult::Empty(why) => log
                .warnings
                .push(format!("{source}: sheet \"{name}\" {why}; skipped")),
        }
    }
    if log.channels.is_empty() {
        bail!(
            "{source}: no data: no sheet holds a column of numbers (sheets: {})",
            names.join(", ")
        );
    }
    Ok(log)
}

fn all_sheets<R, RS>(
    mut wb: R,
    opts: &ReadOptions,
    source: &str,
) -> anyhow::Result<Vec<(String, Range<Data>)>>
where
    R: Reader<RS>,
    RS: std::io::Read + std::io::Seek,
    R::Error: std::fmt::Display,
{
    let names = wb.sheet_names();
    let wanted: Vec<String> = match &opts.sheet {
        Some(s) => {
            if !names.iter().any(|n| n == s) {
                let list: Vec<String> = names.iter().map(|n| format!("\"{n}\"")).collect();
                bail!(
                    "{source}: no sheet \"{s}\" (the workbook has: {})",
                    list.join(", ")
                );
            }
            vec![s.clone()]
        }
        None => names,
    };
    let mut out = Vec::new();
    for n in wanted {
        let r = wb.worksheet_range(&n).map_err(|e| {
            anyhow::anyhow!("{source}: sheet \"{n}\" cannot be read (corrupt?): {e}")
        })?;
        out.push((n, r));
    }
    Ok(out)
}

enum SheetResult {
    Read,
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
    let first_row = r0 + data as u32 + 1;
    let mut made = 0;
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
        properties.insert("first_row".to_string(), first_row.to_string());
        properties.insert("column".to_string(), letters(col));
        let mut unit = match units {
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
        if let Some(d) = dated {
            let t0 = values
                .iter()
                .copied()
                .find(|v| v.is_finite())
                .unwrap_or(0.0);
            let start = if d {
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
            for v in values.iter_mut() {
                *v -= t0;
            }
            properties.insert("start_time".into(), start.clone());
            if log.start_time.is_none() {
                log.start_time = Some(start);
            }
            unit = Some("s".into());
        }
        log.channels.push(Channel {
            name,
            group: Some(sheet.to_string()),
            unit,
            values,
            x: XAxis::None,
            properties,
        });
        made += 1;
    }
    if made == 0 {
        return Ok(SheetResult::Empty("has no columns"));
    }
    Ok(SheetResult::Read)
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
}
