//! The stroke-filling target mode ([`TargetMode::Strokes`]): the drawing's
//! corners first, then points along its strokes, so a shape reads as its
//! lines and not only as its corners (the letter "a" gets more than 7
//! dots; a star keeps its inner corners).
//!
//! 1. Corners: the Shi-Tomasi corners in strength order, kept when at
//!    least [`corner_spacing`] from every corner kept before: [`CORNER_SPACING`]
//!    `* d_min` (0.26 m at the paper's 0.35, enough for the crossings of a
//!    drawn star, which lie about 0.32 m apart at the arena's scale), but
//!    never below [`MIN_CORNER_SPACING_M`] (1.5 times the barrier's 0.17 m
//!    safety distance) unless `d_min` itself is smaller. Two targets barely
//!    more than the safety distance apart can only be reached at the
//!    barrier's crawl: with `d_min` 0.24 m the corners came 0.18 m apart and
//!    no formation of the demo's letter converged in 120 s.
//! 2. Fill: the ink (every pixel darker than the midpoint of the canvas's
//!    darkest and lightest grey, on a grid of [`INK_STRIDE_PX`]) is sampled
//!    by farthest-point sampling: the ink point farthest from every target
//!    so far is added, again and again, while it is at least `d_min` from
//!    all of them and fewer than `N` targets are chosen. Each step adds
//!    the point `argmax_c min_t |c - t|`, so the samples spread evenly
//!    along the strokes, and no gap along a stroke is wider than about
//!    `2 d_min` once the fill stops for spacing.

use crate::d_min::{SeparationError, min_separation};
use crate::scaling::PixelToWorkspace;
use image::GrayImage;
use swarm_msgs::Vec2;

/// Corners are kept this fraction of `d_min` apart in the stroke mode...
pub const CORNER_SPACING: f64 = 0.75;

/// ...but no closer than this, metres (1.5 times the 0.17 m safety distance
/// the agents' barrier keeps between robot centres), unless `d_min` is.
pub const MIN_CORNER_SPACING_M: f64 = 0.26;

/// The spacing of the corner targets in the stroke mode for `d_min`:
/// `min(d_min, max(CORNER_SPACING d_min, MIN_CORNER_SPACING_M))`.
pub fn corner_spacing(d_min: f64) -> f64 {
    d_min.min((CORNER_SPACING * d_min).max(MIN_CORNER_SPACING_M))
}

/// Ink pixels are looked at on a grid of this many pixels (a 7 px pen
/// stroke still gives several samples across).
pub const INK_STRIDE_PX: u32 = 2;

/// How targets are taken from a drawing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "lowercase")]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum TargetMode {
    /// The paper's: Shi-Tomasi corners, `d_min` apart, strongest first.
    #[default]
    Corners,
    /// Corners first, then points along the strokes (this module).
    Strokes,
}

impl TargetMode {
    /// The mode's name on the command line and the page.
    pub fn name(self) -> &'static str {
        match self {
            TargetMode::Corners => "corners",
            TargetMode::Strokes => "strokes",
        }
    }
}

impl std::str::FromStr for TargetMode {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "corners" => Ok(TargetMode::Corners),
            "strokes" => Ok(TargetMode::Strokes),
            other => Err(format!(
                "unknown target mode `{other}`: use corners or strokes"
            )),
        }
    }
}

/// The ink samples of `gray`: every [`INK_STRIDE_PX`]-th pixel (both ways)
/// darker than the midpoint of its darkest and lightest grey, as pixel
/// coordinates.
pub fn ink_pixels(gray: &GrayImage) -> Vec<(u32, u32)> {
    let (lo, hi) = gray
        .as_raw()
        .iter()
        .fold((u8::MAX, u8::MIN), |(lo, hi), &v| (lo.min(v), hi.max(v)));
    let threshold = (u16::from(lo) + u16::from(hi)) / 2;
    let mut out = Vec::new();
    for y in (0..gray.height()).step_by(INK_STRIDE_PX as usize) {
        for x in (0..gray.width()).step_by(INK_STRIDE_PX as usize) {
            if u16::from(gray.get_pixel(x, y).0[0]) < threshold {
                out.push((x, y));
            }
        }
    }
    out
}

/// The ink samples of `gray` ([`ink_pixels`]) in metres.
pub fn ink_points(gray: &GrayImage, transform: &PixelToWorkspace) -> Vec<Vec2> {
    ink_pixels(gray)
        .into_iter()
        .map(|(x, y)| transform.apply(f64::from(x), f64::from(y)))
        .collect()
}

