//! The validation figure (`loadercal validate`): the tested cylinder's force over the
//! swept extension, with the analytical and numerical model curves at the held
//! extension, the continuous measured trace and the steady-state windows as points
//! with spread bars (mean +- 1 std); below it, measured - model per window
//! ([`figure`]). Also the log's check plot against time (pressures, extensions,
//! the measured force, windows shaded) and the histogram of the windows'
//! differences ([`check_figures`]).
//!
//! Input in SI (m, N); the figure shows extensions in m and forces in kN.
//!
//! File names say what a figure shows and, where the model enters, the machine's
//! state: `lift-forces-nominal.png`, `lift-histogram-of-differences-corrected.png`,
//! `lift-log-time-series.png` ([`forces_stem`], [`histogram_stem`], [`time_series_stem`]).

use std::path::{Path, PathBuf};

use plotters::style::RGBColor;

use crate::analysis::validate::{Samples, Test, Validation, WindowResult};
use crate::analysis::validate_summary::Summary;

use super::{Legend, LineChart, Panel, Series, SeriesStyle, color, render};

/// `<test>-forces-<state>`: the force figure's file stem (state `nominal` or
/// `corrected`). The stems sort with it first: pages show a run's figures in name
/// order, and the index takes the first as the run's thumbnail.
pub fn forces_stem(test: Test, state: &str) -> String {
    format!("{}-forces-{state}", test.as_str())
}

/// `<test>-histogram-of-differences-<state>`: the histogram of the windows' differences.
pub fn histogram_stem(test: Test, state: &str) -> String {
    format!("{}-histogram-of-differences-{state}", test.as_str())
}

/// `<test>-log-time-series`: the log against time (no model in it).
pub fn time_series_stem(test: Test) -> String {
    format!("{}-log-time-series", test.as_str())
}

/// One steady-state window as plotted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindowPoint {
    /// Mean swept extension (m).
    pub x: f64,
    /// Mean measured force (N) and its standard deviation (N).
    pub measured: f64,
    pub spread: f64,
    /// measured - model (N); NaN where the model gave none.
    pub diff_analytical: f64,
    pub diff_numerical: f64,
    /// Counted in the statistics (else drawn in grey).
    pub in_statistics: bool,
}

/// Everything the figure shows.
#[derive(Debug, Clone, PartialEq)]
pub struct ValidationFigure {
    pub title: String,
    /// E.g. `lift extension L1ex [m]`.
    pub x_label: String,
    /// E.g. `lift force per cylinder`; ` [kN]` is appended.
    pub force_label: String,
    /// Every sample: (swept extension m, measured force N).
    pub trace: Vec<(f64, f64)>,
    /// Model curves at the held extension: (swept extension m, force N), NaN = unreachable.
    pub analytical: Vec<(f64, f64)>,
    pub numerical: Vec<(f64, f64)>,
    pub windows: Vec<WindowPoint>,
    /// Whether both model curves carry the link and cylinder masses.
    pub minor_masses: bool,
}

const TRACE: RGBColor = RGBColor(190, 190, 190);
const EXCLUDED: RGBColor = RGBColor(150, 150, 150);
const MEASURED: RGBColor = RGBColor(0, 0, 0);

