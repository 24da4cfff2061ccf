//! A scale test's outputs: a readable text table, Markdown, CSV (units in the
//! headers, blank where not defined) and the JSON document (SI: masses in kg, keys
//! with `_kg`/`_pct`). Payloads in the text, Markdown and CSV are in the shown unit
//! (`--unit`: kg, t or kN); errors in % of the reading (the scale payload) unless
//! the column says `% of full` (of the largest scale payload).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Serialize;

use super::evaluate::{EstimatorResult, RowResult, ScaleResult, Summary};
use super::{Conventions, LogEstimate, Row, Shown};
use crate::console::Note;
use crate::model::ModelKind;

/// What `scale-test` prints on stdout (`--format`): one of its four files.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum TableFormat {
    /// A readable table with units.
    #[default]
    Text,
    /// JSON (masses in kg): `rows` (`test`, `scale_payload_kg`, `<name>_payload_kg`, `<name>_error_pct`, ..., `flags`), `summary`, `logs`.
    Json,
    /// A Markdown table.
    Markdown,
    /// CSV, units in the headers.
    Csv,
}

impl TableFormat {
    /// This format's text among the four outputs of [`files`].
    pub fn pick<'a>(self, files: &'a [(&str, String); 4]) -> &'a str {
        let [text, md, csv, js] = files;
        match self {
            TableFormat::Text => &text.1,
            TableFormat::Json => &js.1,
            TableFormat::Markdown => &md.1,
            TableFormat::Csv => &csv.1,
        }
    }
}

/// `reports/scale-test/<table file stem>/`
pub fn default_out(table: &Path) -> PathBuf {
    PathBuf::from("reports/scale-test").join(stem(table))
}

/// The table's file stem ("" for none).
fn stem(table: &Path) -> String {
    table
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// What the outputs say besides the result.
pub struct Page<'a> {
    pub title: String,
    pub source: &'a str,
    /// The model that weighed the logs, if any ("model: analytical (with minor masses) on M").
    pub model: Option<&'a str>,
    pub synthetic: bool,
    pub unit: Shown,
}

impl<'a> Page<'a> {
    /// The page of the table file `table` as read from `source` (synthetic when its
    /// name says so): its [`title`] (of the file stem), the `model` note, the `unit`.
    pub fn new(table: &Path, source: &'a str, model: Option<&'a str>, unit: Shown) -> Page<'a> {
        let synthetic = crate::log::synthetic::of_name(source).is_synthetic();
        Page {
            title: title(&stem(table), synthetic),
            source,
            model,
            synthetic,
            unit,
        }
    }
}

/// The model used for the logs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LogModel {
    pub model: ModelKind,
    pub minor_masses: bool,
}

impl LogModel {
    /// The model's options (the link and cylinder masses in or not).
    pub fn options(self) -> crate::model::Options {
        crate::model::Options {
            minor_masses: self.minor_masses,
        }
    }
}

/// One log's estimate, by test.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LogRow {
    pub test: String,
    pub log: String,
    pub estimate: LogEstimate,
}

/// The JSON document.
#[derive(Debug, Clone, Serialize)]
pub struct Document<'a> {
    pub table: &'a str,
    pub synthetic: bool,
    pub model: Option<&'a str>,
    pub log_model: LogModel,
    /// The unit of the text, Markdown and CSV outputs and the figure (JSON: kg).
    pub shown_unit: Shown,
    pub estimators: &'a [String],
    pub rows: &'a [RowResult],
    pub summary: &'a Summary,
    pub logs: Vec<LogRow>,
}

fn est_label(name: &str) -> &str {
    match name {
        "soa" => "soa (machine's own system)",
        "model" => "model (loadercal)",
        other => other,
    }
}

fn opt(v: Option<f64>, d: usize) -> String {
    v.map(|v| format!("{v:.d$}")).unwrap_or_else(|| "-".into())
}

/// A mass in the shown unit, as text.
fn mass(kg: f64, c: &Page, conv: &Conventions) -> String {
    let d = c.unit.decimals();
    format!("{:.d$}", c.unit.of_kg(kg, conv))
}

