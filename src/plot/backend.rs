//! The PNG backend: plotters' bitmap backend drawn at an integer scale (2x by
//! default, so a 1000 x 640 figure is a 2000 x 1280 PNG) with its own text
//! rendering.
//!
//! Figures are laid out in logical pixels (the sizes in `plot/mod.rs`); this backend
//! multiplies every coordinate, line width and radius by the scale, and rasterises
//! text at the final resolution. Why its own text: plotters 0.3.7's ab_glyph path
//! (`plotters/src/style/font/ab_glyph.rs`) places each glyph's ink box at the pen
//! position, dropping the glyph's left side bearing, and truncates the pen to whole
//! pixels, so letters crowd or gap by up to two pixels ("SYN THE TIC", "L1 ex"); it
//! also draws text 1.07x larger than the SVG backend writes it. Here a glyph is
//! drawn at its fractional pen position plus kerning, with its outline where the
//! font puts it, and the em is `size / 1.24` px, as plotters' SVG backend writes
//! `font-size`. The anchor baselines match the SVG's `dy` (top: 0.76 em below the
//! anchor; centre: 0.36 em; bottom: 0.24 em above), so PNG and SVG agree.
//!
//! Coordinates: x right, y down, in pixels; rotations as plotters' `FontTransform`.

use ab_glyph::{Font, FontRef, PxScale, ScaleFont, point};
use plotters::prelude::*;
use plotters_backend::text_anchor::{HPos, VPos};
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingErrorKind,
};

/// Ratio of plotters' font size to the em in pixels (what its SVG backend writes).
const SIZE_PER_EM: f64 = 1.24;

/// A bitmap backend drawing logical pixels at `scale` device pixels each.
pub struct Scaled<'a> {
    inner: BitMapBackend<'a>,
    scale: i32,
    font: FontRef<'static>,
}

impl<'a> Scaled<'a> {
    /// Draws into `buf` (RGB8, `size` x `scale` pixels each way) with `font`.
    pub fn new(buf: &'a mut [u8], size: (u32, u32), scale: u32, font: FontRef<'static>) -> Self {
        let device = (size.0 * scale, size.1 * scale);
        Scaled {
            inner: BitMapBackend::with_buffer(buf, device),
            scale: scale as i32,
            font,
        }
    }

    fn up(&self, p: BackendCoord) -> BackendCoord {
        (p.0 * self.scale, p.1 * self.scale)
    }

    fn wide<S: BackendStyle>(&self, style: &S) -> Wide {
        Wide {
            color: style.color(),
            width: style.stroke_width() * self.scale as u32,
        }
    }
}

/// A style with a colour and a (scaled) stroke width.
struct Wide {
    color: BackendColor,
    width: u32,
}

impl BackendStyle for Wide {
    fn color(&self) -> BackendColor {
        self.color
    }
    fn stroke_width(&self) -> u32 {
        self.width
    }
}

/// A line of text laid out along its baseline: glyphs with their pen x (device
/// pixels, from the start of the line) and the total advance.
pub struct Line<'f> {
    font: ab_glyph::PxScaleFont<&'f FontRef<'static>>,
    glyphs: Vec<(ab_glyph::GlyphId, f32)>,
    width: f32,
    em: f32,
}

/// Lays out `text` with an em of `em` pixels: advances plus kerning, no rounding.
pub fn layout<'f>(font: &'f FontRef<'static>, em: f32, text: &str) -> Line<'f> {
    let upem = font.units_per_em().unwrap_or(2048.0);
    let scaled = font.as_scaled(PxScale::from(em * font.height_unscaled() / upem));
    let mut x = 0.0f32;
    let mut prev = None;
    let mut glyphs = Vec::with_capacity(text.len());
    for c in text.chars() {
        let id = scaled.glyph_id(c);
        if let Some(p) = prev {
            x += scaled.kern(p, id);
        }
        glyphs.push((id, x));
        x += scaled.h_advance(id);
        prev = Some(id);
    }
    Line {
        font: scaled,
        glyphs,
        width: x,
        em,
    }
}

