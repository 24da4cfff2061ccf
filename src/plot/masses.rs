//! The fit-masses figures (docs/model.md §12): the steady windows' force residuals
//! (measured - model, kN; the lift force is the total of both cylinders) before and
//! after the correction, the lift over L1ex and the tilt over L2ex (m)
//! ([`residuals`]); and their histograms, before against after ([`histograms`]).

use std::path::Path;

use crate::calibrate::masses::WindowOut;
use crate::plot::timeseries::histogram_chart;
use crate::plot::{self, LineChart, Panel, Series};

fn titled(title: &str, x: &str, y: &str, series: Vec<Series>) -> Panel {
    Panel {
        title: Some(title.to_string()),
        ..Panel::new(x, y, series)
    }
}

/// `residuals.png`/`.svg` at `stem`: two stacked panels, before and after.
pub fn residuals(windows: &[WindowOut], stem: &Path) -> anyhow::Result<()> {
    let pts = |f: &dyn Fn(&WindowOut) -> Option<(f64, f64)>| -> Vec<(f64, f64)> {
        windows.iter().filter_map(f).collect()
    };
    let kn = 1e-3;
    let lift = titled(
        "lift force residual over the lift extension",
        "lift extension L1ex [m]",
        "measured - model, total [kN]",
        vec![
            Series::points(
                "before (nominal)",
                pts(&|r| r.lift_residual_before_n.map(|v| (r.l1ex_m, v * kn))),
            ),
            Series::points(
                "after (corrected)",
                pts(&|r| r.lift_residual_after_n.map(|v| (r.l1ex_m, v * kn))),
            ),
        ],
    );
    let tilt = titled(
        "tilt force residual over the tilt extension",
        "tilt extension L2ex [m]",
        "measured - model [kN]",
        vec![
            Series::points(
                "before (nominal)",
                pts(&|r| r.tilt_residual_before_n.map(|v| (r.l2ex_m, v * kn))),
            ),
            Series::points(
                "after (corrected)",
                pts(&|r| r.tilt_residual_after_n.map(|v| (r.l2ex_m, v * kn))),
            ),
        ],
    );
    let chart = LineChart::stacked(
        "fit-masses: steady-state force residuals before and after",
        vec![lift, tilt],
    );
    plot::render(&chart, stem)?;
    Ok(())
}

/// `residuals_histogram.png`/`.svg` at `stem`: the windows' residuals (kN) in
/// bins, before (nominal) against after (corrected), lift total over tilt.
pub fn histograms(windows: &[WindowOut], stem: &Path) -> anyhow::Result<()> {
    let chart = histogram_panels(windows);
    plot::render(&chart, stem)?;
    Ok(())
}

fn histogram_panels(windows: &[WindowOut]) -> LineChart {
    let kn = |f: &dyn Fn(&WindowOut) -> Option<f64>| -> Vec<f64> {
        windows.iter().filter_map(f).map(|v| v * 1e-3).collect()
    };
    let n = windows.iter().filter(|w| !w.excluded).count();
    let bins = ((n as f64).sqrt().ceil() as usize).clamp(3, 10);
    let panel = |title: &str, x: &str, before: Vec<f64>, after: Vec<f64>| {
        let sets = vec![
            ("before (nominal)".to_string(), before),
            ("after (corrected)".to_string(), after),
        ];
        let mut p = histogram_chart("", x, &sets, bins).panels.remove(0);
        p.title = Some(title.to_string());
        p
    };
    let lift = panel(
        "lift force residuals",
        "measured - model, lift total [kN]",
        kn(&|w| w.lift_residual_before_n),
        kn(&|w| w.lift_residual_after_n),
    );
    let tilt = panel(
        "tilt force residuals",
        "measured - model, tilt [kN]",
        kn(&|w| w.tilt_residual_before_n),
        kn(&|w| w.tilt_residual_after_n),
    );
    LineChart::stacked(
        "fit-masses: histograms of the steady-state force residuals, before and after",
        vec![lift, tilt],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn window(before: f64, after: f64) -> WindowOut {
        WindowOut {
            log: "l".into(),
            start_s: 0.0,
            end_s: 1.0,
            samples: 10,
            l1ex_m: 0.3,
            l2ex_m: 0.2,
            lift_total_n: 1e4,
            tilt_n: 5e3,
            excluded: false,
            lift_residual_before_n: Some(before),
            lift_residual_after_n: Some(after),
            tilt_residual_before_n: Some(2.0 * before),
            tilt_residual_after_n: None,
        }
    }

    #[test]
    fn the_histograms_count_every_residual_in_kn_before_and_after() {
        let w = [
            window(1500.0, 10.0),
            window(2500.0, -30.0),
            window(2000.0, 20.0),
        ];
        let c = histogram_panels(&w);
        assert_eq!(c.panels.len(), 2);
        // Each bar is an outline of 4 corners and a break; its height is its count.
        let count = |s: &Series| -> f64 { s.points.chunks(5).map(|b| b[2].1).sum() };
        let lift = &c.panels[0].series;
        assert_eq!(lift[0].name, "before (nominal) (3)");
        assert_eq!(count(&lift[0]), 3.0);
        assert_eq!(count(&lift[1]), 3.0);
        // In kN: the bars of "before" span 1.5 .. 2.5 kN.
        let xs: Vec<f64> = lift[0]
            .points
            .iter()
            .map(|p| p.0)
            .filter(|x| x.is_finite())
            .collect();
        let (lo, hi) = xs
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), x| (a.min(*x), b.max(*x)));
        assert!(lo <= 1.5 && (2.5..3.0).contains(&hi), "{lo} {hi}");
        // No tilt residual after: an empty set, counted as 0.
        assert_eq!(c.panels[1].series[1].name, "after (corrected) (0)");
    }
}
