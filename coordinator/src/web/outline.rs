//! The shape's outline: which pairs of targets the drawn strokes join.
//!
//! The rigid graph links many more pairs than the drawing does (a star's
//! graph is a criss-crossed mesh), so the page draws by default only the
//! links that follow the ink: a pair `(i, j)` is an outline link when
//!
//! - every point of the straight segment `q_i q_j` has ink within
//!   [`INK_REACH_M`] (sampled every [`SAMPLE_PX`] pixels), and
//! - no other target lies on that segment (within [`BETWEEN_M`] of its
//!   inside): along a stroke `a - b - c` the links are `a-b` and `b-c`,
//!   not also `a-c`.
//!
//! Curved strokes are followed as chords: a chord strays from its arc by
//! `L^2 / 8R`, 1.5 cm for a 0.35 m chord of a 1 m circle, well inside the
//! reach.

use planner::scaling::PixelToWorkspace;
use swarm_msgs::Vec2;

/// How far from the segment the ink may be, metres.
pub const INK_REACH_M: f64 = 0.045;
/// Another target closer than this to a segment's inside splits it, metres.
pub const BETWEEN_M: f64 = 0.06;
/// Samples along a segment, pixels apart.
pub const SAMPLE_PX: f64 = 2.0;
/// Beyond this many targets, each is tried only against its nearest ones.
pub const ALL_PAIRS_UP_TO: usize = 48;
/// Nearest targets tried per target above [`ALL_PAIRS_UP_TO`].
pub const NEAREST: usize = 10;

/// Counts of ink pixels over every rectangle, in O(1) (a summed-area table).
struct InkTable {
    width: usize,
    height: usize,
    /// `(width + 1) * (height + 1)`: ink pixels above and left of each corner.
    sums: Vec<u32>,
}

impl InkTable {
    /// Ink is every pixel darker than the midpoint of the image's darkest
    /// and lightest grey (as the stroke-filling mode reads it).
    fn new(gray: &image::GrayImage) -> Self {
        let (lo, hi) = gray
            .as_raw()
            .iter()
            .fold((u8::MAX, u8::MIN), |(lo, hi), &v| (lo.min(v), hi.max(v)));
        let threshold = (u16::from(lo) + u16::from(hi)) / 2;
        let (width, height) = (gray.width() as usize, gray.height() as usize);
        let mut sums = vec![0u32; (width + 1) * (height + 1)];
        for y in 0..height {
            let mut row = 0u32;
            for x in 0..width {
                let v = gray.as_raw()[y * width + x];
                row += u32::from(hi > lo && u16::from(v) < threshold);
                sums[(y + 1) * (width + 1) + x + 1] = sums[y * (width + 1) + x + 1] + row;
            }
        }
        Self {
            width,
            height,
            sums,
        }
    }

    /// Whether any ink lies in the square of half side `r` around `(x, y)`.
    fn ink_near(&self, x: f64, y: f64, r: f64) -> bool {
        let clamp = |v: f64, max: usize| (v.max(0.0) as usize).min(max);
        let (x0, x1) = (clamp(x - r, self.width), clamp(x + r + 1.0, self.width));
        let (y0, y1) = (clamp(y - r, self.height), clamp(y + r + 1.0, self.height));
        if x0 >= x1 || y0 >= y1 {
            return false;
        }
        let w = self.width + 1;
        let s = |x: usize, y: usize| self.sums[y * w + x];
        s(x1, y1) + s(x0, y0) > s(x0, y1) + s(x1, y0)
    }
}