impl Line<'_> {
    /// Width in pixels (the sum of advances and kerning).
    pub fn width(&self) -> f32 {
        self.width
    }

    /// Coverage of the line with its pen origin at `(x0, baseline)`: calls
    /// `put(x, y, coverage)` once per pixel (overlapping glyphs add, clamped to 1).
    pub fn raster(&self, x0: f32, baseline: f32, mut put: impl FnMut(i32, i32, f32)) {
        let outlines: Vec<_> = self
            .glyphs
            .iter()
            .filter_map(|&(id, x)| {
                let g = id.with_scale_and_position(self.font.scale(), point(x0 + x, baseline));
                self.font.outline_glyph(g)
            })
            .collect();
        let Some(first) = outlines.first() else {
            return;
        };
        let mut lo = first.px_bounds().min;
        let mut hi = first.px_bounds().max;
        for o in &outlines {
            let b = o.px_bounds();
            lo = point(lo.x.min(b.min.x), lo.y.min(b.min.y));
            hi = point(hi.x.max(b.max.x), hi.y.max(b.max.y));
        }
        let (x_lo, y_lo) = (lo.x.floor() as i32, lo.y.floor() as i32);
        let w = (hi.x.ceil() as i32 - x_lo).max(0) as usize;
        let h = (hi.y.ceil() as i32 - y_lo).max(0) as usize;
        let mut cover = vec![0.0f32; w * h];
        for o in &outlines {
            let b = o.px_bounds();
            let (bx, by) = (b.min.x as i32 - x_lo, b.min.y as i32 - y_lo);
            o.draw(|x, y, c| {
                let (i, j) = (bx + x as i32, by + y as i32);
                if (0..w as i32).contains(&i) && (0..h as i32).contains(&j) {
                    let k = j as usize * w + i as usize;
                    cover[k] = (cover[k] + c).min(1.0);
                }
            });
        }
        for j in 0..h {
            for i in 0..w {
                let c = cover[j * w + i];
                if c > 0.0 {
                    put(x_lo + i as i32, y_lo + j as i32, c);
                }
            }
        }
    }

    /// The baseline's offset below the anchor for a vertical anchor (pixels).
    pub fn baseline(&self, v: VPos) -> f32 {
        match v {
            VPos::Top => 0.76 * self.em,
            VPos::Center => 0.36 * self.em,
            VPos::Bottom => -0.24 * self.em,
        }
    }
}

/// A polyline as the pieces plotters can draw thick: consecutive repeats of a
/// pixel dropped (a zero-length segment has no direction: its joint's vertex is not
/// a number), and the line cut at every joint that turns by more than 90 degrees.
/// plotters mitres every joint of a thick path and caps only the outer side; the
/// inner vertex of a joint that almost reverses (a dense trace, a long log's
/// envelope) lies far off the line and drew spikes across the figure.
fn path_pieces(points: impl Iterator<Item = BackendCoord>) -> Vec<Vec<BackendCoord>> {
    let mut pts: Vec<BackendCoord> = Vec::new();
    for p in points {
        if pts.last() != Some(&p) {
            pts.push(p);
        }
    }
    let mut pieces = Vec::new();
    let mut start = 0;
    for i in 1..pts.len().saturating_sub(1) {
        let (a, b, c) = (pts[i - 1], pts[i], pts[i + 1]);
        let dot = i64::from(b.0 - a.0) * i64::from(c.0 - b.0)
            + i64::from(b.1 - a.1) * i64::from(c.1 - b.1);
        if dot < 0 {
            pieces.push(pts[start..=i].to_vec());
            start = i;
        }
    }
    pieces.push(pts[start..].to_vec());
    pieces
}

