//! Checks while reading: blanks per channel, a sensor stuck at its rail
//! (saturation), time going backwards and gaps longer than 3 sample periods.
//! Sample indices count from 0; values are in whatever unit the caller passes
//! (the file's own for `inspect`), time in seconds.

use serde::Serialize;

/// A channel is flagged as saturated when at least this share of its samples sit
/// exactly at its minimum or maximum ...
pub const SATURATION_SHARE: f64 = 0.01;
/// ... in a run of at least this many consecutive samples.
pub const SATURATION_RUN: usize = 5;
/// A time step longer than this many sample periods (the median step) is a gap.
pub const GAP_PERIODS: f64 = 3.0;

/// Which rail.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Rail {
    Min,
    Max,
}

/// A channel sitting at one value at its extreme.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Saturation {
    pub rail: Rail,
    /// The rail value (the channel's minimum or maximum).
    pub value: f64,
    /// Samples at the rail.
    pub samples: usize,
    /// The longest run of consecutive samples at the rail.
    pub longest_run: usize,
    /// The first sample of that run.
    pub first_sample: usize,
}

/// Per-channel statistics (blanks are NaN and left out of min/mean/max).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChannelStats {
    pub samples: usize,
    pub blanks: usize,
    /// The first blank sample, if any.
    pub first_blank: Option<usize>,
    pub min: Option<f64>,
    pub mean: Option<f64>,
    pub max: Option<f64>,
    pub saturation: Vec<Saturation>,
}

/// Statistics and the saturation check of one channel.
pub fn channel_stats(values: &[f64]) -> ChannelStats {
    // One branch-free pass for the moments: comparisons with NaN are false, so
    // blanks drop out of min/max; four partial sums in a fixed order (deterministic).
    let (mut min, mut max, mut blanks) = (f64::INFINITY, f64::NEG_INFINITY, 0usize);
    let mut sums = [0.0f64; 4];
    let mut chunks = values.chunks_exact(4);
    for c in &mut chunks {
        for j in 0..4 {
            let v = c[j];
            let nan = v.is_nan();
            min = if v < min { v } else { min };
            max = if v > max { v } else { max };
            sums[j] += if nan { 0.0 } else { v };
            blanks += usize::from(nan);
        }
    }
    for &v in chunks.remainder() {
        let nan = v.is_nan();
        min = if v < min { v } else { min };
        max = if v > max { v } else { max };
        sums[0] += if nan { 0.0 } else { v };
        blanks += usize::from(nan);
    }
    let sum = (sums[0] + sums[1]) + (sums[2] + sums[3]);
    let first_blank = if blanks > 0 {
        values.iter().position(|v| v.is_nan())
    } else {
        None
    };
    let n = values.len() - blanks;
    let mut saturation = Vec::new();
    if n >= 2 * SATURATION_RUN && max > min {
        let (at_min, at_max) = values.iter().fold((0usize, 0usize), |(a, b), &v| {
            (a + usize::from(v == min), b + usize::from(v == max))
        });
        for (rail, value, count) in [(Rail::Min, min, at_min), (Rail::Max, max, at_max)] {
            // Most channels touch their extremes a few times only: no run scan then.
            if count < SATURATION_RUN || (count as f64) < SATURATION_SHARE * n as f64 {
                continue;
            }
            let (mut run, mut best, mut best_start, mut start) = (0, 0, 0, 0);
            for (i, &v) in values.iter().enumerate() {
                if v == value {
                    if run == 0 {
                        start = i;
                    }
                    run += 1;
                    if run > best {
                        best = run;
                        best_start = start;
                    }
                } else if !v.is_nan() {
                    run = 0;
                }
            }
            if best >= SATURATION_RUN {
                saturation.push(Saturation {
                    rail,
                    value,
                    samples: count,
                    longest_run: best,
                    first_sample: best_start,
                });
            }
        }
    }
    let some = |v: f64| (n > 0).then_some(v);
    ChannelStats {
        samples: values.len(),
        blanks,
        first_blank,
        min: some(min),
        mean: some(sum / n.max(1) as f64),
        max: some(max),
        saturation,
    }
}

/// Something that happens at some samples of the time axis.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TimeEvent {
    /// How many steps.
    pub count: usize,
    /// The sample after the first such step.
    pub first_sample: usize,
    /// Time at that sample (s).
    pub first_t_s: f64,
    /// The largest such step in magnitude (s).
    pub worst_step_s: f64,
}

