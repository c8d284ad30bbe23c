//! Grayscale images (the sketch, the edge response) placed on a figure
//! panel: fitted to the panel keeping their aspect ratio, resampled to the
//! drawn size, and put down as one bitmap (PNG) or as runs of equal grey
//! (SVG, whose backend here has no bitmap support and would otherwise write
//! one element per pixel).

use image::GrayImage;
use image::imageops::{self, FilterType};
use plotters::coord::Shift;
use plotters::prelude::*;

use super::{RasterMode, draw_err};

/// Where an image of size `img` goes inside an area of size `area`: the
/// largest centred rectangle with the image's aspect ratio, as
/// (left, top, width, height) in area pixels.
pub(super) fn fit(img: (u32, u32), area: (u32, u32)) -> (i32, i32, u32, u32) {
    let scale = (f64::from(area.0) / f64::from(img.0)).min(f64::from(area.1) / f64::from(img.1));
    let w = ((f64::from(img.0) * scale).floor() as u32).clamp(1, area.0.max(1));
    let h = ((f64::from(img.1) * scale).floor() as u32).clamp(1, area.1.max(1));
    (
        (area.0.saturating_sub(w) / 2) as i32,
        (area.1.saturating_sub(h) / 2) as i32,
        w,
        h,
    )
}

/// `img` resampled to `w` x `h` (a triangle filter, which averages over the
/// source pixels when shrinking, so thin strokes fade instead of vanishing).
pub(super) fn resample(img: &GrayImage, w: u32, h: u32) -> GrayImage {
    if img.dimensions() == (w, h) {
        img.clone()
    } else {
        imageops::resize(img, w, h, FilterType::Triangle)
    }
}

/// Draw `img` with its top-left corner at `at` (area pixels), pixel for
/// pixel, with a thin grey frame around it.
pub(super) fn draw_gray<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    img: &GrayImage,
    at: (i32, i32),
    mode: RasterMode,
) -> Result<(), String> {
    let (w, h) = img.dimensions();
    match mode {
        RasterMode::Blit => {
            let rgb: Vec<u8> = img.as_raw().iter().flat_map(|&v| [v, v, v]).collect();
            let element = BitMapElement::<(i32, i32)>::with_owned_buffer(at, (w, h), rgb)
                .ok_or("image buffer smaller than its size")?;
            area.draw(&element).map_err(draw_err)?;
        }
        RasterMode::Runs => {
            for (y, row) in img.rows().enumerate() {
                let y = at.1 + y as i32;
                let mut start = 0usize;
                let levels: Vec<u8> = row.map(|p| quantize(p.0[0])).collect();
                while start < levels.len() {
                    let level = levels[start];
                    let len = levels[start..].iter().take_while(|&&l| l == level).count();
                    // The canvas is already white.
                    if level != 255 {
                        let x = at.0 + start as i32;
                        area.draw(&Rectangle::new(
                            [(x, y), (x + len as i32, y + 1)],
                            RGBColor(level, level, level).filled(),
                        ))
                        .map_err(draw_err)?;
                    }
                    start += len;
                }
            }
        }
    }
    area.draw(&Rectangle::new(
        [(at.0 - 1, at.1 - 1), (at.0 + w as i32, at.1 + h as i32)],
        RGBColor(170, 170, 170),
    ))
    .map_err(draw_err)
}

/// Grey level rounded to one of 33 steps (0, 8, ..., 248, 255), so runs in
/// the SVG are long; white stays white.
fn quantize(v: u8) -> u8 {
    (((u16::from(v) + 4) >> 3) << 3).min(255) as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fit_keeps_aspect_and_centres() {
        // A 1280 x 800 sketch in a 700 x 600 panel: width-limited.
        let (x, y, w, h) = fit((1280, 800), (700, 600));
        assert_eq!((w, h), (700, 437));
        assert_eq!(x, 0);
        assert_eq!(y, (600 - 437) / 2);
        // A tall image is height-limited.
        let (x, _, w, h) = fit((100, 400), (700, 600));
        assert_eq!((w, h), (150, 600));
        assert_eq!(x, 275);
    }

    #[test]
    fn quantize_keeps_ends() {
        assert_eq!(quantize(255), 255);
        assert_eq!(quantize(252), 255);
        assert_eq!(quantize(0), 0);
        assert_eq!(quantize(3), 0);
        assert_eq!(quantize(5), 8);
    }

    #[test]
    fn resample_gives_requested_size() {
        let img = GrayImage::from_pixel(1280, 800, image::Luma([200]));
        let small = resample(&img, 640, 400);
        assert_eq!(small.dimensions(), (640, 400));
        assert_eq!(small.get_pixel(10, 10).0[0], 200);
    }
}
