//! Typed text as a sketch: the letters set in the bundled DejaVu Sans,
//! black on a white canvas of the page's size, as large as the canvas
//! allows, so that `--text "GT"` forms like a drawing of "GT" (the rest of
//! the pipeline does not know the difference). Glyphs are rasterised by
//! `ab_glyph` (the font crate the figures' text already uses).

use ab_glyph::{Font, FontRef, Glyph, PxScale, ScaleFont, point};
use image::{GrayImage, Luma};
use thiserror::Error;

/// The font, compiled in (DejaVu Sans, under its own free licence, see
/// assets/fonts/).
static FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// The canvas typed text is set on: the sketch page's, 1280 x 800 px.
pub const CANVAS: (u32, u32) = (1280, 800);

/// Most characters and lines a text may have: beyond them the letters are
/// too small for any swarm to spell.
pub const MAX_CHARS: usize = 64;
pub const MAX_LINES: usize = 4;

/// Share of the canvas the text's ink may take across and down.
const FILL: (f32, f32) = (0.86, 0.80);

/// Why a text cannot be set.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TextError {
    #[error("the text is empty: give some letters, e.g. --text \"GT\"")]
    Empty,
    #[error(
        "the text has {chars} characters on {lines} lines: at most {MAX_CHARS} characters on {MAX_LINES} lines, or the letters get too small to read"
    )]
    TooLong { chars: usize, lines: usize },
    #[error(
        "the bundled font has no glyph for {0:?}: use letters, digits and punctuation of the Latin, Greek or Cyrillic alphabets"
    )]
    NoGlyph(char),
}

/// `text` set on a [`CANVAS`]-sized white canvas in black, centred, as
/// large as fits; `\n` (or the two characters `\` `n`, easier to type in a
/// shell) breaks lines.
pub fn render_text(text: &str) -> Result<GrayImage, TextError> {
    let text = text.replace("\\n", "\n");
    let lines: Vec<&str> = text.lines().map(str::trim).collect();
    let chars = lines.iter().map(|l| l.chars().count()).sum::<usize>();
    if lines.iter().all(|l| l.is_empty()) {
        return Err(TextError::Empty);
    }
    if chars > MAX_CHARS || lines.len() > MAX_LINES {
        return Err(TextError::TooLong {
            chars,
            lines: lines.len(),
        });
    }
    let font = FontRef::try_from_slice(FONT).expect("the bundled font parses");
    for c in lines.iter().flat_map(|l| l.chars()) {
        if !c.is_whitespace() && font.glyph_id(c).0 == 0 {
            return Err(TextError::NoGlyph(c));
        }
    }
    // Lay out at 100 px per em, then scale so that the ink fills the
    // canvas, and centre the ink (not the line boxes).
    let trial = layout(&font, &lines, 100.0);
    let (x0, y0, x1, y1) = ink_bounds(&font, &trial).ok_or(TextError::Empty)?;
    let (cw, ch) = (CANVAS.0 as f32, CANVAS.1 as f32);
    let fit = (FILL.0 * cw / (x1 - x0)).min(FILL.1 * ch / (y1 - y0));
    let glyphs = layout(&font, &lines, 100.0 * fit);
    let (x0, y0, x1, y1) = ink_bounds(&font, &glyphs).ok_or(TextError::Empty)?;
    let shift = point((cw - (x0 + x1)) / 2.0, (ch - (y0 + y1)) / 2.0);
    let mut img = GrayImage::from_pixel(CANVAS.0, CANVAS.1, Luma([255]));
    for mut glyph in glyphs {
        glyph.position += shift;
        let Some(outline) = font.outline_glyph(glyph) else {
            continue;
        };
        let bounds = outline.px_bounds();
        outline.draw(|gx, gy, coverage| {
            let x = bounds.min.x as i64 + i64::from(gx);
            let y = bounds.min.y as i64 + i64::from(gy);
            if coverage > 0.5
                && (0..i64::from(CANVAS.0)).contains(&x)
                && (0..i64::from(CANVAS.1)).contains(&y)
            {
                img.put_pixel(x as u32, y as u32, Luma([0]));
            }
        });
    }
    Ok(img)
}

