//! The fleet figure (`loadercal fleet`): tonnes moved per machine per day; the
//! payload error against the truck scale per ticket (% of the scale's net mass);
//! each log's empty-bucket reading (kg) with each machine's fitted drift line. x is
//! the date, in days from the first date shown.

use crate::fleet::summary::Summary;
use crate::fleet::weigh::epoch_s;
use crate::plot::{LineChart, Panel, Series, SeriesStyle};

fn day_of(date: &str) -> f64 {
    epoch_s(&format!("{date}T00:00:00")).map_or(f64::NAN, |s| s / 86_400.0)
}

/// The figure of a fleet summary.
pub fn figure(s: &Summary, title: &str) -> LineChart {
    let first = s
        .days
        .iter()
        .map(|d| day_of(&d.date))
        .fold(f64::INFINITY, f64::min);
    let first = if first.is_finite() { first } else { 0.0 };
    let x_label = format!(
        "day since {} [d]",
        s.days.first().map_or("", |d| d.date.as_str())
    );
    let mut machines: Vec<&str> = s.days.iter().map(|d| d.machine_id.as_str()).collect();
    machines.sort();
    machines.dedup();
    let tonnes = machines
        .iter()
        .map(|m| {
            let pts = s
                .days
                .iter()
                .filter(|d| d.machine_id == *m)
                .map(|d| (day_of(&d.date) - first, d.tonnes))
                .collect();
            Series::line(*m, pts).with_style(SeriesStyle::LineWithPoints)
        })
        .collect();
    let tickets = machines
        .iter()
        .map(|m| {
            let pts = s
                .tickets
                .iter()
                .filter(|t| t.machine_id == *m)
                .filter_map(|t| Some((epoch_s(&t.time)? / 86_400.0 - first, t.error_pct?)))
                .collect();
            Series::points(*m, pts)
        })
        .collect();
    let mut empty = Vec::new();
    for d in &s.drift {
        let pts: Vec<(f64, f64)> = d.points.iter().map(|(t, e)| (t - first, *e)).collect();
        empty.push(Series::points(&d.machine_id, pts));
    }
    let mut panels = vec![Panel::new(&x_label, "moved per day [t]", tonnes)];
    panels[0].title = Some("tonnes moved per machine and day (weighed lifts)".into());
    let mut p = Panel::new(&x_label, "weighed - scale [% of scale]", tickets);
    p.title = Some("payload error against the truck-scale tickets".into());
    panels.push(p);
    let mut p = Panel::new(&x_label, "empty level [kg]", empty);
    p.title =
        Some("empty-bucket reading per log (drift: a recalibration is due when it moves)".into());
    panels.push(p);
    LineChart::stacked(title, panels).with_size((1000, 960))
}
