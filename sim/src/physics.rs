//! A world of Robotarium differential-drive robots: command limits, command
//! timeout, Euler unicycle steps, walls, contact resolution and counting,
//! proximity sensing.
//!
//! One [`World::step`] does, in order:
//! 1. For each robot, the command in force: its last good command, or
//!    v = w = 0 and the halted flag if that command is
//!    [`World::command_timeout_steps`] or more steps old.
//! 2. The Robotarium's Euler unicycle update (docs/method.md#unicycle-model-and-the-single-integrator-map):
//!    `x += dt v cos(th); y += dt v sin(th); th += dt w`, th wrapped to
//!    (-pi, pi]; then each disc is clamped inside the walls.
//! 3. Overlap resolution (module `contacts`: push apart along centre lines,
//!    undo the step's move as a last resort): no two centres ever end closer
//!    than the diameter.
//! 4. Contact counting: a contact event is a pair whose centres come within
//!    `RobotSpec::contact_distance` (the Robotarium's 0.135 m collision
//!    diameter) at a step when they were not within it the step before
//!    (pairs already that close at the start are not counted).
//!
//! Neighbour work goes through a uniform grid (module `grid`) rebuilt each step,
//! so a step is O(N). Buffers are reused: after construction a step
//! allocates nothing (the pair buffers hold 4 N pairs; the densest packing,
//! hexagonal, has 3 N pairs within 0.135 m). No hash maps and no threads:
//! the same inputs give bit-identical results on the same build and
//! platform (sin and cos come from the platform's libm).

mod command;
mod contacts;
mod grid;
mod proximity;

pub use command::{CommandOutcome, RejectReason, limit_command};
pub use proximity::{DEFAULT_SENSING_RADIUS, Nearby, ProximityError};

use crate::initial::{PoseError, validate_poses};
use contacts::Contacts;
use grid::Grid;
use std::f64::consts::{PI, TAU};
use swarm_msgs::Pose;
use swarm_msgs::{Arena, ArenaError, RobotSpec, RobotSpecError};
use thiserror::Error;

/// Steps a command stays in force: 15 steps of 0.033 s, about 0.5 s.
pub const DEFAULT_COMMAND_TIMEOUT_STEPS: u64 = 15;

/// One robot's state after the last step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RobotState {
    /// Position, metres.
    pub x: f64,
    pub y: f64,
    /// Heading, radians in (-pi, pi].
    pub theta: f64,
    /// Linear and angular speed applied in the last step (after limits and
    /// the timeout), m/s and rad/s.
    pub v: f64,
    pub w: f64,
    /// The robot's commands stopped (older than the timeout), so it halted.
    pub halted: bool,
}

/// Running totals since the world started.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Counters {
    /// Contact events: pairs that started touching (each touch counts once).
    pub contacts: u64,
    /// Commands refused: non-finite values or an unknown robot.
    pub rejected_commands: u64,
    /// Commands cut to the speed or wheel limits.
    pub clamped_commands: u64,
    /// Robots halted at the last step because their commands stopped.
    pub halted: u32,
    /// Robot moves undone because a squeeze could not be resolved by
    /// pushing (the robot stayed where it was for that step).
    pub blocked_moves: u64,
}

/// Why a world could not be built or configured.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum WorldError {
    #[error(transparent)]
    Arena(#[from] ArenaError),
    #[error(transparent)]
    Robot(#[from] RobotSpecError),
    #[error(transparent)]
    Pose(#[from] PoseError),
    #[error(
        "the arena ({width:.3} x {height:.3} m) is smaller than one robot ({diameter} m across): use a larger --arena"
    )]
    ArenaTooSmall {
        width: f64,
        height: f64,
        diameter: f64,
    },
    #[error("{robots} robots is more than one world can hold ({max}); split the swarm")]
    TooManyRobots { robots: usize, max: usize },
    #[error("the command timeout must be at least 1 step (0 would ignore every command)")]
    ZeroTimeout,
}

/// A robot's last good command and the step it arrived at.
#[derive(Debug, Clone, Copy, Default)]
struct CommandSlot {
    v: f64,
    w: f64,
    stamp: u64,
}

