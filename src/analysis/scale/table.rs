//! A scale table's header and rows from text cells ([`crate::log::table::Grid`]):
//! which column is which, numbers at the door (finite, bounded), the decimals each
//! number was written with (its rounding, for the self-checks), and each row's load
//! level. Units as written (lb, kg, N, kN; `%` for published errors).

use std::collections::BTreeMap;

use anyhow::bail;

use super::{ESTIMATORS, TABLE_UNITS};
use crate::log::table::{Cell, Grid};
use crate::units::{Quantity, Unit};

/// A number read from a cell, with its unit and the decimals it was written with.
#[derive(Debug, Clone, PartialEq)]
pub struct Value {
    pub value: f64,
    pub unit: Unit,
    /// Digits after the decimal point as written (None: not known, e.g. a float cell).
    pub decimals: Option<i32>,
    /// The column header as written.
    pub column: String,
    /// Where the cell sits (`row 3, column 2`).
    pub at: String,
}

impl Value {
    /// Half a unit of the last written digit, in the value's unit (0 if unknown).
    pub fn rounding(&self) -> f64 {
        half_digit(self.decimals)
    }
}

fn half_digit(decimals: Option<i32>) -> f64 {
    decimals.map(|d| 0.5 * 10f64.powi(-d)).unwrap_or(0.0)
}

/// A published result the table carries, to be recomputed: the scale payload
/// (`scale_payload [UNIT]`) or an estimator's error (`soa_error [%]`, `model_error [lb]`).
#[derive(Debug, Clone, PartialEq)]
pub struct Published {
    /// `scale` (the scale payload) or the estimator whose error it is.
    pub of: String,
    pub value: f64,
    /// The unit; None: % (of the reading).
    pub unit: Option<Unit>,
    pub decimals: Option<i32>,
    pub column: String,
    pub at: String,
}

impl Published {
    /// Half a unit of the last written digit (0 if unknown).
    pub fn rounding(&self) -> f64 {
        half_digit(self.decimals)
    }
}

/// One weighing.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    pub test: String,
    /// The load level it belongs to (the `level` column, else the test name without
    /// a repetition suffix such as ` #2`, ` (2)`, ` run 2`, ` rep 2`).
    pub level: String,
    /// Where the row sits in the file (e.g. `row 3`).
    pub at: String,
    /// The scale reading of the whole machine, first as the table's first `scale`
    /// column gives it, then any further `scale` columns (other units) to check.
    pub scale: Vec<Value>,
    /// The scale's stated accuracy (+- limit) for this reading.
    pub accuracy: Option<Value>,
    /// Estimator name -> its values (first the primary column, then others to check).
    pub estimates: BTreeMap<String, Vec<Value>>,
    /// Published results to recompute.
    pub published: Vec<Published>,
    /// A log (path relative to the table) to estimate the payload from.
    pub log: Option<String>,
}

/// A parsed scale table.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    pub source: String,
    pub rows: Vec<Row>,
    /// Estimator names in report order (`soa`, then `model`).
    pub estimators: Vec<String>,
    /// Columns ignored (not a known name), for a note.
    pub ignored: Vec<String>,
}

