//! The PNG backend: plotters' bitmap backend with the text laid out here.
//!
//! plotters' `ab_glyph` text places each glyph's rasterised outline at the pen position
//! without the glyph's left side bearing, so letters with a wide bearing (B, D, P …) sit
//! too far left and words come out as "AB TF". Here every glyph is positioned at the pen
//! with `ab_glyph` (advance plus kerning, as plotters measures), so its outline lands where
//! the font puts it. The vertical placement, the anchors and the rotations are plotters'
//! own, so a PNG keeps the layout its SVG twin has. Everything else is delegated.

use std::sync::OnceLock;

use ab_glyph::{Font, FontRef, ScaleFont, point};
use plotters::prelude::BitMapBackend;
use plotters_backend::text_anchor::{HPos, VPos};
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingBackend, DrawingErrorKind,
};

use crate::font::FONT_BYTES;

/// The embedded font, parsed once.
fn font() -> &'static FontRef<'static> {
    static FONT: OnceLock<FontRef<'static>> = OnceLock::new();
    FONT.get_or_init(|| FontRef::try_from_slice(FONT_BYTES).expect("the embedded font parses"))
}

/// Pen positions of `text` at `size` pixels and the advance of the whole line.
fn pen_positions(text: &str, size: f32) -> (Vec<(ab_glyph::GlyphId, f32)>, f32) {
    let scaled = font().as_scaled(size);
    let (mut x, mut prev) = (0f32, None);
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
    (glyphs, x)
}

/// The box plotters gives a line of text at `size`: its advance wide, `size / 1.24` high.
fn layout(text: &str, size: f64) -> (i32, i32) {
    (pen_positions(text, size as f32).1 as i32, (size / 1.24) as i32)
}

/// [`BitMapBackend`] with correctly spaced text (see the module docs).
pub(crate) struct PngBackend<'a>(pub(crate) BitMapBackend<'a>);

type Failure<'a> = DrawingErrorKind<<BitMapBackend<'a> as DrawingBackend>::ErrorType>;

impl<'a> DrawingBackend for PngBackend<'a> {
    type ErrorType = <BitMapBackend<'a> as DrawingBackend>::ErrorType;

    fn get_size(&self) -> (u32, u32) {
        self.0.get_size()
    }

