//! Glue from the planner's and the runtime's results to the figure module.

use crate::figure::{PlanFigure, RunFigure, draw_plan_figure, draw_run_figure};
use crate::plan::Vec2;
use crate::plan::align::align;
use crate::plan::graph::FormationGraph;
use crate::plan::targets::Extraction;
use crate::runtime::run::RunOutcome;
use std::path::Path;

/// The paper's Fig. 1 for one sketch.
pub fn plan(
    gray: &image::GrayImage,
    extraction: &Extraction,
    graph: &FormationGraph,
    arena: [f64; 2],
    path: &Path,
) -> anyhow::Result<()> {
    let corners: Vec<(f32, f32)> = extraction.corners.iter().map(|c| (c.x, c.y)).collect();
    let targets: Vec<[f64; 2]> = extraction.targets.iter().map(|q| [q.x, q.y]).collect();
    let edges: Vec<(usize, usize, f64)> = graph
        .edges
        .iter()
        .map(|e| (e.i, e.j, e.desired_distance))
        .collect();
    let log = &extraction.log;
    draw_plan_figure(
        &PlanFigure {
            sketch: gray,
            log: (log.data(), log.width() as u32, log.height() as u32),
            corners: &corners,
            targets: &targets,
            edges: &edges,
            arena,
            title: format!("{} targets, {} edges", targets.len(), edges.len()),
        },
        path,
    )?;
    Ok(())
}

/// The converged robots over the aligned target shape, with their paths.
pub fn run(
    outcome: &RunOutcome,
    final_poses: &[[f64; 3]],
    parked: &[[f64; 2]],
    stopped: &[[f64; 2]],
    path: &Path,
) -> anyhow::Result<()> {
    let f = &outcome.formation;
    let targets: Vec<Vec2> = f.targets.iter().map(|q| Vec2::new(q[0], q[1])).collect();
    let realized: Vec<Vec2> = final_poses.iter().map(|p| Vec2::new(p[0], p[1])).collect();
    let aligned: Vec<[f64; 2]> = match align(&targets, &realized) {
        Ok(a) => targets
            .iter()
            .map(|q| a.apply(*q))
            .map(|p| [p.x, p.y])
            .collect(),
        Err(_) => f.targets.clone(),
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
            title,
        },
        path,
    )?;
    Ok(())
}