/// Drops points of a dense trace that lie within `frac` of the data's span (in x
/// and y) of the last kept point, so no two consecutive points fall on one pixel:
/// zero-length segments of wide bitmap lines render as spikes. Blanks are kept
/// (they break the line).
pub fn thin(points: &[(f64, f64)], frac: f64) -> Vec<(f64, f64)> {
    let span = |f: fn(&(f64, f64)) -> f64| {
        let (lo, hi) = points
            .iter()
            .map(f)
            .filter(|v| v.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
        if hi > lo { hi - lo } else { 1.0 }
    };
    let (dx, dy) = (frac * span(|p| p.0), frac * span(|p| p.1));
    let mut out: Vec<(f64, f64)> = Vec::with_capacity(points.len());
    for &p in points {
        let keep = match out.last() {
            Some(&q)
                if p.0.is_finite() && p.1.is_finite() && q.0.is_finite() && q.1.is_finite() =>
            {
                (p.0 - q.0).abs() > dx || (p.1 - q.1).abs() > dy
            }
            _ => true,
        };
        if keep {
            out.push(p);
        }
    }
    out
}

/// Whether a curve ends lower than it starts (mean of its last third below its
/// first third): then its upper right corner is free for the legend.
fn falls(points: &[(f64, f64)]) -> bool {
    let ys: Vec<f64> = points
        .iter()
        .map(|p| p.1)
        .filter(|v| v.is_finite())
        .collect();
    let k = ys.len() / 3;
    if k == 0 {
        return false;
    }
    let mean = |s: &[f64]| s.iter().sum::<f64>() / s.len() as f64;
    mean(&ys[ys.len() - k..]) < mean(&ys[..k])
}

/// Each segment of a line on its own (a blank after every segment), so a noisy trace
/// that reverses sharply is drawn without joins: wide bitmap lines put long miter
/// spikes on sharp joins.
pub fn unjoined(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(3 * points.len());
    for w in points.windows(2) {
        out.extend([w[0], w[1], (f64::NAN, f64::NAN)]);
    }
    out
}

fn kn(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    points.iter().map(|(x, y)| (*x, y / 1e3)).collect()
}

impl ValidationFigure {
    /// The chart: force panel over the difference panel.
    pub fn chart(&self) -> LineChart {
        let inside: Vec<&WindowPoint> = self.windows.iter().filter(|w| w.in_statistics).collect();
        let outside: Vec<&WindowPoint> = self.windows.iter().filter(|w| !w.in_statistics).collect();
        let masses = if self.minor_masses {
            "with minor masses"
        } else {
            "no minor masses"
        };
        let mut main = vec![
            Series::line(
                "measured, continuous",
                kn(&unjoined(&thin(&self.trace, 0.004))),
            )
            .with_color(TRACE),
            Series::line(format!("analytical model ({masses})"), kn(&self.analytical))
                .with_color(color(0)),
            Series::line(format!("numerical model ({masses})"), kn(&self.numerical))
                .with_color(color(1)),
            Series::points(
                "steady-state windows (mean +- 1 std)",
                inside.iter().map(|w| (w.x, w.measured / 1e3)).collect(),
            )
            .with_error_bars(inside.iter().map(|w| w.spread / 1e3).collect())
            .with_color(MEASURED),
        ];
        if !outside.is_empty() {
            main.push(
                Series::points(
                    "windows below --min-l1ex (not in the statistics)",
                    outside.iter().map(|w| (w.x, w.measured / 1e3)).collect(),
                )
                .with_error_bars(outside.iter().map(|w| w.spread / 1e3).collect())
                .with_color(EXCLUDED),
            );
        }
        let mut main = Panel::new(
            self.x_label.clone(),
            format!("{} [kN]", self.force_label),
            main,
        );
        main.legend = if falls(&self.analytical) {
            Legend::UpperRight
        } else {
            Legend::LowerRight
        };
        let x_range = main.x_extent();
        let diff = vec![
            Series::line("", vec![(x_range.0, 0.0), (x_range.1, 0.0)])
                .with_style(SeriesStyle::Dashed)
                .with_color(EXCLUDED),
            Series::points(
                "measured - analytical",
                inside
                    .iter()
                    .map(|w| (w.x, w.diff_analytical / 1e3))
                    .collect(),
            )
            .with_error_bars(inside.iter().map(|w| w.spread / 1e3).collect())
            .with_color(color(0)),
            Series::points(
                "measured - numerical",
                inside
                    .iter()
                    .map(|w| (w.x, w.diff_numerical / 1e3))
                    .collect(),
            )
            .with_error_bars(inside.iter().map(|w| w.spread / 1e3).collect())
            .with_color(color(1)),
        ];
        let mut diff = Panel::new(self.x_label.clone(), "difference [kN]", diff);
        diff.legend = Legend::UpperLeft;
        // Headroom above the points for the legend.
        let (lo, hi) = crate::plot::padded_range(
            inside.iter().flat_map(|w| {
                let e = if w.spread.is_finite() { w.spread } else { 0.0 };
                [
                    w.diff_analytical - e,
                    w.diff_analytical + e,
                    w.diff_numerical - e,
                    w.diff_numerical + e,
                    0.0,
                ]
                .map(|v| v / 1e3)
            }),
            0.0,
        );
        let span = hi - lo;
        diff.y_range = Some((lo - 0.1 * span, hi + 0.8 * span));
        LineChart::with_differences(self.title.clone(), main, diff)
    }

    /// Writes `<stem>.png` and `<stem>.svg`; returns the paths.
    pub fn render(&self, stem: &Path) -> anyhow::Result<Vec<PathBuf>> {
        render(&self.chart(), stem)
    }
}

/// The time-series check plot of the log (pressures, extensions, the measured
/// force against time with the windows shaded) and the histogram of the windows'
/// differences measured - model, per model.
pub fn check_figures(
    r: &Summary,
    s: &Samples<'_>,
    v: &Validation,
    dir: &Path,
) -> anyhow::Result<Vec<PathBuf>> {
    use crate::plot::timeseries::{Shading, Track, check_chart, histogram_chart};
    let name = Path::new(&r.source)
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let syn = if r.synthetic.is_synthetic() {
        "SYNTHETIC: "
    } else {
        ""
    };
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
    let span = |w: &WindowResult| (w.start_s, w.end_s);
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
        ..Shading::default()
    };
    let title = format!("{syn}{name}: the log against time");
    let chart = check_chart(&title, s.time, &tracks, &shade);
    let mut files = crate::plot::render(&chart, &dir.join(time_series_stem(v.test)))?;
    let diffs = |f: &dyn Fn(&WindowResult) -> f64| -> Vec<f64> {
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
    let title = format!(
        "{syn}{name}: differences of the steady-state windows ({n}), {} machine",
        r.machine_state
    );
    let x = format!("difference of the {} [kN]", r.force_label(v.test));
    let chart = histogram_chart(&title, &x, &sets, bins);
    files.extend(crate::plot::render(
        &chart,
        &dir.join(histogram_stem(v.test, r.machine_state)),
    )?);
    Ok(files)
}

pub fn figure(
    r: &Summary,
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
        "{}steady-state {} test at {} = {:.3} m, {} machine: {name}",
        if r.synthetic.is_synthetic() {
            "SYNTHETIC: "
        } else {
            ""
        },
        v.test.as_str(),
        v.test.held_name(),
        v.held.mean,
        r.machine_state,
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thinning_drops_near_duplicates_and_keeps_blanks() {
        // Span 1 in x and y; frac 0.01: (0.005, 0.005) is within 0.01 of (0, 0).
        let p = [
            (0.0, 0.0),
            (0.005, 0.005),
            (0.5, 0.5),
            (f64::NAN, 0.5),
            (0.5, 0.5),
            (1.0, 1.0),
        ];
        let t = thin(&p, 0.01);
        assert_eq!(t.len(), 5);
        assert_eq!(t[1], (0.5, 0.5));
        assert!(t[2].0.is_nan());
    }

    #[test]
    fn the_chart_carries_both_models_the_windows_and_the_differences_in_kn() {
        let fig = ValidationFigure {
            minor_masses: true,
            title: "t".into(),
            x_label: "lift extension L1ex [m]".into(),
            force_label: "lift force per cylinder".into(),
            trace: vec![(0.0, 1000.0), (0.1, 2000.0)],
            analytical: vec![(0.0, 1500.0), (0.8, f64::NAN)],
            numerical: vec![(0.0, 1600.0)],
            windows: vec![
                WindowPoint {
                    x: 0.02,
                    measured: 900.0,
                    spread: 10.0,
                    diff_analytical: -600.0,
                    diff_numerical: -700.0,
                    in_statistics: false,
                },
                WindowPoint {
                    x: 0.3,
                    measured: 3000.0,
                    spread: 20.0,
                    diff_analytical: 100.0,
                    diff_numerical: -50.0,
                    in_statistics: true,
                },
            ],
        };
        let c = fig.chart();
        assert_eq!(c.panels.len(), 2);
        assert_eq!(
            c.panels[0].series.len(),
            5,
            "trace, two models, windows in and out"
        );
        assert_eq!(c.panels[0].series[3].points, vec![(0.3, 3.0)]);
        assert_eq!(c.panels[1].series[1].points, vec![(0.3, 0.1)]);
        assert_eq!(c.panels[1].series[2].points, vec![(0.3, -0.05)]);
        let (png, svg) = crate::plot::render_bytes(&c).unwrap();
        assert!(!png.is_empty() && svg.contains("difference [kN]"));
    }
}
