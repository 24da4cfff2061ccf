//! Line and point charts: one or more panels stacked vertically under one title,
//! each with its own axes, series (line, points, dashed, with optional vertical
//! error bars) and legend. Non-finite values break a line into segments.

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use super::{
    FONT, Figure, LABEL_PX, LINE_PX, POINT_PX, Raster, SIZE, TICK_PX, color, drawing, padded_range,
    tick_on,
};

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SeriesStyle {
    #[default]
    Line,
    Points,
    LineWithPoints,
    /// A dashed line (reference lines such as 1:1 or a limit).
    Dashed,
    /// A closed outline filled at 30 % opacity (an area, a band); each run of
    /// finite points is one polygon.
    Filled,
}

/// One named series of (x, y) points.
#[derive(Debug, Clone, Default)]
pub struct Series {
    /// Legend entry; empty = no entry.
    pub name: String,
    pub points: Vec<(f64, f64)>,
    pub style: SeriesStyle,
    /// Half-heights of vertical error bars, one per point (same unit as y).
    pub error_bars: Option<Vec<f64>>,
    /// Colour; `None` = the palette colour of the series' position in its panel.
    pub color: Option<RGBColor>,
    /// Text beside each point (empty = none), e.g. pin names in a geometry plot.
    pub labels: Vec<String>,
}

impl Series {
    /// A solid line.
    pub fn line(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series {
            name: name.into(),
            points,
            ..Default::default()
        }
    }

    /// Markers only.
    pub fn points(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series {
            name: name.into(),
            points,
            style: SeriesStyle::Points,
            ..Default::default()
        }
    }

    /// The same series drawn in `style`.
    pub fn with_style(mut self, style: SeriesStyle) -> Self {
        self.style = style;
        self
    }

    /// The same series with vertical error bars (half-heights, one per point).
    pub fn with_error_bars(mut self, half_heights: Vec<f64>) -> Self {
        self.error_bars = Some(half_heights);
        self
    }

    /// The same series in a fixed colour.
    pub fn with_color(mut self, c: RGBColor) -> Self {
        self.color = Some(c);
        self
    }

    /// The same series with a text label beside each point (in order).
    pub fn with_labels(mut self, labels: Vec<String>) -> Self {
        self.labels = labels;
        self
    }
}

/// Where a panel's legend goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Legend {
    /// Where it covers the fewest data points: a corner, else the middle of a side
    /// (upper right on a tie; see [`auto_corner`]).
    #[default]
    Auto,
    UpperLeft,
    UpperRight,
    LowerLeft,
    LowerRight,
    MiddleRight,
    MiddleLeft,
    UpperMiddle,
    LowerMiddle,
    None,
}

/// One set of axes.
#[derive(Debug, Clone, Default)]
pub struct Panel {
    /// Small title above the panel (optional).
    pub title: Option<String>,
    /// Axis descriptions with units, e.g. `"time t [s]"`.
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    /// Fixed axis ranges; `None` = from the data (padded).
    pub x_range: Option<(f64, f64)>,
    pub y_range: Option<(f64, f64)>,
    pub legend: Legend,
    /// Relative height among the stacked panels (0 counts as 1).
    pub weight: u32,
    /// Same scale on both axes (geometry plots); widens one range to fit.
    pub equal_aspect: bool,
}

impl Panel {
    pub fn new(
        x_label: impl Into<String>,
        y_label: impl Into<String>,
        series: Vec<Series>,
    ) -> Self {
        Panel {
            x_label: x_label.into(),
            y_label: y_label.into(),
            series,
            weight: 1,
            ..Default::default()
        }
    }

