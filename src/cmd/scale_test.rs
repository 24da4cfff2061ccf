//! `loadercal scale-test TABLE`: the four-point truck-scale test (docs/model.md §13). Reads
//! the table (CSV or a spreadsheet), estimates the payload from the logs it names,
//! tares and converts, and writes the error table (text, Markdown, CSV, JSON) and the
//! figure to `--out`; prints the table in `--format` on stdout.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use serde_json::{Map, Value as Json, json};

use crate::analysis::payload::{self as pl, Defaults};
use crate::analysis::scale::{self, Cell, Conventions, LogEstimate, RawTable, ScaleResult};
use crate::cli::Global;
use crate::cmd::load_machine;
use crate::console::Finished;
use crate::model::{ModelKind, Options};
use crate::output::{print_stdout, to_json, write_atomic};
use crate::units::Unit;

/// What stdout carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum TableFormat {
    /// A readable table with units.
    #[default]
    Text,
    /// JSON: `rows` (test, scale_payload_kn, <name>_kn, <name>_error_pct, ..., flags) and `summary`.
    Json,
    /// A Markdown table.
    Markdown,
    /// CSV, units in the headers.
    Csv,
}

/// Four-point truck-scale test: payload errors of each estimator against the scale.
///
/// TABLE (.csv, or .xlsx/.xls/.ods: the first sheet or --sheet) has a header row with
/// `test`, `scale [UNIT]` (the whole machine on the truck scale) and optionally
/// `soa [UNIT]` (the machine's own payload system), `model [UNIT]` (a payload
/// estimate), `log` (a log, relative to the table, from which loadercal estimates the
/// payload in the steady window after the bucket leaves the pile, as a mass turned
/// into a weight with --g like the scale's), `scale_accuracy
/// [UNIT]` (the scale's +- per reading) and `level` (rows of one load level). UNIT is
/// lb, kg, N or kN. A second column of a quantity in another unit (e.g. `scale [kN]`
/// beside `scale [lb]`) is checked against the first.
///
/// The scale is tared by the row named `empty` (else the lightest reading, if the
/// estimators agree that it is empty); estimators give the payload directly. Errors:
/// (estimate - scale) / scale in % of the reading (not for the empty row) and in % of
/// the largest scale payload. Writes scale-test.{txt,md,csv,json,png,svg} to --out.
/// Exit status 2 for a table that cannot be evaluated (e.g. no empty row).
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The scale table (.csv, .xlsx, .xls, .ods).
    pub table: PathBuf,
    /// What stdout carries.
    #[arg(long, value_enum, default_value_t = TableFormat::Text)]
    pub format: TableFormat,
    /// Output folder. Default: reports/scale-test/<table file stem>/.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Mass of a pound in kg for lb -> kN (the thesis's convention; exact: 0.45359237).
    #[arg(value_parser = crate::limits::finite, long, value_name = "KG", default_value_t = scale::DEFAULT_KG_PER_LB)]
    pub kg_per_lb: f64,
    /// Gravitational acceleration in m/s^2 for mass -> weight (the thesis's convention).
    #[arg(value_parser = crate::limits::finite, long, value_name = "M_PER_S2", default_value_t = scale::DEFAULT_G)]
    pub g: f64,
    /// The scale's accuracy (+-) per reading where the table has no `scale_accuracy`
    /// column, with its unit, e.g. "60 lb". Default: none (no error bars).
    #[arg(long, value_name = "VALUE UNIT")]
    pub scale_accuracy: Option<String>,
    /// Sheet of a spreadsheet table. Default: the first.
    #[arg(long, value_name = "NAME")]
    pub sheet: Option<String>,
    /// The model that estimates payloads from logs: `analytical` (the thesis's) or `numerical`.
    #[arg(long, value_enum, default_value_t = ModelKind::Analytical)]
    pub model: ModelKind,
    #[command(flatten)]
    pub masses: crate::cmd::MinorMassArgs,
    /// Calibration for the logs. Default: calibration.toml beside each log, where needed.
    #[arg(long, value_name = "FILE")]
    pub calibration: Option<PathBuf>,
}