/// Distance from `p` to the segment `a b`, and where along it (0..1) the
/// nearest point lies.
fn to_segment(p: Vec2, a: Vec2, b: Vec2) -> (f64, f64) {
    let ab = b - a;
    let len2 = ab.norm_squared();
    let t = if len2 > 0.0 {
        ((p - a).dot(&ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    ((a + ab * t - p).norm(), t)
}

/// The outline links over `targets` (indices into it, `i < j`, sorted) in
/// the drawing `gray` that `transform` maps to metres.
pub fn outline(
    gray: &image::GrayImage,
    transform: &PixelToWorkspace,
    targets: &[Vec2],
) -> Vec<[usize; 2]> {
    let n = targets.len();
    if n < 2 || transform.scale <= 0.0 {
        return Vec::new();
    }
    let ink = InkTable::new(gray);
    let reach_px = INK_REACH_M / transform.scale;
    let mut pairs: Vec<[usize; 2]> = Vec::new();
    if n <= ALL_PAIRS_UP_TO {
        for i in 0..n {
            for j in i + 1..n {
                pairs.push([i, j]);
            }
        }
    } else {
        for i in 0..n {
            let mut others: Vec<usize> = (0..n).filter(|&j| j != i).collect();
            others.sort_by(|&a, &b| {
                let (da, db) = (
                    (targets[a] - targets[i]).norm(),
                    (targets[b] - targets[i]).norm(),
                );
                da.total_cmp(&db)
            });
            for &j in others.iter().take(NEAREST) {
                pairs.push([i.min(j), i.max(j)]);
            }
        }
        pairs.sort_unstable();
        pairs.dedup();
    }
    pairs.retain(|&[i, j]| {
        let (a, b) = (targets[i], targets[j]);
        let between = (0..n).filter(|&k| k != i && k != j).any(|k| {
            let (d, t) = to_segment(targets[k], a, b);
            d < BETWEEN_M && t > 0.0 && t < 1.0
        });
        if between {
            return false;
        }
        let (pa, pb) = (transform.invert(a), transform.invert(b));
        let len = (pb.0 - pa.0).hypot(pb.1 - pa.1);
        let steps = (len / SAMPLE_PX).ceil().max(1.0) as usize;
        (0..=steps).all(|s| {
            let t = s as f64 / steps as f64;
            ink.ink_near(pa.0 + t * (pb.0 - pa.0), pa.1 + t * (pb.1 - pa.1), reach_px)
        })
    });
    pairs
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::web::test_pen::line as pen;
    use image::{GrayImage, Luma};
    use swarm_msgs::Arena;

    /// A 1120 x 640 drawing (the page's, 400 px per metre) and its scaling.
    fn canvas() -> (GrayImage, PixelToWorkspace) {
        let img = GrayImage::from_pixel(1120, 640, Luma([255]));
        let t = PixelToWorkspace::fit(1120, 640, &Arena::default(), 0.2).unwrap();
        (img, t)
    }

    fn at(t: &PixelToWorkspace, x: f64, y: f64) -> Vec2 {
        t.apply(x, y)
    }

    #[test]
    fn an_l_is_two_links_not_its_diagonal() {
        let (mut img, t) = canvas();
        pen(&mut img, (200.0, 100.0), (200.0, 500.0));
        pen(&mut img, (200.0, 500.0), (600.0, 500.0));
        let q = [
            at(&t, 200.0, 100.0),
            at(&t, 200.0, 500.0),
            at(&t, 600.0, 500.0),
        ];
        assert_eq!(outline(&img, &t, &q), vec![[0, 1], [1, 2]]);
    }

    #[test]
    fn points_along_a_line_link_only_to_their_neighbours() {
        let (mut img, t) = canvas();
        pen(&mut img, (100.0, 300.0), (1000.0, 300.0));
        // A point beside the line, off the ink, links to nothing.
        let q = [
            at(&t, 100.0, 300.0),
            at(&t, 1000.0, 300.0),
            at(&t, 400.0, 302.0),
            at(&t, 700.0, 299.0),
            at(&t, 550.0, 450.0),
        ];
        assert_eq!(outline(&img, &t, &q), vec![[0, 2], [1, 3], [2, 3]]);
    }

    #[test]
    fn an_f_drawn_in_three_strokes_has_no_link_between_its_bars() {
        let (mut img, t) = canvas();
        pen(&mut img, (300.0, 100.0), (300.0, 560.0)); // the stem
        pen(&mut img, (300.0, 100.0), (700.0, 100.0)); // the top bar
        pen(&mut img, (300.0, 320.0), (600.0, 320.0)); // the middle bar
        let q = [
            at(&t, 300.0, 100.0),
            at(&t, 300.0, 560.0),
            at(&t, 700.0, 100.0),
            at(&t, 300.0, 320.0),
            at(&t, 600.0, 320.0),
        ];
        assert_eq!(
            outline(&img, &t, &q),
            vec![[0, 2], [0, 3], [1, 3], [3, 4]],
            "stem in two, top bar, middle bar; never top end to middle end"
        );
    }

    #[test]
    fn many_targets_are_tried_against_their_nearest_only() {
        let (mut img, t) = canvas();
        pen(&mut img, (50.0, 320.0), (1070.0, 320.0));
        let q: Vec<Vec2> = (0..60)
            .map(|k| at(&t, 50.0 + 17.0 * k as f64, 320.0))
            .collect();
        let links = outline(&img, &t, &q);
        let expected: Vec<[usize; 2]> = (0..59).map(|k| [k, k + 1]).collect();
        assert_eq!(links, expected);
        assert!(outline(&img, &t, &q[..1]).is_empty());
    }
}