fn header_lines(r: &ScaleResult, c: &Page) -> Vec<String> {
    let s = &r.summary;
    let conv = &s.conventions;
    let u = c.unit.label();
    let mut v = vec![
        format!("table: {}", c.source),
        format!(
            "conventions: {} kg/lb, g = {} m/s^2 (for N and kN); payloads in {u}",
            conv.kg_per_lb, conv.g
        ),
        format!(
            "tare: \"{}\" ({}), {} {u}; full scale (largest payload) {} {u}",
            s.tare_test,
            s.tare_rule,
            mass(s.tare_reading_kg, c, conv),
            mass(s.full_scale_payload_kg, c, conv)
        ),
        format!(
            "scale accuracy: a limit, {}; uncertainties are standard (k = {})",
            s.scale_accuracy_distribution, s.coverage_k
        ),
    ];
    if let Some(m) = c.model {
        v.push(m.to_string());
    }
    if c.synthetic {
        v.push("SYNTHETIC data (made by loadercal synth)".into());
    }
    v
}

fn fit_line_text(f: &super::stats::Fit, c: &Page, conv: &Conventions) -> String {
    let u = c.unit.label();
    let se =
        |v: Option<f64>, scale: &dyn Fn(f64) -> String| v.map(scale).unwrap_or_else(|| "-".into());
    format!(
        "offset {} {u} (SE {}, u {}), gain {:.5} (SE {}, u {}) over {} rows, residual RMS {} {u}",
        mass(f.offset_kg, c, conv),
        se(f.offset_se_kg, &|v| mass(v, c, conv)),
        se(f.offset_u_kg, &|v| mass(v, c, conv)),
        f.gain,
        se(f.gain_se, &|v| format!("{v:.5}")),
        se(f.gain_u, &|v| format!("{v:.5}")),
        f.n,
        mass(f.residual_rms_kg, c, conv)
    )
}

/// The summary lines (estimators, levels, comparisons).
pub fn summary_lines(r: &ScaleResult, c: &Page) -> Vec<String> {
    let conv = &r.summary.conventions;
    let u = c.unit.label();
    let mut v = Vec::new();
    for e in &r.summary.estimators {
        v.push(format!(
            "{}: {} loaded rows; raw error of reading {} .. {} % (mean |error| {} %, RMS {} %, mean {} %); max |error| of full scale {} %",
            est_label(&e.estimator),
            e.n,
            opt(e.min_error_pct, 2),
            opt(e.max_error_pct, 2),
            opt(e.mean_abs_error_pct, 2),
            opt(e.rms_error_pct, 2),
            opt(e.mean_error_pct, 2),
            opt(e.max_abs_error_pct_full, 2)
        ));
        if let Some(t) = &e.tared {
            v.push(format!(
                "{}: empty-tared error of reading {:.2} .. {:.2} % (RMS {:.2} %)",
                e.estimator, t.min_error_pct, t.max_error_pct, t.rms_error_pct
            ));
        }
        if let Some(f) = &e.fit {
            v.push(format!("{}: {}", e.estimator, fit_line_text(f, c, conv)));
        }
    }
    for l in &r.summary.levels {
        v.push(format!(
            "level \"{}\", {}: {} weighings, bias {} {u} ({} %), repeatability (std) {} {u} ({} %), range {} {u}",
            l.level,
            l.estimator,
            l.n,
            mass(l.bias_kg, c, conv),
            opt(l.bias_pct, 2),
            mass(l.repeatability_std_kg, c, conv),
            opt(l.repeatability_std_pct, 2),
            mass(l.range_kg, c, conv)
        ));
    }
    for k in &r.summary.comparisons {
        v.push(format!(
            "{} - {}: mean difference {} {u}; {}",
            k.a,
            k.b,
            mass(k.mean_difference_kg, c, conv),
            k.statement
        ));
    }
    v
}

