//! A path for a formed shape to travel along (`run --path`): one drawn
//! stroke, or a CSV of waypoints, as a polyline in the arena's metres,
//! followed by arc length.
//!
//! A drawn stroke is ordered along its ink: the ink's sample grid
//! ([`crate::ink_graph`]), its largest connected piece, that piece's two
//! ends (two sweeps of a shortest-path search), and the shortest way
//! between them, kept every [`WAYPOINT_SPACING_M`]. A scribble that doubles
//! back is followed from one end to the other along its ink.

use crate::ink_graph::InkGraph;
use crate::scaling::PixelToWorkspace;
use crate::strokes::{INK_STRIDE_PX, ink_pixels};
use image::GrayImage;
use swarm_msgs::{Arena, Vec2};

/// Waypoints of a drawn path are kept this far apart, metres.
pub const WAYPOINT_SPACING_M: f64 = 0.05;

/// Why a path cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PathError {
    #[error("the path drawing has no ink: draw one stroke for the shape to follow")]
    NoInk,
    #[error("the path has {0} distinct point(s): it needs two or more, at least 1 cm apart")]
    TooShort(usize),
    #[error("line {line} of the path CSV is not `x,y` in metres: {text:?}")]
    BadLine { line: usize, text: String },
    #[error("waypoint {0} of the path is not a finite position")]
    NotFinite(usize),
    #[error(
        "the shape ({radius:.2} m from its centre to its farthest robot) does not fit in the arena to travel"
    )]
    ShapeTooLarge { radius: f64 },
}

/// A polyline followed by arc length.
#[derive(Debug, Clone, PartialEq)]
pub struct Path {
    waypoints: Vec<Vec2>,
    /// Arc length at each waypoint.
    along: Vec<f64>,
}

impl Path {
    /// The path through `points` in order; points closer than 1 cm to the
    /// previous one are dropped.
    pub fn new(points: &[Vec2]) -> Result<Self, PathError> {
        let mut waypoints: Vec<Vec2> = Vec::with_capacity(points.len());
        for (i, p) in points.iter().enumerate() {
            if !(p.x.is_finite() && p.y.is_finite()) {
                return Err(PathError::NotFinite(i));
            }
            if waypoints.last().is_none_or(|q| (p - q).norm() >= 0.01) {
                waypoints.push(*p);
            }
        }
        if waypoints.len() < 2 {
            return Err(PathError::TooShort(waypoints.len()));
        }
        let mut along = vec![0.0];
        for w in waypoints.windows(2) {
            along.push(along.last().unwrap() + (w[1] - w[0]).norm());
        }
        Ok(Self { waypoints, along })
    }

    pub fn waypoints(&self) -> &[Vec2] {
        &self.waypoints
    }

    /// Length, metres.
    pub fn length(&self) -> f64 {
        *self.along.last().expect("two waypoints or more")
    }

    /// The point at arc length `s` (clamped to the path) and the path's
    /// heading there, radians.
    pub fn at(&self, s: f64) -> (Vec2, f64) {
        let s = s.clamp(0.0, self.length());
        // The segment holding s: the last waypoint at or before it.
        let k = self
            .along
            .partition_point(|&a| a <= s)
            .clamp(1, self.waypoints.len() - 1);
        let (a, b) = (self.waypoints[k - 1], self.waypoints[k]);
        let span = self.along[k] - self.along[k - 1];
        let t = if span > 0.0 {
            (s - self.along[k - 1]) / span
        } else {
            0.0
        };
        let d = b - a;
        (a + d * t, d.y.atan2(d.x))
    }

