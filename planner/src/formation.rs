//! The planner's second entry point, [`plan_formation`]: from the targets
//! `Q` and where the robots stand to what every robot is told. The rigid
//! graph, who holds which target, where the shape is placed (clear of
//! robots that stopped), where the spare robots park, the routes round the
//! stopped robots, and the law and gains. [`messages`] turns the result into
//! the robots' assignment messages and back.

pub mod messages;
mod parking;

pub use parking::{CLEARANCE as PARKING_CLEARANCE, trip_cost};

use crate::assign::{AssignError, AssignmentCost, assign};
use crate::graph::{FormationGraph, GraphError, GraphKind, GraphParams, build};
use crate::obstacles::{avoid_obstacles, is_clear};
use crate::placement::{PlacementParams, place};
use crate::routes::plan_routes;
use crate::scaling::DEFAULT_MARGIN;
use parking::{assign_roles, parking_spots};
use serde::{Serialize, Serializer};
use swarm_msgs::limits::MAX_NEIGHBOURS;
use swarm_msgs::{Arena, Edge, Law, Vec2};

/// Gains and choices of a formation.
#[derive(Debug, Clone, Copy)]
pub struct FormationParams {
    pub law: Law,
    pub graph: GraphParams,
    /// Gain k of the distance law under the paper's method (the Robotarium
    /// example uses 10).
    pub gain: f64,
    /// Gain k of the distance term under the guarded law
    /// (`agent::law::guarded_velocity`).
    pub guarded_gain: f64,
    /// Gain k_d of the displacement and target terms (guarded law), 1/s.
    pub displacement_gain: f64,
    /// Speed cap of the single-integrator velocity, m/s.
    pub max_speed: f64,
    /// The arena, and the margin kept free of targets at its walls, metres.
    pub arena: Arena,
    pub margin: f64,
    /// Place the shape by shifting it only, never turning it (guarded law;
    /// [`PlacementParams::upright`]).
    pub upright: bool,
}

impl Default for FormationParams {
    fn default() -> Self {
        Self {
            law: Law::Guarded,
            // Delaunay + 4 nearest neighbours, capped at 8 neighbours per
            // robot: as reliable as the uncapped graph on the bundled
            // sketches, and bounded as the swarm grows
            // (docs/shape-guarantee.md).
            graph: GraphParams {
                kind: GraphKind::BoundedDegree,
                ..GraphParams::default()
            },
            gain: 10.0,
            guarded_gain: 10.0,
            displacement_gain: 2.0,
            max_speed: 0.15,
            arena: Arena::default(),
            margin: DEFAULT_MARGIN,
            upright: false,
        }
    }
}

/// Why a formation could not be planned.
#[derive(Debug, thiserror::Error)]
pub enum FormationError {
    #[error(transparent)]
    Graph(#[from] GraphError),
    #[error(transparent)]
    Assign(#[from] AssignError),
    #[error(
        "target {target} has {degree} neighbours, more than the {MAX_NEIGHBOURS} an assignment carries: use the bounded-degree graph"
    )]
    DegreeTooHigh { target: usize, degree: usize },
    #[error("no targets to form: draw something first")]
    NoTargets,
    #[error("no robot is left that can move to form the shape")]
    NoRobots,
}

/// Everything the robots are told, in target order.
#[derive(Debug, Clone, Serialize)]
pub struct Formation {
    /// The assignment epoch this formation went out as (0: not sent yet).
    pub epoch: u64,
    pub law: Law,
    /// The drawn targets Q, metres.
    pub targets: Vec<Vec2>,
    /// Where each robot is sent: Q placed in the arena (guarded) or Q as
    /// drawn (paper).
    pub placed: Vec<Vec2>,
    /// The rigid graph's edges over target indices.
    pub edges: Vec<Edge>,
    pub robot_for_target: Vec<usize>,
    /// (robot, parking spot) for the robots not needed.
    pub parking: Vec<(usize, Vec2)>,
    /// (robot, waypoints) for the robots that must drive round stopped
    /// robots first ([`crate::routes`]); empty without a fault.
    pub routes: Vec<(usize, Vec<Vec2>)>,
    pub rotation_deg: f64,
    /// The arena (serialized as its width and height).
    #[serde(serialize_with = "arena_size")]
    pub arena: Arena,
    pub gain: f64,
    pub displacement_gain: f64,
    pub max_speed: f64,
}

impl Formation {
    /// The robots of a swarm of `robots` that neither hold a target nor
    /// park: their agents are gone (stopped robots, obstacles).
    pub fn stopped_robots(&self, robots: usize) -> Vec<usize> {
        (0..robots)
            .filter(|r| {
                !self.robot_for_target.contains(r) && !self.parking.iter().any(|(p, _)| p == r)
            })
            .collect()
    }
}

fn arena_size<S: Serializer>(arena: &Arena, s: S) -> Result<S::Ok, S::Error> {
    [arena.width(), arena.height()].serialize(s)
}

