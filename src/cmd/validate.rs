//! `loadercal validate LOG`: steady-state lift or tilt cylinder forces of a log
//! against the analytical and numerical models (docs/model.md §9, §11).
//!
//! Plan: read the log through its channel map and calibration (angles and pressures,
//! extensions by inverse kinematics) -> find the still windows -> compare each with
//! both models at its pose -> write the figure (PNG, SVG), its data (CSV), the
//! summaries (text, JSON) into `--out` and print the summary on stdout.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::Context;

use crate::analysis::steady;
use crate::analysis::validate::{
    Config, Samples, Test, TestSource, Validation, WindowResult, model_curve, validate,
};
use crate::calibrate::file::FileRef;
use crate::cli::Global;
use crate::cmd::{LogArgs, SteadyArgs, load_machine};
use crate::console::Finished;
use crate::machine::Machine;
use crate::model::ModelKind;
use crate::output::{Format, print_stdout, to_json, write_atomic};
use crate::plot::validate::{ValidationFigure, WindowPoint};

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
/// pose; differences are measured - model. Writes force.png/.svg, windows.csv,
/// curves.csv, trace.csv, summary.txt and summary.json into --out.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The log (.xlsx, .xls, .ods, .csv, .tsv, .txt, .lvm, .tdms).
    #[arg(value_name = "LOG")]
    pub log: PathBuf,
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
    /// Output folder. Default: reports/validate/<log stem>/.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Summary on stdout: a readable table, or JSON (SI units, forces in N).
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

/// Points per model curve over the stroke.
const CURVE_POINTS: usize = 160;

/// A log read into SI arrays, with the notes for stderr.
struct Loaded {
    time: Vec<f64>,
    l1ex: Vec<f64>,
    l2ex: Vec<f64>,
    p: [Vec<f64>; 4],
    notes: Vec<String>,
    /// The calibration applied (None: the log needed none).
    calibration: Option<FileRef>,
}

impl Loaded {
    fn samples(&self) -> Samples<'_> {
        Samples {
            time: &self.time,
            l1ex: &self.l1ex,
            l2ex: &self.l2ex,
            p_lift_piston: &self.p[0],
            p_lift_rod: &self.p[1],
            p_tilt_piston: &self.p[2],
            p_tilt_rod: &self.p[3],
        }
    }
}

fn load(args: &Args, m: &Machine, g: &Global) -> anyhow::Result<Loaded> {
    let cal = args.input.load(&args.log, m, g)?;
    let mut notes = Vec::new();
    let [a, b, c, d] = cal.pressures()?;
    // Samples without a time stamp cannot be placed in time: dropped, with a warning.
    let keep: Vec<usize> = (0..cal.time.len())
        .filter(|&i| cal.time[i].is_finite())
        .collect();
    if keep.len() < cal.time.len() {
        let first = (0..cal.time.len())
            .find(|&i| !cal.time[i].is_finite())
            .unwrap_or(0);
        notes.push(format!(
            "warning: {}: {} samples have a blank time stamp and are left out (the first is sample {})",
            cal.source,
            cal.time.len() - keep.len(),
            first + 1
        ));
    }
    let pick = |v: &[f64]| keep.iter().map(|&i| v[i]).collect::<Vec<f64>>();
    Ok(Loaded {
        time: pick(&cal.time),
        l1ex: pick(&cal.l1ex),
        l2ex: pick(&cal.l2ex),
        p: [pick(a), pick(b), pick(c), pick(d)],
        notes,
        calibration: cal.calibration.as_deref().map(FileRef::of).transpose()?,
    })
}

