//! The embedded font, and the text of the PNG files.
//!
//! The SVG files carry their text as `<text>` elements that the viewer lays out. For the PNG
//! files plotters 0.3.7 rasterises each glyph itself, and it places a glyph's ink at the pen
//! position: it drops the glyph's left side bearing and truncates its top toward zero. In a
//! monospace font a narrow glyph sits in the middle of its advance, so `1.035` came out as
//! `1.` with the point against the `1`, a gap, then `035`, the point a pixel high. It also
//! scales the glyphs to `size` pixels from ascender to descender, where the SVG draws an
//! em of `size / 1.24` pixels.
//!
//! [`PngText`] wraps a bitmap backend and draws the text from the glyph outlines at their
//! own pixel bounds ([`raster`]), with the SVG's em and its baseline rule (top-anchored text
//! has its baseline `0.76 em` below the anchor, centred text `0.5 ex`, bottom-anchored text
//! `0.5 ex` above), so the PNG and the SVG of a figure read alike.

use ab_glyph::{point, Font, FontRef, PxScale, ScaleFont};
use anyhow::bail;
use plotters::style::FontStyle;
use plotters_backend::text_anchor::{HPos, Pos, VPos};
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingBackend, DrawingErrorKind,
};
use std::sync::OnceLock;

/// The font family every figure uses: DejaVu Sans Mono, embedded in the binary (no system
/// font libraries are needed).
pub const FONT: &str = "DejaVu Sans Mono";

static FONT_BYTES: &[u8] = include_bytes!("../assets/DejaVuSansMono.ttf");

/// Register the embedded font with plotters (once per process; later calls are free).
///
/// # Errors
/// If the embedded font cannot be parsed (it always can: this is a build-time asset).
pub fn setup_font() -> anyhow::Result<()> {
    static DONE: OnceLock<bool> = OnceLock::new();
    let ok = *DONE.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES).is_ok()
    });
    if ok && face().is_some() {
        Ok(())
    } else {
        bail!("the embedded font {FONT} could not be parsed")
    }
}

/// The embedded font's outlines, parsed once.
fn face() -> Option<&'static FontRef<'static>> {
    static FACE: OnceLock<Option<FontRef<'static>>> = OnceLock::new();
    FACE.get_or_init(|| FontRef::try_from_slice(FONT_BYTES).ok())
        .as_ref()
}

/// The SVG's em for a plotters font size: the SVG backend writes `font-size: size / 1.24`.
fn em(size: f64) -> f32 {
    (size / 1.24) as f32
}

/// The pixels of `text` in the embedded font at plotters size `size`, relative to the
/// anchor point, as `(x, y, coverage)` with coverage in `(0, 1]`.
///
/// The pen advances by the glyphs' advances and kerning; each glyph's outline is rasterised
/// at its pen position on the baseline, and its pixels are placed at the outline's own pixel
/// bounds (which hold the side bearing and the height above the baseline). The baseline is
/// `0.76 em` below a top anchor, `0.5 ex` below a centre anchor and `0.5 ex` above a bottom
/// anchor, rounded to a whole pixel so that every glyph of a line shares it; the text is
/// left-aligned, centred or right-aligned on the anchor by its advance width.
///
/// `None` if the embedded font cannot be parsed.
pub(crate) fn raster(text: &str, size: f64, anchor: Pos) -> Option<Vec<(i32, i32, f32)>> {
    let font = face()?;
    let em = em(size);
    let upem = font.units_per_em().unwrap_or(2048.0);
    // PxScale is the height from descender to ascender in pixels; the em is upem units.
    let scale = PxScale::from(em * font.height_unscaled() / upem);
    let scaled = font.as_scaled(scale);
    // The top of an `x` above the baseline (ab_glyph keeps the outline's y extent as
    // (top, bottom) in its `min`/`max`: take the larger).
    let x_height = font
        .outline(font.glyph_id('x'))
        .map_or(0.5 * upem, |o| o.bounds.min.y.max(o.bounds.max.y))
        / upem;
    let mut pen = 0.0f32;
    let mut prev = None;
    let mut glyphs = Vec::with_capacity(text.len());
    for c in text.chars() {
        let id = font.glyph_id(c);
        if let Some(p) = prev {
            pen += scaled.kern(p, id);
        }
        glyphs.push((id, pen));
        pen += scaled.h_advance(id);
        prev = Some(id);
    }
    let x0 = match anchor.h_pos {
        HPos::Left => 0.0,
        HPos::Center => -pen / 2.0,
        HPos::Right => -pen,
    };
    let baseline = match anchor.v_pos {
        VPos::Top => 0.76 * em,
        VPos::Center => 0.5 * x_height * em,
        VPos::Bottom => -0.5 * x_height * em,
    }
    .round();
    let mut out = Vec::new();
    for (id, x) in glyphs {
        let glyph = id.with_scale_and_position(scale, point(x0 + x, baseline));
        if let Some(g) = font.outline_glyph(glyph) {
            let b = g.px_bounds();
            let (bx, by) = (b.min.x as i32, b.min.y as i32);
            g.draw(|x, y, c| {
                if c > 0.0 {
                    out.push((bx + x as i32, by + y as i32, c.min(1.0)));
                }
            });
        }
    }
    Some(out)
}