/// The time axis: rate, duration, and its checks.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TimeCheck {
    pub samples: usize,
    /// The median step (s).
    pub period_s: Option<f64>,
    pub rate_hz: Option<f64>,
    /// Last minus first time (s).
    pub duration_s: Option<f64>,
    pub blanks: usize,
    pub backwards: Option<TimeEvent>,
    /// Steps longer than GAP_PERIODS periods.
    pub gaps: Option<TimeEvent>,
}

/// Checks a time axis in seconds.
pub fn time_check(t: &[f64]) -> TimeCheck {
    let blanks = t.iter().filter(|v| v.is_nan()).count();
    let mut steps: Vec<f64> = t
        .windows(2)
        .map(|w| w[1] - w[0])
        .filter(|d| d.is_finite() && *d > 0.0)
        .collect();
    let period = if steps.is_empty() {
        None
    } else {
        let mid = steps.len() / 2;
        let (_, m, _) = steps.select_nth_unstable_by(mid, f64::total_cmp);
        Some(*m)
    };
    let first = t.iter().copied().find(|v| v.is_finite());
    let last = t.iter().rev().copied().find(|v| v.is_finite());
    let mut backwards: Option<TimeEvent> = None;
    let mut gaps: Option<TimeEvent> = None;
    let mut prev: Option<f64> = None;
    for (i, &v) in t.iter().enumerate() {
        if !v.is_finite() {
            continue;
        }
        if let Some(p) = prev {
            let d = v - p;
            let slot = if d < 0.0 {
                Some(&mut backwards)
            } else if period.is_some_and(|per| d > GAP_PERIODS * per) {
                Some(&mut gaps)
            } else {
                None
            };
            if let Some(slot) = slot {
                match slot {
                    Some(e) => {
                        e.count += 1;
                        if d.abs() > e.worst_step_s.abs() {
                            e.worst_step_s = d;
                        }
                    }
                    None => {
                        *slot = Some(TimeEvent {
                            count: 1,
                            first_sample: i,
                            first_t_s: v,
                            worst_step_s: d,
                        })
                    }
                }
            }
        }
        prev = Some(v);
    }
    TimeCheck {
        samples: t.len(),
        period_s: period,
        rate_hz: period.map(|p| 1.0 / p),
        duration_s: first.zip(last).map(|(a, b)| b - a),
        blanks,
        backwards,
        gaps,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blanks_and_moments() {
        let s = channel_stats(&[1.0, f64::NAN, 3.0, f64::NAN]);
        assert_eq!((s.samples, s.blanks, s.first_blank), (4, 2, Some(1)));
        assert_eq!((s.min, s.mean, s.max), (Some(1.0), Some(2.0), Some(3.0)));
        assert!(s.saturation.is_empty());
    }

    #[test]
    fn a_flat_top_at_the_maximum_is_saturation_and_a_ramp_is_not() {
        // A ramp 0..99 touches its max once: no flag.
        let ramp: Vec<f64> = (0..100).map(f64::from).collect();
        assert!(channel_stats(&ramp).saturation.is_empty());
        // Clip the ramp at 90: samples 90..99 (10 of 100) sit at the rail from sample 90.
        let clipped: Vec<f64> = ramp.iter().map(|v| v.min(90.0)).collect();
        let s = channel_stats(&clipped);
        assert_eq!(
            s.saturation,
            vec![Saturation {
                rail: Rail::Max,
                value: 90.0,
                samples: 10,
                longest_run: 10,
                first_sample: 90
            }]
        );
    }

    #[test]
    fn backwards_time_and_gaps_name_the_first_sample() {
        // 20 Hz with a step back at sample 5 and a 0.5 s gap (10 periods) at sample 8.
        let t = [0.0, 0.05, 0.1, 0.15, 0.2, 0.15, 0.2, 0.25, 0.75, 0.8, 0.85];
        let c = time_check(&t);
        assert!(
            (c.period_s.unwrap() - 0.05).abs() < 1e-12,
            "{:?}",
            c.period_s
        );
        let b = c.backwards.unwrap();
        assert_eq!((b.count, b.first_sample), (1, 5));
        let g = c.gaps.unwrap();
        assert_eq!((g.count, g.first_sample, g.first_t_s), (1, 8, 0.75));
        assert!((g.worst_step_s - 0.5).abs() < 1e-12);
        assert_eq!(c.duration_s, Some(0.85));
    }
}
