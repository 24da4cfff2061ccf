//! Figures: data-driven chart descriptions rendered to PNG and SVG with plotters.
//!
//! A figure is plain data ([`LineChart`], [`HeatMap`]); `render` draws it twice, to a
//! bitmap and to an SVG, both in memory, and writes `<stem>.png` and `<stem>.svg`
//! atomically ([`crate::output::write_atomic`]). Text uses the bundled DejaVu Sans
//! (`assets/fonts/`), so figures are readable on a machine without system fonts: the
//! PNG is drawn by [`backend::Scaled`] at [`PNG_SCALE`]x with its own glyph layout
//! (plotters' ab_glyph path spaces letters unevenly), the SVG names the font. The same input gives the same bytes
//! (no timestamps; PNG encoded by the `png` crate with fixed settings).
//!
//! Units: the chart does not convert anything; put the unit in the axis label
//! (`"boom extension L1ex [m]"`) and scale the data to it (e.g. kN) before plotting.
//!
//! Adding a figure:
//! - a new chart of lines/points: build a [`LineChart`] (one or more stacked
//!   [`Panel`]s; [`LineChart::with_differences`] for a main panel over a difference
//!   panel) in `src/plot/<figure>.rs` (one file per figure kind, taking the stage's
//!   typed result) and call [`render`]`(&chart, stem)`. No drawing code is needed.
//! - a surface over a grid: fill a [`HeatMap`] (NaN = masked) and call [`render`];
//!   the SVG carries the cells as an embedded PNG raster, the axes stay vector.
//! - a new kind of figure: add `src/plot/<kind>.rs` with a data struct that
//!   implements [`Figure`] (one generic `draw` for both backends, returning every
//!   drawing error with `.map_err(drawing)?`, never unwrapping) and call [`render`].
//!
//! Write the data behind a figure as CSV beside it; tests compare that data, never
//! the image bytes.

pub mod backend;
pub mod chassis;
pub mod compare;
pub mod dynamics;
pub mod fleet;
pub mod heatmap;
pub mod lifts;
pub mod line;
pub mod linkage;
pub mod logcheck;
pub mod masses;
pub mod payload;
pub mod pile;
mod png_encode;
pub mod scale;
pub mod sensors;
pub mod timeseries;
pub mod validate;

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use anyhow::anyhow;
use plotters::coord::Shift;
use plotters::prelude::*;
pub use plotters::style::RGBColor;

use crate::output::write_atomic;
pub use png_encode::encode_png;

pub use heatmap::{ColorMap, HeatMap};
pub use line::{Legend, LineChart, Panel, Series, SeriesStyle};

/// Default figure size in logical pixels (width, height); the PNG has
/// [`PNG_SCALE`] device pixels per logical pixel, the SVG is in logical pixels.
pub const SIZE: (u32, u32) = (1000, 640);
/// Device pixels per logical pixel in the PNG (2: a 1000 px figure is 2000 px wide,
/// sharp on high-density screens and in print).
pub const PNG_SCALE: u32 = 2;
/// Font family name the bundled font is registered under.
pub const FONT: &str = "sans-serif";
/// Font sizes in pixels: figure title, panel title and axis descriptions, tick labels.
pub const TITLE_PX: f64 = 26.0;
pub const LABEL_PX: f64 = 19.0;
pub const TICK_PX: f64 = 15.0;
/// Line width of series in pixels.
pub const LINE_PX: u32 = 2;
/// Point (marker) radius in pixels.
pub const POINT_PX: u32 = 3;
/// Series colours in order of use (Tableau 10, colour-blind friendlier than plotters' default).
pub const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];
/// Colour of masked cells (no value) in a heat map.
pub const MASKED: RGBColor = RGBColor(200, 200, 200);
/// Colour of grid lines.
pub const GRID: RGBColor = RGBColor(225, 225, 225);

static FONT_BYTES: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
static FONT_READY: OnceLock<Result<(), String>> = OnceLock::new();

/// Registers the bundled font with plotters (once per process).
pub fn ensure_font() -> anyhow::Result<()> {
    FONT_READY
        .get_or_init(|| {
            plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES).map_err(|_| {
                "the bundled font assets/fonts/DejaVuSans.ttf is not a valid font".to_string()
            })
        })
        .clone()
        .map_err(|e| anyhow!(e))
}

