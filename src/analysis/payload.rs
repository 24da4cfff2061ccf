//! Payload over time (docs/model.md §7, §13, §14): the external force (Fx, Fz) at the bucket
//! CoG P and the payload it stands for at every sample of a calibrated log, the
//! loading cycles (the load settled after the bucket leaves the pile, then the dump)
//! with a payload per cycle and its uncertainty, and the horizontal-force peaks of a
//! push test.
//!
//! Frames and signs: chassis frame, x forward, z up; Fx > 0 pushes the bucket
//! forward, so a pile or a test rig the bucket pushes against gives Fx < 0. Payload
//! (kg) = the external force's component along gravity / g (= -Fz / g on level
//! ground), positive for a load in the bucket. SI inside: s, m, Pa, N, kg.
//!
//! Method:
//! - the out-of-contact Fx ("baseline"): the median of the mean Fx of the
//!   steady-state windows out of contact ([`crate::analysis::steady`]: both
//!   extensions and all four pressures still); a model error leaves a few kN even
//!   out of contact;
//! - pile contact: the push (baseline - Fx, Fx smoothed) above `contact_fx_n`, until
//!   it falls below `release_fraction` of that (hysteresis); each such excursion is a
//!   contact (a dig, or a push against the rig) with its peak;
//! - the loading cycles, their carry windows and payloads, and the uncertainty
//!   budget: [`crate::analysis::carry`], on the CoG-independent estimate of
//!   [`crate::analysis::loading`] (docs/model.md §17); the contacts above are kept
//!   only where that estimate flags a contact (never on Fx at P alone).

use serde::Serialize;

use crate::analysis::carry::{Budget, Carry, LoadingCycle};
use crate::analysis::steady::{self, Signal, Window};
pub use crate::calibrate::samples::{PRESSURES, Samples};
use crate::machine::Machine;
use crate::model::{self, ModelError, ModelKind, Options};

/// Detection and steadiness settings (defaults in `defaults.toml`, `[payload]`, the
/// steady-state ones from `[steady]`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Settings {
    /// |Fx| (N) above which the bucket is in contact with a pile or a rig.
    pub contact_fx_n: f64,
    /// A contact ends when |Fx| falls below this fraction of `contact_fx_n`.
    pub release_fraction: f64,
    /// Fx is averaged over this long a centred window (s) before contacts are looked
    /// for, so that pressure noise does not make contacts of its own.
    pub smooth_s: f64,
    /// Shortest contact (s); shorter excursions are noise.
    pub min_contact_s: f64,
    /// A contact's peak is the largest |Fx| of a centred mean over this long a window
    /// (s): short enough to keep a sharp peak (a linear rise at a N/s and fall at
    /// b N/s loses about w/2 ab/(a+b)), long enough to average the noise.
    pub peak_smooth_s: f64,
    /// Carry windows with a mean L1ex below this (m) are left out (the bucket may rest
    /// on the ground).
    #[serde(skip_deserializing)]
    pub min_l1ex_m: f64,
    /// The dump: the payload falls below this fraction of the cycle's payload.
    pub dump_fraction: f64,
    /// A carry window with less payload (kg) is no loading cycle (the payload command;
    /// the scale test reads the empty bucket's window too).
    pub min_cycle_payload_kg: f64,
    /// Steady state: largest |rate| of an extension (m/s) and of a pressure (bar/s).
    #[serde(skip_deserializing)]
    pub max_extension_rate_m_per_s: f64,
    #[serde(skip_deserializing)]
    pub max_pressure_rate_bar_per_s: f64,
    /// Regression window for the rates (s) and the shortest steady window (s).
    #[serde(skip_deserializing)]
    pub fit_window_s: f64,
    #[serde(skip_deserializing)]
    pub min_duration_s: f64,
    /// Samples whose conditioning figure |obs| (docs/model.md §7) is below this are left
    /// blank: near the line O-H the inverse problem is singular and pressure noise
    /// or friction turns into Fx/Fz spikes that would look like contacts.
    pub min_obs: f64,
}

pub use crate::analysis::defaults::Defaults;

