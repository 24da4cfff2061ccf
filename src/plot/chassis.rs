//! The chassis-load figures (docs/model.md §19): the chassis pins' loads over time
//! with the load states shaded, the front frame's force and moment over time, a
//! polar figure per chassis pin (the force vector's tip in the x-z plane), and the
//! cumulative exceedance spectra of the rainflow counts.
//!
//! Units: forces in kN, moments in kN m, time in s. Signs as in
//! [`crate::analysis::chassis`]: reactions are chassis -> implement; the front
//! frame's load is -(O + A + C); moments counter-clockwise in the side view positive.

use crate::analysis::chassis::{CHASSIS_PINS, LoadState, PinSeries, Summary};
use crate::math::Vec2;
use crate::model::PIN_NAMES;
use crate::plot::{Legend, LineChart, Panel, Series, SeriesStyle, color};

/// At most this many points per time-series line: longer logs keep each bucket's
/// minimum and maximum, so peaks survive.
const MAX_POINTS: usize = 4000;

/// At most this many points in a polar figure (every k-th sample).
const MAX_POLAR: usize = 6000;

/// The shading colour of a load state (none for moving).
fn state_color(s: LoadState) -> Option<crate::plot::RGBColor> {
    match s {
        LoadState::Carry => Some(color(2)),
        LoadState::Contact => Some(color(3)),
        LoadState::Rest => Some(color(9)),
        LoadState::Blank => Some(color(7)),
        LoadState::Moving => None,
    }
}

/// (t, v) points, min/max-decimated to about [`MAX_POINTS`].
fn decimated(t: &[f64], v: &[f64], k: f64) -> Vec<(f64, f64)> {
    let n = t.len().min(v.len());
    if n <= MAX_POINTS {
        return (0..n).map(|i| (t[i], v[i] * k)).collect();
    }
    let per = n.div_ceil(MAX_POINTS / 2);
    let mut out = Vec::with_capacity(MAX_POINTS + 2);
    for lo in (0..n).step_by(per) {
        let hi = (lo + per).min(n);
        let fin: Vec<usize> = (lo..hi).filter(|&i| v[i].is_finite()).collect();
        if fin.is_empty() {
            out.push((t[lo], f64::NAN));
            continue;
        }
        let a = *fin
            .iter()
            .min_by(|&&i, &&j| v[i].total_cmp(&v[j]))
            .unwrap_or(&lo);
        let b = *fin
            .iter()
            .max_by(|&&i, &&j| v[i].total_cmp(&v[j]))
            .unwrap_or(&lo);
        let (p, q) = if a <= b { (a, b) } else { (b, a) };
        out.push((t[p], v[p] * k));
        out.push((t[q], v[q] * k));
    }
    out
}

/// Filled rectangles from `lo` to `hi` over each run of `state`, as one series.
fn shading(p: &PinSeries, state: LoadState, lo: f64, hi: f64) -> Option<Series> {
    let c = state_color(state)?;
    let mut pts = Vec::new();
    let mut i = 0;
    let n = p.len();
    while i < n {
        if p.state[i] != state {
            i += 1;
            continue;
        }
        let start = i;
        while i < n && p.state[i] == state {
            i += 1;
        }
        let (t0, t1) = (p.time[start], p.time[i - 1]);
        pts.extend([(t0, lo), (t1, lo), (t1, hi), (t0, hi), (f64::NAN, f64::NAN)]);
    }
    if pts.is_empty() {
        return None;
    }
    Some(
        Series::line(state.name(), pts)
            .with_style(SeriesStyle::Filled)
            .with_color(c),
    )
}

/// The range of finite values, scaled by `k`, with 0 included.
fn span(vs: &[&[f64]], k: f64) -> (f64, f64) {
    let mut r = (0.0f64, 0.0f64);
    for v in vs {
        for x in v.iter().filter(|x| x.is_finite()) {
            r = (r.0.min(x * k), r.1.max(x * k));
        }
    }
    if r.1 <= r.0 { (r.0, r.0 + 1.0) } else { r }
}

/// Shading for every state but moving, spanning `(lo, hi)`.
fn all_shading(p: &PinSeries, (lo, hi): (f64, f64)) -> Vec<Series> {
    LoadState::ALL
        .iter()
        .filter_map(|&s| shading(p, s, lo, hi))
        .collect()
}

/// The figures' title: the log's file name, ", SYNTHETIC" when it is.
pub fn title(file: &str, synthetic: bool) -> String {
    format!("{file}{}", if synthetic { ", SYNTHETIC" } else { "" })
}

/// The chassis pins O, A, C over time: magnitude, x and z (kN), states shaded.
pub fn pins_over_time(p: &PinSeries, title: &str) -> LineChart {
    let mut panels = Vec::new();
    for &k in &CHASSIS_PINS {
        let (x, z, m) = (p.component(k, 0), p.component(k, 1), p.component(k, 2));
        let mut series = all_shading(p, span(&[&x, &z, &m], 1e-3));
        series.push(Series::line("|F|", decimated(&p.time, &m, 1e-3)).with_color(color(0)));
        series.push(Series::line("x", decimated(&p.time, &x, 1e-3)).with_color(color(1)));
        series.push(Series::line("z", decimated(&p.time, &z, 1e-3)).with_color(color(4)));
        let mut panel = Panel::new("time [s]", format!("pin {} [kN]", PIN_NAMES[k]), series);
        panel.legend = Legend::Auto;
        panels.push(panel);
    }
    LineChart::stacked(
        format!("Chassis pins, chassis -> implement: {title}"),
        panels,
    )
    .with_size((1000, 960))
}

