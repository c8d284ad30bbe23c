//! Agent -> sim traffic: one robot's wheel command.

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
    pub _reserved: u32,
}