    /// The x range the panel will use (fixed, or from its data). Lines run to the
    /// edges; a panel with markers gets 3 % either side, so that a marker (and its
    /// error bar) at the first or last x is drawn whole.
    pub fn x_extent(&self) -> (f64, f64) {
        let markers = self.series.iter().any(|s| {
            matches!(s.style, SeriesStyle::Points | SeriesStyle::LineWithPoints)
                && !s.points.is_empty()
        });
        self.x_range.unwrap_or_else(|| {
            padded_range(
                self.series
                    .iter()
                    .flat_map(|s| s.points.iter().map(|p| p.0)),
                if markers { 0.03 } else { 0.0 },
            )
        })
    }

    fn y_extent(&self) -> (f64, f64) {
        self.y_range.unwrap_or_else(|| {
            let vals = self.series.iter().flat_map(|s| {
                s.points.iter().enumerate().flat_map(move |(i, p)| {
                    let e = s
                        .error_bars
                        .as_ref()
                        .and_then(|e| e.get(i))
                        .copied()
                        .filter(|e| e.is_finite())
                        .unwrap_or(0.0)
                        .abs();
                    [p.1 - e, p.1 + e]
                })
            });
            padded_range(vals, 0.05)
        })
    }
}

/// A figure: a title over one or more panels stacked vertically.
#[derive(Debug, Clone)]
pub struct LineChart {
    pub title: String,
    pub panels: Vec<Panel>,
    /// Pixels (width, height).
    pub size: (u32, u32),
}

impl LineChart {
    /// One panel.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
        series: Vec<Series>,
    ) -> Self {
        LineChart {
            title: title.into(),
            panels: vec![Panel::new(x_label, y_label, series)],
            size: SIZE,
        }
    }

    /// Panels stacked top to bottom.
    pub fn stacked(title: impl Into<String>, panels: Vec<Panel>) -> Self {
        LineChart {
            title: title.into(),
            panels,
            size: SIZE,
        }
    }

    /// A main panel (two thirds of the height) over a panel of differences (one
    /// third), sharing the main panel's x range.
    pub fn with_differences(title: impl Into<String>, mut main: Panel, mut diff: Panel) -> Self {
        main.weight = 2;
        diff.weight = 1;
        let x = main.x_range.or(diff.x_range).unwrap_or_else(|| {
            let (a, b) = main.x_extent();
            let (c, d) = diff.x_extent();
            (a.min(c), b.max(d))
        });
        main.x_range = Some(x);
        diff.x_range = Some(x);
        LineChart {
            title: title.into(),
            panels: vec![main, diff],
            size: (SIZE.0, SIZE.1 + SIZE.1 / 3),
        }
    }

    /// The same chart at another size in pixels.
    pub fn with_size(mut self, size: (u32, u32)) -> Self {
        self.size = size;
        self
    }
}

