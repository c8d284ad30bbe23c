//! The timed reference of a formed shape travelling along a [`Path`]
//! (`run --path`, docs/path.md): where the shape's centroid is and how far
//! the shape has turned at each moment, as the samples of one
//! [`swarm_msgs::Motion`] every agent evaluates for itself.
//!
//! 1. The path is kept clear of the walls for the shape's radius
//!    ([`Path::inside`], plus [`WALL_CLEARANCE_M`] for the robots'
//!    bodies), so the shape never reaches a wall whatever its turn.
//! 2. The shape waits [`DWELL_S`] where it stands (its robots turn to
//!    face the way they will set off, `agent/src/reference.rs`). A drawn
//!    stroke is followed from its end nearer the shape; the shape then
//!    goes straight from where it stands to the path's start (the
//!    approach), waits there [`DWELL_S`] so that it settles on the path,
//!    then goes along the path.
//! 3. With `turn`, the shape turns with the path's tangent, measured over
//!    [`TANGENT_SPAN_M`] either side so that a hand's wobble does not spin
//!    it; the turn is counted from the tangent at the path's start, so
//!    the shape starts as it stands.
//! 4. Time: each segment takes `(length + |turn| * radius) / speed`, so no
//!    robot's place moves faster than `speed` (the centroid slows down
//!    where the shape turns).
//! 5. At most [`MAX_MOTION_SAMPLES`] samples: a longer path is resampled
//!    evenly by arc length.

use crate::travel_path::{Path, PathError};
use swarm_msgs::limits::MAX_MOTION_SAMPLES;
use swarm_msgs::{Arena, MotionSample, Vec2};

/// Robot centres stay this far from the walls while travelling, metres:
/// beyond the barrier's 0.085 m (the robot's 0.055 m body and slack), so
/// the walls do not bend the shape.
pub const WALL_CLEARANCE_M: f64 = 0.1;

/// Before it sets off and after the approach, the shape waits this long,
/// seconds (at the path's start: so that it settles on the path).
pub const DWELL_S: f64 = 2.0;

/// The path's tangent (for `--turn-with-path`) is the direction over this
/// much arc length either side, metres.
pub const TANGENT_SPAN_M: f64 = 0.15;

/// How the shape travels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TravelParams {
    /// Fastest speed of any robot's place, m/s.
    pub speed: f64,
    /// Turn with the path's tangent (else keep the orientation).
    pub turn: bool,
    /// Follow the path from its end nearer the shape (a drawn stroke has
    /// no direction); else from its first waypoint (a CSV's order).
    pub nearer_end_first: bool,
}

/// A planned travel: the reference and what its report is measured
/// against.
#[derive(Debug, Clone, PartialEq)]
pub struct TravelPlan {
    /// The placed shape's centroid (the point it turns about), metres.
    pub pivot: Vec2,
    /// Its farthest place from the pivot, metres.
    pub radius: f64,
    /// The path the centroid follows (kept off the walls, in travel order,
    /// without the approach).
    pub path: Path,
    /// How far keeping clear of the walls moved the drawn path, metres.
    pub wall_shift_m: f64,
    /// Length of the straight approach to the path's start, metres.
    pub approach_m: f64,
    /// Seconds after the start at which the shape leaves the path's start
    /// (after the first wait, the approach and the wait there).
    pub on_path_s: f64,
    /// The reference: offsets from the pivot and turns, timed.
    pub samples: Vec<MotionSample>,
}

impl TravelPlan {
    /// Seconds from the start to the end of the reference.
    pub fn duration_s(&self) -> f64 {
        self.samples.last().map_or(0.0, |s| s.t)
    }
}

