//! Text for the PNG figures, laid out glyph by glyph at sub-pixel positions.
//!
//! plotters' bitmap text (its `ab_glyph` font data) rasterizes each glyph into its own pixel
//! box and places that box at the pen position truncated to whole pixels, without the
//! glyph's left side bearing: a glyph with a wide bearing ("m", "i") lands up to a pixel to
//! the left and the gap after it opens ("es-sosm c", "opti mal", "invali d"). The SVG figures
//! are not affected (the viewer lays the text out). [`GlyphText`] wraps a backend and draws
//! text the way a text renderer does: each glyph outlined at pen + kerning, at its fractional
//! position, so its bearing is kept; everything else goes to the wrapped backend.

use std::sync::OnceLock;

use ab_glyph::{point, Font, FontRef, PxScale, ScaleFont};
use plotters_backend::text_anchor::{HPos, VPos};
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingBackend, DrawingErrorKind,
};

/// The embedded font (DejaVu Sans, `assets/DejaVuSans.ttf`, Bitstream Vera licence): the
/// glyphs of the PNG figures, and the font the plot module registers as "sans-serif".
pub(crate) const FONT: &[u8] = include_bytes!("../../../assets/DejaVuSans.ttf");

fn font() -> &'static FontRef<'static> {
    static F: OnceLock<FontRef<'static>> = OnceLock::new();
    F.get_or_init(|| {
        // The font ships in the binary; failing to parse it is a build defect.
        FontRef::try_from_slice(FONT).expect("the embedded font could not be loaded")
    })
}

/// The embedded font has a glyph for `c`.
pub fn has_glyph(c: char) -> bool {
    font().glyph_id(c).0 != 0
}

/// The pen positions of `text` at `size` (plotters' scale: the font's ascent − descent is
/// `size` pixels), kerned, from 0; and the advance of the whole line.
pub fn pen_positions(text: &str, size: f64) -> (Vec<f32>, f32) {
    let f = font().as_scaled(PxScale::from(size as f32));
    let mut pens = Vec::with_capacity(text.len());
    let mut x = 0f32;
    let mut prev = None;
    for c in text.chars() {
        let g = f.glyph_id(c);
        if let Some(p) = prev {
            x += f.kern(p, g);
        }
        pens.push(x);
        x += f.h_advance(g);
        prev = Some(g);
    }
    (pens, x)
}

/// A backend whose text is drawn glyph by glyph at sub-pixel positions (see the module).
pub struct GlyphText<B>(pub B);

impl<B: DrawingBackend> DrawingBackend for GlyphText<B> {
    type ErrorType = B::ErrorType;

