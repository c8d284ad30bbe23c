//! `coordinator trials`: seeded random starts over the sketches, every run
//! classified; one table and one line per (law, graph), the runtime's
//! default first.

use super::values;
use crate::runtime::report::Recorder;
use crate::trials::batch::{BatchConfig, Combination, run_batch};
use crate::trials::simulate::{SimConfig, initial_poses, simulate_observed};
use crate::trials::sketches::{load_cases, sketch_files};
use crate::trials::storyboard::{
    Sequences, StoryboardSummary, run_sequences, summarize as summarize_storyboards,
    text as storyboard_text,
};
use crate::trials::table::{Paired, Summary, line, paired, paired_line, summarize, table};
use anyhow::Context;
use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use planner::formation::FormationParams;
use planner::graph::GraphKind;
use planner::scaling::DEFAULT_MARGIN;
use planner::targets::{TargetMode, TargetParams};
use serde::Serialize;
use std::path::PathBuf;
use std::time::Instant;
use swarm_msgs::cli::ArenaArg;
use swarm_msgs::{Arena, Law};

/// Which laws to try.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum LawArg {
    Paper,
    Guarded,
    /// Both: the default (guarded) first, then the paper's.
    All,
}

#[derive(Debug, Clone, Args)]
#[command(
    after_help = "Examples:\n  coordinator trials --trials 1000 --robots 20 --seed 1\n  coordinator trials --trials 10000 --law all --graph all --json trials.json\n  coordinator trials --storyboard examples/sketches/house.png,examples/sketches/star.png,examples/sketches/letter_a.png --trials 1000\n  coordinator trials --storyboard --frames 3 --trials 1000"
)]
pub struct TrialsArgs {
    /// A sketch file or a directory of sketches (default: the bundled
    /// examples/sketches/*.png except grid_dense, grid_huge and big_house).
    #[arg(long)]
    pub sketches: Option<PathBuf>,
    /// Trials per combination; trial t forms sketch t mod (number of
    /// sketches) from the initial poses of seed S + t.
    #[arg(long, default_value_t = 1000)]
    pub trials: usize,
    /// Robots N (at most N targets; the spares park).
    #[arg(long, default_value_t = 20)]
    pub robots: usize,
    /// Seed S of the first trial (`coordinator run --seed S` starts the same way).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Law: paper, guarded or all.
    #[arg(long, value_enum, default_value_t = LawArg::All)]
    pub law: LawArg,
    /// Graph: delaunay, delaunay-knn, complete, bounded-degree, or all
    /// (default: the runtime's default graph).
    #[arg(long)]
    pub graph: Option<String>,
    /// Minimum distance between targets, metres.
    #[arg(long, default_value_t = 0.35, allow_negative_numbers = true)]
    pub d_min: f64,
    #[command(flatten)]
    pub arena: ArenaArg,
    /// Simulated seconds a trial may take.
    #[arg(long, default_value_t = 60.0, value_parser = values::seconds, allow_negative_numbers = true)]
    pub max_sim_time: f64,
    /// How long every edge must stay within 0.025 m, simulated seconds.
    #[arg(long, default_value_t = 1.0, value_parser = values::seconds_or_zero, allow_negative_numbers = true)]
    pub hold: f64,
    /// Override the distance gain k of the paper's law (default 10).
    #[arg(long, value_parser = values::non_negative, allow_negative_numbers = true)]
    pub gain: Option<f64>,
    /// Override the distance gain k of the guarded law.
    #[arg(long, value_parser = values::non_negative, allow_negative_numbers = true)]
    pub guarded_gain: Option<f64>,
    /// Override the displacement/target gain k_d of the guarded law, 1/s.
    #[arg(long, value_parser = values::non_negative, allow_negative_numbers = true)]
    pub displacement_gain: Option<f64>,
    /// Override the speed cap, m/s.
    #[arg(long, value_parser = values::non_negative, allow_negative_numbers = true)]
    pub max_speed: Option<f64>,
    /// Worker threads (default: every core).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Write the summaries and every trial's record as JSON to FILE
    /// (`--json` alone or `--json -`: standard output).
    #[arg(long, value_name = "FILE", num_args = 0..=1, default_missing_value = "-")]
    pub json: Option<PathBuf>,
    /// No progress line (it is never drawn when standard error is not a
    /// terminal).
    #[arg(long, short)]
    pub quiet: bool,
    /// Put each trial's placed targets, final positions and assignment in
    /// the JSON too (large for big batches).
    #[arg(long)]
    pub with_positions: bool,
    /// Write the trajectory (CSV `step,time_s,robot,x,y,theta,v,w`) of trial
    /// `--record-trial` of the first combination here.
    #[arg(long)]
    pub record: Option<PathBuf>,
    /// Which trial `--record` writes.
    #[arg(long, default_value_t = 0)]
    pub record_trial: usize,
    /// Place every shape by shifting it only (rotation 0; guarded law).
    #[arg(long)]
    pub upright: bool,
    /// Targets: corners (the paper's) or strokes (corners, then points along
    /// the strokes).
    #[arg(long, value_enum, default_value_t = TargetMode::Corners)]
    pub targets: TargetMode,
    /// Storyboard trials (docs/storyboard.md): every trial forms these
    /// sketches one after the other with one swarm, as `run --sketch A
    /// --sketch B ...` does (comma-separated files), or, given alone,
    /// --frames sketches drawn at random for each trial from --sketches.
    /// Counts correct and mirrored frames per frame; the runtime's law and
    /// graph (or --law paper, --graph NAME).
    #[arg(long, value_delimiter = ',', num_args = 0..=1, value_name = "A.png,B.png,...")]
    pub storyboard: Option<Vec<PathBuf>>,
    /// Frames of each random storyboard (--storyboard without files).
    #[arg(long, default_value_t = 3)]
    pub frames: usize,
}

