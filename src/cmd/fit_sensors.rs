//! `loadercal fit-sensors`: a calibration session (hand-measured extensions with the
//! angle sensors' outputs) -> a calibration file (angle fits, pressure maps), a
//! report page (PNG and SVG) and the data behind it (CSV).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::bail;

use crate::calibrate::apply::BESIDE_LOG;
use crate::calibrate::file::{AngleCalibration, Calibration};
use crate::calibrate::pressure::PressureSpec;
use crate::calibrate::sensors::{AngleSensor, MAX_DEGREE, STUDENTIZED_LIMIT};
use crate::calibrate::session::{SessionOptions, fit_session};
use crate::cli::Global;
use crate::cmd::load_machine;
use crate::console::{Finished, Note};
use crate::log::{self, ReadOptions};
use crate::output::{Format, print_stdout, to_json, write_atomic, write_toml};
use crate::plot;
use crate::plot::sensors::sig7 as sig;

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

/// The JSON summary.
#[derive(Debug, serde::Serialize)]
struct Summary<'a> {
    calibration_file: String,
    report_files: Vec<String>,
    calibration: &'a Calibration,
}

pub fn run(args: &Args, g: &Global) -> anyhow::Result<Finished<Calibration>> {
    if !(args.tape_error_mm.is_finite() && args.tape_error_mm >= 0.0) {
        bail!(
            "--tape-error-mm {}: expected a standard error >= 0 mm",
            args.tape_error_mm
        );
    }
    let m = load_machine(g)?;
    let stem = args
        .session
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "session".into());
    let beside = args
        .session
        .parent()
        .unwrap_or(Path::new(""))
        .join(BESIDE_LOG);
    let out = args.out.clone().unwrap_or(beside);
    crate::output::check_toml_name(&out)?;
    if out.exists() && !args.force {
        bail!(
            "{} exists already; pass --force to overwrite it",
            out.display()
        );
    }
    let report_dir = args
        .report_dir
        .clone()
        .unwrap_or_else(|| PathBuf::from("reports").join("fit-sensors").join(&stem));
    let spec = match &args.pressure_spec {
        Some(p) => PressureSpec::load(p)?,
        None => PressureSpec::bundled(),
    };
    let read = ReadOptions {
        sheet: args.sheet.clone(),
        ..Default::default()
    };
    let (frame, mut notes) = log::load_frame(&args.session, args.map.as_deref(), &read)?;
    let map_name = if frame.map_used == "header names" {
        frame.map_used.clone()
    } else {
        file_name(Path::new(&frame.map_used))
    };
    let opts = SessionOptions {
        degree: args.degree.map(usize::from),
        tape_error_m: args.tape_error_mm * 1e-3,
        pressure_spec: spec,
        session_name: file_name(&args.session),
        map_name,
    };
    let (mut cal, more) = fit_session(&frame, &m, &opts)?;
    notes.extend(more);
    if let Some(p) = &args.pressure_spec {
        // The file name only, so the calibration's bytes do not depend on where the spec lay.
        cal.pressure_spec = file_name(p);
    }
    if args.pressure_spec.is_none() {
        notes.push(Note::info(format!(
            "pressure maps from {} (0.5-4.5 V over 0-400 bar): pass --pressure-spec for your sensors",
            crate::calibrate::pressure::DEFAULT_SPEC_PATH
        )));
    }
    crate::console::print_notes(&notes, g.quiet);
    write_toml(&out, &cal.to_toml(), args.force)?;
    let mut files = vec![out.display().to_string()];
    let mut report = write_report(&cal, &report_dir)?;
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
        for line in next_commands(&args.session, &out, g) {
            crate::message!("loadercal: next: {line}");
        }
    }
    Ok(Finished::ok(cal))
}

/// The `validate` commands that use the calibration just written: for the other
/// logs beside the session that have a channel map there (up to three), which find
/// `calibration.toml` by themselves, else with `--calibration`.
fn next_commands(session: &Path, out: &Path, g: &Global) -> Vec<String> {
    let dir = session.parent().unwrap_or(Path::new(""));
    let found_beside = same_file(&dir.join(BESIDE_LOG), out);
    let machine = g
        .machine
        .as_ref()
        .map(|p| format!(" --machine {}", p.display()))
        .unwrap_or_default();
    let cal = if found_beside {
        String::new()
    } else {
        format!(" --calibration {}", out.display())
    };
    let session_name = session.file_name();
    let mut logs: Vec<PathBuf> = std::fs::read_dir(if dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        dir
    })
    .map(|rd| {
        rd.filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.file_name() != session_name && is_mapped_log(p))
            .collect()
    })
    .unwrap_or_default();
    logs.sort();
    let shown = |p: &Path| match dir.as_os_str().is_empty() {
        true => p.file_name().map(PathBuf::from).unwrap_or_default(),
        false => p.to_path_buf(),
    };
    let mut lines: Vec<String> = logs
        .iter()
        .take(3)
        .map(|p| format!("loadercal{machine} validate {}{cal}", shown(p).display()))
        .collect();
    if lines.is_empty() {
        lines.push(format!("loadercal{machine} validate LOG{cal}"));
    }
    lines
}

/// A log file (by extension) with its `<stem>.map.toml` beside it.
fn is_mapped_log(p: &Path) -> bool {
    let ext = p
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    let is_log =
        ["xlsx", "xlsm", "xls", "ods", "csv", "tsv", "lvm", "tdms"].contains(&ext.as_str());
    is_log && p.with_extension("map.toml").is_file()
}

fn same_file(a: &Path, b: &Path) -> bool {
    matches!((std::fs::canonicalize(a), std::fs::canonicalize(b)), (Ok(x), Ok(y)) if x == y)
}

