//! One moment of a recording as the run figure draws it: every robot
//! where it was, the formation in force then (its targets aligned onto
//! the robots by the rotation and translation that fit them best, its
//! edges), the paths so far, the parked and the stopped robots, and the
//! sketch's ink moved like the targets.

use super::timeline::Timeline;
use crate::figure::RunFigure;
use planner::align::align;
use swarm_msgs::{Arena, Edge, Vec2};

/// Every third pose makes a path point (a path of a few hundred points
/// per robot looks the same as one of every step).
const PATH_EVERY: usize = 3;

/// The run figure's data at one step, owned.
pub struct Moment {
    pub arena: Arena,
    /// The step's simulated time, seconds.
    pub time_s: f64,
    pub epoch: u64,
    pub targets_aligned: Vec<Vec2>,
    pub edges: Vec<Edge>,
    pub final_poses: Vec<[f64; 3]>,
    pub robot_ids: Vec<usize>,
    pub paths: Vec<Vec<Vec2>>,
    pub parked: Vec<Vec2>,
    pub stopped: Vec<Vec2>,
    pub ink: Vec<Vec2>,
    /// Robots stopped by then (count, for the words).
    pub stopped_count: usize,
}

impl Moment {
    /// The moment at `step`; `ink` is the sketch's ink in the drawing's
    /// frame ([`super::drawing::Drawing::ink`]).
    pub fn at(tl: &Timeline, step: usize, ink: &[Vec2]) -> Self {
        let poses = &tl.poses[step];
        let f = tl.epoch_at(step).cloned().unwrap_or_default();
        let at = |r: &usize| poses.get(*r).map(|p| Vec2::new(p[0], p[1]));
        let final_poses: Vec<[f64; 3]> = f
            .robot_for_target
            .iter()
            .map(|&r| poses.get(r).copied().unwrap_or([0.0; 3]))
            .collect();
        let realized: Vec<Vec2> = final_poses.iter().map(|p| Vec2::new(p[0], p[1])).collect();
        let (targets_aligned, ink) = match align(&f.targets, &realized) {
            Ok(a) => (
                f.targets.iter().map(|q| a.apply(*q)).collect(),
                ink.iter().map(|q| a.apply(*q)).collect(),
            ),
            Err(_) => (f.targets.clone(), ink.to_vec()),
        };
        let paths = f
            .robot_for_target
            .iter()
            .map(|&r| {
                tl.poses[..=step]
                    .iter()
                    .step_by(PATH_EVERY)
                    .filter_map(|s| s.get(r).map(|p| Vec2::new(p[0], p[1])))
                    .collect()
            })
            .collect();
        Self {
            arena: tl.arena(),
            time_s: tl.time_of(step),
            epoch: f.epoch,
            targets_aligned,
            edges: f.edges.clone(),
            robot_ids: f.robot_for_target.clone(),
            final_poses,
            paths,
            parked: f.parking.iter().filter_map(|(r, _)| at(r)).collect(),
            stopped: f.stopped.iter().filter_map(at).collect(),
            stopped_count: f.stopped.len(),
            ink,
        }
    }

    /// "at 2.500 s (assignment 2, 6 robots in the shape, 2 stopped)".
    pub fn words(&self) -> String {
        format!(
            "at {:.3} s (assignment {}, {} robots in the shape, {} stopped)",
            self.time_s,
            self.epoch,
            self.robot_ids.len(),
            self.stopped_count
        )
    }

    /// The run figure of this moment.
    pub fn figure(&self) -> RunFigure<'_> {
        RunFigure {
            arena: self.arena,
            targets_aligned: &self.targets_aligned,
            edges: &self.edges,
            final_poses: &self.final_poses,
            robot_ids: &self.robot_ids,
            paths: &self.paths,
            parked: &self.parked,
            stopped: &self.stopped,
            ink: &self.ink,
            title: format!(
                "t = {:.2} s, assignment {}: {} robots in the shape, {} stopped",
                self.time_s,
                self.epoch,
                self.robot_ids.len(),
                self.stopped_count
            ),
        }
    }
}