/// The simulated robots. See the module docs for what a step does.
#[derive(Debug, Clone)]
pub struct World {
    arena: Arena,
    params: RobotSpec,
    timeout: u64,
    robots: Vec<RobotState>,
    commands: Vec<CommandSlot>,
    /// Positions before the current step's motion.
    prev: Vec<[f64; 2]>,
    grid: Grid,
    /// Touching pairs and the overlap resolution's buffers.
    contacts: Contacts,
    step: u64,
    counters: Counters,
}

/// Wraps an angle to (-pi, pi].
pub fn wrap_angle(theta: f64) -> f64 {
    let t = theta.rem_euclid(TAU);
    if t > PI { t - TAU } else { t }
}

impl World {
    /// A world with robots at `poses` (`[x, y, theta]`, metres and radians;
    /// theta is wrapped to (-pi, pi]). Refuses invalid parameters, non-finite
    /// poses, discs outside the arena and overlapping robots (centres closer
    /// than the diameter). Every robot starts with the command (0, 0)
    /// stamped at step 0, so a robot that never hears a command halts after
    /// the timeout like one whose commands stopped.
    pub fn new(arena: Arena, params: RobotSpec, poses: &[[f64; 3]]) -> Result<World, WorldError> {
        arena.validate()?;
        params.validate()?;
        if arena.width() < params.diameter || arena.height() < params.diameter {
            return Err(WorldError::ArenaTooSmall {
                width: arena.width(),
                height: arena.height(),
                diameter: params.diameter,
            });
        }
        let max = u32::MAX as usize / 2;
        if poses.len() > max {
            return Err(WorldError::TooManyRobots {
                robots: poses.len(),
                max,
            });
        }
        validate_poses(poses, &arena, params.diameter)?;
        let mut robots: Vec<RobotState> = poses
            .iter()
            .map(|&[x, y, theta]| RobotState {
                x,
                y,
                theta: wrap_angle(theta),
                ..RobotState::default()
            })
            .collect();
        // Cells a hair wider than the contact distance so rounding in the
        // cell index never hides a pair at exactly that distance.
        let mut grid = Grid::new(&arena, params.contact_distance * (1.0 + 1e-9), robots.len());
        let mut contacts = Contacts::new(robots.len());
        // No robot moved, so nothing overlaps: this only records the pairs
        // touching at the start (not counted as contact events).
        let prev: Vec<[f64; 2]> = robots.iter().map(|r| [r.x, r.y]).collect();
        contacts.resolve(&mut grid, &mut robots, &prev, &arena, &params);
        Ok(World {
            arena,
            params,
            timeout: DEFAULT_COMMAND_TIMEOUT_STEPS,
            commands: vec![CommandSlot::default(); robots.len()],
            prev,
            contacts,
            grid,
            robots,
            step: 0,
            counters: Counters::default(),
        })
    }

    /// Sets how many steps a command stays in force (default
    /// [`DEFAULT_COMMAND_TIMEOUT_STEPS`]). A command that arrived at step s
    /// drives steps s .. s + timeout - 1; from step s + timeout on the robot
    /// halts until a new command arrives.
    pub fn set_command_timeout_steps(&mut self, steps: u64) -> Result<(), WorldError> {
        if steps == 0 {
            return Err(WorldError::ZeroTimeout);
        }
        self.timeout = steps;
        Ok(())
    }

    /// Gives robot `robot` the unicycle command (v, w) (m/s, rad/s), stamped
    /// with the current step. Non-finite values and unknown robots are
    /// rejected and counted, and never reach the integrator (the robot keeps
    /// its previous good command, which still expires on time). Values over
    /// the limits are cut as the Robotarium does ([`limit_command`]) and
    /// counted.
    pub fn set_command(&mut self, robot: usize, v: f64, w: f64) -> CommandOutcome {
        if robot >= self.robots.len() {
            self.counters.rejected_commands += 1;
            return CommandOutcome::Rejected {
                reason: RejectReason::UnknownRobot {
                    robot,
                    robots: self.robots.len(),
                },
            };
        }
        if !(v.is_finite() && w.is_finite()) {
            self.counters.rejected_commands += 1;
            return CommandOutcome::Rejected {
                reason: RejectReason::NonFinite { v, w },
            };
        }
        let (v2, w2, clamped) = limit_command(&self.params, v, w);
        self.commands[robot] = CommandSlot {
            v: v2,
            w: w2,
            stamp: self.step,
        };
        if clamped {
            self.counters.clamped_commands += 1;
            CommandOutcome::Clamped { v: v2, w: w2 }
        } else {
            CommandOutcome::Accepted
        }
    }

