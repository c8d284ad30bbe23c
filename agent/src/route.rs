//! Following an assignment's route round stopped robots: the waypoints are
//! driven through in order, straight at each (the formation law's pull
//! towards the neighbours is left out meanwhile: it is what drags a robot
//! into the pocket between stopped robots), then the role's own law takes
//! over. The coordinator plans the route (`coordinator::plan::route`).

use swarm_msgs::Assignment;

/// A waypoint this close (metres) counts as reached.
pub const REACHED_M: f64 = 0.06;
/// A waypoint the robot has gone beyond (past the line through it square
/// to the leg) counts as reached when the robot is this close, metres.
pub const PASSED_M: f64 = 0.2;
/// Gain of the drive towards a waypoint, 1/s: full speed until the last
/// few centimetres.
pub const ROUTE_GAIN: f64 = 4.0;

/// How far along its route a robot is. Starts over with every new
/// assignment epoch.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RouteProgress {
    epoch: u64,
    /// Waypoints reached so far.
    leg: usize,
    /// Where the robot was when the leg began (the previous waypoint, or
    /// where it stood when the assignment arrived).
    leg_start: [f64; 2],
}

impl RouteProgress {
    /// Moves on past every waypoint of `assignment`'s route that the robot
    /// at `p` has reached.
    pub fn advance(&mut self, assignment: &Assignment, p: [f64; 2]) {
        if !(p[0].is_finite() && p[1].is_finite()) {
            return;
        }
        if assignment.epoch != self.epoch {
            *self = Self {
                epoch: assignment.epoch,
                leg: 0,
                leg_start: p,
            };
        }
        let route = assignment.route();
        while let Some(&w) = route.get(self.leg) {
            if !reached(self.leg_start, w, p) {
                break;
            }
            self.leg += 1;
            self.leg_start = w;
        }
    }

    /// The waypoint to drive to now, or `None` once the route is done (or
    /// there is none, or the progress belongs to another epoch).
    pub fn waypoint(&self, assignment: &Assignment) -> Option<[f64; 2]> {
        if assignment.epoch != self.epoch {
            return assignment.route().first().copied();
        }
        assignment.route().get(self.leg).copied()
    }
}

/// Whether a robot at `p` on the leg from `from` to `w` has reached `w`:
/// within [`REACHED_M`], or beyond the line through `w` square to the leg
/// and within [`PASSED_M`].
fn reached(from: [f64; 2], w: [f64; 2], p: [f64; 2]) -> bool {
    let to_p = [p[0] - w[0], p[1] - w[1]];
    let dist = to_p[0].hypot(to_p[1]);
    let leg = [w[0] - from[0], w[1] - from[1]];
    let beyond = to_p[0] * leg[0] + to_p[1] * leg[1] > 0.0;
    dist < REACHED_M || (beyond && dist < PASSED_M)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn routed(epoch: u64, way: &[[f64; 2]]) -> Assignment {
        let mut a = Assignment::idle(0);
        a.epoch = epoch;
        a.route[..way.len()].copy_from_slice(way);
        a.route_len = way.len() as u32;
        a
    }

    #[test]
    fn waypoints_are_taken_in_order_then_the_route_is_done() {
        let a = routed(3, &[[1.0, 0.0], [1.0, 1.0]]);
        let mut r = RouteProgress::default();
        r.advance(&a, [0.0, 0.0]);
        assert_eq!(r.waypoint(&a), Some([1.0, 0.0]));
        r.advance(&a, [0.5, 0.0]);
        assert_eq!(r.waypoint(&a), Some([1.0, 0.0]), "halfway is not there");
        r.advance(&a, [0.97, 0.01]);
        assert_eq!(r.waypoint(&a), Some([1.0, 1.0]));
        r.advance(&a, [1.0, 0.96]);
        assert_eq!(r.waypoint(&a), None);
    }

    #[test]
    fn overshooting_a_waypoint_counts_but_passing_far_off_does_not() {
        let a = routed(1, &[[1.0, 0.0], [2.0, 0.0]]);
        let mut r = RouteProgress::default();
        r.advance(&a, [0.0, 0.0]);
        r.advance(&a, [1.1, 0.5]);
        assert_eq!(r.waypoint(&a), Some([1.0, 0.0]), "0.5 m off: not passed");
        r.advance(&a, [1.1, 0.1]);
        assert_eq!(r.waypoint(&a), Some([2.0, 0.0]));
    }

    #[test]
    fn a_new_epoch_starts_its_route_from_the_first_waypoint() {
        let a = routed(1, &[[1.0, 0.0]]);
        let mut r = RouteProgress::default();
        r.advance(&a, [0.0, 0.0]);
        r.advance(&a, [1.0, 0.0]);
        assert_eq!(r.waypoint(&a), None);
        let b = routed(2, &[[1.0, 0.0], [0.0, 0.0]]);
        assert_eq!(r.waypoint(&b), Some([1.0, 0.0]), "before any advance");
        r.advance(&b, [0.5, 0.5]);
        assert_eq!(r.waypoint(&b), Some([1.0, 0.0]));
    }

    #[test]
    fn no_route_means_no_waypoint_and_a_bad_pose_changes_nothing() {
        let a = routed(1, &[]);
        let mut r = RouteProgress::default();
        r.advance(&a, [0.0, 0.0]);
        assert_eq!(r.waypoint(&a), None);
        let b = routed(2, &[[1.0, 0.0]]);
        let before = r;
        r.advance(&b, [f64::NAN, 0.0]);
        assert_eq!(r, before);
    }
}
