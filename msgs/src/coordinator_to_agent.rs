//! Coordinator -> agent traffic: a robot's assignment.

use crate::limits::{MAX_NEIGHBOURS, MAX_ROUTE};
#[cfg(feature = "ipc")]
use iceoryx2::prelude::ZeroCopySend;
use serde::{Deserialize, Serialize};

/// What a robot is asked to do.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum Role {
    /// No assignment yet: hold still.
    Idle = 0,
    /// Hold a place in the formation.
    Formation = 1,
    /// Not needed: drive to `target` (a parking spot) and stay there.
    Park = 2,
}

/// Which control law a formation robot runs: one name from the command line
/// (`--law paper|guarded`) through the plan and the assignment to the
/// agent's equation (`agent::law::paper_velocity`,
/// `agent::law::guarded_velocity`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "kebab-case")]
#[repr(u32)]
pub enum Law {
    /// The paper's method: minimum Euclidean-cost assignment to the drawn
    /// targets and the plain distance law.
    Paper = 0,
    /// The shape placed jointly with the assignment (proper rotations only),
    /// then the distance law plus a displacement term towards it.
    Guarded = 1,
}

impl Law {
    /// The name used on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            Self::Paper => "paper",
            Self::Guarded => "guarded",
        }
    }
}

impl std::fmt::Display for Law {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// One graph neighbour of the robot.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(
    feature = "ipc",
    derive(ZeroCopySend),
    type_name("sketchswarm::Neighbour")
)]
#[repr(C)]
pub struct Neighbour {
    /// The neighbour's robot id (whose pose service to read).
    pub robot: u32,
    pub _reserved: u32,
    /// Desired distance d_ij, metres.
    pub desired_distance: f64,
    /// Desired displacement q_i - q_j of the placed target shape, metres
    /// (world frame; used by [`Law::Guarded`]).
    pub offset: [f64; 2],
}

/// A robot's assignment, published on `robot/K/assignment` (history 1, one
/// publisher: only the coordinator).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(
    feature = "ipc",
    derive(ZeroCopySend),
    type_name("sketchswarm::Assignment")
)]
#[repr(C)]
pub struct Assignment {
    /// Increases with every re-plan; commands echo it.
    pub epoch: u64,
    pub robot: u32,
    /// A [`Role`] as u32.
    pub role: u32,
    /// A [`Law`] as u32.
    pub law: u32,
    /// Valid entries of `neighbours`.
    pub neighbour_count: u32,
    /// Gain k of the distance law.
    pub gain: f64,
    /// Gain of the displacement term ([`Law::Guarded`]).
    pub displacement_gain: f64,
    /// Speed cap of the single-integrator velocity, m/s.
    pub max_speed: f64,
    /// The target node this robot holds (index into the plan's targets).
    pub target_index: u32,
    /// Valid entries of `route`.
    pub route_len: u32,
    /// The placed target (formation) or parking spot (park), metres.
    pub target: [f64; 2],
    pub neighbours: [Neighbour; MAX_NEIGHBOURS],
    /// Waypoints round stopped robots, metres, to drive through in order
    /// (straight at each, neighbours ignored) before the role's own law
    /// takes over; empty when the straight way to `target` is clear.
    pub route: [[f64; 2]; MAX_ROUTE],
}

impl Assignment {
    /// An idle assignment (epoch 0).
    pub fn idle(robot: u32) -> Self {
        Self {
            epoch: 0,
            robot,
            role: Role::Idle as u32,
            law: Law::Paper as u32,
            neighbour_count: 0,
            gain: 0.0,
            displacement_gain: 0.0,
            max_speed: 0.0,
            target_index: u32::MAX,
            route_len: 0,
            target: [0.0; 2],
            neighbours: [Neighbour::default(); MAX_NEIGHBOURS],
            route: [[0.0; 2]; MAX_ROUTE],
        }
    }

    pub fn role(&self) -> Option<Role> {
        match self.role {
            0 => Some(Role::Idle),
            1 => Some(Role::Formation),
            2 => Some(Role::Park),
            _ => None,
        }
    }

    pub fn law(&self) -> Option<Law> {
        match self.law {
            0 => Some(Law::Paper),
            1 => Some(Law::Guarded),
            _ => None,
        }
    }

    /// The valid neighbours.
    pub fn neighbours(&self) -> &[Neighbour] {
        &self.neighbours[..(self.neighbour_count as usize).min(MAX_NEIGHBOURS)]
    }

    /// The valid waypoints of the route.
    pub fn route(&self) -> &[[f64; 2]] {
        &self.route[..(self.route_len as usize).min(MAX_ROUTE)]
    }

    /// Checks the assignment before an agent acts on it: known role and law,
    /// finite numbers, neighbour and route counts within bounds, no
    /// self-loop.
    pub fn validate(&self) -> Result<(), &'static str> {
        if self.role().is_none() {
            return Err("unknown role");
        }
        if self.law().is_none() {
            return Err("unknown law");
        }
        if self.neighbour_count as usize > MAX_NEIGHBOURS {
            return Err("too many neighbours");
        }
        if self.route_len as usize > MAX_ROUTE {
            return Err("too many waypoints");
        }
        let finite = [self.gain, self.displacement_gain, self.max_speed]
            .iter()
            .chain(self.target.iter())
            .chain(self.route().iter().flatten())
            .all(|v| v.is_finite());
        if !finite {
            return Err("non-finite number");
        }
        if self.gain < 0.0 || self.displacement_gain < 0.0 || self.max_speed < 0.0 {
            return Err("negative gain or speed");
        }
        for n in self.neighbours() {
            if n.robot == self.robot {
                return Err("a robot cannot be its own neighbour");
            }
            if !(n.desired_distance.is_finite()
                && n.desired_distance > 0.0
                && n.offset.iter().all(|v| v.is_finite()))
            {
                return Err("bad neighbour distance or offset");
            }
        }
        Ok(())
    }
}