pub fn run(args: &Args, g: &Global) -> anyhow::Result<Finished<Validation>> {
    let m = load_machine(g)?;
    let cfg = Config {
        steady: args.steady.steady(),
        max_extension_rate: args.steady.max_extension_rate,
        max_pressure_rate: args.steady.max_pressure_rate_pa(),
        min_l1ex: args.steady.min_l1ex,
        test: args.test,
        minor_masses: args.masses.on(),
    };
    let loaded = load(args, &m, g)?;
    for n in &loaded.notes {
        crate::message!("loadercal: {n}");
    }
    let source = args.log.display().to_string();
    let s = loaded.samples();
    let v = validate(&m, &s, &cfg).with_context(|| source.clone())?;
    for n in &v.notes {
        if !g.quiet || n.starts_with("warning") {
            crate::message!("{source}: {n}");
        }
    }
    let out_dir = args.out.clone().unwrap_or_else(|| default_out(&args.log));
    let mut report = Report::new(&m, args, &source, &cfg, &v);
    report.calibration = loaded.calibration.clone();
    let held = v.held.mean;
    let curves: Vec<(f64, f64, f64)> = {
        let o = args.masses.options();
        let a = model_curve(&m, ModelKind::Analytical, o, v.test, held, CURVE_POINTS);
        let n = model_curve(&m, ModelKind::Numerical, o, v.test, held, CURVE_POINTS);
        a.iter().zip(&n).map(|(a, n)| (a.0, a.1, n.1)).collect()
    };
    let fig = figure(&report, &s, &v, &curves);
    let stem = out_dir.join("force");
    let mut files = fig.render(&stem)?;
    files.extend(check_figures(&report, &s, &v, &out_dir)?);
    let csv_files = [
        ("windows.csv", windows_csv(&v)),
        ("curves.csv", curves_csv(&v, &curves)),
        ("trace.csv", trace_csv(&s, &v)),
    ];
    for (name, text) in &csv_files {
        let p = out_dir.join(name);
        write_atomic(&p, text.as_bytes())?;
        files.push(p);
    }
    let (txt_path, json_path) = (out_dir.join("summary.txt"), out_dir.join("summary.json"));
    files.push(txt_path.clone());
    files.push(json_path.clone());
    let report = report.with_files(&files);
    let text = report.text(&v);
    let json = to_json(&report.json(&v));
    write_atomic(&txt_path, text.as_bytes())?;
    write_atomic(&json_path, json.as_bytes())?;
    match args.format {
        Format::Text => print_stdout(&text)?,
        Format::Json => print_stdout(&json)?,
    }
    if !g.quiet {
        crate::message!("wrote {} files into {}", files.len(), out_dir.display());
    }
    Ok(Finished::ok(v))
}

/// reports/validate/<log stem>/
pub fn default_out(log: &Path) -> PathBuf {
    let stem = log
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "log".into());
    PathBuf::from("reports").join("validate").join(stem)
}

/// Whether a log says it is synthetic (synth puts "synthetic" in every file name).
fn is_synthetic(log: &Path) -> bool {
    log.to_string_lossy()
        .to_ascii_lowercase()
        .contains("synthetic")
}

/// What the summaries share.
struct Report {
    source: String,
    synthetic: bool,
    machine: String,
    lift_count: u32,
    tilt_count: u32,
    cfg: Config,
    files: Vec<String>,
    calibration: Option<FileRef>,
}

impl Report {
    fn new(m: &Machine, args: &Args, source: &str, cfg: &Config, _v: &Validation) -> Report {
        Report {
            source: source.to_string(),
            synthetic: is_synthetic(&args.log),
            machine: m.name.clone(),
            lift_count: m.lift.count,
            tilt_count: m.tilt.count,
            cfg: *cfg,
            files: Vec::new(),
            calibration: None,
        }
    }

    fn with_files(mut self, files: &[PathBuf]) -> Report {
        self.files = files.iter().map(|p| p.display().to_string()).collect();
        self
    }

    fn force_label(&self, test: Test) -> String {
        match test {
            Test::Lift => format!("lift force per cylinder ({} cylinders)", self.lift_count),
            Test::Tilt if self.tilt_count > 1 => {
                format!("tilt force per cylinder ({} cylinders)", self.tilt_count)
            }
            Test::Tilt => "tilt cylinder force".to_string(),
        }
    }