    fn ensure_prepared(&mut self) -> Result<(), Failure<'a>> {
        self.0.ensure_prepared()
    }

    fn present(&mut self) -> Result<(), Failure<'a>> {
        self.0.present()
    }

    fn draw_pixel(&mut self, point: BackendCoord, color: BackendColor) -> Result<(), Failure<'a>> {
        self.0.draw_pixel(point, color)
    }

    fn draw_line<S: BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result<(), Failure<'a>> {
        self.0.draw_line(from, to, style)
    }

    fn draw_rect<S: BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), Failure<'a>> {
        self.0.draw_rect(upper_left, bottom_right, style, fill)
    }

    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), Failure<'a>> {
        self.0.draw_path(path, style)
    }

    fn draw_circle<S: BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), Failure<'a>> {
        self.0.draw_circle(center, radius, style, fill)
    }

    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> Result<(), Failure<'a>> {
        self.0.fill_polygon(vert, style)
    }

    fn blit_bitmap(
        &mut self,
        pos: BackendCoord,
        size: (u32, u32),
        src: &[u8],
    ) -> Result<(), Failure<'a>> {
        self.0.blit_bitmap(pos, size, src)
    }

    fn estimate_text_size<S: BackendTextStyle>(
        &self,
        text: &str,
        style: &S,
    ) -> Result<(u32, u32), Failure<'a>> {
        let (w, h) = layout(text, style.size());
        Ok((w.max(0) as u32, h.max(0) as u32))
    }

    fn draw_text<S: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &S,
        pos: BackendCoord,
    ) -> Result<(), Failure<'a>> {
        let color = style.color();
        if color.alpha == 0.0 {
            return Ok(());
        }
        let size = style.size();
        let (width, height) = layout(text, size);
        let dx = match style.anchor().h_pos {
            HPos::Left => 0,
            HPos::Right => -width,
            HPos::Center => -width / 2,
        };
        let dy = match style.anchor().v_pos {
            VPos::Top => 0,
            VPos::Center => -height / 2,
            VPos::Bottom => -height,
        };
        let trans = style.transform();
        let (w, h) = self.get_size();
        // plotters puts the glyph tops at `size / 2` below the box top plus the outline's
        // own offset from the baseline; kept, so rows of labels line up as before.
        let (glyphs, _) = pen_positions(text, size as f32);
        let scaled = font().as_scaled(size as f32);
        for (id, x) in glyphs {
            let glyph = id.with_scale_and_position(scaled.scale(), point(x, 0.0));
            let Some(outline) = font().outline_glyph(glyph) else { continue };
            let bounds = outline.px_bounds();
            let (left, top) = (bounds.min.x as i32, (size as f32 / 2.0 + bounds.min.y) as i32);
            let mut coverage = Vec::new();
            outline.draw(|gx, gy, c| coverage.push((gx as i32, gy as i32, c)));
            for (gx, gy, c) in coverage {
                let (tx, ty) = trans.transform(left + gx + dx, top + gy + dy);
                let (px, py) = (pos.0 + tx, pos.1 + ty);
                if px >= 0 && px < w as i32 && py >= 0 && py < h as i32 {
                    let alpha = color.alpha * f64::from(c.clamp(0.0, 1.0));
                    self.0.draw_pixel((px, py), BackendColor { alpha, rgb: color.rgb })?;
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use plotters::prelude::*;

    /// Ink columns of `text` drawn alone at the left edge of a white strip.
    fn ink_columns(text: &str, size: f64) -> Vec<bool> {
        let (w, h) = (400u32, 60u32);
        let mut pixels = vec![255u8; (w * h * 3) as usize];
        {
            let root =
                PngBackend(BitMapBackend::with_buffer(&mut pixels, (w, h))).into_drawing_area();
            let style = crate::font::font(size).color(&BLACK);
            root.draw_text(text, &style, (10, 10)).unwrap();
            root.present().unwrap();
        }
        (0..w as usize)
            .map(|x| (0..h as usize).any(|y| pixels[(y * w as usize + x) * 3] < 128))
            .collect()
    }

    /// The first ink column of each run of ink (letters apart from each other).
    fn run_starts(cols: &[bool]) -> Vec<usize> {
        (0..cols.len()).filter(|&x| cols[x] && (x == 0 || !cols[x - 1])).collect()
    }

    /// Each letter's ink starts where the font's metrics put it: the pen (advances and
    /// kerning) plus the letter's left side bearing. plotters' own bitmap text drops the
    /// bearing, which puts "B" ~4 px early at 40 px and spaces "ABTF" as "AB TF".
    #[test]
    fn letters_start_at_pen_plus_bearing() {
        let size = 40.0f32;
        let scaled = font().as_scaled(size);
        let text = "B T D P";
        let (mut pen, mut prev, mut want) = (10.0f32, None, Vec::new());
        for c in text.chars() {
            let id = font().glyph_id(c);
            if let Some(p) = prev {
                pen += scaled.kern(p, id);
            }
            if c != ' ' {
                want.push(pen + scaled.h_side_bearing(id));
            }
            pen += scaled.h_advance(id);
            prev = Some(id);
        }
        let got = run_starts(&ink_columns(text, f64::from(size)));
        assert_eq!(got.len(), want.len(), "{got:?}");
        for (g, w) in got.iter().zip(&want) {
            // Antialiasing may light the column before the outline's start.
            assert!((*g as f32 - w).abs() <= 1.0, "ink at {g}, metrics say {w}: {got:?} {want:?}");
        }
        // The bearing matters at this size: B's is several pixels.
        assert!(scaled.h_side_bearing(font().glyph_id('B')) > 3.0);
    }

    /// Sizes are what plotters reports for the same text (anchors therefore place it alike).
    #[test]
    fn the_layout_box_is_plotters_own() {
        let style = crate::font::font(24.0);
        for text in ["θ = 30°", "ABTF", "|Δ| × 8"] {
            let ((x0, y0), (x1, y1)) = style.layout_box(text).unwrap();
            assert_eq!(layout(text, 24.0), (x1 - x0, y1 - y0), "{text}");
        }
    }
}
