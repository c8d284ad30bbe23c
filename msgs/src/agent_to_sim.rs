//! Agent -> sim traffic: one robot's wheel command, and which robots' poses
//! its next sensor samples should carry.

use crate::limits::MAX_NEIGHBOURS;
#[cfg(feature = "ipc")]
use iceoryx2::prelude::ZeroCopySend;
use serde::{Deserialize, Serialize};

/// A unicycle command for one step, published on `robot/K/cmd`. After
/// publishing, the agent notifies `sim/cmd_ready` with event id K.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(
    feature = "ipc",
    derive(ZeroCopySend),
    type_name("sketchswarm::Command")
)]
#[repr(C)]
pub struct Command {
    /// The step whose pose this command answers.
    pub step: u64,
    /// The assignment epoch the agent acted on (0: none yet).
    pub epoch: u64,
    /// Linear speed, m/s.
    pub v: f64,
    /// Angular speed, rad/s.
    pub w: f64,
    pub robot: u32,
    /// How many entries of `neighbours` are valid.
    pub neighbour_count: u32,
    /// The robots whose poses this robot's next sensor samples should
    /// carry (`Sensor::neighbours`): its graph neighbours, in its
    /// assignment's order. The sim keeps the newest list it received.
    pub neighbours: [u32; MAX_NEIGHBOURS],
}

impl Command {
    /// Asks for the poses of `robots` (at most [`MAX_NEIGHBOURS`]).
    pub fn with_neighbours(mut self, robots: impl IntoIterator<Item = u32>) -> Self {
        self.neighbour_count = 0;
        for r in robots.into_iter().take(MAX_NEIGHBOURS) {
            self.neighbours[self.neighbour_count as usize] = r;
            self.neighbour_count += 1;
        }
        self
    }

    /// The robots asked for.
    pub fn neighbours(&self) -> &[u32] {
        &self.neighbours[..(self.neighbour_count as usize).min(MAX_NEIGHBOURS)]
    }
}
