//! For the web module's tests: strokes drawn on a canvas as the page's pen
//! would draw them.

use image::{GrayImage, Luma};

/// A black line from `a` to `b` (pixels) drawn with a 7 px square pen.
pub fn line(img: &mut GrayImage, a: (f32, f32), b: (f32, f32)) {
    for dx in -3..=3 {
        for dy in -3..=3 {
            let (ox, oy) = (dx as f32, dy as f32);
            imageproc::drawing::draw_line_segment_mut(
                img,
                (a.0 + ox, a.1 + oy),
                (b.0 + ox, b.1 + oy),
                Luma([0]),
            );
        }
    }
}
