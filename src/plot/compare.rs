//! The figures of `compare-models` (docs/model.md §8), built from the stage's typed
//! result ([`Comparison`]): the boom angle of both models with their difference, the
//! bucket-angle surface and its difference, the lift force over L1ex and the tilt
//! forces over L2ex, each over a difference panel. Units: extensions in m, angles in
//! deg, forces in kN (the comparison is in N).

use crate::analysis::compare::{Comparison, ForceCurve, ForceTriple};
use crate::machine::Machine;
use crate::math::Real;
use crate::plot::{ColorMap, HeatMap, Legend, LineChart, Panel, Series, SeriesStyle, color};

/// A figure of either kind.
#[derive(Debug, Clone)]
pub enum Figure {
    Line(LineChart),
    Heat(HeatMap),
}

/// The figures as (file stem, chart) in a fixed order.
pub fn figures(c: &Comparison, m: &Machine) -> Vec<(&'static str, Figure)> {
    let mut out = vec![("boom-angle", Figure::Line(boom_angle(c, m)))];
    let [surface, difference] = bucket_angle(c, m);
    out.push(("bucket-angle", Figure::Heat(surface)));
    out.push(("bucket-angle-difference", Figure::Heat(difference)));
    out.push(("lift-force", Figure::Line(lift_force(c))));
    out.push(("tilt-force", Figure::Line(tilt_force(c))));
    out
}

/// The machine's name up to the first " (".
fn name_short(m: &Machine) -> &str {
    m.name.split(" (").next().unwrap_or(&m.name)
}

/// A y range symmetric about zero that shows round-off differences.
fn symmetric(v: &[Real]) -> (Real, Real) {
    let m = v
        .iter()
        .filter(|x| x.is_finite())
        .fold(0.0f64, |m, x| m.max(x.abs()));
    let m = if m > 0.0 { 1.2 * m } else { 1e-12 };
    (-m, m)
}

fn pts(x: &[Real], y: &[Real]) -> Vec<(Real, Real)> {
    x.iter().zip(y).map(|(&a, &b)| (a, b)).collect()
}

/// One force of a curve over its x, in kN.
fn curve(c: &ForceCurve, pick: fn(&ForceTriple) -> Real) -> Vec<(Real, Real)> {
    c.x.iter()
        .zip(&c.forces)
        .map(|(&x, f)| (x, pick(f) / 1000.0))
        .collect()
}

fn boom_angle(c: &Comparison, m: &Machine) -> LineChart {
    let diff: Vec<Real> = c
        .boom
        .analytical_deg
        .iter()
        .zip(&c.boom.numerical_deg)
        .map(|(a, b)| b - a)
        .collect();
    let mut main = Panel::new(
        "lift extension L1ex [m]",
        "boom angle theta_boom [deg]",
        vec![
            Series::line(
                "analytical (triangles)",
                pts(&c.boom.l1ex, &c.boom.analytical_deg),
            ),
            Series::line(
                "numerical (Newton)",
                pts(&c.boom.l1ex, &c.boom.numerical_deg),
            )
            .with_style(SeriesStyle::Dashed),
        ],
    );
    main.legend = Legend::LowerRight;
    let mut d = Panel::new(
        "lift extension L1ex [m]",
        "numerical - analytical [deg]",
        vec![Series::line("difference", pts(&c.boom.l1ex, &diff))],
    );
    d.legend = Legend::None;
    d.y_range = Some(symmetric(&diff));
    LineChart::with_differences(
        format!(
            "Boom angle over the lift extension: both models ({})",
            name_short(m)
        ),
        main,
        d,
    )
}