/// The colour of the `i`-th series.
pub fn color(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// Turns any plotters drawing error into an anyhow error.
pub fn drawing<E: std::fmt::Display>(e: E) -> anyhow::Error {
    anyhow!("drawing failed: {e}")
}

/// Draws `title` across the top of `root` and returns the area below it: at
/// [`TITLE_PX`] when it fits 96 % of the width, else smaller down to [`LABEL_PX`],
/// else on two lines broken at the space nearest the middle (each line as large
/// as fits, at least [`TICK_PX`]), so that no title is cut off at the figure's edge.
pub fn titled<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
) -> anyhow::Result<DrawingArea<DB, Shift>> {
    let avail = 0.96 * f64::from(root.dim_in_pixel().0);
    let width = |t: &str| -> anyhow::Result<f64> {
        let (w, _) = root
            .estimate_text_size(t, &TextStyle::from((FONT, TITLE_PX).into_font()))
            .map_err(drawing)?;
        Ok(f64::from(w.max(1)))
    };
    let fit = |t: &str| -> anyhow::Result<f64> { Ok((TITLE_PX * avail / width(t)?).min(TITLE_PX)) };
    let px = fit(title)?;
    let split = title
        .char_indices()
        .filter(|(_, c)| *c == ' ')
        .map(|(i, _)| i)
        .min_by_key(|i| i.abs_diff(title.len() / 2));
    match split {
        Some(i) if px < LABEL_PX => {
            let (a, b) = (title[..i].trim_end(), title[i..].trim_start());
            let px = fit(a)?.min(fit(b)?).max(TICK_PX);
            let top = root.titled(a, (FONT, px)).map_err(drawing)?;
            top.titled(b, (FONT, px)).map_err(drawing)
        }
        _ => root.titled(title, (FONT, px.max(TICK_PX))).map_err(drawing),
    }
}

/// A figure kind: its size and one drawing routine shared by both backends.
pub trait Figure {
    /// Size in pixels (width, height).
    fn size(&self) -> (u32, u32);
    /// Draws everything except rasters, which it returns to be placed by the caller
    /// (painted pixel by pixel on the PNG, embedded as a PNG image in the SVG).
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> anyhow::Result<Vec<Raster>>;
}

/// An RGB8 image placed at pixel `(x, y)` of the figure, `w` x `h` pixels.
#[derive(Debug, Clone)]
pub struct Raster {
    pub x: i32,
    pub y: i32,
    pub w: u32,
    pub h: u32,
    pub rgb: Vec<u8>,
}

/// The bundled font for the PNG backend's own text rendering.
fn font_ref() -> anyhow::Result<ab_glyph::FontRef<'static>> {
    ab_glyph::FontRef::try_from_slice(FONT_BYTES)
        .map_err(|_| anyhow!("the bundled font assets/fonts/DejaVuSans.ttf is not a valid font"))
}

/// Renders `fig` to PNG and SVG in memory and writes `<stem>.png` and `<stem>.svg`
/// atomically. Returns the two paths, PNG first.
pub fn render<F: Figure + Sync>(fig: &F, stem: &Path) -> anyhow::Result<Vec<PathBuf>> {
    ensure_font()?;
    let (png_bytes, svg_text) = render_bytes(fig)?;
    let (png_path, svg_path) = paths(stem);
    write_atomic(&png_path, &png_bytes)?;
    write_atomic(&svg_path, svg_text.as_bytes())?;
    Ok(vec![png_path, svg_path])
}

/// The PNG bytes and SVG text of `fig` (what [`render`] writes), drawn on two
/// threads (rayon): the two drawings share nothing but the figure.
pub fn render_bytes<F: Figure + Sync>(fig: &F) -> anyhow::Result<(Vec<u8>, String)> {
    ensure_font()?;
    let (png, svg) = rayon::join(|| png_of(fig), || svg_of(fig));
    Ok((png?, svg?))
}

/// The figure drawn on a [`PNG_SCALE`] bitmap, its rasters painted in, encoded.
fn png_of<F: Figure>(fig: &F) -> anyhow::Result<Vec<u8>> {
    let size = fig.size();
    let k = PNG_SCALE;
    let device = (size.0 * k, size.1 * k);
    let mut buf = vec![255u8; device.0 as usize * device.1 as usize * 3];
    {
        let root = backend::Scaled::new(&mut buf, size, k, font_ref()?).into_drawing_area();
        root.fill(&WHITE).map_err(drawing)?;
        let rasters = fig.draw(&root)?;
        for r in &rasters {
            for j in 0..r.h {
                for i in 0..r.w {
                    let k = ((j * r.w + i) * 3) as usize;
                    let c = RGBColor(r.rgb[k], r.rgb[k + 1], r.rgb[k + 2]);
                    root.draw_pixel((r.x + i as i32, r.y + j as i32), &c)
                        .map_err(drawing)?;
                }
            }
        }
        root.present().map_err(drawing)?;
    }
    encode_png(&buf, device)
}

/// The figure as SVG text, its rasters embedded as PNG images.
fn svg_of<F: Figure>(fig: &F) -> anyhow::Result<String> {
    let size = fig.size();
    let mut svg = String::new();
    let rasters = {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE).map_err(drawing)?;
        let rasters = fig.draw(&root)?;
        root.present().map_err(drawing)?;
        rasters
    };
    if !rasters.is_empty() {
        let at = svg
            .rfind("</svg>")
            .ok_or_else(|| anyhow!("drawing failed: the SVG has no closing tag"))?;
        let mut images = String::new();
        for r in &rasters {
            let bytes = encode_png(&r.rgb, (r.w, r.h))?;
            images.push_str(&format!(
                "<image x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" preserveAspectRatio=\"none\" \
                 style=\"image-rendering:pixelated\" href=\"data:image/png;base64,{}\"/>\n",
                r.x,
                r.y,
                r.w,
                r.h,
                base64(&bytes)
            ));
        }
        svg.insert_str(at, &images);
    }
    Ok(svg)
}