    fn text(&self, v: &Validation) -> String {
        let mut s = String::new();
        if self.synthetic {
            s += "SYNTHETIC DATA (the file name says so): not a measurement\n";
        }
        let _ = writeln!(s, "log: {}", self.source);
        let _ = writeln!(s, "machine: {}", self.machine);
        if let Some(c) = &self.calibration {
            let _ = writeln!(s, "calibration: {} (sha256 {})", c.file, &c.sha256[..16]);
        }
        let how = match v.test_source {
            TestSource::Given => "given by --test".to_string(),
            TestSource::Detected => format!(
                "detected: L1ex moves over {:.4} m, L2ex over {:.4} m",
                v.l1ex_range, v.l2ex_range
            ),
        };
        let _ = writeln!(s, "test: {} ({how})", v.test.as_str());
        let _ = writeln!(
            s,
            "held extension {}: {:.4} m (std {:.4} m, {:.4} .. {:.4} m over {} windows)",
            v.test.held_name(),
            v.held.mean,
            v.held.std,
            v.held.min,
            v.held.max,
            v.held.n
        );
        let _ = writeln!(
            s,
            "steady state: extensions slower than {} m/s and pressures slower than {} bar/s \
             (slopes over {} s) for at least {} s; windows below L1ex {} m are not in the statistics",
            self.cfg.max_extension_rate,
            self.cfg.max_pressure_rate / 1e5,
            self.cfg.steady.fit_window,
            self.cfg.steady.min_duration,
            self.cfg.min_l1ex
        );
        let _ = writeln!(
            s,
            "forces: {} (N, + = push); differences are measured - model; analytical = no link or cylinder \
             masses, numerical = with them\n",
            self.force_label(v.test)
        );
        let _ = writeln!(
            s,
            "{:>3} {:>9} {:>9} {:>6} {:>8} {:>8} {:>11} {:>9} {:>11} {:>10} {:>7} {:>11} {:>10} {:>7}",
            "#",
            "start [s]",
            "end [s]",
            "n",
            "L1ex [m]",
            "L2ex [m]",
            "measured",
            "std",
            "analytical",
            "diff",
            "[%]",
            "numerical",
            "diff",
            "[%]"
        );
        for (i, w) in v.windows.iter().enumerate() {
            let _ = writeln!(
                s,
                "{:>3} {:>9.2} {:>9.2} {:>6} {:>8.4} {:>8.4} {:>11.1} {:>9.1} {:>11} {:>10} {:>7} {:>11} {:>10} {:>7}{}",
                i + 1,
                w.start_s,
                w.end_s,
                w.window.samples(),
                w.l1ex.mean,
                w.l2ex.mean,
                w.measured.mean,
                w.measured.std,
                num(w.analytical.model.as_ref().ok().copied(), 1),
                num(Some(w.analytical.diff), 1),
                num(Some(w.analytical.diff_pct), 2),
                num(w.numerical.model.as_ref().ok().copied(), 1),
                num(Some(w.numerical.diff), 1),
                num(Some(w.numerical.diff_pct), 2),
                if w.in_statistics {
                    ""
                } else {
                    "  (below --min-l1ex)"
                }
            );
        }
        for (i, w) in v.windows.iter().enumerate() {
            for (name, c) in [("analytical", &w.analytical), ("numerical", &w.numerical)] {
                if let Err(e) = &c.model {
                    let _ = writeln!(s, "window {}: {name} model: {e}", i + 1);
                }
            }
        }
        s += "\nspread (std) within each window; pressures mean / std [bar]\n";
        let _ = writeln!(
            s,
            "{:>3} {:>9} {:>9} {:>13} {:>13} {:>13} {:>13}",
            "#", "L1ex [mm]", "L2ex [mm]", "lift piston", "lift rod", "tilt piston", "tilt rod"
        );
        for (i, w) in v.windows.iter().enumerate() {
            let p = |st: &steady::Stats| format!("{:.2} / {:.2}", st.mean / 1e5, st.std / 1e5);
            let _ = writeln!(
                s,
                "{:>3} {:>9.2} {:>9.2} {:>13} {:>13} {:>13} {:>13}",
                i + 1,
                w.l1ex.std * 1e3,
                w.l2ex.std * 1e3,
                p(&w.p_lift_piston),
                p(&w.p_lift_rod),
                p(&w.p_tilt_piston),
                p(&w.p_tilt_rod)
            );
        }
        let _ = writeln!(
            s,
            "\nmodel       windows    RMS [N]  max |diff| [N]   mean [N]  RMS [%]"
        );
        for (name, m) in [("analytical", &v.analytical), ("numerical", &v.numerical)] {
            let _ = writeln!(
                s,
                "{name:<11} {:>7} {:>10} {:>15} {:>10} {:>8}",
                m.windows,
                num(Some(m.rms_n), 1),
                num(Some(m.max_abs_n), 1),
                num(Some(m.mean_n), 1),
                num(Some(m.rms_pct), 2)
            );
        }
        s += "RMS [%]: the RMS difference in % of the RMS measured force over the same windows\n";
        match v.closer {
            Some(k) => {
                let _ = writeln!(
                    s,
                    "closer to the measurement: {} model (smaller RMS difference)",
                    k.name()
                );
            }
            None => {
                s += "closer to the measurement: no comparison (no window in the statistics with both models)\n"
            }
        }
        if !self.files.is_empty() {
            s += "\nfiles:\n";
            for f in &self.files {
                let _ = writeln!(s, "  {f}");
            }
        }
        s
    }

