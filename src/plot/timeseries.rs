//! Check plots of a log against time, and residual histograms.
//!
//! [`check_chart`]: stacked panels sharing the time axis (s), one per quantity
//! (pressures in bar, extensions in m, forces in kN, ...), with the steady-state
//! windows shaded green, samples with a blank in any plotted channel shaded grey
//! and rejected spans (e.g. below --min-l1ex) shaded red, on every panel. The
//! legends stand in a margin right of the log's end (the time axis runs on past
//! it), so no legend covers a curve however full the panels are.
//! [`histogram_chart`]: counts of residuals in equal bins, the residual's unit on
//! the x axis. Plain data in, a [`LineChart`] out; the caller renders it.

use super::{LineChart, Panel, RGBColor, Series, SeriesStyle, padded_range};

/// One panel of a check chart: a y label with its unit and named series of
/// values (one per time sample, NaN = blank), already in the label's unit.
#[derive(Debug, Clone)]
pub struct Track {
    pub y_label: String,
    pub series: Vec<(String, Vec<f64>)>,
}

/// Spans of time (s) to shade on every panel.
#[derive(Debug, Clone, Default)]
pub struct Shading {
    /// Steady-state windows used (or what `steady_label` names).
    pub steady: Vec<(f64, f64)>,
    /// What the legend calls the green spans; empty: "steady-state windows".
    pub steady_label: String,
    /// Rejected spans (not in the statistics), with what the legend calls them.
    pub rejected: Vec<(f64, f64)>,
    pub rejected_label: String,
    /// Spans in contact (a pile, a push).
    pub contacts: Vec<(f64, f64)>,
    /// Blank spans found elsewhere (e.g. from every sample of a log drawn as its
    /// envelope); None: found from the tracks drawn ([`blank_spans`]).
    pub blanks: Option<Vec<(f64, f64)>>,
}

const STEADY: RGBColor = RGBColor(44, 160, 44);
const BLANK: RGBColor = RGBColor(127, 127, 127);
const REJECTED: RGBColor = RGBColor(214, 39, 40);
const CONTACT: RGBColor = RGBColor(255, 127, 14);

/// Runs of samples where any series of any track is blank, as time spans (s); a
/// single blank sample spans half a sample either side.
pub fn blank_spans(time: &[f64], tracks: &[Track]) -> Vec<(f64, f64)> {
    let blank: Vec<bool> = (0..time.len())
        .map(|i| {
            tracks.iter().any(|t| {
                t.series
                    .iter()
                    .any(|(_, v)| v.get(i).is_some_and(|x| !x.is_finite()))
            })
        })
        .collect();
    spans_of(time, &blank)
}

/// Runs of samples whose flag is set, as time spans (s), each widened by half a
/// sample either side.
pub fn spans_of(time: &[f64], flags: &[bool]) -> Vec<(f64, f64)> {
    let blank = |i: usize| flags.get(i).copied().unwrap_or(false);
    if time.is_empty() {
        return Vec::new();
    }
    let half = |i: usize| {
        let j = (i + 1).min(time.len() - 1);
        let k = i.saturating_sub(1);
        0.5 * (time[j] - time[k]).abs() / ((j - k).max(1) as f64)
    };
    let mut spans = Vec::new();
    let mut start: Option<usize> = None;
    for i in 0..=time.len() {
        let b = i < time.len() && time[i].is_finite() && blank(i);
        match (b, start) {
            (true, None) => start = Some(i),
            (false, Some(s)) => {
                spans.push((time[s] - half(s), time[i - 1] + half(i - 1)));
                start = None;
            }
            _ => {}
        }
    }
    spans
}

/// Bands over `(lo, hi)` for each span, as one Filled series (NaN separates them);
/// spans less than `px` (s, a pixel of the plot) apart are drawn as one band.
fn bands(name: &str, spans: &[(f64, f64)], (lo, hi): (f64, f64), c: RGBColor, px: f64) -> Series {
    let merged = merge_spans(spans, px);
    let mut pts = Vec::with_capacity(merged.len() * 5);
    for (a, b) in merged {
        pts.extend([(a, lo), (b, lo), (b, hi), (a, hi), (f64::NAN, f64::NAN)]);
    }
    Series::line(name, pts)
        .with_style(SeriesStyle::Filled)
        .with_color(c)
}

/// The spans (in time order) with those that start less than `gap` after the
/// previous one ends joined into one: at the figure's resolution the gap is not
/// there, and a long log's thousands of windows draw as a few hundred bands.
fn merge_spans(spans: &[(f64, f64)], gap: f64) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::with_capacity(spans.len());
    for &(a, b) in spans {
        match out.last_mut() {
            Some(last) if a >= last.0 && a - last.1 < gap => last.1 = last.1.max(b),
            _ => out.push((a, b)),
        }
    }
    out
}

/// Width (logical px) of a panel's plotting area in a [`super::SIZE`]-wide figure
/// (the figure less its margins and the y-label area of [`super::line`]), to size
/// the legend margin.
const PLOT_PX: f64 = 880.0;

