//! The in-motion weighing error figure (`payload --dynamics` on a SYNTHETIC log with
//! its truth, docs/model.md §18): (1) each lift's error in % of the reading against
//! the true payload (kg), in motion and quasi-static (the static estimate over the
//! same window, which reads friction and acceleration as payload); (2) the in-motion
//! error in kg with its 2 u bars and the limits max(1 % of reading, 20 kg) and
//! max(0.5 %, 10 kg). Error = payload - truth.

use crate::analysis::lift_truth::{FINE, LIMIT, LiftTruthCheck, Limit};
use crate::plot::{Legend, LineChart, Panel, Series, SeriesStyle, color};

/// +-max(pct % of m, kg) over the payload range, as two lines.
fn limit_lines(l: Limit, lo: f64, hi: f64, c: usize) -> [Series; 2] {
    let pts = |sign: f64| -> Vec<(f64, f64)> {
        (0..=40)
            .map(|k| {
                let m = lo + (hi - lo) * k as f64 / 40.0;
                (m, sign * (0.01 * l.pct * m).max(l.kg))
            })
            .collect()
    };
    let name = format!("max({} % of reading, {} kg)", l.pct, l.kg);
    [
        Series::line(name, pts(1.0))
            .with_color(color(c))
            .with_style(SeriesStyle::Dashed),
        Series::line("", pts(-1.0))
            .with_color(color(c))
            .with_style(SeriesStyle::Dashed),
    ]
}

/// The figure of a truth check.
pub fn error(t: &LiftTruthCheck) -> LineChart {
    let pct = |f: fn(&crate::analysis::lift_truth::LiftRow) -> Option<f64>| -> Vec<(f64, f64)> {
        t.rows
            .iter()
            .filter_map(|r| f(r).map(|e| (r.truth_kg, e)))
            .collect()
    };
    let moving = pct(|r| r.error_pct_of_reading);
    let still = pct(|r| r.quasi_static_error_pct_of_reading);
    let mut top = Panel::new(
        "true payload [kg]",
        "error [% of reading]",
        vec![
            Series::points("quasi-static (same window)", still).with_color(color(1)),
            Series::points("in motion (friction and inertia corrected)", moving)
                .with_color(color(0)),
        ],
    );
    top.title = Some("error against payload".into());
    top.legend = Legend::UpperRight;
    let weighed: Vec<_> = t
        .rows
        .iter()
        .filter_map(|r| Some((r.truth_kg, r.error_kg?, r.payload_u_kg?)))
        .collect();
    let lo = t
        .rows
        .iter()
        .map(|r| r.truth_kg)
        .fold(f64::INFINITY, f64::min);
    let hi = t.rows.iter().map(|r| r.truth_kg).fold(0.0, f64::max);
    let (lo, hi) = if lo.is_finite() { (lo, hi) } else { (0.0, 1.0) };
    let mut series = vec![
        Series::points(
            "in motion, bars 2 u",
            weighed.iter().map(|w| (w.0, w.1)).collect(),
        )
        .with_error_bars(weighed.iter().map(|w| 2.0 * w.2).collect())
        .with_color(color(0)),
    ];
    series.extend(limit_lines(LIMIT, lo, hi, 3));
    series.extend(limit_lines(FINE, lo, hi, 2));
    let mut bottom = Panel::new("true payload [kg]", "in-motion error [kg]", series);
    bottom.title = Some(format!(
        "in motion: {} of {} within max(1 %, 20 kg), {} within max(0.5 %, 10 kg), {} within 2 u",
        t.within_1pct_20kg, t.lifts, t.within_half_pct_10kg, t.within_2u
    ));
    bottom.legend = Legend::LowerRight;
    LineChart::stacked(
        "Lifts weighed in motion against the SYNTHETIC truth",
        vec![top, bottom],
    )
    .with_size((900, 900))
}
