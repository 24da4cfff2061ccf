//! The fit-masses figure (docs/model.md §12): the steady windows' force residuals
//! (measured - model, kN; the lift force is the total of both cylinders) before and
//! after the correction, the lift over L1ex and the tilt over L2ex (m).

use std::path::Path;

use crate::calibrate::masses::WindowOut;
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
