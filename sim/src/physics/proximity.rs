//! The robots' range sensing: other robots within a radius, nearest first.

use super::World;
use swarm_msgs::limits::MAX_PROXIMITY;
use swarm_msgs::{Proximity, ProximityReading};
use thiserror::Error;

/// Default sensing radius, metres. Chosen, not the Robotarium's: it covers
/// the barrier certificates' safety radius (0.15-0.17 m) with room to react
/// at 0.2 m/s, and the paper's target spacing d_min = 0.35 m, so a robot
/// sees its formation neighbours once close to the shape.
pub const DEFAULT_SENSING_RADIUS: f64 = 0.5;

/// Another robot within sensing range.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Nearby {
    /// Its id.
    pub robot: u32,
    /// Its position minus the sensing robot's, metres.
    pub dx: f64,
    pub dy: f64,
    /// dx^2 + dy^2, square metres.
    pub distance_sq: f64,
}

/// Why a proximity query was refused.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ProximityError {
    #[error("robot {robot} does not exist (the world has {robots} robots, ids 0..{robots})")]
    UnknownRobot { robot: usize, robots: usize },
    #[error(
        "sensing radius {radius} m must be a finite number of at least 0 (default {DEFAULT_SENSING_RADIUS} m)"
    )]
    BadRadius { radius: f64 },
}

/// Whether (d2, id) sorts before `n`: nearer, or as near with a lower id.
fn closer(d2: f64, id: u32, n: &Nearby) -> bool {
    d2 < n.distance_sq || (d2 == n.distance_sq && id < n.robot)
}

impl World {
    /// Fills `out` with the robots whose centres are within `radius` of
    /// robot `robot` (itself excluded), nearest first, ties by lower id, at
    /// most `out.len()` of them; returns how many. Uses the spatial grid:
    /// cost grows with the robots near by, not with N.
    pub fn nearest(
        &self,
        robot: usize,
        radius: f64,
        out: &mut [Nearby],
    ) -> Result<usize, ProximityError> {
        if robot >= self.robots.len() {
            return Err(ProximityError::UnknownRobot {
                robot,
                robots: self.robots.len(),
            });
        }
        if !(radius.is_finite() && radius >= 0.0) {
            return Err(ProximityError::BadRadius { radius });
        }
        let me = self.robots[robot];
        let r2 = radius * radius;
        let cap = out.len();
        let mut count = 0;
        self.grid.for_each_near(me.x, me.y, radius, |j| {
            if j == robot || cap == 0 {
                return;
            }
            let other = &self.robots[j];
            let (dx, dy) = (other.x - me.x, other.y - me.y);
            let d2 = dx * dx + dy * dy;
            if d2 > r2 {
                return;
            }
            let id = j as u32;
            if count == cap && !closer(d2, id, &out[cap - 1]) {
                return;
            }
            // Insertion into the sorted prefix out[..count], from the back
            // (when full, the last entry drops out).
            let mut k = count.min(cap - 1);
            while k > 0 && closer(d2, id, &out[k - 1]) {
                out[k] = out[k - 1];
                k -= 1;
            }
            out[k] = Nearby {
                robot: id,
                dx,
                dy,
                distance_sq: d2,
            };
            count = (count + 1).min(cap);
        });
        Ok(count)
    }

    /// Robot `robot`'s `robot/K/proximity` message: up to
    /// [`MAX_PROXIMITY`] readings (dx, dy) = other minus self within
    /// `radius`, nearest first.
    pub fn proximity(
        &self,
        robot: usize,
        radius: f64,
        out: &mut Proximity,
    ) -> Result<(), ProximityError> {
        let mut near = [Nearby::default(); MAX_PROXIMITY];
        let count = self.nearest(robot, radius, &mut near)?;
        out.step = self.step;
        out.robot = robot as u32;
        out.count = count as u32;
        for (slot, n) in out.readings.iter_mut().zip(&near) {
            *slot = ProximityReading { dx: n.dx, dy: n.dy };
        }
        for slot in &mut out.readings[count..] {
            *slot = ProximityReading::default();
        }
        Ok(())
    }

    /// Every robot's proximity message, in id order, into `out` (resized to
    /// the robot count; reusing the same vector allocates nothing).
    pub fn proximity_all(
        &self,
        radius: f64,
        out: &mut Vec<Proximity>,
    ) -> Result<(), ProximityError> {
        if !(radius.is_finite() && radius >= 0.0) {
            return Err(ProximityError::BadRadius { radius });
        }
        out.resize(self.robots.len(), Proximity::default());
        for (robot, p) in out.iter_mut().enumerate() {
            self.proximity(robot, radius, p)?;
        }
        Ok(())
    }
}
