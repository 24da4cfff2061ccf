//! Steady-state (still) windows in a sampled log: stretches where every given signal
//! changes slower than its rate limit, for at least a minimum duration.
//!
//! Pure functions over arrays: `time` in s (seconds since the first sample, the real
//! time stamps, jitter and all), each signal in any unit (SI in loadercal) with its
//! rate limit in that unit per second. Used by validate, fit-masses, scale-test and
//! payload.
//!
//! How a window is found:
//! 1. Each signal's rate at sample i is the least-squares slope of the samples whose
//!    time lies within `fit_window / 2` of t_i (finite samples only), so quantisation
//!    steps of 20 Hz data do not look like motion the way finite differences do.
//! 2. A sample is still when every signal's rate is finite and within its limit.
//!    Runs of still samples are the cores of windows.
//! 3. A core's edges are refined with the levels the core holds: samples at its
//!    edges that leave the band `mean +- (3 std + 1e-12 |mean|)` of any signal are
//!    trimmed, then the window grows outwards over neighbours inside every band
//!    (blanks do not stop it; one sample outside, with the next one inside again, is
//!    noise and crossed; two in a row end the window). This puts the edges on the
//!    true start and end of a hold, where a centred slope window straddling a ramp
//!    cannot.
//! 4. Windows shorter than `min_duration` (time of last minus first sample) are dropped.

use std::ops::Range;

/// The channels of a log in SI, all as long as `time`: what validate and
/// fit-masses read their steady-state windows from.
#[derive(Debug, Clone, Copy)]
pub struct Samples<'a> {
    /// s, non-decreasing.
    pub time: &'a [f64],
    /// m
    pub l1ex: &'a [f64],
    /// m
    pub l2ex: &'a [f64],
    /// Pa, one lift cylinder.
    pub p_lift_piston: &'a [f64],
    pub p_lift_rod: &'a [f64],
    /// Pa
    pub p_tilt_piston: &'a [f64],
    pub p_tilt_rod: &'a [f64],
}

/// One signal that must be still, with the largest rate (its unit per s) that still counts.
#[derive(Debug, Clone, Copy)]
pub struct Signal<'a> {
    /// For messages.
    pub name: &'a str,
    /// Samples (NaN = blank), as many as there are time stamps.
    pub values: &'a [f64],
    /// Largest |rate| (unit of `values` per second) that counts as still.
    pub max_rate: f64,
}

/// How still periods are found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// Length (s) of the sliding window over which each rate is a regression slope.
    pub fit_window: f64,
    /// Shortest still period (s, last minus first time stamp) that counts as a window.
    pub min_duration: f64,
}

impl Default for Options {
    /// 1 s regression windows (21 samples at 20 Hz) and 2 s minimum duration.
    fn default() -> Self {
        Options {
            fit_window: 1.0,
            min_duration: 2.0,
        }
    }
}

/// What counts as still, in SI: the largest |rate| of each extension (m/s) and of
/// each pressure (Pa/s), the rates being slopes fitted over `fit_window_s`, held for
/// at least `min_duration_s` (s). The one set of steady-state limits of validate,
/// fit-masses, payload and the scale test (defaults: `src/defaults.toml`, `[steady]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    pub extension_rate_m_per_s: f64,
    pub pressure_rate_pa_per_s: f64,
    pub fit_window_s: f64,
    pub min_duration_s: f64,
}

impl Limits {
    /// The slope window and the shortest window, as [`find`] takes them.
    pub fn options(&self) -> Options {
        Options {
            fit_window: self.fit_window_s,
            min_duration: self.min_duration_s,
        }
    }

    /// The six signals a still window holds still: both extensions (m) and the four
    /// pressures (Pa: lift piston, lift rod, tilt piston, tilt rod), each with its limit.
    pub fn signals<'a>(
        &self,
        l1ex: &'a [f64],
        l2ex: &'a [f64],
        p: [&'a [f64]; 4],
    ) -> [Signal<'a>; 6] {
        let ext = |name, values| Signal {
            name,
            values,
            max_rate: self.extension_rate_m_per_s,
        };
        let pressure = |name, values| Signal {
            name,
            values,
            max_rate: self.pressure_rate_pa_per_s,
        };
        [
            ext("l1ex", l1ex),
            ext("l2ex", l2ex),
            pressure("p_lift_piston", p[0]),
            pressure("p_lift_rod", p[1]),
            pressure("p_tilt_piston", p[2]),
            pressure("p_tilt_rod", p[3]),
        ]
    }

