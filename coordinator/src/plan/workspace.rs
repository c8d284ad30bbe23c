//! The arena in metres, the image-to-workspace scaling and the paper's
//! `d_min` filter (REFERENCE.md section 1: "points scaled from image to
//! workspace coordinates -> greedy filter so no two points are closer than
//! `d_min` -> at most `N` points").
//!
//! Frame: origin at the arena centre, `x` to the right, `y` UP. Image rows
//! grow downwards, so image row 0 (the top of the sketch) maps to the largest
//! `y`: the formation is the sketch as seen, not its mirror image.

use super::Vec2;
use std::collections::HashMap;
use thiserror::Error;

/// The paper's minimum target spacing `d_min`, metres (gives 7 targets for
/// its letter "a").
pub const DEFAULT_D_MIN: f64 = 0.35;

/// A rectangular arena centred at the origin, in metres.
///
/// Targets are placed inside the inner rectangle, `margin` away from every
/// wall, so a robot sitting on a target stays inside the arena.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Workspace {
    /// Extent along `x`, metres (Robotarium: 3.2, x in [-1.6, 1.6]).
    pub width: f64,
    /// Extent along `y`, metres (Robotarium: 2.0, y in [-1.0, 1.0]).
    pub height: f64,
    /// Clearance kept free along every wall, metres.
    pub margin: f64,
}

impl Default for Workspace {
    /// The Robotarium arena, 3.2 x 2.0 m, with a 0.2 m margin (a robot is
    /// 0.11 m across, its safety radius ~0.17 m).
    fn default() -> Self {
        Workspace {
            width: 3.2,
            height: 2.0,
            margin: 0.2,
        }
    }
}

/// Why a workspace or a scaling is not usable.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum WorkspaceError {
    /// Width or height not finite and positive.
    #[error(
        "arena size {width} x {height} m is not usable: give a finite, positive width and height in metres (e.g. 3.2 x 2.0)"
    )]
    InvalidSize {
        /// Width given.
        width: f64,
        /// Height given.
        height: f64,
    },
    /// Margin negative, non-finite, or leaving no room inside.
    #[error(
        "arena margin {margin} m is not usable for a {width} x {height} m arena: give a finite margin >= 0 and below half the smaller side"
    )]
    InvalidMargin {
        /// Margin given.
        margin: f64,
        /// Arena width.
        width: f64,
        /// Arena height.
        height: f64,
    },
    /// The image has no pixels.
    #[error(
        "the sketch image is {width} x {height} pixels: nothing to scale, draw on a non-empty canvas"
    )]
    EmptyImage {
        /// Width, pixels.
        width: u32,
        /// Height, pixels.
        height: u32,
    },
}

impl Workspace {
    /// A validated workspace.
    pub fn new(width: f64, height: f64, margin: f64) -> Result<Workspace, WorkspaceError> {
        let ws = Workspace {
            width,
            height,
            margin,
        };
        ws.validate()?;
        Ok(ws)
    }

    /// Checks the sizes are finite and positive and the margin leaves room.
    pub fn validate(&self) -> Result<(), WorkspaceError> {
        if !(self.width.is_finite()
            && self.height.is_finite()
            && self.width > 0.0
            && self.height > 0.0)
        {
            return Err(WorkspaceError::InvalidSize {
                width: self.width,
                height: self.height,
            });
        }
        if !(self.margin.is_finite()
            && self.margin >= 0.0
            && 2.0 * self.margin < self.width.min(self.height))
        {
            return Err(WorkspaceError::InvalidMargin {
                margin: self.margin,
                width: self.width,
                height: self.height,
            });
        }
        Ok(())
    }

    /// Lower-left and upper-right corners of the arena.
    pub fn bounds(&self) -> (Vec2, Vec2) {
        let half = Vec2::new(self.width / 2.0, self.height / 2.0);
        (-half, half)
    }

    /// Lower-left and upper-right corners of the inner (target) rectangle.
    pub fn inner_bounds(&self) -> (Vec2, Vec2) {
        let half = Vec2::new(
            self.width / 2.0 - self.margin,
            self.height / 2.0 - self.margin,
        );
        (-half, half)
    }

    /// Whether `p` lies in the arena (walls included).
    pub fn contains(&self, p: Vec2) -> bool {
        let (lo, hi) = self.bounds();
        p.x >= lo.x && p.x <= hi.x && p.y >= lo.y && p.y <= hi.y
    }
}

