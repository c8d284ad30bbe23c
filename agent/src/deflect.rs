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
//! close robot is turned partly to the right of it ([`deflect`]), so the
//! robot slides round the other's right-hand side, and two robots that meet
//! head on both pass on the right instead of blocking each other.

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

/// Adds to `nominal` a sideways velocity past each robot it drives at:
/// for a robot at offset `d` (from this one, metres) closer than
/// `safety_radius + DEFLECTION_BAND_M`, the component c = nominal . d/|d|
/// (when positive) adds `weight * c` along d/|d| turned 90 degrees
/// clockwise, with `weight` going linearly from 0 at the band's edge to 1 at
/// the safety radius. Velocities that do not point at a close robot are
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
        // d/|d| turned clockwise: passing the other robot on its right.
        out[0] += weight * toward * dir[1];
        out[1] -= weight * toward * dir[0];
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
    fn two_robots_meeting_head_on_both_keep_right() {
        // A at the origin heading +x, B at (0.25, 0) heading -x.
        let a = deflect([0.1, 0.0], [[0.25, 0.0]], 0.17);
        let b = deflect([-0.1, 0.0], [[-0.25, 0.0]], 0.17);
        // Each turns to its own right: A towards -y, B towards +y.
        assert!(a[1] < 0.0 && b[1] > 0.0);
    }
}
