//! The sketch page's shape in motion (docs/path.md, "On the page"): **Go**
//! along a path drawn over the arena, and **drags** of the formed shape
//! with the mouse or two fingers.
//!
//! Both are the shared reference of `run --path`: one [`Motion`] of the
//! formation's epoch on the swarm-wide `motion` service, a timed rigid
//! motion of the placed shape that every agent evaluates for itself at its
//! own pose's time (`agent/src/reference.rs`). A new motion replaces the
//! one the agents hold ([`crate::runtime::session::Session::publish_motion`]),
//! so a drag is a stream of short motions, each from where the current one
//! has the shape a moment ahead ([`DRAG_LEAD_S`]) to where the hand put
//! it, no place faster than [`DRAG_SPEED_MPS`], at most one every
//! [`DRAG_INTERVAL`]. Each robot still uses only its own pose, its
//! neighbours' poses, its proximity reading and this reference.
//!
//! Every pose of the shape here is relative to where the formation was
//! placed: an offset of its centroid and a turn about it ([`ShapePose`]).

use super::api_error::ApiError;
use super::live::LiveState;
use super::tracker::Verdict;
use crate::runtime::travel::{REALTIME_LEAD_S, TravelMeter, TravelRequest};
use axum::http::StatusCode;
use planner::formation::Formation;
use planner::travel_path::{Path, PathError};
use planner::travel_plan::{TravelParams, TravelPlan, WALL_CLEARANCE_M, plan_travel};
use serde::{Deserialize, Serialize};
use std::time::{Duration, Instant};
use swarm_msgs::limits::MAX_MOTION_SAMPLES;
use swarm_msgs::{Arena, Motion, MotionSample, Vec2};

/// The page's speed when it names none, m/s (as `run --path`).
pub const DEFAULT_SPEED_MPS: f64 = 0.1;

/// The fastest a path may be travelled, m/s: as `run --path --speed`
/// (its reference stays under the formation's speed cap of 0.15 m/s).
pub const MAX_SPEED_MPS: f64 = 0.12;

/// The fastest any place of a dragged shape moves, m/s.
pub const DRAG_SPEED_MPS: f64 = 0.12;

/// A drag's new motion agrees with the one it replaces until this long
/// after the newest snapshot, simulated seconds: the agents take it a step
/// or two later and see no jump.
pub const DRAG_LEAD_S: f64 = 0.15;

/// At most one drag motion this often (later moves wait and the newest is
/// sent).
pub const DRAG_INTERVAL: Duration = Duration::from_millis(100);

/// A drag motion keeps this much of its past, simulated seconds, so that
/// the agents' look-ahead, which fades in over the first second of a
/// moving run, stays in while the hand keeps moving.
const DRAG_HISTORY_S: f64 = 3.0;

/// A shape not at the path's end this long after the reference ended is
/// given up as stuck, simulated seconds.
const ARRIVE_LIMIT_S: f64 = 30.0;

/// A dragged shape has formed again once it holds its edges (the
/// tracker's criterion) and every robot stands this close to its moved
/// place, metres: its edges hold long before a shape that lagged behind
/// the hand has crept the last centimetres to where it was put.
pub const SETTLED_M: f64 = 0.03;

/// The most points a drawn path may have.
pub const MAX_PATH_POINTS: usize = 4096;

/// Where the shape stands relative to its placement: its centroid
/// shifted by `offset` (metres) and the shape turned by `turn` (radians,
/// counter-clockwise) about it.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct ShapePose {
    pub offset: [f64; 2],
    pub turn: f64,
}

impl ShapePose {
    fn of(m: &Motion, t: f64) -> Self {
        let s = m.at(t);
        Self {
            offset: s.offset,
            turn: s.turn,
        }
    }

    fn sample(self, t: f64) -> MotionSample {
        MotionSample {
            t,
            offset: self.offset,
            turn: self.turn,
        }
    }