/// The glyphs of `lines` at `px` pixels per em, the first line's top at
/// y = 0, each line starting at x = 0 and centred on the widest.
fn layout(font: &FontRef<'_>, lines: &[&str], px: f32) -> Vec<Glyph> {
    let scaled = font.as_scaled(PxScale::from(px));
    let width = |line: &str| {
        let mut w = 0.0;
        let mut prev = None;
        for c in line.chars() {
            let id = scaled.glyph_id(c);
            if let Some(p) = prev {
                w += scaled.kern(p, id);
            }
            w += scaled.h_advance(id);
            prev = Some(id);
        }
        w
    };
    let widest = lines.iter().map(|l| width(l)).fold(0.0f32, f32::max);
    // A line takes the font's ascent and descent (room for accents and
    // descenders, so that lines never touch).
    let line_h = scaled.ascent() - scaled.descent();
    let mut glyphs = Vec::new();
    for (k, line) in lines.iter().enumerate() {
        let baseline = k as f32 * line_h + scaled.ascent();
        let mut x = (widest - width(line)) / 2.0;
        let mut prev = None;
        for c in line.chars() {
            let id = scaled.glyph_id(c);
            if let Some(p) = prev {
                x += scaled.kern(p, id);
            }
            glyphs.push(id.with_scale_and_position(px, point(x, baseline)));
            x += scaled.h_advance(id);
            prev = Some(id);
        }
    }
    glyphs
}

/// The box around every glyph's outline (`None`: no ink at all).
fn ink_bounds(font: &FontRef<'_>, glyphs: &[Glyph]) -> Option<(f32, f32, f32, f32)> {
    glyphs
        .iter()
        .filter_map(|g| font.outline_glyph(g.clone()))
        .map(|o| o.px_bounds())
        .map(|r| (r.min.x, r.min.y, r.max.x, r.max.y))
        .reduce(|a, b| (a.0.min(b.0), a.1.min(b.1), a.2.max(b.2), a.3.max(b.3)))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ink_box(img: &GrayImage) -> (u32, u32, u32, u32, usize) {
        let (mut x0, mut y0, mut x1, mut y1, mut n) = (u32::MAX, u32::MAX, 0, 0, 0);
        for (x, y, p) in img.enumerate_pixels() {
            if p.0[0] < 128 {
                (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x), y1.max(y));
                n += 1;
            }
        }
        (x0, y0, x1, y1, n)
    }

    #[test]
    fn letters_fill_the_canvas_centred() {
        let img = render_text("GT").unwrap();
        assert_eq!(img.dimensions(), CANVAS);
        let (x0, y0, x1, y1, n) = ink_box(&img);
        assert!(n > 20_000, "only {n} ink pixels");
        // Two capitals are wider than the canvas is tall, relatively: the
        // ink fills 80 % of the height or 86 % of the width.
        assert!(y1 - y0 > 620 || x1 - x0 > 1080, "{x0}..{x1} x {y0}..{y1}");
        let cx = (x0 + x1) / 2;
        assert!((600..680).contains(&cx), "centred at x {cx}");
        // A single letter "I": a bar, ink on the canvas' centre column.
        let i = render_text("I").unwrap();
        assert!(i.get_pixel(640, 400).0[0] == 0);
    }

    #[test]
    fn lines_stack_and_bad_text_is_refused_with_the_reason() {
        let one = ink_box(&render_text("AB").unwrap());
        let two = ink_box(&render_text("A\\nB").unwrap());
        assert!(
            two.3 - two.1 > one.3 - one.1,
            "two lines are taller: {one:?} {two:?}"
        );
        assert!(two.2 - two.0 < one.2 - one.0, "and narrower");
        // Compared as errors: an image in a failed assertion prints a
        // million pixels.
        assert_eq!(render_text("  \n ").err(), Some(TextError::Empty));
        assert!(matches!(
            render_text(&"x".repeat(65)),
            Err(TextError::TooLong { .. })
        ));
        assert_eq!(
            render_text("a\u{4E2D}").err(),
            Some(TextError::NoGlyph('\u{4E2D}'))
        );
    }
}
