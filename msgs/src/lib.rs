//! What every part of the swarm shares, at the bottom of the crate graph:
//! the vocabulary ([`Arena`], [`RobotSpec`], [`Vec2`], [`Edge`]), the
//! message types, the service names and limits, and (with the default
//! `ipc` feature) how every process opens its iceoryx2 node and services.
//!
//! Messages, one file per direction of traffic (the dora-rs layout):
//!
//! | file | from -> to | services |
//! |---|---|---|
//! | [`sim_to_agent`] | sim -> one agent, every agent | `robot/K/sensor`, `sim/tick` |
//! | [`agent_to_sim`] | one agent -> sim | `robot/K/cmd`, `sim/cmd_ready` |
//! | [`coordinator_to_agent`] | coordinator -> one agent | `robot/K/assignment` |
//! | [`sim_to_coordinator`] | sim -> coordinator | `sim/snapshot`, `sim/stepped` |
//! | [`coordinator_to_sim`] | coordinator -> sim | `sim/control` |
//! | [`motion`] | coordinator -> every agent | `motion` |
//!
//! Every hot-path message is a `#[repr(C)]` plain-old-data type sent through
//! iceoryx2 zero-copy: no serialization at all. Only the rare, variable-sized
//! records go through [`wire`] (serde + postcard).

pub mod agent_to_sim;
pub mod arena;
#[cfg(feature = "clap")]
pub mod cli;
pub mod coordinator_to_agent;
pub mod coordinator_to_sim;
pub mod input;
#[cfg(feature = "ipc")]
pub mod ipc;
pub mod limits;
pub mod motion;
pub mod names;
#[cfg(feature = "ipc")]
pub mod process;
pub mod robot_spec;
pub mod shape;
pub mod sim_to_agent;
pub mod sim_to_coordinator;
pub mod wire;

pub use agent_to_sim::Command;
pub use arena::{Arena, ArenaError};
pub use coordinator_to_agent::{Assignment, Law, Neighbour, Role};
pub use coordinator_to_sim::{SimCommand, SimControl};
pub use motion::{Motion, MotionSample, MotionState};
pub use names::Names;
pub use robot_spec::{RobotSpec, RobotSpecError};
pub use shape::{Edge, Vec2};
pub use sim_to_agent::{Pose, Proximity, ProximityReading, Sensor};
pub use sim_to_coordinator::SimStatus;
