//! The outputs of `validate` (docs/model.md §9, §11) built from its typed result
//! ([`Validation`]): the summary as text and JSON ([`SummaryJson`]; SI: forces in N, extensions in
//! m; pressures in bar, as labelled), and the CSV tables of the windows, the model
//! curves and the trace. Differences are measured - model; forces per actuator,
//! + = push.

use std::fmt::Write as _;
use std::path::PathBuf;

use crate::analysis::steady;
use serde::Serialize;

use crate::analysis::validate::{Config, Samples, Test, TestSource, Validation, WindowResult};
use crate::calibrate::file::FileRef;
use crate::log::synthetic::Synthetic;
use crate::machine::Machine;
use crate::model::ModelKind;

/// What the summaries (text, JSON) say besides the stage's result.
pub struct Summary {
    pub source: String,
    /// Whether the log is SYNTHETIC, and what says so ([`crate::log::synthetic`]).
    pub synthetic: Synthetic,
    pub machine: String,
    /// `nominal`, or `corrected` for a machine fit-masses wrote
    /// ([`crate::calibrate::masses::machine_state`]).
    pub machine_state: &'static str,
    pub lift_count: u32,
    pub tilt_count: u32,
    pub cfg: Config,
    pub files: Vec<String>,
    pub calibration: Option<FileRef>,
}

/// A log's default output folder: `reports/validate/<log stem>/` ("log" for none).
pub fn default_out(log: &std::path::Path) -> PathBuf {
    let stem = log.file_stem().map(|s| s.to_string_lossy().into_owned());
    PathBuf::from("reports")
        .join("validate")
        .join(stem.unwrap_or_else(|| "log".into()))
}

impl Summary {
    pub fn new(m: &Machine, synthetic: Synthetic, source: &str, cfg: &Config) -> Summary {
        Summary {
            source: source.to_string(),
            synthetic,
            machine: m.name.clone(),
            machine_state: crate::calibrate::masses::machine_state(&m.name),
            lift_count: m.lift.count,
            tilt_count: m.tilt.count,
            cfg: *cfg,
            files: Vec::new(),
            calibration: None,
        }
    }

    pub fn with_files(mut self, files: &[PathBuf]) -> Summary {
        self.files = files.iter().map(|p| p.display().to_string()).collect();
        self
    }

    pub fn force_label(&self, test: Test) -> String {
        match test {
            Test::Lift => format!("lift force per cylinder ({} cylinders)", self.lift_count),
            Test::Tilt if self.tilt_count > 1 => {
                format!("tilt force per cylinder ({} cylinders)", self.tilt_count)
            }
            Test::Tilt => "tilt cylinder force".to_string(),
        }
    }

