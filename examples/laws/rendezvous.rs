//! # A formation law from scratch: rendezvous
//!
//! This file is a tutorial. It is a complete law, compiled into the `agent`
//! binary (`agent/src/laws.rs` includes it), and you run it with
//!
//! ```sh
//! cargo build --release --workspace --bins
//! target/release/coordinator run --sketch examples/sketches/letter_a.png \
//!     --robots 7 --agent-law rendezvous --max-sim-time 20 --figure out.png
//! ```
//!
//! Under rendezvous every robot drives towards the centroid of its graph
//! neighbours (`u_i = k (mean_j p_j - p_i)`, the consensus protocol): the
//! swarm gathers in one clump instead of taking the drawing, so the run
//! never meets the shape criterion and ends at `--max-sim-time` with exit
//! status 1. That is expected: the law ignores the desired distances.
//!
//! ## Step 1: what a law sees
//!
//! A law is a type implementing [`FormationLaw`]. Once per simulation step,
//! for a robot in the formation, the runtime calls
//! [`FormationLaw::output`] with a [`LawInput`]: the robot's own pose
//! `input.own = [x, y, theta]`, its graph neighbours (`input.neighbours`:
//! each with its `robot` id, its `pose` if it arrived this run, the desired
//! distance `d_ij` and the placed offset `q_i - q_j`), the proximity
//! reading (`input.proximity`: other robots' centres relative to this one)
//! and the whole assignment (`input.assignment`: gains, target, epoch).
//! Nothing else: a robot knows only what its own process receives.
//!
//! ## Step 2: what a law answers
//!
//! Either [`LawOutput::Velocity`], a single-integrator velocity `dp/dt`
//! in m/s (the runtime caps it at the assignment's `max_speed`, filters it
//! through the collision barrier, maps it to the unicycle and applies the
//! wheel limits), or [`LawOutput::Unicycle`] when the law wants to steer
//! the wheels itself (then only the wheel limits and the barrier's bound
//! on forward speed apply). A non-finite answer is refused: the robot
//! holds still for that step and the refusal is counted.
//!
//! The runtime also does, for every law: parked robots (more robots than
//! targets) and routes round stopped robots, before the law runs.
//!
//! ## Step 3: register it
//!
//! Give it a name ([`FormationLaw::name`]) and add it to the registry in
//! `agent/src/laws.rs`: a `#[path = ...] mod` line, the name in `NAMES`
//! and an arm of `by_name`. Then `agent --law NAME` and
//! `coordinator run --agent-law NAME` know it (`agent --law nope` lists
//! the names it knows).
//!
//! ## Step 4: keep it pure
//!
//! `output` takes `&self`: the same input must give the same output, with no
//! clock and no randomness, so lockstep runs stay reproducible step for
//! step. It must not panic.

use crate::formation_law::{FormationLaw, LawInput, LawOutput};

/// Drives each robot towards the centroid of the neighbours it hears.
#[derive(Debug, Clone, Copy)]
pub struct RendezvousLaw {
    /// Gain k, 1/s: the speed towards the centroid per metre away (the
    /// runtime caps the speed anyway).
    pub gain: f64,
}

impl Default for RendezvousLaw {
    fn default() -> Self {
        Self { gain: 1.0 }
    }
}

impl FormationLaw for RendezvousLaw {
    fn name(&self) -> &str {
        "rendezvous"
    }

    fn output(&self, input: &LawInput<'_>) -> LawOutput {
        let [x, y] = input.position();
        // The neighbours whose pose arrived (a new neighbour's first pose
        // can be a step late; leave it out until then).
        let (mut sx, mut sy, mut n) = (0.0, 0.0, 0.0);
        for p in input.neighbours.iter().filter_map(|j| j.position()) {
            sx += p[0];
            sy += p[1];
            n += 1.0;
        }
        if n == 0.0 {
            // Nobody heard: hold still rather than drive blind.
            return LawOutput::Velocity([0.0, 0.0]);
        }
        let centroid = [sx / n, sy / n];
        LawOutput::Velocity([self.gain * (centroid[0] - x), self.gain * (centroid[1] - y)])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formation_law::NeighbourInput;
    use swarm_msgs::Assignment;

    fn neighbour(robot: u32, pose: Option<[f64; 3]>) -> NeighbourInput {
        NeighbourInput {
            robot,
            pose,
            desired_distance: 0.5,
            offset: [0.0, 0.0],
        }
    }

    #[test]
    fn it_points_at_the_centroid_of_the_neighbours_heard() {
        let a = Assignment::idle(0);
        let n = [
            neighbour(1, Some([1.0, 0.0, 0.0])),
            neighbour(2, Some([1.0, 2.0, 0.0])),
            neighbour(3, None),
        ];
        let input = LawInput {
            own: [0.0, 0.0, 0.0],
            time_s: 0.0,
            neighbours: &n,
            proximity: &[],
            assignment: &a,
        };
        // Centroid (1, 1), gain 1: u = (1, 1) (the runtime caps the speed).
        assert_eq!(
            RendezvousLaw::default().output(&input),
            LawOutput::Velocity([1.0, 1.0])
        );
        let alone = LawInput {
            neighbours: &n[2..],
            ..input
        };
        assert_eq!(
            RendezvousLaw::default().output(&alone),
            LawOutput::Velocity([0.0, 0.0])
        );
    }
}