/// The time range drawn: the log's, extended right by a margin the widest legend
/// box fits in (at most 40 % of the plot), so the legends never cover the data.
fn time_range_with_legend_margin(time: &[f64], labels: &[&str]) -> (f64, f64) {
    let (t0, t1) = padded_range(time.iter().copied(), 0.0);
    let longest = labels.iter().map(|l| l.chars().count()).max().unwrap_or(0);
    if longest == 0 {
        return (t0, t1);
    }
    // Measured on the rendered legends: about 0.45 em per character, 45 px for the
    // symbol and padding, 10 px from the plot's edge.
    let box_px = longest as f64 * 0.45 * super::TICK_PX + 45.0 + 10.0;
    let frac = (box_px / PLOT_PX).min(0.4);
    (t0, t1 + (t1 - t0) * frac / (1.0 - frac))
}

/// The check chart of one log: a panel per track over `time` (s), shading on each.
/// The shading's legend goes with the panel of the fewest series (the first on a
/// tie), so that no legend box grows taller than its panel.
pub fn check_chart(title: &str, time: &[f64], tracks: &[Track], shade: &Shading) -> LineChart {
    let blanks = shade
        .blanks
        .clone()
        .unwrap_or_else(|| blank_spans(time, tracks));
    let tracks: Vec<PointTrack> = tracks
        .iter()
        .map(|k| PointTrack {
            y_label: k.y_label.clone(),
            series: k
                .series
                .iter()
                .map(|(name, v)| {
                    (
                        name.clone(),
                        time.iter().copied().zip(v.iter().copied()).collect(),
                    )
                })
                .collect(),
        })
        .collect();
    check_chart_points(title, time, tracks, blanks, shade)
}

/// One panel of a check chart whose series each have their own samples (time s,
/// value in the label's unit): a long log's series, each its own envelope.
#[derive(Debug, Clone)]
pub struct PointTrack {
    pub y_label: String,
    pub series: Vec<(String, Vec<(f64, f64)>)>,
}

/// [`check_chart`] of tracks of points (moved into the panels' series), with the
/// `blanks` to shade; `time` spans the log (the time axis' range).
pub fn check_chart_points(
    title: &str,
    time: &[f64],
    tracks: Vec<PointTrack>,
    blanks: Vec<(f64, f64)>,
    shade: &Shading,
) -> LineChart {
    let steady_label = if shade.steady_label.is_empty() {
        "steady-state windows"
    } else {
        shade.steady_label.as_str()
    };
    let shading_panel = (0..tracks.len())
        .min_by_key(|&k| tracks[k].series.len())
        .unwrap_or(0);
    let shading_labels = [
        (steady_label, !shade.steady.is_empty()),
        (shade.rejected_label.as_str(), !shade.rejected.is_empty()),
        ("in contact", !shade.contacts.is_empty()),
        ("blank samples", !blanks.is_empty()),
    ];
    let labels: Vec<&str> = tracks
        .iter()
        .flat_map(|t| t.series.iter().map(|(n, _)| n.as_str()))
        .chain(shading_labels.iter().filter(|(_, on)| *on).map(|(l, _)| *l))
        .collect();
    let t_range = time_range_with_legend_margin(time, &labels);
    let px = (t_range.1 - t_range.0) / PLOT_PX;
    let mut panels = Vec::new();
    for (k, track) in tracks.into_iter().enumerate() {
        let y = padded_range(
            track.series.iter().flat_map(|(_, v)| v.iter().map(|p| p.1)),
            0.05,
        );
        let label = |s: &str| {
            if k == shading_panel {
                s.to_string()
            } else {
                String::new()
            }
        };
        let mut series = vec![
            bands(&label(steady_label), &shade.steady, y, STEADY, px),
            bands(
                &label(&shade.rejected_label),
                &shade.rejected,
                y,
                REJECTED,
                px,
            ),
            bands(&label("in contact"), &shade.contacts, y, CONTACT, px),
            bands(&label("blank samples"), &blanks, y, BLANK, px),
        ];
        series.retain(|s| !s.points.is_empty());
        // Palette colours for the data, whatever the number of shading series.
        let shaded = series.len();
        for (name, v) in track.series {
            series.push(Series::line(name, v));
        }
        for (i, s) in series.iter_mut().skip(shaded).enumerate() {
            s.color = Some(super::color(i));
        }
        let mut p = Panel::new("time t [s]", track.y_label, series);
        p.x_range = Some(t_range);
        p.y_range = Some(y);
        p.legend = super::Legend::UpperRight;
        panels.push(p);
    }
    let n = panels.len().max(1) as u32;
    LineChart::stacked(title, panels).with_size((super::SIZE.0, 120 + 260 * n))
}

