//! The four-point truck-scale test (docs/model.md §13): a table of weighings, each a truck
//! scale reading of the WHOLE machine and the payload that one or more estimators
//! (`soa`: the machine's own payload system; `model`: loadercal's estimate, given in the
//! table or made from a log) gave for the same load.
//!
//! The scale is tared by the empty row (the row named `empty`, else the lightest
//! reading); the estimators already give the payload and are not tared. Everything is
//! compared as a weight in kN: lb -> kN is `lb * kg_per_lb * g / 1000` (the thesis's
//! 0.4536 kg/lb and g = 9.81 m/s^2 by default), kg -> kN is `kg * g / 1000`.
//! Errors are (estimate - scale) / scale in % of the reading (not defined for the
//! empty row) and in % of the largest scale payload ("of full scale", defined for
//! every row). The scale's uncertainty of a reading (its stated accuracy) is combined
//! in quadrature with the tare reading's. Rows weighed more than once at one load
//! level give a bias (mean error) and a repeatability (standard deviation, range).
//!
//! This module holds the maths and the table's parsing from text cells; reading the
//! file and estimating payloads from logs is the command's job.

use std::collections::BTreeMap;

use anyhow::bail;
use serde::Serialize;

use crate::units::{Quantity, Unit};

/// The conversion conventions (not machine numbers; the thesis's by default).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Conventions {
    /// Mass of one pound in kg (thesis: 0.4536; the exact definition is 0.45359237).
    pub kg_per_lb: f64,
    /// Gravitational acceleration in m/s^2 turning masses into weights (thesis: 9.81).
    #[serde(rename = "g_m_per_s2")]
    pub g: f64,
}

impl Default for Conventions {
    fn default() -> Self {
        Conventions {
            kg_per_lb: DEFAULT_KG_PER_LB,
            g: DEFAULT_G,
        }
    }
}

/// The thesis's pound (kg).
pub const DEFAULT_KG_PER_LB: f64 = 0.4536;
/// The thesis's g (m/s^2).
pub const DEFAULT_G: f64 = 9.81;

/// The units a scale-table column may carry.
pub const TABLE_UNITS: &str = "lb, kg, N or kN";

impl Conventions {
    /// `v` in `unit` as a weight in kN (`unit` a mass or force).
    pub fn to_kn(&self, v: f64, unit: Unit) -> f64 {
        match unit {
            Unit::Lb => v * self.kg_per_lb * self.g / 1000.0,
            Unit::Kg => v * self.g / 1000.0,
            Unit::N => v / 1000.0,
            Unit::KN => v,
            _ => f64::NAN,
        }
    }

    /// A weight in kN expressed in `unit`.
    pub fn from_kn(&self, kn: f64, unit: Unit) -> f64 {
        kn / self.to_kn(1.0, unit)
    }
}

/// One text cell of a table and where it sits (for messages: `row 3` or `cell B3`).
#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    pub text: String,
    pub at: String,
}

/// A table as read: a header row and data rows of text cells.
#[derive(Debug, Clone, PartialEq)]
pub struct RawTable {
    /// The file (for messages).
    pub source: String,
    pub header: Vec<Cell>,
    pub rows: Vec<Vec<Cell>>,
}

/// A number read from a cell, with its unit and the decimals it was written with.
#[derive(Debug, Clone, PartialEq)]
pub struct Value {
    pub value: f64,
    pub unit: Unit,
    /// Digits after the decimal point as written (None: not known, e.g. a float cell).
    pub decimals: Option<i32>,
    /// The column header as written.
    pub column: String,
}