    delegate_backend!();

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
        let size = style.size();
        let f = font().as_scaled(PxScale::from(size as f32));
        let (pens, width) = pen_positions(text, size);
        // the line box: the advance wide, ascent − descent (= size) high
        let left = match style.anchor().h_pos {
            HPos::Left => 0.0,
            HPos::Center => -width / 2.0,
            HPos::Right => -width,
        };
        // the baseline where the SVG figures put it (plotters' SVG backend: dy = 0.76 em,
        // 0.5 ex or −0.5 ex), so that both renderings of a figure agree
        let em = f.scale_factor().vertical * font().units_per_em().unwrap_or(2048.0);
        let ex = font()
            .outline_glyph(f.scaled_glyph('x'))
            .map_or(0.55 * em, |o| -o.px_bounds().min.y);
        let baseline = match style.anchor().v_pos {
            VPos::Top => 0.76 * em,
            VPos::Center => 0.5 * ex,
            VPos::Bottom => -0.5 * ex,
        };
        let trans = style.transform();
        let (w, h) = self.get_size();
        for (c, pen) in text.chars().zip(pens) {
            let glyph = f
                .glyph_id(c)
                .with_scale_and_position(f.scale(), point(left + pen, baseline));
            let Some(outline) = font().outline_glyph(glyph) else {
                continue;
            };
            let b = outline.px_bounds();
            let mut pixels = Vec::new();
            outline.draw(|x, y, cover| {
                pixels.push((b.min.x as i32 + x as i32, b.min.y as i32 + y as i32, cover))
            });
            for (x, y, cover) in pixels {
                let (x, y) = trans.transform(x, y);
                let (x, y) = (pos.0 + x, pos.1 + y);
                if cover > 0.0 && x >= 0 && y >= 0 && x < w as i32 && y < h as i32 {
                    let c = BackendColor {
                        alpha: color.alpha * f64::from(cover.min(1.0)),
                        rgb: color.rgb,
                    };
                    self.0.draw_pixel((x, y), c)?;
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

    const W: usize = 600;

    /// The red channel of `text` drawn at `size` px from x = 10, by plotters' bitmap text or
    /// by [`GlyphText`].
    fn render(text: &str, size: u32, glyph_text: bool) -> Vec<u8> {
        crate::plot::register_font();
        let (w, h) = (W as u32, 2 * size);
        let mut buf = vec![255u8; (w * h * 3) as usize];
        {
            let style = ("sans-serif", size).into_font().color(&BLACK);
            let bitmap = BitMapBackend::with_buffer(&mut buf, (w, h));
            if glyph_text {
                let root = GlyphText(bitmap).into_drawing_area();
                root.draw_text(text, &style, (10, 0)).unwrap();
                root.present().unwrap();
            } else {
                let root = bitmap.into_drawing_area();
                root.draw_text(text, &style, (10, 0)).unwrap();
                root.present().unwrap();
            }
        }
        buf.iter().step_by(3).copied().collect()
    }

    /// The first column where glyph `i` of `text` has ink (coverage over ½): where drawing
    /// `text` differs from drawing the glyphs before it.
    fn drawn_left_edge(text: &str, i: usize, size: u32, glyph_text: bool) -> usize {
        let prefix: String = text.chars().take(i).collect();
        let (a, b) = (
            render(text, size, glyph_text),
            render(&prefix, size, glyph_text),
        );
        (0..W)
            .find(|&x| (0..a.len() / W).any(|y| a[y * W + x].abs_diff(b[y * W + x]) > 127))
            .unwrap()
    }

    /// Where the font puts the ink of glyph `i` of `text` at `size` px, drawn from x = 10:
    /// its outline at its (kerned) pen position, bearing included.
    fn designed_left_edge(text: &str, i: usize, size: u32) -> f32 {
        let f = font().as_scaled(PxScale::from(size as f32));
        let (pens, _) = pen_positions(text, f64::from(size));
        let c = text.chars().nth(i).unwrap();
        let g = f
            .glyph_id(c)
            .with_scale_and_position(f.scale(), point(10.0 + pens[i], 0.0));
        font().outline_glyph(g).unwrap().px_bounds().min.x
    }

    const CASES: [(&str, usize); 6] = [
        ("es-sosmc", 6),
        ("es-sosmc", 7),
        ("optimal", 4),
        ("optimal", 5),
        ("invalid", 5),
        ("invalid", 6),
    ];

    #[test]
    fn each_glyph_starts_where_the_font_puts_it() {
        // 60 px, so that a lost bearing (0.05–0.09 em: 3–5 px) cannot hide in the rounding
        for (text, i) in CASES {
            let drawn = drawn_left_edge(text, i, 60, true) as f32;
            let designed = designed_left_edge(text, i, 60);
            assert!(
                (drawn - designed).abs() <= 1.5,
                "{text}[{i}]: ink from {drawn}, designed {designed}"
            );
        }
    }

    #[test]
    fn plotters_bitmap_text_misplaces_glyphs() {
        // the defect worked around: if plotters' own text ever places these glyphs right,
        // GlyphText can go
        let off = CASES
            .iter()
            .filter(|&&(text, i)| {
                let drawn = drawn_left_edge(text, i, 60, false) as f32;
                (drawn - designed_left_edge(text, i, 60)).abs() > 1.5
            })
            .count();
        assert!(off >= 3, "{off} of {} glyphs misplaced", CASES.len());
    }
}