/// The analytical bucket-angle surface and the numerical - analytical difference.
fn bucket_angle(c: &Comparison, m: &Machine) -> [HeatMap; 2] {
    let n = c.plan.n;
    let masked = "unreachable (stops)";
    let mut h = HeatMap::new(
        "Bucket angle theta_bkt (analytical) over the extensions",
        "lift extension L1ex [m]",
        "tilt extension L2ex [m]",
        "bucket angle theta_bkt [deg] (0 = flat, + = curl)",
        (0.0, m.lift.stroke),
        (0.0, m.tilt.stroke),
        (n, n),
        c.bucket.analytical_deg.clone(),
    );
    h.mask_label = masked.into();
    let bdiff: Vec<Real> = c
        .bucket
        .analytical_deg
        .iter()
        .zip(&c.bucket.numerical_deg)
        .map(|(a, b)| b - a)
        .collect();
    let mut d = HeatMap::new(
        "Bucket angle: numerical - analytical",
        "lift extension L1ex [m]",
        "tilt extension L2ex [m]",
        "difference of theta_bkt [deg]",
        (0.0, m.lift.stroke),
        (0.0, m.tilt.stroke),
        (n, n),
        bdiff,
    );
    d.colormap = ColorMap::Diverging;
    d.mask_label = masked.into();
    [h, d]
}

fn lift_force(c: &Comparison) -> LineChart {
    let mut main = Panel::new(
        "lift extension L1ex [m]",
        "lift force, total [kN]",
        vec![
            Series::line(
                "analytical (weightless link, cylinders)",
                curve(&c.lift, |f| f.analytical),
            ),
            Series::line("numerical, same physics", curve(&c.lift, |f| f.numerical))
                .with_style(SeriesStyle::Dashed),
            Series::line(
                "numerical with link and cylinder masses",
                curve(&c.lift, |f| f.numerical_masses),
            ),
        ],
    );
    main.legend = Legend::LowerRight;
    let mut d = Panel::new(
        "lift extension L1ex [m]",
        "numerical - analytical [kN]",
        vec![
            Series::line(
                "same physics",
                curve(&c.lift, |f| f.numerical - f.analytical),
            )
            .with_color(color(1)),
            Series::line(
                "with minor masses",
                curve(&c.lift, |f| f.numerical_masses - f.analytical),
            )
            .with_color(color(2)),
        ],
    );
    d.legend = Legend::MiddleRight;
    LineChart::with_differences(
        format!(
            "Lift force over L1ex at L2ex = {} m (no payload)",
            c.lift.fixed
        ),
        main,
        d,
    )
}

fn tilt_force(c: &Comparison) -> LineChart {
    let mut main_series = Vec::new();
    let mut diff_series = Vec::new();
    for (k, t) in c.tilt.iter().enumerate() {
        let col = color(k);
        main_series.push(
            Series::line(
                format!("analytical, L1ex {} m", t.fixed),
                curve(t, |f| f.analytical),
            )
            .with_color(col),
        );
        main_series.push(
            Series::line(
                format!("numerical with masses, L1ex {} m", t.fixed),
                curve(t, |f| f.numerical_masses),
            )
            .with_color(col)
            .with_style(SeriesStyle::Dashed),
        );
        // One legend entry per line kind; the colours are those of the main panel.
        let (masses, same) = if k == 0 {
            (
                "with minor masses (colour = L1ex)",
                "same physics (colour = L1ex)",
            )
        } else {
            ("", "")
        };
        diff_series.push(
            Series::line(masses, curve(t, |f| f.numerical_masses - f.analytical))
                .with_color(col)
                .with_style(SeriesStyle::Dashed),
        );
        diff_series
            .push(Series::line(same, curve(t, |f| f.numerical - f.analytical)).with_color(col));
    }
    let mut main = Panel::new("tilt extension L2ex [m]", "tilt force [kN]", main_series);
    main.legend = Legend::UpperRight;
    let all: Vec<Real> = diff_series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1))
        .collect();
    let mut d = Panel::new(
        "tilt extension L2ex [m]",
        "numerical - analytical [kN]",
        diff_series,
    );
    d.legend = Legend::LowerLeft;
    d.y_range = Some(symmetric(&all));
    let fixed: Vec<String> = c.tilt.iter().map(|t| t.fixed.to_string()).collect();
    LineChart::with_differences(
        format!(
            "Tilt force over L2ex at L1ex = {} m (no payload)",
            fixed.join(", ")
        ),
        main,
        d,
    )
}