/// Standard base64 (RFC 4648, with padding), for rasters embedded in SVG.
pub fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            *chunk.get(1).unwrap_or(&0),
            *chunk.get(2).unwrap_or(&0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        s.push(A[(n >> 18) as usize & 63] as char);
        s.push(A[(n >> 12) as usize & 63] as char);
        s.push(if chunk.len() > 1 {
            A[(n >> 6) as usize & 63] as char
        } else {
            '='
        });
        s.push(if chunk.len() > 2 {
            A[n as usize & 63] as char
        } else {
            '='
        });
    }
    s
}

/// `<stem>.png` and `<stem>.svg`.
pub fn paths(stem: &Path) -> (PathBuf, PathBuf) {
    let mut png = stem.as_os_str().to_owned();
    png.push(".png");
    let mut svg = stem.as_os_str().to_owned();
    svg.push(".svg");
    (PathBuf::from(png), PathBuf::from(svg))
}

/// Range of finite values, padded by `pad` of the span on each side; a zero span
/// becomes +-max(1e-9, 5 % of |v|) around the value; no finite value gives 0..1.
pub fn padded_range(values: impl IntoIterator<Item = f64>, pad: f64) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.into_iter().filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > hi {
        return (0.0, 1.0);
    }
    let span = hi - lo;
    if span <= 0.0 {
        let d = (lo.abs() * 0.05).max(1e-9);
        return (lo - d, hi + d);
    }
    (lo - pad * span, hi + pad * span)
}

/// Tick label on an axis spanning `range`: [`tick`], with the round-off of a
/// tick computed as a multiple of its step (-1.11e-16 where the axis crosses
/// zero) shown as 0.
pub fn tick_on(v: f64, range: (f64, f64)) -> String {
    if v.abs() <= 1e-9 * (range.1 - range.0).abs() {
        return "0".into();
    }
    tick(v)
}

/// Tick label: up to 6 significant digits, no trailing zeros, exponent for very
/// large or small magnitudes.
pub fn tick(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return if v.is_finite() {
            "0".into()
        } else {
            format!("{v}")
        };
    }
    let a = v.abs();
    if !(1e-4..1e7).contains(&a) {
        let s = format!("{v:.3e}");
        let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
        let m = if m.contains('.') {
            m.trim_end_matches('0').trim_end_matches('.')
        } else {
            m
        };
        return format!("{m}e{e}");
    }
    let decimals = (5 - a.log10().floor() as i32).clamp(0, 10) as usize;
    let s = format!("{v:.decimals$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" { "0".into() } else { s }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_rfc4648_examples() {
        // RFC 4648 section 10 test vectors.
        assert_eq!(base64(b""), "");
        assert_eq!(base64(b"f"), "Zg==");
        assert_eq!(base64(b"fo"), "Zm8=");
        assert_eq!(base64(b"foo"), "Zm9v");
        assert_eq!(base64(b"foob"), "Zm9vYg==");
        assert_eq!(base64(b"fooba"), "Zm9vYmE=");
        assert_eq!(base64(b"foobar"), "Zm9vYmFy");
    }

    #[test]
    fn a_tick_one_ulp_off_zero_reads_zero_unless_the_axis_is_that_small() {
        assert_eq!(tick_on(-1.11e-16, (-0.5, 0.5)), "0");
        assert_eq!(tick_on(0.25, (-0.5, 0.5)), "0.25");
        // An axis of differences at round-off keeps its tiny ticks.
        assert_eq!(tick_on(2e-13, (-5e-13, 5e-13)), tick(2e-13));
    }

    #[test]
    fn tick_labels_are_short() {
        assert_eq!(tick(0.25), "0.25");
        assert_eq!(tick(120000.0), "120000");
        assert_eq!(tick(-1.5), "-1.5");
        assert_eq!(tick(0.1 + 0.2), "0.3");
        assert_eq!(tick(0.0), "0");
        assert_eq!(tick(-8.000000000000001e-10), "-8e-10");
        assert_eq!(tick(1.25e-9), "1.25e-9");
    }

    #[test]
    fn padded_range_handles_flat_and_empty_data() {
        assert_eq!(padded_range([1.0, 3.0], 0.0), (1.0, 3.0));
        assert_eq!(padded_range([f64::NAN], 0.1), (0.0, 1.0));
        let (lo, hi) = padded_range([2.0, 2.0], 0.1);
        assert!(lo < 2.0 && hi > 2.0);
    }
}
