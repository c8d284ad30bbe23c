//! `coordinator plan`: targets, rigid graph and (with `--initial`) the
//! placement and assignment, as JSON or a short summary. No process is
//! started.

use super::sketch_args::SketchArgs;
use crate::output;
use clap::Args;
use planner::formation::plan_formation;
use planner::graph::{FormationGraph, build_with_report};
use planner::rigidity::{required_rank, rigidity_rank};
use serde::Serialize;
use std::path::PathBuf;
use swarm_msgs::input::read_bounded;
use swarm_msgs::{Edge, Vec2};

/// Largest `--initial` file read, bytes (a 1024-robot CSV is about 40 KiB).
pub const MAX_POSES_FILE_BYTES: u64 = 1 << 20;

#[derive(Debug, Clone, Args)]
#[command(
    after_help = "Examples:\n  coordinator plan --sketch examples/sketches/letter_a.png\n  coordinator plan --sketch star.png --robots 12 --figure plan.png --json plan.json\n  coordinator plan --sketch star.png --robots 3 --initial robots.csv --json -"
)]
pub struct PlanArgs {
    #[command(flatten)]
    pub sketch: SketchArgs,
    /// Robot positions, CSV `x,y[,theta]` one robot a line: adds the assignment.
    #[arg(long)]
    pub initial: Option<PathBuf>,
    /// Write the plan as JSON to FILE (`--json` alone or `--json -`:
    /// standard output).
    #[arg(long, value_name = "FILE", num_args = 0..=1, default_missing_value = "-")]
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
    pub targets: Vec<Vec2>,
    pub edges: Vec<Edge>,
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
    pub placed_targets: Option<Vec<Vec2>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub parked: Option<Vec<usize>>,
    /// How much of the drawing the targets show ([`planner::fidelity`]).
    pub fidelity: planner::fidelity::Fidelity,
}

pub fn run(args: &PlanArgs) -> anyhow::Result<()> {
    output::one_stdout(&[args.json.as_deref(), args.figure.as_deref()])?;
    let (gray, extraction) = args.sketch.extract()?;
    let targets = &extraction.targets;
    let params = args.sketch.formation_params()?;
    let robots = match &args.initial {
        Some(path) => Some(read_robots(path, args.sketch.robots, targets.len())?),
        None => None,
    };
    // With robots the whole formation is planned (its graph included);
    // without, the graph alone.
    let formation = match &robots {
        Some(robots) => Some(plan_formation(targets, robots, &[], &params)?),
        None => None,
    };
    let (edges, max_degree) = match &formation {
        Some(f) => {
            let graph = FormationGraph {
                n: targets.len(),
                edges: f.edges.clone(),
            };
            let max_degree = graph.max_degree();
            (graph.edges, max_degree)
        }
        None => {
            let (graph, report) = build_with_report(targets, &params.graph)?;
            (graph.edges, report.max_degree)
        }
    };
    let mut out = PlanJson {
        n: targets.len(),
        robots: args.sketch.robots,
        d_min: args.sketch.d_min,
        corners: extraction.corners.len(),
        targets: targets.clone(),
        rigidity_rank: rigidity_rank(targets, &edges),
        required_rank: required_rank(targets.len()),
        edges,
        graph: args.sketch.graph.to_string(),
        max_degree,
        law: args.sketch.law.name().to_string(),
        assignment: None,
        assignment_cost: None,
        placed_targets: None,
        parked: None,
        fidelity: planner::fidelity::fidelity(&gray, &extraction.transform, targets),
    };
    if let (Some(f), Some(robots)) = (&formation, &robots) {
        let cost = f
            .robot_for_target
            .iter()
            .zip(&f.placed)
            .map(|(&r, q)| (robots[r] - q).norm())
            .sum();
        out.assignment = Some(f.robot_for_target.clone());
        out.assignment_cost = Some(cost);
        out.placed_targets = Some(f.placed.clone());
        out.parked = Some(f.parking.iter().map(|(r, _)| *r).collect());
    }
    if let Some(path) = &args.figure {
        super::figures::plan(&gray, &extraction, &out.edges, params.arena, path)?;
    }
    match &args.json {
        Some(path) => {
            let json = serde_json::to_vec_pretty(&out)?;
            output::write(path, "the plan", &json)?;
        }
        // The figure is standard output: no summary in the middle of it.
        None if args.figure.as_deref().is_some_and(output::is_stdout) => {}
        None => print_summary(&out),
    }
    Ok(())
}

/// The robots of `--initial`: one line per robot (`robots`, as `run` and
/// the sim require), at least as many as `targets`. The file is read
/// within [`MAX_POSES_FILE_BYTES`], so a huge file is refused before it is
/// parsed, and the planner never sees more than `--robots` robots (its
/// role assignment is quadratic in the robots).
fn read_robots(path: &std::path::Path, robots: usize, targets: usize) -> anyhow::Result<Vec<Vec2>> {
    let bytes = read_bounded(path, MAX_POSES_FILE_BYTES, "the robot positions")?;
    let text = String::from_utf8_lossy(&bytes);
    let poses = sim::initial::read_poses_csv(&text)
        .map_err(|e| anyhow::anyhow!("in the robot positions {}: {e}", path.display()))?;
    anyhow::ensure!(
        poses.len() == robots,
        "{} gives {} robots but --robots is {robots}: give one line per robot, or --robots {}",
        path.display(),
        poses.len(),
        poses.len().min(swarm_msgs::limits::MAX_ROBOTS),
    );
    anyhow::ensure!(
        poses.len() >= targets,
        "{} gives {} robots but the sketch has {targets} targets: give at least as many robots, or raise --d-min",
        path.display(),
        poses.len(),
    );
    Ok(poses.iter().map(|p| Vec2::new(p[0], p[1])).collect())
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
    println!(
        "shape: {:.0}% of the drawn strokes within {} m of a target; longest bare stretch {:.2} m{}",
        100.0 * p.fidelity.covered_share,
        planner::fidelity::COVER_RADIUS_M,
        p.fidelity.largest_gap_m,
        if p.fidelity.covered_share < 0.6 {
            " (for a fuller shape: --targets strokes, or more --robots)"
        } else {
            ""
        }
    );
    for (i, q) in p.targets.iter().enumerate() {
        println!("  target {i:>3}: ({:+.3}, {:+.3}) m", q.x, q.y);
    }
    if let (Some(a), Some(c)) = (&p.assignment, p.assignment_cost) {
        println!("assignment (robot per target): {a:?}, total travel {c:.3} m");
    }
}
