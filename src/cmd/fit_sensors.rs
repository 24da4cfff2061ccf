//! `loadercal fit-sensors`: a calibration session (hand-measured extensions with the
//! angle sensors' outputs) -> a calibration file (angle fits, pressure maps), a
//! report page (PNG and SVG) and the data behind it (CSV).

use std::path::PathBuf;

use crate::calibrate::file::Calibration;
use crate::calibrate::pressure::PressureSpec;
use crate::calibrate::sensors::MAX_DEGREE;
use crate::calibrate::sensors_summary::{
    Summary, check_tape_error_mm, default_out, default_report_dir, file_name, map_name, name_spec,
    next_commands, text,
};
use crate::calibrate::session::{SessionOptions, fit_session};
use crate::cli::Global;
use crate::cmd::load_machine;
use crate::console::Finished;
use crate::log::{self, ReadOptions};
use crate::output::{Format, print_stdout, to_json, write_toml};
use crate::plot;

/// Fit angle-sensor curves (and pressure-sensor maps) from a calibration session.
///
/// The session is a log with the hand-measured cylinder extensions (roles `l1ex`,
/// `l2ex` in m or mm) and the angle sensors' outputs (`boom_angle`,
/// `bellcrank_angle` in V, mV or mA); samples with the same extensions are one pose
/// and are averaged. The model turns each pose into the true boom angle and
/// bellcrank angle (relative to the boom); a least-squares polynomial (degree 1-3,
/// the lowest whose leave-one-out error is within 5 % of the best, unless
/// --degree) maps output to angle. Pressure maps come from --pressure-spec.
///
/// Writes the calibration (TOML; never overwritten without --force), a report page
/// `fit-sensors.png`/`.svg` (fit curves with the poses, residuals per pose) and its
/// data (`points.csv`, `curve.csv`), and the session's check plot
/// `<session stem>-log-time-series.png`/`.svg` (extensions and sensor outputs
/// against time). The summary goes to stdout.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The calibration session log (.xlsx/.xlsm/.xls/.ods, .csv/.tsv/.txt, .lvm, .tdms).
    #[arg(value_name = "SESSION")]
    pub session: PathBuf,
    /// Channel map (TOML, schema 1). Default: `<session stem>.map.toml`, else
    /// `channels.toml` beside the session, else header names that are role names.
    #[arg(long, value_name = "MAP")]
    pub map: Option<PathBuf>,
    /// Only this sheet (spreadsheets) or group (TDMS). Default: every one.
    #[arg(long, value_name = "NAME")]
    pub sheet: Option<String>,
    /// Pressure-sensor spec (TOML, schema 1: output range in V or mA, pressure range,
    /// optional zero readings). Default: the bundled calibrations/pressure-spec-default.toml
    /// (0.5-4.5 V over 0-400 bar).
    #[arg(long, value_name = "FILE")]
    pub pressure_spec: Option<PathBuf>,
    /// Polynomial degree of the angle fits (1-3). Default: chosen by leave-one-out error.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u8).range(1..=MAX_DEGREE as i64))]
    pub degree: Option<u8>,
    /// Standard error of one hand-measured extension in mm (tape measure), propagated
    /// through the model into the angle of each pose.
    #[arg(value_parser = crate::limits::finite, long, value_name = "MM", default_value_t = 2.0)]
    pub tape_error_mm: f64,
    /// The calibration file to write. Default: calibration.toml beside the session,
    /// where validate, payload and convert look for it for the logs of that folder.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Folder for the report page and its data. Default: reports/fit-sensors/<session stem>/.
    #[arg(long, value_name = "DIR")]
    pub report_dir: Option<PathBuf>,
    /// Overwrite an existing calibration file.
    #[arg(long)]
    pub force: bool,
    /// Output format of the summary on stdout: text (units in the labels) or JSON.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

pub fn run(args: &Args, g: &Global) -> anyhow::Result<Finished<Calibration>> {
    check_tape_error_mm(args.tape_error_mm)?;
    let m = load_machine(g)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| default_out(&args.session));
    crate::output::check_toml_name(&out)?;
    crate::output::check_new(&out, args.force)?;
    let report_dir = args
        .report_dir
        .clone()
        .unwrap_or_else(|| default_report_dir(&args.session));
    let spec = PressureSpec::load_or_bundled(args.pressure_spec.as_deref())?;
    let read = ReadOptions {
        sheet: args.sheet.clone(),
        ..Default::default()
    };
    let (frame, mut notes) = log::load_frame(&args.session, args.map.as_deref(), &read)?;
    let map_name = map_name(&frame.map_used);
    let opts = SessionOptions {
        degree: args.degree.map(usize::from),
        tape_error_m: args.tape_error_mm * 1e-3,
        pressure_spec: spec,
        session_name: file_name(&args.session),
        map_name,
    };
    let (mut cal, more) = fit_session(&frame, &m, &opts)?;
    notes.extend(more);
    name_spec(&mut cal, args.pressure_spec.as_deref(), &mut notes);
    crate::console::print_notes(&notes, g.quiet);
    write_toml(&out, &cal.to_toml(), args.force)?;
    let mut files = vec![out.display().to_string()];
    let mut report = plot::sensors::write_page(&cal, &report_dir)?;
    let name = file_name(&args.session);
    let check = plot::logcheck::session_figure(
        &frame,
        &plot::logcheck::title(
            &name,
            frame.synthetic.is_synthetic(),
            " (calibration session)",
        ),
    );
    report.extend(plot::render(
        &check,
        &report_dir.join(plot::logcheck::stem_of(&name)),
    )?);
    files.extend(report.iter().map(|p| p.display().to_string()));
    if !g.quiet {
        for f in &files {
            crate::message!("loadercal: wrote {f}");
        }
    }
    match args.format {
        Format::Json => print_stdout(&to_json(&Summary {
            calibration_file: out.display().to_string(),
            report_files: report.iter().map(|p| p.display().to_string()).collect(),
            calibration: &cal,
        }))?,
        Format::Text => print_stdout(&text(&cal, &m.name))?,
    }
    if !g.quiet {
        for line in next_commands(&args.session, &out, g.machine.as_deref()) {
            crate::message!("loadercal: next: {line}");
        }
    }
    Ok(Finished::ok(cal))
}