fn file_name(p: &Path) -> String {
    p.file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| p.display().to_string())
}

/// The text summary.
pub fn text(cal: &Calibration, machine: &str) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "session: {} (channel map: {})",
        cal.session, cal.channel_map
    );
    let _ = writeln!(
        s,
        "machine: {machine} (geometry sha256 {})",
        &cal.machine.geometry_sha256[..16]
    );
    let _ = writeln!(
        s,
        "tape error: {} mm per hand-measured extension",
        cal.tape_error_mm
    );
    for sensor in AngleSensor::ALL {
        if let Some(a) = cal.angle(sensor) {
            s.push('\n');
            s.push_str(&sensor_text(sensor, a, cal.tape_error_mm));
        }
    }
    let _ = writeln!(s, "\npressure maps (spec: {}):", cal.pressure_spec);
    for (role, p) in &cal.pressure {
        let _ = writeln!(
            s,
            "  {role:<14} p [bar] = {:.4} + {:.4} * x [{u}]   valid {} .. {} {u}{}",
            p.offset_bar,
            p.gain_bar_per_unit,
            sig(p.valid_min),
            sig(p.valid_max),
            match p.zero_reading {
                Some(z) => format!(
                    "   zero reading {z} {} (offset correction {:.3} bar)",
                    p.input_unit, p.offset_correction_bar
                ),
                None => "   no zero reading".into(),
            },
            u = p.input_unit
        );
    }
    s
}

fn sensor_text(sensor: AngleSensor, a: &AngleCalibration, tape_mm: f64) -> String {
    let mut s = String::new();
    let u = &a.input_unit;
    let _ = writeln!(s, "{}: {}", sensor.name(), a.angle);
    let _ = writeln!(
        s,
        "  {} poses, {} samples; output noise (pooled std) {:.3e} {u}",
        a.poses, a.samples, a.output_noise
    );
    let loo: Vec<String> = a
        .loo_rms_deg
        .iter()
        .enumerate()
        .map(|(i, v)| {
            if v.is_finite() {
                format!("degree {} {:.4}", i + 1, v)
            } else {
                format!("degree {} -", i + 1)
            }
        })
        .collect();
    let _ = writeln!(
        s,
        "  degree {} ({}); leave-one-out RMS [deg]: {}",
        a.degree,
        match a.degree_chosen_by {
            crate::calibrate::sensors::DegreeChoice::LeaveOneOut => "chosen by leave-one-out error",
            crate::calibrate::sensors::DegreeChoice::Given => "given by --degree",
        },
        loo.join(", ")
    );
    let _ = writeln!(
        s,
        "  angle [deg] = sum c_k u^k, u = (x [{u}] - {}) / {}",
        sig(a.centre),
        sig(a.scale)
    );
    for (k, c) in a.coefficients_deg.iter().enumerate() {
        let _ = writeln!(
            s,
            "    c{k} = {c:>12.6} +- {:.6} deg",
            a.covariance_deg2[k][k].max(0.0).sqrt()
        );
    }
    let _ = writeln!(
        s,
        "  R^2 {:.8}; residuals: RMS {:.4} deg, max {:.4} deg, std {:.4} deg",
        a.r_squared, a.rms_residual_deg, a.max_residual_deg, a.residual_std_deg
    );
    let _ = writeln!(
        s,
        "  valid output range {} .. {} {u} (tolerance {:.3e} {u}); angles {:.3} .. {:.3} deg",
        sig(a.valid_min),
        sig(a.valid_max),
        a.tolerance,
        a.angle_deg(a.valid_min).min(a.angle_deg(a.valid_max)),
        a.angle_deg(a.valid_min).max(a.angle_deg(a.valid_max))
    );
    let max_tape = a
        .points
        .iter()
        .map(|p| p.tape_angle_std_deg)
        .fold(0.0, f64::max);
    let _ = writeln!(
        s,
        "  tape error {tape_mm} mm -> angle error {:.4} deg RMS over the poses (max {:.4} deg)",
        a.tape_angle_rms_deg, max_tape
    );
    let out: Vec<String> = a
        .points
        .iter()
        .enumerate()
        .filter(|(_, p)| p.stands_out)
        .map(|(i, p)| {
            format!(
                "pose {} (sample {}, L1ex {:.4} m, L2ex {:.4} m): residual {:.4} deg, t = {:.2}",
                i + 1,
                p.first_sample,
                p.l1ex_m,
                p.l2ex_m,
                p.residual_deg,
                p.studentized.unwrap_or(f64::NAN)
            )
        })
        .collect();
    if out.is_empty() {
        let _ = writeln!(
            s,
            "  poses that stand out (|studentized| > {STUDENTIZED_LIMIT}): none"
        );
    } else {
        let _ = writeln!(
            s,
            "  poses that stand out (|studentized| > {STUDENTIZED_LIMIT}):"
        );
        for o in out {
            let _ = writeln!(s, "    {o}");
        }
    }
    s
}

/// Writes the report page (fit curves with the poses, residuals per pose,
/// `plot::sensors`) and its data; returns the files, PNG first.
pub fn write_report(cal: &Calibration, dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let mut files = plot::render(&plot::sensors::chart(cal), &dir.join("fit-sensors"))?;
    let p = dir.join("points.csv");
    write_atomic(&p, plot::sensors::points_csv(cal).as_bytes())?;
    files.push(p);
    let c = dir.join("curve.csv");
    write_atomic(&c, plot::sensors::curve_csv(cal).as_bytes())?;
    files.push(c);
    Ok(files)
}