/// What a column holds.
#[derive(Debug, Clone, PartialEq)]
enum Kind {
    Ignored,
    /// `test`, `level`, `log`.
    Text(&'static str),
    /// `scale`, `scale_accuracy`, or an estimator, with its unit.
    Measure(String, Unit),
    /// `scale_payload` or `<estimator>_error`, with its unit (None: %).
    Published(String, Option<Unit>),
}

struct Column {
    kind: Kind,
    header: String,
}

fn norm_name(s: &str) -> String {
    s.trim().to_ascii_lowercase().replace([' ', '-'], "_")
}

/// Digits after the decimal point of a number as written (`12.50` -> 2, `1.5e3` -> 0,
/// `1200` -> 0).
pub fn decimals_of(text: &str) -> Option<i32> {
    let t = text.trim();
    let (mant, exp) = match t.find(['e', 'E']) {
        Some(i) => (&t[..i], t[i + 1..].parse::<i32>().ok()?),
        None => (t, 0),
    };
    let d = mant
        .find('.')
        .map(|i| (mant.len() - i - 1) as i32)
        .unwrap_or(0);
    Some((d - exp).max(0))
}

/// The level a test name belongs to: the name without a repetition suffix
/// (`full #2`, `full (2)`, `full run 2`, `full rep 2`, `full repeat 2`, `full/2` -> `full`).
/// A bare trailing number (`load 2`) is kept: it may name a level of its own.
pub fn level_of(test: &str) -> String {
    let t = test.trim();
    let no_digits = t.trim_end_matches(|c: char| c.is_ascii_digit());
    if no_digits.len() < t.len() {
        let base = no_digits.trim_end();
        let lower = base.to_ascii_lowercase();
        for marker in ["#", "/", " run", " rep", " repeat", " no.", " no"] {
            if lower.ends_with(marker) {
                let stem = base[..base.len() - marker.len()].trim_end();
                if !stem.is_empty() {
                    return stem.to_string();
                }
            }
        }
    }
    if let Some(inner) = t.strip_suffix(')')
        && let Some(i) = inner.rfind('(')
        && !inner[i + 1..].is_empty()
        && inner[i + 1..].chars().all(|c| c.is_ascii_digit())
        && !t[..i].trim_end().is_empty()
    {
        return t[..i].trim_end().to_string();
    }
    t.to_string()
}

/// Whether a test (or level) name says "empty bucket".
pub fn is_empty_name(name: &str) -> bool {
    let n = name.trim().to_ascii_lowercase();
    n == "empty" || n.starts_with("empty ") || n.starts_with("empty-") || n.starts_with("empty_")
}

/// A mass or force unit from a header's brackets.
fn measure_unit(src: &str, c: &Cell, u: &str) -> anyhow::Result<Unit> {
    let unit: Unit = u
        .parse()
        .map_err(|e| anyhow::anyhow!("{src}: {}: column `{}`: {e}", c.at, c.text.trim()))?;
    if !matches!(unit.quantity(), Quantity::Mass | Quantity::Force) {
        bail!(
            "{src}: {}: column `{}`: unit {unit} is not a mass or a force (expected {TABLE_UNITS})",
            c.at,
            c.text.trim()
        );
    }
    Ok(unit)
}

/// What one header cell names.
fn column_of(src: &str, c: &Cell) -> anyhow::Result<Kind> {
    let (name, unit) = crate::log::split_unit(&c.text);
    let name = norm_name(name);
    let needs_unit = |what: &str| {
        anyhow::anyhow!(
            "{src}: {}: column `{}` needs its unit in brackets, e.g. `{name} [lb]` ({what})",
            c.at,
            c.text.trim()
        )
    };
    let text_col = ["test", "level", "log"].into_iter().find(|n| *n == name);
    if let Some(t) = text_col {
        if let Some(u) = unit {
            bail!(
                "{src}: {}: column `{}` takes no unit, found [{u}]",
                c.at,
                c.text.trim()
            );
        }
        return Ok(Kind::Text(t));
    }
    if name == "scale" || name == "scale_accuracy" || ESTIMATORS.contains(&name.as_str()) {
        let u = unit.ok_or_else(|| needs_unit(TABLE_UNITS))?;
        return Ok(Kind::Measure(name.clone(), measure_unit(src, c, u)?));
    }
    let published = if name == "scale_payload" {
        Some("scale".to_string())
    } else {
        name.strip_suffix("_error")
            .filter(|e| ESTIMATORS.contains(e))
            .map(str::to_string)
    };
    if let Some(of) = published {
        let u = unit.ok_or_else(|| needs_unit("%, lb, kg, N or kN"))?;
        if u.trim() == "%" {
            if of == "scale" {
                bail!(
                    "{src}: {}: column `{}`: a scale payload is a mass or a force ({TABLE_UNITS}), not %",
                    c.at,
                    c.text.trim()
                );
            }
            return Ok(Kind::Published(of, None));
        }
        return Ok(Kind::Published(of, Some(measure_unit(src, c, u)?)));
    }
    Ok(Kind::Ignored)
}

/// The header's columns, refusing duplicates and a table without `test` or `scale`.
fn columns(raw: &Grid) -> anyhow::Result<(Vec<Column>, Vec<String>)> {
    let src = &raw.source;
    let mut cols: Vec<Column> = Vec::new();
    let mut ignored = Vec::new();
    for c in &raw.header {
        let kind = column_of(src, c)?;
        if kind == Kind::Ignored && !c.text.trim().is_empty() {
            ignored.push(c.text.trim().to_string());
        }
        if kind != Kind::Ignored && cols.iter().any(|k| k.kind == kind) {
            bail!("{src}: {}: a second `{}` column", c.at, c.text.trim());
        }
        cols.push(Column {
            kind,
            header: c.text.trim().to_string(),
        });
    }
    if !cols.iter().any(|k| k.kind == Kind::Text("test")) {
        bail!(
            "{src}: no `test` column in the header (expected `test`, `scale [UNIT]`, and optionally `soa [UNIT]`, `model [UNIT]`, `log`, `scale_accuracy [UNIT]`, `level`, `scale_payload [UNIT]`, `soa_error [%]`, `model_error [%]`)"
        );
    }
    if !cols
        .iter()
        .any(|k| matches!(&k.kind, Kind::Measure(n, _) if n == "scale"))
    {
        bail!(
            "{src}: no `scale [UNIT]` column in the header (the truck-scale reading of the whole machine, in {TABLE_UNITS})"
        );
    }
    Ok((cols, ignored))
}

/// A number at the door: finite and of magnitude at most [`crate::limits::MAX_MAGNITUDE`].
fn number(src: &str, cell: &Cell, header: &str) -> anyhow::Result<f64> {
    let text = cell.text.trim();
    text.parse()
        .ok()
        .filter(|v: &f64| v.is_finite() && v.abs() <= crate::limits::MAX_MAGNITUDE)
        .ok_or_else(|| {
            anyhow::anyhow!(
                "{src}: {} (column `{header}`): expected a finite number of magnitude at most {:e}, found {}",
                cell.at,
                crate::limits::MAX_MAGNITUDE,
                crate::input::quote(text)
            )
        })
}

/// A published cell that says "none".
fn is_blank_mark(text: &str) -> bool {
    matches!(
        text,
        "-" | "--" | "n/a" | "N/A" | "na" | "\u{2013}" | "\u{2014}"
    )
}

/// One data row.
fn row_of(src: &str, cols: &[Column], cells: &[Cell]) -> anyhow::Result<Row> {
    let at = cells.first().map(|c| c.at.clone()).unwrap_or_default();
    let at_row = at.split(',').next().unwrap_or("").to_string();
    let mut row = Row {
        test: String::new(),
        level: String::new(),
        at: at_row.clone(),
        scale: Vec::new(),
        accuracy: None,
        estimates: BTreeMap::new(),
        published: Vec::new(),
        log: None,
    };
    let mut level = None;
    for (col, cell) in cols.iter().zip(cells) {
        let text = cell.text.trim();
        if text.is_empty() {
            continue;
        }
        let h = &col.header;
        match &col.kind {
            Kind::Ignored => {}
            Kind::Text("test") => row.test = text.to_string(),
            Kind::Text("level") => level = Some(text.to_string()),
            Kind::Text(_) => row.log = Some(text.to_string()),
            Kind::Published(_, _) if is_blank_mark(text) => {}
            Kind::Published(of, unit) => row.published.push(Published {
                of: of.clone(),
                value: number(src, cell, h)?,
                unit: *unit,
                decimals: decimals_of(text),
                column: h.clone(),
                at: cell.at.clone(),
            }),
            Kind::Measure(name, unit) => {
                let v = number(src, cell, h)?;
                let value = Value {
                    value: v,
                    unit: *unit,
                    decimals: decimals_of(text),
                    column: h.clone(),
                    at: cell.at.clone(),
                };
                match name.as_str() {
                    "scale" => row.scale.push(value),
                    "scale_accuracy" if v < 0.0 => bail!(
                        "{src}: {} (column `{h}`): a scale accuracy is a +- limit, expected a value >= 0, found {text}",
                        cell.at
                    ),
                    "scale_accuracy" => {
                        row.accuracy.get_or_insert(value);
                    }
                    est => row
                        .estimates
                        .entry(est.to_string())
                        .or_default()
                        .push(value),
                }
            }
        }
    }
    if row.test.is_empty() {
        bail!("{src}: {at_row}: no test name (column `test` is empty)");
    }
    if row.scale.is_empty() {
        bail!("{src}: {at_row} (test \"{}\"): no scale reading", row.test);
    }
    row.level = level.unwrap_or_else(|| level_of(&row.test));
    Ok(row)
}

impl Table {
    /// The note on the columns ignored (not a scale-table column), if any.
    pub fn ignored_note(&self) -> Option<crate::console::Note> {
        (!self.ignored.is_empty()).then(|| {
            crate::console::Note::info(format!(
                "{}: columns ignored (not a scale-table column): {}",
                self.source,
                self.ignored.join(", ")
            ))
        })
    }