    fn json(&self, v: &Validation) -> serde_json::Value {
        use serde_json::json;
        let windows: Vec<serde_json::Value> = v.windows.iter().map(window_json).collect();
        let model = |m: &crate::analysis::validate::ModelSummary, minor: bool| {
            json!({
                "windows": m.windows,
                "rms_n": m.rms_n,
                "max_abs_n": m.max_abs_n,
                "mean_n": m.mean_n,
                "rms_pct": m.rms_pct,
                "minor_masses": minor,
            })
        };
        json!({
            "source": self.source,
            "synthetic": self.synthetic,
            "machine": self.machine,
            "calibration": self.calibration,
            "test": v.test.as_str(),
            "test_source": v.test_source,
            "swept_extension": v.test.swept_name(),
            "held_extension": v.test.held_name(),
            "held_extension_m": v.held.mean,
            "held_extension_std_m": v.held.std,
            "l1ex_range_m": v.l1ex_range,
            "l2ex_range_m": v.l2ex_range,
            "force_basis": self.force_label(v.test),
            "difference": "measured - model",
            "steady_state": {
                "max_extension_rate_m_per_s": self.cfg.max_extension_rate,
                "max_pressure_rate_bar_per_s": self.cfg.max_pressure_rate / 1e5,
                "fit_window_s": self.cfg.steady.fit_window,
                "min_duration_s": self.cfg.steady.min_duration,
                "min_l1ex_m": self.cfg.min_l1ex,
            },
            "windows": windows,
            "models": {
                "analytical": model(&v.analytical, self.cfg.minor_masses),
                "numerical": model(&v.numerical, self.cfg.minor_masses),
            },
            "closer": v.closer.map(ModelKind::name),
            "files": self.files,
        })
    }
}

fn window_json(w: &WindowResult) -> serde_json::Value {
    use serde_json::json;
    let st = |s: &steady::Stats, f: f64| json!({"mean": s.mean / f, "std": s.std / f, "min": s.min / f, "max": s.max / f});
    json!({
        "start_s": w.start_s,
        "end_s": w.end_s,
        "samples": w.window.samples(),
        "first_sample": w.window.start,
        "in_statistics": w.in_statistics,
        "l1ex_m": w.l1ex.mean,
        "l1ex_std_m": w.l1ex.std,
        "l2ex_m": w.l2ex.mean,
        "l2ex_std_m": w.l2ex.std,
        "pressures_bar": {
            "p_lift_piston": st(&w.p_lift_piston, 1e5),
            "p_lift_rod": st(&w.p_lift_rod, 1e5),
            "p_tilt_piston": st(&w.p_tilt_piston, 1e5),
            "p_tilt_rod": st(&w.p_tilt_rod, 1e5),
        },
        "measured_n": w.measured.mean,
        "measured_std_n": w.measured.std,
        "analytical_n": w.analytical.model.as_ref().ok(),
        "analytical_error": w.analytical.model.as_ref().err(),
        "measured_minus_analytical_n": w.analytical.diff,
        "measured_minus_analytical_pct": w.analytical.diff_pct,
        "numerical_n": w.numerical.model.as_ref().ok(),
        "numerical_error": w.numerical.model.as_ref().err(),
        "measured_minus_numerical_n": w.numerical.diff,
        "measured_minus_numerical_pct": w.numerical.diff_pct,
    })
}

