//! Steady-state force validation (docs/model.md §9, §11): the tested cylinder's force,
//! measured from its pressures while the implement is still, against the analytical
//! and the numerical model at the same pose, both with the link and cylinder masses
//! unless `Config::minor_masses` is off (the thesis's massless-link model).
//!
//! Inputs are SI arrays: time s, extensions m, pressures Pa. Forces are in N, positive
//! when the cylinder pushes, always per actuator: the lift pressures come from ONE of
//! the `lift.count` lift cylinders, so the models' total lift force is divided by the
//! count (the tilt force likewise by `tilt.count`). Differences are
//! `measured - model`: positive when the machine needs more force than the model says.
//! A lift test holds the tilt cylinder and sweeps the lift cylinder; a tilt test the
//! other way round.

use crate::analysis::steady::{self, Stats, Window, stats};
use crate::console::Note;
use crate::machine::{Cylinder, Machine};
use crate::math::{Real, Vec2};
use crate::model::{self, ModelError, ModelKind, Options};

/// Which cylinder a test sweeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Test {
    /// Tilt cylinder held, lift cylinder extended step by step.
    Lift,
    /// Lift cylinder held, tilt cylinder extended step by step.
    Tilt,
}

impl Test {
    pub fn as_str(self) -> &'static str {
        match self {
            Test::Lift => "lift",
            Test::Tilt => "tilt",
        }
    }
    /// The tested (swept) cylinder.
    pub fn cylinder(self, m: &Machine) -> &Cylinder {
        match self {
            Test::Lift => &m.lift,
            Test::Tilt => &m.tilt,
        }
    }
    /// Name of the swept extension.
    pub fn swept_name(self) -> &'static str {
        match self {
            Test::Lift => "L1ex",
            Test::Tilt => "L2ex",
        }
    }
    /// Name of the held extension.
    pub fn held_name(self) -> &'static str {
        match self {
            Test::Lift => "L2ex",
            Test::Tilt => "L1ex",
        }
    }
    /// (l1ex, l2ex) from the swept and held extensions.
    pub fn pose_of(self, swept: Real, held: Real) -> (Real, Real) {
        match self {
            Test::Lift => (swept, held),
            Test::Tilt => (held, swept),
        }
    }
}

pub use crate::analysis::steady::Samples;

/// What the validation is asked to do.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Config {
    /// What counts as still (SI).
    pub limits: steady::Limits,
    /// Windows whose mean L1ex is below this (m) are listed but left out of the
    /// statistics (the bucket may rest on the ground).
    pub min_l1ex: f64,
    /// The test kind; None: told from which extension moves.
    pub test: Option<Test>,
    /// Both models with the link and cylinder masses (the default, `--no-minor-masses`
    /// for the thesis's massless-link model).
    pub minor_masses: bool,
}

impl Default for Config {
    /// The `[steady]` table of the defaults file (src/analysis/defaults.toml).
    fn default() -> Self {
        let d = crate::analysis::defaults::steady();
        Config {
            limits: d.limits(),
            min_l1ex: d.min_l1ex_m,
            test: None,
            minor_masses: true,
        }
    }
}

/// One model's force at a window's pose and its difference from the measurement.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    /// Per-actuator model force (N), or why the model gave none.
    pub model: Result<f64, String>,
    /// measured - model (N); NaN without a model force.
    pub diff: f64,
    /// 100 (measured - model) / |measured| (%); NaN without a model force or when
    /// the measured force is zero.
    pub diff_pct: f64,
}

impl Comparison {
    fn new(measured: f64, model: Result<f64, String>) -> Comparison {
        match model {
            Ok(f) => {
                let diff = measured - f;
                let diff_pct = if measured != 0.0 {
                    100.0 * diff / measured.abs()
                } else {
                    f64::NAN
                };
                Comparison {
                    model: Ok(f),
                    diff,
                    diff_pct,
                }
            }
            Err(e) => Comparison {
                model: Err(e),
                diff: f64::NAN,
                diff_pct: f64::NAN,
            },
        }
    }
}

/// One steady-state window with its statistics and both comparisons.
#[derive(Debug, Clone, PartialEq)]
pub struct WindowResult {
    pub window: Window,
    pub start_s: f64,
    pub end_s: f64,
    /// Counted in the statistics (mean L1ex at least `min_l1ex`).
    pub in_statistics: bool,
    pub l1ex: Stats,
    pub l2ex: Stats,
    /// Pa
    pub p_lift_piston: Stats,
    pub p_lift_rod: Stats,
    pub p_tilt_piston: Stats,
    pub p_tilt_rod: Stats,
    /// The tested cylinder's force per actuator (N), sample by sample.
    pub measured: Stats,
    pub analytical: Comparison,
    pub numerical: Comparison,
}