    /// `[x, y, turn]`, as a frame carries it.
    pub fn triple(self) -> [f64; 3] {
        [self.offset[0], self.offset[1], self.turn]
    }
}

/// The shape's centroid as placed and its farthest place from it.
fn centre_and_radius(f: &Formation) -> (Vec2, f64) {
    let n = f.placed.len().max(1) as f64;
    let c = f.placed.iter().sum::<Vec2>() / n;
    let r = f.placed.iter().map(|p| (p - c).norm()).fold(0.0, f64::max);
    (c, r)
}

/// The placed shape moved to `pose` (its places, in target order).
fn moved_places(f: &Formation, pivot: Vec2, pose: ShapePose) -> Vec<Vec2> {
    moved_places_of(&f.placed, pivot, pose)
}

/// The places `placed` turned about `pivot` and shifted by `pose`.
fn moved_places_of(placed: &[Vec2], pivot: Vec2, pose: ShapePose) -> Vec<Vec2> {
    let rot = nalgebra::Rotation2::new(pose.turn);
    let off = Vec2::from(pose.offset);
    placed
        .iter()
        .map(|q| pivot + off + rot * (q - pivot))
        .collect()
}

/// A path the page drew (arena metres) and how fast to go.
#[derive(Debug, Clone, Deserialize)]
pub struct PathRequest {
    pub points: Vec<[f64; 2]>,
    #[serde(default)]
    pub speed: Option<f64>,
}

/// A drag's new pose of the shape; `release`: the hand let go.
#[derive(Debug, Clone, Copy, Deserialize)]
pub struct DragRequest {
    pub offset: [f64; 2],
    pub turn: f64,
    #[serde(default)]
    pub release: bool,
}

/// The sentence for a path the planner cannot use.
fn path_error(e: &PathError) -> ApiError {
    match e {
        PathError::TooShort(_) => ApiError::drawing(
            "Your path is a single point: draw a line across the arena for the shape to follow",
        ),
        PathError::ShapeTooLarge { .. } => ApiError::drawing(
            "Your shape is too big to travel inside the arena: draw a smaller shape, press Done, then draw the path again",
        ),
        other => ApiError::drawing(format!("The path cannot be followed: {other}")),
    }
    .with_detail(e.to_string())
}

/// Checks a drawn path: at most [`MAX_PATH_POINTS`] points, every one
/// finite and inside `arena`.
pub fn check_path(req: &PathRequest, arena: &Arena) -> Result<(Path, f64), ApiError> {
    if req.points.len() > MAX_PATH_POINTS {
        return Err(ApiError::bad_request(format!(
            "The path has {} points, more than {MAX_PATH_POINTS}: draw a shorter one",
            req.points.len()
        )));
    }
    if let Some((k, p)) = req
        .points
        .iter()
        .enumerate()
        .find(|(_, p)| !(p[0].is_finite() && p[1].is_finite() && arena.contains(p[0], p[1])))
    {
        return Err(ApiError::drawing(format!(
            "Your path leaves the arena (point {} at x {:.2} m, y {:.2} m): draw it inside the arena",
            k + 1,
            p[0],
            p[1]
        )));
    }
    let speed = req.speed.unwrap_or(DEFAULT_SPEED_MPS);
    if !(speed.is_finite() && speed > 0.0 && speed <= MAX_SPEED_MPS) {
        return Err(ApiError::bad_request(format!(
            "A speed of {speed} m/s cannot be followed: choose one above 0 and at most {MAX_SPEED_MPS} m/s"
        )));
    }
    let points: Vec<Vec2> = req.points.iter().map(|p| Vec2::new(p[0], p[1])).collect();
    let path = Path::new(&points).map_err(|e| path_error(&e))?;
    Ok((path, speed))
}

/// How a travel along a drawn path ended.
#[derive(Debug, Clone, Copy, PartialEq)]
enum PathEnd {
    Arrived(f64),
    OutOfTime,
}

