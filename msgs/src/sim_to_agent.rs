//! Sim -> agent traffic: one sensor sample per robot and step, holding the
//! robot's own pose, its proximity reading and the poses of the robots it
//! asked for (its graph neighbours), and the step's tick.

use crate::limits::{MAX_NEIGHBOURS, MAX_PROXIMITY};
#[cfg(feature = "ipc")]
use iceoryx2::prelude::ZeroCopySend;
use serde::{Deserialize, Serialize};

/// One robot's pose at one step, as the simulator measured it (the
/// Robotarium's tracking system). Carried in [`Sensor`] samples and in the
/// coordinator's snapshot.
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

/// The robots within sensing range of one robot, nearest first. Carried in
/// robot K's [`Sensor`] samples.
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

/// What robot K's agent receives each step, on `robot/K/sensor`: its own
/// pose, its proximity reading and the poses of the robots its last
/// command asked for (`Command::neighbours`: its graph neighbours), all of
/// the same step. One sample, one service per robot, read by K's agent
/// only: the sim holds one connection per robot instead of one per reader
/// of each pose, which is what lets a thousand robots fit in one process's
/// open files (docs/scale.md). An agent sees no pose it did not ask for;
/// a neighbour asked for that the sim does not know is left out.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(
    feature = "ipc",
    derive(ZeroCopySend),
    type_name("sketchswarm::Sensor")
)]
#[repr(C)]
pub struct Sensor {
    /// Simulation step of every pose in the sample.
    pub step: u64,
    /// Which robot this sample is for.
    pub robot: u32,
    /// How many entries of `neighbours` are valid.
    pub neighbour_count: u32,
    /// The robot's own pose.
    pub own: Pose,
    /// What the robot's range sensor sees.
    pub proximity: Proximity,
    /// The poses of the robots asked for, in the order asked.
    pub neighbours: [Pose; MAX_NEIGHBOURS],
}

impl Sensor {
    /// The valid neighbour poses.
    pub fn neighbours(&self) -> &[Pose] {
        &self.neighbours[..(self.neighbour_count as usize).min(MAX_NEIGHBOURS)]
    }

    /// The pose of robot `robot`, if this sample carries it.
    pub fn neighbour(&self, robot: u32) -> Option<&Pose> {
        self.neighbours().iter().find(|p| p.robot == robot)
    }

    /// Fills in the sample for `own.robot` from the step's `poses` (robot
    /// order), its `proximity` reading and the robots `asked` for (unknown
    /// robots are left out, as is the robot itself).
    pub fn compose(own: &Pose, proximity: &Proximity, asked: &[u32], poses: &[Pose]) -> Self {
        let mut sensor = Sensor {
            step: own.step,
            robot: own.robot,
            neighbour_count: 0,
            own: *own,
            proximity: *proximity,
            neighbours: [Pose::default(); MAX_NEIGHBOURS],
        };
        for &r in asked.iter().take(MAX_NEIGHBOURS) {
            if r == own.robot {
                continue;
            }
            if let Some(p) = poses.get(r as usize) {
                sensor.neighbours[sensor.neighbour_count as usize] = *p;
                sensor.neighbour_count += 1;
            }
        }
        sensor
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pose(robot: u32, x: f64) -> Pose {
        Pose {
            step: 7,
            robot,
            x,
            ..Pose::default()
        }
    }

    #[test]
    fn a_sensor_sample_carries_only_the_robots_asked_for() {
        let poses: Vec<Pose> = (0..5).map(|k| pose(k, k as f64)).collect();
        let s = Sensor::compose(&poses[2], &Proximity::default(), &[4, 2, 9, 0], &poses);
        assert_eq!(s.robot, 2);
        assert_eq!(s.step, 7);
        // Itself and the unknown robot 9 are left out; order is kept.
        let carried: Vec<u32> = s.neighbours().iter().map(|p| p.robot).collect();
        assert_eq!(carried, vec![4, 0]);
        assert_eq!(s.neighbour(4).map(|p| p.x), Some(4.0));
        assert!(s.neighbour(1).is_none());
    }

    #[test]
    fn at_most_max_neighbours_are_carried() {
        let poses: Vec<Pose> = (0..40).map(|k| pose(k, 0.0)).collect();
        let asked: Vec<u32> = (1..40).collect();
        let s = Sensor::compose(&poses[0], &Proximity::default(), &asked, &poses);
        assert_eq!(s.neighbours().len(), MAX_NEIGHBOURS);
    }
}