/// The `--json` output.
#[derive(Debug, Serialize)]
struct TrialsJson<'a> {
    robots: usize,
    trials: usize,
    seed: u64,
    d_min: f64,
    arena: [f64; 2],
    max_sim_time_s: f64,
    hold_s: f64,
    upright: bool,
    targets: TargetMode,
    sketches: Vec<String>,
    wall_time_s: f64,
    summaries: &'a [Summary],
    paired: &'a [Paired],
    records: Vec<&'a crate::trials::batch::TrialRecord>,
}

/// The combinations asked for, the runtime's default first.
pub fn combinations(law: LawArg, graph: Option<&str>) -> anyhow::Result<Vec<Combination>> {
    let default = Combination::runtime_default();
    let graphs: Vec<GraphKind> = match graph {
        None => vec![default.graph],
        Some(g) if g.eq_ignore_ascii_case("all") => {
            let mut all = vec![default.graph];
            all.extend(GraphKind::ALL.into_iter().filter(|&k| k != default.graph));
            all
        }
        Some(g) => vec![g.parse::<GraphKind>()?],
    };
    let laws: Vec<Law> = match law {
        LawArg::Paper => vec![Law::Paper],
        LawArg::Guarded => vec![Law::Guarded],
        LawArg::All => {
            let other = match default.law {
                Law::Guarded => Law::Paper,
                Law::Paper => Law::Guarded,
            };
            vec![default.law, other]
        }
    };
    let mut out: Vec<Combination> = laws
        .iter()
        .flat_map(|&law| graphs.iter().map(move |&graph| Combination { law, graph }))
        .collect();
    if let Some(k) = out.iter().position(|c| *c == default) {
        let d = out.remove(k);
        out.insert(0, d);
    }
    Ok(out)
}