struct PathRun {
    plan: TravelPlan,
    request: TravelRequest,
    meter: TravelMeter,
    end: Option<PathEnd>,
}

struct DragRun {
    /// The hand let go (the newest pose is the last).
    released: bool,
    /// A pose not sent yet (it came sooner than [`DRAG_INTERVAL`]).
    pending: Option<ShapePose>,
    /// The newest pose sent.
    target: ShapePose,
    last_sent: Instant,
    /// After the release, once the reference stood still: the formation
    /// is followed afresh (the caller's tracker) until it forms again.
    reforming: bool,
    /// It formed again where it was put ([`SETTLED_M`]).
    settled: bool,
}

enum Kind {
    Path(Box<PathRun>),
    Drag(DragRun),
}

/// What a step of the motion asks of the swarm thread.
#[derive(Debug, Default)]
pub struct StepOutcome {
    /// What the page is told instead of the tracker's verdict.
    pub verdict: Option<Verdict>,
    /// The travel ended: its report (a [`crate::runtime::report::TravelReport`]).
    pub travel_report: Option<serde_json::Value>,
    /// The dragged shape came to rest: follow the formation afresh until
    /// it forms again.
    pub follow_afresh: bool,
    /// The dragged shape formed again where it was put (once): its report
    /// is due.
    pub settled: bool,
}

/// The motion of the formation in force (one epoch).
pub struct Moving {
    pub epoch: u64,
    pivot: Vec2,
    radius: f64,
    /// The formation's places as placed, in target order.
    placed: Vec<Vec2>,
    /// The motion the agents hold.
    motion: Motion,
    kind: Kind,
}

impl Moving {
    /// The shape's pose at simulated time `t`.
    pub fn pose_at(&self, t: f64) -> ShapePose {
        ShapePose::of(&self.motion, t)
    }

    /// The motion the agents hold.
    pub fn motion(&self) -> &Motion {
        &self.motion
    }

    /// Whether a travel along a path is under way (not arrived).
    pub fn travelling(&self) -> bool {
        matches!(&self.kind, Kind::Path(p) if p.end.is_none())
    }

    /// Whether the hand still holds the shape.
    pub fn dragging(&self) -> bool {
        matches!(&self.kind, Kind::Drag(d) if !d.released)
    }

    /// Plans the travel of `formation` (of its epoch), standing at `base`,
    /// along `path` at `speed`, starting [`REALTIME_LEAD_S`] after `now_s`
    /// (the agents hold the motion by then). Returns the motion to publish
    /// (in [`Moving::motion`]) and what the page is told.
    pub fn travel(
        formation: &Formation,
        base: ShapePose,
        path: &Path,
        speed: f64,
        arena: &Arena,
        now_s: f64,
        contacts: u64,
    ) -> Result<(Self, serde_json::Value), ApiError> {
        let epoch = formation.epoch;
        let (pivot, radius) = centre_and_radius(formation);
        let params = TravelParams {
            speed,
            turn: false,
            nearer_end_first: true,
        };
        let moved = moved_places(formation, pivot, base);
        let plan = plan_travel(path, &moved, arena, params).map_err(|e| path_error(&e))?;
        // The plan is about the moved shape (its pivot is the moved
        // centroid, pivot + base.offset); the agents' motion is about the
        // placed one: the same offsets shifted by the base, the turns
        // added to its turn.
        let samples: Vec<MotionSample> = plan
            .samples
            .iter()
            .map(|s| MotionSample {
                t: s.t,
                offset: [s.offset[0] + base.offset[0], s.offset[1] + base.offset[1]],
                turn: s.turn + base.turn,
            })
            .collect();
        let start_s = now_s + REALTIME_LEAD_S;
        let motion = Motion::new(epoch, start_s, pivot.into(), 0, &samples);
        let meter = TravelMeter::new(&plan, motion, contacts);
        let start = plan.path.waypoints()[0];
        let answer = serde_json::json!({
            "epoch": epoch,
            "path": plan.path.waypoints().iter().map(|p| [p.x, p.y]).collect::<Vec<_>>(),
            "from": [pivot.x + base.offset[0], pivot.y + base.offset[1]],
            "start": [start.x, start.y],
            "length_m": plan.path.length(),
            "wall_shift_m": plan.wall_shift_m,
            "duration_s": plan.duration_s(),
            "speed_mps": speed,
        });
        let request = TravelRequest {
            path: path.clone(),
            params,
            source: "the path drawn on the page".into(),
        };
        Ok((
            Self {
                epoch,
                pivot,
                radius,
                placed: formation.placed.clone(),
                motion,
                kind: Kind::Path(Box::new(PathRun {
                    plan,
                    request,
                    meter,
                    end: None,
                })),
            },
            answer,
        ))
    }