impl WindowResult {
    /// Mean swept extension (m).
    pub fn swept(&self, test: Test) -> f64 {
        match test {
            Test::Lift => self.l1ex.mean,
            Test::Tilt => self.l2ex.mean,
        }
    }
}

/// RMS and max |difference| of one model over the windows in the statistics.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ModelSummary {
    /// Windows that entered (in the statistics, with a model force).
    pub windows: usize,
    /// sqrt(mean(diff^2)) (N); NaN with no window.
    pub rms_n: f64,
    /// max |diff| (N); NaN with no window.
    pub max_abs_n: f64,
    /// mean(diff) (N), the bias: positive = measured above the model.
    pub mean_n: f64,
    /// The RMS difference in % of the RMS measured force over the same windows,
    /// 100 rms(diff) / rms(measured): a mean of per-window % would blow up where
    /// the measured force crosses zero (a tilt test's far end).
    pub rms_pct: f64,
}

impl ModelSummary {
    fn of(windows: &[WindowResult], pick: impl Fn(&WindowResult) -> &Comparison) -> ModelSummary {
        let mut d = Vec::new();
        let mut measured_sq = 0.0;
        for w in windows.iter().filter(|w| w.in_statistics) {
            let c = pick(w);
            if c.model.is_ok() && c.diff.is_finite() {
                d.push(c.diff);
                measured_sq += w.measured.mean * w.measured.mean;
            }
        }
        let n = d.len();
        if n == 0 {
            return ModelSummary {
                windows: 0,
                rms_n: f64::NAN,
                max_abs_n: f64::NAN,
                mean_n: f64::NAN,
                rms_pct: f64::NAN,
            };
        }
        let nf = n as f64;
        let rms_n = (d.iter().map(|x| x * x).sum::<f64>() / nf).sqrt();
        let max_abs_n = d.iter().fold(0.0, |a: f64, x| a.max(x.abs()));
        let mean_n = d.iter().sum::<f64>() / nf;
        let measured_rms = (measured_sq / nf).sqrt();
        let rms_pct = if measured_rms > 0.0 {
            100.0 * rms_n / measured_rms
        } else {
            f64::NAN
        };
        ModelSummary {
            windows: n,
            rms_n,
            max_abs_n,
            mean_n,
            rms_pct,
        }
    }
}

/// How the test kind was settled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum TestSource {
    /// `--test` named it.
    Given,
    /// The swept extension moved more than the held one.
    Detected,
}

/// The whole validation of one log.
#[derive(Debug, Clone, PartialEq)]
pub struct Validation {
    pub test: Test,
    pub test_source: TestSource,
    /// Robust range (2nd to 98th percentile, m) of L1ex and L2ex over the log.
    pub l1ex_range: f64,
    pub l2ex_range: f64,
    /// The held extension over the windows in the statistics (all windows if none
    /// is): statistics of the windows' means (m).
    pub held: Stats,
    pub windows: Vec<WindowResult>,
    pub analytical: ModelSummary,
    pub numerical: ModelSummary,
    /// The model with the smaller RMS difference (None: no comparison possible).
    pub closer: Option<ModelKind>,
    /// The tested cylinder's measured force per actuator (N), every sample.
    pub measured_trace: Vec<f64>,
    /// Notes for stderr (both extensions move, numerical model missing, ...).
    pub notes: Vec<Note>,
}

/// Why a log cannot be validated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ValidateError {
    #[error(transparent)]
    Steady(#[from] steady::SteadyError),
    #[error(
        "no still period: no stretch of at least {min_duration} s where both extensions move slower than \
         {ext_rate} m/s and all four pressures slower than {p_rate} bar/s (rates fitted over {fit} s); \
         the longest still stretch lasts {longest:.2} s; {moving}; \
         --max-extension-rate, --max-pressure-rate, --fit-window and --min-duration change the limits"
    )]
    NoStill {
        min_duration: f64,
        ext_rate: f64,
        p_rate: f64,
        fit: f64,
        longest: f64,
        moving: String,
    },
    #[error(
        "cannot tell a lift test from a tilt test: neither extension moves (L1ex range {l1:.4} m, L2ex range \
         {l2:.4} m); give --test lift or --test tilt"
    )]
    NoSweep { l1: f64, l2: f64 },
}

