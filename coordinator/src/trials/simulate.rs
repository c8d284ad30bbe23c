//! One trial inside one process, with exactly the runtime's code: the
//! physics [`sim::physics::World`], one [`agent::controller::Controller`]
//! per robot, the assignments of [`Formation::assignments`], and the very
//! step functions the processes call: [`sim::step::observe`] (what the sim
//! publishes) -> every robot's [`Controller::answer`] from its own pose, its
//! neighbours' poses and its proximity reading (what each agent sends) ->
//! [`sim::step::advance`] (what the sim integrates). The supervisor's
//! criterion is the runtime's too (every edge within 0.025 m for `hold_s`,
//! checked on the poses each step publishes, before the step's motion).
//!
//! Started like `coordinator run`: `random_poses(N, arena, 0.2, seed)`, the
//! formation planned from those poses, epoch 1. So a trial and a run with
//! the same seed, sketch and settings move the same robots the same way.

use crate::runtime::convergence::{ConvergenceWatch, EDGE_TOLERANCE_M, max_edge_error};
use agent::controller::{Controller, ControllerParams};
use planner::formation::{Formation, FormationError, FormationParams, plan_formation};
use sim::initial::{InitialError, MIN_SPACING, random_poses};
use sim::physics::{DEFAULT_SENSING_RADIUS, ProximityError, World, WorldError};
use sim::step::{advance, observe};
use swarm_msgs::{Arena, ArenaError, Pose, RobotSpec, Vec2};

/// How long a trial may run and when it is over.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimConfig {
    /// Give up after this much simulated time, seconds (the 60 s).
    pub max_sim_time_s: f64,
    /// How long every edge must stay within 0.025 m, seconds (the
    /// runtime's default 1 s).
    pub hold_s: f64,
    /// Radius of the proximity reading, metres (the sim's 0.5 m).
    pub sensing_radius: f64,
    /// A formation whose robots all moved less than `stuck_motion_m` in the
    /// last `stuck_window_s` seconds without meeting the criterion is stuck:
    /// the trial ends there.
    pub stuck_window_s: f64,
    pub stuck_motion_m: f64,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            max_sim_time_s: 60.0,
            hold_s: 1.0,
            sensing_radius: DEFAULT_SENSING_RADIUS,
            stuck_window_s: 10.0,
            stuck_motion_m: 0.002,
        }
    }
}