/// Per-estimator text columns: (header, cell of an estimate).
type ColFn<'a> = Box<dyn Fn(&EstimatorResult) -> String + 'a>;

fn estimator_columns<'a>(
    r: &ScaleResult,
    name: &str,
    c: &'a Page,
    conv: &'a Conventions,
) -> Vec<(String, ColFn<'a>)> {
    let u = c.unit.label();
    let mut cols: Vec<(String, ColFn)> = vec![(
        format!("{name} [{u}]"),
        Box::new(move |e: &EstimatorResult| mass(e.payload_kg, c, conv)),
    )];
    if r.rows
        .iter()
        .any(|x| x.estimates.get(name).is_some_and(|e| e.u_kg.is_some()))
    {
        cols.push((
            format!("{name} +- [{u}]"),
            Box::new(move |e: &EstimatorResult| {
                e.u_kg
                    .map(|v| mass(v, c, conv))
                    .unwrap_or_else(|| "-".into())
            }),
        ));
    }
    cols.push((
        format!("{name} error [%]"),
        Box::new(|e: &EstimatorResult| opt(e.error_pct, 2)),
    ));
    cols.push((
        format!("{name} +- [%]"),
        Box::new(|e: &EstimatorResult| opt(e.error_pct_u, 2)),
    ));
    cols.push((
        format!("{name} tared [%]"),
        Box::new(|e: &EstimatorResult| opt(e.tared_error_pct, 2)),
    ));
    cols.push((
        format!("{name} error [% full]"),
        Box::new(|e: &EstimatorResult| format!("{:.2}", e.error_pct_full)),
    ));
    cols
}

/// Aligns columns of text: the first left, the others right.
fn aligned(cols: &[(String, Vec<String>)]) -> String {
    let widths: Vec<usize> = cols
        .iter()
        .map(|(h, v)| {
            v.iter()
                .map(|s| s.chars().count())
                .chain([h.chars().count()])
                .max()
                .unwrap_or(0)
        })
        .collect();
    let line = |cells: Vec<&str>| -> String {
        let mut out = String::new();
        for (k, (cell, w)) in cells.iter().zip(&widths).enumerate() {
            if k == 0 {
                out += &format!("{cell:<w$}");
            } else {
                out += &format!("  {cell:>w$}");
            }
        }
        out.trim_end().to_string() + "\n"
    };
    let n = cols.first().map(|c| c.1.len()).unwrap_or(0);
    let mut s = line(cols.iter().map(|(h, _)| h.as_str()).collect());
    for i in 0..n {
        s += &line(cols.iter().map(|(_, v)| v[i].as_str()).collect());
    }
    s
}

/// The table as text.
pub fn text_table(r: &ScaleResult, c: &Page) -> String {
    let conv = &r.summary.conventions;
    let u = c.unit.label();
    let mut cols: Vec<(String, Vec<String>)> = vec![
        (
            "test".into(),
            r.rows.iter().map(|x| x.test.clone()).collect(),
        ),
        (
            "scale reading".into(),
            r.rows
                .iter()
                .map(|x| format!("{} {}", x.scale_reading, x.scale_unit))
                .collect(),
        ),
        (
            format!("payload [{u}]"),
            r.rows
                .iter()
                .map(|x| mass(x.scale_payload_kg, c, conv))
                .collect(),
        ),
        (
            format!("payload +- [{u}]"),
            r.rows
                .iter()
                .map(|x| {
                    x.scale_payload_u_kg
                        .map(|v| mass(v, c, conv))
                        .unwrap_or_else(|| "-".into())
                })
                .collect(),
        ),
    ];
    for name in &r.estimators {
        for (h, f) in estimator_columns(r, name, c, conv) {
            let cells = r
                .rows
                .iter()
                .map(|x| x.estimates.get(name).map(&f).unwrap_or_else(|| "-".into()))
                .collect();
            cols.push((h, cells));
        }
    }
    let mut notes = Vec::new();
    let flags: Vec<String> = r
        .rows
        .iter()
        .map(|x| {
            x.flags
                .iter()
                .map(|f| {
                    notes.push(f.clone());
                    format!("[{}]", notes.len())
                })
                .collect::<String>()
        })
        .collect();
    cols.push(("flags".into(), flags));
    let mut s = format!("{}\n", c.title);
    for l in header_lines(r, c) {
        s += &format!("{l}\n");
    }
    s += "\n";
    s += &aligned(&cols);
    s += "\nerror = (estimate - scale payload) / scale payload; tared = the estimate less its own empty-row reading; % full = of the largest scale payload; +- = standard uncertainty (k = 1) from the scale's accuracy (rectangular; reading and tare in quadrature) and the log estimate's\n";
    for l in summary_lines(r, c) {
        s += &format!("{l}\n");
    }
    if !notes.is_empty() {
        s += "\nflags:\n";
        for (k, n) in notes.iter().enumerate() {
            s += &format!("[{}] {n}\n", k + 1);
        }
    }
    s
}

