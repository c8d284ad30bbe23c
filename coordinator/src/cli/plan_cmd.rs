//! `coordinator plan`: targets, rigid graph and (with `--initial`) the
//! assignment, as JSON or a short summary. No process is started.

use super::common::SketchArgs;
use crate::plan::Vec2;
use crate::plan::formation::plan_formation;
use crate::plan::graph::build_with_report;
use crate::plan::rigidity::rigidity_rank;
use crate::runtime::report::write_atomically;
use anyhow::Context;
use clap::Args;
use serde::Serialize;
use std::path::PathBuf;

#[derive(Debug, Clone, Args)]
pub struct PlanArgs {
    #[command(flatten)]
    pub sketch: SketchArgs,
    /// Robot positions, CSV `x,y[,theta]` one robot a line: adds the assignment.
    #[arg(long)]
    pub initial: Option<PathBuf>,
    /// Write the plan as JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Draw the plan (sketch, edges, corners, targets and graph) here (.png or .svg).
    #[arg(long)]
    pub figure: Option<PathBuf>,
}

/// The `--json` output.
#[derive(Debug, Serialize)]
pub struct PlanJson {
    pub n: usize,
    pub robots: usize,
    pub d_min: f64,
    pub corners: usize,
    pub targets: Vec<[f64; 2]>,
    pub edges: Vec<[f64; 3]>,
    pub graph: String,
    pub max_degree: usize,
    pub rigidity_rank: usize,
    pub required_rank: usize,
    pub law: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub assignment: Option<Vec<usize>>,
    /// Sum over targets of |p_robot - q_target| (the paper's cost), metres.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub assignment_cost: Option<f64>,
    /// Where each target is placed in the arena (guarded law).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub placed_targets: Option<Vec<[f64; 2]>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub parked: Option<Vec<usize>>,
}

pub fn run(args: &PlanArgs) -> anyhow::Result<()> {
    let (gray, extraction) = args.sketch.extract()?;
    let targets = &extraction.targets;
    let (graph, report) = build_with_report(targets, &args.sketch.formation_params().graph)?;
    let rank = rigidity_rank(targets, &graph.edges);
    let mut out = PlanJson {
        n: targets.len(),
        robots: args.sketch.robots,
        d_min: args.sketch.d_min,
        corners: extraction.corners.len(),
        targets: targets.iter().map(|q| [q.x, q.y]).collect(),
        edges: graph.edge_list(),
        graph: args.sketch.graph.to_string(),
        max_degree: report.max_degree,
        rigidity_rank: rank,
        required_rank: crate::plan::rigidity::required_rank(targets.len()),
        law: args.sketch.law.name().to_string(),
        assignment: None,
        assignment_cost: None,
        placed_targets: None,
        parked: None,
    };
    if let Some(path) = &args.initial {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read the robot positions {}", path.display()))?;
        let poses = sim::initial::read_poses_csv(&text)
            .with_context(|| format!("in the robot positions {}", path.display()))?;
        anyhow::ensure!(
            poses.len() >= targets.len(),
            "{} gives {} robots but the sketch has {} targets: give at least as many robots, or raise --d-min",
            path.display(),
            poses.len(),
            targets.len()
        );
        let robots: Vec<Vec2> = poses.iter().map(|p| Vec2::new(p[0], p[1])).collect();
        let f = plan_formation(targets, &robots, &args.sketch.formation_params())?;
        let cost = f
            .robot_for_target
            .iter()
            .zip(&f.placed)
            .map(|(&r, q)| (robots[r] - Vec2::new(q[0], q[1])).norm())
            .sum();
        out.assignment = Some(f.robot_for_target.clone());
        out.assignment_cost = Some(cost);
        out.placed_targets = Some(f.placed.clone());
        out.parked = Some(f.parking.iter().map(|(r, _)| *r).collect());
    }
    if let Some(path) = &args.figure {
        super::figures::plan(&gray, &extraction, &graph, args.sketch.arena(), path)?;
    }
    match &args.json {
        Some(path) => {
            let json = serde_json::to_vec_pretty(&out)?;
            write_atomically(path, &json)?;
        }
        None => print_summary(&out),
    }
    Ok(())
}

fn print_summary(p: &PlanJson) {
    let spare = p.robots.saturating_sub(p.n);
    println!(
        "{} targets from {} corners (d_min {} m); {} of {} robots used{}",
        p.n,
        p.corners,
        p.d_min,
        p.n.min(p.robots),
        p.robots,
        if spare > 0 {
            format!(", {spare} will park")
        } else {
            String::new()
        }
    );
    println!(
        "graph {}: {} edges, max degree {}, rigidity rank {} of {} needed ({})",
        p.graph,
        p.edges.len(),
        p.max_degree,
        p.rigidity_rank,
        p.required_rank,
        if p.rigidity_rank == p.required_rank {
            "rigid"
        } else {
            "NOT rigid"
        }
    );
    for (i, q) in p.targets.iter().enumerate() {
        println!("  target {i:>3}: ({:+.3}, {:+.3}) m", q[0], q[1]);
    }
    if let (Some(a), Some(c)) = (&p.assignment, p.assignment_cost) {
        println!("assignment (robot per target): {a:?}, total travel {c:.3} m");
    }
}