impl Settings {
    /// The steady-state limits in SI (the pressure rate from bar/s to Pa/s).
    pub fn steady_limits(&self) -> steady::Limits {
        steady::Limits {
            extension_rate_m_per_s: self.max_extension_rate_m_per_s,
            pressure_rate_pa_per_s: self.max_pressure_rate_bar_per_s * 1e5,
            fit_window_s: self.fit_window_s,
            min_duration_s: self.min_duration_s,
        }
    }
}

/// The estimate at every sample.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Series {
    pub fx_n: Vec<f64>,
    pub fz_n: Vec<f64>,
    pub payload_kg: Vec<f64>,
    pub obs: Vec<f64>,
    /// Total lift force (all cylinders) and tilt force (N) from the pressures.
    pub lift_n: Vec<f64>,
    pub tilt_n: Vec<f64>,
    /// Samples left NaN because a value was blank.
    pub blank: usize,
    /// Samples left NaN because the pose was unreachable or the model failed, with
    /// the first one (index and reason).
    pub failed: usize,
    pub first_failure: Option<(usize, String)>,
    /// Samples left NaN because |obs| < `min_obs` (near the singular curve), with
    /// the first one.
    pub near_singular: usize,
    pub first_near_singular: Option<usize>,
}

/// What the payload series keeps of one sample's estimate at P: the external force
/// (N), its conditioning figure obs, the payload it stands for (kg) and the total
/// lift and the tilt force (N) it came from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AtP {
    pub force: crate::math::Vec2,
    pub obs: f64,
    pub payload_kg: f64,
    pub lift_n: f64,
    pub tilt_n: f64,
}

/// The external force from the pose and the four pressures (Pa).
pub fn estimate_at(
    m: &Machine,
    kind: ModelKind,
    opts: Options,
    l1ex: f64,
    l2ex: f64,
    p: [f64; 4],
) -> Result<AtP, ModelError> {
    let pose = model::pose(m, kind, l1ex, l2ex)?;
    estimate_at_pose(m, kind, opts, &pose, p)
}

/// The external force at a solved pose from the four pressures (Pa).
pub fn estimate_at_pose(
    m: &Machine,
    kind: ModelKind,
    opts: Options,
    pose: &model::Pose,
    p: [f64; 4],
) -> Result<AtP, ModelError> {
    let [lift, tilt] = m.cylinder_forces(p);
    let e = model::estimate(m, kind, opts, pose, lift, tilt)?;
    Ok(AtP {
        force: e.force,
        obs: e.obs,
        payload_kg: e.payload_kg(m),
        lift_n: lift,
        tilt_n: tilt,
    })
}

/// Sample `i`'s four pressures (Pa), None when a pressure or an extension is blank.
pub fn complete(s: &Samples, i: usize) -> Option<[f64; 4]> {
    let p = [s.p[0][i], s.p[1][i], s.p[2][i], s.p[3][i]];
    let complete =
        s.l1ex[i].is_finite() && s.l2ex[i].is_finite() && p.iter().all(|v| v.is_finite());
    complete.then_some(p)
}

/// One sample's estimate: None where a value is blank, the model's error where the
/// pose is unreachable or the model failed.
pub type EstimateAt = Option<Result<AtP, ModelError>>;

/// The estimate at every sample (NaN where a value is blank, the pose unreachable,
/// or |obs| < `min_obs`; obs and the cylinder forces are kept there).
pub fn series(m: &Machine, kind: ModelKind, opts: Options, s: &Samples, min_obs: f64) -> Series {
    // The samples are independent: estimated in parallel, then gathered in order
    // (the same numbers, counts and first failure as one pass).
    use rayon::prelude::*;
    let at: Vec<EstimateAt> = (0..s.time.len())
        .into_par_iter()
        .with_min_len(1024)
        .map(|i| complete(s, i).map(|p| estimate_at(m, kind, opts, s.l1ex[i], s.l2ex[i], p)))
        .collect();
    series_of(at, min_obs)
}

