//! Getting round a robot that does not move out of the way.
//!
//! The barrier certificate ([`crate::barrier`]) only removes the part of the
//! velocity that would close in on another robot. When the formation law
//! pulls a robot straight at one that stays put (a dead agent's robot, or a
//! parked one), what is left is close to zero and the robot waits there for
//! ever: the well-known deadlock of barrier certificates (Wang, Ames and
//! Egerstedt, "Safety barrier certificates for collisions-free multirobot
//! systems", 2017, section V). The usual way out, taken here, is a
//! right-hand rule: when the barrier has all but stopped a robot that wants
//! to move ([`blocked`]), the part of its nominal velocity that points at a
//! close robot is turned partly sideways ([`deflect`]), so the robot slides
//! round the other: on the side its nominal velocity already passes it,
//! and on the other's right-hand side when it drives at it head on, so two
//! robots that meet head on both pass on the right instead of blocking
//! each other.
//!
//! Why not the right-hand side always: a robot heading through the gap
//! between two robots passes one of them on its left. Turned to that one's
//! right, it was turned across its own way and into that robot; with the
//! other one's deflection pushing back, the two cancelled and the robot
//! rocked in place for good (500 robots on a lattice, seed 1: one robot
//! 0.45 m from its target after 300 s, between two neighbours 0.41 m
//! apart, which leave room to pass).

/// How far beyond the safety radius the deflection starts, metres: it grows
/// from nothing there to its full size at the safety radius.
pub const DEFLECTION_BAND_M: f64 = 0.15;

use crate::barrier::{self, Constraints, Filtered};
use crate::law;

/// The barrier's filtered velocity for `nominal`, or, when that leaves the
/// robot held up ([`blocked`]), the barrier's velocity for the nominal
/// deflected round the robots at `offsets()` ([`deflect`]). `offsets` is
/// called only then, so the common step reads the proximity once.
pub fn solve_or_slide<I: IntoIterator<Item = [f64; 2]>>(
    nominal: [f64; 2],
    constraints: &Constraints,
    offsets: impl FnOnce() -> I,
    safety_radius: f64,
    cap: f64,
) -> Filtered {
    let filtered = barrier::solve(nominal, constraints, cap);
    if !blocked(nominal, filtered.u) {
        return filtered;
    }
    let side = deflect(nominal, offsets(), safety_radius);
    barrier::solve(law::saturate(side, cap), constraints, cap)
}

/// Below this fraction of the nominal speed left by the barrier, the robot
/// counts as held up.
pub const BLOCKED_FRACTION: f64 = 0.3;
/// Nominal speeds below this (m/s) are a robot at rest, not a held-up one.
const MOVING_M_S: f64 = 0.01;

/// Whether the barrier has all but stopped a robot that wants to move:
/// `filtered` (the barrier's output) is under [`BLOCKED_FRACTION`] of
/// `nominal`'s speed. Only then is the deflection applied, so robots that
/// pass each other freely move exactly as the law says.
pub fn blocked(nominal: [f64; 2], filtered: [f64; 2]) -> bool {
    let want = nominal[0].hypot(nominal[1]);
    want > MOVING_M_S && filtered[0].hypot(filtered[1]) < BLOCKED_FRACTION * want
}

/// Within this angle of a robot's direction (sine of it), a robot drives
/// at it head on and keeps right; further off, it passes on the side it
/// points to. 15 degrees.
pub const HEAD_ON_SIN: f64 = 0.26;

