//! The scale-test figure: each estimator's payload against the truck scale's, with
//! the 1:1 line and error bars (vertical: the estimate's uncertainty where known;
//! horizontal: the scale payload's), over a panel of the errors in % of the largest
//! scale payload. Weights in kN.

use crate::analysis::scale::ScaleResult;
use crate::plot::{Legend, LineChart, Panel, Series, SeriesStyle, color};

/// The figure of a scale test.
pub fn figure(r: &ScaleResult, title: &str) -> LineChart {
    let xs: Vec<f64> = r.rows.iter().map(|row| row.scale_payload_kn).collect();
    let lo = xs.iter().copied().fold(0.0, f64::min);
    let hi = r.summary.full_scale_payload_kn;
    let pad = 0.05 * (hi - lo);
    let mut main = vec![
        Series::line(
            "1:1 (estimate = scale)",
            vec![(lo - pad, lo - pad), (hi + pad, hi + pad)],
        )
        .with_style(SeriesStyle::Dashed)
        .with_color(crate::plot::PALETTE[7]),
    ];
    let mut diff = vec![
        Series::line("", vec![(lo - pad, 0.0), (hi + pad, 0.0)])
            .with_style(SeriesStyle::Dashed)
            .with_color(crate::plot::PALETTE[7]),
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
        let from_log = rows.iter().any(|(_, e)| e.from == "log");
        let label = match name.as_str() {
            "soa" => "state of the art (machine's own system)".to_string(),
            "model" if from_log => "model (loadercal, from the logs)".to_string(),
            other => other.to_string(),
        };
        main.push(
            Series::points(
                label.clone(),
                rows.iter()
                    .map(|(row, e)| (row.scale_payload_kn, e.kn))
                    .collect(),
            )
            .with_error_bars(rows.iter().map(|(_, e)| e.u_kn.unwrap_or(0.0)).collect())
            .with_color(c),
        );
        diff.push(
            Series::points(
                label,
                rows.iter()
                    .map(|(row, e)| (row.scale_payload_kn, e.error_pct_full))
                    .collect(),
            )
            .with_error_bars(
                rows.iter()
                    .map(|(_, e)| e.error_pct_full_u.unwrap_or(0.0))
                    .collect(),
            )
            .with_color(c),
        );
        // Horizontal bars: the scale payload's uncertainty.
        for (row, e) in &rows {
            if let Some(u) = row.scale_payload_u_kn.filter(|u| *u > 0.0) {
                main.push(
                    Series::line(
                        "",
                        vec![
                            (row.scale_payload_kn - u, e.kn),
                            (row.scale_payload_kn + u, e.kn),
                        ],
                    )
                    .with_color(c),
                );
                diff.push(
                    Series::line(
                        "",
                        vec![
                            (row.scale_payload_kn - u, e.error_pct_full),
                            (row.scale_payload_kn + u, e.error_pct_full),
                        ],
                    )
                    .with_color(c),
                );
            }
        }
    }
    let mut p1 = Panel::new("scale payload [kN]", "estimated payload [kN]", main);
    p1.legend = Legend::UpperLeft;
    p1.weight = 2;
    let mut p2 = Panel::new("scale payload [kN]", "error [% of full scale]", diff);
    p2.legend = Legend::None;
    p2.weight = 1;
    LineChart::stacked(title, vec![p1, p2]).with_size((900, 860))
}
