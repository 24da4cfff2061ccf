//! The payload figure: over time, (1) the external force Fx and Fz at P in kN with the
//! horizontal-force peaks marked, (2) the payload in kg with each cycle's payload and
//! its uncertainty at its carry window, (3) the cylinder extensions in m. A long
//! log is drawn as its envelope ([`super::logcheck::envelope`]).

use crate::analysis::payload::Samples;
use crate::analysis::weighing::Analysis;
use crate::plot::{Legend, LineChart, Panel, Series, SeriesStyle, color};

/// The figure's file stem: forces at P, payload and extensions over time.
pub const FIGURE_STEM: &str = "payload-over-time";

/// Renders a log's payload figure ([`FIGURE_STEM`]) and its check plot
/// ([`super::logcheck::CHECK_STEM`]) into `out`, `titles` theirs in that order;
/// `counts` the lift and tilt cylinders.
pub fn render_with_check(
    s: &Samples,
    a: &Analysis,
    titles: &[String; 2],
    counts: (usize, usize),
    out: &std::path::Path,
) -> anyhow::Result<()> {
    super::render(&figure(s, a, &titles[0]), &out.join(FIGURE_STEM))?;
    let check = super::logcheck::figure(s, a, &titles[1], counts);
    super::render(&check, &out.join(super::logcheck::CHECK_STEM))?;
    Ok(())
}

/// The figure's title: the log, SYNTHETIC when it is, the model, with or without the
/// minor masses, the machine's state (nominal, corrected).
pub fn title(
    file: &str,
    synthetic: bool,
    model: crate::model::ModelKind,
    minor_masses: bool,
    machine_state: &str,
) -> String {
    format!(
        "Payload: {file}{} - {} model{}, {machine_state} machine",
        if synthetic { ", SYNTHETIC" } else { "" },
        model.name(),
        if minor_masses {
            " with minor masses"
        } else {
            ""
        },
    )
}

/// The figure of a payload analysis.
pub fn figure(s: &Samples, a: &Analysis, title: &str) -> LineChart {
    let t = &s.time;
    // A long log is drawn as its envelope, each series its own (every extreme and
    // first blank of each of about one span per pixel column), as the check plot
    // is: the figure's size stays bounded however long the log, and a series'
    // line turns only where that series does.
    let ranges = super::logcheck::bucket_ranges(t, super::logcheck::BUCKETS);
    let pts = |v: &[f64], k: f64| -> Vec<(f64, f64)> {
        super::logcheck::envelope_in(&ranges, &[v])
            .into_iter()
            .map(|i| (t[i], v[i] * k))
            .collect()
    };
    let mut force = vec![
        Series::line("Fx (+ = forward)", pts(&a.series.fx_n, 1e-3)).with_color(color(0)),
        Series::line("Fz (+ = up)", pts(&a.series.fz_n, 1e-3)).with_color(color(1)),
    ];
    if let (Some(t0), Some(t1), Some(b)) = (t.first(), t.last(), a.fx_baseline_n) {
        force.push(
            Series::line("Fx out of contact", vec![(*t0, b * 1e-3), (*t1, b * 1e-3)])
                .with_style(SeriesStyle::Dashed)
                .with_color(crate::plot::PALETTE[7]),
        );
    }
    if !a.contacts.is_empty() {
        force.push(
            Series::points(
                "Fx peaks",
                a.contacts
                    .iter()
                    .map(|c| (c.peak_s, c.peak_fx_n * 1e-3))
                    .collect(),
            )
            .with_color(color(3)),
        );
    }
    let mut payload = vec![
        Series::line(
            "payload per sample (load at any point)",
            pts(&a.weigh.mass_kg, 1.0),
        )
        .with_color(color(2)),
    ];
    if !a.cycles.is_empty() {
        payload.push(
            Series::points(
                "cycle payload +- u (k = 1, carry window)",
                a.cycles
                    .iter()
                    .map(|c| (0.5 * (c.start_s + c.end_s), c.payload_kg))
                    .collect(),
            )
            .with_error_bars(a.cycles.iter().map(|c| c.uncertainty.total_kg).collect())
            .with_color(color(3)),
        );
        for c in &a.cycles {
            payload.push(
                Series::line("", vec![(c.start_s, c.payload_kg), (c.end_s, c.payload_kg)])
                    .with_style(SeriesStyle::Dashed)
                    .with_color(color(3)),
            );
        }
    }
    let ext = vec![
        Series::line("L1ex (lift)", pts(&s.l1ex, 1.0)).with_color(color(4)),
        Series::line("L2ex (tilt)", pts(&s.l2ex, 1.0)).with_color(color(5)),
    ];
    let mut p1 = Panel::new("time [s]", "force at P [kN]", force);
    p1.legend = Legend::UpperRight;
    let mut p2 = Panel::new("time [s]", "payload [kg]", payload);
    p2.legend = Legend::UpperRight;
    let mut p3 = Panel::new("time [s]", "extension [m]", ext);
    p3.legend = Legend::UpperRight;
    LineChart::stacked(title, vec![p1, p2, p3]).with_size((1000, 960))
}