/// A number with `d` decimals, or `-` for none / NaN.
fn num(v: Option<f64>, d: usize) -> String {
    match v {
        Some(x) if x.is_finite() => format!("{x:.d$}"),
        _ => "-".to_string(),
    }
}

/// A CSV cell: full precision, empty for NaN.
fn cell(v: f64) -> String {
    if v.is_finite() {
        format!("{v}")
    } else {
        String::new()
    }
}

fn windows_csv(v: &Validation) -> String {
    let mut s = String::from(
        "window,in_statistics,start [s],end [s],samples,l1ex [m],l1ex std [m],l2ex [m],l2ex std [m],\
         p_lift_piston [bar],p_lift_piston std [bar],p_lift_rod [bar],p_lift_rod std [bar],\
         p_tilt_piston [bar],p_tilt_piston std [bar],p_tilt_rod [bar],p_tilt_rod std [bar],\
         measured [N],measured std [N],analytical [N],measured - analytical [N],measured - analytical [%],\
         numerical [N],measured - numerical [N],measured - numerical [%]\n",
    );
    for (i, w) in v.windows.iter().enumerate() {
        let mut row = vec![
            (i + 1).to_string(),
            w.in_statistics.to_string(),
            cell(w.start_s),
            cell(w.end_s),
            w.window.samples().to_string(),
            cell(w.l1ex.mean),
            cell(w.l1ex.std),
            cell(w.l2ex.mean),
            cell(w.l2ex.std),
        ];
        for p in [
            &w.p_lift_piston,
            &w.p_lift_rod,
            &w.p_tilt_piston,
            &w.p_tilt_rod,
        ] {
            row.push(cell(p.mean / 1e5));
            row.push(cell(p.std / 1e5));
        }
        row.push(cell(w.measured.mean));
        row.push(cell(w.measured.std));
        for c in [&w.analytical, &w.numerical] {
            row.push(cell(c.model.as_ref().ok().copied().unwrap_or(f64::NAN)));
            row.push(cell(c.diff));
            row.push(cell(c.diff_pct));
        }
        s += &row.join(",");
        s.push('\n');
    }
    s
}

fn curves_csv(v: &Validation, curves: &[(f64, f64, f64)]) -> String {
    let mut s = format!(
        "{} [m],analytical [N],numerical [N]\n",
        v.test.swept_name().to_ascii_lowercase()
    );
    for (x, a, n) in curves {
        let _ = writeln!(s, "{},{},{}", cell(*x), cell(*a), cell(*n));
    }
    s
}

fn trace_csv(s: &Samples<'_>, v: &Validation) -> String {
    let mut window = vec![0usize; s.time.len()];
    for (i, w) in v.windows.iter().enumerate() {
        for k in w.window.range() {
            window[k] = i + 1;
        }
    }
    let mut out = String::from("time [s],l1ex [m],l2ex [m],measured [N],window\n");
    for k in 0..s.time.len() {
        let _ = writeln!(
            out,
            "{},{},{},{},{}",
            cell(s.time[k]),
            cell(s.l1ex[k]),
            cell(s.l2ex[k]),
            cell(v.measured_trace[k]),
            if window[k] > 0 {
                window[k].to_string()
            } else {
                String::new()
            }
        );
    }
    out
}