/// The table as Markdown.
pub fn markdown_table(r: &ScaleResult, c: &Page) -> String {
    let conv = &r.summary.conventions;
    let u = c.unit.label();
    let mut s = format!("# {}\n\n", c.title);
    for l in header_lines(r, c) {
        s += &format!("- {l}\n");
    }
    s += &format!("\n| test | scale reading | scale payload [{u}] | +- [{u}] |");
    let mut sep = String::from("|---|---:|---:|---:|");
    for name in &r.estimators {
        s += &format!(
            " {name} [{u}] | {name} error [% of reading] | {name} tared [% of reading] | {name} error [% of full] |"
        );
        sep += "---:|---:|---:|---:|";
    }
    s += &format!(" flags |\n{sep}---|\n");
    for x in &r.rows {
        s += &format!(
            "| {} | {} {} | {} | {} |",
            x.test.replace('|', "\\|"),
            x.scale_reading,
            x.scale_unit,
            mass(x.scale_payload_kg, c, conv),
            x.scale_payload_u_kg
                .map(|v| mass(v, c, conv))
                .unwrap_or_else(|| "-".into())
        );
        for name in &r.estimators {
            s += &match x.estimates.get(name) {
                Some(e) => format!(
                    " {}{} | {}{} | {} | {:.2} |",
                    mass(e.payload_kg, c, conv),
                    e.u_kg
                        .map(|v| format!(" +- {}", mass(v, c, conv)))
                        .unwrap_or_default(),
                    opt(e.error_pct, 2),
                    e.error_pct_u
                        .map(|v| format!(" +- {v:.2}"))
                        .unwrap_or_default(),
                    opt(e.tared_error_pct, 2),
                    e.error_pct_full
                ),
                None => " - | - | - | - |".into(),
            };
        }
        s += &format!(" {} |\n", x.flags.join("; ").replace('|', "\\|"));
    }
    s += "\n";
    for l in summary_lines(r, c) {
        s += &format!("- {l}\n");
    }
    s
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// The table as CSV (payloads in the shown unit, named in the headers; blank where not defined).
pub fn csv_table(r: &ScaleResult, c: &Page) -> String {
    let conv = &r.summary.conventions;
    let u = c.unit.label();
    let m = |kg: f64| format!("{}", c.unit.of_kg(kg, conv));
    let om = |kg: Option<f64>| kg.map(m).unwrap_or_default();
    let on = |v: Option<f64>| v.map(|v| format!("{v}")).unwrap_or_default();
    let mut h: Vec<String> = ["test", "level", "scale reading", "scale unit"]
        .map(String::from)
        .to_vec();
    h.extend([
        format!("scale reading [{u}]"),
        format!("scale payload [{u}]"),
        format!("scale payload u [{u}]"),
    ]);
    for n in &r.estimators {
        for col in [
            format!("[{u}]"),
            format!("u [{u}]"),
            format!("error [{u}]"),
            "error [% of reading]".into(),
            "error u [% of reading]".into(),
            "error [% of full]".into(),
            format!("tared error [{u}]"),
            "tared error [% of reading]".into(),
        ] {
            h.push(format!("{n} {col}"));
        }
    }
    h.push("flags".into());
    let mut s = h.iter().map(|x| csv_field(x)).collect::<Vec<_>>().join(",") + "\n";
    for x in &r.rows {
        let mut v = vec![
            csv_field(&x.test),
            csv_field(&x.level),
            format!("{}", x.scale_reading),
            x.scale_unit.clone(),
            m(x.scale_reading_kg),
            m(x.scale_payload_kg),
            om(x.scale_payload_u_kg),
        ];
        for n in &r.estimators {
            match x.estimates.get(n) {
                Some(e) => v.extend([
                    m(e.payload_kg),
                    om(e.u_kg),
                    m(e.error_kg),
                    on(e.error_pct),
                    on(e.error_pct_u),
                    format!("{}", e.error_pct_full),
                    om(e.tared_error_kg),
                    on(e.tared_error_pct),
                ]),
                None => v.extend(std::iter::repeat_n(String::new(), 8)),
            }
        }
        v.push(csv_field(&x.flags.join("; ")));
        s += &(v.join(",") + "\n");
    }
    s
}

/// The JSON document.
pub fn document<'a>(
    r: &'a ScaleResult,
    c: &'a Page,
    log_model: LogModel,
    logs: &BTreeMap<usize, LogEstimate>,
    rows: &[Row],
) -> Document<'a> {
    Document {
        table: c.source,
        synthetic: c.synthetic,
        model: c.model,
        log_model,
        shown_unit: c.unit,
        estimators: &r.estimators,
        rows: &r.rows,
        summary: &r.summary,
        logs: logs
            .iter()
            .map(|(i, e)| LogRow {
                test: rows[*i].test.clone(),
                log: rows[*i].log.clone().unwrap_or_default(),
                estimate: *e,
            })
            .collect(),
    }
}