pub fn run(args: &Args, g: &Global) -> anyhow::Result<Finished<ScaleResult>> {
    let raw = read_table(&args.table, args.sheet.as_deref())?;
    let mut table = scale::parse(&raw)?;
    if !table.ignored.is_empty() && !g.quiet {
        crate::message!(
            "loadercal: {}: columns ignored (not a scale-table column): {}",
            raw.source,
            table.ignored.join(", ")
        );
    }
    if let Some(acc) = &args.scale_accuracy {
        let v = parse_quantity(acc).with_context(|| format!("--scale-accuracy \"{acc}\""))?;
        for r in &mut table.rows {
            if r.accuracy.is_none() {
                r.accuracy = Some(v.clone());
            }
        }
    }
    let conv = Conventions {
        kg_per_lb: args.kg_per_lb,
        g: args.g,
    };
    let defaults = Defaults::bundled();
    let opts = Options {
        minor_masses: args.masses.on(),
    };
    let dir = args.table.parent().unwrap_or(Path::new(""));
    let mut logs = BTreeMap::new();
    let needs_machine = table.rows.iter().any(|r| r.log.is_some());
    let machine = if needs_machine {
        Some(load_machine(g)?)
    } else {
        None
    };
    for (i, r) in table.rows.iter().enumerate() {
        let (Some(log), Some(m)) = (&r.log, &machine) else {
            continue;
        };
        let path = dir.join(log);
        let est = log_estimate(
            &path,
            m,
            args.model,
            opts,
            args.calibration.as_deref(),
            &defaults.payload,
            g.quiet,
        )
        .with_context(|| format!("{}: {} (test \"{}\"): log {log}", raw.source, r.at, r.test))?;
        logs.insert(i, est);
    }
    let result = scale::evaluate(&table, &logs, conv, &defaults.scale)?;
    let model_note = if machine.is_some() {
        Some(format!(
            "model: {} ({} minor masses) on {}",
            args.model.name(),
            if args.masses.on() { "with" } else { "without" },
            machine.as_ref().map(|m| m.name.as_str()).unwrap_or("")
        ))
    } else {
        None
    };
    let synthetic = raw.source.to_ascii_lowercase().contains("synthetic");
    let title = format!(
        "Scale test {}{}",
        args.table
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default(),
        if synthetic { " (SYNTHETIC data)" } else { "" }
    );
    let ctx = Page {
        title: &title,
        source: &raw.source,
        model: model_note.as_deref(),
        args,
    };
    let text = text_table(&result, &ctx);
    let md = markdown_table(&result, &ctx);
    let csv = csv_table(&result);
    let js = to_json(&json_out(&result, &ctx));
    let out = match &args.out {
        Some(d) => d.clone(),
        None => {
            PathBuf::from("reports/scale-test").join(args.table.file_stem().unwrap_or_default())
        }
    };
    write_atomic(&out.join("scale-test.txt"), text.as_bytes())?;
    write_atomic(&out.join("scale-test.md"), md.as_bytes())?;
    write_atomic(&out.join("scale-test.csv"), csv.as_bytes())?;
    write_atomic(&out.join("scale-test.json"), js.as_bytes())?;
    crate::plot::render(
        &crate::plot::scale::figure(&result, &title),
        &out.join("scale-test"),
    )?;
    if !g.quiet {
        crate::message!(
            "loadercal: wrote {}/scale-test.{{txt,md,csv,json,png,svg}}",
            out.display()
        );
    }
    for r in &result.rows {
        for f in &r.flags {
            crate::message!(
                "loadercal: warning: {}: {} (test \"{}\"): {f}",
                raw.source,
                r.at,
                r.test
            );
        }
    }
    print_stdout(&match args.format {
        TableFormat::Text => text,
        TableFormat::Json => js,
        TableFormat::Markdown => md,
        TableFormat::Csv => csv,
    })?;
    Ok(Finished::ok(result))
}

/// What the renderers need besides the result.
struct Page<'a> {
    title: &'a str,
    source: &'a str,
    model: Option<&'a str>,
    args: &'a Args,
}

