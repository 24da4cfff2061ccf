//! Rainflow cycle counting (ASTM E1049-85, section 5.4.4), load spectra and
//! damage-equivalent loads, for the chassis pin loads over a log (docs/model.md §19).
//!
//! Units: whatever the signal carries (N for the pin loads); a range is the
//! peak-to-valley difference (always >= 0), a mean the midpoint. Counts are 0.5
//! (half cycle) or 1.0 (full cycle).
//!
//! Method: the signal is reduced to its turning points (blanks and repeated values
//! dropped, every point that does not reverse the direction removed), then counted
//! with the standard's three-point rule: with X the most recent range and Y the
//! range before it, while X >= Y: if Y holds the starting point it is a half cycle
//! and the starting point is discarded, otherwise it is a full cycle and its two
//! points are discarded. What is left at the end counts as half cycles. So every
//! reversal is accounted for: the half-cycles add up to the turning points less one.
//!
//! Damage-equivalent load (DEL) for an S-N slope m over N_ref reference cycles: the
//! constant range that does the same Miner damage,
//! `DEL = (sum_i n_i S_i^m / N_ref)^(1/m)`.

use serde::Serialize;

/// One counted cycle or half cycle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Cycle {
    /// Peak-to-valley range (signal units, >= 0).
    pub range: f64,
    /// Midpoint of the two turning points.
    pub mean: f64,
    /// 0.5 for a half cycle, 1.0 for a full cycle.
    pub count: f64,
    /// Index (into the input signal) of the cycle's first turning point.
    pub start: usize,
}

/// Steps smaller than this fraction of a signal's range are the round-off of the
/// arithmetic that made it (a pin load solved twice another way differs by ~1e-12
/// of its range), not load reversals: [`turning_points`] treats them as repeats.
pub const ROUNDOFF_GATE: f64 = 1e-9;

/// The turning points of `x` as (index, value): finite values only, repeated values
/// (within [`ROUNDOFF_GATE`] of the range) and points that continue the direction
/// dropped. The first finite value is kept, and the last unless it repeats the last
/// turning point (the standard counts them as reversals).
pub fn turning_points(x: &[f64]) -> Vec<(usize, f64)> {
    let (lo, hi) = x
        .iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    let gate = if hi > lo {
        ROUNDOFF_GATE * (hi - lo)
    } else {
        0.0
    };
    let mut out: Vec<(usize, f64)> = Vec::new();
    for (i, &v) in x.iter().enumerate() {
        if !v.is_finite() {
            continue;
        }
        match out.len() {
            0 => out.push((i, v)),
            1 => {
                if (v - out[0].1).abs() > gate {
                    out.push((i, v));
                }
            }
            n => {
                let (a, b) = (out[n - 2].1, out[n - 1].1);
                if (v - b).abs() <= gate {
                    continue;
                }
                // Same direction as a -> b: b was no reversal, v replaces it.
                if (b - a) * (v - b) > 0.0 {
                    out[n - 1] = (i, v);
                } else {
                    out.push((i, v));
                }
            }
        }
    }
    out
}

/// Rainflow count of a signal (ASTM E1049-85 5.4.4). Blanks (NaN) are skipped.
pub fn count(x: &[f64]) -> Vec<Cycle> {
    let tp = turning_points(x);
    let mut cycles = Vec::with_capacity(tp.len());
    let mut stack: Vec<(usize, f64)> = Vec::with_capacity(64);
    let cycle = |p: (usize, f64), q: (usize, f64), count: f64| Cycle {
        range: (q.1 - p.1).abs(),
        mean: 0.5 * (p.1 + q.1),
        count,
        start: p.0,
    };
    for &pt in &tp {
        stack.push(pt);
        while stack.len() >= 3 {
            let n = stack.len();
            let x_range = (stack[n - 1].1 - stack[n - 2].1).abs();
            let y_range = (stack[n - 2].1 - stack[n - 3].1).abs();
            if x_range < y_range {
                break;
            }
            if n == 3 {
                // Y holds the starting point: a half cycle, discard the start.
                cycles.push(cycle(stack[0], stack[1], 0.5));
                stack.remove(0);
            } else {
                cycles.push(cycle(stack[n - 3], stack[n - 2], 1.0));
                let last = stack[n - 1];
                stack.truncate(n - 3);
                stack.push(last);
            }
        }
    }
    for w in stack.windows(2) {
        cycles.push(cycle(w[0], w[1], 0.5));
    }
    cycles
}

/// Counts summed by exact range, sorted by range (ascending): (range, count).
pub fn by_range(cycles: &[Cycle]) -> Vec<(f64, f64)> {
    let mut v: Vec<(f64, f64)> = cycles.iter().map(|c| (c.range, c.count)).collect();
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut out: Vec<(f64, f64)> = Vec::new();
    for (r, c) in v {
        match out.last_mut() {
            Some(last) if last.0 == r => last.1 += c,
            _ => out.push((r, c)),
        }
    }
    out
}

/// The cumulative exceedance spectrum: (range, cycles with a range >= it), ranges
/// descending, one point per distinct range. Zero ranges are left out.
pub fn exceedance(cycles: &[Cycle]) -> Vec<(f64, f64)> {
    let mut cum = 0.0;
    let mut out: Vec<(f64, f64)> = by_range(cycles)
        .into_iter()
        .rev()
        .filter(|(r, _)| *r > 0.0)
        .map(|(r, c)| {
            cum += c;
            (r, cum)
        })
        .collect();
    out.shrink_to_fit();
    out
}

