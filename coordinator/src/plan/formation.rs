//! From targets and the robots' actual positions to what every robot is
//! told: the rigid graph, who holds which target, where the shape is placed,
//! where the spare robots park, and the law and gains.

mod parking;

pub use parking::{CLEARANCE as PARKING_CLEARANCE, trip_cost};

use super::Vec2;
use super::assign::{AssignError, AssignmentCost, assign};
use super::graph::{FormationGraph, GraphError, GraphKind, GraphParams, build};
use super::placement::{PlacementParams, place};
use parking::{assign_roles, parking_spots};
use serde::Serialize;
use swarm_msgs::limits::{MAX_NEIGHBOURS, MAX_ROUTE};
use swarm_msgs::{Assignment, Law, Neighbour, Role};

/// Which method moves the robots.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum LawChoice {
    /// The paper's method: minimum Euclidean-cost assignment to the drawn
    /// targets and the plain distance law.
    Paper,
    /// The shape placed jointly with the assignment (proper rotations only),
    /// then the distance law plus a displacement term towards it.
    Guarded,
}

impl LawChoice {
    pub fn name(self) -> &'static str {
        match self {
            Self::Paper => "paper",
            Self::Guarded => "guarded",
        }
    }
}

/// Gains and choices of a formation.
#[derive(Debug, Clone, Copy)]
pub struct FormationParams {
    pub law: LawChoice,
    pub graph: GraphParams,
    /// Gain k of the distance law under the paper's method (the Robotarium
    /// example uses 10).
    pub gain: f64,
    /// Gain k of the distance term under the guarded law
    /// (agent::law::anchored_velocity).
    pub guarded_gain: f64,
    /// Gain k_d of the displacement and target terms (guarded law), 1/s.
    pub displacement_gain: f64,
    /// Speed cap of the single-integrator velocity, m/s.
    pub max_speed: f64,
    /// Arena width, height and the margin kept free at its walls, metres.
    pub arena: [f64; 2],
    pub margin: f64,
}

impl Default for FormationParams {
    fn default() -> Self {
        Self {
            law: LawChoice::Guarded,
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
            arena: [3.2, 2.0],
            margin: 0.2,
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
}

/// Everything the robots are told, in target order.
#[derive(Debug, Clone, Serialize)]
pub struct Formation {
    /// The assignment epoch this formation went out as (0: not sent yet).
    pub epoch: u64,
    pub law: LawChoice,
    /// The drawn targets Q, metres.
    pub targets: Vec<[f64; 2]>,
    /// Where each robot is sent: Q placed in the arena (guarded) or Q as
    /// drawn (paper).
    pub placed: Vec<[f64; 2]>,
    /// Edges [i, j, d_ij] over target indices.
    pub edges: Vec<(usize, usize, f64)>,
    pub robot_for_target: Vec<usize>,
    /// (robot, parking spot) for the robots not needed.
    pub parking: Vec<(usize, [f64; 2])>,
    /// (robot, waypoints) for the robots that must drive round stopped
    /// robots first ([`crate::plan::route`]); empty without a fault.
    pub routes: Vec<(usize, Vec<[f64; 2]>)>,
    pub rotation_deg: f64,
    /// Arena width and height, metres.
    pub arena: [f64; 2],
    pub gain: f64,
    pub displacement_gain: f64,
    pub max_speed: f64,
}

/// Plans the formation of `targets` for robots at `robots` (N >= n).
pub fn plan_formation(
    targets: &[Vec2],
    robots: &[Vec2],
    params: &FormationParams,
) -> Result<Formation, FormationError> {
    if targets.is_empty() {
        return Err(FormationError::NoTargets);
    }
    let graph: FormationGraph = build(targets, &params.graph)?;
    for i in 0..graph.n {
        let degree = graph.degree(i);
        if degree > MAX_NEIGHBOURS {
            return Err(FormationError::DegreeTooHigh { target: i, degree });
        }
    }
    let [w, h] = params.arena;
    let (placed, robot_for_target, parked, theta) = match params.law {
        LawChoice::Paper => {
            let a = assign(targets, robots, AssignmentCost::Euclidean)?;
            (targets.to_vec(), a.robot_for_target, a.parked, 0.0)
        }
        LawChoice::Guarded => {
            let p = place(
                targets,
                robots,
                &PlacementParams::for_arena(w, h, params.margin),
            )?;
            (p.placed, p.robot_for_target, p.parked, p.theta_rad)
        }
    };
    let (robot_for_target, parking) = match params.law {
        LawChoice::Paper => {
            let parking = parking_spots(&placed, robots, &parked, [w, h], params.margin)?;
            (robot_for_target, parking)
        }
        LawChoice::Guarded => assign_roles(&placed, robots, [w, h], params.margin)?,
    };
    Ok(Formation {
        epoch: 0,
        law: params.law,
        targets: targets.iter().map(|q| [q.x, q.y]).collect(),
        placed: placed.iter().map(|q| [q.x, q.y]).collect(),
        edges: graph
            .edges
            .iter()
            .map(|e| (e.i, e.j, e.desired_distance))
            .collect(),
        robot_for_target,
        parking,
        routes: Vec::new(),
        rotation_deg: theta.to_degrees(),
        arena: params.arena,
        gain: match params.law {
            LawChoice::Paper => params.gain,
            LawChoice::Guarded => params.guarded_gain,
        },
        displacement_gain: params.displacement_gain,
        max_speed: params.max_speed,
    })
}

impl Formation {
    /// The assignment message of every robot 0..robots (epoch `epoch`).
    pub fn assignments(&self, epoch: u64, robots: usize) -> Vec<Assignment> {
        let mut out: Vec<Assignment> = (0..robots as u32).map(Assignment::idle).collect();
        for a in &mut out {
            a.epoch = epoch;
        }
        let law = match self.law {
            LawChoice::Paper => Law::Paper,
            LawChoice::Guarded => Law::Guarded,
        };
        for (i, &r) in self.robot_for_target.iter().enumerate() {
            let a = &mut out[r];
            a.role = Role::Formation as u32;
            a.law = law as u32;
            a.gain = self.gain;
            a.displacement_gain = self.displacement_gain;
            a.max_speed = self.max_speed;
            a.target_index = i as u32;
            a.target = self.placed[i];
            let mut count = 0;
            for &(ei, ej, d) in &self.edges {
                let j = if ei == i {
                    ej
                } else if ej == i {
                    ei
                } else {
                    continue;
                };
                if count == MAX_NEIGHBOURS {
                    break;
                }
                a.neighbours[count] = Neighbour {
                    robot: self.robot_for_target[j] as u32,
                    _reserved: 0,
                    desired_distance: d,
                    offset: [
                        self.placed[i][0] - self.placed[j][0],
                        self.placed[i][1] - self.placed[j][1],
                    ],
                };
                count += 1;
            }
            a.neighbour_count = count as u32;
        }
        for &(r, spot) in &self.parking {
            let a = &mut out[r];
            a.role = Role::Park as u32;
            a.max_speed = self.max_speed;
            a.gain = 1.0;
            a.target = spot;
        }
        for (r, way) in &self.routes {
            let a = &mut out[*r];
            let len = way.len().min(MAX_ROUTE);
            a.route[..len].copy_from_slice(&way[..len]);
            a.route_len = len as u32;
        }
        out
    }
}