/// Plans the formation of `targets` (strongest first) for a swarm whose
/// robots stand at `positions` (every robot, in robot order); the robots
/// listed in `stopped` cannot move and stay where they are, as obstacles.
///
/// The strongest targets are formed, as many as there are robots that can
/// move. The shape is placed (guarded law) or taken as drawn (paper's law),
/// then, when robots stopped, turned and shifted by the smallest rigid
/// motion that keeps every target clear of them ([`avoid_obstacles`]); if
/// none does, the targets they block are left out (at least three stay).
/// Finally every robot whose straight way is blocked gets a route round
/// them ([`plan_routes`]).
///
/// Used alike by `coordinator plan`, `run`, `serve`, the session's fault
/// recovery and the in-process trials.
pub fn plan_formation(
    targets: &[Vec2],
    positions: &[Vec2],
    stopped: &[usize],
    params: &FormationParams,
) -> Result<Formation, FormationError> {
    if targets.is_empty() {
        return Err(FormationError::NoTargets);
    }
    let ids: Vec<usize> = (0..positions.len())
        .filter(|k| !stopped.contains(k))
        .collect();
    if ids.is_empty() {
        return Err(FormationError::NoRobots);
    }
    let robots: Vec<Vec2> = ids.iter().map(|&k| positions[k]).collect();
    let obstacles: Vec<Vec2> = stopped
        .iter()
        .filter(|&&k| k < positions.len())
        .map(|&k| positions[k])
        .collect();
    let mut targets = targets[..targets.len().min(ids.len())].to_vec();
    let mut formation = loop {
        let mut formation = form_shape(&targets, &robots, params)?;
        formation.robot_for_target = formation.robot_for_target.iter().map(|&i| ids[i]).collect();
        for (r, _) in &mut formation.parking {
            *r = ids[*r];
        }
        if obstacles.is_empty() {
            break formation;
        }
        let area = params.arena.inner(params.margin);
        let members = formation.robot_for_target.clone();
        let member_pos: Vec<Vec2> = members.iter().map(|&k| positions[k]).collect();
        if let Some(c) =
            avoid_obstacles(&formation.placed, &member_pos, &members, &obstacles, &area)?
        {
            formation.placed = c.placed;
            formation.rotation_deg += c.turn_deg;
            formation.robot_for_target = c.robot_for_target;
            break formation;
        }
        // No turn or shift of the whole shape clears the stopped robots:
        // leave out the targets they block (the rest of the shape still
        // forms) rather than send robots where they cannot go.
        let keep: Vec<Vec2> = targets
            .iter()
            .zip(&formation.placed)
            .filter(|(_, q)| is_clear(**q, &obstacles))
            .map(|(t, _)| *t)
            .collect();
        if keep.len() == targets.len() || keep.len() < 3 {
            tracing::warn!("the formation cannot be placed clear of the stopped robots");
            break formation;
        }
        tracing::warn!(
            "no turn or shift of the formation clears the stopped robots: leaving out {} of its {} targets",
            targets.len() - keep.len(),
            targets.len()
        );
        targets = keep;
    };
    let goals = (formation.robot_for_target.iter().copied())
        .zip(formation.placed.iter().copied())
        .chain(formation.parking.iter().copied());
    let (routes, no_way) = plan_routes(goals, positions, &obstacles, &params.arena);
    let routed = routes.len();
    formation.routes = routes;
    if no_way > 0 {
        tracing::warn!("{no_way} robots have no way round the stopped robots");
    }
    if !obstacles.is_empty() {
        tracing::debug!(?obstacles, placed = ?formation.placed, routes = ?formation.routes, routed, "re-formed");
    }
    Ok(formation)
}

/// The shape for robots at `robots` (indices are positions in that slice,
/// N >= n): the rigid graph, the placement or the paper's assignment, and
/// the spare robots' parking spots.
fn form_shape(
    targets: &[Vec2],
    robots: &[Vec2],
    params: &FormationParams,
) -> Result<Formation, FormationError> {
    let graph: FormationGraph = build(targets, &params.graph)?;
    for i in 0..graph.n {
        let degree = graph.degree(i);
        if degree > MAX_NEIGHBOURS {
            return Err(FormationError::DegreeTooHigh { target: i, degree });
        }
    }
    let (placed, robot_for_target, parked, theta) = match params.law {
        Law::Paper => {
            let a = assign(targets, robots, AssignmentCost::Euclidean)?;
            (targets.to_vec(), a.robot_for_target, a.parked, 0.0)
        }
        Law::Guarded => {
            let placement = PlacementParams {
                upright: params.upright,
                ..PlacementParams::for_arena(&params.arena, params.margin)
            };
            let p = place(targets, robots, &placement)?;
            (p.placed, p.robot_for_target, p.parked, p.theta_rad)
        }
    };
    let (robot_for_target, parking) = match params.law {
        Law::Paper => {
            let parking = parking_spots(&placed, robots, &parked, &params.arena, params.margin)?;
            (robot_for_target, parking)
        }
        Law::Guarded => assign_roles(&placed, robots, &params.arena, params.margin)?,
    };
    Ok(Formation {
        epoch: 0,
        law: params.law,
        targets: targets.to_vec(),
        placed,
        edges: graph.edges,
        robot_for_target,
        parking,
        routes: Vec::new(),
        rotation_deg: theta.to_degrees(),
        arena: params.arena,
        gain: match params.law {
            Law::Paper => params.gain,
            Law::Guarded => params.guarded_gain,
        },
        displacement_gain: params.displacement_gain,
        max_speed: params.max_speed,
    })
}
