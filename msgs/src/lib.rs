//! What the coordinator, the agents and the simulator share: service names,
//! limits and message types. Nothing else lives here.
//!
//! One file per direction of traffic (the dora-rs layout):
//!
//! | file | from -> to | services |
//! |---|---|---|
//! | [`sim_to_agent`] | sim -> one agent | `robot/K/pose`, `robot/K/proximity`, `robot/K/tick` |
//! | [`agent_to_sim`] | one agent -> sim | `robot/K/cmd`, `sim/cmd_ready` |
//! | [`coordinator_to_agent`] | coordinator -> one agent | `robot/K/assignment` |
//! | [`sim_to_coordinator`] | sim -> coordinator | `sim/snapshot`, `sim/stepped` |
//! | [`coordinator_to_sim`] | coordinator -> sim | `sim/control` |
//!
//! Every hot-path message is a `#[repr(C)]` plain-old-data type sent through
//! iceoryx2 zero-copy: no serialization at all. Only the rare, variable-sized
//! plan record goes through [`wire`] (serde + postcard).

pub mod agent_to_sim;
pub mod coordinator_to_agent;
pub mod coordinator_to_sim;
pub mod ipc;
pub mod limits;
pub mod names;
pub mod sim_to_agent;
pub mod sim_to_coordinator;
pub mod wire;

pub use agent_to_sim::Command;
pub use coordinator_to_agent::{Assignment, Law, Neighbour, Role};
pub use coordinator_to_sim::{SimCommand, SimControl};
pub use names::Names;
pub use sim_to_agent::{Pose, Proximity, ProximityReading};
pub use sim_to_coordinator::SimStatus;