fn validate(args: &TrialsArgs) -> anyhow::Result<()> {
    anyhow::ensure!(args.trials >= 1, "--trials must be at least 1");
    anyhow::ensure!(
        (1..=swarm_msgs::limits::MAX_ROBOTS).contains(&args.robots),
        "--robots must be between 1 and {}",
        swarm_msgs::limits::MAX_ROBOTS
    );
    anyhow::ensure!(
        args.d_min.is_finite() && args.d_min > 0.0,
        "--d-min must be a positive distance in metres (the paper uses 0.35)"
    );
    args.arena.arena().context("in --arena")?;
    anyhow::ensure!(
        args.max_sim_time.is_finite() && args.max_sim_time > 0.0,
        "--max-sim-time must be a positive number of seconds"
    );
    anyhow::ensure!(
        args.hold.is_finite() && args.hold >= 0.0,
        "--hold must be a number of seconds, 0 or more"
    );
    anyhow::ensure!(args.threads != Some(0), "--threads must be at least 1");
    Ok(())
}

/// The runtime's defaults with the arena and any gain overrides.
fn base_params(args: &TrialsArgs, arena: Arena) -> anyhow::Result<FormationParams> {
    let mut p = FormationParams {
        arena,
        upright: args.upright,
        ..FormationParams::default()
    };
    for (flag, value, slot) in [
        ("--gain", args.gain, &mut p.gain),
        ("--guarded-gain", args.guarded_gain, &mut p.guarded_gain),
        (
            "--displacement-gain",
            args.displacement_gain,
            &mut p.displacement_gain,
        ),
        ("--max-speed", args.max_speed, &mut p.max_speed),
    ] {
        if let Some(v) = value {
            anyhow::ensure!(
                v.is_finite() && v >= 0.0,
                "{flag} must be a finite number, 0 or more (not {v})"
            );
            *slot = v;
        }
    }
    Ok(p)
}

/// Runs the trials, prints the table and the lines; true when the
/// runtime's default combination (if it ran) had no mirrored trial.
pub fn run(args: &TrialsArgs) -> anyhow::Result<bool> {
    validate(args)?;
    crate::output::one_stdout(&[args.json.as_deref(), args.record.as_deref()])?;
    if let Some(files) = &args.storyboard {
        return storyboard_trials(args, files);
    }
    let combos = combinations(args.law, args.graph.as_deref())?;
    let arena = args.arena.arena()?;
    let target_params = TargetParams {
        d_min: args.d_min,
        max_targets: args.robots,
        arena,
        margin: DEFAULT_MARGIN,
        mode: args.targets,
        ..TargetParams::default()
    };
    let files = sketch_files(args.sketches.as_deref())?;
    let cases = load_cases(&files, &target_params)?;
    let threads = args.threads.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    });
    let cfg = BatchConfig {
        trials: args.trials,
        robots: args.robots,
        seed: args.seed,
        base: base_params(args, arena)?,
        sim: SimConfig {
            max_sim_time_s: args.max_sim_time,
            hold_s: args.hold,
            ..SimConfig::default()
        },
        threads,
        keep_positions: args.with_positions,
    };
    let names: Vec<String> = cases
        .iter()
        .map(|c| format!("{} ({} targets)", c.name, c.targets.len()))
        .collect();
    eprintln!(
        "{} trials x {} combinations, {} robots, sketches: {}; {threads} threads",
        args.trials,
        combos.len(),
        args.robots,
        names.join(", ")
    );
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(args.trials as u64)
    };
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} trials, {elapsed} elapsed, eta {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let wall = Instant::now();
    let records = run_batch(&cases, &combos, &cfg, &|done| bar.set_position(done as u64));
    bar.finish_and_clear();
    let wall_s = wall.elapsed().as_secs_f64();
    let summaries: Vec<Summary> = combos
        .iter()
        .zip(&records)
        .map(|(&c, r)| summarize(c, r))
        .collect();
    let pairs: Vec<Paired> = pair_with_paper(&combos, &records);
    let mut text = table(&summaries);
    for p in &pairs {
        text.push_str(&format!("{}\n", paired_line(p)));
    }
    for s in &summaries {
        text.push_str(&format!("{}\n", line(s)));
    }
    // With `--json -` or `--record -` standard output is the file.
    if crate::output::any_stdout(&[args.json.as_deref(), args.record.as_deref()]) {
        eprint!("{text}");
    } else {
        print!("{text}");
    }
    eprintln!(
        "{} trials x {} combinations in {wall_s:.1} s wall time",
        args.trials,
        combos.len()
    );
    if let Some(path) = &args.json {
        let json = TrialsJson {
            robots: args.robots,
            trials: args.trials,
            seed: args.seed,
            d_min: args.d_min,
            arena: [arena.width(), arena.height()],
            max_sim_time_s: args.max_sim_time,
            hold_s: args.hold,
            upright: args.upright,
            targets: args.targets,
            sketches: cases.iter().map(|c| c.name.clone()).collect(),
            wall_time_s: wall_s,
            summaries: &summaries,
            paired: &pairs,
            records: records.iter().flatten().collect(),
        };
        let bytes = serde_json::to_vec(&json).context("serializing the trials")?;
        crate::output::write(path, "the trials", &bytes)?;
    }
    if let Some(path) = &args.record {
        record_trial(args, &cases, combos[0], &cfg, path)?;
    }
    let default = Combination::runtime_default();
    Ok(combos
        .iter()
        .zip(&summaries)
        .all(|(c, s)| *c != default || s.mirrored == 0))
}

