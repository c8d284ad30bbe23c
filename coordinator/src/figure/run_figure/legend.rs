//! The run figure's marks shared with its key, and the key itself.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::super::draw_err;
use super::super::metric::text;
use super::{INK, LABEL_SIZE, PALETTE, SPARE, STOPPED};

/// The white cross on a stopped robot's disc of `r_px` pixels, as two
/// strokes in pixels about the disc's centre.
pub(super) fn cross_strokes(r_px: i32) -> [Vec<(i32, i32)>; 2] {
    let a = r_px * 3 / 5;
    [vec![(-a, -a), (a, a)], vec![(-a, a), (a, -a)]]
}

/// Radius of a target ring around a robot disc of `r_px` pixels.
pub(super) fn ring_radius(r_px: i32) -> i32 {
    r_px + r_px / 3 + 2
}

/// A one-line key under the chart explaining the marks.
pub(super) fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    r_px: i32,
    with_spare: bool,
    with_ink: bool,
    with_stopped: bool,
) -> Result<(), String> {
    let (w, h) = area.dim_in_pixel();
    let cy = h as i32 / 2;
    let style = text(LABEL_SIZE).pos(Pos::new(HPos::Left, VPos::Center));
    let all = [
        "target (aligned), grey lines: graph edges",
        "robot, 0.11 m, with id and heading",
        "path from start",
        "spare robot",
        "stopped (agent died)",
    ];
    // Each key item with its mark's index in `all` (the drawing's mark is 5).
    let mut items: Vec<(usize, &str)> = all.iter().copied().enumerate().take(3).collect();
    if with_spare {
        items.push((3, all[3]));
    }
    if with_stopped {
        items.push((4, all[4]));
    }
    if with_ink {
        items.push((5, "the drawing, as the swarm formed it"));
    }
    let gap = 36;
    // Legend marks at their size in the chart, as far as the strip allows.
    let ring = ring_radius(r_px).min(h as i32 / 2 - 2);
    let disc = r_px.min(h as i32 / 2 - 4);
    let glyph_w = 2 * ring + 10;
    let mut widths = Vec::with_capacity(items.len());
    for &(_, item) in &items {
        widths.push(area.estimate_text_size(item, &style).map_err(draw_err)?.0 as i32);
    }
    let total: i32 = widths.iter().sum::<i32>() + (glyph_w + gap) * items.len() as i32 - gap;
    let mut x = ((w as i32 - total) / 2).max(4);
    for (n, &(k, item)) in items.iter().enumerate() {
        let gx = x + glyph_w / 2 - 4;
        match k {
            0 => area.draw(&Circle::new((gx, cy), ring, BLACK.stroke_width(2))),
            1 => area.draw(&Circle::new((gx, cy), disc, PALETTE[0].filled())),
            2 => area.draw(&PathElement::new(
                vec![(x, cy), (x + glyph_w - 8, cy)],
                PALETTE[0].mix(0.75).stroke_width(2),
            )),
            3 => area.draw(&Circle::new((gx, cy), disc, SPARE.filled())),
            5 => area.draw(&PathElement::new(
                vec![(x, cy), (x + glyph_w - 8, cy)],
                INK.stroke_width(5),
            )),
            _ => {
                let [a, b] = cross_strokes(disc);
                area.draw(
                    &(EmptyElement::at((gx, cy))
                        + Circle::new((0, 0), disc, STOPPED.filled())
                        + PathElement::new(a, WHITE.stroke_width(2))
                        + PathElement::new(b, WHITE.stroke_width(2))),
                )
            }
        }
        .map_err(draw_err)?;
        x += glyph_w;
        area.draw(&Text::new(item, (x, cy), style.clone()))
            .map_err(draw_err)?;
        x += widths[n] + gap;
    }
    Ok(())
}