/// [`series`] from the samples' estimates, in sample order.
pub fn series_of(at: Vec<EstimateAt>, min_obs: f64) -> Series {
    let n = at.len();
    let mut out = Series {
        fx_n: vec![f64::NAN; n],
        fz_n: vec![f64::NAN; n],
        payload_kg: vec![f64::NAN; n],
        obs: vec![f64::NAN; n],
        lift_n: vec![f64::NAN; n],
        tilt_n: vec![f64::NAN; n],
        ..Default::default()
    };
    for (i, r) in at.into_iter().enumerate() {
        let Some(r) = r else {
            out.blank += 1;
            continue;
        };
        match r {
            Ok(e) => {
                out.obs[i] = e.obs;
                out.lift_n[i] = e.lift_n;
                out.tilt_n[i] = e.tilt_n;
                if e.obs.abs() < min_obs {
                    out.near_singular += 1;
                    out.first_near_singular.get_or_insert(i);
                    continue;
                }
                out.fx_n[i] = e.force.x;
                out.fz_n[i] = e.force.y;
                out.payload_kg[i] = e.payload_kg;
            }
            Err(err) => {
                out.failed += 1;
                if out.first_failure.is_none() {
                    out.first_failure = Some((i, err.to_string()));
                }
            }
        }
    }
    out
}

/// A contact: an excursion of |Fx| above the contact threshold.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Contact {
    /// Samples `start..end`.
    pub start: usize,
    pub end: usize,
    pub peak: usize,
    pub start_s: f64,
    pub end_s: f64,
    pub peak_s: f64,
    /// Fx at the peak (N, signed; the most negative Fx of the contact).
    pub peak_fx_n: f64,
    /// How far the peak lies below the out-of-contact Fx (N).
    pub peak_push_n: f64,
    pub duration_s: f64,
    /// The smallest |obs| over the contact (NaN when not known). Near the singular
    /// curve a cylinder-force error (friction of a moving cylinder, which the
    /// quasi-static models leave out) reads as Fx amplified by about 1/|obs|, so a
    /// "contact" with a small |obs| and no pile may be that error.
    pub min_abs_obs: f64,
}

/// Centred moving mean of the finite values within `width / 2` of each sample (NaN
/// where there are none). `time` non-decreasing.
pub fn smooth(time: &[f64], v: &[f64], width: f64) -> Vec<f64> {
    let n = time.len().min(v.len());
    let half = 0.5 * width;
    let mut out = vec![f64::NAN; n];
    let (mut lo, mut hi) = (0usize, 0usize);
    let (mut sum, mut cnt) = (0.0, 0usize);
    // Sums over [lo, hi) kept incrementally; re-summed per sample would be O(n w).
    for i in 0..n {
        while hi < n && time[hi] <= time[i] + half {
            if v[hi].is_finite() {
                sum += v[hi];
                cnt += 1;
            }
            hi += 1;
        }
        while lo < hi && time[lo] < time[i] - half {
            if v[lo].is_finite() {
                sum -= v[lo];
                cnt -= 1;
            }
            lo += 1;
        }
        if cnt > 0 && v[i].is_finite() {
            out[i] = sum / cnt as f64;
        }
    }
    out
}

/// Fx out of contact (N): the median of the steady windows' mean Fx (give the
/// windows out of contact); None without a window (no statistic over zero
/// windows). A robust statistic: one window in
/// a pile does not move it. Not zero where the model misses something (masses,
/// calibration, a load off P): a diagnostic of its own.
pub fn fx_baseline(est: &Series, windows: &[Window]) -> Option<f64> {
    let mut v: Vec<f64> = windows
        .iter()
        .map(|w| steady::stats(&est.fx_n[w.range()]).mean)
        .filter(|v| v.is_finite())
        .collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let k = v.len() / 2;
    Some(if v.len() % 2 == 1 {
        v[k]
    } else {
        0.5 * (v[k - 1] + v[k])
    })
}