    /// The still windows of a log's six channels (the one still-window finder).
    pub fn find(&self, s: &Samples<'_>) -> Result<Found, SteadyError> {
        find(s.time, &self.signals_of(s), &self.options())
    }

    /// [`Limits::signals`] of a log's channels.
    pub fn signals_of<'a>(&self, s: &Samples<'a>) -> [Signal<'a>; 6] {
        self.signals(
            s.l1ex,
            s.l2ex,
            [s.p_lift_piston, s.p_lift_rod, s.p_tilt_piston, s.p_tilt_rod],
        )
    }
}

/// A still window: samples `start..end` (end exclusive).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct Window {
    pub start: usize,
    pub end: usize,
}

impl Window {
    /// The sample indices.
    pub fn range(&self) -> Range<usize> {
        self.start..self.end
    }
    /// Number of samples.
    pub fn samples(&self) -> usize {
        self.end - self.start
    }
    /// Time of the first sample (s).
    pub fn start_time(&self, time: &[f64]) -> f64 {
        time[self.start]
    }
    /// Time of the last sample (s).
    pub fn end_time(&self, time: &[f64]) -> f64 {
        time[self.end - 1]
    }
    /// Last minus first time stamp (s).
    pub fn duration(&self, time: &[f64]) -> f64 {
        self.end_time(time) - self.start_time(time)
    }
}

/// Why windows could not be looked for.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SteadyError {
    #[error("signal {name} has {len} samples, time has {expected}")]
    Length {
        name: String,
        len: usize,
        expected: usize,
    },
    /// `index` counts from 0; the message counts samples from 1.
    #[error("time goes backwards at sample {} ({before} s, then {after} s)", index + 1)]
    Backwards {
        index: usize,
        before: f64,
        after: f64,
    },
    #[error("the time stamp of sample {} is blank (empty or NaN in the log)", index + 1)]
    BlankTime { index: usize },
    #[error("{what} must be a positive number of seconds, not {value}")]
    Option { what: &'static str, value: f64 },
    #[error("the rate limit of {name} must be positive, not {value}")]
    Rate { name: String, value: f64 },
}

/// The windows found, with what a caller needs to explain an empty result.
#[derive(Debug, Clone, PartialEq)]
pub struct Found {
    pub windows: Vec<Window>,
    /// Whether each sample was still by its rates (before edge refinement).
    pub still: Vec<bool>,
    /// Duration (s) of the longest window before the minimum-duration filter (0: none).
    pub longest: f64,
    /// For each signal, the fraction of samples whose rate exceeded its limit.
    pub moving_fraction: Vec<f64>,
}

/// Least-squares slope of `values` over `time` at every sample, over the samples
/// within `fit_window / 2` of it (finite values only). NaN where fewer than 3 finite
/// samples, or fewer than half of the window's samples, are finite.
/// `time` must be finite and non-decreasing (see [`check_time`]).
pub fn slopes(time: &[f64], values: &[f64], fit_window: f64) -> Vec<f64> {
    let n = time.len().min(values.len());
    let half = 0.5 * fit_window;
    let mut out = vec![f64::NAN; n];
    // The window lo..=hi slides; its sums are kept as samples enter and leave, about
    // a reference (t0, x0) that moves to the current sample every RECENTRE samples,
    // when the sums are taken afresh (round-off neither accumulates nor cancels).
    const RECENTRE: usize = 64;
    let mut sums = WindowSums::default();
    if n > 0 {
        sums.add(time[0], values[0]);
    }
    let (mut lo, mut hi) = (0usize, 0usize);
    for i in 0..n {
        let ti = time[i];
        while lo < i && time[lo] < ti - half {
            sums.remove(time[lo], values[lo]);
            lo += 1;
        }
        if hi < i {
            hi = i;
            sums.add(time[i], values[i]);
        }
        while hi + 1 < n && time[hi + 1] <= ti + half {
            hi += 1;
            sums.add(time[hi], values[hi]);
        }
        if i % RECENTRE == 0 {
            let x0 = if values[i].is_finite() {
                values[i]
            } else {
                0.0
            };
            sums = WindowSums::about(ti, x0, &time[lo..=hi], &values[lo..=hi]);
        }
        let total = hi - lo + 1;
        if let Some(slope) = sums.slope(total) {
            out[i] = slope;
        }
    }
    out
}

