//! Heat maps: values on a regular grid drawn as coloured cells with a colour bar.
//! Non-finite values (NaN) are masked (grey) and noted under the colour bar. The
//! cells are a raster (pixels of the plotting area, nearest grid point), embedded
//! as a PNG image in the SVG; axes, labels and colour bar stay vector.

use anyhow::bail;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::{
    FONT, Figure, LABEL_PX, MASKED, Raster, SIZE, TICK_PX, drawing, padded_range, tick_on,
};

/// Colour scale.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ColorMap {
    /// Perceptually uniform, dark blue to yellow (values).
    #[default]
    Viridis,
    /// Blue - white - red, centred on zero (differences).
    Diverging,
}

const VIRIDIS: [(u8, u8, u8); 9] = [
    (68, 1, 84),
    (71, 44, 122),
    (59, 81, 139),
    (44, 113, 142),
    (33, 144, 141),
    (39, 173, 129),
    (92, 200, 99),
    (170, 220, 50),
    (253, 231, 37),
];
const DIVERGING: [(u8, u8, u8); 7] = [
    (33, 102, 172),
    (103, 169, 207),
    (209, 229, 240),
    (247, 247, 247),
    (253, 219, 199),
    (239, 138, 98),
    (178, 24, 43),
];

impl ColorMap {
    /// Colour at `u` in 0..=1 (clamped).
    pub fn at(self, u: f64) -> RGBColor {
        let lut: &[(u8, u8, u8)] = match self {
            ColorMap::Viridis => &VIRIDIS,
            ColorMap::Diverging => &DIVERGING,
        };
        let u = if u.is_finite() {
            u.clamp(0.0, 1.0)
        } else {
            0.0
        };
        let f = u * (lut.len() - 1) as f64;
        let i = (f.floor() as usize).min(lut.len() - 2);
        let t = f - i as f64;
        let mix = |a: u8, b: u8| (f64::from(a) + t * (f64::from(b) - f64::from(a))).round() as u8;
        let (a, b) = (lut[i], lut[i + 1]);
        RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
    }
}

/// Values on an `nx` x `ny` grid of evenly spaced points from `x_range.0` to
/// `x_range.1` (and likewise y); `values[iy * nx + ix]`. NaN = masked.
#[derive(Debug, Clone)]
pub struct HeatMap {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    /// Colour-bar description with unit, e.g. `"bucket angle [deg]"`.
    pub z_label: String,
    pub x_range: (f64, f64),
    pub y_range: (f64, f64),
    pub nx: usize,
    pub ny: usize,
    pub values: Vec<f64>,
    /// Colour-bar range; `None` = the finite values' range (symmetric about 0 for `Diverging`).
    pub z_range: Option<(f64, f64)>,
    pub colormap: ColorMap,
    /// What the grey cells mean, shown under the colour bar when any cell is masked.
    pub mask_label: String,
    pub size: (u32, u32),
}

impl HeatMap {
    /// A heat map with the default colour map, size and mask label ("masked").
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
        z_label: impl Into<String>,
        x_range: (f64, f64),
        y_range: (f64, f64),
        (nx, ny): (usize, usize),
        values: Vec<f64>,
    ) -> Self {
        HeatMap {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            z_label: z_label.into(),
            x_range,
            y_range,
            nx,
            ny,
            values,
            z_range: None,
            colormap: ColorMap::Viridis,
            mask_label: "masked".into(),
            size: SIZE,
        }
    }

    /// The colour-bar range used.
    pub fn z_extent(&self) -> (f64, f64) {
        if let Some(r) = self.z_range {
            return r;
        }
        match self.colormap {
            ColorMap::Viridis => padded_range(self.values.iter().copied(), 0.0),
            ColorMap::Diverging => {
                let m = self
                    .values
                    .iter()
                    .filter(|v| v.is_finite())
                    .fold(0.0f64, |m, v| m.max(v.abs()));
                let m = if m > 0.0 { m } else { 1.0 };
                (-m, m)
            }
        }
    }

    fn step(range: (f64, f64), n: usize) -> f64 {
        if n > 1 {
            (range.1 - range.0) / (n - 1) as f64
        } else {
            1.0
        }
    }

    /// The axis extent: grid range widened by half a cell on each side.
    fn extent(range: (f64, f64), n: usize) -> (f64, f64) {
        let d = if n > 1 {
            Self::step(range, n)
        } else {
            (range.1 - range.0).abs().max(1.0)
        };
        (range.0 - 0.5 * d, range.1 + 0.5 * d)
    }
}