impl Figure for LineChart {
    fn size(&self) -> (u32, u32) {
        self.size
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> anyhow::Result<Vec<Raster>> {
        let body = super::titled(root, &self.title)?;
        let weights: Vec<u32> = self.panels.iter().map(|p| p.weight.max(1)).collect();
        let total: u32 = weights.iter().sum();
        let (_, h) = body.dim_in_pixel();
        let mut breaks = Vec::new();
        let mut acc = 0;
        for w in weights.iter().take(weights.len().saturating_sub(1)) {
            acc += w;
            breaks.push((f64::from(h) * f64::from(acc) / f64::from(total.max(1))).round() as i32);
        }
        let areas = body.split_by_breakpoints(Vec::<i32>::new(), breaks);
        for (area, panel) in areas.iter().zip(&self.panels) {
            draw_panel(area, panel)?;
        }
        Ok(Vec::new())
    }
}

/// The legend place of a panel that covers the fewest of its data points (lines
/// sampled 8 times per segment, so a line crossing a corner counts): the four
/// corners first (upper right, upper left, lower right, lower left), then the
/// middles of the sides, the first on a tie. The legend box is
/// estimated from its entries (rows of the tick font) and its longest label.
pub fn auto_corner(p: &Panel, x: (f64, f64), y: (f64, f64), plot_px: (f64, f64)) -> Legend {
    let named: Vec<&Series> = p.series.iter().filter(|s| !s.name.is_empty()).collect();
    let longest = named
        .iter()
        .map(|s| s.name.chars().count())
        .max()
        .unwrap_or(0);
    let bw = ((longest as f64 * 0.55 * TICK_PX + 50.0) / plot_px.0.max(1.0)).min(1.0);
    let bh = ((named.len() as f64 * (TICK_PX + 6.0) + 16.0) / plot_px.1.max(1.0)).min(1.0);
    // Points in panel fractions (0..1 each way).
    let mut pts: Vec<(f64, f64)> = Vec::new();
    for s in &p.series {
        let frac = |q: &(f64, f64)| ((q.0 - x.0) / (x.1 - x.0), (q.1 - y.0) / (y.1 - y.0));
        pts.extend(s.points.iter().map(frac));
        if !matches!(s.style, SeriesStyle::Points) {
            for w in s.points.windows(2) {
                let (a, b) = (frac(&w[0]), frac(&w[1]));
                pts.extend((1..8).map(|k| {
                    let t = f64::from(k) / 8.0;
                    (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1))
                }));
            }
        }
    }
    // Where a box of size `b` lies along one axis: 0 = low end, 1 = middle, 2 = high end.
    let span = |at: u8, b: f64| match at {
        0 => (0.0, b),
        1 => (0.5 - 0.5 * b, 0.5 + 0.5 * b),
        _ => (1.0 - b, 1.0),
    };
    let count = |ax: u8, ay: u8| {
        let ((u0, u1), (v0, v1)) = (span(ax, bw), span(ay, bh));
        pts.iter()
            .filter(|(u, v)| (u0..=u1).contains(u) && (v0..=v1).contains(v))
            .count()
    };
    [
        (Legend::UpperRight, 2, 2),
        (Legend::UpperLeft, 0, 2),
        (Legend::LowerRight, 2, 0),
        (Legend::LowerLeft, 0, 0),
        (Legend::MiddleRight, 2, 1),
        (Legend::MiddleLeft, 0, 1),
        (Legend::UpperMiddle, 1, 2),
        (Legend::LowerMiddle, 1, 0),
    ]
    .into_iter()
    .min_by_key(|&(_, ax, ay)| count(ax, ay))
    .map_or(Legend::UpperRight, |c| c.0)
}

const MARGIN: u32 = 14;
const X_AREA: u32 = 56;
const Y_AREA: u32 = 92;

/// The chart of one panel's axes: a (x, y) grid in data units.
type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

fn draw_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &Panel) -> anyhow::Result<()> {
    let ((x0, x1), (y0, y1)) = panel_ranges(area, p);
    let mut builder = ChartBuilder::on(area);
    builder
        .margin(MARGIN)
        .x_label_area_size(X_AREA)
        .y_label_area_size(Y_AREA);
    if let Some(t) = &p.title {
        builder.caption(t, (FONT, LABEL_PX));
    }
    let mut chart = builder
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(drawing)?;
    chart
        .configure_mesh()
        .x_desc(p.x_label.as_str())
        .y_desc(p.y_label.as_str())
        .x_label_formatter(&|v| tick_on(*v, (x0, x1)))
        .y_label_formatter(&|v| tick_on(*v, (y0, y1)))
        .label_style((FONT, TICK_PX))
        .axis_desc_style((FONT, LABEL_PX))
        .bold_line_style(super::GRID)
        .light_line_style(TRANSPARENT)
        .draw()
        .map_err(drawing)?;
    let cap = 0.006 * (x1 - x0);
    let mut labelled = false;
    for (i, s) in p.series.iter().enumerate() {
        labelled |= draw_one(&mut chart, s, s.color.unwrap_or_else(|| color(i)), cap)?;
    }
    draw_labels(&mut chart, p)?;
    if labelled && p.legend != Legend::None {
        draw_legend(&mut chart, p, (x0, x1), (y0, y1))?;
    }
    Ok(())
}