/// The finite samples' count and sums of dt = t - t0, dx = x - x0, dt^2 and dt dx.
#[derive(Debug, Default, Clone, Copy)]
struct WindowSums {
    t0: f64,
    x0: f64,
    k: usize,
    st: f64,
    sx: f64,
    stt: f64,
    stx: f64,
}

impl WindowSums {
    fn about(t0: f64, x0: f64, time: &[f64], values: &[f64]) -> Self {
        let mut s = Self {
            t0,
            x0,
            ..Self::default()
        };
        for (t, x) in time.iter().zip(values) {
            s.add(*t, *x);
        }
        s
    }

    fn add(&mut self, t: f64, x: f64) {
        if x.is_finite() {
            let (dt, dx) = (t - self.t0, x - self.x0);
            self.k += 1;
            self.st += dt;
            self.sx += dx;
            self.stt += dt * dt;
            self.stx += dt * dx;
        }
    }

    fn remove(&mut self, t: f64, x: f64) {
        if x.is_finite() {
            let (dt, dx) = (t - self.t0, x - self.x0);
            self.k -= 1;
            self.st -= dt;
            self.sx -= dx;
            self.stt -= dt * dt;
            self.stx -= dt * dx;
        }
    }

    /// The least-squares slope, `None` with fewer than 3 finite samples, fewer than
    /// half of the window's `total`, or no spread in time.
    fn slope(&self, total: usize) -> Option<f64> {
        if self.k < 3 || 2 * self.k < total {
            return None;
        }
        let k = self.k as f64;
        let stt = self.stt - self.st * self.st / k;
        let stx = self.stx - self.st * self.sx / k;
        // A spread in time lost in the round-off of the sums is no spread.
        (stt > 1e-9 * self.stt).then(|| stx / stt)
    }
}

/// Checks that every time stamp is finite and none goes backwards.
pub fn check_time(time: &[f64]) -> Result<(), SteadyError> {
    for (i, t) in time.iter().enumerate() {
        if !t.is_finite() {
            return Err(SteadyError::BlankTime { index: i });
        }
        if i > 0 && *t < time[i - 1] {
            return Err(SteadyError::Backwards {
                index: i,
                before: time[i - 1],
                after: *t,
            });
        }
    }
    Ok(())
}

/// Every signal's rate ([`slopes`] over one fit window), computed once so that
/// windows can be looked for under several rate limits and minimum durations
/// ([`find_with_rates`]) with the same numbers [`find`] would compute.
#[derive(Debug, Clone, PartialEq)]
pub struct Rates {
    /// The fit window (s) the slopes were computed over.
    pub fit_window: f64,
    /// One slope per sample per signal (the signals' order), unit of the signal per s.
    pub slopes: Vec<Vec<f64>>,
}