impl Figure for HeatMap {
    fn size(&self) -> (u32, u32) {
        self.size
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> anyhow::Result<Vec<Raster>> {
        if self.nx == 0 || self.ny == 0 || self.values.len() != self.nx * self.ny {
            bail!(
                "heat map '{}': {} values for a {} x {} grid",
                self.title,
                self.values.len(),
                self.nx,
                self.ny
            );
        }
        let body = super::titled(root, &self.title)?;
        let (w, _) = body.dim_in_pixel();
        let (main, bar) = body.split_horizontally(w.saturating_sub(170));
        let (x0, x1) = Self::extent(self.x_range, self.nx);
        let (y0, y1) = Self::extent(self.y_range, self.ny);
        let mut chart = ChartBuilder::on(&main)
            .margin(14)
            .x_label_area_size(56)
            .y_label_area_size(92)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(drawing)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(self.x_label.as_str())
            .y_desc(self.y_label.as_str())
            .x_label_formatter(&|v| tick_on(*v, (x0, x1)))
            .y_label_formatter(&|v| tick_on(*v, (y0, y1)))
            .label_style((FONT, TICK_PX))
            .axis_desc_style((FONT, LABEL_PX))
            .draw()
            .map_err(drawing)?;

        let (z0, z1) = self.z_extent();
        let zspan = if z1 > z0 { z1 - z0 } else { 1.0 };
        let (px, py) = chart.plotting_area().get_pixel_range();
        // Leave the axis lines (left and bottom pixel rows) visible.
        let (left, top) = (px.start + 1, py.start);
        let (rw, rh) = (
            (px.end - left).max(1) as u32,
            (py.end - 1 - top).max(1) as u32,
        );
        let (dx, dy) = (
            Self::step(self.x_range, self.nx),
            Self::step(self.y_range, self.ny),
        );
        let mut rgb = Vec::with_capacity((rw * rh * 3) as usize);
        let mut masked = false;
        for j in 0..rh {
            let y = y1 - (f64::from(j) + 0.5) / f64::from(rh) * (y1 - y0);
            let iy = if self.ny > 1 {
                ((y - self.y_range.0) / dy)
                    .round()
                    .clamp(0.0, (self.ny - 1) as f64) as usize
            } else {
                0
            };
            for i in 0..rw {
                let x = x0 + (f64::from(i) + 0.5) / f64::from(rw) * (x1 - x0);
                let ix = if self.nx > 1 {
                    ((x - self.x_range.0) / dx)
                        .round()
                        .clamp(0.0, (self.nx - 1) as f64) as usize
                } else {
                    0
                };
                let v = self.values[iy * self.nx + ix];
                let c = if v.is_finite() {
                    self.colormap.at((v - z0) / zspan)
                } else {
                    masked = true;
                    MASKED
                };
                rgb.extend_from_slice(&[c.0, c.1, c.2]);
            }
        }
        draw_colorbar(&bar, self, (z0, z1), masked)?;
        Ok(vec![Raster {
            x: left,
            y: top,
            w: rw,
            h: rh,
            rgb,
        }])
    }
}

fn draw_colorbar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    map: &HeatMap,
    (z0, z1): (f64, f64),
    masked: bool,
) -> anyhow::Result<()> {
    let (_, h) = area.dim_in_pixel();
    let (top, bottom) = area.split_vertically(h.saturating_sub(46));
    let mut bar = ChartBuilder::on(&top)
        .margin_top(14)
        .margin_bottom(70)
        .margin_left(6)
        .margin_right(4)
        .right_y_label_area_size(92)
        .build_cartesian_2d(0.0f64..1.0, z0..z1)
        .map_err(drawing)?;
    bar.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc(map.z_label.as_str())
        .y_label_formatter(&|v| tick_on(*v, (z0, z1)))
        .label_style((FONT, TICK_PX))
        .axis_desc_style((FONT, LABEL_PX))
        .draw()
        .map_err(drawing)?;
    let steps = 128;
    let dz = (z1 - z0) / f64::from(steps);
    bar.draw_series((0..steps).map(|k| {
        let a = z0 + f64::from(k) * dz;
        let c = map.colormap.at((f64::from(k) + 0.5) / f64::from(steps));
        Rectangle::new([(0.0, a), (1.0, a + dz)], c.filled())
    }))
    .map_err(drawing)?;
    if masked {
        bottom
            .draw(&Rectangle::new([(8, 4), (26, 22)], MASKED.filled()))
            .map_err(drawing)?;
        bottom
            .draw(&Rectangle::new(
                [(8, 4), (26, 22)],
                BLACK.mix(0.4).stroke_width(1),
            ))
            .map_err(drawing)?;
        bottom
            .draw(&Text::new(map.mask_label.clone(), (32, 6), (FONT, TICK_PX)))
            .map_err(drawing)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::render;

    #[test]
    fn a_masked_surface_renders_with_an_embedded_raster() {
        let (nx, ny) = (30, 20);
        let values: Vec<f64> = (0..nx * ny)
            .map(|k| {
                let (ix, iy) = (k % nx, k / nx);
                if ix + iy > 40 {
                    f64::NAN
                } else {
                    (ix as f64) - 0.5 * iy as f64
                }
            })
            .collect();
        let mut map = HeatMap::new(
            "Surface test",
            "L1ex [m]",
            "L2ex [m]",
            "angle [deg]",
            (0.0, 0.8),
            (0.0, 0.6),
            (nx, ny),
            values,
        );
        map.mask_label = "unreachable".into();
        map.size = (800, 500);
        let dir = tempfile::tempdir().unwrap();
        let files = render(&map, &dir.path().join("surface")).unwrap();
        let png = std::fs::read(&files[0]).unwrap();
        let info = png::Decoder::new(png.as_slice())
            .read_info()
            .unwrap()
            .info()
            .clone();
        // The PNG is drawn at PNG_SCALE device pixels per logical pixel.
        let k = crate::plot::PNG_SCALE;
        assert_eq!((info.width, info.height), (800 * k, 500 * k));
        let svg = std::fs::read_to_string(&files[1]).unwrap();
        assert!(
            svg.contains("Surface test")
                && svg.contains("unreachable")
                && svg.contains("angle [deg]")
        );
        assert!(
            svg.contains("href=\"data:image/png;base64,iVBORw0KGgo"),
            "the cells are an embedded PNG"
        );
        // The embedded raster decodes as a PNG of the size the <image> element gives.
        let start = svg.find("base64,").unwrap() + 7;
        let end = start + svg[start..].find('"').unwrap();
        let bytes = unbase64(&svg[start..end]);
        let img = png::Decoder::new(bytes.as_slice())
            .read_info()
            .unwrap()
            .info()
            .clone();
        let tag = &svg[svg.find("<image").unwrap()..start];
        let size = format!("width=\"{}\" height=\"{}\"", img.width, img.height);
        assert!(tag.contains(&size), "{tag}");
    }

    fn unbase64(s: &str) -> Vec<u8> {
        let val = |c: u8| match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' => 62,
            _ => 63,
        };
        let mut out = Vec::new();
        for chunk in s.as_bytes().chunks(4) {
            let pad = chunk.iter().filter(|&&c| c == b'=').count();
            let n = chunk.iter().fold(0u32, |n, &c| {
                (n << 6) | u32::from(if c == b'=' { 0 } else { val(c) })
            });
            let b = [(n >> 16) as u8, (n >> 8) as u8, n as u8];
            out.extend_from_slice(&b[..3 - pad]);
        }
        out
    }

    #[test]
    fn a_wrong_value_count_is_an_error() {
        let map = HeatMap::new(
            "t",
            "x",
            "y",
            "z",
            (0.0, 1.0),
            (0.0, 1.0),
            (3, 3),
            vec![0.0; 8],
        );
        let err = crate::plot::render_bytes(&map).unwrap_err().to_string();
        assert!(err.contains("8 values for a 3 x 3 grid"), "{err}");
    }

    #[test]
    fn colour_maps_span_their_tables() {
        assert_eq!(ColorMap::Viridis.at(0.0), RGBColor(68, 1, 84));
        assert_eq!(ColorMap::Viridis.at(1.0), RGBColor(253, 231, 37));
        assert_eq!(ColorMap::Diverging.at(0.5), RGBColor(247, 247, 247));
    }
}