/// The time-series check plot of the log (pressures, extensions, the measured
/// force against time with the windows shaded) and the histogram of the windows'
/// differences measured - model, per model.
fn check_figures(
    r: &Report,
    s: &Samples<'_>,
    v: &Validation,
    dir: &Path,
) -> anyhow::Result<Vec<PathBuf>> {
    use crate::plot::timeseries::{Shading, Track, check_chart, histogram_chart};
    let name = Path::new(&r.source)
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let syn = if r.synthetic { "SYNTHETIC: " } else { "" };
    let bar = |p: &[f64]| p.iter().map(|x| x / 1e5).collect::<Vec<f64>>();
    let tracks = vec![
        Track {
            y_label: "pressure [bar]".into(),
            series: vec![
                ("lift piston".into(), bar(s.p_lift_piston)),
                ("lift rod".into(), bar(s.p_lift_rod)),
                ("tilt piston".into(), bar(s.p_tilt_piston)),
                ("tilt rod".into(), bar(s.p_tilt_rod)),
            ],
        },
        Track {
            y_label: "extension [m]".into(),
            series: vec![
                ("L1ex".into(), s.l1ex.to_vec()),
                ("L2ex".into(), s.l2ex.to_vec()),
            ],
        },
        Track {
            y_label: format!("{} [kN]", r.force_label(v.test)),
            series: vec![(
                "measured".into(),
                v.measured_trace.iter().map(|f| f / 1e3).collect(),
            )],
        },
    ];
    let span = |w: &crate::analysis::validate::WindowResult| (w.start_s, w.end_s);
    let shade = Shading {
        steady: v
            .windows
            .iter()
            .filter(|w| w.in_statistics)
            .map(span)
            .collect(),
        rejected: v
            .windows
            .iter()
            .filter(|w| !w.in_statistics)
            .map(span)
            .collect(),
        rejected_label: "windows left out (below --min-l1ex)".into(),
    };
    let title = format!("{syn}{name}: the log against time");
    let chart = check_chart(&title, s.time, &tracks, &shade);
    let mut files = crate::plot::render(&chart, &dir.join("time-series"))?;
    let diffs = |f: &dyn Fn(&crate::analysis::validate::WindowResult) -> f64| -> Vec<f64> {
        v.windows
            .iter()
            .filter(|w| w.in_statistics)
            .map(f)
            .map(|d| d / 1e3)
            .collect()
    };
    let sets = vec![
        (
            "measured - analytical".to_string(),
            diffs(&|w| w.analytical.diff),
        ),
        (
            "measured - numerical".to_string(),
            diffs(&|w| w.numerical.diff),
        ),
    ];
    let n = sets[0].1.len();
    let bins = ((n as f64).sqrt().ceil() as usize).clamp(3, 10);
    let title = format!("{syn}{name}: differences of the steady-state windows ({n})");
    let x = format!("difference of the {} [kN]", r.force_label(v.test));
    let chart = histogram_chart(&title, &x, &sets, bins);
    files.extend(crate::plot::render(
        &chart,
        &dir.join("residuals-histogram"),
    )?);
    Ok(files)
}

fn figure(
    r: &Report,
    s: &Samples<'_>,
    v: &Validation,
    curves: &[(f64, f64, f64)],
) -> ValidationFigure {
    let swept = match v.test {
        Test::Lift => s.l1ex,
        Test::Tilt => s.l2ex,
    };
    let name = Path::new(&r.source)
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let title = format!(
        "{}steady-state {} test at {} = {:.3} m: {name}",
        if r.synthetic { "SYNTHETIC: " } else { "" },
        v.test.as_str(),
        v.test.held_name(),
        v.held.mean,
    );
    let x_label = match v.test {
        Test::Lift => "lift extension L1ex [m]",
        Test::Tilt => "tilt extension L2ex [m]",
    };
    ValidationFigure {
        minor_masses: r.cfg.minor_masses,
        title,
        x_label: x_label.to_string(),
        force_label: r.force_label(v.test),
        trace: swept
            .iter()
            .zip(&v.measured_trace)
            .map(|(x, f)| (*x, *f))
            .collect(),
        analytical: curves.iter().map(|c| (c.0, c.1)).collect(),
        numerical: curves.iter().map(|c| (c.0, c.2)).collect(),
        windows: v
            .windows
            .iter()
            .map(|w| WindowPoint {
                x: w.swept(v.test),
                measured: w.measured.mean,
                spread: w.measured.std,
                diff_analytical: w.analytical.diff,
                diff_numerical: w.numerical.diff,
                in_statistics: w.in_statistics,
            })
            .collect(),
    }
}
