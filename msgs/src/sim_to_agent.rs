//! Sim -> agent traffic: a robot's pose and its proximity reading.

use crate::limits::MAX_PROXIMITY;
#[cfg(feature = "ipc")]
use iceoryx2::prelude::ZeroCopySend;
use serde::{Deserialize, Serialize};

/// One robot's pose at one step, as the simulator measured it (the
/// Robotarium's tracking system). Published on `robot/K/pose`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "ipc", derive(ZeroCopySend), type_name("sketchswarm::Pose"))]
#[repr(C)]
pub struct Pose {
    /// Simulation step this pose belongs to.
    pub step: u64,
    /// Simulated time at this step, seconds.
    pub time_s: f64,
    /// Position in the arena, metres (x right, y up).
    pub x: f64,
    pub y: f64,
    /// Heading, radians in (-pi, pi].
    pub theta: f64,
    /// The wheel command actually applied in the last step (after limits).
    pub v: f64,
    pub w: f64,
    /// Which robot this is.
    pub robot: u32,
    /// Bit 0: the robot halted because its commands stopped.
    pub flags: u32,
}

impl Pose {
    pub const FLAG_HALTED: u32 = 1;

    /// Whether every number in the pose is finite.
    pub fn is_finite(&self) -> bool {
        self.time_s.is_finite()
            && self.x.is_finite()
            && self.y.is_finite()
            && self.theta.is_finite()
            && self.v.is_finite()
            && self.w.is_finite()
    }
}

/// One robot seen by another robot's range sensor.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(
    feature = "ipc",
    derive(ZeroCopySend),
    type_name("sketchswarm::ProximityReading")
)]
#[repr(C)]
pub struct ProximityReading {
    /// Other robot's position minus this robot's position, metres.
    pub dx: f64,
    pub dy: f64,
}

/// The robots within sensing range of one robot, nearest first. Published on
/// `robot/K/proximity`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(
    feature = "ipc",
    derive(ZeroCopySend),
    type_name("sketchswarm::Proximity")
)]
#[repr(C)]
pub struct Proximity {
    pub step: u64,
    pub robot: u32,
    /// How many entries of `readings` are valid.
    pub count: u32,
    pub readings: [ProximityReading; MAX_PROXIMITY],
}

impl Proximity {
    /// The valid readings.
    pub fn readings(&self) -> &[ProximityReading] {
        &self.readings[..(self.count as usize).min(MAX_PROXIMITY)]
    }
}
