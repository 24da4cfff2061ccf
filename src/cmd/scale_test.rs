//! `loadercal scale-test TABLE`: the four-point truck-scale test (docs/model.md §13).
//! Flags -> the table (read by [`crate::log::table`], parsed by
//! [`crate::analysis::scale`]) -> the payloads of the logs it names -> the errors ->
//! scale-test.{txt,md,csv,json,png,svg} and each log's check plot
//! `<log stem>-log-time-series.{png,svg}` in `--out`, the table on stdout in
//! `--format`; exit 1 when a self-check of the table flags a row.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::analysis::payload::Defaults;
use crate::analysis::scale::export::{self, LogModel, Page, TableFormat};
use crate::analysis::scale::{self, Conventions, ScaleResult, Shown};
use crate::analysis::weighing::Analysis;
use crate::calibrate::samples::Samples;
use crate::cli::Global;
use crate::cmd::load_machine;
use crate::console::Finished;
use crate::model::ModelKind;
use crate::output::{print_stdout, write_atomic};
use crate::plot::logcheck;

/// Four-point truck-scale test: payload errors of each estimator against the scale.
///
/// TABLE (.csv, or .xlsx/.xls/.ods: the first sheet or --sheet) has a header row with
/// `test`, `scale [UNIT]` (the whole machine on the truck scale) and optionally
/// `soa [UNIT]` (the machine's own payload system), `model [UNIT]` (a payload
/// estimate), `log` (a log, relative to the table: loadercal weighs it with the
/// CoG-independent estimate, docs/model.md §17, in its longest still window off the
/// ground; the estimator keeps the name `model`), `scale_accuracy [UNIT]` (the
/// scale's +- limit per reading, rectangular: u = limit / sqrt(3)) and `level` (rows of
/// one load level). UNIT is lb, kg, N or kN.
///
/// The table checks itself: a second column of a quantity in another unit (e.g.
/// `scale [kN]` beside `scale [lb]`) and published results (`scale_payload [UNIT]`,
/// `soa_error [%]`, `model_error [%]` in % of the reading, or `soa_error [UNIT]`) are
/// recomputed, and every disagreement beyond the rounding of the values as written
/// is flagged with its cell and what it would be.
///
/// The scale is tared by the row named `empty` (else the lightest reading, if the
/// estimators agree that it is empty); estimators give the payload directly. Errors,
/// raw and empty-tared (less the estimator's own empty reading): (estimate - scale) /
/// scale in % of the reading, and in % of the largest scale payload; each estimator's
/// offset and gain against the scale with standard errors; whether two estimators'
/// difference is resolvable with one weighing per level.
/// Exit status 0; 1 when a row is flagged; 2 for a table that cannot be evaluated
/// (e.g. no empty row).
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The scale table (.csv, .tsv, .txt, .xlsx, .xlsm, .xls, .ods).
    pub table: PathBuf,
    /// What stdout carries.
    #[arg(long, value_enum, default_value_t = TableFormat::Text)]
    pub format: TableFormat,
    /// Unit of the payloads shown (text, Markdown, CSV, figure): kg, t (1000 kg) or kN
    /// (weight, with --g). JSON is in kg.
    #[arg(long, value_enum, default_value_t = Shown::Kg)]
    pub unit: Shown,
    /// Output folder. Default: reports/scale-test/<table file stem>/.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Mass of a pound in kg for lb columns (default: the exact pound; the thesis's
    /// convention was 0.4536).
    #[arg(value_parser = crate::limits::finite, long, value_name = "KG", default_value_t = scale::DEFAULT_KG_PER_LB)]
    pub kg_per_lb: f64,
    /// Gravitational acceleration in m/s^2 for N and kN columns and `--unit kN`.
    #[arg(value_parser = crate::limits::finite, long, value_name = "M_PER_S2", default_value_t = scale::DEFAULT_G)]
    pub g: f64,
    /// The scale's accuracy, a +- limit per reading, where the table has no
    /// `scale_accuracy` column, with its unit, e.g. "60 lb". Default: none (no error bars).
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

/// The payloads of the table's logs, by row, and the model's note; each log's check
/// plot `<log stem>-log-time-series.{png,svg}` in `out`.
fn log_estimates(
    args: &Args,
    g: &Global,
    (t, lm): (&scale::Table, LogModel),
    out: &Path,
) -> anyhow::Result<(BTreeMap<usize, scale::LogEstimate>, Option<String>)> {
    if !t.rows.iter().any(|r| r.log.is_some()) {
        return Ok((BTreeMap::new(), None));
    }
    let m = load_machine(g)?;
    let counts = (m.lift.count as usize, m.tilt.count as usize);
    let mut check = |row: usize, log: &str, s: &Samples, a: &Analysis| {
        let name = crate::cmd::logs::file_name(Path::new(log));
        let synthetic = crate::log::synthetic::of_name(log).is_synthetic();
        let what = format!(" (test \"{}\")", t.rows[row].test);
        let title = logcheck::title(&name, synthetic, &what);
        let fig = logcheck::figure(s, a, &title, counts);
        crate::plot::render(&fig, &out.join(logcheck::stem_of(log))).map(|_| ())
    };
    let cal = args.calibration.as_deref();
    let (logs, notes) = scale::from_log::estimate_rows(t, &args.table, &m, lm, cal, &mut check)?;
    crate::console::print_notes(&notes, g.quiet);
    let note = export::model_note(lm.model, lm.minor_masses, &m.name);
    Ok((logs, Some(note)))
}

pub fn run(args: &Args, g: &Global) -> anyhow::Result<Finished<ScaleResult>> {
    let raw = crate::log::table::read(&args.table, "the scale table", args.sheet.as_deref())?;
    let mut table = scale::parse(&raw)?;
    crate::console::print_notes(&table.ignored_note(), g.quiet);
    if let Some(acc) = &args.scale_accuracy {
        table.default_accuracy(acc)?;
    }
    let conv = Conventions {
        kg_per_lb: args.kg_per_lb,
        g: args.g,
    };
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| export::default_out(&args.table));
    let lm = LogModel {
        model: args.model,
        minor_masses: args.masses.on(),
    };
    let (logs, model_note) = log_estimates(args, g, (&table, lm), &out)?;
    let result = scale::evaluate(&table, &logs, conv, &Defaults::bundled().scale)?;
    let page = Page::new(&args.table, &raw.source, model_note.as_deref(), args.unit);
    let files = export::files(&result, &page, lm, &logs, &table.rows);
    for (ext, body) in &files {
        write_atomic(&out.join(format!("scale-test.{ext}")), body.as_bytes())?;
    }
    crate::plot::render(
        &crate::plot::scale::figure(&result, &page.title, args.unit),
        &out.join("scale-test"),
    )?;
    let notes = export::written_notes(&result, &raw.source, &out);
    crate::console::print_notes(&notes, g.quiet);
    print_stdout(args.format.pick(&files))?;
    let exit = u8::from(result.summary.flagged_rows > 0);
    Ok(Finished { exit, result })
}