/// Why a trial could not run.
#[derive(Debug, Clone, thiserror::Error)]
pub enum SimError {
    #[error(transparent)]
    Arena(#[from] ArenaError),
    #[error("cannot place the robots: {0}")]
    Initial(#[from] InitialError),
    #[error("cannot start the physics: {0}")]
    World(#[from] WorldError),
    #[error("cannot plan the formation: {0}")]
    Formation(String),
    #[error("proximity sensing failed: {0}")]
    Proximity(#[from] ProximityError),
    #[error(
        "the trial settings are invalid: max sim time {max_sim_time_s} s and hold {hold_s} s must be positive, finite numbers"
    )]
    Config { max_sim_time_s: f64, hold_s: f64 },
}

impl From<FormationError> for SimError {
    fn from(e: FormationError) -> Self {
        SimError::Formation(e.to_string())
    }
}

/// What one trial did.
#[derive(Debug, Clone)]
pub struct TrialRun {
    pub formation: Formation,
    /// Simulated time when the criterion was first met for good, seconds.
    pub converged_at: Option<f64>,
    /// The step whose poses ended the trial (the runtime report's `steps`).
    pub steps: u64,
    pub sim_time_s: f64,
    /// The robots stopped short of the shape (see [`SimConfig`]).
    pub stuck: bool,
    /// Worst edge error at the end, metres.
    pub max_edge_error_m: f64,
    /// Final positions of the assigned robots, in target order.
    pub final_positions: Vec<Vec2>,
    /// Contact events, moves undone by the physics, commands refused.
    pub contacts: u64,
    pub blocked_moves: u64,
    pub rejected_commands: u64,
    /// Steps where some robot's barrier found no safe velocity.
    pub infeasible_steps: u64,
}

/// The runtime's initial poses for `robots` robots in `arena`:
/// `random_poses(robots, arena, 0.2, seed)`, as the sim draws them.
pub fn initial_poses(robots: usize, arena: &Arena, seed: u64) -> Result<Vec<[f64; 3]>, SimError> {
    arena.validate()?;
    Ok(random_poses(robots, arena, MIN_SPACING, seed)?)
}

/// Plans `targets` for robots starting at `poses` and runs the swarm until
/// the formation converged, got stuck or ran out of time.
pub fn simulate(
    targets: &[Vec2],
    poses: &[[f64; 3]],
    params: &FormationParams,
    cfg: &SimConfig,
) -> Result<TrialRun, SimError> {
    simulate_observed(targets, poses, params, cfg, &mut |_| {})
}

/// [`simulate`], handing every published step's poses to `observe`.
pub fn simulate_observed(
    targets: &[Vec2],
    poses: &[[f64; 3]],
    params: &FormationParams,
    cfg: &SimConfig,
    observe: &mut dyn FnMut(&[Pose]),
) -> Result<TrialRun, SimError> {
    params.arena.validate()?;
    let mut world = World::new(params.arena, RobotSpec::default(), poses)?;
    let robots: Vec<Vec2> = poses.iter().map(|p| Vec2::new(p[0], p[1])).collect();
    let formation = plan_formation(targets, &robots, &[], params)?;
    run_formation_observed(&mut world, formation, cfg, observe)
}

/// Steps `world` under `formation` (epoch 1) like the sim's lockstep loop.
pub fn run_formation(
    world: &mut World,
    formation: Formation,
    cfg: &SimConfig,
) -> Result<TrialRun, SimError> {
    run_formation_observed(world, formation, cfg, &mut |_| {})
}

/// [`run_formation`], handing every published step's poses to `observe`
/// (e.g. a [`crate::runtime::report::Recorder`]).
pub fn run_formation_observed(
    world: &mut World,
    formation: Formation,
    cfg: &SimConfig,
    observe_poses: &mut dyn FnMut(&[Pose]),
) -> Result<TrialRun, SimError> {
    let mut controllers = controllers_for(world, &formation);
    run_epoch(world, &mut controllers, formation, 1, cfg, observe_poses)
}

/// One controller per robot of `world`, as every agent starts.
pub fn controllers_for(world: &World, formation: &Formation) -> Vec<Controller> {
    vec![Controller::new(ControllerParams::for_arena(formation.arena)); world.len()]
}

/// Steps `world` under `formation`, sent as assignment `epoch` to the
/// robots' `controllers` (kept from epoch to epoch, as every agent keeps
/// its own), until the criterion holds, the robots are stuck, or
/// `cfg.max_sim_time_s` has passed since this call began. The counters
/// in the result are the world's and the controllers' totals so far.
pub fn run_epoch(
    world: &mut World,
    controllers: &mut [Controller],
    formation: Formation,
    epoch: u64,
    cfg: &SimConfig,
    observe_poses: &mut dyn FnMut(&[Pose]),
) -> Result<TrialRun, SimError> {
    let positive = |v: f64| v.is_finite() && v > 0.0;
    if !(positive(cfg.max_sim_time_s) && cfg.hold_s.is_finite() && cfg.hold_s >= 0.0) {
        return Err(SimError::Config {
            max_sim_time_s: cfg.max_sim_time_s,
            hold_s: cfg.hold_s,
        });
    }
    let n = world.len();
    let assignments = formation.assignments(epoch, n);
    let mut watch = ConvergenceWatch::new(EDGE_TOLERANCE_M, cfg.hold_s);
    let mut poses: Vec<Pose> = Vec::with_capacity(n);
    let mut proximity = Vec::with_capacity(n);
    let mut neighbour_poses: Vec<Option<Pose>> = Vec::with_capacity(16);
    let mut commands: Vec<(usize, f64, f64)> = Vec::with_capacity(n);
    let mut positions = vec![Vec2::zeros(); formation.robot_for_target.len()];
    let mut stuck = StuckWatch::new(cfg, world.params().dt);
    let mut infeasible_steps = 0;
    let deadline_s = world.time_s() + cfg.max_sim_time_s;
    let (converged_at, stuck_now, err) = loop {
        // What the sim publishes at this step.
        observe(world, cfg.sensing_radius, &mut poses, &mut proximity)?;
        observe_poses(&poses);
        for (slot, &r) in positions.iter_mut().zip(&formation.robot_for_target) {
            *slot = Vec2::new(poses[r].x, poses[r].y);
        }
        // What the supervisor sees, before the step's motion.
        let time_s = world.time_s();
        let err = max_edge_error(&positions, &formation.edges);
        if let Some(t) = watch.update(time_s, err) {
            break (Some(t), false, err);
        }
        if time_s >= deadline_s {
            break (None, false, err);
        }
        if stuck.update(&positions) {
            break (None, true, err);
        }
        // What every agent answers.
        commands.clear();
        let mut infeasible = false;
        for k in 0..n {
            let a = &assignments[k];
            neighbour_poses.clear();
            neighbour_poses.extend(
                a.neighbours()
                    .iter()
                    .map(|nb| Some(poses[nb.robot as usize])),
            );
            let c = &mut controllers[k];
            let before = c.infeasible_steps();
            let cmd = c.answer(a, &poses[k], &neighbour_poses, &proximity[k]);
            infeasible |= c.infeasible_steps() > before;
            commands.push((k, cmd.v, cmd.w));
        }
        infeasible_steps += infeasible as u64;
        // What the sim integrates.
        advance(world, commands.iter().copied());
    };
    let counters = world.counters();
    Ok(TrialRun {
        converged_at,
        steps: world.step_count(),
        sim_time_s: world.time_s(),
        stuck: stuck_now,
        max_edge_error_m: err,
        final_positions: positions,
        contacts: counters.contacts,
        blocked_moves: counters.blocked_moves,
        rejected_commands: counters.rejected_commands
            + controllers
                .iter()
                .map(Controller::rejected_inputs)
                .sum::<u64>(),
        infeasible_steps,
        formation,
    })
}

/// Whether the formation robots stopped moving: positions sampled once per
/// simulated second, compared with those `stuck_window_s` earlier.
struct StuckWatch {
    every: u64,
    window: usize,
    limit2: f64,
    tick: u64,
    history: std::collections::VecDeque<Vec<Vec2>>,
}

impl StuckWatch {
    fn new(cfg: &SimConfig, dt: f64) -> Self {
        let every = (1.0 / dt).round().max(1.0) as u64;
        Self {
            every,
            window: cfg.stuck_window_s.max(0.0).round() as usize,
            limit2: cfg.stuck_motion_m * cfg.stuck_motion_m,
            tick: 0,
            history: std::collections::VecDeque::new(),
        }
    }

    fn update(&mut self, positions: &[Vec2]) -> bool {
        let due = self.tick.is_multiple_of(self.every);
        self.tick += 1;
        if !due || self.window == 0 {
            return false;
        }
        self.history.push_back(positions.to_vec());
        if self.history.len() <= self.window {
            return false;
        }
        let old = self.history.pop_front().expect("longer than the window");
        old.iter().zip(positions).all(|(a, b)| {
            let (dx, dy) = (a.x - b.x, a.y - b.y);
            dx * dx + dy * dy < self.limit2
        })
    }
}