    /// Advances the world by one time step `dt` (see the module docs).
    pub fn step(&mut self) {
        let dt = self.params.dt;
        let r = self.params.radius();
        let mut halted = 0u32;
        for ((robot, slot), prev) in self
            .robots
            .iter_mut()
            .zip(&self.commands)
            .zip(&mut self.prev)
        {
            let stale = self.step - slot.stamp >= self.timeout;
            let (v, w) = if stale { (0.0, 0.0) } else { (slot.v, slot.w) };
            halted += stale as u32;
            *prev = [robot.x, robot.y];
            let th = robot.theta;
            let (x, y) =
                self.arena
                    .clamp_disc(robot.x + dt * v * th.cos(), robot.y + dt * v * th.sin(), r);
            *robot = RobotState {
                x,
                y,
                theta: wrap_angle(th + dt * w),
                v,
                w,
                halted: stale,
            };
        }
        let (new_contacts, undone) = self.contacts.resolve(
            &mut self.grid,
            &mut self.robots,
            &self.prev,
            &self.arena,
            &self.params,
        );
        self.counters.contacts += new_contacts;
        self.counters.blocked_moves += undone;
        self.counters.halted = halted;
        self.step += 1;
    }

    /// Every robot's state, in id order.
    pub fn robots(&self) -> &[RobotState] {
        &self.robots
    }

    /// One robot's state, if it exists.
    pub fn robot(&self, robot: usize) -> Option<&RobotState> {
        self.robots.get(robot)
    }

    /// Number of robots.
    pub fn len(&self) -> usize {
        self.robots.len()
    }

    /// Whether the world has no robots.
    pub fn is_empty(&self) -> bool {
        self.robots.is_empty()
    }

    /// Continues the clock of an earlier world: the next step published is
    /// `step` (a restarted sim, `sim --start-step`, so simulated times keep
    /// meaning what they meant). Every robot's command is stamped at that
    /// step, so one that hears nothing halts after the timeout as at a start.
    pub fn start_at_step(&mut self, step: u64) {
        self.step = step;
        for c in &mut self.commands {
            c.stamp = step;
        }
    }

    /// Steps taken since the start.
    pub fn step_count(&self) -> u64 {
        self.step
    }

    /// Simulated time, seconds: steps times dt.
    pub fn time_s(&self) -> f64 {
        self.step as f64 * self.params.dt
    }

    /// Running totals.
    pub fn counters(&self) -> Counters {
        self.counters
    }

    /// Pairs (i < j) currently within the contact distance, sorted.
    pub fn touching_pairs(&self) -> &[(u32, u32)] {
        self.contacts.touching()
    }

    /// The arena.
    pub fn arena(&self) -> &Arena {
        &self.arena
    }

    /// The robot constants.
    pub fn params(&self) -> &RobotSpec {
        &self.params
    }

    /// Steps a command stays in force.
    pub fn command_timeout_steps(&self) -> u64 {
        self.timeout
    }

    /// One robot's pose as the `robot/K/pose` message, if it exists.
    pub fn pose(&self, robot: usize) -> Option<Pose> {
        let r = self.robots.get(robot)?;
        Some(Pose {
            step: self.step,
            time_s: self.time_s(),
            x: r.x,
            y: r.y,
            theta: r.theta,
            v: r.v,
            w: r.w,
            robot: robot as u32,
            flags: if r.halted { Pose::FLAG_HALTED } else { 0 },
        })
    }
}
