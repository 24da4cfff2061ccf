//! `loadercal validate LOG`: steady-state lift or tilt cylinder forces of a log
//! against the analytical and numerical models (docs/model.md §9, §11).
//!
//! Plan: per log (several logs and globs: [`crate::cmd::logs`]): read the log through
//! its channel map and calibration (angles and pressures, extensions by inverse
//! kinematics) -> find the still windows -> compare each with both models at its
//! pose -> write the figures (PNG, SVG), their data (CSV), the summaries (text,
//! JSON) into its folder and print the summary on stdout (JSON: one object, or
//! `{"logs": [...]}` for several).

use std::path::{Path, PathBuf};

use anyhow::Context;

use crate::analysis::validate::{Config, Test, Validation, validate};
use crate::analysis::validate_input::{both_curves, from_calibrated};
use crate::analysis::validate_summary::{Summary, csv_files, default_out};
use crate::cli::Global;
use crate::cmd::{LogArgs, SteadyArgs, load_machine, logs};
use crate::console::Finished;
use crate::console::{prefixed, print_notes};
use crate::machine::Machine;
use crate::output::{Format, print_stdout, to_json, write_atomic};
use crate::plot::validate::{check_figures, figure, forces_stem};

/// Compare the steady-state cylinder forces of a lift or tilt test log with both models.
///
/// The log is read through its channel map (--map, or `<stem>.map.toml` /
/// `channels.toml` beside it, or header names) and its calibration (--calibration,
/// or `calibration.toml` beside it; not needed when the log holds angles or
/// extensions and pressures in physical units). Still windows are found where both
/// extensions and all four pressures change slower than the rate limits (least-squares
/// slopes over --fit-window, on the real time stamps) for at least --min-duration.
/// Each window's measured force (per actuator: the lift pressures come from one of
/// the lift cylinders) is compared with the analytical model (no link or cylinder
/// masses, as the thesis) and the numerical model (with them) at the window's mean
/// pose; differences are measured - model. Writes into --out the force figure
/// `<test>-forces-<state>.png`/.svg (state: nominal, or corrected for a machine
/// fit-masses wrote), the log against time `<test>-log-time-series.png`, the
/// differences' histogram `<test>-histogram-of-differences-<state>.png`, windows.csv,
/// curves.csv, trace.csv, summary.txt and summary.json.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The logs (.xlsx, .xls, .ods, .csv, .tsv, .txt, .lvm, .tdms); a `*` or `?` in a
    /// file name is expanded (sorted). With several, each log gets its own folder
    /// and the JSON is `{"logs": [...]}`, one summary per log.
    #[arg(value_name = "LOG", required = true)]
    pub logs: Vec<PathBuf>,
    #[command(flatten)]
    pub input: LogArgs,
    /// The test: `lift` (tilt held, lift swept) or `tilt` (lift held, tilt swept).
    /// Default: told from which extension moves more.
    #[arg(long, value_enum)]
    pub test: Option<Test>,
    #[command(flatten)]
    pub steady: SteadyArgs,
    #[command(flatten)]
    pub masses: crate::cmd::MinorMassArgs,
    /// Output folder (with several logs: one folder per log inside it, by its stem).
    /// Default: reports/validate/<log stem>/.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Summary on stdout: a readable table, or JSON (SI units, forces in N).
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

/// Points per model curve over the stroke.
const CURVE_POINTS: usize = 160;

/// One log's outcome: the result and its summaries as printed.
struct Done {
    validation: Validation,
    text: String,
    json: serde_json::Value,
    files: usize,
    out: PathBuf,
}

/// Validates every log named (globs expanded); prints one summary, or one per log
/// (JSON `{"logs": [...]}`); the results in the order of the logs.
pub fn run(args: &Args, g: &Global) -> anyhow::Result<Finished<Vec<Validation>>> {
    let m = load_machine(g)?;
    let logs = logs::expand(&args.logs)?;
    let outs = logs::out_dirs(&logs, args.out.as_deref(), default_out)?;
    let done = logs::each(&logs, &outs, ("validate", g.quiet), |log, out| {
        one(args, g, &m, log, out)
    })?;
    let pairs: Vec<_> = done.iter().map(|d| (d.text.as_str(), &d.json)).collect();
    let stdout = logs::stdout_of(args.format, &pairs);
    print_stdout(&stdout)?;
    if !g.quiet {
        for d in &done {
            crate::message!("wrote {} files into {}", d.files, d.out.display());
        }
    }
    Ok(Finished::ok(
        done.into_iter().map(|d| d.validation).collect(),
    ))
}

/// One log: its windows against both models, its files written into `out_dir`.
fn one(args: &Args, g: &Global, m: &Machine, log: &Path, out_dir: &Path) -> anyhow::Result<Done> {
    let cfg = Config {
        limits: args.steady.limits(),
        min_l1ex: args.steady.min_l1ex,
        test: args.test,
        minor_masses: args.masses.on(),
    };
    let loaded = from_calibrated(&args.input.load(log, m, g)?)?;
    print_notes(&loaded.notes, g.quiet);
    let source = log.display().to_string();
    let s = loaded.samples();
    let v = validate(m, &s, &cfg).with_context(|| source.clone())?;
    print_notes(&prefixed(&v.notes, &source), g.quiet);
    let mut report = Summary::new(m, loaded.synthetic, &source, &cfg);
    report.calibration = loaded.calibration.clone();
    let curves = both_curves(m, args.masses.options(), v.test, v.held.mean, CURVE_POINTS);
    let fig = figure(&report, &s, &v, &curves);
    let stem = out_dir.join(forces_stem(v.test, report.machine_state));
    let mut files = fig.render(&stem)?;
    files.extend(check_figures(&report, &s, &v, out_dir)?);
    for (name, text) in &csv_files(&v, &curves, &s) {
        let p = out_dir.join(name);
        write_atomic(&p, text.as_bytes())?;
        files.push(p);
    }
    let (txt_path, json_path) = (out_dir.join("summary.txt"), out_dir.join("summary.json"));
    files.push(txt_path.clone());
    files.push(json_path.clone());
    let report = report.with_files(&files);
    let text = report.text(&v);
    let json = serde_json::to_value(report.json(&v))?;
    write_atomic(&txt_path, text.as_bytes())?;
    write_atomic(&json_path, to_json(&json).as_bytes())?;
    Ok(Done {
        validation: v,
        text,
        json,
        files: files.len(),
        out: out_dir.to_path_buf(),
    })
}