    /// The distance from `p` to the nearest point of the path, metres
    /// (a tracking error).
    pub fn distance_to(&self, p: Vec2) -> f64 {
        self.waypoints
            .windows(2)
            .map(|w| {
                let (a, b) = (w[0], w[1]);
                let d = b - a;
                let t = ((p - a).dot(&d) / d.norm_squared()).clamp(0.0, 1.0);
                (p - (a + d * t)).norm()
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// The path kept inside `arena` for a shape reaching `radius` metres
    /// from its centre (plus `margin` from the walls): every waypoint
    /// clamped into the arena shrunk by that much, so that the shape,
    /// carried along with its centre on the path, never reaches a wall.
    pub fn inside(&self, arena: &Arena, radius: f64, margin: f64) -> Result<Self, PathError> {
        let keep = radius + margin;
        if 2.0 * keep > arena.width() || 2.0 * keep > arena.height() {
            return Err(PathError::ShapeTooLarge { radius });
        }
        let clamped: Vec<Vec2> = self
            .waypoints
            .iter()
            .map(|p| {
                let (x, y) = arena.clamp_disc(p.x, p.y, keep);
                Vec2::new(x, y)
            })
            .collect();
        Self::new(&clamped)
    }
}

/// The path a drawing's stroke gives, in metres (scaled by `transform`
/// like a sketch): see the module docs.
pub fn path_from_ink(gray: &GrayImage, transform: &PixelToWorkspace) -> Result<Path, PathError> {
    let s = INK_STRIDE_PX;
    let cells: Vec<(i64, i64)> = ink_pixels(gray)
        .into_iter()
        .map(|(x, y)| (i64::from(x / s), i64::from(y / s)))
        .collect();
    if cells.is_empty() {
        return Err(PathError::NoInk);
    }
    let graph = InkGraph::new(cells);
    // The largest piece: its farthest-apart ends.
    let (start, end, _) = graph
        .pieces()
        .into_iter()
        .map(|p| {
            let a = graph.sweep(p).farthest;
            let sweep = graph.sweep(a);
            (a, sweep.farthest, sweep.farthest_distance)
        })
        .max_by(|x, y| x.2.total_cmp(&y.2))
        .expect("ink gives a piece");
    let way = graph.sweep(start).way_to(end);
    let to_m = |i: usize| {
        let (gx, gy) = graph.cells[i];
        transform.apply((gx * i64::from(s)) as f64, (gy * i64::from(s)) as f64)
    };
    let mut points = vec![to_m(way[0])];
    for &i in &way[1..] {
        let p = to_m(i);
        if (p - points.last().unwrap()).norm() >= WAYPOINT_SPACING_M {
            points.push(p);
        }
    }
    let last = to_m(*way.last().unwrap());
    if (last - points.last().unwrap()).norm() > 1e-9 {
        points.push(last);
    }
    Path::new(&points)
}

/// The path of a CSV of waypoints, `x,y` in metres one a line (a header
/// line and blank lines are skipped).
pub fn path_from_csv(text: &str) -> Result<Path, PathError> {
    let mut points = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let mut it = line.split(',').map(str::trim);
        let parsed = match (it.next(), it.next()) {
            (Some(x), Some(y)) => x.parse::<f64>().ok().zip(y.parse::<f64>().ok()),
            _ => None,
        };
        match parsed {
            Some((x, y)) => points.push(Vec2::new(x, y)),
            // A header ("x,y") on the first line only.
            None if i == 0 && points.is_empty() => {}
            None => {
                return Err(PathError::BadLine {
                    line: i + 1,
                    text: line.to_string(),
                });
            }
        }
    }
    Path::new(&points)
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Luma;

    fn v(x: f64, y: f64) -> Vec2 {
        Vec2::new(x, y)
    }

    #[test]
    fn a_path_is_followed_by_arc_length_with_its_heading() {
        let p = Path::new(&[v(0.0, 0.0), v(1.0, 0.0), v(1.0, 1.0)]).unwrap();
        assert_eq!(p.length(), 2.0);
        let (q, h) = p.at(0.5);
        assert!((q - v(0.5, 0.0)).norm() < 1e-12 && h.abs() < 1e-12);
        let (q, h) = p.at(1.5);
        assert!((q - v(1.0, 0.5)).norm() < 1e-12);
        assert!((h - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert_eq!(p.at(9.0).0, v(1.0, 1.0));
        assert_eq!(p.at(-1.0).0, v(0.0, 0.0));
        assert!((p.distance_to(v(0.5, 0.3)) - 0.3).abs() < 1e-12);
    }

    #[test]
    fn a_path_needs_two_distinct_finite_points() {
        assert_eq!(Path::new(&[v(0.0, 0.0)]), Err(PathError::TooShort(1)));
        assert_eq!(
            Path::new(&[v(0.0, 0.0), v(0.001, 0.0)]),
            Err(PathError::TooShort(1))
        );
        assert_eq!(
            Path::new(&[v(0.0, 0.0), v(f64::NAN, 0.0)]),
            Err(PathError::NotFinite(1))
        );
    }

    #[test]
    fn a_path_is_kept_clear_of_the_walls_by_the_shape_radius() {
        let arena = Arena::default();
        let p = Path::new(&[v(-1.6, 0.0), v(1.6, 0.0)]).unwrap();
        let inside = p.inside(&arena, 0.4, 0.1).unwrap();
        let w = inside.waypoints();
        assert!(
            (w[0].x + (arena.width() / 2.0 - 0.5)).abs() < 1e-12,
            "{w:?}"
        );
        assert!(matches!(
            p.inside(&arena, 1.2, 0.1),
            Err(PathError::ShapeTooLarge { .. })
        ));
    }

    #[test]
    fn a_drawn_curve_is_ordered_from_one_end_to_the_other() {
        // An L drawn 5 px thick: right along y = 100 from x = 50 to 350,
        // then down to y = 300.
        let mut g = GrayImage::from_pixel(400, 400, Luma([255]));
        for x in 50..353 {
            for y in 98..103 {
                g.put_pixel(x, y, Luma([0]));
            }
        }
        for y in 98..300 {
            for x in 348..353 {
                g.put_pixel(x, y, Luma([0]));
            }
        }
        let t = PixelToWorkspace::fit(400, 400, &Arena::default(), 0.2).unwrap();
        let p = path_from_ink(&g, &t).unwrap();
        let w = p.waypoints();
        let (a, b) = (t.apply(50.0, 100.0), t.apply(350.0, 299.0));
        let ends = [w[0], *w.last().unwrap()];
        let near = |q: Vec2| ends.iter().map(|e| (e - q).norm()).fold(f64::MAX, f64::min);
        assert!(near(a) < 0.03 && near(b) < 0.03, "{ends:?} vs {a:?} {b:?}");
        // The way goes round the corner, not straight across.
        let corner = t.apply(350.0, 100.0);
        assert!(p.distance_to(corner) < 0.03);
        let expected = (corner - a).norm() + (b - corner).norm();
        assert!(
            (p.length() - expected).abs() < 0.05 * expected,
            "{} vs {expected}",
            p.length()
        );
        // Waypoints about WAYPOINT_SPACING_M apart.
        assert!(
            w.windows(2)
                .all(|s| (s[1] - s[0]).norm() < 2.0 * WAYPOINT_SPACING_M)
        );
    }

    #[test]
    fn a_csv_path_takes_a_header_and_names_a_bad_line() {
        let p = path_from_csv("x,y\n0,0\n\n1, 0.5\n").unwrap();
        assert_eq!(p.waypoints(), &[v(0.0, 0.0), v(1.0, 0.5)]);
        assert_eq!(
            path_from_csv("0,0\n1,zero\n"),
            Err(PathError::BadLine {
                line: 2,
                text: "1,zero".into()
            })
        );
        assert_eq!(
            path_from_ink(
                &GrayImage::from_pixel(9, 9, Luma([255])),
                &PixelToWorkspace::fit(9, 9, &Arena::default(), 0.2).unwrap()
            ),
            Err(PathError::NoInk)
        );
    }
}
