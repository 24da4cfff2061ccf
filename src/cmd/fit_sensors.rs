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
use crate::console::Finished;
use crate::log::{self, ReadOptions};
use crate::output::{Format, print_stdout, to_json, write_atomic, write_toml};
use crate::plot::{self, LineChart, Panel, Series, SeriesStyle};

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
/// data (`points.csv`, `curve.csv`). The summary goes to stdout.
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
        notes.push(format!(
            "pressure maps from {} (0.5-4.5 V over 0-400 bar): pass --pressure-spec for your sensors",
            crate::calibrate::pressure::DEFAULT_SPEC_PATH
        ));
    }
    for n in &notes {
        if !g.quiet || n.starts_with("warning") {
            crate::message!("loadercal: {n}");
        }
    }
    write_toml(&out, &cal.to_toml(), args.force)?;
    let mut files = vec![out.display().to_string()];
    let report = write_report(&cal, &report_dir)?;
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

/// Writes the report page (fit curves with the poses, residuals per pose) and its
/// data; returns the files, PNG first.
pub fn write_report(cal: &Calibration, dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let synthetic = cal.session.to_ascii_lowercase().contains("synthetic");
    let mut panels = Vec::new();
    let mut points_csv = String::from(
        "sensor,pose,l1ex [m],l2ex [m],samples,output,output_std,unit,angle [deg],fitted [deg],residual [deg],studentized,tape_angle_std [deg],stands_out\n",
    );
    let mut curve_csv = String::from("sensor,output,unit,angle [deg],std [deg]\n");
    for sensor in AngleSensor::ALL {
        let Some(a) = cal.angle(sensor) else { continue };
        let u = &a.input_unit;
        let n = 200;
        let span = a.valid_max - a.valid_min;
        let (xlo, xhi) = (a.valid_min - 0.06 * span, a.valid_max + 0.06 * span);
        let curve: Vec<(f64, f64)> = (0..=n)
            .map(|i| {
                let x = a.valid_min + span * i as f64 / n as f64;
                (x, a.angle_deg(x))
            })
            .collect();
        let below: Vec<(f64, f64)> = (0..=10)
            .map(|i| {
                let x = xlo + (a.valid_min - xlo) * i as f64 / 10.0;
                (x, a.angle_deg(x))
            })
            .collect();
        let above: Vec<(f64, f64)> = (0..=10)
            .map(|i| {
                let x = a.valid_max + (xhi - a.valid_max) * i as f64 / 10.0;
                (x, a.angle_deg(x))
            })
            .collect();
        for &(x, y) in &curve {
            let _ = writeln!(
                curve_csv,
                "{},{x},{u},{y},{}",
                sensor.name(),
                a.angle_std_deg(x)
            );
        }
        let poses: Vec<(f64, f64)> = a.points.iter().map(|p| (p.output, p.angle_deg)).collect();
        let tape: Vec<f64> = a.points.iter().map(|p| p.tape_angle_std_deg).collect();
        let mut fit_panel = Panel::new(
            format!("{} sensor output [{u}]", sensor.name()),
            format!("{} [deg]", short(sensor)),
            vec![
                Series::points("poses (model angle, +-1 sigma tape error)", poses)
                    .with_error_bars(tape.clone()),
                Series::line(format!("fit, degree {}", a.degree), curve).with_color(plot::color(1)),
                Series::line("outside the valid range", below)
                    .with_style(SeriesStyle::Dashed)
                    .with_color(plot::color(7)),
                Series::line("", above)
                    .with_style(SeriesStyle::Dashed)
                    .with_color(plot::color(7)),
            ],
        );
        fit_panel.x_range = Some((xlo, xhi));
        fit_panel.title = Some(format!(
            "{}: degree {} fit, R^2 {:.6}, RMS {:.3} deg, valid {} .. {} {u}",
            sensor.name(),
            a.degree,
            a.r_squared,
            a.rms_residual_deg,
            sig(a.valid_min),
            sig(a.valid_max)
        ));
        fit_panel.weight = 2;
        // Keep the legend off the data: rising curves leave the upper left free,
        // falling ones the lower left.
        fit_panel.legend = if a.angle_deg(a.valid_max) >= a.angle_deg(a.valid_min) {
            plot::Legend::UpperLeft
        } else {
            plot::Legend::LowerLeft
        };
        let resid: Vec<(f64, f64)> = a
            .points
            .iter()
            .enumerate()
            .map(|(i, p)| ((i + 1) as f64, p.residual_deg))
            .collect();
        let flagged: Vec<(f64, f64)> = a
            .points
            .iter()
            .enumerate()
            .filter(|(_, p)| p.stands_out)
            .map(|(i, p)| ((i + 1) as f64, p.residual_deg))
            .collect();
        let npts = a.points.len() as f64;
        let mut series = vec![
            Series::line("", vec![(0.5, 0.0), (npts + 0.5, 0.0)])
                .with_style(SeriesStyle::Dashed)
                .with_color(plot::color(7)),
            Series::points("", resid)
                .with_error_bars(tape)
                .with_color(plot::color(0)),
        ];
        let reach = a
            .points
            .iter()
            .map(|p| p.residual_deg.abs() + p.tape_angle_std_deg)
            .fold(0.0, f64::max)
            .max(1e-9);
        // A round half-range keeps the tick at zero free of round-off (-1.1e-16).
        let reach = nice_ceil(1.2 * reach) / 1.2;
        if !flagged.is_empty() {
            series.push(
                Series::points(format!("stands out (|t| > {STUDENTIZED_LIMIT})"), flagged)
                    .with_color(plot::color(3)),
            );
        }
        let mut res_panel = Panel::new("pose (in session order)", "residual [deg]", series);
        res_panel.title = Some(format!(
            "{}: residual per pose (model angle - fit), bars +-1 sigma of the {} mm tape error",
            sensor.name(),
            cal.tape_error_mm
        ));
        res_panel.x_range = Some((0.5, npts + 0.5));
        let stands_out = a.points.iter().any(|p| p.stands_out);
        res_panel.y_range = Some(if stands_out {
            (-1.2 * reach, 1.6 * reach)
        } else {
            (-1.2 * reach, 1.2 * reach)
        });
        res_panel.legend = if stands_out {
            plot::Legend::UpperRight
        } else {
            plot::Legend::None
        };
        panels.push(fit_panel);
        panels.push(res_panel);
        for (i, p) in a.points.iter().enumerate() {
            let _ = writeln!(
                points_csv,
                "{},{},{},{},{},{},{},{u},{},{},{},{},{},{}",
                sensor.name(),
                i + 1,
                p.l1ex_m,
                p.l2ex_m,
                p.samples,
                p.output,
                p.output_std,
                p.angle_deg,
                p.fitted_deg,
                p.residual_deg,
                p.studentized.map(|t| t.to_string()).unwrap_or_default(),
                p.tape_angle_std_deg,
                p.stands_out
            );
        }
    }
    let title = format!(
        "Angle-sensor calibration: {}{}",
        cal.session,
        if synthetic { " (SYNTHETIC data)" } else { "" }
    );
    let height = 60 + 330 * panels.len() as u32;
    let chart = LineChart::stacked(title, panels).with_size((1100, height));
    let mut files = plot::render(&chart, &dir.join("fit-sensors"))?;
    let p = dir.join("points.csv");
    write_atomic(&p, points_csv.as_bytes())?;
    files.push(p);
    let c = dir.join("curve.csv");
    write_atomic(&c, curve_csv.as_bytes())?;
    files.push(c);
    Ok(files)
}

fn short(sensor: AngleSensor) -> &'static str {
    match sensor {
        AngleSensor::BoomAngle => "boom angle theta_boom",
        AngleSensor::BellcrankAngle => "bellcrank angle to the boom",
    }
}

/// `v` to 7 significant digits, without conversion noise (2.6042062500000003 -> 2.604206).
fn sig(v: f64) -> f64 {
    format!("{v:.6e}").parse().unwrap_or(v)
}

/// The smallest of 1, 2, 4, 5, 8 times a power of ten that is >= v (v > 0).
fn nice_ceil(v: f64) -> f64 {
    let p = 10f64.powf(v.log10().floor());
    [1.0, 2.0, 4.0, 5.0, 8.0, 10.0]
        .iter()
        .map(|k| k * p)
        .find(|x| *x >= v * (1.0 - 1e-12))
        .unwrap_or(10.0 * p)
}