/// "60 lb" -> a value in lb.
fn parse_quantity(text: &str) -> anyhow::Result<scale::Value> {
    let t = text.trim();
    let split = t.find(|c: char| c.is_alphabetic()).unwrap_or(t.len());
    let (num, unit) = (t[..split].trim(), t[split..].trim());
    let v: f64 = num.parse().map_err(|_| {
        anyhow::anyhow!("expected a number and a unit such as \"60 lb\", found \"{t}\"")
    })?;
    if unit.is_empty() {
        bail!(
            "no unit: expected a number and a unit such as \"60 lb\" ({})",
            scale::TABLE_UNITS
        );
    }
    let u: Unit = unit.parse()?;
    if !matches!(u, Unit::Lb | Unit::Kg | Unit::N | Unit::KN) {
        bail!(
            "unit {u} is not a mass or a force (expected {})",
            scale::TABLE_UNITS
        );
    }
    if v < 0.0 {
        bail!("a scale accuracy is a +- bound, expected a value >= 0, found {v}");
    }
    Ok(scale::Value {
        value: v,
        unit: u,
        decimals: scale::decimals_of(num),
        column: "--scale-accuracy".into(),
    })
}

/// Reads a table file into text cells.
pub fn read_table(path: &Path, sheet: Option<&str>) -> anyhow::Result<RawTable> {
    let source = path.display().to_string();
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    let grid: Vec<Vec<Cell>> = match ext.as_str() {
        "csv" | "tsv" | "txt" => {
            let bytes = crate::input::read(path, "the scale table", crate::input::MAX_TEXT_BYTES)?;
            let text = String::from_utf8(bytes)
                .map_err(|_| anyhow::anyhow!("{source}: not UTF-8 text"))?;
            let delim = if ext == "tsv"
                || (text.lines().next().unwrap_or("").contains('\t') && !text.contains(','))
            {
                b'\t'
            } else if text.lines().next().unwrap_or("").contains(';')
                && !text.lines().next().unwrap_or("").contains(',')
            {
                b';'
            } else {
                b','
            };
            let mut rd = csv::ReaderBuilder::new()
                .has_headers(false)
                .flexible(true)
                .delimiter(delim)
                .comment(Some(b'#'))
                .from_reader(text.as_bytes());
            let mut out = Vec::new();
            for rec in rd.records() {
                let rec = rec.map_err(|e| anyhow::anyhow!("{source}: {e}"))?;
                let line = rec.position().map(|p| p.line()).unwrap_or(0);
                out.push(
                    rec.iter()
                        .enumerate()
                        .map(|(j, t)| Cell {
                            text: t.to_string(),
                            at: format!("row {line}, column {}", j + 1),
                        })
                        .collect(),
                );
            }
            out
        }
        "xlsx" | "xlsm" | "xls" | "ods" => {
            use calamine::Reader;
            let (file, _) =
                crate::input::open(path, "the scale table", crate::input::MAX_LOG_BYTES)?;
            crate::log::zip_limits::check(std::io::BufReader::new(file), &source)?;
            let mut wb = calamine::open_workbook_auto(path)
                .map_err(|e| anyhow::anyhow!("{source}: not a readable spreadsheet: {e}"))?;
            let names = wb.sheet_names();
            let name = match sheet {
                Some(s) if names.iter().any(|n| n == s) => s.to_string(),
                Some(s) => bail!(
                    "{source}: no sheet \"{s}\" (the file has: {})",
                    names.join(", ")
                ),
                None => names
                    .first()
                    .cloned()
                    .ok_or_else(|| anyhow::anyhow!("{source}: no sheets"))?,
            };
            let range = wb
                .worksheet_range(&name)
                .map_err(|e| anyhow::anyhow!("{source}: sheet \"{name}\": {e}"))?;
            let (r0, c0) = range.start().unwrap_or((0, 0));
            range
                .rows()
                .enumerate()
                .map(|(i, row)| {
                    row.iter()
                        .enumerate()
                        .map(|(j, d)| {
                            let text = match d {
                                calamine::Data::Empty => String::new(),
                                other => other.to_string(),
                            };
                            let a1 = crate::log::xlsx::a1(r0 + i as u32, c0 + j as u32);
                            Cell {
                                text,
                                at: format!(
                                    "row {}, sheet \"{name}\", cell {a1}",
                                    r0 as usize + i + 1
                                ),
                            }
                        })
                        .collect()
                })
                .collect()
        }
        "" => {
            bail!("{source}: no file extension (expected a .csv, .xlsx, .xls or .ods scale table)")
        }
        other => bail!(
            "{source}: unknown table format `.{other}` (expected a .csv, .xlsx, .xls or .ods scale table)"
        ),
    };
    let mut rows = grid
        .into_iter()
        .skip_while(|r| r.iter().all(|c| c.text.trim().is_empty()));
    let header = rows
        .next()
        .ok_or_else(|| anyhow::anyhow!("{source}: the table is empty"))?;
    Ok(RawTable {
        source,
        header,
        rows: rows.collect(),
    })
}