impl Value {
    /// Half a unit of the last written digit, in the value's unit (0 if unknown).
    pub fn rounding(&self) -> f64 {
        self.decimals.map(|d| 0.5 * 10f64.powi(-d)).unwrap_or(0.0)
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
    /// The scale's stated accuracy (+-) for this reading.
    pub accuracy: Option<Value>,
    /// Estimator name -> its values (first the primary column, then others to check).
    pub estimates: BTreeMap<String, Vec<Value>>,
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

/// Known column names (lower case, spaces as `_`).
const KNOWN: [&str; 7] = [
    "test",
    "level",
    "scale",
    "soa",
    "model",
    "log",
    "scale_accuracy",
];
/// Estimator columns in report order.
pub const ESTIMATORS: [&str; 2] = ["soa", "model"];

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

/// Parses the header and rows of a scale table.
pub fn parse(raw: &RawTable) -> anyhow::Result<Table> {
    let src = &raw.source;
    let mut cols: Vec<(String, Option<Unit>, String)> = Vec::new(); // (name, unit, header)
    let mut ignored = Vec::new();
    for c in &raw.header {
        let (name, unit) = crate::log::split_unit(&c.text);
        let name = norm_name(name);
        if !KNOWN.contains(&name.as_str()) {
            if !c.text.trim().is_empty() {
                ignored.push(c.text.trim().to_string());
            }
            cols.push((String::new(), None, c.text.clone()));
            continue;
        }
        let unit = match (name.as_str(), unit) {
            ("test" | "level" | "log", None) => None,
            ("test" | "level" | "log", Some(u)) => {
                bail!(
                    "{src}: {}: column `{}` takes no unit, found [{u}]",
                    c.at,
                    c.text.trim()
                )
            }
            (_, None) => bail!(
                "{src}: {}: column `{}` needs its unit in brackets, e.g. `{name} [lb]` ({TABLE_UNITS})",
                c.at,
                c.text.trim()
            ),
            (_, Some(u)) => {
                let unit: Unit = u.parse().map_err(|e| {
                    anyhow::anyhow!("{src}: {}: column `{}`: {e}", c.at, c.text.trim())
                })?;
                if !matches!(unit.quantity(), Quantity::Mass | Quantity::Force) {
                    bail!(
                        "{src}: {}: column `{}`: unit {unit} is not a mass or a force (expected {TABLE_UNITS})",
                        c.at,
                        c.text.trim()
                    );
                }
                Some(unit)
            }
        };
        if matches!(name.as_str(), "test" | "level" | "log")
            && cols.iter().any(|(n, _, _)| *n == name)
        {
            bail!("{src}: {}: a second `{name}` column", c.at);
        }
        if let Some(u) = unit
            && cols.iter().any(|(n, cu, _)| *n == name && *cu == Some(u))
        {
            bail!("{src}: {}: a second `{name} [{u}]` column", c.at);
        }
        cols.push((name, unit, c.text.trim().to_string()));
    }
    if !cols.iter().any(|(n, _, _)| n == "test") {
        bail!(
            "{src}: no `test` column in the header (expected `test`, `scale [UNIT]`, and optionally `soa [UNIT]`, `model [UNIT]`, `log`, `scale_accuracy [UNIT]`)"
        );
    }
    if !cols.iter().any(|(n, _, _)| n == "scale") {
        bail!(
            "{src}: no `scale [UNIT]` column in the header (the truck-scale reading of the whole machine, in {TABLE_UNITS})"
        );
    }
    let mut rows = Vec::new();
    for cells in &raw.rows {
        if cells.iter().all(|c| c.text.trim().is_empty()) {
            continue;
        }
        let at = cells.first().map(|c| c.at.clone()).unwrap_or_default();
        let at_row = at.split(',').next().unwrap_or("").to_string();
        let mut row = Row {
            test: String::new(),
            level: String::new(),
            at: at_row.clone(),
            scale: Vec::new(),
            accuracy: None,
            estimates: BTreeMap::new(),
            log: None,
        };
        let mut level = None;
        for (j, (name, unit, header)) in cols.iter().enumerate() {
            let Some(cell) = cells.get(j) else { continue };
            let text = cell.text.trim();
            if name.is_empty() || text.is_empty() {
                continue;
            }
            match name.as_str() {
                "test" => row.test = text.to_string(),
                "level" => level = Some(text.to_string()),
                "log" => row.log = Some(text.to_string()),
                _ => {
                    // Numbers at the door: NaN, inf and 1e308 are refused (crate::limits).
                    let v: f64 = text
                        .parse()
                        .ok()
                        .filter(|v: &f64| v.is_finite() && v.abs() <= crate::limits::MAX_MAGNITUDE)
                        .ok_or_else(|| {
                            anyhow::anyhow!(
                                "{src}: {} (column `{header}`): expected a finite number of magnitude at most {:e}, found {}",
                                cell.at,
                                crate::limits::MAX_MAGNITUDE,
                                crate::input::quote(text)
                            )
                        })?;
                    let value = Value {
                        value: v,
                        unit: unit.expect("measure columns carry a unit"),
                        decimals: decimals_of(text),
                        column: header.clone(),
                    };
                    match name.as_str() {
                        "scale" => row.scale.push(value),
                        "scale_accuracy" => {
                            if v < 0.0 {
                                bail!(
                                    "{src}: {} (column `{header}`): a scale accuracy is a +- bound, expected a value >= 0, found {text}",
                                    cell.at
                                );
                            }
                            if row.accuracy.is_none() {
                                row.accuracy = Some(value);
                            }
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
        rows.push(row);
    }
    if rows.is_empty() {
        bail!("{src}: the table has a header but no rows");
    }
    let mut estimators: Vec<String> = ESTIMATORS
        .iter()
        .filter(|e| {
            cols.iter().any(|(n, _, _)| n == *e)
                || (**e == "model" && rows.iter().any(|r| r.log.is_some()))
        })
        .map(|s| s.to_string())
        .collect();
    estimators.dedup();
    Ok(Table {
        source: src.clone(),
        rows,
        estimators,
        ignored,
    })
}

/// A payload estimated from a log: a mass (kg, the model's -Fz / g with the machine
/// file's g) with its standard uncertainty. It is compared as a weight through the
/// same `g` convention as the scale's masses, so the errors do not depend on `--g`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LogEstimate {
    pub kg: f64,
    pub u_kg: f64,
}

/// Detection settings of the scale test (from the bundled defaults file).
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ScaleSettings {
    /// An estimator reading above this fraction of its largest value says "loaded":
    /// a lightest row that every estimator calls loaded is not an empty row.
    pub empty_fraction: f64,
    /// A model value in the table and the estimate from its log disagree when they
    /// differ by more than this many standard uncertainties (plus the rounding).
    pub disagree_sigmas: f64,
}

/// One estimator's result on one row.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EstimatorResult {
    /// The payload it gave (kN).
    pub kn: f64,
    /// Its standard uncertainty (kN), where known (estimates from logs).
    pub u_kn: Option<f64>,
    /// `table` or `log`.
    pub from: &'static str,
    /// estimate - scale payload (kN).
    pub error_kn: f64,
    /// Uncertainty of the error (kN): scale payload's and the estimate's in quadrature.
    pub error_u_kn: Option<f64>,
    /// % of the scale payload; None for the empty row.
    pub error_pct: Option<f64>,
    pub error_pct_u: Option<f64>,
    /// % of the largest scale payload.
    pub error_pct_full: f64,
    pub error_pct_full_u: Option<f64>,
}

/// One row's results.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RowResult {
    pub test: String,
    pub level: String,
    pub at: String,
    /// The scale reading as written (its first scale column) and its unit.
    pub scale_reading: f64,
    pub scale_unit: String,
    /// The reading as a weight (kN).
    pub scale_reading_kn: f64,
    /// Reading - tare reading (kN); 0 for the tare row.
    pub scale_payload_kn: f64,
    /// sqrt(u_reading^2 + u_tare^2) (kN); 0 for the tare row; None without an accuracy.
    pub scale_payload_u_kn: Option<f64>,
    pub is_tare: bool,
    pub estimates: BTreeMap<String, EstimatorResult>,
    pub flags: Vec<String>,
}

/// Bias and repeatability of one estimator at one load level weighed n >= 2 times.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LevelStats {
    pub level: String,
    pub estimator: String,
    pub n: usize,
    pub mean_scale_payload_kn: f64,
    /// Mean error (kN) and in % of the mean scale payload (None at the empty level).
    pub bias_kn: f64,
    pub bias_pct: Option<f64>,
    /// Sample standard deviation of the errors (kN, %), n - 1 in the denominator.
    pub repeatability_std_kn: f64,
    pub repeatability_std_pct: Option<f64>,
    /// max - min of the errors (kN).
    pub range_kn: f64,
}

/// One estimator over the loaded rows.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EstimatorSummary {
    pub estimator: String,
    /// Loaded rows (all but the tare row) with a value.
    pub n: usize,
    pub min_error_pct: Option<f64>,
    pub max_error_pct: Option<f64>,
    pub mean_abs_error_pct: Option<f64>,
    pub max_abs_error_pct: Option<f64>,
    pub rms_error_pct: Option<f64>,
    /// Mean signed error in % of reading over the loaded rows.
    pub mean_error_pct: Option<f64>,
    /// Over every row with a value, the empty row included.
    pub max_abs_error_pct_full: Option<f64>,
    pub rms_error_kn: Option<f64>,
}

/// The whole result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    pub tare_test: String,
    /// How the tare row was chosen: `named empty` or `lightest scale reading`.
    pub tare_rule: String,
    pub tare_reading_kn: f64,
    /// The largest scale payload (kN): the "full scale" of the `_error_pct_full` columns.
    pub full_scale_payload_kn: f64,
    pub conventions: Conventions,
    pub estimators: Vec<EstimatorSummary>,
    /// Levels weighed more than once.
    pub levels: Vec<LevelStats>,
    /// Rows with at least one flag.
    pub flagged_rows: usize,
}

/// Results of a scale test.
#[derive(Debug, Clone, PartialEq)]
pub struct ScaleResult {
    pub rows: Vec<RowResult>,
    pub estimators: Vec<String>,
    pub summary: Summary,
}

fn fmt_num(v: f64, decimals: Option<i32>) -> String {
    let d = decimals.unwrap_or(3).clamp(0, 9) as usize;
    format!("{v:.d$}")
}

/// Flags every further column of a quantity (`alts`) that disagrees with the first
/// one converted into its unit, saying what it would be (and whether a common other
/// convention explains the difference).
fn check_alts(conv: &Conventions, first: &Value, alts: &[Value], flags: &mut Vec<String>) {
    for alt in alts {
        let convert = |c: &Conventions| c.from_kn(c.to_kn(first.value, first.unit), alt.unit);
        let want = convert(conv);
        // Both values are rounded as written: half a last digit of each.
        let first_rounding = conv
            .from_kn(conv.to_kn(first.rounding(), first.unit), alt.unit)
            .abs();
        let tol = alt.rounding() + first_rounding + 1e-9 * want.abs().max(1.0);
        if (want - alt.value).abs() <= tol {
            continue;
        }
        let shown = alt.decimals.or(Some(2));
        let mut msg = format!(
            "{} {} disagrees with {} {}: it would be {} {} ({} kg/lb, g {} m/s^2)",
            alt.column,
            fmt_num(alt.value, alt.decimals),
            first.column,
            fmt_num(first.value, first.decimals),
            fmt_num(want, shown),
            alt.unit,
            conv.kg_per_lb,
            conv.g
        );
        for (kpl, g, what) in [
            (0.453_592_37, conv.g, "the exact pound, 0.45359237 kg/lb"),
            (conv.kg_per_lb, 9.806_65, "standard gravity, 9.80665 m/s^2"),
            (
                0.453_592_37,
                9.806_65,
                "the exact pound and standard gravity",
            ),
        ] {
            let c2 = Conventions { kg_per_lb: kpl, g };
            if c2 != *conv && (convert(&c2) - alt.value).abs() <= tol {
                msg += &format!("; it agrees with {what}");
                break;
            }
        }
        // A value off by a factor of a unit conversion was probably written in the wrong unit.
        for u in [Unit::Lb, Unit::Kg, Unit::N, Unit::KN] {
            if u != alt.unit {
                let other = conv.from_kn(conv.to_kn(first.value, first.unit), u);
                if (other - alt.value).abs() <= tol.max(1e-3 * other.abs()) {
                    msg +=
                        &format!("; it matches the reading in {u}, so it may be in the wrong unit");
                    break;
                }
            }
        }
        flags.push(msg);
    }
}

/// Evaluates a parsed table. `logs` holds the payload estimated from a row's log (by row index).
pub fn evaluate(
    t: &Table,
    logs: &BTreeMap<usize, LogEstimate>,
    conv: Conventions,
    settings: &ScaleSettings,
) -> anyhow::Result<ScaleResult> {
    let src = &t.source;
    if !(conv.kg_per_lb.is_finite() && conv.kg_per_lb > 0.0 && conv.g.is_finite() && conv.g > 0.0) {
        bail!(
            "--kg-per-lb {} and --g {} must be positive numbers",
            conv.kg_per_lb,
            conv.g
        );
    }
    let reading_kn: Vec<f64> = t
        .rows
        .iter()
        .map(|r| conv.to_kn(r.scale[0].value, r.scale[0].unit))
        .collect();
    // The estimator values of each row (the log's estimate wins over a model cell).
    let est_of = |i: usize, name: &str| -> Option<(f64, Option<f64>, &'static str)> {
        if name == "model"
            && let Some(l) = logs.get(&i)
        {
            return Some((
                conv.to_kn(l.kg, Unit::Kg),
                Some(conv.to_kn(l.u_kg, Unit::Kg)),
                "log",
            ));
        }
        t.rows[i]
            .estimates
            .get(name)
            .and_then(|v| v.first())
            .map(|v| (conv.to_kn(v.value, v.unit), None, "table"))
    };

    // Tare row.
    let named: Vec<usize> = (0..t.rows.len())
        .filter(|&i| is_empty_name(&t.rows[i].test))
        .collect();
    let (tare, rule) = if let Some(&i) = named.first() {
        (i, "named empty")
    } else {
        let mut best = 0;
        for i in 1..t.rows.len() {
            if reading_kn[i] < reading_kn[best] {
                best = i;
            }
        }
        (best, "lightest scale reading")
    };
    if t.rows.len() < 2 {
        bail!(
            "{src}: one row only (\"{}\"): a scale test needs the empty-bucket weighing and at least one loaded one, since the scale weighs the whole machine and the payload is the difference",
            t.rows[0].test
        );
    }
    if named.is_empty() {
        // The lightest row is the empty row only if the estimators do not call it loaded.
        let mut loaded = Vec::new();
        let mut checked = 0;
        for name in &t.estimators {
            let Some((v, _, _)) = est_of(tare, name) else {
                continue;
            };
            let max = (0..t.rows.len())
                .filter_map(|i| est_of(i, name))
                .map(|e| e.0)
                .fold(f64::NEG_INFINITY, f64::max);
            checked += 1;
            if max > 0.0 && v > settings.empty_fraction * max {
                loaded.push(format!(
                    "{name} says {v:.2} kN ({:.0} % of its largest, {max:.2} kN)",
                    100.0 * v / max
                ));
            }
        }
        if checked > 0 && loaded.len() == checked {
            bail!(
                "{src}: no empty row: no test is named \"empty\" and the lightest row, \"{}\" ({}), carries a load: {}; add the empty-bucket weighing (the scale weighs the whole machine, so the payload is the difference from it) or name the empty row \"empty\"",
                t.rows[tare].test,
                t.rows[tare].at,
                loaded.join(", ")
            );
        }
        if checked == 0 {
            bail!(
                "{src}: no empty row: no test is named \"empty\" and no estimator value on the lightest row, \"{}\" ({}), confirms it is empty; name the empty-bucket weighing \"empty\"",
                t.rows[tare].test,
                t.rows[tare].at
            );
        }
    }
    let acc_kn = |i: usize| {
        t.rows[i]
            .accuracy
            .as_ref()
            .map(|a| conv.to_kn(a.value, a.unit).abs())
    };
    let tare_kn = reading_kn[tare];
    let payload: Vec<f64> = reading_kn.iter().map(|r| r - tare_kn).collect();
    let payload_u: Vec<Option<f64>> = (0..t.rows.len())
        .map(|i| {
            if i == tare {
                Some(0.0)
            } else {
                match (acc_kn(i), acc_kn(tare)) {
                    (Some(a), Some(b)) => Some(a.hypot(b)),
                    _ => None,
                }
            }
        })
        .collect();
    let full = payload.iter().copied().fold(0.0, f64::max);
    if full <= 0.0 {
        bail!(
            "{src}: no loaded row: every scale reading is at or below the tare row's (\"{}\", {:.2} kN)",
            t.rows[tare].test,
            tare_kn
        );
    }

    let mut rows = Vec::new();
    for (i, r) in t.rows.iter().enumerate() {
        let mut flags = Vec::new();
        let s = payload[i];
        let us = payload_u[i];
        // Self-checks: raw vs converted.
        check_alts(&conv, &r.scale[0], &r.scale[1..], &mut flags);
        if r.scale[0].value <= 0.0 {
            flags.push(format!(
                "scale reading {} {} is not positive: the scale weighs the whole machine",
                fmt_num(r.scale[0].value, r.scale[0].decimals),
                r.scale[0].unit
            ));
        }
        if i != tare && s < 0.0 {
            let mut msg = format!(
                "scale payload {s:.2} kN is negative: the reading is below the empty row's (\"{}\")",
                t.rows[tare].test
            );
            // A reading written in another unit than its column's?
            let v = &r.scale[0];
            for u in [Unit::Lb, Unit::Kg, Unit::KN, Unit::N] {
                let p = conv.to_kn(v.value, u) - tare_kn;
                if u != v.unit && p >= 0.0 && p <= 1.5 * full {
                    msg += &format!(
                        "; read as {u} ({} {u}) it would be a payload of {p:.2} kN",
                        fmt_num(v.value, v.decimals)
                    );
                    break;
                }
            }
            flags.push(msg);
        }
        if i != tare && is_empty_name(&r.test) {
            flags.push(format!(
                "a second empty row: the tare is \"{}\" ({}); this one's payload {s:.2} kN shows the drift between the two",
                t.rows[tare].test, t.rows[tare].at
            ));
        }
        let mut estimates = BTreeMap::new();
        for name in &t.estimators {
            let Some((e, ue, from)) = est_of(i, name) else {
                continue;
            };
            let values = r
                .estimates
                .get(name.as_str())
                .map(|v| v.as_slice())
                .unwrap_or(&[]);
            if from == "log" {
                // A model value in the table is checked against the log's estimate.
                for v in values {
                    let want = conv.from_kn(e, v.unit);
                    let u = ue.unwrap_or(0.0) / conv.to_kn(1.0, v.unit);
                    if (want - v.value).abs()
                        > settings.disagree_sigmas * u + v.rounding() + 1e-9 * want.abs().max(1.0)
                    {
                        flags.push(format!(
                            "{} {} disagrees with the estimate from the log {}: it would be {} {} (+- {} {})",
                            v.column,
                            fmt_num(v.value, v.decimals),
                            r.log.as_deref().unwrap_or(""),
                            fmt_num(want, v.decimals.or(Some(2))),
                            v.unit,
                            fmt_num(u, v.decimals.or(Some(2))),
                            v.unit
                        ));
                    }
                }
            } else if let Some(first) = values.first() {
                check_alts(&conv, first, &values[1..], &mut flags);
            }
            if i != tare && e < 0.0 {
                flags.push(format!(
                    "{name} payload {e:.2} kN is negative: a load in the bucket weighs down"
                ));
            }
            if i == tare && e.abs() > settings.empty_fraction * full {
                flags.push(format!(
                    "{name} says {e:.2} kN on the empty row, {:.0} % of the largest scale payload",
                    100.0 * e.abs() / full
                ));
            }
            let err = e - s;
            let err_u = match (us, ue) {
                (Some(a), Some(b)) => Some(a.hypot(b)),
                (Some(a), None) => Some(a),
                (None, Some(b)) => Some(b),
                (None, None) => None,
            };
            let (pct, pct_u) = if i == tare || s <= 0.0 {
                (None, None)
            } else {
                // d/ds (e - s)/s = -e / s^2; d/de = 1/s.
                let u = match (us, ue) {
                    (None, None) => None,
                    _ => {
                        Some(100.0 * (ue.unwrap_or(0.0) / s).hypot(e * us.unwrap_or(0.0) / (s * s)))
                    }
                };
                (Some(100.0 * err / s), u)
            };
            estimates.insert(
                name.clone(),
                EstimatorResult {
                    kn: e,
                    u_kn: ue,
                    from,
                    error_kn: err,
                    error_u_kn: err_u,
                    error_pct: pct,
                    error_pct_u: pct_u,
                    error_pct_full: 100.0 * err / full,
                    error_pct_full_u: err_u.map(|u| 100.0 * u / full),
                },
            );
        }
        rows.push(RowResult {
            test: r.test.clone(),
            level: r.level.clone(),
            at: r.at.clone(),
            scale_reading: r.scale[0].value,
            scale_unit: r.scale[0].unit.to_string(),
            scale_reading_kn: reading_kn[i],
            scale_payload_kn: s,
            scale_payload_u_kn: us,
            is_tare: i == tare,
            estimates,
            flags,
        });
    }

    // Summaries.
    let mut est_sum = Vec::new();
    for name in &t.estimators {
        let loaded: Vec<&EstimatorResult> = rows
            .iter()
            .filter(|r| !r.is_tare)
            .filter_map(|r| r.estimates.get(name))
            .collect();
        let pcts: Vec<f64> = loaded.iter().filter_map(|e| e.error_pct).collect();
        let all: Vec<&EstimatorResult> =
            rows.iter().filter_map(|r| r.estimates.get(name)).collect();
        let opt = |v: f64| if pcts.is_empty() { None } else { Some(v) };
        let n = pcts.len() as f64;
        est_sum.push(EstimatorSummary {
            estimator: name.clone(),
            n: loaded.len(),
            min_error_pct: opt(pcts.iter().copied().fold(f64::INFINITY, f64::min)),
            max_error_pct: opt(pcts.iter().copied().fold(f64::NEG_INFINITY, f64::max)),
            mean_abs_error_pct: opt(pcts.iter().map(|p| p.abs()).sum::<f64>() / n),
            max_abs_error_pct: opt(pcts.iter().map(|p| p.abs()).fold(0.0, f64::max)),
            rms_error_pct: opt((pcts.iter().map(|p| p * p).sum::<f64>() / n).sqrt()),
            mean_error_pct: opt(pcts.iter().sum::<f64>() / n),
            max_abs_error_pct_full: if all.is_empty() {
                None
            } else {
                Some(
                    all.iter()
                        .map(|e| e.error_pct_full.abs())
                        .fold(0.0, f64::max),
                )
            },
            rms_error_kn: if loaded.is_empty() {
                None
            } else {
                Some(
                    (loaded.iter().map(|e| e.error_kn * e.error_kn).sum::<f64>()
                        / loaded.len() as f64)
                        .sqrt(),
                )
            },
        });
    }
    let mut level_names: Vec<&str> = Vec::new();
    for r in &rows {
        if !level_names.contains(&r.level.as_str()) {
            level_names.push(&r.level);
        }
    }
    let mut levels = Vec::new();
    for lv in level_names {
        let members: Vec<&RowResult> = rows.iter().filter(|r| r.level == lv).collect();
        for name in &t.estimators {
            let errs: Vec<(f64, f64)> = members
                .iter()
                .filter_map(|r| {
                    r.estimates
                        .get(name)
                        .map(|e| (e.error_kn, r.scale_payload_kn))
                })
                .collect();
            if errs.len() < 2 {
                continue;
            }
            let n = errs.len() as f64;
            let mean = errs.iter().map(|e| e.0).sum::<f64>() / n;
            let mean_s = errs.iter().map(|e| e.1).sum::<f64>() / n;
            let sd = (errs.iter().map(|e| (e.0 - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
            let (lo, hi) = errs
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), e| {
                    (a.min(e.0), b.max(e.0))
                });
            let pct = |v: f64| {
                if mean_s > 0.0 && !is_empty_name(lv) {
                    Some(100.0 * v / mean_s)
                } else {
                    None
                }
            };
            levels.push(LevelStats {
                level: lv.to_string(),
                estimator: name.clone(),
                n: errs.len(),
                mean_scale_payload_kn: mean_s,
                bias_kn: mean,
                bias_pct: pct(mean),
                repeatability_std_kn: sd,
                repeatability_std_pct: pct(sd),
                range_kn: hi - lo,
            });
        }
    }
    let flagged_rows = rows.iter().filter(|r| !r.flags.is_empty()).count();
    Ok(ScaleResult {
        summary: Summary {
            tare_test: t.rows[tare].test.clone(),
            tare_rule: rule.to_string(),
            tare_reading_kn: tare_kn,
            full_scale_payload_kn: full,
            conventions: conv,
            estimators: est_sum,
            levels,
            flagged_rows,
        },
        rows,
        estimators: t.estimators.clone(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn raw(text: &str) -> RawTable {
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
        RawTable {
            source: "t.csv".into(),
            header,
            rows: lines.collect(),
        }
    }

    fn settings() -> ScaleSettings {
        crate::analysis::payload::Defaults::bundled().scale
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
    fn lb_to_kn_is_the_thesis_conversion() {
        // W = 0.4536 * lb * g / 1000 (docs/model.md §13): 1000 lb = 4.449816 kN.
        let c = Conventions::default();
        assert!((c.to_kn(1000.0, Unit::Lb) - 4.449816).abs() < 1e-12);
        assert!((c.to_kn(1000.0, Unit::Kg) - 9.81).abs() < 1e-12);
        assert_eq!(c.to_kn(1500.0, Unit::N), 1.5);
        assert!((c.from_kn(c.to_kn(123.0, Unit::Lb), Unit::Lb) - 123.0).abs() < 1e-12);
    }

    #[test]
    fn the_lightest_row_tares_when_the_estimators_call_it_empty() {
        // No row named empty; "tare" is the lightest and its soa reading 0.
        let t = parse(&raw(
            "test,scale [kg],soa [kg]\nload,17000,1010\ntare,16000,0\n",
        ))
        .unwrap();
        let r = evaluate(&t, &BTreeMap::new(), Conventions::default(), &settings()).unwrap();
        assert_eq!(r.summary.tare_test, "tare");
        assert_eq!(r.summary.tare_rule, "lightest scale reading");
        // 1000 kg payload, soa 1010 kg: +1 % of reading.
        let e = &r.rows[0].estimates["soa"];
        assert!((e.error_pct.unwrap() - 1.0).abs() < 1e-12);
        assert!(r.rows[1].estimates["soa"].error_pct.is_none());
    }

    #[test]
    fn bad_headers_and_cells_name_the_place() {
        let e = parse(&raw("test,scale\nempty,1\n"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("needs its unit") && e.contains("row 1, column 2"),
            "{e}"
        );
        let e = parse(&raw("test,scale [bar]\nempty,1\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("not a mass or a force"), "{e}");
        let e = parse(&raw("test,scale [lb]\nempty,n/a\n"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("row 2, column 2") && e.contains("\"n/a\""),
            "{e}"
        );
        let e = parse(&raw("name,scale [lb]\nempty,1\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("no `test` column"), "{e}");
    }

    #[test]
    fn impossible_values_are_flagged() {
        // "low" weighs less than the empty machine: its payload would be negative.
        let t = parse(&raw(
            "test,scale [lb],soa [lb]\nempty,35000,0\nlow,34900,-50\nfull,44900,9900\n",
        ))
        .unwrap();
        let r = evaluate(&t, &BTreeMap::new(), Conventions::default(), &settings()).unwrap();
        let f = r.rows[1].flags.join(" | ");
        assert!(f.contains("scale payload") && f.contains("negative"), "{f}");
        assert!(f.contains("soa payload") && f.contains("negative"), "{f}");
        assert!(r.rows[2].flags.is_empty());
        // 20000 written in a lb column for a machine of 35000 lb: as kg it is 44092 lb,
        // a payload of (20000 x 9.81 - 35000 x 0.4536 x 9.81) / 1000 = 40.456 kN.
        let t = parse(&raw("test,scale [lb]\nempty,35000\nkg,20000\nfull,44900\n")).unwrap();
        let r = evaluate(&t, &BTreeMap::new(), Conventions::default(), &settings());
        let r = r.unwrap();
        let f = r.rows[1].flags.join(" | ");
        assert!(
            f.contains("read as kg (20000 kg) it would be a payload of 40.46 kN"),
            "{f}"
        );
    }

    #[test]
    fn one_row_is_not_a_scale_test() {
        let t = parse(&raw("test,scale [lb]\nempty,35000\n")).unwrap();
        let e = evaluate(&t, &BTreeMap::new(), Conventions::default(), &settings())
            .unwrap_err()
            .to_string();
        assert!(e.contains("one row only"), "{e}");
    }
}