/// Step 1: indices of the corners `points` (strongest first) kept at
/// [`corner_spacing`]`(d_min)`, at most `max` of them.
pub fn stroke_corners(
    points: &[Vec2],
    d_min: f64,
    max: usize,
) -> Result<Vec<usize>, SeparationError> {
    min_separation(points, corner_spacing(d_min), max)
}

/// Step 2: farthest-point sampling of `ink` from the targets `seeds`:
/// returns the points added, in the order added, each at least `d_min`
/// from the seeds and from one another, until `max` targets in all.
pub fn fill_along_strokes(ink: &[Vec2], seeds: &[Vec2], d_min: f64, max: usize) -> Vec<Vec2> {
    let mut added = Vec::new();
    if ink.is_empty() || seeds.len() >= max {
        return added;
    }
    // nearest[c]: distance from ink point c to the nearest target so far.
    let mut nearest: Vec<f64> = ink
        .iter()
        .map(|c| {
            seeds
                .iter()
                .map(|t| (c - t).norm())
                .fold(f64::INFINITY, f64::min)
        })
        .collect();
    while seeds.len() + added.len() < max {
        let (best, far) =
            nearest
                .iter()
                .enumerate()
                .fold(
                    (0, f64::NEG_INFINITY),
                    |acc, (i, &d)| {
                        if d > acc.1 { (i, d) } else { acc }
                    },
                );
        if far < d_min {
            break;
        }
        let t = ink[best];
        added.push(t);
        for (c, d) in ink.iter().zip(nearest.iter_mut()) {
            *d = d.min((c - t).norm());
        }
    }
    added
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Luma;

    #[test]
    fn a_line_is_filled_evenly_and_no_closer_than_d_min() {
        // Ink along y = 0 from x = -1 to 1, metres, 1 cm apart.
        let ink: Vec<Vec2> = (0..=200)
            .map(|i| Vec2::new(-1.0 + i as f64 * 0.01, 0.0))
            .collect();
        let seeds = [Vec2::new(-1.0, 0.0), Vec2::new(1.0, 0.0)];
        let added = fill_along_strokes(&ink, &seeds, 0.35, 20);
        // 2 m between the ends: halves (1 m), quarters (0.5 m); eighths
        // (0.25 m) would be closer than 0.35.
        assert_eq!(added.len(), 3, "{added:?}");
        let mut xs: Vec<f64> = seeds.iter().chain(&added).map(|p| p.x).collect();
        xs.sort_by(f64::total_cmp);
        for w in xs.windows(2) {
            assert!((w[1] - w[0] - 0.5).abs() < 1e-9, "{xs:?}");
        }
        // N caps the count.
        assert_eq!(fill_along_strokes(&ink, &seeds, 0.35, 3).len(), 1);
        assert!(fill_along_strokes(&ink, &seeds, 0.35, 2).is_empty());
    }

    #[test]
    fn ink_is_the_dark_pixels_in_metres() {
        let mut img = GrayImage::from_pixel(40, 20, Luma([250]));
        img.put_pixel(10, 10, Luma([0]));
        img.put_pixel(11, 10, Luma([0]));
        let t = PixelToWorkspace {
            scale: 0.01,
            image_width: 40,
            image_height: 20,
        };
        let ink = ink_points(&img, &t);
        assert_eq!(ink, vec![t.apply(10.0, 10.0)]);
    }

    #[test]
    fn corners_keep_clear_of_the_barrier_whatever_d_min() {
        // The paper's d_min: three quarters of it.
        assert!((corner_spacing(0.35) - 0.2625).abs() < 1e-12);
        // A small d_min: not three quarters (0.18 m, barely above the
        // 0.17 m safety distance) but the floor.
        assert_eq!(corner_spacing(0.3), MIN_CORNER_SPACING_M);
        assert_eq!(corner_spacing(0.24), 0.24);
        // Two corners 0.2 m apart at d_min 0.24: only the stronger stays.
        let corners = [
            Vec2::new(0.0, 0.0),
            Vec2::new(0.2, 0.0),
            Vec2::new(1.0, 0.0),
        ];
        assert_eq!(stroke_corners(&corners, 0.24, 20).unwrap(), vec![0, 2]);
    }

    #[test]
    fn modes_parse_by_name() {
        assert_eq!("strokes".parse(), Ok(TargetMode::Strokes));
        assert_eq!(" Corners".parse(), Ok(TargetMode::Corners));
        assert!(
            "dots"
                .parse::<TargetMode>()
                .unwrap_err()
                .contains("corners or strokes")
        );
        assert_eq!(TargetMode::default(), TargetMode::Corners);
    }
}
