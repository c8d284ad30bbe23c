//! How well a set of targets shows the drawing it came from (shape
//! fidelity): robots on corners alone can leave long strokes bare, and a
//! few dots do not read as the letter drawn.
//!
//! Two numbers, both on the drawing's ink ([`crate::strokes::ink_pixels`],
//! in the arena's metres):
//!
//! - **covered share**: the share of the ink within [`COVER_RADIUS_M`] of
//!   a target. Ink samples lie on a regular pixel grid and the pen has one
//!   width, so the share of samples is the share of stroke length.
//! - **largest gap**: the longest stretch of stroke with no target within
//!   [`COVER_RADIUS_M`]: the ink not covered, split into its connected
//!   pieces (8-neighbours on the sample grid), and the longest path inside
//!   a piece (its geodesic diameter, found by two sweeps of Dijkstra's
//!   search, exact for the path-like pieces a stroke gives). Two targets
//!   `g` apart along a straight stroke leave a gap of `g - 2 x 0.15 m`.
//!
//! Written here because it needs the planner's own ink and scaling; the
//! search is [`crate::ink_graph`].

use crate::ink_graph::InkGraph;
use crate::scaling::PixelToWorkspace;
use crate::strokes::{INK_STRIDE_PX, ink_pixels};
use image::GrayImage;
use swarm_msgs::Vec2;

/// Ink this close to a target counts as shown by it, metres (a robot's
/// disc is 0.11 m across; 0.15 m is the reach of one robot standing for
/// a stretch of line at the arena's scale).
pub const COVER_RADIUS_M: f64 = 0.15;

/// The shape fidelity of a set of targets.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Fidelity {
    /// Share of the ink within [`COVER_RADIUS_M`] of a target, 0 to 1.
    pub covered_share: f64,
    /// The longest stretch of stroke with no target within
    /// [`COVER_RADIUS_M`], metres (0 when all is covered).
    pub largest_gap_m: f64,
}

/// The fidelity of `targets` (metres) to the ink of `gray`, scaled by
/// `transform` as the targets were. A drawing without ink is fully shown.
pub fn fidelity(gray: &GrayImage, transform: &PixelToWorkspace, targets: &[Vec2]) -> Fidelity {
    let ink = ink_pixels(gray);
    if ink.is_empty() {
        return Fidelity {
            covered_share: 1.0,
            largest_gap_m: 0.0,
        };
    }
    let r2 = COVER_RADIUS_M * COVER_RADIUS_M;
    let bare: Vec<(i64, i64)> = ink
        .iter()
        .filter(|&&(x, y)| {
            let p = transform.apply(f64::from(x), f64::from(y));
            !targets.iter().any(|t| (p - *t).norm_squared() <= r2)
        })
        .map(|&(x, y)| {
            let s = INK_STRIDE_PX;
            (i64::from(x / s), i64::from(y / s))
        })
        .collect();
    let covered_share = 1.0 - bare.len() as f64 / ink.len() as f64;
    let step_m = f64::from(INK_STRIDE_PX) * transform.scale;
    Fidelity {
        covered_share,
        largest_gap_m: longest_piece(&bare) * step_m,
    }
}

/// The largest geodesic diameter over the 8-connected pieces of `cells`
/// (grid units): two sweeps per piece, the first from any of its cells
/// to find an end, the second from that end to measure it.
fn longest_piece(cells: &[(i64, i64)]) -> f64 {
    let graph = InkGraph::new(cells.to_vec());
    graph
        .pieces()
        .into_iter()
        .map(|start| {
            let end = graph.sweep(start).farthest;
            graph.sweep(end).farthest_distance
        })
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Luma;
    use swarm_msgs::Arena;

    /// A white canvas with one black horizontal line, 7 px thick, from
    /// x0 to x1 at mid-height, fitted into the default arena.
    fn line(x0: u32, x1: u32) -> (GrayImage, PixelToWorkspace) {
        let mut g = GrayImage::from_pixel(800, 400, Luma([255]));
        for x in x0..x1 {
            for y in 197..204 {
                g.put_pixel(x, y, Luma([0]));
            }
        }
        let t = PixelToWorkspace::fit(800, 400, &Arena::default(), 0.2).unwrap();
        (g, t)
    }

    #[test]
    fn a_line_with_a_target_at_each_end_has_a_bare_middle_as_long_as_the_line_less_two_reaches() {
        let (g, t) = line(100, 700);
        let a = t.apply(100.0, 200.0);
        let b = t.apply(699.0, 200.0);
        let f = fidelity(&g, &t, &[a, b]);
        let expected = (b - a).norm() - 2.0 * COVER_RADIUS_M;
        assert!(
            (f.largest_gap_m - expected).abs() < 0.03,
            "{f:?}, expected a gap of {expected:.3} m"
        );
        let share = 2.0 * COVER_RADIUS_M / (b - a).norm();
        assert!(
            (f.covered_share - share).abs() < 0.03,
            "{f:?} vs {share:.3}"
        );
    }

    #[test]
    fn targets_every_quarter_metre_cover_the_whole_line() {
        let (g, t) = line(100, 700);
        let (a, b) = (t.apply(100.0, 200.0), t.apply(699.0, 200.0));
        let n = ((b - a).norm() / 0.25).ceil() as usize;
        let targets: Vec<Vec2> = (0..=n)
            .map(|k| a + (b - a) * (k as f64 / n as f64))
            .collect();
        let f = fidelity(&g, &t, &targets);
        assert_eq!(f.covered_share, 1.0, "{f:?}");
        assert_eq!(f.largest_gap_m, 0.0, "{f:?}");
    }

    #[test]
    fn two_bare_pieces_report_the_longer() {
        let (g, t) = line(100, 700);
        // A target a third of the way along: a short bare piece to its left,
        // a long one to its right.
        let c = t.apply(300.0, 200.0);
        let f = fidelity(&g, &t, &[c]);
        let right = (t.apply(699.0, 200.0) - c).norm() - COVER_RADIUS_M;
        assert!(
            (f.largest_gap_m - right).abs() < 0.03,
            "{f:?} vs {right:.3}"
        );
    }

    #[test]
    fn an_empty_canvas_is_fully_shown() {
        let g = GrayImage::from_pixel(50, 50, Luma([255]));
        let t = PixelToWorkspace::fit(50, 50, &Arena::default(), 0.2).unwrap();
        let f = fidelity(&g, &t, &[]);
        assert_eq!((f.covered_share, f.largest_gap_m), (1.0, 0.0));
    }
}