/// Image pixels to workspace metres: the whole image box is scaled uniformly
/// (aspect ratio kept) to fit the inner rectangle, centred, with `y` flipped
/// to point up. Pixel `(x, y)` means the centre of that pixel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PixelToWorkspace {
    /// Metres per pixel.
    pub scale: f64,
    /// Image width, pixels.
    pub image_width: u32,
    /// Image height, pixels.
    pub image_height: u32,
}

impl PixelToWorkspace {
    /// The scaling that fits a `width x height` px image into `ws`.
    pub fn fit(
        width: u32,
        height: u32,
        ws: &Workspace,
    ) -> Result<PixelToWorkspace, WorkspaceError> {
        ws.validate()?;
        if width == 0 || height == 0 {
            return Err(WorkspaceError::EmptyImage { width, height });
        }
        let (lo, hi) = ws.inner_bounds();
        let inner = hi - lo;
        let scale = (inner.x / width as f64).min(inner.y / height as f64);
        Ok(PixelToWorkspace {
            scale,
            image_width: width,
            image_height: height,
        })
    }

    /// Workspace position of pixel `(x, y)` (x right, y down, pixel centres):
    /// `X = (x + 1/2 - W/2) s`, `Y = (H/2 - y - 1/2) s`.
    pub fn apply(&self, x: f64, y: f64) -> Vec2 {
        Vec2::new(
            (x + 0.5 - self.image_width as f64 / 2.0) * self.scale,
            (self.image_height as f64 / 2.0 - y - 0.5) * self.scale,
        )
    }

    /// Pixel position (fractional) of workspace point `p`; inverse of
    /// [`PixelToWorkspace::apply`].
    pub fn invert(&self, p: Vec2) -> (f64, f64) {
        (
            p.x / self.scale + self.image_width as f64 / 2.0 - 0.5,
            self.image_height as f64 / 2.0 - 0.5 - p.y / self.scale,
        )
    }
}

/// Why [`min_separation`] refused its input.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SeparationError {
    /// `d_min` not finite and positive.
    #[error(
        "minimum target spacing d_min = {0} m is not usable: give a finite distance > 0 m (the paper uses 0.35)"
    )]
    InvalidDMin(f64),
    /// `max_points == 0`.
    #[error("the number of targets N must be at least 1: give the number of robots available")]
    ZeroMaxPoints,
    /// A point is NaN or infinite.
    #[error("point {index} is not finite ({x}, {y}): only pass finite coordinates")]
    NonFinitePoint {
        /// Index in the input.
        index: usize,
        /// Its x.
        x: f64,
        /// Its y.
        y: f64,
    },
}