    /// A drag of `formation` (of its epoch) begins, the shape at `base`
    /// at simulated time `now_s`: a motion holding it there.
    pub fn drag(formation: &Formation, base: ShapePose, now_s: f64) -> Self {
        let epoch = formation.epoch;
        let (pivot, radius) = centre_and_radius(formation);
        let motion = Motion::new(epoch, now_s, pivot.into(), 0, &[base.sample(0.0)]);
        Self {
            epoch,
            pivot,
            radius,
            placed: formation.placed.clone(),
            motion,
            kind: Kind::Drag(DragRun {
                released: false,
                pending: None,
                target: base,
                last_sent: Instant::now() - DRAG_INTERVAL,
                reforming: false,
                settled: false,
            }),
        }
    }

    /// `pose` kept inside `arena`: the shape's centroid at least its radius
    /// plus [`WALL_CLEARANCE_M`] from every wall, or, along an axis where
    /// the shape has no such room, no nearer the walls than where it
    /// stands now (at `now_s`).
    pub fn clamp(&self, pose: ShapePose, arena: &Arena, now_s: f64) -> ShapePose {
        let keep = self.radius + WALL_CLEARANCE_M;
        let here = self.pose_at(now_s);
        let axis = |want: f64, centre: f64, cur: f64, lo: f64, hi: f64| {
            let (lo, hi) = (lo + keep - centre, hi - keep - centre);
            if lo <= hi {
                want.clamp(lo.min(cur), hi.max(cur))
            } else {
                cur
            }
        };
        let finite = |v: f64, or: f64| if v.is_finite() { v } else { or };
        ShapePose {
            offset: [
                axis(
                    finite(pose.offset[0], here.offset[0]),
                    self.pivot.x,
                    here.offset[0],
                    arena.x_min,
                    arena.x_max,
                ),
                axis(
                    finite(pose.offset[1], here.offset[1]),
                    self.pivot.y,
                    here.offset[1],
                    arena.y_min,
                    arena.y_max,
                ),
            ],
            turn: finite(pose.turn, here.turn),
        }
    }

    /// The hand moved the shape to `pose` (already [`Moving::clamp`]ed),
    /// or let go there (`release`). True when a new motion is to be
    /// published now ([`Moving::motion`]); otherwise it waits for
    /// [`Moving::drag_due`].
    pub fn drag_to(&mut self, pose: ShapePose, release: bool, now_s: f64) -> bool {
        let Kind::Drag(d) = &mut self.kind else {
            return false;
        };
        d.released = release;
        d.reforming = false;
        d.settled = false;
        d.pending = Some(pose);
        if release || d.last_sent.elapsed() >= DRAG_INTERVAL {
            self.send_pending(now_s);
            return true;
        }
        false
    }

    /// Whether a drag pose waits and may be sent now.
    pub fn drag_due(&self) -> bool {
        matches!(&self.kind, Kind::Drag(d) if d.pending.is_some() && d.last_sent.elapsed() >= DRAG_INTERVAL)
    }