    /// The accuracy `--scale-accuracy` gives ([`parse_limit`]) for every row without
    /// its own `scale_accuracy`; a bad value is an error naming the flag.
    pub fn default_accuracy(&mut self, text: &str) -> anyhow::Result<()> {
        use anyhow::Context as _;
        let v = parse_limit(text).with_context(|| format!("--scale-accuracy \"{text}\""))?;
        for r in &mut self.rows {
            r.accuracy.get_or_insert_with(|| v.clone());
        }
        Ok(())
    }
}

/// A +- limit with its unit as a flag gives it ("60 lb"), for rows without a
/// `scale_accuracy` column.
pub fn parse_limit(text: &str) -> anyhow::Result<Value> {
    let t = text.trim();
    let split = t.find(|c: char| c.is_alphabetic()).unwrap_or(t.len());
    let (num, unit) = (t[..split].trim(), t[split..].trim());
    let v: f64 = num
        .parse()
        .ok()
        .filter(|v: &f64| v.is_finite())
        .ok_or_else(|| {
            anyhow::anyhow!("expected a number and a unit such as \"60 lb\", found \"{t}\"")
        })?;
    if unit.is_empty() {
        bail!("no unit: expected a number and a unit such as \"60 lb\" ({TABLE_UNITS})");
    }
    let u: Unit = unit.parse()?;
    if !matches!(u.quantity(), Quantity::Mass | Quantity::Force) {
        bail!("unit {u} is not a mass or a force (expected {TABLE_UNITS})");
    }
    if v < 0.0 {
        bail!("a scale accuracy is a +- limit, expected a value >= 0, found {v}");
    }
    Ok(Value {
        value: v,
        unit: u,
        decimals: decimals_of(num),
        column: "--scale-accuracy".into(),
        at: "--scale-accuracy".into(),
    })
}

/// Parses the header and rows of a scale table.
pub fn parse(raw: &Grid) -> anyhow::Result<Table> {
    let src = &raw.source;
    let (cols, ignored) = columns(raw)?;
    let mut rows = Vec::new();
    for cells in &raw.rows {
        if cells.iter().all(|c| c.text.trim().is_empty()) {
            continue;
        }
        rows.push(row_of(src, &cols, cells)?);
    }
    if rows.is_empty() {
        bail!("{src}: the table has a header but no rows");
    }
    let estimators: Vec<String> = ESTIMATORS
        .iter()
        .filter(|e| {
            cols.iter()
                .any(|k| matches!(&k.kind, Kind::Measure(n, _) if n == *e))
                || (**e == "model" && rows.iter().any(|r| r.log.is_some()))
        })
        .map(|s| s.to_string())
        .collect();
    Ok(Table {
        source: src.clone(),
        rows,
        estimators,
        ignored,
    })
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A comma-separated table as cells (`row i, column j`, 1-based, header row 1).
    pub fn grid(text: &str) -> Grid {
        let mut lines = text.lines().enumerate().map(|(i, l)| {
            l.split(',')
                .enumerate()
                .map(|(j, t)| Cell {
                    text: t.to_string(),
                    at: format!("row {}, column {}", i + 1, j + 1),
                })
                .collect::<Vec<_>>()
        });
        let header = lines.next().unwrap();
        Grid {
            source: "t.csv".into(),
            header,
            rows: lines.collect(),
        }
    }

    #[test]
    fn decimals_as_written() {
        assert_eq!(decimals_of("12.50"), Some(2));
        assert_eq!(decimals_of("1200"), Some(0));
        assert_eq!(decimals_of("1.5e3"), Some(0));
        assert_eq!(decimals_of("1.25e-1"), Some(3));
    }

    #[test]
    fn repetition_suffixes_name_one_level() {
        for t in [
            "full #2",
            "full (2)",
            "full run 2",
            "full rep 2",
            "full/2",
            "full repeat 12",
        ] {
            assert_eq!(level_of(t), "full", "{t}");
        }
        // A bare number may name a level of its own.
        assert_eq!(level_of("load 2"), "load 2");
        assert_eq!(level_of("medium-low"), "medium-low");
    }

    #[test]
    fn bad_headers_and_cells_name_the_place() {
        let e = parse(&grid("test,scale\nempty,1\n"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("needs its unit") && e.contains("row 1, column 2"),
            "{e}"
        );
        let e = parse(&grid("test,scale [bar]\nempty,1\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("not a mass or a force"), "{e}");
        let e = parse(&grid("test,scale [lb]\nempty,n/a\n"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("row 2, column 2") && e.contains("\"n/a\""),
            "{e}"
        );
        let e = parse(&grid("name,scale [lb]\nempty,1\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("no `test` column"), "{e}");
        let e = parse(&grid("test,scale [lb],scale_payload [%]\nempty,1,0\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("not %") && e.contains("row 1, column 3"), "{e}");
    }

    #[test]
    fn published_columns_are_read_with_their_cells() {
        let t = parse(&grid(
            "test,scale [lb],soa [lb],scale_payload [kN],soa_error [%]\nempty,35000,0,0.00,-\nfull,44900,9800,44.05,-1.01\n",
        ))
        .unwrap();
        assert!(t.rows[0].published.len() == 1, "'-' is blank");
        let p = &t.rows[1].published[1];
        assert_eq!((p.of.as_str(), p.unit, p.value), ("soa", None, -1.01));
        assert_eq!(p.at, "row 3, column 5");
        assert!((p.rounding() - 0.005).abs() < 1e-15);
    }
}
