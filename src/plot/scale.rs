//! The scale-test figure: each estimator's payload against the truck scale's, with
//! the 1:1 line and error bars (vertical: the estimate's standard uncertainty where
//! known; horizontal: the scale payload's, the accuracy limit taken as rectangular),
//! over a panel of the raw errors in % of the reading (the scale payload; the basis of
//! the checks and the tables), with their standard uncertainty. The empty row has no
//! % of reading and is left out of the lower panel. Payloads in the shown unit
//! (`--unit`: kg, t or kN).

use crate::analysis::scale::{ScaleResult, Shown};
use crate::plot::{Legend, LineChart, Panel, Series, SeriesStyle, color};

fn label_of(name: &str, from_log: bool) -> String {
    match name {
        "soa" => "state of the art (machine's own system)".to_string(),
        "model" if from_log => "model (loadercal, from the logs)".to_string(),
        other => other.to_string(),
    }
}

/// The figure of a scale test.
pub fn figure(r: &ScaleResult, title: &str, unit: Shown) -> LineChart {
    let conv = r.summary.conventions;
    let to = |kg: f64| unit.of_kg(kg, &conv);
    let xs: Vec<f64> = r.rows.iter().map(|row| to(row.scale_payload_kg)).collect();
    let lo = xs.iter().copied().fold(0.0, f64::min);
    let hi = to(r.summary.full_scale_payload_kg);
    let pad = 0.05 * (hi - lo);
    let grey = crate::plot::PALETTE[7];
    let mut main = vec![
        Series::line(
            "1:1 (estimate = scale)",
            vec![(lo - pad, lo - pad), (hi + pad, hi + pad)],
        )
        .with_style(SeriesStyle::Dashed)
        .with_color(grey),
    ];
    let mut diff = vec![
        Series::line("", vec![(lo - pad, 0.0), (hi + pad, 0.0)])
            .with_style(SeriesStyle::Dashed)
            .with_color(grey),
    ];
    for (k, name) in r.estimators.iter().enumerate() {
        let c = color(k);
        let rows: Vec<_> = r
            .rows
            .iter()
            .filter_map(|row| row.estimates.get(name).map(|e| (row, e)))
            .collect();
        if rows.is_empty() {
            continue;
        }
        let label = label_of(name, rows.iter().any(|(_, e)| e.from == "log"));
        main.push(
            Series::points(
                label.clone(),
                rows.iter()
                    .map(|(row, e)| (to(row.scale_payload_kg), to(e.payload_kg)))
                    .collect(),
            )
            .with_error_bars(
                rows.iter()
                    .map(|(_, e)| to(e.u_kg.unwrap_or(0.0)))
                    .collect(),
            )
            .with_color(c),
        );
        let loaded: Vec<_> = rows
            .iter()
            .filter_map(|(row, e)| e.error_pct.map(|p| (row, p, e.error_pct_u.unwrap_or(0.0))))
            .collect();
        diff.push(
            Series::points(
                label,
                loaded
                    .iter()
                    .map(|(row, p, _)| (to(row.scale_payload_kg), *p))
                    .collect(),
            )
            .with_error_bars(loaded.iter().map(|x| x.2).collect())
            .with_color(c),
        );
        // Horizontal bars: the scale payload's uncertainty.
        for (row, e) in &rows {
            if let Some(u) = row.scale_payload_u_kg.filter(|u| *u > 0.0) {
                let (x, u) = (to(row.scale_payload_kg), to(u));
                main.push(
                    Series::line(
                        "",
                        vec![(x - u, to(e.payload_kg)), (x + u, to(e.payload_kg))],
                    )
                    .with_color(c),
                );
                if let Some(p) = e.error_pct {
                    diff.push(Series::line("", vec![(x - u, p), (x + u, p)]).with_color(c));
                }
            }
        }
    }
    let u = unit.label();
    let mut p1 = Panel::new(
        format!("scale payload [{u}]"),
        format!("estimated payload [{u}]"),
        main,
    );
    p1.legend = Legend::UpperLeft;
    p1.weight = 2;
    let mut p2 = Panel::new(format!("scale payload [{u}]"), "error [% of reading]", diff);
    p2.legend = Legend::None;
    p2.weight = 1;
    LineChart::stacked(title, vec![p1, p2]).with_size((900, 860))
}
