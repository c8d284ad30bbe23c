//! The interface a formation controller implements: what one robot knows
//! at one step in, a velocity (or a unicycle command) out.
//!
//! A law sees only what the robot's own process receives (docs/protocol.md):
//! its own pose, its graph neighbours' poses with the desired distances
//! `d_ij` and placed offsets `q_i - q_j` of its assignment, its proximity
//! reading and the assignment itself. The runtime does the rest, the same
//! for every law ([`crate::controller::Controller`]): the route round
//! stopped robots and the parking role come before the law (it runs for
//! a formation robot with no waypoint left); after it the speed cap, the
//! barrier filter (with the right-hand slide), the single-integrator to
//! unicycle map and the wheel limits for a [`LawOutput::Velocity`]; the
//! wheel limits and the barrier's forward-speed clamp for a
//! [`LawOutput::Unicycle`].
//!
//! A law is a pure function of its input (`&self`): the same input gives
//! the same bits, which keeps lockstep runs and `coordinator trials`
//! reproducible. The built-in ones are in [`crate::laws`], found by name
//! with [`crate::laws::by_name`]; a controller runs any other through
//! [`crate::controller::Controller::with_law`].

use swarm_msgs::{Assignment, ProximityReading};

/// One graph neighbour j of robot i at this step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct NeighbourInput {
    /// The neighbour's robot id.
    pub robot: u32,
    /// Its pose `(x, y, theta)` (metres, metres, radians, arena frame), or
    /// `None` when it has not arrived: leave the term out.
    pub pose: Option<[f64; 3]>,
    /// Desired distance d_ij, metres.
    pub desired_distance: f64,
    /// Desired displacement q_i - q_j of the placed target shape, metres,
    /// arena frame.
    pub offset: [f64; 2],
}

impl NeighbourInput {
    /// The neighbour's position `p_j`, if its pose arrived.
    pub fn position(&self) -> Option<[f64; 2]> {
        self.pose.map(|p| [p[0], p[1]])
    }
}

/// What robot i knows at one step.
#[derive(Debug, Clone, Copy)]
pub struct LawInput<'a> {
    /// Own pose `(x, y, theta)`, arena frame (robot centre; heading
    /// counter-clockwise from +x).
    pub own: [f64; 3],
    /// Simulated time of the own pose, seconds.
    pub time_s: f64,
    /// The assignment's neighbours, in its order.
    pub neighbours: &'a [NeighbourInput],
    /// Other robots' centres relative to this one (`p_j - p_i`, metres),
    /// nearest first, within the sensing radius.
    pub proximity: &'a [ProximityReading],
    /// The whole assignment (gains, target, role, epoch).
    pub assignment: &'a Assignment,
}

impl LawInput<'_> {
    /// Own position `p_i`.
    pub fn position(&self) -> [f64; 2] {
        [self.own[0], self.own[1]]
    }
}

/// What a law asks the robot to do.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LawOutput {
    /// A single-integrator velocity `u_i = dp_i/dt`, m/s: the runtime caps
    /// it, filters it through the barrier and maps it to (v, w).
    Velocity([f64; 2]),
    /// A unicycle command (m/s, rad/s): the runtime only applies the wheel
    /// limits and the barrier's bound on forward speed.
    Unicycle { v: f64, w: f64 },
}

/// A formation controller: one robot's law.
pub trait FormationLaw: Send + Sync {
    /// The name `agent --law NAME` knows it by.
    fn name(&self) -> &str;
    /// This step's output for `input`. Must not panic; a non-finite output
    /// is refused by the runtime (the robot holds still that step and the
    /// refusal is counted).
    fn output(&self, input: &LawInput<'_>) -> LawOutput;
}
