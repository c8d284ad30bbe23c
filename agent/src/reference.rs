//! The shared reference a robot follows while the formed shape travels
//! (docs/path.md): the coordinator's [`Motion`], received once, evaluated
//! here at the simulated time of the robot's own pose.
//!
//! The robot's place `q_i` (its assignment's `target`) moves with the
//! shape, `pivot + r(t) + R(phi(t)) (q_i - pivot)`, and its neighbours'
//! placed offsets `q_i - q_j` turn with it, `R(phi(t)) (q_i - q_j)`; the
//! law runs on that moved assignment unchanged, and the place's own
//! velocity is added to its output as a feed-forward term. No neighbour's
//! or coordinator's message is read per step: the motion is a function of
//! time every robot evaluates alike.
//!
//! While the shape moves, the law is evaluated at each robot's point
//! projected ahead of its centre (the point the unicycle map moves
//! exactly, [`crate::unicycle`]) rather than at the centre: a centre can
//! only move along its heading, and with the formation's high gains its
//! sideways corrections set the heading swinging (seen: wheels at their
//! limit, edges 0.03 m off while travelling). Robots travelling together
//! share one heading, so their projected points stand as their centres
//! do. The look-ahead is faded in over [`LEAD_RAMP_S`] whenever the
//! reference starts moving and out over as long after it stops (at its
//! end, and where it waits at the path's start), so that at rest the
//! centres settle on the exact edge lengths again.

/// How much of the law's own (feedback) velocity is kept at full
/// look-ahead. At the projected point the law is a plain first-order loop
/// `u = -K e` stepped every 0.033 s, stable only for `K dt < 2`, and the
/// formation's gains sum to `K` of about 60 1/s over a robot's edges
/// (distance and displacement terms, six neighbours): at full gain the
/// robots' commands alternate step by step. Half the gain steps it
/// without overshoot; the feed-forward carries the motion itself.
pub const MOVING_FEEDBACK: f64 = 0.5;

/// Seconds over which the look-ahead fades in and out.
pub const LEAD_RAMP_S: f64 = 1.0;

/// An assignment moved by the motion at one moment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Moved {
    /// The assignment with its place and offsets moved.
    pub assignment: Assignment,
    /// The place's velocity, m/s (the feed-forward term).
    pub feed_forward: [f64; 2],
    /// How much of the projection distance to look ahead, 0 to 1.
    pub lead: f64,
    /// While the reference waits (before its start, at the path's start),
    /// the direction its place will set off in, radians: a unicycle
    /// turns to it in place first, so it never sets off backwards.
    pub set_off: Option<f64>,
}

impl Moved {
    /// The factor on the law's velocity: from 1 at rest down to
    /// [`MOVING_FEEDBACK`] at full look-ahead.
    pub fn feedback_scale(&self) -> f64 {
        1.0 - (1.0 - MOVING_FEEDBACK) * self.lead
    }
}

use swarm_msgs::{Assignment, Motion, Role};

/// The motion a robot holds (none until the coordinator sends one).
#[derive(Debug, Clone, Default)]
pub struct Reference {
    motion: Option<Motion>,
}

impl Reference {
    /// Holds `motion` from now on, if it validates ([`Motion::validate`]);
    /// a refused one leaves the held one in place.
    pub fn set(&mut self, motion: Motion) -> Result<(), &'static str> {
        motion.validate()?;
        self.motion = Some(motion);
        Ok(())
    }

    /// The motion held, if any.
    pub fn motion(&self) -> Option<&Motion> {
        self.motion.as_ref()
    }

    /// `assignment` moved by the motion at simulated time `time_s`, with
    /// the feed-forward velocity of the robot's place (m/s), when the
    /// motion is of this assignment's epoch and the robot holds a place
    /// in the formation; None otherwise (parked and idle robots stay put).
    pub fn apply(&self, assignment: &Assignment, time_s: f64) -> Option<Moved> {
        let m = self.motion.as_ref()?;
        if m.epoch != assignment.epoch || assignment.role() != Some(Role::Formation) {
            return None;
        }
        let state = m.at(time_s);
        let (target, feed_forward) = state.place(m.pivot, assignment.target);
        let mut moved = *assignment;
        moved.target = target;
        let count = moved.neighbours().len();
        for n in &mut moved.neighbours[..count] {
            n.offset = state.rotate(n.offset);
        }
        Some(Moved {
            assignment: moved,
            feed_forward,
            lead: lead_at(m, time_s),
            set_off: set_off_at(m, time_s, assignment.target),
        })
    }
}