/// Adds to `nominal` a sideways velocity past each robot it drives at:
/// for a robot at offset `d` (from this one, metres) closer than
/// `safety_radius + DEFLECTION_BAND_M`, the component c = nominal . d/|d|
/// (when positive) adds `weight * c` along d/|d| turned 90 degrees: to the
/// side `nominal` points past the robot when it points more than
/// [`HEAD_ON_SIN`] off it, clockwise (the other's right-hand side) when
/// nearer head on; `weight` goes linearly from 0 at the band's edge to 1
/// at the safety radius. Velocities that do not point at a close robot are
/// returned unchanged, so a formed, spread-out swarm never sees it.
pub fn deflect(
    nominal: [f64; 2],
    offsets: impl IntoIterator<Item = [f64; 2]>,
    safety_radius: f64,
) -> [f64; 2] {
    let reach = safety_radius + DEFLECTION_BAND_M;
    let mut out = nominal;
    for d in offsets {
        let dist = d[0].hypot(d[1]);
        if !(dist > 1e-9 && dist < reach) {
            continue;
        }
        let dir = [d[0] / dist, d[1] / dist];
        let toward = nominal[0] * dir[0] + nominal[1] * dir[1];
        if toward <= 0.0 {
            continue;
        }
        let weight = ((reach - dist) / DEFLECTION_BAND_M).clamp(0.0, 1.0);
        // Positive: `nominal` points to the left of the other robot.
        let across = dir[0] * nominal[1] - dir[1] * nominal[0];
        let speed = nominal[0].hypot(nominal[1]);
        // d/|d| turned anticlockwise (passing the other robot on its left,
        // as this one was heading) or clockwise (on its right).
        let turn = if across > HEAD_ON_SIN * speed {
            -1.0
        } else {
            1.0
        };
        out[0] += turn * weight * toward * dir[1];
        out[1] -= turn * weight * toward * dir[0];
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn held_up_means_the_barrier_left_little_of_a_real_velocity() {
        assert!(blocked([0.1, 0.0], [0.01, 0.0]));
        assert!(!blocked([0.1, 0.0], [0.05, 0.0]));
        assert!(!blocked([0.001, 0.0], [0.0, 0.0]), "at rest, not held up");
    }

    #[test]
    fn driving_straight_at_a_robot_turns_to_its_right() {
        // Heading +x, a robot 0.2 m ahead: the deflection points -y.
        let u = deflect([0.1, 0.0], [[0.2, 0.0]], 0.17);
        assert_eq!(u[0], 0.1);
        assert!(u[1] < -0.05, "{u:?}");
    }

    #[test]
    fn robots_behind_beside_or_far_away_change_nothing() {
        let nominal = [0.1, 0.0];
        assert_eq!(deflect(nominal, [[-0.2, 0.0]], 0.17), nominal);
        assert_eq!(deflect(nominal, [[0.0, 0.2]], 0.17), nominal);
        assert_eq!(deflect(nominal, [[0.5, 0.0]], 0.17), nominal);
        assert_eq!(deflect(nominal, [[0.0, 0.0]], 0.17), nominal);
    }

    #[test]
    fn the_deflection_grows_as_the_robot_closes_in() {
        let far = deflect([0.1, 0.0], [[0.30, 0.0]], 0.17)[1];
        let near = deflect([0.1, 0.0], [[0.20, 0.0]], 0.17)[1];
        assert!(near < far && far < 0.0, "near {near}, far {far}");
    }

    #[test]
    fn a_robot_heading_past_another_on_its_left_is_turned_further_left() {
        // Heading 54 degrees, a robot 0.24 m away at 28 degrees (to the
        // right of the way): the deflection turns the way further left,
        // away from it, not across it.
        let (a, b) = (54f64.to_radians(), 28f64.to_radians());
        let nominal = [0.1 * a.cos(), 0.1 * a.sin()];
        let u = deflect(nominal, [[0.24 * b.cos(), 0.24 * b.sin()]], 0.17);
        let heading = u[1].atan2(u[0]).to_degrees();
        assert!(heading > 54.0, "turned to {heading} degrees");
        // Mirrored: a robot to the left of the way turns it further right.
        let nominal = [0.1 * a.cos(), -0.1 * a.sin()];
        let u = deflect(nominal, [[0.24 * b.cos(), -0.24 * b.sin()]], 0.17);
        let heading = u[1].atan2(u[0]).to_degrees();
        assert!(heading < -54.0, "turned to {heading} degrees");
    }

    #[test]
    fn nearly_head_on_still_keeps_right() {
        // 10 degrees to the left of the other robot: within the head-on
        // cone, so to its right (-y side) as before.
        let a = 10f64.to_radians();
        let u = deflect([0.1 * a.cos(), 0.1 * a.sin()], [[0.22, 0.0]], 0.17);
        assert!(u[1] < 0.1 * a.sin(), "{u:?}");
    }

    #[test]
    fn two_robots_meeting_head_on_both_keep_right() {
        // A at the origin heading +x, B at (0.25, 0) heading -x.
        let a = deflect([0.1, 0.0], [[0.25, 0.0]], 0.17);
        let b = deflect([-0.1, 0.0], [[-0.25, 0.0]], 0.17);
        // Each turns to its own right: A towards -y, B towards +y.
        assert!(a[1] < 0.0 && b[1] > 0.0);
    }
}