/// Plans the travel of the shape placed at `placed` along `path` in
/// `arena` (see the module docs).
pub fn plan_travel(
    path: &Path,
    placed: &[Vec2],
    arena: &Arena,
    params: TravelParams,
) -> Result<TravelPlan, PathError> {
    assert!(!placed.is_empty(), "a shape has places");
    assert!(params.speed > 0.0, "a positive speed");
    let pivot = placed.iter().sum::<Vec2>() / placed.len() as f64;
    let radius = placed
        .iter()
        .map(|p| (p - pivot).norm())
        .fold(0.0, f64::max);
    let inside = path.inside(arena, radius, WALL_CLEARANCE_M)?;
    let wall_shift_m = path
        .waypoints()
        .iter()
        .zip(inside.waypoints())
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max);
    let mut way: Vec<Vec2> = inside.waypoints().to_vec();
    if params.nearer_end_first && (way[way.len() - 1] - pivot).norm() < (way[0] - pivot).norm() {
        way.reverse();
    }
    let followed = Path::new(&way)?;
    // Room for the approach and the wait at the start.
    let followed = resample(&followed, MAX_MOTION_SAMPLES - 3)?;
    let approach_m = (followed.waypoints()[0] - pivot).norm();
    let headings = if params.turn {
        tangents(&followed)
    } else {
        vec![0.0; followed.waypoints().len()]
    };
    let mut points: Vec<(Vec2, f64)> = Vec::with_capacity(MAX_MOTION_SAMPLES);
    let approach = approach_m >= 0.01;
    if approach {
        points.push((pivot, 0.0));
    }
    points.extend(
        followed
            .waypoints()
            .iter()
            .zip(&headings)
            .map(|(p, h)| (*p, h - headings[0])),
    );
    let mut samples = Vec::with_capacity(points.len() + 2);
    // The wait before setting off.
    samples.push(MotionSample {
        t: 0.0,
        offset: (points[0].0 - pivot).into(),
        turn: points[0].1,
    });
    let mut t = DWELL_S;
    let mut on_path_s = DWELL_S;
    for (k, (p, turn)) in points.iter().enumerate() {
        if k > 0 {
            let (q, before) = points[k - 1];
            t += ((p - q).norm() + (turn - before).abs() * radius) / params.speed;
        }
        samples.push(MotionSample {
            t,
            offset: (p - pivot).into(),
            turn: *turn,
        });
        if k == 1 && approach {
            // The wait at the path's start: the same sample, later.
            t += DWELL_S;
            on_path_s = t;
            samples.push(MotionSample {
                t,
                offset: (p - pivot).into(),
                turn: *turn,
            });
        }
    }
    Ok(TravelPlan {
        pivot,
        radius,
        path: followed,
        wall_shift_m,
        approach_m,
        on_path_s,
        samples,
    })
}

/// `path` with at most `most` waypoints: itself if it has no more, else
/// that many evenly spaced by arc length (both ends kept).
fn resample(path: &Path, most: usize) -> Result<Path, PathError> {
    if path.waypoints().len() <= most {
        return Ok(path.clone());
    }
    let step = path.length() / (most - 1) as f64;
    let points: Vec<Vec2> = (0..most).map(|k| path.at(k as f64 * step).0).collect();
    Path::new(&points)
}