/// A histogram of each set of values (finite ones) in equal bins shared by the
/// sets, narrow enough that each set's own spread covers at least `per_set` bins
/// (at most 80 bins in all): bars as filled outlines, the count on the y axis.
/// `x_label` carries the unit.
pub fn histogram_chart(
    title: &str,
    x_label: &str,
    sets: &[(String, Vec<f64>)],
    per_set: usize,
) -> LineChart {
    let all = sets.iter().flat_map(|(_, v)| v.iter().copied());
    let (lo, hi) = padded_range(all, 0.02);
    let width = sets
        .iter()
        .map(|(_, v)| {
            let (a, b) = padded_range(v.iter().copied(), 0.0);
            (b - a) / per_set.max(1) as f64
        })
        .filter(|w| *w > 0.0)
        .fold(hi - lo, f64::min);
    let bins = (((hi - lo) / width).ceil() as usize).clamp(1, 80);
    let w = (hi - lo) / bins as f64;
    let mut series = Vec::new();
    for (i, (name, v)) in sets.iter().enumerate() {
        let mut counts = vec![0usize; bins];
        for x in v.iter().filter(|x| x.is_finite()) {
            let b = (((x - lo) / w).floor() as usize).min(bins - 1);
            counts[b] += 1;
        }
        let mut pts = Vec::new();
        for (b, &c) in counts.iter().enumerate().filter(|(_, c)| **c > 0) {
            let (a, e) = (lo + b as f64 * w, lo + (b + 1) as f64 * w);
            let c = c as f64;
            pts.extend([(a, 0.0), (e, 0.0), (e, c), (a, c), (f64::NAN, f64::NAN)]);
        }
        let n = v.iter().filter(|x| x.is_finite()).count();
        series.push(
            Series::line(format!("{name} ({n})"), pts)
                .with_style(SeriesStyle::Filled)
                .with_color(super::color(i)),
        );
    }
    let mut p = Panel::new(x_label, "count", series);
    p.x_range = Some((lo, hi));
    LineChart::stacked(title, vec![p])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spans_closer_than_a_pixel_are_one_band() {
        // Gaps of 0.5 and 2 s with a 1 s pixel: the first pair joins, the one 2 s
        // on stays; an overlap joins; a span inside the previous one changes nothing.
        let spans = [
            (0.0, 1.0),
            (1.5, 3.0),
            (5.0, 6.0),
            (5.5, 7.0),
            (6.0, 6.5),
            (9.0, 9.5),
        ];
        assert_eq!(
            merge_spans(&spans, 1.0),
            vec![(0.0, 3.0), (5.0, 7.0), (9.0, 9.5)]
        );
        // Without a pixel to join across, only the overlaps join.
        assert_eq!(
            merge_spans(&spans, 0.0),
            vec![(0.0, 1.0), (1.5, 3.0), (5.0, 7.0), (9.0, 9.5)]
        );
    }

    #[test]
    fn the_legends_get_a_margin_right_of_the_logs_end() {
        // A 100 s log whose longest legend label has 25 characters: a box of
        // 25 x 0.45 x 15 + 55 = 223.75 px of the 880 px plot, fraction f = 0.2543; the
        // time axis runs to 100 / (1 - f) = 134.1 s, so the box right of 100 s covers
        // no sample. Every panel puts its legend there (upper right).
        let time: Vec<f64> = (0..=100).map(f64::from).collect();
        let tracks = [
            Track {
                y_label: "f [kN]".into(),
                series: vec![("lift, total (2 cylinders)".into(), vec![1.0; 101])],
            },
            Track {
                y_label: "p [bar]".into(),
                series: vec![("a".into(), vec![2.0; 101]), ("b".into(), vec![3.0; 101])],
            },
        ];
        let c = check_chart("t", &time, &tracks, &Shading::default());
        let f = (25.0 * 0.45 * 15.0 + 55.0) / 880.0;
        for p in &c.panels {
            let (a, b) = p.x_range.unwrap();
            assert_eq!(a, 0.0);
            assert!((b - 100.0 / (1.0 - f)).abs() < 1e-9, "{b}");
            assert!((b - 134.1).abs() < 0.05, "{b}");
            assert_eq!(p.legend, crate::plot::Legend::UpperRight);
        }
    }

    #[test]
    fn blank_runs_become_spans_of_half_a_sample_either_side() {
        let time: Vec<f64> = (0..10).map(f64::from).collect();
        let mut v = vec![1.0; 10];
        v[3] = f64::NAN;
        v[4] = f64::NAN;
        v[9] = f64::NAN;
        let tracks = [Track {
            y_label: "p [bar]".into(),
            series: vec![("a".into(), v)],
        }];
        // Samples 3-4 blank at 1 s spacing: 2.5 .. 4.5 s; the last one 8.5 .. 9.5 s.
        assert_eq!(blank_spans(&time, &tracks), vec![(2.5, 4.5), (8.5, 9.5)]);
    }

    #[test]
    fn a_histogram_counts_every_finite_value_once() {
        let v: Vec<f64> = vec![0.0, 0.1, 0.2, 0.9, 1.0, f64::NAN];
        // One set spanning 0 .. 1 over 5 bins of its own spread.
        let c = histogram_chart("h", "r [N]", &[("a".into(), v)], 5);
        let s = &c.panels[0].series[0];
        // Bars are 4 corners + a break; heights sum to the 5 finite values.
        let total: f64 = s.points.chunks(5).map(|b| b[2].1).sum();
        assert_eq!(total, 5.0);
        assert_eq!(s.name, "a (5)");
    }
}