/// The paper's greedy `d_min` filter: walk `points` in the given order
/// (strongest corner first) and accept a point only if no accepted point is
/// closer than `d_min` (a distance of exactly `d_min` is accepted); stop at
/// `max_points` (`N`). Returns the indices of the accepted points, in order.
///
/// Accepted points are bucketed in square cells of side `d_min`, so each test
/// looks at 9 cells: linear time for thousands of corners.
pub fn min_separation(
    points: &[Vec2],
    d_min: f64,
    max_points: usize,
) -> Result<Vec<usize>, SeparationError> {
    if !(d_min.is_finite() && d_min > 0.0) {
        return Err(SeparationError::InvalidDMin(d_min));
    }
    if max_points == 0 {
        return Err(SeparationError::ZeroMaxPoints);
    }
    if let Some((index, p)) = points
        .iter()
        .enumerate()
        .find(|(_, p)| !(p.x.is_finite() && p.y.is_finite()))
    {
        return Err(SeparationError::NonFinitePoint {
            index,
            x: p.x,
            y: p.y,
        });
    }
    let cell_of = |p: &Vec2| ((p.x / d_min).floor() as i64, (p.y / d_min).floor() as i64);
    let mut cells: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
    let mut accepted = Vec::new();
    for (i, p) in points.iter().enumerate() {
        let (cx, cy) = cell_of(p);
        let close = (cx - 1..=cx + 1).any(|gx| {
            (cy - 1..=cy + 1).any(|gy| {
                cells
                    .get(&(gx, gy))
                    .is_some_and(|members| members.iter().any(|&j| (points[j] - p).norm() < d_min))
            })
        });
        if !close {
            cells.entry((cx, cy)).or_default().push(i);
            accepted.push(i);
            if accepted.len() == max_points {
                break;
            }
        }
    }
    Ok(accepted)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_image_fits_the_robotarium_with_y_up() {
        let ws = Workspace::default();
        let t = PixelToWorkspace::fit(1280, 800, &ws).unwrap();
        // 2.8 / 1280 = 0.0021875, 1.6 / 800 = 0.002: height limits.
        assert!((t.scale - 0.002).abs() < 1e-12);
        let top = t.apply(640.0, 0.0);
        let bottom = t.apply(640.0, 799.0);
        assert!(top.y > 0.79 && bottom.y < -0.79, "{top} {bottom}");
        let left = t.apply(0.0, 400.0);
        assert!(left.x < -1.27 && left.x > -1.3);
        let (lo, hi) = ws.inner_bounds();
        for (x, y) in [(0.0, 0.0), (1279.0, 799.0), (0.0, 799.0)] {
            let p = t.apply(x, y);
            assert!(p.x > lo.x && p.x < hi.x && p.y > lo.y && p.y < hi.y);
            let (bx, by) = t.invert(p);
            assert!((bx - x).abs() < 1e-9 && (by - y).abs() < 1e-9);
        }
    }

    #[test]
    fn tall_image_is_centred_and_limited_by_height() {
        let ws = Workspace::new(12.0, 8.0, 0.5).unwrap();
        let t = PixelToWorkspace::fit(100, 700, &ws).unwrap();
        assert!((t.scale - 7.0 / 700.0).abs() < 1e-12);
        let c = t.apply(49.5, 349.5);
        assert!(c.norm() < 1e-12);
    }

    #[test]
    fn bad_workspaces_are_rejected() {
        assert!(matches!(
            Workspace::new(0.0, 2.0, 0.1),
            Err(WorkspaceError::InvalidSize { .. })
        ));
        assert!(matches!(
            Workspace::new(f64::NAN, 2.0, 0.1),
            Err(WorkspaceError::InvalidSize { .. })
        ));
        assert!(matches!(
            Workspace::new(3.2, 2.0, 1.0),
            Err(WorkspaceError::InvalidMargin { .. })
        ));
        assert!(matches!(
            Workspace::new(3.2, 2.0, -0.1),
            Err(WorkspaceError::InvalidMargin { .. })
        ));
        assert!(matches!(
            PixelToWorkspace::fit(0, 10, &Workspace::default()),
            Err(WorkspaceError::EmptyImage { .. })
        ));
    }

    #[test]
    fn separation_is_greedy_in_the_given_order() {
        let pts = [
            Vec2::new(0.0, 0.0),
            Vec2::new(0.2, 0.0),  // too close to 0
            Vec2::new(0.35, 0.0), // exactly d_min from 0: accepted
            Vec2::new(1.0, 1.0),
            Vec2::new(-1.0, 0.0),
        ];
        assert_eq!(min_separation(&pts, 0.35, 10).unwrap(), vec![0, 2, 3, 4]);
        assert_eq!(min_separation(&pts, 0.35, 2).unwrap(), vec![0, 2]);
        // Order matters: starting from 0.2 removes both neighbours.
        let reordered = [pts[1], pts[0], pts[2]];
        assert_eq!(min_separation(&reordered, 0.35, 10).unwrap(), vec![0]);
    }

    #[test]
    fn separation_matches_brute_force_on_many_points() {
        let mut state = 99u64;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let pts: Vec<Vec2> = (0..3000)
            .map(|_| Vec2::new(next() * 6.0 - 3.0, next() * 4.0 - 2.0))
            .collect();
        let got = min_separation(&pts, 0.3, usize::MAX).unwrap();
        let mut want: Vec<usize> = Vec::new();
        for (i, p) in pts.iter().enumerate() {
            if want.iter().all(|&j| (pts[j] - p).norm() >= 0.3) {
                want.push(i);
            }
        }
        assert_eq!(got, want);
        assert!(got.len() > 50);
    }

    #[test]
    fn separation_rejects_bad_input() {
        let p = [Vec2::new(0.0, 0.0)];
        for d in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(matches!(
                min_separation(&p, d, 5),
                Err(SeparationError::InvalidDMin(_))
            ));
        }
        assert_eq!(
            min_separation(&p, 0.35, 0),
            Err(SeparationError::ZeroMaxPoints)
        );
        let bad = [Vec2::new(0.0, 0.0), Vec2::new(f64::NAN, 1.0)];
        assert!(matches!(
            min_separation(&bad, 0.35, 5),
            Err(SeparationError::NonFinitePoint { index: 1, .. })
        ));
    }
}
