//! One spreadsheet cell as the log reader sees it: blank, a number, an Excel
//! date/time (serial days) or ODS ISO text, a boolean, or text; its class for the
//! layout ([`crate::log::layout`]) and its text for a label channel.

use calamine::Data;

use crate::log::layout::Class;

pub(super) enum Cell {
    Blank,
    Num(f64),
    /// Excel serial days (date-time) or a duration in days.
    Date {
        days: f64,
        dated: bool,
    },
    /// TRUE/FALSE: not a measurement (a label in a column of booleans).
    Bool,
    Bad(String),
}

fn text_number(s: &str) -> Option<f64> {
    let t = s.trim();
    let v = fast_float2::parse::<f64, _>(t).ok().or_else(|| {
        if t.contains(',') && !t.contains('.') {
            fast_float2::parse::<f64, _>(t.replace(',', ".")).ok()
        } else {
            None
        }
    });
    v.map(crate::log::mark_nan)
}

pub(super) fn cell(d: &Data) -> Cell {
    match d {
        Data::Empty => Cell::Blank,
        Data::Int(i) => Cell::Num(*i as f64),
        Data::Float(f) => Cell::Num(*f),
        // A boolean is not a measurement: never read as 0/1.
        Data::Bool(_) => Cell::Bool,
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
            let days = crate::log::csv::days_from_civil(y, mo, da)
                - crate::log::csv::days_from_civil(1899, 12, 30);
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
pub(super) const EXCEL_UNIX_DAYS: f64 = 25_569.0;

/// The cell's class for finding the data rows (booleans count as text: a column
/// of them is a label channel).
pub(super) fn class(d: &Data) -> Class {
    match cell(d) {
        Cell::Blank => Class::Blank,
        Cell::Num(_) | Cell::Date { .. } => Class::Number,
        Cell::Bool | Cell::Bad(_) => Class::Text,
    }
}

/// The text a cell gives a label channel (None: blank).
pub(super) fn label_text(d: &Data) -> Option<String> {
    match d {
        Data::Empty => None,
        Data::String(s) => Some(s.clone()),
        Data::Bool(b) => Some(if *b { "TRUE" } else { "FALSE" }.to_string()),
        other => Some(other.to_string()),
    }
}