/// The path's heading at each waypoint, radians, continuous (no jumps of a
/// full turn): the direction from [`TANGENT_SPAN_M`] behind to as far
/// ahead, clamped to the path's ends.
fn tangents(path: &Path) -> Vec<f64> {
    let mut along = 0.0;
    let mut out: Vec<f64> = Vec::with_capacity(path.waypoints().len());
    for (k, p) in path.waypoints().iter().enumerate() {
        if k > 0 {
            along += (p - path.waypoints()[k - 1]).norm();
        }
        let (a, _) = path.at(along - TANGENT_SPAN_M);
        let (b, _) = path.at(along + TANGENT_SPAN_M);
        let d = b - a;
        let mut h = d.y.atan2(d.x);
        if let Some(prev) = out.last() {
            // Unwrap: the nearest angle to the previous heading.
            let tau = std::f64::consts::TAU;
            h += ((prev - h) / tau).round() * tau;
        }
        out.push(h);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use swarm_msgs::Motion;

    fn v(x: f64, y: f64) -> Vec2 {
        Vec2::new(x, y)
    }

    fn square(c: Vec2) -> Vec<Vec2> {
        [v(-0.2, -0.2), v(0.2, -0.2), v(0.2, 0.2), v(-0.2, 0.2)]
            .iter()
            .map(|p| p + c)
            .collect()
    }

    #[test]
    fn the_shape_goes_to_the_nearer_end_then_along_at_speed() {
        let path = Path::new(&[v(0.8, 0.0), v(-0.8, 0.0)]).unwrap();
        let params = TravelParams {
            speed: 0.1,
            turn: false,
            nearer_end_first: true,
        };
        let plan = plan_travel(&path, &square(v(-0.8, 0.3)), &Arena::default(), params).unwrap();
        // Starts at (-0.8, 0): 0.3 m below the shape's centroid.
        assert!((plan.approach_m - 0.3).abs() < 1e-9);
        assert!((plan.on_path_s - 3.0 - 2.0 * DWELL_S).abs() < 1e-9);
        assert!((plan.duration_s() - (0.3 + 1.6) / 0.1 - 2.0 * DWELL_S).abs() < 1e-9);
        let last = plan.samples.last().unwrap();
        assert!((last.offset[0] - 1.6).abs() < 1e-9 && (last.offset[1] + 0.3).abs() < 1e-9);
        assert!(plan.samples.iter().all(|s| s.turn == 0.0));
        // As every agent evaluates it: the centroid moves at 0.1 m/s.
        let m = Motion::new(1, 2.0, plan.pivot.into(), 0, &plan.samples);
        let s = m.at(2.0 + 2.0 * DWELL_S + 10.0);
        assert!((s.velocity[0] - 0.1).abs() < 1e-9 && s.velocity[1].abs() < 1e-9);
    }

    #[test]
    fn turning_with_the_path_slows_the_corner_and_keeps_the_wall_clearance() {
        // An L along the bottom wall, then up the right one: kept inside.
        let path = Path::new(&[v(-1.6, -1.0), v(1.6, -1.0), v(1.6, 1.0)]).unwrap();
        let arena = Arena::default();
        let params = TravelParams {
            speed: 0.1,
            turn: true,
            nearer_end_first: false,
        };
        let plan = plan_travel(&path, &square(v(0.0, 0.0)), &arena, params).unwrap();
        let keep = plan.radius + WALL_CLEARANCE_M;
        for w in plan.path.waypoints() {
            assert!(arena.contains_disc(w.x, w.y, keep - 1e-9), "{w:?}");
        }
        assert!(plan.wall_shift_m > 0.5);
        // A quarter turn left, reached at the end.
        let turn = plan.samples.last().unwrap().turn;
        assert!((turn - std::f64::consts::FRAC_PI_2).abs() < 1e-6, "{turn}");
        // No place moves faster than the speed.
        for w in plan.samples.windows(2) {
            let dt = w[1].t - w[0].t;
            let d = (Vec2::from(w[1].offset) - Vec2::from(w[0].offset)).norm();
            let fastest = d + (w[1].turn - w[0].turn).abs() * plan.radius;
            assert!(fastest <= params.speed * dt + 1e-9);
        }
        assert!(plan.samples.len() <= MAX_MOTION_SAMPLES);
    }

    #[test]
    fn a_long_path_is_resampled_to_fit_one_motion() {
        let points: Vec<Vec2> = (0..300)
            .map(|k| v(-1.0 + k as f64 * 0.006, 0.3 * (k as f64 * 0.05).sin()))
            .collect();
        let path = Path::new(&points).unwrap();
        let params = TravelParams {
            speed: 0.1,
            turn: true,
            nearer_end_first: true,
        };
        let plan = plan_travel(&path, &square(v(0.0, 0.0)), &Arena::default(), params).unwrap();
        assert!(plan.samples.len() <= MAX_MOTION_SAMPLES);
        assert!((plan.path.length() - path.length()).abs() < 0.02 * path.length());
    }
}