/// The front frame's load from the implement over time: force (kN) and moment (kN m).
pub fn front_frame(p: &PinSeries, title: &str) -> LineChart {
    let fx: Vec<f64> = p.front_force.iter().map(|f| f.x).collect();
    let fz: Vec<f64> = p.front_force.iter().map(|f| f.y).collect();
    let mut force = all_shading(p, span(&[&fx, &fz], 1e-3));
    force
        .push(Series::line("fx (+ = forward)", decimated(&p.time, &fx, 1e-3)).with_color(color(0)));
    force.push(Series::line("fz (+ = up)", decimated(&p.time, &fz, 1e-3)).with_color(color(1)));
    let mut my: Vec<&[f64]> = vec![&p.front_my];
    if let Some(v) = &p.axle_my {
        my.push(v);
    }
    let mut moment = all_shading(p, span(&my, 1e-3));
    moment
        .push(Series::line("about O", decimated(&p.time, &p.front_my, 1e-3)).with_color(color(4)));
    if let Some(v) = &p.axle_my {
        moment.push(
            Series::line("about the front axle", decimated(&p.time, v, 1e-3)).with_color(color(5)),
        );
    }
    let mut a = Panel::new("time [s]", "force on the front frame [kN]", force);
    a.legend = Legend::Auto;
    let mut b = Panel::new("time [s]", "moment (+ = lifts the front) [kN m]", moment);
    b.legend = Legend::Auto;
    LineChart::stacked(
        format!("Front frame, load from the implement: {title}"),
        vec![a, b],
    )
    .with_size((1000, 800))
}

/// The force vector's tip of pin `k` (kN) in the x-z plane, one colour per state,
/// with the origin marked: the load's direction and magnitude at a glance.
pub fn polar(p: &PinSeries, k: usize, title: &str) -> LineChart {
    let step = p.len().div_ceil(MAX_POLAR).max(1);
    let mut series = Vec::new();
    for (j, &state) in LoadState::ALL.iter().enumerate() {
        let pts: Vec<(f64, f64)> = (0..p.len())
            .step_by(step)
            .filter(|&i| p.state[i] == state)
            .map(|i| {
                let v: Vec2 = p.reactions[i].named()[k].1 * 1e-3;
                (v.x, v.y)
            })
            .filter(|q| q.0.is_finite() && q.1.is_finite())
            .collect();
        if pts.is_empty() {
            continue;
        }
        let c = state_color(state).unwrap_or(color(0));
        series.push(Series::points(state.name(), pts).with_color(if j == 3 {
            color(0)
        } else {
            c
        }));
    }
    series.push(
        Series::points("origin", vec![(0.0, 0.0)]).with_color(crate::plot::RGBColor(0, 0, 0)),
    );
    let mut panel = Panel::new(
        format!("{} x (+ = forward) [kN]", PIN_NAMES[k]),
        format!("{} z (+ = up) [kN]", PIN_NAMES[k]),
        series,
    );
    panel.equal_aspect = true;
    panel.legend = Legend::Auto;
    LineChart::stacked(
        format!(
            "Pin {} load direction (chassis -> implement): {title}",
            PIN_NAMES[k]
        ),
        vec![panel],
    )
    .with_size((900, 820))
}

/// Cumulative exceedance spectra of the chassis pins' magnitudes and of the front
/// frame's force components: range (kN) against log10 of the cycles exceeding it.
pub fn spectra(s: &Summary, title: &str) -> LineChart {
    let mut pins = Vec::new();
    let mut front = Vec::new();
    for (i, fa) in s.fatigue.iter().enumerate() {
        let pts: Vec<(f64, f64)> = fa
            .spectrum
            .iter()
            .filter(|(_, c)| *c > 0.0)
            .map(|(r, c)| (c.log10(), r * 1e-3))
            .collect();
        let series = Series::line(fa.signal.clone(), pts).with_color(color(i));
        if fa.signal.starts_with("front") {
            front.push(series);
        } else if fa.signal.ends_with("|F|") {
            pins.push(series);
        }
    }
    let mut a = Panel::new(
        "log10 of the cycles exceeding the range [-]",
        "range of |F| [kN]",
        pins,
    );
    a.legend = Legend::Auto;
    let mut b = Panel::new(
        "log10 of the cycles exceeding the range [-]",
        "range of the front-frame force [kN]",
        front,
    );
    b.legend = Legend::Auto;
    LineChart::stacked(format!("Load spectra (rainflow): {title}"), vec![a, b])
        .with_size((1000, 800))
}

/// Renders every chassis figure (pins over time, the front frame, one polar figure
/// per chassis pin, the spectra) into `dir` (PNG and SVG each); returns how many.
pub fn render_all(
    loads: &crate::analysis::chassis::ChassisLoads,
    title: &str,
    dir: &std::path::Path,
) -> anyhow::Result<usize> {
    use crate::plot::render;
    render(
        &pins_over_time(&loads.pins, title),
        &dir.join("chassis-pins"),
    )?;
    render(
        &front_frame(&loads.pins, title),
        &dir.join("chassis-front-frame"),
    )?;
    let mut n = 2;
    for &k in &CHASSIS_PINS {
        let stem = format!("chassis-polar-{}", PIN_NAMES[k]);
        render(&polar(&loads.pins, k, title), &dir.join(stem))?;
        n += 1;
    }
    render(
        &spectra(&loads.summary, title),
        &dir.join("chassis-spectra"),
    )?;
    Ok(n + 1)
}