/// The model's force of the tested cylinder per actuator (N) at (l1ex, l2ex), no
/// external load.
pub fn model_force(
    m: &Machine,
    kind: ModelKind,
    opts: Options,
    test: Test,
    l1ex: Real,
    l2ex: Real,
) -> Result<f64, ModelError> {
    let pose = model::pose(m, kind, l1ex, l2ex)?;
    let f = model::forces(m, kind, opts, &pose, Vec2::zeros())?;
    Ok(match test {
        Test::Lift => f.lift_total / f64::from(m.lift.count),
        Test::Tilt => f.tilt / f64::from(m.tilt.count),
    })
}

/// The model curve over the swept extension at the held one: `n + 1` points from 0
/// to the stroke, NaN where the pose is unreachable or the model fails.
pub fn model_curve(
    m: &Machine,
    kind: ModelKind,
    opts: Options,
    test: Test,
    held: Real,
    n: usize,
) -> Vec<(f64, f64)> {
    let stroke = test.cylinder(m).stroke;
    (0..=n)
        .map(|i| {
            let x = stroke * i as f64 / n.max(1) as f64;
            let (l1, l2) = test.pose_of(x, held);
            (
                x,
                model_force(m, kind, opts, test, l1, l2).unwrap_or(f64::NAN),
            )
        })
        .collect()
}

/// The measured force per actuator (N) of the tested cylinder at every sample.
pub fn measured_force(m: &Machine, test: Test, s: &Samples<'_>) -> Vec<f64> {
    let cyl = test.cylinder(m);
    let (pp, pr) = match test {
        Test::Lift => (s.p_lift_piston, s.p_lift_rod),
        Test::Tilt => (s.p_tilt_piston, s.p_tilt_rod),
    };
    pp.iter()
        .zip(pr)
        .map(|(a, b)| cyl.force_from_pressures(*a, *b))
        .collect()
}