/// The payload (as a weight, kN) a log shows in its carry window.
fn log_estimate(
    path: &Path,
    m: &crate::machine::Machine,
    kind: ModelKind,
    opts: Options,
    calibration: Option<&Path>,
    st: &pl::Settings,
    quiet: bool,
) -> anyhow::Result<LogEstimate> {
    let (samples, notes) =
        crate::analysis::weighing::load_samples(path, None, calibration, m, false)?;
    crate::cmd::print_notes(&notes, quiet);
    let a = crate::analysis::weighing::analyse(m, kind, opts, &samples, st, f64::NEG_INFINITY)?;
    let src = path.display();
    let c = match a.cycles.as_slice() {
        [] => bail!(
            "no carry window: {} steady windows, {} of them off the ground (L1ex >= {} m) and out of contact (Fx less than {} N below its out-of-contact level {:.1} N), {} pile contacts; the payload is read in a still window after the bucket leaves the pile",
            a.windows.len(),
            a.carry_windows,
            st.min_l1ex_m,
            st.contact_fx_n,
            a.fx_baseline_n,
            a.contacts.len()
        ),
        [c] => c,
        cs => {
            // The longest still window: a short hold in the pile reads its push as
            // a load (at one pose a push and a load give the same two forces).
            let c = cs
                .iter()
                .max_by_key(|c| c.samples)
                .expect("two or more cycles");
            crate::message!(
                "loadercal: warning: {src}: {} carry windows; the scale test uses the longest ({:.2}-{:.2} s)",
                cs.len(),
                c.start_s,
                c.end_s
            );
            c
        }
    };
    Ok(LogEstimate {
        kg: c.payload_kg,
        u_kg: c.uncertainty.total_kg,
    })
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

fn header_lines(r: &ScaleResult, c: &Page) -> Vec<String> {
    let s = &r.summary;
    let mut v = vec![
        format!("table: {}", c.source),
        format!(
            "conventions: {} kg/lb, g = {} m/s^2 (1 lb = {:.9} kN)",
            s.conventions.kg_per_lb,
            s.conventions.g,
            s.conventions.to_kn(1.0, Unit::Lb)
        ),
        format!(
            "tare: \"{}\" ({}), {:.3} kN; full scale (largest payload) {:.3} kN",
            s.tare_test, s.tare_rule, s.tare_reading_kn, s.full_scale_payload_kn
        ),
    ];
    if let Some(m) = c.model {
        v.push(m.to_string());
    }
    if c.title.contains("SYNTHETIC") {
        v.push("SYNTHETIC data (made by loadercal synth)".into());
    }
    let _ = c.args;
    v
}

fn summary_lines(r: &ScaleResult) -> Vec<String> {
    let mut v = Vec::new();
    for e in &r.summary.estimators {
        v.push(format!(
            "{}: {} loaded rows; error of reading {} .. {} % (mean |error| {} %, RMS {} %, mean {} %); max |error| of full scale {} %",
            est_label(&e.estimator),
            e.n,
            opt(e.min_error_pct, 2),
            opt(e.max_error_pct, 2),
            opt(e.mean_abs_error_pct, 2),
            opt(e.rms_error_pct, 2),
            opt(e.mean_error_pct, 2),
            opt(e.max_abs_error_pct_full, 2)
        ));
    }
    for l in &r.summary.levels {
        v.push(format!(
            "level \"{}\", {}: {} weighings, bias {:+.3} kN ({} %), repeatability (std) {:.3} kN ({} %), range {:.3} kN",
            l.level,
            l.estimator,
            l.n,
            l.bias_kn,
            opt(l.bias_pct, 2),
            l.repeatability_std_kn,
            opt(l.repeatability_std_pct, 2),
            l.range_kn
        ));
    }
    v
}

/// The table as text.
fn text_table(r: &ScaleResult, c: &Page) -> String {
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
            "payload [kN]".into(),
            r.rows
                .iter()
                .map(|x| format!("{:.3}", x.scale_payload_kn))
                .collect(),
        ),
        (
            "payload +- [kN]".into(),
            r.rows
                .iter()
                .map(|x| opt(x.scale_payload_u_kn, 3))
                .collect(),
        ),
    ];
    for name in &r.estimators {
        let get = |f: &dyn Fn(&scale::EstimatorResult) -> String| -> Vec<String> {
            r.rows
                .iter()
                .map(|x| x.estimates.get(name).map(f).unwrap_or_else(|| "-".into()))
                .collect()
        };
        cols.push((format!("{name} [kN]"), get(&|e| format!("{:.3}", e.kn))));
        if r.rows
            .iter()
            .any(|x| x.estimates.get(name).is_some_and(|e| e.u_kn.is_some()))
        {
            cols.push((format!("{name} +- [kN]"), get(&|e| opt(e.u_kn, 3))));
        }
        cols.push((format!("{name} error [%]"), get(&|e| opt(e.error_pct, 2))));
        cols.push((format!("{name} +- [%]"), get(&|e| opt(e.error_pct_u, 2))));
        cols.push((
            format!("{name} error [% full]"),
            get(&|e| format!("{:.2}", e.error_pct_full)),
        ));
    }
    let mut notes = Vec::new();
    let flags: Vec<String> = r
        .rows
        .iter()
        .map(|x| {
            let ids: Vec<String> = x
                .flags
                .iter()
                .map(|f| {
                    notes.push(f.clone());
                    format!("[{}]", notes.len())
                })
                .collect();
            ids.join("")
        })
        .collect();
    cols.push(("flags".into(), flags));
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
    let mut s = String::new();
    s += c.title;
    s += "\n";
    for l in header_lines(r, c) {
        s += &l;
        s += "\n";
    }
    s += "\n";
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
    s += &line(cols.iter().map(|(h, _)| h.as_str()).collect());
    for i in 0..r.rows.len() {
        s += &line(cols.iter().map(|(_, v)| v[i].as_str()).collect());
    }
    s += "\nerror = (estimate - scale payload) / scale payload; % full = of the largest scale payload; +- = standard uncertainty from the scale's accuracy (reading and tare in quadrature) and the log estimate's\n";
    for l in summary_lines(r) {
        s += &l;
        s += "\n";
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
fn markdown_table(r: &ScaleResult, c: &Page) -> String {
    let mut s = format!("# {}\n\n", c.title);
    for l in header_lines(r, c) {
        s += &format!("- {l}\n");
    }
    s += "\n| test | scale reading | scale payload [kN] | +- [kN] |";
    let mut sep = String::from("|---|---:|---:|---:|");
    for name in &r.estimators {
        s += &format!(" {name} [kN] | {name} error [% of reading] | {name} error [% of full] |");
        sep += "---:|---:|---:|";
    }
    s += " flags |\n";
    sep += "---|\n";
    s += &sep;
    for x in &r.rows {
        s += &format!(
            "| {} | {} {} | {:.3} | {} |",
            x.test.replace('|', "\\|"),
            x.scale_reading,
            x.scale_unit,
            x.scale_payload_kn,
            opt(x.scale_payload_u_kn, 3)
        );
        for name in &r.estimators {
            match x.estimates.get(name) {
                Some(e) => {
                    s += &format!(
                        " {:.3}{} | {}{} | {:.2} |",
                        e.kn,
                        e.u_kn.map(|u| format!(" +- {u:.3}")).unwrap_or_default(),
                        opt(e.error_pct, 2),
                        e.error_pct_u
                            .map(|u| format!(" +- {u:.2}"))
                            .unwrap_or_default(),
                        e.error_pct_full
                    )
                }
                None => s += " - | - | - |",
            }
        }
        s += &format!(" {} |\n", x.flags.join("; ").replace('|', "\\|"));
    }
    s += "\n";
    for l in summary_lines(r) {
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

fn num(v: Option<f64>) -> String {
    v.map(|v| format!("{v}")).unwrap_or_default()
}

/// The table as CSV (units in the headers; blank where not defined).
fn csv_table(r: &ScaleResult) -> String {
    let mut h = vec![
        "test".to_string(),
        "level".into(),
        "scale reading".into(),
        "scale unit".into(),
        "scale reading [kN]".into(),
        "scale payload [kN]".into(),
        "scale payload u [kN]".into(),
    ];
    for n in &r.estimators {
        for col in [
            "[kN]",
            "u [kN]",
            "error [kN]",
            "error [% of reading]",
            "error u [% of reading]",
            "error [% of full]",
            "error u [% of full]",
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
            format!("{}", x.scale_reading_kn),
            format!("{}", x.scale_payload_kn),
            num(x.scale_payload_u_kn),
        ];
        for n in &r.estimators {
            match x.estimates.get(n) {
                Some(e) => v.extend([
                    format!("{}", e.kn),
                    num(e.u_kn),
                    format!("{}", e.error_kn),
                    num(e.error_pct),
                    num(e.error_pct_u),
                    format!("{}", e.error_pct_full),
                    num(e.error_pct_full_u),
                ]),
                None => v.extend(std::iter::repeat_n(String::new(), 7)),
            }
        }
        v.push(csv_field(&x.flags.join("; ")));
        s += &(v.join(",") + "\n");
    }
    s
}

/// The JSON document: `rows` and `summary` (keys with unit suffixes).
fn json_out(r: &ScaleResult, c: &Page) -> Json {
    let rows: Vec<Json> = r
        .rows
        .iter()
        .map(|x| {
            let mut o = Map::new();
            o.insert("test".into(), json!(x.test));
            o.insert("level".into(), json!(x.level));
            o.insert("is_tare".into(), json!(x.is_tare));
            o.insert("scale_reading".into(), json!(x.scale_reading));
            o.insert("scale_unit".into(), json!(x.scale_unit));
            o.insert("scale_reading_kn".into(), json!(x.scale_reading_kn));
            o.insert("scale_payload_kn".into(), json!(x.scale_payload_kn));
            o.insert("scale_payload_u_kn".into(), json!(x.scale_payload_u_kn));
            for n in &r.estimators {
                let e = x.estimates.get(n);
                o.insert(format!("{n}_kn"), json!(e.map(|e| e.kn)));
                o.insert(format!("{n}_u_kn"), json!(e.and_then(|e| e.u_kn)));
                o.insert(format!("{n}_from"), json!(e.map(|e| e.from)));
                o.insert(format!("{n}_error_kn"), json!(e.map(|e| e.error_kn)));
                o.insert(format!("{n}_error_pct"), json!(e.and_then(|e| e.error_pct)));
                o.insert(
                    format!("{n}_error_pct_u"),
                    json!(e.and_then(|e| e.error_pct_u)),
                );
                o.insert(
                    format!("{n}_error_pct_full"),
                    json!(e.map(|e| e.error_pct_full)),
                );
                o.insert(
                    format!("{n}_error_pct_full_u"),
                    json!(e.and_then(|e| e.error_pct_full_u)),
                );
            }
            o.insert("flags".into(), json!(x.flags));
            Json::Object(o)
        })
        .collect();
    let args = c.args;
    json!({
        "table": c.source,
        "synthetic": c.title.contains("SYNTHETIC"),
        "model": c.model,
        "log_model": {
            "model": args.model,
            "minor_masses": args.masses.on(),
        },
        "estimators": r.estimators,
        "rows": rows,
        "summary": r.summary,
    })
}