impl DrawingBackend for Scaled<'_> {
    type ErrorType = <BitMapBackend<'static> as DrawingBackend>::ErrorType;

    fn get_size(&self) -> (u32, u32) {
        let (w, h) = self.inner.get_size();
        (w / self.scale as u32, h / self.scale as u32)
    }

    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.ensure_prepared()
    }

    fn present(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.present()
    }

    fn draw_pixel(
        &mut self,
        point: BackendCoord,
        color: BackendColor,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        let (x, y) = self.up(point);
        let k = self.scale;
        let style = Wide { color, width: 1 };
        self.inner.draw_rect((x, y), (x + k, y + k), &style, true)
    }

    fn draw_line<S: BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        let wide = self.wide(style);
        let (a, b) = (self.up(from), self.up(to));
        if wide.width > 1 && (a.0 == b.0 || a.1 == b.1) {
            // An axis-parallel line: the exact rectangle of its width, centred.
            let h = (wide.width / 2) as i32;
            let (lo, hi) = ((a.0.min(b.0), a.1.min(b.1)), (a.0.max(b.0), a.1.max(b.1)));
            let (ul, br) = if a.1 == b.1 {
                (
                    (lo.0, lo.1 - h),
                    (hi.0 + self.scale, lo.1 - h + wide.width as i32),
                )
            } else {
                (
                    (lo.0 - h, lo.1),
                    (lo.0 - h + wide.width as i32, hi.1 + self.scale),
                )
            };
            return self.inner.draw_rect(ul, br, &wide, true);
        }
        self.inner.draw_path([a, b], &wide)
    }

    fn draw_rect<S: BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        if fill {
            let k = self.scale;
            let (ul, br) = (self.up(upper_left), self.up(bottom_right));
            return self
                .inner
                .draw_rect(ul, (br.0 + k, br.1 + k), &self.wide(style), true);
        }
        let (x0, y0, x1, y1) = (upper_left.0, upper_left.1, bottom_right.0, bottom_right.1);
        for (a, b) in [
            ((x0, y0), (x1, y0)),
            ((x1, y0), (x1, y1)),
            ((x1, y1), (x0, y1)),
            ((x0, y1), (x0, y0)),
        ] {
            self.draw_line(a, b, style)?;
        }
        Ok(())
    }

    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        let k = self.scale;
        let wide = self.wide(style);
        let points = path_pieces(path.into_iter().map(|p| (p.0 * k, p.1 * k)));
        for piece in points {
            match piece[..] {
                // A thick axis-aligned segment is the rectangle plotters' polygon of
                // it is (butt ends, half the width each side), filled directly: most
                // of a long log's envelope is such segments (a bucket's extent), and
                // the polygon rasteriser was a tenth of a long `payload` run.
                [a, b] if wide.width > 1 && (a.0 == b.0 || a.1 == b.1) => {
                    let h = (wide.width / 2) as i32;
                    let (x, y) = (a.0.min(b.0)..=a.0.max(b.0), a.1.min(b.1)..=a.1.max(b.1));
                    let (dx, dy) = if a.0 == b.0 { (h, 0) } else { (0, h) };
                    let lo = (x.start() - dx, y.start() - dy);
                    let hi = (x.end() + dx, y.end() + dy);
                    self.inner.draw_rect(lo, hi, &wide, true)?;
                }
                _ => self.inner.draw_path(piece, &wide)?,
            }
        }
        Ok(())
    }

    fn draw_circle<S: BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        let wide = self.wide(style);
        let c = self.up(center);
        self.inner
            .draw_circle(c, radius * self.scale as u32, &wide, fill)
    }

    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        let k = self.scale;
        let points: Vec<_> = vert.into_iter().map(|p| (p.0 * k, p.1 * k)).collect();
        let wide = self.wide(style);
        self.inner.fill_polygon(points, &wide)
    }

    fn draw_text<T: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &T,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        let color = style.color();
        if color.alpha == 0.0 {
            return Ok(());
        }
        let em = (style.size() / SIZE_PER_EM) as f32 * self.scale as f32;
        let font = self.font.clone();
        let line = layout(&font, em, text);
        let anchor = style.anchor();
        let x0 = match anchor.h_pos {
            HPos::Left => 0.0,
            HPos::Center => -line.width() / 2.0,
            HPos::Right => -line.width(),
        };
        let trans = style.transform();
        let origin = self.up(pos);
        let mut result = Ok(());
        line.raster(x0, line.baseline(anchor.v_pos), |x, y, c| {
            if result.is_ok() {
                let (dx, dy) = trans.transform(x, y);
                result = self
                    .inner
                    .draw_pixel((origin.0 + dx, origin.1 + dy), color.mix(f64::from(c)));
            }
        });
        result
    }

    fn estimate_text_size<T: BackendTextStyle>(
        &self,
        text: &str,
        style: &T,
    ) -> Result<(u32, u32), DrawingErrorKind<Self::ErrorType>> {
        let em = (style.size() / SIZE_PER_EM) as f32;
        let line = layout(&self.font, em, text);
        Ok((line.width().ceil() as u32, em.ceil() as u32))
    }

    fn blit_bitmap(
        &mut self,
        pos: BackendCoord,
        (iw, ih): (u32, u32),
        src: &[u8],
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        for j in 0..ih {
            for i in 0..iw {
                let k = ((j * iw + i) * 3) as usize;
                let color = BackendColor {
                    alpha: 1.0,
                    rgb: (src[k], src[k + 1], src[k + 2]),
                };
                self.draw_pixel((pos.0 + i as i32, pos.1 + j as i32), color)?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn font() -> FontRef<'static> {
        FontRef::try_from_slice(super::super::FONT_BYTES).expect("bundled font")
    }

    /// Columns of ink (any coverage) of a rasterised line, left to right.
    fn ink_runs(text: &str, em: f32) -> Vec<(i32, i32)> {
        let f = font();
        let line = layout(&f, em, text);
        let mut cols = std::collections::BTreeSet::new();
        line.raster(0.0, em, |x, _, c| {
            if c > 0.2 {
                cols.insert(x);
            }
        });
        let mut runs = Vec::new();
        for x in cols {
            match runs.last_mut() {
                Some((_, end)) if *end + 1 == x => *end = x,
                _ => runs.push((x, x)),
            }
        }
        runs
    }

    #[test]
    fn a_path_loses_its_repeats_and_is_cut_where_it_turns_back() {
        // (0,0) -> (10,0) -> (10,0) repeat -> (10,10): a right angle, one piece;
        // then back down to (10,2): a reversal (180 deg), a new piece from (10,10).
        let p = path_pieces([(0, 0), (10, 0), (10, 0), (10, 10), (10, 2), (20, 2)].into_iter());
        assert_eq!(
            p,
            vec![
                vec![(0, 0), (10, 0), (10, 10)],
                vec![(10, 10), (10, 2), (20, 2)]
            ]
        );
        // Every segment of the input is drawn once: 4 distinct segments in, 4 out.
        assert_eq!(p.iter().map(|q| q.len() - 1).sum::<usize>(), 4);
        assert_eq!(path_pieces([(3, 3)].into_iter()), vec![vec![(3, 3)]]);
    }

    #[test]
    fn the_advance_is_the_fonts_own() {
        // DejaVu Sans: hmtx gives 'H' an advance of 1540 units of 2048 per em; at an em of 2048 px
        // the width of "HH" is exactly twice that (no kerning between H and H).
        let f = font();
        let line = layout(&f, 2048.0, "HH");
        assert!(
            (line.width() - 2.0 * 1540.0).abs() < 0.5,
            "{}",
            line.width()
        );
    }

    #[test]
    fn gaps_between_equal_letters_are_equal() {
        // "IIIIII": six identical stems; with the side bearings kept and the pen at
        // fractional positions every gap is the same to within one pixel.
        // plotters 0.3.7's path drops the bearing and truncates the pen, which makes
        // the gaps uneven ("SYN THE TIC").
        let runs = ink_runs("IIIIII", 31.0);
        assert_eq!(runs.len(), 6, "{runs:?}");
        let gaps: Vec<i32> = runs.windows(2).map(|w| w[1].0 - w[0].1).collect();
        let (lo, hi) = (gaps.iter().min().unwrap(), gaps.iter().max().unwrap());
        assert!(hi - lo <= 1, "gaps {gaps:?}");
        // The I's left side bearing (201 units of 2048) shows as the first ink column.
        let lsb = 201.0 / 2048.0 * 31.0;
        assert!((runs[0].0 as f32 - lsb).abs() <= 1.0, "{runs:?}");
    }
}