    /// Makes the motion towards the pending drag pose (see the module
    /// docs): the current motion's past and its pose [`DRAG_LEAD_S`] after
    /// `now_s`, then the pose, reached with no place faster than
    /// [`DRAG_SPEED_MPS`].
    pub fn send_pending(&mut self, now_s: f64) {
        let Kind::Drag(d) = &mut self.kind else {
            return;
        };
        let Some(target) = d.pending.take() else {
            return;
        };
        let m = &self.motion;
        let cut = now_s + DRAG_LEAD_S - m.start_s;
        let here = ShapePose::of(m, m.start_s + cut);
        let mut samples: Vec<MotionSample> = m
            .samples()
            .iter()
            .copied()
            .filter(|s| s.t < cut && s.t >= cut - DRAG_HISTORY_S)
            .collect();
        samples.push(here.sample(cut));
        let dist = (Vec2::from(target.offset) - Vec2::from(here.offset)).norm();
        let span =
            ((dist + (target.turn - here.turn).abs() * self.radius) / DRAG_SPEED_MPS).max(0.05);
        samples.push(target.sample(cut + span));
        let skip = samples.len().saturating_sub(MAX_MOTION_SAMPLES);
        self.motion = Motion::new(self.epoch, m.start_s, m.pivot, m.flags, &samples[skip..]);
        d.target = target;
        d.last_sent = Instant::now();
    }

    /// Where the hand put the shape (the newest drag pose), if dragged.
    pub fn drag_target(&self) -> Option<ShapePose> {
        match &self.kind {
            Kind::Drag(d) => Some(d.pending.unwrap_or(d.target)),
            Kind::Path(_) => None,
        }
    }

    /// Whether the shape stands still where it was sent: the travel
    /// ended, or the drag was let go and the reference came to rest.
    pub fn at_rest(&self, t: f64) -> bool {
        match &self.kind {
            Kind::Path(p) => p.end.is_some(),
            Kind::Drag(d) => d.released && d.pending.is_none() && t >= self.motion.end_s(),
        }
    }

    /// One step at simulated time `t`: the formation's robots at
    /// `positions` (target order), the worst edge error `err`, the sim's
    /// contact count; `tracker`: the verdict of the formation's tracker.
    pub fn step(
        &mut self,
        t: f64,
        positions: &[Vec2],
        err: f64,
        contacts: u64,
        tracker: &Verdict,
    ) -> StepOutcome {
        let mut out = StepOutcome::default();
        let motion_end = self.motion.end_s();
        let place = moved_places_of(&self.placed, self.pivot, self.pose_at(t));
        let farthest = positions
            .iter()
            .zip(&place)
            .map(|(p, q)| (p - q).norm())
            .fold(0.0, f64::max);
        match &mut self.kind {
            Kind::Path(p) => {
                if p.end.is_none() {
                    if p.meter.step(t, positions, err, contacts) {
                        p.end = Some(PathEnd::Arrived(t));
                    } else if t > motion_end + ARRIVE_LIMIT_S {
                        p.end = Some(PathEnd::OutOfTime);
                    }
                    if let Some(end) = p.end {
                        let (arrived, text) = match end {
                            PathEnd::Arrived(at) => (
                                Some(at),
                                format!("arrived at its end in {:.1} s", at - self.motion.start_s),
                            ),
                            PathEnd::OutOfTime => (
                                None,
                                format!(
                                    "not at its end {ARRIVE_LIMIT_S:.0} s after the reference ended"
                                ),
                            ),
                        };
                        let report = p
                            .meter
                            .report(&p.plan, &p.request, self.epoch, arrived, text);
                        out.travel_report =
                            Some(serde_json::to_value(&report).expect("a report serializes"));
                    }
                }
                out.verdict = Some(path_verdict(p, t, err));
            }
            Kind::Drag(d) => {
                if !d.released {
                    out.verdict = Some(Verdict {
                        state: LiveState::Moving,
                        text: "The robots follow your hand: let go where the shape should stand"
                            .into(),
                        worst_edge_m: err,
                    });
                } else if !d.reforming && (d.pending.is_some() || t < motion_end) {
                    out.verdict = Some(Verdict {
                        state: LiveState::Moving,
                        text: "The robots take the shape to where you put it".into(),
                        worst_edge_m: err,
                    });
                } else if !d.reforming {
                    d.reforming = true;
                    out.follow_afresh = true;
                    out.verdict = Some(Verdict {
                        state: LiveState::Moving,
                        text: "The robots settle into the shape where you put it".into(),
                        worst_edge_m: err,
                    });
                } else if tracker.state == LiveState::Formed && (d.settled || farthest <= SETTLED_M)
                {
                    out.settled = !d.settled;
                    d.settled = true;
                    out.verdict = Some(Verdict {
                        text: tracker
                            .text
                            .replacen("Formed in", "Moved, and formed again in", 1),
                        ..tracker.clone()
                    });
                } else if tracker.state == LiveState::Formed {
                    out.verdict = Some(Verdict {
                        state: LiveState::Moving,
                        text: format!(
                            "The robots settle into the shape where you put it: {:.0} cm to go",
                            (farthest * 100.0).ceil()
                        ),
                        worst_edge_m: err,
                    });
                }
            }
        }
        out
    }
}