/// A drawing backend that draws text in the embedded font with [`raster`] and everything
/// else with the backend it wraps (plotters' bitmap backend for the PNG files). Text in
/// another font family goes to the wrapped backend unchanged.
pub struct PngText<B>(pub B);

impl<B: DrawingBackend> DrawingBackend for PngText<B> {
    type ErrorType = B::ErrorType;

    fn get_size(&self) -> (u32, u32) {
        self.0.get_size()
    }

    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.ensure_prepared()
    }

    fn present(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.present()
    }

    fn draw_pixel(
        &mut self,
        point: BackendCoord,
        color: BackendColor,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_pixel(point, color)
    }

    fn draw_line<S: BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_line(from, to, style)
    }

    fn draw_rect<S: BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_rect(upper_left, bottom_right, style, fill)
    }

    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_path(path, style)
    }

    fn draw_circle<S: BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_circle(center, radius, style, fill)
    }

    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.fill_polygon(vert, style)
    }

    fn blit_bitmap(
        &mut self,
        pos: BackendCoord,
        (iw, ih): (u32, u32),
        src: &[u8],
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.blit_bitmap(pos, (iw, ih), src)
    }

    fn draw_text<S: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &S,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        let color = style.color();
        if color.alpha == 0.0 {
            return Ok(());
        }
        let pixels = match raster(text, style.size(), style.anchor()) {
            Some(p) if style.family().as_str() == FONT => p,
            _ => return self.0.draw_text(text, style, pos),
        };
        let trans = style.transform();
        let (w, h) = self.get_size();
        for (x, y, c) in pixels {
            // Rotated text (the y-axis labels) turns about the anchor, as in the SVG.
            let (x, y) = trans.transform(x, y);
            let (x, y) = (pos.0 + x, pos.1 + y);
            if x >= 0 && y >= 0 && (x as u32) < w && (y as u32) < h {
                let c = BackendColor {
                    alpha: color.alpha * f64::from(c),
                    rgb: color.rgb,
                };
                self.0.draw_pixel((x, y), c)?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use plotters::prelude::*;

    /// The columns and rows that hold ink in an RGB buffer of width `w` (white background).
    fn ink(buf: &[u8], w: usize) -> Vec<(usize, usize)> {
        buf.chunks(3)
            .enumerate()
            .filter(|(_, p)| p.iter().any(|&v| v < 160))
            .map(|(i, _)| (i % w, i / w))
            .collect()
    }

    /// The glyphs of a rendered line as runs of inked columns: (first, last, bottom row).
    fn glyph_boxes(ink: &[(usize, usize)], w: usize) -> Vec<(usize, usize, usize)> {
        let mut boxes: Vec<(usize, usize, usize)> = Vec::new();
        for x in 0..w {
            let bottom = ink.iter().filter(|p| p.0 == x).map(|p| p.1).max();
            match (bottom, boxes.last_mut()) {
                (Some(b), Some(last)) if last.1 + 1 == x => {
                    last.1 = x;
                    last.2 = last.2.max(b);
                }
                (Some(b), _) => boxes.push((x, x, b)),
                (None, _) => {}
            }
        }
        boxes
    }

    /// Render `text` at font size 48 into a white 300 x 80 bitmap, anchored at its left
    /// centre, through `PngText` (`fixed`) or through plotters' own text drawing.
    fn render(text: &str, fixed: bool) -> Vec<u8> {
        setup_font().unwrap();
        let (w, h) = (300u32, 80u32);
        let mut buf = vec![255u8; (w * h * 3) as usize];
        {
            let style =
                TextStyle::from((FONT, 48).into_font()).pos(Pos::new(HPos::Left, VPos::Center));
            let bitmap = BitMapBackend::with_buffer(&mut buf, (w, h));
            if fixed {
                let root = PngText(bitmap).into_drawing_area();
                root.draw(&Text::new(text, (10, 40), style)).unwrap();
                root.present().unwrap();
            } else {
                let root = bitmap.into_drawing_area();
                root.draw(&Text::new(text, (10, 40), style)).unwrap();
                root.present().unwrap();
            }
        }
        buf
    }

    /// In `1.0` the point sits in the middle of its cell between the `1` and the `0` (the
    /// gaps either side agree to 2 px) and on their baseline (bottoms agree to 1 px).
    fn point_sits_right(buf: &[u8]) -> Result<(), String> {
        let boxes = glyph_boxes(&ink(buf, 300), 300);
        let [one, dot, zero] = boxes[..] else {
            return Err(format!("three glyphs expected, got {boxes:?}"));
        };
        let (left, right) = (dot.0 - one.1, zero.0 - dot.1);
        if left.abs_diff(right) > 2 {
            return Err(format!("gaps beside the point {left} and {right} px"));
        }
        if dot.2.abs_diff(one.2) > 1 || zero.2.abs_diff(one.2) > 1 {
            return Err(format!("bottoms {} {} {}", one.2, dot.2, zero.2));
        }
        Ok(())
    }

    #[test]
    fn the_decimal_point_sits_on_the_baseline_between_the_digits() {
        point_sits_right(&render("1.0", true)).unwrap();
        // What PngText replaces: plotters 0.3.7 puts the point's ink at its pen position
        // (if this starts to pass, plotters has fixed it and PngText can go).
        assert!(point_sits_right(&render("1.0", false)).is_err());
    }

    #[test]
    fn raster_anchors_like_the_svg() {
        let em = em(48.0);
        let bottom = |v| {
            let px = raster("x", 48.0, Pos::new(HPos::Left, v)).unwrap();
            px.iter().map(|p| p.1).max().unwrap()
        };
        let top = |h| {
            let px = raster("x", 48.0, Pos::new(h, VPos::Top)).unwrap();
            (
                px.iter().map(|p| p.0).min().unwrap(),
                px.iter().map(|p| p.0).max().unwrap(),
            )
        };
        // The baseline (the bottom of an `x`) is 0.76 em below a top anchor, half an
        // x-height below a centre anchor and as far above a bottom anchor.
        assert_eq!(bottom(VPos::Top), (0.76 * em).round() as i32 - 1);
        let centre = bottom(VPos::Center) + 1;
        let low = bottom(VPos::Bottom) + 1;
        assert!(
            centre > 0 && low < 0 && (centre + low).abs() <= 1,
            "{centre} {low}"
        );
        // Centred text straddles the anchor; right-aligned text ends at it.
        let (l, r) = top(HPos::Center);
        assert!(l < 0 && r > 0 && (l + r).abs() <= 2, "{l} {r}");
        assert!(top(HPos::Right).1 < 0);
    }
}