/// The panel's axis ranges; with `equal_aspect`, one widened about its middle so a
/// metre spans as many pixels on both axes.
fn panel_ranges<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &Panel,
) -> ((f64, f64), (f64, f64)) {
    let (x0, x1) = p.x_extent();
    let (y0, y1) = p.y_extent();
    if !p.equal_aspect {
        return ((x0, x1), (y0, y1));
    }
    let (w, h) = area.dim_in_pixel();
    let caption = if p.title.is_some() {
        LABEL_PX as u32 + 10
    } else {
        0
    };
    let wp = f64::from(w.saturating_sub(Y_AREA + 2 * MARGIN).max(1));
    let hp = f64::from(h.saturating_sub(X_AREA + 2 * MARGIN + caption).max(1));
    let s = ((x1 - x0) / wp).max((y1 - y0) / hp);
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    (
        (cx - 0.5 * s * wp, cx + 0.5 * s * wp),
        (cy - 0.5 * s * hp, cy + 0.5 * s * hp),
    )
}

/// The legend symbol of a series.
#[derive(Clone, Copy)]
enum Symbol {
    Line,
    Marker,
    Box,
}

/// Draws one series in colour `c` (error-bar caps `cap` wide, x units); true when
/// it put an entry in the legend.
fn draw_one<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    s: &Series,
    c: RGBColor,
    cap: f64,
) -> anyhow::Result<bool> {
    let line = c.stroke_width(LINE_PX);
    let mut legend_done = s.name.is_empty();
    let mut label = |anno: &mut plotters::chart::SeriesAnno<'_, DB>, symbol: Symbol| {
        if legend_done {
            return;
        }
        legend_done = true;
        let anno = anno.label(s.name.as_str());
        match symbol {
            Symbol::Marker => {
                anno.legend(move |(x, y)| Circle::new((x + 10, y), POINT_PX + 1, c.filled()));
            }
            Symbol::Box => {
                anno.legend(move |(x, y)| {
                    Rectangle::new([(x, y - 6), (x + 20, y + 6)], c.mix(0.3).filled())
                });
            }
            Symbol::Line => {
                anno.legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(LINE_PX))
                });
            }
        }
    };
    let segments = segments(&s.points);
    for seg in &segments {
        let anno = match s.style {
            SeriesStyle::Line | SeriesStyle::LineWithPoints => chart
                .draw_series(LineSeries::new(seg.iter().copied(), line))
                .map_err(drawing)?,
            SeriesStyle::Filled => chart
                .draw_series(std::iter::once(Polygon::new(
                    seg.clone(),
                    c.mix(0.3).filled(),
                )))
                .map_err(drawing)?,
            SeriesStyle::Dashed => chart
                .draw_series(DashedLineSeries::new(seg.iter().copied(), 9, 6, line))
                .map_err(drawing)?,
            SeriesStyle::Points => break,
        };
        let symbol = if s.style == SeriesStyle::Filled {
            Symbol::Box
        } else {
            Symbol::Line
        };
        label(anno, symbol);
    }
    if matches!(s.style, SeriesStyle::Points | SeriesStyle::LineWithPoints) {
        let pts = s
            .points
            .iter()
            .filter(|p| p.0.is_finite() && p.1.is_finite());
        let anno = chart
            .draw_series(pts.map(|&p| Circle::new(p, POINT_PX, c.filled())))
            .map_err(drawing)?;
        let symbol = if s.style == SeriesStyle::Points {
            Symbol::Marker
        } else {
            Symbol::Line
        };
        label(anno, symbol);
    }
    let labelled = legend_done && !s.name.is_empty();
    draw_error_bars(chart, s, c, cap)?;
    Ok(labelled)
}

/// A label's box in pixels: left, top, right, bottom.
type LabelBox = (f64, f64, f64, f64);