/// The page's title: `Scale test STEM` (the table's file stem), with `(SYNTHETIC data)` when it is.
pub fn title(stem: &str, synthetic: bool) -> String {
    format!(
        "Scale test {stem}{}",
        if synthetic { " (SYNTHETIC data)" } else { "" }
    )
}

/// The note on the model that weighed the table's logs on `machine`.
pub fn model_note(model: ModelKind, minor_masses: bool, machine: &str) -> String {
    let with = if minor_masses { "with" } else { "without" };
    format!("model: {} ({with} minor masses) on {machine}", model.name())
}

/// One warning per flag of a row: the table `source`, the row's place, its test.
pub fn flag_warnings(r: &ScaleResult, source: &str) -> Vec<String> {
    let mut out = Vec::new();
    for row in &r.rows {
        for f in &row.flags {
            out.push(format!("{source}: {} (test \"{}\"): {f}", row.at, row.test));
        }
    }
    out
}

/// What `scale-test` says on stderr once its files are in `out`: that it wrote them
/// (the four of [`files`] and the figure), then the [`flag_warnings`].
pub fn written_notes(r: &ScaleResult, source: &str, out: &Path) -> Vec<Note> {
    let wrote = format!(
        "wrote {}/scale-test.{{txt,md,csv,json,png,svg}}",
        out.display()
    );
    let flags = flag_warnings(r, source).into_iter().map(Note::warning);
    std::iter::once(Note::info(wrote)).chain(flags).collect()
}

/// The four outputs as (extension, text): txt, md, csv and the JSON document;
/// `rows` are the table's (the tests and logs of `logs`, by row index).
pub fn files(
    r: &ScaleResult,
    c: &Page,
    log_model: LogModel,
    logs: &BTreeMap<usize, LogEstimate>,
    rows: &[Row],
) -> [(&'static str, String); 4] {
    [
        ("txt", text_table(r, c)),
        ("md", markdown_table(r, c)),
        ("csv", csv_table(r, c)),
        (
            "json",
            crate::output::to_json(&document(r, c, log_model, logs, rows)),
        ),
    ]
}