/// The contacts: excursions of the push `baseline - Fx` (Fx averaged over `smooth_s`)
/// above `contact_fx_n`, each ending when the push falls below `release_fraction *
/// contact_fx_n` (blanks neither start nor end one), at least `min_contact_s` long.
/// The peak is the most negative Fx averaged over `peak_smooth_s`.
pub fn contacts(time: &[f64], fx_raw: &[f64], baseline: f64, st: &Settings) -> Vec<Contact> {
    let fx = smooth(time, fx_raw, st.smooth_s);
    let fx_peak = smooth(time, fx_raw, st.peak_smooth_s);
    let on = st.contact_fx_n;
    let off = st.release_fraction * on;
    let mut out = Vec::new();
    let mut cur: Option<(usize, usize)> = None; // start, last in contact
    for (i, &f) in fx.iter().enumerate() {
        if !f.is_finite() {
            continue;
        }
        let push = baseline - f;
        match cur {
            None if push > on => cur = Some((i, i)),
            None => {}
            Some((s, _)) if push >= off => cur = Some((s, i)),
            Some((s, last)) => {
                out.push(contact(time, &fx_peak, baseline, s, last + 1));
                cur = None;
            }
        }
    }
    if let Some((s, last)) = cur {
        out.push(contact(time, &fx_peak, baseline, s, last + 1));
    }
    out.retain(|c| c.duration_s >= st.min_contact_s);
    out
}

fn contact(time: &[f64], fx: &[f64], baseline: f64, start: usize, end: usize) -> Contact {
    let mut peak = start;
    for i in start..end {
        if fx[i].is_finite() && (!fx[peak].is_finite() || fx[i] < fx[peak]) {
            peak = i;
        }
    }
    Contact {
        start,
        end,
        peak,
        start_s: time[start],
        end_s: time[end - 1],
        peak_s: time[peak],
        peak_fx_n: fx[peak],
        peak_push_n: baseline - fx[peak],
        duration_s: time[end - 1] - time[start],
        min_abs_obs: f64::NAN,
    }
}

/// [`contacts`] of an estimated series, each with the smallest |obs| it crosses.
pub fn contacts_of(time: &[f64], est: &Series, baseline: f64, st: &Settings) -> Vec<Contact> {
    let mut out = contacts(time, &est.fx_n, baseline, st);
    for c in &mut out {
        c.min_abs_obs = est.obs[c.start..c.end]
            .iter()
            .filter(|o| o.is_finite())
            .fold(f64::NAN, |a, o| a.min(o.abs()));
    }
    out
}

/// The steady-state windows of a log: both extensions and all pressures still.
pub fn steady_windows(s: &Samples, st: &Settings) -> Result<steady::Found, steady::SteadyError> {
    let r = steady_rates(s, st)?;
    steady_windows_with(s, st, &r)
}

/// The rates [`steady_windows`] judges stillness by (extensions, then the pressures
/// in [`PRESSURES`] order, over `st.fit_window_s`): computed once for the several
/// rate limits and durations of one log.
pub fn steady_rates(s: &Samples, st: &Settings) -> Result<steady::Rates, steady::SteadyError> {
    steady::rates(
        &s.time,
        &steady_signals(s, st),
        &st.steady_limits().options(),
    )
}

/// [`steady_windows`] with the log's [`steady_rates`] (the same `fit_window_s`).
pub fn steady_windows_with(
    s: &Samples,
    st: &Settings,
    rates: &steady::Rates,
) -> Result<steady::Found, steady::SteadyError> {
    steady::find_with_rates(
        &s.time,
        &steady_signals(s, st),
        rates,
        &st.steady_limits().options(),
    )
}

/// The signals of a steady window with their rate limits.
fn steady_signals<'a>(s: &'a Samples, st: &Settings) -> [Signal<'a>; 6] {
    st.steady_limits()
        .signals(&s.l1ex, &s.l2ex, [&s.p[0], &s.p[1], &s.p[2], &s.p[3]])
}

/// The uncertainty of one cycle's payload (standard uncertainties, kg, k = 1); the
/// full budget is [`Cycle::payload_budget`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Uncertainty {
    /// Pressure and angle noise over the window (spread / sqrt(effective samples)).
    pub pressure_noise_kg: f64,
    /// The pressure sensors' accuracy (the pressure spec's `accuracy`).
    pub calibration_pressure_kg: Option<f64>,
    /// The angle calibration's fit uncertainty (systematic: not reduced by averaging).
    pub calibration_pose_kg: Option<f64>,
    /// The holding-friction band at rest (rectangular +-F_c).
    pub holding_friction_kg: f64,
    /// All of the above in quadrature.
    pub total_kg: f64,
}