    pub fn text(&self, v: &Validation) -> String {
        let mut s = String::new();
        if self.synthetic.is_synthetic() {
            let _ = writeln!(
                s,
                "SYNTHETIC DATA ({}): not a measurement",
                self.synthetic.why()
            );
        }
        let _ = writeln!(s, "log: {}", self.source);
        let _ = writeln!(s, "machine: {} ({})", self.machine, self.machine_state);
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
            self.cfg.limits.extension_rate_m_per_s,
            self.cfg.limits.pressure_rate_pa_per_s / 1e5,
            self.cfg.limits.fit_window_s,
            self.cfg.limits.min_duration_s,
            self.cfg.min_l1ex
        );
        let _ = writeln!(
            s,
            "forces: {} (kN, + = push); differences are measured - model; analytical = no link or cylinder \
             masses, numerical = with them\n",
            self.force_label(v.test)
        );
        window_tables(&mut s, v);
        let _ = writeln!(
            s,
            "\nmodel       windows   RMS [kN]  max |diff| [kN]  mean [kN]  RMS [%]"
        );
        for (name, m) in [("analytical", &v.analytical), ("numerical", &v.numerical)] {
            let _ = writeln!(
                s,
                "{name:<11} {:>7} {:>10} {:>16} {:>10} {:>8}",
                m.windows,
                kn(Some(m.rms_n)),
                kn(Some(m.max_abs_n)),
                kn(Some(m.mean_n)),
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

    /// The JSON summary (`summary.json`, `validate --format json`): a typed view of
    /// the result. Keys in alphabetical order (the order of every earlier summary).
    pub fn json<'a>(&'a self, v: &'a Validation) -> SummaryJson<'a> {
        let model = |m: &crate::analysis::validate::ModelSummary| ModelJson {
            max_abs_n: m.max_abs_n,
            mean_n: m.mean_n,
            minor_masses: self.cfg.minor_masses,
            rms_n: m.rms_n,
            rms_pct: m.rms_pct,
            windows: m.windows,
        };
        SummaryJson {
            calibration: self.calibration.as_ref(),
            closer: v.closer.map(ModelKind::name),
            difference: "measured - model",
            files: &self.files,
            force_basis: self.force_label(v.test),
            held_extension: v.test.held_name(),
            held_extension_m: v.held.mean,
            held_extension_std_m: v.held.std,
            l1ex_range_m: v.l1ex_range,
            l2ex_range_m: v.l2ex_range,
            machine: &self.machine,
            machine_state: self.machine_state,
            models: ModelsJson {
                analytical: model(&v.analytical),
                numerical: model(&v.numerical),
            },
            source: &self.source,
            steady_state: SteadyJson {
                fit_window_s: self.cfg.limits.fit_window_s,
                max_extension_rate_m_per_s: self.cfg.limits.extension_rate_m_per_s,
                max_pressure_rate_bar_per_s: self.cfg.limits.pressure_rate_pa_per_s / 1e5,
                min_duration_s: self.cfg.limits.min_duration_s,
                min_l1ex_m: self.cfg.min_l1ex,
            },
            swept_extension: v.test.swept_name(),
            synthetic: self.synthetic.is_synthetic(),
            test: v.test.as_str(),
            test_source: v.test_source,
            windows: v.windows.iter().map(WindowJson::new).collect(),
        }
    }
}

/// `validate`'s JSON summary (SI; pressures in bar as labelled; differences are
/// measured - model, per actuator). Fields in alphabetical order.
#[derive(Debug, Serialize)]
pub struct SummaryJson<'a> {
    pub calibration: Option<&'a FileRef>,
    pub closer: Option<&'static str>,
    pub difference: &'static str,
    pub files: &'a [String],
    pub force_basis: String,
    pub held_extension: &'static str,
    pub held_extension_m: f64,
    pub held_extension_std_m: f64,
    pub l1ex_range_m: f64,
    pub l2ex_range_m: f64,
    pub machine: &'a str,
    pub machine_state: &'static str,
    pub models: ModelsJson,
    pub source: &'a str,
    pub steady_state: SteadyJson,
    pub swept_extension: &'static str,
    pub synthetic: bool,
    pub test: &'static str,
    pub test_source: TestSource,
    pub windows: Vec<WindowJson<'a>>,
}

/// Both models' statistics.
#[derive(Debug, Serialize)]
pub struct ModelsJson {
    pub analytical: ModelJson,
    pub numerical: ModelJson,
}

/// One model's statistics over the windows in the statistics (N, %).
#[derive(Debug, Serialize)]
pub struct ModelJson {
    pub max_abs_n: f64,
    pub mean_n: f64,
    pub minor_masses: bool,
    pub rms_n: f64,
    pub rms_pct: f64,
    pub windows: usize,
}

/// The still-window limits used (SI, pressure rate in bar/s).
#[derive(Debug, Serialize)]
pub struct SteadyJson {
    pub fit_window_s: f64,
    pub max_extension_rate_m_per_s: f64,
    pub max_pressure_rate_bar_per_s: f64,
    pub min_duration_s: f64,
    pub min_l1ex_m: f64,
}

/// A pressure's statistics over a window (bar).
#[derive(Debug, Serialize)]
pub struct StatsJson {
    pub max: f64,
    pub mean: f64,
    pub min: f64,
    pub std: f64,
}

impl StatsJson {
    /// `s` in Pa, in bar.
    fn bar(s: &steady::Stats) -> StatsJson {
        StatsJson {
            max: s.max / 1e5,
            mean: s.mean / 1e5,
            min: s.min / 1e5,
            std: s.std / 1e5,
        }
    }
}

/// The four pressures over a window (bar).
#[derive(Debug, Serialize)]
pub struct PressuresJson {
    pub p_lift_piston: StatsJson,
    pub p_lift_rod: StatsJson,
    pub p_tilt_piston: StatsJson,
    pub p_tilt_rod: StatsJson,
}

/// One still window: its extensions, pressures, the measured force and both models'.
#[derive(Debug, Serialize)]
pub struct WindowJson<'a> {
    pub analytical_error: Option<&'a String>,
    pub analytical_n: Option<&'a f64>,
    pub end_s: f64,
    pub first_sample: usize,
    pub in_statistics: bool,
    pub l1ex_m: f64,
    pub l1ex_std_m: f64,
    pub l2ex_m: f64,
    pub l2ex_std_m: f64,
    pub measured_minus_analytical_n: f64,
    pub measured_minus_analytical_pct: f64,
    pub measured_minus_numerical_n: f64,
    pub measured_minus_numerical_pct: f64,
    pub measured_n: f64,
    pub measured_std_n: f64,
    pub numerical_error: Option<&'a String>,
    pub numerical_n: Option<&'a f64>,
    pub pressures_bar: PressuresJson,
    pub samples: usize,
    pub start_s: f64,
}