fn overlap(a: LabelBox, b: LabelBox) -> f64 {
    let w = (a.2.min(b.2) - a.0.max(b.0)).max(0.0);
    let h = (a.3.min(b.3) - a.1.max(b.1)).max(0.0);
    w * h
}

/// Where each label goes: the offset (pixels, of its top-left corner from its
/// point) of eight places around the point (up-right first) whose box overlaps
/// the boxes already placed and every labelled marker least. `points` are the
/// markers' pixel positions, `widths` each label's estimated width; a label of
/// `TICK_PX` height.
pub fn place_labels(points: &[(f64, f64)], widths: &[f64]) -> Vec<(f64, f64)> {
    let h = TICK_PX;
    let gap = 6.0;
    let r = POINT_PX as f64 + 2.0;
    let markers: Vec<LabelBox> = points
        .iter()
        .map(|&(x, y)| (x - r, y - r, x + r, y + r))
        .collect();
    let mut placed: Vec<LabelBox> = Vec::new();
    let mut out = Vec::with_capacity(points.len());
    for (&(x, y), &w) in points.iter().zip(widths) {
        let candidates = [
            (gap, -gap - h),
            (-gap - w, -gap - h),
            (gap, gap),
            (-gap - w, gap),
            (gap + 2.0, -h / 2.0),
            (-gap - 2.0 - w, -h / 2.0),
            (-w / 2.0, -gap - 2.0 - h),
            (-w / 2.0, gap + 2.0),
        ];
        let mut best = (f64::INFINITY, candidates[0]);
        for (dx, dy) in candidates {
            let b = (x + dx, y + dy, x + dx + w, y + dy + h);
            let cost: f64 = placed.iter().chain(&markers).map(|o| overlap(b, *o)).sum();
            if cost < best.0 {
                best = (cost, (dx, dy));
            }
        }
        let (dx, dy) = best.1;
        placed.push((x + dx, y + dy, x + dx + w, y + dy + h));
        out.push(best.1);
    }
    out
}

/// The text beside each finite labelled point of the panel's series, placed
/// together so that no two labels, and no label and a labelled marker, overlap
/// where one of eight places around each point avoids it ([`place_labels`]).
fn draw_labels<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    p: &Panel,
) -> anyhow::Result<()> {
    let mut items: Vec<((f64, f64), &str, RGBColor)> = Vec::new();
    for (i, s) in p.series.iter().enumerate() {
        let c = s.color.unwrap_or_else(|| color(i));
        items.extend(
            s.points
                .iter()
                .zip(&s.labels)
                .filter(|(p, t)| p.0.is_finite() && p.1.is_finite() && !t.is_empty())
                .map(|(&p, t)| (p, t.as_str(), c)),
        );
    }
    if items.is_empty() {
        return Ok(());
    }
    let px: Vec<(f64, f64)> = items
        .iter()
        .map(|(p, _, _)| {
            let (x, y) = chart.backend_coord(p);
            (f64::from(x), f64::from(y))
        })
        .collect();
    // DejaVu Sans: about 0.6 em per character of these short labels.
    let widths: Vec<f64> = items
        .iter()
        .map(|(_, t, _)| 0.6 * TICK_PX * t.chars().count() as f64)
        .collect();
    let offsets = place_labels(&px, &widths);
    let elems = items.iter().zip(offsets).map(|((p, t, c), (dx, dy))| {
        EmptyElement::at(*p)
            + Text::new(
                t.to_string(),
                (dx.round() as i32, dy.round() as i32),
                (FONT, TICK_PX).into_font().color(c),
            )
    });
    chart.draw_series(elems).map_err(drawing)?;
    Ok(())
}