/// One loading cycle.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Cycle {
    /// The contact (dig) before it, if the log shows one.
    pub dig_start_s: Option<f64>,
    pub dig_end_s: Option<f64>,
    /// The carry window (the longest of the cycle's).
    pub window: Window,
    pub start_s: f64,
    pub end_s: f64,
    pub samples: usize,
    pub l1ex_m: f64,
    pub l2ex_m: f64,
    /// The (Fx, Fz)-at-P estimate over the window (N).
    pub fx_n: f64,
    pub fz_n: f64,
    /// The window's mean CoG-independent payload and the standard deviation of its samples.
    pub payload_kg: f64,
    pub payload_spread_kg: f64,
    /// Samples the noise terms average over: the window's samples reduced for the
    /// payload's lag-1 autocorrelation.
    pub effective_samples: f64,
    pub uncertainty: Uncertainty,
    /// sin of the angle O->H to H->P at the window's mean pose.
    pub obs: f64,
    /// The dump: the payload fell to the empty level while the bucket rotated forward.
    pub dump_s: Option<f64>,
    /// The budget of `uncertainty.total_kg` (`payload_u_kg`), term by term.
    pub payload_budget: Budget,
    /// The load's horizontal offset from P (m); None when the payload < 3 u.
    pub load_dx_m: Option<f64>,
    /// The (Fx, Fz)-at-P payload minus this one (kg).
    pub at_p_error_kg: f64,
}