/// Damage-equivalent range for S-N slope `m` over `n_ref` reference cycles (see the
/// module doc). 0 without cycles; NaN when `n_ref` is not positive.
pub fn damage_equivalent(cycles: &[Cycle], m: f64, n_ref: f64) -> f64 {
    if n_ref <= 0.0 || !n_ref.is_finite() {
        return f64::NAN;
    }
    // Scaled by the largest range so that S^m cannot overflow for m = 10 and large N.
    let smax = cycles.iter().map(|c| c.range).fold(0.0, f64::max);
    if smax == 0.0 {
        return 0.0;
    }
    let sum: f64 = cycles
        .iter()
        .map(|c| c.count * (c.range / smax).powf(m))
        .sum();
    smax * (sum / n_ref).powf(1.0 / m)
}

/// Total counted cycles (half cycles count 0.5).
pub fn total(cycles: &[Cycle]) -> f64 {
    cycles.iter().map(|c| c.count).sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// ASTM E1049-85, Fig. 6 / Table 4: the standard's worked example.
    #[test]
    fn astm_e1049_example() {
        let x = [-2.0, 1.0, -3.0, 5.0, -1.0, 3.0, -4.0, 4.0, -2.0];
        let c = count(&x);
        assert_eq!(
            by_range(&c),
            vec![(3.0, 0.5), (4.0, 1.5), (6.0, 0.5), (8.0, 1.0), (9.0, 0.5)]
        );
        // Every turning point but the last starts a half cycle: 9 points -> 8 halves.
        assert_eq!(total(&c), 4.0);
    }

    #[test]
    fn turning_points_drop_plateaus_and_ramps() {
        // 0 1 2 2 1 NaN 1 3: reversals at 0 (start), 2 (peak), 1 (valley), 3 (end).
        let x = [0.0, 1.0, 2.0, 2.0, 1.0, f64::NAN, 1.0, 3.0];
        let tp: Vec<f64> = turning_points(&x).iter().map(|p| p.1).collect();
        assert_eq!(tp, vec![0.0, 2.0, 1.0, 3.0]);
    }

    #[test]
    fn round_off_on_a_plateau_is_no_cycle() {
        // A triangle wave of range 2 held for 10 samples at each extreme, the
        // plateaus jittered by +-1e-12 (the round-off of a force computed another
        // way): the same 20 reversals, so the same cycles, as without jitter.
        let clean: Vec<f64> = (0..220)
            .map(|i| if (i / 11) % 2 == 0 { -1.0 } else { 1.0 })
            .collect();
        let jitter: Vec<f64> = clean
            .iter()
            .enumerate()
            .map(|(i, v)| v + if i % 2 == 0 { 1e-12 } else { -1e-12 })
            .collect();
        let (a, b) = (count(&clean), count(&jitter));
        let total = |c: &[Cycle]| c.iter().map(|c| c.count).sum::<f64>();
        assert_eq!(turning_points(&jitter).len(), 20);
        assert_eq!(total(&a), total(&b));
        assert_eq!(a.len(), b.len());
        for (p, q) in a.iter().zip(&b) {
            assert!((p.range - q.range).abs() < 1e-11, "{p:?} vs {q:?}");
        }
    }

    #[test]
    fn constant_amplitude_del_is_the_range() {
        // 100 full cycles of range 2 over 100 reference cycles: DEL = 2 for any slope.
        let x: Vec<f64> = (0..201)
            .map(|i| if i % 2 == 0 { -1.0 } else { 1.0 })
            .collect();
        let c = count(&x);
        for m in [3.0, 5.0, 10.0] {
            approx::assert_relative_eq!(damage_equivalent(&c, m, 100.0), 2.0, epsilon = 1e-12);
        }
        // Half the reference cycles: (2 * 2^m)^(1/m) = 2 * 2^(1/m).
        approx::assert_relative_eq!(
            damage_equivalent(&c, 3.0, 50.0),
            2.0 * 2f64.powf(1.0 / 3.0),
            epsilon = 1e-12
        );
    }

    #[test]
    fn exceedance_is_cumulative_from_the_top() {
        let x = [-2.0, 1.0, -3.0, 5.0, -1.0, 3.0, -4.0, 4.0, -2.0];
        let e = exceedance(&count(&x));
        assert_eq!(
            e,
            vec![(9.0, 0.5), (8.0, 1.5), (6.0, 2.0), (4.0, 3.5), (3.0, 4.0)]
        );
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]
        #[test]
        fn every_reversal_is_counted(x in prop::collection::vec(-1000i32..1000, 0..200)) {
            let x: Vec<f64> = x.into_iter().map(f64::from).collect();
            // The turning points counted independently: consecutive repeats merged,
            // then the ends plus every interior sign change of the slope.
            let mut d = x.clone();
            d.dedup();
            let reversals = if d.len() < 2 {
                d.len()
            } else {
                2 + d.windows(3).filter(|w| (w[1] - w[0]) * (w[2] - w[1]) < 0.0).count()
            };
            prop_assert_eq!(turning_points(&x).len(), reversals);
            let c = count(&x);
            let halves: f64 = c.iter().map(|c| 2.0 * c.count).sum();
            prop_assert_eq!(halves, reversals.saturating_sub(1) as f64);
            let span = if x.is_empty() {
                0.0
            } else {
                x.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
                    - x.iter().cloned().fold(f64::INFINITY, f64::min)
            };
            for cy in &c {
                prop_assert!(cy.range <= span, "range {} > span {}", cy.range, span);
                prop_assert!(cy.count == 0.5 || cy.count == 1.0);
            }
        }
    }
}