/// Vertical error bars (half-heights in y units) with caps `cap` wide (x units).
fn draw_error_bars<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    s: &Series,
    c: RGBColor,
    cap: f64,
) -> anyhow::Result<()> {
    let Some(err) = &s.error_bars else {
        return Ok(());
    };
    let bars = s
        .points
        .iter()
        .zip(err)
        .filter(|(p, e)| p.0.is_finite() && p.1.is_finite() && e.is_finite() && **e != 0.0);
    let elems = bars.flat_map(|(&(x, y), e)| {
        let e = e.abs();
        [
            PathElement::new(vec![(x, y - e), (x, y + e)], c.stroke_width(1)),
            PathElement::new(vec![(x - cap, y - e), (x + cap, y - e)], c.stroke_width(1)),
            PathElement::new(vec![(x - cap, y + e), (x + cap, y + e)], c.stroke_width(1)),
        ]
    });
    chart.draw_series(elems).map_err(drawing)?;
    Ok(())
}

/// The legend box, where the panel asks (or where it covers the fewest points).
fn draw_legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    p: &Panel,
    x: (f64, f64),
    y: (f64, f64),
) -> anyhow::Result<()> {
    let legend = match p.legend {
        Legend::Auto => {
            let (w, h) = chart.plotting_area().dim_in_pixel();
            auto_corner(p, x, y, (f64::from(w), f64::from(h)))
        }
        other => other,
    };
    let pos = match legend {
        Legend::UpperLeft => SeriesLabelPosition::UpperLeft,
        Legend::LowerLeft => SeriesLabelPosition::LowerLeft,
        Legend::LowerRight => SeriesLabelPosition::LowerRight,
        Legend::MiddleRight => SeriesLabelPosition::MiddleRight,
        Legend::MiddleLeft => SeriesLabelPosition::MiddleLeft,
        Legend::UpperMiddle => SeriesLabelPosition::UpperMiddle,
        Legend::LowerMiddle => SeriesLabelPosition::LowerMiddle,
        _ => SeriesLabelPosition::UpperRight,
    };
    chart
        .configure_series_labels()
        .position(pos)
        .label_font((FONT, TICK_PX))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .draw()
        .map_err(drawing)?;
    Ok(())
}