/// The `--json` output of storyboard trials.
#[derive(Debug, Serialize)]
struct StoryboardJson<'a> {
    robots: usize,
    trials: usize,
    seed: u64,
    d_min: f64,
    arena: [f64; 2],
    max_sim_time_s: f64,
    hold_s: f64,
    upright: bool,
    targets: TargetMode,
    law: &'static str,
    graph: &'static str,
    /// The sketches the frames are made of (the fixed frames in order, or
    /// the set random frames are drawn from).
    sketches: Vec<String>,
    fixed: bool,
    wall_time_s: f64,
    summary: &'a StoryboardSummary,
    records: &'a [crate::trials::storyboard::SequenceRecord],
}

/// `trials --storyboard [FILES]`: sequences of frames, one swarm each;
/// true when no frame was mirrored.
fn storyboard_trials(args: &TrialsArgs, files: &[PathBuf]) -> anyhow::Result<bool> {
    anyhow::ensure!(
        args.record.is_none(),
        "--record writes one trial of one formation; storyboard trials do not record: leave it out"
    );
    let fixed = !files.is_empty();
    anyhow::ensure!(
        fixed || args.frames >= 1,
        "--frames must be at least 1 (the frames of each random storyboard)"
    );
    anyhow::ensure!(
        !args
            .graph
            .as_deref()
            .is_some_and(|g| g.eq_ignore_ascii_case("all")),
        "storyboard trials run one graph: give --graph NAME, not all"
    );
    let default = Combination::runtime_default();
    let combo = Combination {
        law: if args.law == LawArg::Paper {
            Law::Paper
        } else {
            default.law
        },
        graph: match args.graph.as_deref() {
            Some(g) => g.parse::<GraphKind>()?,
            None => default.graph,
        },
    };
    let arena = args.arena.arena()?;
    let target_params = TargetParams {
        d_min: args.d_min,
        max_targets: args.robots,
        arena,
        margin: DEFAULT_MARGIN,
        mode: args.targets,
        ..TargetParams::default()
    };
    let paths = if fixed {
        files.to_vec()
    } else {
        sketch_files(args.sketches.as_deref())?
    };
    let cases = load_cases(&paths, &target_params)?;
    let sequences = if fixed {
        Sequences::Fixed((0..cases.len()).collect())
    } else {
        Sequences::Random {
            frames: args.frames,
        }
    };
    let threads = args.threads.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    });
    let cfg = BatchConfig {
        trials: args.trials,
        robots: args.robots,
        seed: args.seed,
        base: combo.params(&base_params(args, arena)?),
        sim: SimConfig {
            max_sim_time_s: args.max_sim_time,
            hold_s: args.hold,
            ..SimConfig::default()
        },
        threads,
        keep_positions: false,
    };
    let names: Vec<String> = cases
        .iter()
        .map(|c| format!("{} ({} targets)", c.name, c.targets.len()))
        .collect();
    eprintln!(
        "{} storyboards of {} frames ({}), {} robots, law={} graph={}: {}; {threads} threads",
        args.trials,
        if fixed { cases.len() } else { args.frames },
        if fixed {
            "in this order"
        } else {
            "drawn at random from"
        },
        args.robots,
        combo.law.name(),
        combo.graph.name(),
        names.join(", ")
    );
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(args.trials as u64)
    };
    bar.set_style(
        ProgressStyle::with_template(
            "{bar:40} {pos}/{len} storyboards, {elapsed} elapsed, eta {eta}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let wall = Instant::now();
    let records = run_sequences(&cases, &sequences, &cfg, &|done| {
        bar.set_position(done as u64)
    });
    bar.finish_and_clear();
    let wall_s = wall.elapsed().as_secs_f64();
    let summary = summarize_storyboards(&records);
    let text = storyboard_text(&summary);
    if crate::output::any_stdout(&[args.json.as_deref()]) {
        eprint!("{text}");
    } else {
        print!("{text}");
    }
    eprintln!("{} storyboards in {wall_s:.1} s wall time", args.trials);
    if let Some(first) = records.iter().find_map(|r| r.error.clone()) {
        eprintln!("warning: a storyboard could not start: {first}");
    }
    if let Some(path) = &args.json {
        let json = StoryboardJson {
            robots: args.robots,
            trials: args.trials,
            seed: args.seed,
            d_min: args.d_min,
            arena: [arena.width(), arena.height()],
            max_sim_time_s: args.max_sim_time,
            hold_s: args.hold,
            upright: args.upright,
            targets: args.targets,
            law: combo.law.name(),
            graph: combo.graph.name(),
            sketches: cases.iter().map(|c| c.name.clone()).collect(),
            fixed,
            wall_time_s: wall_s,
            summary: &summary,
            records: &records,
        };
        let bytes = serde_json::to_vec(&json).context("serializing the storyboard trials")?;
        crate::output::write(path, "the trials", &bytes)?;
    }
    Ok(summary.mirrored == 0)
}

/// Every guarded combination against the paper's law on the same graph.
fn pair_with_paper(
    combos: &[Combination],
    records: &[Vec<crate::trials::batch::TrialRecord>],
) -> Vec<Paired> {
    let mut out = Vec::new();
    for (c, r) in combos.iter().zip(records) {
        if c.law == Law::Paper {
            continue;
        }
        let against = combos
            .iter()
            .position(|o| o.law == Law::Paper && o.graph == c.graph);
        if let Some(k) = against
            && let Some(p) = paired(r, &records[k])
        {
            out.push(p);
        }
    }
    out
}

/// Re-runs one trial with a recorder and writes its trajectory.
fn record_trial(
    args: &TrialsArgs,
    cases: &[crate::trials::batch::SketchCase],
    combo: Combination,
    cfg: &BatchConfig,
    path: &std::path::Path,
) -> anyhow::Result<()> {
    let t = args.record_trial;
    let case = &cases[t % cases.len()];
    let seed = cfg.seed.wrapping_add(t as u64);
    let poses = initial_poses(cfg.robots, &cfg.base.arena, seed)?;
    let mut rec = Recorder::create(path)?;
    let run = simulate_observed(
        &case.targets,
        &poses,
        &combo.params(&cfg.base),
        &cfg.sim,
        &mut |p| rec.record(p),
    )?;
    rec.finish().map_err(anyhow::Error::msg)?;
    eprintln!(
        "trial {t} ({}, seed {seed}, law={} graph={}): {} steps, converged at {:?} s, recorded to {}",
        case.name,
        combo.law.name(),
        combo.graph.name(),
        run.steps,
        run.converged_at,
        path.display()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_runtime_default_comes_first() {
        let all = combinations(LawArg::All, Some("all")).unwrap();
        assert_eq!(all.len(), 8);
        assert_eq!(all[0], Combination::runtime_default());
        let one = combinations(LawArg::Paper, Some("delaunay")).unwrap();
        assert_eq!(
            one,
            vec![Combination {
                law: Law::Paper,
                graph: GraphKind::Delaunay
            }]
        );
        assert!(combinations(LawArg::All, Some("triangles")).is_err());
    }
}