/// The look-ahead at simulated time `time_s`, 0 to 1: over every run of
/// moving segments of the reference (from `a` to `b`), faded in from `a`
/// and out until [`LEAD_RAMP_S`] after `b`; the largest over the runs.
fn lead_at(m: &Motion, time_s: f64) -> f64 {
    let t = time_s - m.start_s;
    let samples = m.samples();
    let mut lead: f64 = 0.0;
    let mut run_start: Option<f64> = None;
    for (k, w) in samples.windows(2).enumerate() {
        let moving = w[1].offset != w[0].offset || w[1].turn != w[0].turn;
        if moving && run_start.is_none() {
            run_start = Some(w[0].t);
        }
        let last = k + 2 == samples.len();
        if let Some(a) = run_start
            && (!moving || last)
        {
            let b = if moving { w[1].t } else { w[0].t };
            let f = ((t - a) / LEAD_RAMP_S).min((b + LEAD_RAMP_S - t) / LEAD_RAMP_S);
            lead = lead.max(f.clamp(0.0, 1.0));
            run_start = None;
        }
    }
    lead
}

/// A robot within [`SET_OFF_NEAR_M`] of its place and more than
/// [`SET_OFF_ALIGNED_RAD`] off the direction `towards` turns in place:
/// the angular speed to do so (proportional, at most 2 rad/s); None when
/// it is aligned or not at its place yet (the law brings it there).
pub fn turn_in_place(own: [f64; 3], place: [f64; 2], towards: f64) -> Option<f64> {
    let near = (own[0] - place[0]).hypot(own[1] - place[1]) <= SET_OFF_NEAR_M;
    let off = (towards - own[2] + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
        - std::f64::consts::PI;
    (near && off.abs() > SET_OFF_ALIGNED_RAD).then(|| (4.0 * off).clamp(-2.0, 2.0))
}

/// How near its place a waiting robot turns to face the way, metres.
pub const SET_OFF_NEAR_M: f64 = 0.03;

/// A waiting robot this close to the way it will set off is facing it,
/// radians.
pub const SET_OFF_ALIGNED_RAD: f64 = 0.1;

/// While the reference is at rest at `time_s` (before its first sample,
/// or on a segment that does not move), the direction in which the place
/// `q` moves on the next moving segment, radians; None while it moves or
/// after its end.
fn set_off_at(m: &Motion, time_s: f64, q: [f64; 2]) -> Option<f64> {
    let t = time_s - m.start_s;
    let samples = m.samples();
    // The first sample after t; t lies on the segment ending there.
    let k = samples.partition_point(|s| s.t <= t);
    if k >= samples.len() {
        return None;
    }
    let resting = k == 0 || {
        let (a, b) = (samples[k - 1], samples[k]);
        a.offset == b.offset && a.turn == b.turn
    };
    if !resting {
        return None;
    }
    let next = samples[k.max(1)..].iter().position(|s| {
        let at = samples[k.max(1) - 1];
        s.offset != at.offset || s.turn != at.turn
    })?;
    let b = k.max(1) + next;
    let (a, b) = (samples[b - 1], samples[b]);
    let span = (b.t - a.t).max(1e-9);
    let state = swarm_msgs::MotionState {
        offset: a.offset,
        turn: a.turn,
        velocity: [
            (b.offset[0] - a.offset[0]) / span,
            (b.offset[1] - a.offset[1]) / span,
        ],
        turn_rate: (b.turn - a.turn) / span,
    };
    let (_, v) = state.place(m.pivot, q);
    (v[0].hypot(v[1]) > 1e-6).then(|| v[1].atan2(v[0]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use swarm_msgs::{MotionSample, Neighbour};

    fn formation(epoch: u64) -> Assignment {
        let mut a = Assignment::idle(0);
        a.epoch = epoch;
        a.role = Role::Formation as u32;
        a.target = [1.0, 0.0];
        a.neighbour_count = 1;
        a.neighbours[0] = Neighbour {
            robot: 1,
            _reserved: 0,
            desired_distance: 1.0,
            offset: [1.0, 0.0],
        };
        a
    }

    fn quarter_turn(epoch: u64) -> Motion {
        let s = |t, x, turn| MotionSample {
            t,
            offset: [x, 0.0],
            turn,
        };
        Motion::new(
            epoch,
            5.0,
            [0.0, 0.0],
            Motion::FLAG_TURN,
            &[s(0.0, 0.0, 0.0), s(10.0, 1.0, std::f64::consts::FRAC_PI_2)],
        )
    }

    #[test]
    fn the_place_and_the_offsets_move_with_the_shape() {
        let mut r = Reference::default();
        r.set(quarter_turn(2)).unwrap();
        let Moved {
            assignment: moved,
            feed_forward: ff,
            lead,
            ..
        } = r.apply(&formation(2), 15.0 - 1e-9).unwrap();
        assert_eq!(lead, 1.0);
        // At the end: shifted by (1, 0), turned a quarter: (1, 0) -> (1, 1).
        assert!((moved.target[0] - 1.0).abs() < 1e-6 && (moved.target[1] - 1.0).abs() < 1e-6);
        let o = moved.neighbours[0].offset;
        assert!(o[0].abs() < 1e-6 && (o[1] - 1.0).abs() < 1e-6, "{o:?}");
        assert_eq!(moved.neighbours[0].desired_distance, 1.0);
        // Feed-forward: 0.1 m/s along x plus the turn's pi/20 rad/s at 1 m.
        assert!(
            (ff[0] - (0.1 - std::f64::consts::PI / 20.0)).abs() < 1e-6,
            "{ff:?}"
        );
        // Before the start the place is unmoved and at rest.
        let still = r.apply(&formation(2), 0.0).unwrap();
        assert_eq!(
            (still.assignment.target, still.feed_forward),
            ([1.0, 0.0], [0.0, 0.0])
        );
        assert_eq!(still.lead, 0.0);
        // ... and about to set off along +x plus the turn's sideways part.
        let towards = still.set_off.unwrap();
        assert!(
            towards > 0.0 && towards < std::f64::consts::FRAC_PI_2,
            "{towards}"
        );
        assert_eq!(r.apply(&formation(2), 7.0).unwrap().set_off, None);
        // Half faded in, half a ramp after the start; out a ramp after the end.
        assert!(
            (r.apply(&formation(2), 5.0 + LEAD_RAMP_S / 2.0)
                .unwrap()
                .lead
                - 0.5)
                .abs()
                < 1e-9
        );
        assert_eq!(
            r.apply(&formation(2), 15.0 + LEAD_RAMP_S).unwrap().lead,
            0.0
        );
    }

    #[test]
    fn another_epoch_or_a_parked_robot_is_not_moved() {
        let mut r = Reference::default();
        assert!(r.apply(&formation(2), 7.0).is_none());
        r.set(quarter_turn(2)).unwrap();
        assert!(r.apply(&formation(3), 7.0).is_none());
        let mut parked = formation(2);
        parked.role = Role::Park as u32;
        assert!(r.apply(&parked, 7.0).is_none());
        let mut bad = quarter_turn(4);
        bad.start_s = f64::NAN;
        assert!(r.set(bad).is_err());
        assert_eq!(r.motion().map(|m| m.epoch), Some(2));
    }
}