/// The 2nd-to-98th-percentile range of the finite values (0 with fewer than two).
pub fn robust_range(values: &[f64]) -> f64 {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.len() < 2 {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    let q = |p: f64| v[((v.len() - 1) as f64 * p).round() as usize];
    q(0.98) - q(0.02)
}

/// Smallest robust range (m) that counts as a sweep.
pub const MIN_SWEEP: f64 = 0.01;

/// Tells a lift test from a tilt test by which extension moves more; notes say when
/// both move. Ranges in m.
pub fn detect_test(l1_range: f64, l2_range: f64) -> Result<(Test, Option<Note>), ValidateError> {
    if l1_range.max(l2_range) < MIN_SWEEP {
        return Err(ValidateError::NoSweep {
            l1: l1_range,
            l2: l2_range,
        });
    }
    let test = if l1_range >= l2_range {
        Test::Lift
    } else {
        Test::Tilt
    };
    let (big, small) = if l1_range >= l2_range {
        (l1_range, l2_range)
    } else {
        (l2_range, l1_range)
    };
    let note = (small > 0.5 * big).then(|| {
        Note::info(format!(
            "both extensions move (L1ex range {l1_range:.4} m, L2ex range {l2_range:.4} m); taking a {} test \
             (--test overrides)",
            test.as_str()
        ))
    });
    Ok((test, note))
}

/// Finds the steady-state windows of `s` and compares each with both models.
pub fn validate(m: &Machine, s: &Samples<'_>, cfg: &Config) -> Result<Validation, ValidateError> {
    let found = still_windows(s, cfg)?;
    let mut notes = Vec::new();
    let l1ex_range = robust_range(s.l1ex);
    let l2ex_range = robust_range(s.l2ex);
    let (test, test_source) = match cfg.test {
        Some(t) => (t, TestSource::Given),
        None => {
            let (t, note) = detect_test(l1ex_range, l2ex_range)?;
            notes.extend(note);
            (t, TestSource::Detected)
        }
    };
    let measured_trace = measured_force(m, test, s);
    let windows = window_results(m, s, cfg, test, &found.windows, &measured_trace, &mut notes);
    let below = windows.iter().filter(|w| !w.in_statistics).count();
    if below > 0 {
        notes.push(Note::info(format!(
            "{below} of {} windows lie below L1ex {} m (the bucket may rest on the ground): listed, not in the statistics",
            windows.len(),
            cfg.min_l1ex
        )));
    }
    let held = held_extension(&windows, test);
    let analytical = ModelSummary::of(&windows, |w| &w.analytical);
    let numerical = ModelSummary::of(&windows, |w| &w.numerical);
    let closer = closer_model(&analytical, &numerical, &mut notes);
    Ok(Validation {
        test,
        test_source,
        l1ex_range,
        l2ex_range,
        held,
        windows,
        analytical,
        numerical,
        closer,
        measured_trace,
        notes,
    })
}

/// The still windows of the four pressures and two extensions (rates in Pa/s and
/// m/s); none is an error that says how much of each signal moves.
fn still_windows(s: &Samples<'_>, cfg: &Config) -> Result<steady::Found, ValidateError> {
    let signals = cfg.limits.signals_of(s);
    let found = cfg.limits.find(s)?;
    if !found.windows.is_empty() {
        return Ok(found);
    }
    let moving: Vec<String> = signals
        .iter()
        .zip(&found.moving_fraction)
        .map(|(sig, f)| format!("{} {:.0} %", sig.name, 100.0 * f))
        .collect();
    Err(ValidateError::NoStill {
        min_duration: cfg.limits.min_duration_s,
        ext_rate: cfg.limits.extension_rate_m_per_s,
        p_rate: cfg.limits.pressure_rate_pa_per_s / 1e5,
        fit: cfg.limits.fit_window_s,
        longest: found.longest,
        moving: format!(
            "samples moving faster than the limit: {}",
            moving.join(", ")
        ),
    })
}

/// Each window's means and the tested cylinder's measured force (N) against both
/// models' at the window's mean pose; a window the numerical model cannot solve is
/// counted in one warning.
fn window_results(
    m: &Machine,
    s: &Samples<'_>,
    cfg: &Config,
    test: Test,
    found: &[Window],
    measured_trace: &[f64],
    notes: &mut Vec<Note>,
) -> Vec<WindowResult> {
    let mut windows = Vec::with_capacity(found.len());
    let mut numerical_errors = 0usize;
    for w in found {
        let r = w.range();
        let l1ex = stats(&s.l1ex[r.clone()]);
        let l2ex = stats(&s.l2ex[r.clone()]);
        let measured = stats(&measured_trace[r.clone()]);
        let opts = Options {
            minor_masses: cfg.minor_masses,
        };
        let model_at = |kind| {
            model_force(m, kind, opts, test, l1ex.mean, l2ex.mean).map_err(|e| e.to_string())
        };
        let numerical = model_at(ModelKind::Numerical);
        if numerical.is_err() {
            numerical_errors += 1;
        }
        windows.push(WindowResult {
            window: *w,
            start_s: w.start_time(s.time),
            end_s: w.end_time(s.time),
            in_statistics: l1ex.mean >= cfg.min_l1ex,
            l1ex,
            l2ex,
            p_lift_piston: stats(&s.p_lift_piston[r.clone()]),
            p_lift_rod: stats(&s.p_lift_rod[r.clone()]),
            p_tilt_piston: stats(&s.p_tilt_piston[r.clone()]),
            p_tilt_rod: stats(&s.p_tilt_rod[r]),
            measured,
            analytical: Comparison::new(measured.mean, model_at(ModelKind::Analytical)),
            numerical: Comparison::new(measured.mean, numerical),
        });
    }
    if numerical_errors > 0 {
        notes.push(Note::warning(format!(
            "the numerical model gave no force at {numerical_errors} of {} windows (see the windows table)",
            windows.len()
        )));
    }
    windows
}

/// The held extension (m) over the windows in the statistics (all of them when
/// none is): L2ex in a lift test, L1ex in a tilt test.
fn held_extension(windows: &[WindowResult], test: Test) -> Stats {
    let any = windows.iter().any(|w| w.in_statistics);
    let held_means: Vec<f64> = windows
        .iter()
        .filter(|w| w.in_statistics || !any)
        .map(|w| match test {
            Test::Lift => w.l2ex.mean,
            Test::Tilt => w.l1ex.mean,
        })
        .collect();
    stats(&held_means)
}

/// The model with the smaller RMS error (numerical on a tie: RMS within 1e-9 of
/// each other, the models' round-off when they carry the same physics), when both
/// cover a window; a warning when they cover different windows.
fn closer_model(
    analytical: &ModelSummary,
    numerical: &ModelSummary,
    notes: &mut Vec<Note>,
) -> Option<ModelKind> {
    if analytical.windows == 0 || numerical.windows == 0 {
        return None;
    }
    if numerical.windows != analytical.windows {
        notes.push(Note::warning(format!(
            "the analytical model covers {} windows, the numerical {}: their RMS differ in basis",
            analytical.windows, numerical.windows
        )));
    }
    let tie = 1e-9 * numerical.rms_n.max(analytical.rms_n);
    Some(if numerical.rms_n <= analytical.rms_n + tie {
        ModelKind::Numerical
    } else {
        ModelKind::Analytical
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_test_kind_follows_the_moving_extension() {
        assert_eq!(detect_test(0.6, 0.001).unwrap(), (Test::Lift, None));
        assert_eq!(detect_test(0.0, 0.4).unwrap(), (Test::Tilt, None));
        let (t, note) = detect_test(0.5, 0.3).unwrap();
        assert_eq!(t, Test::Lift);
        let note = note.unwrap();
        assert_eq!(note.level, crate::console::Level::Info);
        assert!(note.text.contains("both extensions move"));
        let e = detect_test(0.002, 0.003).unwrap_err().to_string();
        assert!(e.contains("--test lift"), "{e}");
    }

    #[test]
    fn robust_range_ignores_a_few_outliers_and_blanks() {
        // 0..=99 with two wild outliers: the 2nd..98th percentile range stays near 97.
        let mut v: Vec<f64> = (0..100).map(f64::from).collect();
        v[3] = 1e6;
        v.push(f64::NAN);
        let r = robust_range(&v);
        assert!((90.0..100.0).contains(&r), "{r}");
    }

    #[test]
    fn comparison_is_measured_minus_model_in_n_and_percent() {
        // measured 50 kN, model 48 kN: diff +2 kN = 4 % of the measured force.
        let c = Comparison::new(50_000.0, Ok(48_000.0));
        assert_eq!(c.diff, 2000.0);
        assert!((c.diff_pct - 4.0).abs() < 1e-12);
        let c = Comparison::new(50_000.0, Err("no".into()));
        assert!(c.diff.is_nan());
    }

    /// A tilt test at L1ex 0.7 m with holds at L2ex 0.0 (beyond the dump stop: the
    /// pose is unreachable) and 0.3 m, 3 s each, 20 Hz, 2 s ramp between.
    #[test]
    fn an_unreachable_window_is_listed_with_the_reason_and_left_out_of_the_rms() {
        let m = Machine::reference();
        let n = 60 + 40 + 60;
        let time: Vec<f64> = (0..n).map(|i| i as f64 * 0.05).collect();
        let l2: Vec<f64> = (0..n)
            .map(|i| match i {
                0..60 => 0.0,
                60..100 => 0.3 * (i - 59) as f64 / 41.0,
                _ => 0.3,
            })
            .collect();
        let l1 = vec![0.7; n];
        let p = |v: f64| vec![v; n];
        let (pp, pr) = (p(40e5), p(2e5));
        let (tp, tr): (Vec<f64>, Vec<f64>) = l2.iter().map(|x| (20e5 + 1e6 * x, 1e5)).unzip();
        let s = Samples {
            time: &time,
            l1ex: &l1,
            l2ex: &l2,
            p_lift_piston: &pp,
            p_lift_rod: &pr,
            p_tilt_piston: &tp,
            p_tilt_rod: &tr,
        };
        let v = validate(&m, &s, &Config::default()).unwrap();
        assert_eq!(v.test, Test::Tilt);
        assert_eq!(v.windows.len(), 2);
        let e = v.windows[0].analytical.model.clone().unwrap_err();
        assert!(e.contains("dump stop"), "{e}");
        assert!(v.windows[0].numerical.model.is_err());
        assert!(v.windows[1].analytical.model.is_ok());
        assert_eq!((v.analytical.windows, v.numerical.windows), (1, 1));
        // Window 2's measured tilt force: 23 bar x piston area - 1 bar x annulus.
        let f = m.tilt.force_from_pressures(23e5, 1e5);
        assert!((v.windows[1].measured.mean - f).abs() < 1e-6);
        assert!((v.analytical.rms_n - v.windows[1].analytical.diff.abs()).abs() < 1e-9);
    }

    #[test]
    fn per_actuator_model_force_is_the_total_over_the_count() {
        let m = Machine::reference();
        let pose = model::pose(&m, ModelKind::Analytical, 0.3, 0.37).unwrap();
        let f = model::forces(
            &m,
            ModelKind::Analytical,
            Options::default(),
            &pose,
            Vec2::zeros(),
        )
        .unwrap();
        let per = model_force(
            &m,
            ModelKind::Analytical,
            Options::default(),
            Test::Lift,
            0.3,
            0.37,
        )
        .unwrap();
        assert!((per * f64::from(m.lift.count) - f.lift_total).abs() < 1e-9);
    }
}