impl Cycle {
    /// A weighed loading cycle as the scale test, the figure and the outputs read it:
    /// its carry `k` with the CoG-independent payload (docs/model.md §17).
    pub fn of_carry(c: &LoadingCycle, k: &Carry) -> Cycle {
        let b = &k.payload_budget;
        Cycle {
            dig_start_s: c.dig_start_s,
            dig_end_s: c.dig_end_s,
            window: k.window,
            start_s: k.start_s,
            end_s: k.end_s,
            samples: k.window.samples(),
            l1ex_m: k.l1ex_m,
            l2ex_m: k.l2ex_m,
            fx_n: k.fx_at_p_n,
            fz_n: k.fz_at_p_n,
            payload_kg: k.payload_kg,
            payload_spread_kg: k.payload_spread_kg,
            effective_samples: k.effective_samples,
            uncertainty: Uncertainty {
                pressure_noise_kg: b.noise_kg,
                calibration_pressure_kg: Some(b.pressure_accuracy_kg),
                calibration_pose_kg: b.angle_calibration_kg,
                holding_friction_kg: b.holding_friction_kg,
                total_kg: k.payload_u_kg,
            },
            obs: k.obs,
            dump_s: c.dump_s,
            payload_budget: *b,
            load_dx_m: k.load_dx_m,
            at_p_error_kg: k.at_p_error_kg,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The defaults with a 3 kN contact threshold (release at 1.5 kN), so the numbers
    /// below do not move with the bundled defaults.
    fn settings() -> Settings {
        Settings {
            contact_fx_n: 3000.0,
            release_fraction: 0.5,
            smooth_s: 0.5,
            min_contact_s: 0.3,
            peak_smooth_s: 0.25,
            ..Defaults::bundled().payload
        }
    }

    /// The baseline is the median of the windows' mean Fx (here of 10, 30 and 1000 N:
    /// 30 N, the pile window does not move it), and absent without a window rather
    /// than 0 N (issue 18: no statistic over zero windows).
    #[test]
    fn the_fx_baseline_is_a_median_and_absent_without_windows() {
        let mut fx = vec![10.0; 10];
        fx.extend(vec![30.0; 10]);
        fx.extend(vec![1000.0; 10]);
        let n = fx.len();
        let est = Series {
            fx_n: fx,
            fz_n: vec![0.0; n],
            payload_kg: vec![0.0; n],
            obs: vec![1.0; n],
            lift_n: vec![0.0; n],
            tilt_n: vec![0.0; n],
            blank: 0,
            failed: 0,
            first_failure: None,
            near_singular: 0,
            first_near_singular: None,
        };
        let w = |start, end| Window { start, end };
        assert_eq!(
            fx_baseline(&est, &[w(0, 10), w(10, 20), w(20, 30)]),
            Some(30.0)
        );
        assert_eq!(fx_baseline(&est, &[w(0, 10), w(10, 20)]), Some(20.0));
        assert_eq!(fx_baseline(&est, &[]), None);
    }

    #[test]
    fn the_moving_mean_of_a_constant_is_the_constant() {
        let t: Vec<f64> = (0..50).map(|i| i as f64 * 0.05).collect();
        let v = vec![3.0; 50];
        assert!(smooth(&t, &v, 0.5).iter().all(|x| (x - 3.0).abs() < 1e-12));
        // A blank stays blank and does not spoil its neighbours.
        let mut w = v.clone();
        w[10] = f64::NAN;
        let s = smooth(&t, &w, 0.5);
        assert!(s[10].is_nan() && (s[11] - 3.0).abs() < 1e-12);
    }

    #[test]
    fn a_trapezoid_of_fx_is_one_contact_with_its_peak() {
        // 20 Hz; Fx ramps 0 -> -10 kN over 1 s, holds 1 s, back over 1 s.
        let t: Vec<f64> = (0..120).map(|i| i as f64 * 0.05).collect();
        let fx: Vec<f64> = t
            .iter()
            .map(|&t| {
                let a = if t < 1.0 {
                    0.0
                } else if t < 2.0 {
                    t - 1.0
                } else if t < 3.0 {
                    1.0
                } else if t < 4.0 {
                    4.0 - t
                } else {
                    0.0
                };
                -10_000.0 * a
            })
            .collect();
        let c = contacts(&t, &fx, 0.0, &settings());
        assert_eq!(c.len(), 1, "{c:?}");
        assert!((c[0].peak_fx_n + 10_000.0).abs() < 1e-6);
        assert!(c[0].peak_s >= 2.0 && c[0].peak_s <= 3.0);
        // Smoothed |Fx| crosses 3 kN near t = 1.3 s, releases below 1.5 kN near 3.85 s.
        assert!(
            (c[0].start_s - 1.3).abs() < 0.1 && (c[0].end_s - 3.85).abs() < 0.1,
            "{c:?}"
        );
    }

    #[test]
    fn a_one_sample_spike_is_noise_not_a_contact() {
        let t: Vec<f64> = (0..100).map(|i| i as f64 * 0.05).collect();
        let mut fx = vec![0.0; 100];
        // One sample of -20 kN: the 0.5 s mean (11 samples) is -1.8 kN, below 3 kN.
        fx[50] = -20_000.0;
        assert!(contacts(&t, &fx, 0.0, &settings()).is_empty());
        // Held for 1 s it is a contact.
        for v in &mut fx[40..60] {
            *v = -20_000.0;
        }
        assert_eq!(contacts(&t, &fx, 0.0, &settings()).len(), 1);
    }

    #[test]
    fn a_contact_carries_the_smallest_obs_it_crosses() {
        // Held -20 kN over samples 40..60; obs falls linearly to 0.1 at sample 50 and
        // is blank (NaN, skipped) at sample 45.
        let t: Vec<f64> = (0..100).map(|i| i as f64 * 0.05).collect();
        let mut est = Series {
            fx_n: vec![0.0; 100],
            obs: (0..100)
                .map(|i| 0.1 + 0.01 * (i as f64 - 50.0).abs())
                .collect(),
            ..Default::default()
        };
        est.fx_n[40..60].fill(-20_000.0);
        est.obs[45] = f64::NAN;
        let c = contacts_of(&t, &est, 0.0, &settings());
        assert_eq!(c.len(), 1, "{c:?}");
        assert!((c[0].min_abs_obs - 0.1).abs() < 1e-12, "{c:?}");
    }
}