impl<'a> WindowJson<'a> {
    fn new(w: &'a WindowResult) -> WindowJson<'a> {
        WindowJson {
            analytical_error: w.analytical.model.as_ref().err(),
            analytical_n: w.analytical.model.as_ref().ok(),
            end_s: w.end_s,
            first_sample: w.window.start,
            in_statistics: w.in_statistics,
            l1ex_m: w.l1ex.mean,
            l1ex_std_m: w.l1ex.std,
            l2ex_m: w.l2ex.mean,
            l2ex_std_m: w.l2ex.std,
            measured_minus_analytical_n: w.analytical.diff,
            measured_minus_analytical_pct: w.analytical.diff_pct,
            measured_minus_numerical_n: w.numerical.diff,
            measured_minus_numerical_pct: w.numerical.diff_pct,
            measured_n: w.measured.mean,
            measured_std_n: w.measured.std,
            numerical_error: w.numerical.model.as_ref().err(),
            numerical_n: w.numerical.model.as_ref().ok(),
            pressures_bar: PressuresJson {
                p_lift_piston: StatsJson::bar(&w.p_lift_piston),
                p_lift_rod: StatsJson::bar(&w.p_lift_rod),
                p_tilt_piston: StatsJson::bar(&w.p_tilt_piston),
                p_tilt_rod: StatsJson::bar(&w.p_tilt_rod),
            },
            samples: w.window.samples(),
            start_s: w.start_s,
        }
    }
}

/// A number with `d` decimals, or `-` for none / NaN.
/// A force held in N, shown in kN to 10 N (finer than any window's mean
/// uncertainty: the demo's per-window std is ~700 N over 100+ samples).
fn kn(v: Option<f64>) -> String {
    num(v.map(|x| x / 1e3), 2)
}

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

/// The windows' table (measured vs both models, N) and their spread (std: mm,
/// pressures in bar), with the model errors of any window.
fn window_tables(s: &mut String, v: &Validation) {
    let _ = writeln!(
        s,
        "{:>3} {:>9} {:>9} {:>6} {:>8} {:>8} {:>13} {:>9} {:>15} {:>10} {:>7} {:>14} {:>10} {:>7}",
        "#",
        "start [s]",
        "end [s]",
        "n",
        "L1ex [m]",
        "L2ex [m]",
        "measured [kN]",
        "std [kN]",
        "analytical [kN]",
        "diff [kN]",
        "[%]",
        "numerical [kN]",
        "diff [kN]",
        "[%]"
    );
    for (i, w) in v.windows.iter().enumerate() {
        let _ = writeln!(
            s,
            "{:>3} {:>9.2} {:>9.2} {:>6} {:>8.4} {:>8.4} {:>13} {:>9} {:>15} {:>10} {:>7} {:>14} {:>10} {:>7}{}",
            i + 1,
            w.start_s,
            w.end_s,
            w.window.samples(),
            w.l1ex.mean,
            w.l2ex.mean,
            kn(Some(w.measured.mean)),
            kn(Some(w.measured.std)),
            kn(w.analytical.model.as_ref().ok().copied()),
            kn(Some(w.analytical.diff)),
            num(Some(w.analytical.diff_pct), 2),
            kn(w.numerical.model.as_ref().ok().copied()),
            kn(Some(w.numerical.diff)),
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
    *s += "\nspread (std) within each window; pressures mean / std [bar]\n";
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
}

/// The data files beside the figures: (file name, CSV text) of the windows, the
/// models' curves and the trace.
pub fn csv_files(
    v: &Validation,
    curves: &[(f64, f64, f64)],
    s: &Samples<'_>,
) -> [(&'static str, String); 3] {
    [
        ("windows.csv", windows_csv(v)),
        ("curves.csv", curves_csv(v, curves)),
        ("trace.csv", trace_csv(s, v)),
    ]
}

pub fn windows_csv(v: &Validation) -> String {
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

pub fn curves_csv(v: &Validation, curves: &[(f64, f64, f64)]) -> String {
    let mut s = format!(
        "{} [m],analytical [N],numerical [N]\n",
        v.test.swept_name().to_ascii_lowercase()
    );
    for (x, a, n) in curves {
        let _ = writeln!(s, "{},{},{}", cell(*x), cell(*a), cell(*n));
    }
    s
}

pub fn trace_csv(s: &Samples<'_>, v: &Validation) -> String {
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