/// The checks [`find`] makes before it looks: options, time, lengths, rate limits.
fn check_inputs(time: &[f64], signals: &[Signal<'_>], opts: &Options) -> Result<(), SteadyError> {
    for (what, value) in [
        ("the fit window", opts.fit_window),
        ("the minimum duration", opts.min_duration),
    ] {
        if !(value.is_finite() && value > 0.0) {
            return Err(SteadyError::Option { what, value });
        }
    }
    check_time(time)?;
    let n = time.len();
    for s in signals {
        if s.values.len() != n {
            return Err(SteadyError::Length {
                name: s.name.to_string(),
                len: s.values.len(),
                expected: n,
            });
        }
        if !(s.max_rate.is_finite() && s.max_rate > 0.0) {
            return Err(SteadyError::Rate {
                name: s.name.to_string(),
                value: s.max_rate,
            });
        }
    }
    Ok(())
}

/// The rates of `signals` over `opts.fit_window` (the signals in parallel), after the
/// checks [`find`] makes.
pub fn rates(time: &[f64], signals: &[Signal<'_>], opts: &Options) -> Result<Rates, SteadyError> {
    use rayon::prelude::*;
    check_inputs(time, signals, opts)?;
    Ok(Rates {
        fit_window: opts.fit_window,
        slopes: signals
            .par_iter()
            .map(|s| slopes(time, s.values, opts.fit_window))
            .collect(),
    })
}

/// The steady-state windows of a log (see the module docs for the method).
pub fn find(time: &[f64], signals: &[Signal<'_>], opts: &Options) -> Result<Found, SteadyError> {
    let r = rates(time, signals, opts)?;
    find_with_rates(time, signals, &r, opts)
}

/// [`find`] with the signals' rates already computed ([`rates`] of the same time and
/// signal values over `opts.fit_window`; the rate limits and the minimum duration
/// may differ).
pub fn find_with_rates(
    time: &[f64],
    signals: &[Signal<'_>],
    rates: &Rates,
    opts: &Options,
) -> Result<Found, SteadyError> {
    check_inputs(time, signals, opts)?;
    assert!(
        rates.fit_window == opts.fit_window
            && rates.slopes.len() == signals.len()
            && rates.slopes.iter().all(|r| r.len() == time.len()),
        "steady::find_with_rates: rates of other signals or another fit window"
    );
    let n = time.len();
    let mut still = vec![true; n];
    let mut moving_fraction = Vec::with_capacity(signals.len());
    for (s, r) in signals.iter().zip(&rates.slopes) {
        let mut moving = 0usize;
        for (k, rate) in r.iter().enumerate() {
            let ok = rate.is_finite() && rate.abs() <= s.max_rate;
            if !ok {
                moving += 1;
                still[k] = false;
            }
        }
        moving_fraction.push(if n == 0 {
            0.0
        } else {
            moving as f64 / n as f64
        });
    }
    let cores = runs(&still);
    let mut refined: Vec<Window> = Vec::with_capacity(cores.len());
    for (ci, core) in cores.iter().enumerate() {
        let left_limit = refined.last().map_or(0, |w| w.end);
        let right_limit = cores.get(ci + 1).map_or(n, |c| c.start);
        if let Some(w) = refine(*core, signals, left_limit, right_limit) {
            refined.push(w);
        }
    }
    let longest = refined.iter().map(|w| w.duration(time)).fold(0.0, f64::max);
    let windows = refined
        .into_iter()
        .filter(|w| w.duration(time) >= opts.min_duration)
        .collect();
    Ok(Found {
        windows,
        still,
        longest,
        moving_fraction,
    })
}

/// Runs of `true`.
fn runs(mask: &[bool]) -> Vec<Window> {
    let mut out = Vec::new();
    let mut start = None;
    for (i, &m) in mask.iter().enumerate() {
        match (m, start) {
            (true, None) => start = Some(i),
            (false, Some(s)) => {
                out.push(Window { start: s, end: i });
                start = None;
            }
            _ => {}
        }
    }
    if let Some(s) = start {
        out.push(Window {
            start: s,
            end: mask.len(),
        });
    }
    out
}

/// The band (lo, hi) each signal holds over `w`: mean +- (3 std + 1e-12 |mean|).
fn bands(w: Window, signals: &[Signal<'_>]) -> Vec<(f64, f64)> {
    signals
        .iter()
        .map(|s| {
            let st = stats(&s.values[w.range()]);
            if st.n == 0 {
                return (f64::NEG_INFINITY, f64::INFINITY);
            }
            let tol = 3.0 * st.std + 1e-12 * st.mean.abs();
            (st.mean - tol, st.mean + tol)
        })
        .collect()
}

/// Sample `i` lies in every band (a blank lies in any band).
fn inside(i: usize, signals: &[Signal<'_>], bands: &[(f64, f64)]) -> bool {
    signals.iter().zip(bands).all(|(s, (lo, hi))| {
        let v = s.values[i];
        !v.is_finite() || (v >= *lo && v <= *hi)
    })
}

/// Sample `i` has a value in every signal.
fn complete(i: usize, signals: &[Signal<'_>]) -> bool {
    signals.iter().all(|s| s.values[i].is_finite())
}

/// Trims a core's edges to its bands, then grows it over neighbours in its bands
/// (crossing single outliers), within `left..right`; edges with blanks are trimmed. None if nothing is left.
fn refine(core: Window, signals: &[Signal<'_>], left: usize, right: usize) -> Option<Window> {
    let b = bands(core, signals);
    let (mut s, mut e) = (core.start.max(left), core.end.min(right));
    while s < e && !inside(s, signals, &b) {
        s += 1;
    }
    while e > s && !inside(e - 1, signals, &b) {
        e -= 1;
    }
    if s == e {
        return None;
    }
    // Grow over samples in the bands; a single sample out of them (noise) is
    // crossed when the one beyond it is in again. Two in a row end the window.
    loop {
        if s > left && inside(s - 1, signals, &b) {
            s -= 1;
        } else if s > left + 1 && inside(s - 2, signals, &b) {
            s -= 2;
        } else {
            break;
        }
    }
    loop {
        if e < right && inside(e, signals, &b) {
            e += 1;
        } else if e + 1 < right && inside(e + 1, signals, &b) {
            e += 2;
        } else {
            break;
        }
    }
    while s < e && !complete(s, signals) {
        s += 1;
    }
    while e > s && !complete(e - 1, signals) {
        e -= 1;
    }
    (s < e).then_some(Window { start: s, end: e })
}

/// Summary statistics of the finite values of a slice.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Stats {
    /// Number of finite values.
    pub n: usize,
    /// NaN when `n == 0`.
    pub mean: f64,
    /// Sample standard deviation (n - 1); 0 for one value, NaN for none.
    pub std: f64,
    pub min: f64,
    pub max: f64,
}

/// Statistics of the finite values (blanks skipped), in a fixed summation order.
pub fn stats(values: &[f64]) -> Stats {
    let finite = || values.iter().copied().filter(|v| v.is_finite());
    let n = finite().count();
    if n == 0 {
        return Stats {
            n,
            mean: f64::NAN,
            std: f64::NAN,
            min: f64::NAN,
            max: f64::NAN,
        };
    }
    let mean = finite().sum::<f64>() / n as f64;
    let ss: f64 = finite().map(|v| (v - mean) * (v - mean)).sum();
    let std = if n > 1 {
        (ss / (n - 1) as f64).sqrt()
    } else {
        0.0
    };
    let min = finite().fold(f64::INFINITY, f64::min);
    let max = finite().fold(f64::NEG_INFINITY, f64::max);
    Stats {
        n,
        mean,
        std,
        min,
        max,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t20(n: usize) -> Vec<f64> {
        (0..n).map(|i| i as f64 * 0.05).collect()
    }

    #[test]
    fn slope_of_a_line_is_its_rate_and_of_a_constant_zero() {
        // x = 0.3 t + 1: every centred regression slope is 0.3 exactly (to round-off).
        let t = t20(100);
        let x: Vec<f64> = t.iter().map(|t| 0.3 * t + 1.0).collect();
        for s in slopes(&t, &x, 1.0) {
            assert!((s - 0.3).abs() < 1e-12, "{s}");
        }
        let c = vec![2.5; 100];
        assert!(slopes(&t, &c, 1.0).iter().all(|s| *s == 0.0));
    }

    /// The least-squares slope at sample `i` by its definition: the window's finite
    /// samples, centred sums (the sliding sums' reference).
    fn slope_by_definition(time: &[f64], x: &[f64], i: usize, half: f64) -> f64 {
        let w: Vec<(f64, f64)> = (0..time.len())
            .filter(|&j| (time[j] - time[i]).abs() <= half || j == i)
            .filter(|&j| time[j] >= time[i] - half)
            .map(|j| (time[j], x[j]))
            .collect();
        let fin: Vec<(f64, f64)> = w.iter().copied().filter(|(_, x)| x.is_finite()).collect();
        if fin.len() < 3 || 2 * fin.len() < w.len() {
            return f64::NAN;
        }
        let k = fin.len() as f64;
        let tm = fin.iter().map(|p| p.0).sum::<f64>() / k;
        let xm = fin.iter().map(|p| p.1).sum::<f64>() / k;
        let stt: f64 = fin.iter().map(|p| (p.0 - tm).powi(2)).sum();
        let stx: f64 = fin.iter().map(|p| (p.0 - tm) * (p.1 - xm)).sum();
        if stt > 0.0 { stx / stt } else { f64::NAN }
    }

    #[test]
    fn sliding_sums_give_the_slopes_by_definition() {
        // 3000 samples at 50 Hz with jitter, a start time of 1.7e9 s (a clock in
        // epoch seconds), a pressure-like random walk of 1e7 around 2e7 with steps,
        // 3 % blanks and a run of 40 blanks: every slope agrees with the window's
        // centred least squares to 1e-9 of the signal's scale per second, and NaN
        // exactly where that is NaN.
        let mut r = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = move || {
            r ^= r << 13;
            r ^= r >> 7;
            r ^= r << 17;
            (r >> 11) as f64 / (1u64 << 53) as f64
        };
        let n = 3000;
        let mut t = Vec::with_capacity(n);
        let mut x = Vec::with_capacity(n);
        let mut level = 2e7;
        for i in 0..n {
            t.push(1.7e9 + i as f64 * 0.02 + 0.004 * (next() - 0.5));
            level += 1e5 * (next() - 0.5) + if i % 700 == 0 { 3e6 } else { 0.0 };
            let blank = next() < 0.03 || (1200..1240).contains(&i);
            x.push(if blank { f64::NAN } else { level });
        }
        let got = slopes(&t, &x, 1.0);
        let mut checked = 0;
        for i in 0..n {
            let want = slope_by_definition(&t, &x, i, 0.5);
            assert_eq!(
                got[i].is_nan(),
                want.is_nan(),
                "sample {i}: {} vs {want}",
                got[i]
            );
            if want.is_finite() {
                assert!(
                    (got[i] - want).abs() < 1e-9 * 2e7,
                    "sample {i}: {} vs {want}",
                    got[i]
                );
                checked += 1;
            }
        }
        assert!(checked > 2800, "{checked} slopes compared");
    }

    #[test]
    fn slopes_use_the_real_time_stamps() {
        // Jittered time stamps, x = 2 t: the slope stays 2 because it is fitted
        // against t, not against the sample index.
        let t: Vec<f64> = (0..60usize)
            .map(|i| i as f64 * 0.05 + if i.is_multiple_of(3) { 0.01 } else { -0.004 })
            .collect();
        let x: Vec<f64> = t.iter().map(|t| 2.0 * t).collect();
        for s in slopes(&t, &x, 0.5) {
            assert!((s - 2.0).abs() < 1e-9, "{s}");
        }
    }

    #[test]
    fn blanks_are_skipped_until_too_many() {
        let t = t20(40);
        let mut x: Vec<f64> = t.iter().map(|t| -t).collect();
        x[10] = f64::NAN;
        let s = slopes(&t, &x, 1.0);
        assert!((s[10] + 1.0).abs() < 1e-12 && (s[11] + 1.0).abs() < 1e-12);
        let all_blank = vec![f64::NAN; 40];
        assert!(slopes(&t, &all_blank, 1.0).iter().all(|s| s.is_nan()));
    }

    /// A hold from `a` to `b` (sample indices, end exclusive) at level 1, ramps
    /// of 0.1 per sample elsewhere.
    #[test]
    fn a_hold_between_ramps_is_found_to_the_sample() {
        let t = t20(200);
        // Ramp up to sample 50, hold 50..130, ramp again.
        let x: Vec<f64> = (0..200)
            .map(|i| match i {
                0..50 => 1.0 - 0.01 * (50 - i) as f64,
                50..130 => 1.0,
                _ => 1.0 + 0.01 * (i - 129) as f64,
            })
            .collect();
        let sig = [Signal {
            name: "x",
            values: &x,
            max_rate: 0.01,
        }];
        let f = find(&t, &sig, &Options::default()).unwrap();
        assert_eq!(
            f.windows,
            vec![Window {
                start: 50,
                end: 130
            }]
        );
        assert_eq!(f.windows[0].samples(), 80);
        assert!((f.windows[0].duration(&t) - 79.0 * 0.05).abs() < 1e-12);
    }

    #[test]
    fn a_single_noise_spike_near_an_edge_does_not_cut_the_window() {
        // Hold 50..130 at 1 +- 0.001 (alternating), one spike of +0.01 (about 10 std)
        // at sample 52; ramps of 0.01 per sample outside. The spike is crossed
        // because sample 51 is back in the band; the ramp (two out in a row) is not.
        let t = t20(200);
        let x: Vec<f64> = (0..200usize)
            .map(|i| match i {
                0..50 => 1.0 - 0.01 * (50 - i) as f64,
                52 => 1.01,
                50..130 => 1.0 + if i.is_multiple_of(2) { 0.001 } else { -0.001 },
                _ => 1.0 + 0.01 * (i - 129) as f64,
            })
            .collect();
        let sig = [Signal {
            name: "x",
            values: &x,
            max_rate: 0.05,
        }];
        let f = find(&t, &sig, &Options::default()).unwrap();
        assert_eq!(
            f.windows,
            vec![Window {
                start: 50,
                end: 130
            }]
        );
    }

    #[test]
    fn short_holds_are_dropped_and_longest_says_how_long_they_were() {
        let t = t20(100);
        // Hold 40..60 (19 periods = 0.95 s) between ramps; 2 s minimum drops it.
        let x: Vec<f64> = (0..100)
            .map(|i| match i {
                0..40 => 0.1 * i as f64,
                40..60 => 4.0,
                _ => 4.0 + 0.1 * (i - 59) as f64,
            })
            .collect();
        let sig = [Signal {
            name: "x",
            values: &x,
            max_rate: 0.01,
        }];
        let opts = Options {
            fit_window: 0.5,
            min_duration: 2.0,
        };
        let f = find(&t, &sig, &opts).unwrap();
        assert!(f.windows.is_empty());
        assert!((f.longest - 0.95).abs() < 1e-9, "{}", f.longest);
        let f = find(
            &t,
            &sig,
            &Options {
                min_duration: 0.5,
                ..opts
            },
        )
        .unwrap();
        assert_eq!(f.windows, vec![Window { start: 40, end: 60 }]);
    }

    #[test]
    fn every_signal_must_be_still() {
        let t = t20(120);
        let still: Vec<f64> = vec![0.0; 120];
        let moving: Vec<f64> = t.iter().map(|t| 5.0 * t).collect();
        let sig = [
            Signal {
                name: "a",
                values: &still,
                max_rate: 1.0,
            },
            Signal {
                name: "b",
                values: &moving,
                max_rate: 1.0,
            },
        ];
        let f = find(&t, &sig, &Options::default()).unwrap();
        assert!(f.windows.is_empty());
        assert_eq!(f.moving_fraction, vec![0.0, 1.0]);
    }

    #[test]
    fn bad_input_is_an_error_naming_it() {
        let t = vec![0.0, 0.1, 0.05];
        let x = vec![0.0; 3];
        let sig = [Signal {
            name: "x",
            values: &x,
            max_rate: 1.0,
        }];
        let e = find(&t, &sig, &Options::default()).unwrap_err();
        assert_eq!(
            e.to_string(),
            "time goes backwards at sample 3 (0.1 s, then 0.05 s)"
        );
        let short = vec![0.0; 2];
        let sig = [Signal {
            name: "x",
            values: &short,
            max_rate: 1.0,
        }];
        let e = find(&[0.0, 0.1, 0.2], &sig, &Options::default()).unwrap_err();
        assert_eq!(e.to_string(), "signal x has 2 samples, time has 3");
    }

    #[test]
    fn stats_skip_blanks() {
        // 1, 2, 3: mean 2, sample std 1.
        let s = stats(&[1.0, f64::NAN, 2.0, 3.0]);
        assert_eq!((s.n, s.mean, s.std, s.min, s.max), (3, 2.0, 1.0, 1.0, 3.0));
        assert!(stats(&[f64::NAN]).mean.is_nan());
    }
}
