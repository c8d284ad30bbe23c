//! Fixed sizes of the zero-copy messages and the service limits derived from
//! them. Raising a limit here changes every process at once.

/// Largest swarm one coordinator launches. iceoryx2 event services need their
/// notifier count fixed at creation, so this bounds `sim/cmd_ready`.
pub const MAX_ROBOTS: usize = 1024;

/// Largest number of graph neighbours one assignment can carry. The default
/// graph keeps every robot's degree at or below 8; 16 leaves room for the
/// denser graphs offered for small swarms.
pub const MAX_NEIGHBOURS: usize = 16;

/// Most waypoints one assignment's route round stopped robots carries (a
/// longer way is cut; the coordinator re-plans a robot that stops short).
pub const MAX_ROUTE: usize = 8;

/// Most samples one motion of the formed shape carries (`Motion`: a
/// drawn path is resampled to fit).
pub const MAX_MOTION_SAMPLES: usize = 64;

/// Subscribers the swarm-wide `motion` service admits: every agent and a
/// few observers.
pub const MOTION_MAX_SUBSCRIBERS: usize = MAX_ROBOTS + 8;

/// Most robots a proximity reading reports (the nearest first).
pub const MAX_PROXIMITY: usize = 8;

/// Subscribers a robot's sensor service admits: the robot's agent, a
/// restarted agent's new port, a bridge, and a few observers (`coordinator
/// watch`, tests).
pub const SENSOR_MAX_SUBSCRIBERS: usize = 8;

/// Nodes that may attach to one per-robot service.
pub const ROBOT_SERVICE_MAX_NODES: usize = 12;

/// Listeners the swarm-wide `sim/tick` event admits: every agent and a few
/// observers.
pub const TICK_MAX_LISTENERS: usize = MAX_ROBOTS + 16;