/// What the page says while the shape travels along its path.
fn path_verdict(p: &PathRun, t: f64, err: f64) -> Verdict {
    let m = p.meter.reference();
    let cm = |v: f64| v * 100.0;
    let (state, text) = match p.end {
        Some(PathEnd::Arrived(at)) => (
            LiveState::Arrived,
            format!(
                "Arrived in {:.1} s: the shape's centre kept within {:.1} cm of your path, every link within {:.1} cm of its length, {} contacts",
                at - m.start_s,
                cm(p.meter.centroid_error_max()),
                cm(p.meter.edge_error_max()),
                p.meter.contacts()
            ),
        ),
        Some(PathEnd::OutOfTime) => (
            LiveState::Stuck,
            "The shape did not reach the end of your path: draw a path with more room, or draw again"
                .to_string(),
        ),
        None => {
            let on_path = m.start_s + p.plan.on_path_s;
            let text = if t < on_path {
                "Travelling: going to the start of your path".to_string()
            } else if t < m.end_s() {
                let share = ((t - on_path) / (m.end_s() - on_path).max(1e-9)).clamp(0.0, 1.0);
                format!(
                    "Travelling along your path: {:.0}% of {:.1} m",
                    share * 100.0,
                    p.plan.path.length()
                )
            } else {
                "Travelling: arriving at the end of your path".to_string()
            };
            (LiveState::Travelling, text)
        }
    };
    Verdict {
        state,
        text,
        worst_edge_m: err,
    }
}

/// The refusal of a motion while the shape has not formed.
pub fn not_formed() -> ApiError {
    ApiError::new(
        StatusCode::CONFLICT,
        "The shape has not formed yet: wait until the status says Formed, then press Go",
    )
}

