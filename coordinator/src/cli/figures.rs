//! Glue from the planner's and the runtime's results to the figure module.

use crate::figure::{PlanFigure, RunFigure, draw_plan_figure, draw_run_figure};
use crate::runtime::run::RunOutcome;
use planner::align::align;
use planner::targets::Extraction;
use std::path::Path;
use swarm_msgs::{Arena, Edge, Vec2};

/// The paper's Fig. 1 for one sketch.
pub fn plan(
    gray: &image::GrayImage,
    extraction: &Extraction,
    edges: &[Edge],
    arena: Arena,
    path: &Path,
) -> anyhow::Result<()> {
    let corners: Vec<(f32, f32)> = extraction.corners.iter().map(|c| (c.x, c.y)).collect();
    let targets = &extraction.targets;
    let log = &extraction.log;
    draw_plan_figure(
        &PlanFigure {
            sketch: gray,
            log: (log.data(), log.width() as u32, log.height() as u32),
            corners: &corners,
            targets,
            edges,
            arena,
            title: format!("{} targets, {} edges", targets.len(), edges.len()),
        },
        path,
    )?;
    Ok(())
}

/// The converged robots over the aligned target shape, with their paths,
/// and under them the sketch's `ink` (metres, the targets' frame) moved
/// by the same rotation and translation as the targets.
pub fn run(
    outcome: &RunOutcome,
    final_poses: &[[f64; 3]],
    parked: &[Vec2],
    stopped: &[Vec2],
    ink: &[Vec2],
    path: &Path,
) -> anyhow::Result<()> {
    let f = &outcome.formation;
    let realized: Vec<Vec2> = final_poses.iter().map(|p| Vec2::new(p[0], p[1])).collect();
    let (aligned, ink): (Vec<Vec2>, Vec<Vec2>) = match align(&f.targets, &realized) {
        Ok(a) => (
            f.targets.iter().map(|q| a.apply(*q)).collect(),
            ink.iter().map(|q| a.apply(*q)).collect(),
        ),
        Err(_) => (f.targets.clone(), ink.to_vec()),
    };
    let r = &outcome.report;
    let title = if r.converged {
        format!(
            "Formed in {:.1} s, turned {:.1}°, max edge error {:.3} m",
            r.convergence_time_s.unwrap_or(r.sim_time_s),
            r.rotation_deg,
            r.max_edge_error_m
        )
    } else {
        format!(
            "Not formed after {:.1} s (max edge error {:.3} m)",
            r.sim_time_s, r.max_edge_error_m
        )
    };
    draw_run_figure(
        &RunFigure {
            arena: f.arena,
            targets_aligned: &aligned,
            edges: &f.edges,
            final_poses,
            robot_ids: &f.robot_for_target,
            paths: &outcome.paths,
            parked,
            stopped,
            ink: &ink,
            title,
        },
        path,
    )?;
    Ok(())
}