/// Splits points into runs of finite values.
fn segments(points: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    let mut cur = Vec::new();
    for &p in points {
        if p.0.is_finite() && p.1.is_finite() {
            cur.push(p);
        } else if !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::{PNG_SCALE, render};

    fn png_size(bytes: &[u8]) -> (u32, u32) {
        let dec = png::Decoder::new(bytes);
        let reader = dec.read_info().expect("a PNG");
        let info = reader.info();
        (info.width, info.height)
    }

    #[test]
    fn a_chart_renders_to_png_and_svg_with_its_size_and_title() {
        let dir = tempfile::tempdir().unwrap();
        let s = vec![
            Series::line(
                "sine",
                (0..50)
                    .map(|i| (f64::from(i) * 0.1, (f64::from(i) * 0.1).sin()))
                    .collect(),
            ),
            Series::points("marks", vec![(0.0, 0.0), (1.0, 0.5), (f64::NAN, 1.0)])
                .with_error_bars(vec![0.1, 0.2, 0.3]),
            Series::line(
                "gap",
                vec![(0.0, 1.0), (1.0, f64::NAN), (2.0, 1.0), (3.0, 0.5)],
            )
            .with_style(SeriesStyle::Dashed),
            Series::line("band", vec![(0.0, 0.0), (1.0, 0.2), (1.0, -0.2)])
                .with_style(SeriesStyle::Filled),
        ];
        let chart = LineChart::new("Test chart <&> one", "time t [s]", "value y [m]", s)
            .with_size((640, 400));
        let files = render(&chart, &dir.path().join("sub/chart")).unwrap();
        assert_eq!(files.len(), 2);
        let png = std::fs::read(&files[0]).unwrap();
        // The PNG is drawn at PNG_SCALE device pixels per logical pixel.
        assert_eq!(png_size(&png), (640 * PNG_SCALE, 400 * PNG_SCALE));
        let svg = std::fs::read_to_string(&files[1]).unwrap();
        assert!(
            svg.contains("Test chart &lt;&amp;&gt; one"),
            "the SVG carries the escaped title"
        );
        assert!(svg.contains("time t [s]"));
    }

    #[test]
    fn two_panels_render_and_share_the_x_range() {
        let main = Panel::new(
            "x [m]",
            "y [N]",
            vec![Series::line("a", vec![(0.0, 1.0), (2.0, 3.0)])],
        );
        let diff = Panel::new(
            "x [m]",
            "difference [N]",
            vec![Series::line("a - b", vec![(0.5, 1e-7), (1.0, -1e-7)])],
        );
        let chart = LineChart::with_differences("Two panels", main, diff);
        assert_eq!(chart.panels[0].x_range, Some((0.0, 2.0)));
        assert_eq!(chart.panels[1].x_range, Some((0.0, 2.0)));
        let (png, svg) = crate::plot::render_bytes(&chart).unwrap();
        assert_eq!(
            png_size(&png),
            (chart.size.0 * PNG_SCALE, chart.size.1 * PNG_SCALE)
        );
        assert!(svg.contains("Two panels") && svg.contains("difference [N]"));
        let (png2, svg2) = crate::plot::render_bytes(&chart).unwrap();
        assert!(png == png2 && svg == svg2, "same input, same bytes");
    }

    #[test]
    fn segments_break_at_non_finite_values() {
        let s = segments(&[
            (0.0, 1.0),
            (1.0, f64::NAN),
            (2.0, 1.0),
            (3.0, 2.0),
            (f64::INFINITY, 0.0),
        ]);
        assert_eq!(s, vec![vec![(0.0, 1.0)], vec![(2.0, 1.0), (3.0, 2.0)]]);
    }

    #[test]
    fn the_automatic_legend_avoids_the_data_and_markers_get_room_at_the_edges() {
        // A rising line fills the lower left and upper right corners: the legend
        // goes to the upper left, the first free corner after upper right.
        let rising = Panel::new(
            "x [m]",
            "y [N]",
            vec![Series::line("rising", vec![(0.0, 0.0), (1.0, 1.0)])],
        );
        let (x, y) = (rising.x_extent(), rising.y_extent());
        assert_eq!(x, (0.0, 1.0), "a line runs to the edges");
        assert_eq!(
            auto_corner(&rising, x, y, (800.0, 400.0)),
            Legend::UpperLeft
        );
        // A falling line leaves the upper right free.
        let falling = Panel::new(
            "x [m]",
            "y [N]",
            vec![Series::line("falling", vec![(0.0, 1.0), (1.0, 0.0)])],
        );
        let (x, y) = (falling.x_extent(), falling.y_extent());
        assert_eq!(
            auto_corner(&falling, x, y, (800.0, 400.0)),
            Legend::UpperRight
        );
        // Markers at x = 0 and 2 get 3 % of the span either side.
        let pts = Panel::new(
            "x [m]",
            "y [N]",
            vec![Series::points("p", vec![(0.0, 1.0), (2.0, 3.0)])],
        );
        let (a, b) = pts.x_extent();
        assert!(
            (a + 0.06).abs() < 1e-12 && (b - 2.06).abs() < 1e-12,
            "{a} {b}"
        );
    }

    #[test]
    fn two_labels_at_nearly_the_same_point_do_not_overlap() {
        // E and S of a drawing 4 px apart with 1-letter labels (9 px wide): the
        // second label leaves the first's place (up-right) for another.
        let pts = [(100.0, 100.0), (104.0, 101.0)];
        let w = [9.0, 9.0];
        let o = place_labels(&pts, &w);
        assert_eq!(o[0], (6.0, -6.0 - TICK_PX));
        let b = |i: usize| {
            let (x, y) = (pts[i].0 + o[i].0, pts[i].1 + o[i].1);
            (x, y, x + w[i], y + TICK_PX)
        };
        assert_eq!(overlap(b(0), b(1)), 0.0, "{o:?}");
    }
}