/// The refusal of a drag or Go while the shape travels along a path.
pub fn still_travelling() -> ApiError {
    ApiError::new(
        StatusCode::CONFLICT,
        "The shape is still travelling along your path: wait until it has arrived",
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use planner::formation::{FormationParams, plan_formation};

    fn square() -> Formation {
        let q = [
            Vec2::new(-0.3, -0.3),
            Vec2::new(0.3, -0.3),
            Vec2::new(0.3, 0.3),
            Vec2::new(-0.3, 0.3),
        ];
        plan_formation(&q, &q, &[], &FormationParams::default()).unwrap()
    }

    fn arena() -> Arena {
        Arena::centered(3.2, 2.0).unwrap()
    }

    #[test]
    fn a_drag_is_continuous_speed_limited_and_kept_off_the_walls() {
        let f = square();
        let mut m = Moving::drag(&f, ShapePose::default(), 10.0);
        assert_eq!(m.pose_at(10.0), ShapePose::default());
        // Far right: clamped so the shape keeps its radius plus 0.1 m from the wall.
        let want = m.clamp(
            ShapePose {
                offset: [5.0, 0.0],
                turn: 0.0,
            },
            &arena(),
            10.0,
        );
        let keep = 0.3 * 2f64.sqrt() + WALL_CLEARANCE_M;
        assert!((want.offset[0] - (1.6 - keep)).abs() < 1e-9, "{want:?}");
        assert!(m.drag_to(want, false, 10.0));
        // Unchanged until the lead, then no faster than the drag speed.
        assert_eq!(m.pose_at(10.0 + DRAG_LEAD_S).offset[0], 0.0);
        let later = m.pose_at(11.0 + DRAG_LEAD_S).offset[0];
        assert!((later - DRAG_SPEED_MPS).abs() < 1e-9, "{later}");
        // A second move at once waits for the interval, then starts from
        // where the first had the shape.
        let next = ShapePose {
            offset: [0.2, 0.2],
            turn: 0.5,
        };
        assert!(!m.drag_to(next, false, 10.5));
        assert!(!m.drag_due());
        std::thread::sleep(DRAG_INTERVAL);
        assert!(m.drag_due());
        let before = m.pose_at(10.5 + DRAG_LEAD_S);
        m.send_pending(10.5);
        let after = m.pose_at(10.5 + DRAG_LEAD_S);
        assert!((before.offset[0] - after.offset[0]).abs() < 1e-9);
        assert_eq!(m.motion().validate(), Ok(()));
        assert!(!m.at_rest(100.0), "not let go");
        assert!(m.drag_to(next, true, 10.6));
        assert!(m.at_rest(m.motion().end_s()));
        assert_eq!(m.pose_at(m.motion().end_s()), next);
    }

    #[test]
    fn a_path_is_planned_from_where_the_shape_stands() {
        let f = square();
        let base = ShapePose {
            offset: [-0.5, 0.0],
            turn: 0.3,
        };
        let req = PathRequest {
            points: vec![[-0.5, 0.0], [0.5, 0.0]],
            speed: None,
        };
        let (path, speed) = check_path(&req, &arena()).unwrap();
        let (m, answer) = Moving::travel(&f, base, &path, speed, &arena(), 5.0, 0).unwrap();
        // At the start it stands where it was (the base), turned as it was.
        let start = m.pose_at(5.0);
        assert!((start.offset[0] + 0.5).abs() < 1e-9 && (start.turn - 0.3).abs() < 1e-9);
        let end = m.pose_at(m.motion().end_s());
        assert!((end.offset[0] - 0.5).abs() < 1e-9, "{end:?}");
        assert!((end.turn - 0.3).abs() < 1e-9);
        assert!(answer["length_m"].as_f64().unwrap() > 0.9);
        assert!(m.travelling());
    }

    #[test]
    fn bad_paths_are_refused_in_plain_words() {
        let one = PathRequest {
            points: vec![[0.1, 0.1]],
            speed: None,
        };
        let e = check_path(&one, &arena()).unwrap_err();
        assert!(e.error.contains("single point"), "{}", e.error);
        let out = PathRequest {
            points: vec![[0.0, 0.0], [2.5, 0.0]],
            speed: None,
        };
        let e = check_path(&out, &arena()).unwrap_err();
        assert!(e.error.contains("leaves the arena"), "{}", e.error);
        let fast = PathRequest {
            points: vec![[0.0, 0.0], [0.5, 0.0]],
            speed: Some(3.0),
        };
        assert!(
            check_path(&fast, &arena())
                .unwrap_err()
                .error
                .contains("speed")
        );
    }
}
