//! `coordinator run` and `coordinator demo`.

use super::Ending;
use super::sketch_args::SketchArgs;
use super::values;
use crate::output;
use crate::runtime::launch::LaunchConfig;
use crate::runtime::mcap_recorder::RecordingHeader;
use crate::runtime::run::{Experiment, RunConfig, RunOutcome, run};
use crate::runtime::storyboard::{Frame, Storyboard, run_storyboard};
use crate::runtime::travel::{TravelRequest, check_fits, run_travel};
use crate::scenario::{self, Scenario};
use clap::parser::ValueSource;
use clap::{ArgMatches, Args, ValueEnum};
use image::GrayImage;
use planner::formation::FormationParams;
use planner::graph::GraphKind;
use planner::targets::Extraction;
use std::path::PathBuf;
use swarm_msgs::cli::ArenaArg;
use swarm_msgs::{Law, Vec2};

/// The bundled hand-drawn house (walls, roof, door, window), drawn to fill
/// the canvas so that all 20 robots find a place on its strokes, compiled
/// in so the demo needs no file. (The paper's letter "a" gives 7 targets:
/// 13 of 20 robots would park, and 7 dots do not read as an "a".)
pub const DEMO_SKETCH_PNG: &[u8] = include_bytes!("../../../examples/sketches/big_house.png");

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ModeArg {
    /// Step as soon as every agent answered (deterministic; the default).
    Lockstep,
    /// 30 steps per wall-clock second.
    Realtime,
}

/// Where a run's results go and how long it may take.
#[derive(Debug, Clone, Args)]
pub struct RunOptions {
    /// Seed of the random initial poses.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Initial poses, CSV `x,y[,theta]` one robot a line (instead of random).
    #[arg(long)]
    pub initial: Option<PathBuf>,
    #[arg(long, value_enum, default_value_t = ModeArg::Lockstep)]
    pub mode: ModeArg,
    /// Give up after this much simulated time, seconds.
    #[arg(long, default_value_t = 120.0, value_parser = values::seconds, allow_negative_numbers = true)]
    pub max_sim_time: f64,
    /// Swarm name (services live under it); default: unique per run.
    #[arg(long)]
    pub swarm: Option<String>,
    /// Write the run report (JSON) here.
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// Write every robot's trajectory (CSV) here.
    #[arg(long)]
    pub record: Option<PathBuf>,
    /// Draw the converged formation here (.png or .svg).
    #[arg(long)]
    pub figure: Option<PathBuf>,
    /// How long every edge must stay within 0.025 m, simulated seconds.
    #[arg(long, default_value_t = 1.0, value_parser = values::seconds_or_zero, allow_negative_numbers = true)]
    pub hold: f64,
    /// Play a storyboard (--sketch given more than once) again and again,
    /// until --max-sim-time or Ctrl-C.
    #[arg(long = "loop", id = "loop")]
    pub looping: bool,
    /// Restart an agent (or the sim) that dies, instead of forming without it.
    #[arg(long)]
    pub respawn: bool,
    /// Run these robots' agents as on a second host (e.g. 1,4,5): a separate
    /// iceoryx2 domain, reached through a Zenoh bridge on 127.0.0.1.
    #[arg(long, value_delimiter = ',')]
    pub remote: Vec<usize>,
    #[command(flatten)]
    pub hosts: super::host_args::HostArgs,
    /// Which program drives each robot (--agent-law, --agent-cmd,
    /// --agent-robots).
    #[command(flatten)]
    pub agents: super::agent_args::AgentArgs,
    /// Once formed, travel along a path (--path, --speed,
    /// --turn-with-path; docs/path.md).
    #[command(flatten)]
    pub travel: super::path_args::PathArgs,
}

#[derive(Debug, Clone, Args)]
#[command(
    after_help = "Examples:\n  coordinator run --sketch examples/sketches/letter_a.png --robots 7\n  coordinator run --scenario examples/scenarios/letter_a_faults.toml --report run.json\n  coordinator run --again run.json --record again.mcap\n  coordinator run --sketch house.png --mode realtime --figure run.png --report run.json\n  coordinator run --sketch house.png --respawn --record run.csv\n  coordinator run --sketch house.png --sketch star.png --sketch letter_a.png --hold 2 --figure board.png\n  coordinator run --sketch a.png --sketch b.png --loop --max-sim-time 300\n  coordinator run --sketch examples/sketches/letter_a.png --robots 7 --agent-law rendezvous --max-sim-time 20\n  coordinator run --sketch examples/sketches/letter_a.png --robots 7 --law paper --agent-cmd \"$PWD/.venv/bin/python examples/python/paper_law.py\" --agent-robots 0,3,5"
)]
pub struct RunArgs {
    #[command(flatten)]
    pub sketch: SketchArgs,
    #[command(flatten)]
    pub run: RunOptions,
    /// One TOML file fixing the experiment (sketch, robots, arena, d_min,
    /// targets, upright, seed or initial poses, mode, law, graph, gains,
    /// hold, time limit, respawn, outputs) and a fault schedule
    /// (`[[fault]] at = 2.5  kill = [3, 7]`, simulated seconds; in lockstep
    /// the same file gives the same run): see docs/scenario.md. A flag
    /// given on the command line overrides the file's value (a switch,
    /// e.g. --upright, can only turn its option on).
    #[arg(long, value_name = "FILE.toml", conflicts_with = "again")]
    pub scenario: Option<PathBuf>,
    /// Repeat the run a report describes (its embedded scenario): the
    /// sketch is read from the same path and must be unchanged (its
    /// SHA-256 is checked). Its outputs are not reused: give --report,
    /// --record or --figure again. Flags override as with --scenario.
    #[arg(long, value_name = "REPORT.json")]
    pub again: Option<PathBuf>,
}

/// `coordinator run`: the sketch and options from the flags, a scenario
/// file, or a report's embedded scenario (`matches`: the subcommand's,
/// to tell a flag given from a default).
pub fn run_cmd(args: &RunArgs, matches: Option<&ArgMatches>) -> anyhow::Result<Ending> {
    let given = |id: &str| {
        matches.is_some_and(|m| {
            m.try_get_raw(id).is_ok() && m.value_source(id) == Some(ValueSource::CommandLine)
        })
    };
    let (base, expect_sha, origin) = if let Some(path) = &args.scenario {
        let loaded = Scenario::read(path)?;
        (loaded.scenario, None, loaded.origin)
    } else if let Some(path) = &args.again {
        let (s, sha) = scenario::from_report(path)?;
        (s, Some(sha), path.display().to_string())
    } else {
        anyhow::ensure!(
            given("sketch") || given("text"),
            "give the sketch: --sketch FILE.png (or --scenario FILE.toml, or --again REPORT.json)"
        );
        (Scenario::default(), None, String::new())
    };
    anyhow::ensure!(
        given("sketch")
            || given("text")
            || base.sketch.is_some()
            || base.text.is_some()
            || !base.sketches.is_empty()
            || !base.texts.is_empty(),
        "the scenario {origin} names no sketch: add sketch = \"FILE.png\" (relative to the scenario file), text = \"GT\" or sketches = [\"A.png\", \"B.png\"], or give --sketch FILE"
    );
    let mut sketch = args.sketch.clone();
    let mut opts = args.run.clone();
    base.apply(&mut sketch, &mut opts, given);
    if base.path.is_some() && !given("path") {
        opts.travel.scenario = Some(origin.clone());
    }
    let drawings = read_frames(&sketch)?;
    if let Some(sha) = expect_sha.filter(|_| !given("sketch") && !given("text")) {
        let now = drawings_sha256(&drawings);
        anyhow::ensure!(
            sha.is_empty() || now == sha,
            "the sketch {} changed since the report {origin} was written (SHA-256 {now} now, {sha} then): \
             put the drawing of that run back, or run the sketch as it is now with --sketch FILE or --scenario FILE.toml",
            sketch.source()
        );
    }
    let params = base.formation_params(&sketch)?;
    base.check_faults(sketch.robots, opts.max_sim_time)?;
    if !base.faults.is_empty() && opts.mode == ModeArg::Realtime {
        eprintln!(
            "warning: the fault schedule is applied at simulated times, but a realtime run is not repeatable step for step: use mode = \"lockstep\""
        );
    }
    let resolved = base.resolved(&sketch, &opts, &params);
    let plan = Plan {
        params,
        scenario: Some(resolved),
        faults: base.schedule(),
    };
    run_planned(&sketch, &opts, &drawings, plan)
}

/// Every drawing's bytes (one for a run, the frames of a storyboard).
fn read_frames(sketch: &SketchArgs) -> anyhow::Result<Vec<Vec<u8>>> {
    sketch.frames().iter().map(SketchArgs::read).collect()
}

/// The planner's parameters and the scenario of a run.
struct Plan {
    params: FormationParams,
    scenario: Option<Scenario>,
    faults: Vec<crate::runtime::schedule::ScheduledFault>,
}

#[derive(Debug, Clone, Args)]
pub struct DemoArgs {
    /// Robots in the demo swarm.
    #[arg(long, default_value_t = 20)]
    pub robots: usize,
    #[command(flatten)]
    pub run: RunOptions,
}

/// Runs a sketch (the file `sketch.sketch` or the text `sketch.text`, or
/// `bytes` when given);
/// exit status 0 only when the formation converged.
pub fn run_sketch(
    sketch: &SketchArgs,
    opts: &RunOptions,
    bytes: Option<&[u8]>,
) -> anyhow::Result<Ending> {
    let drawings = match bytes {
        Some(b) => vec![b.to_vec()],
        None => read_frames(sketch)?,
    };
    let plan = Plan {
        params: sketch.formation_params()?,
        scenario: None,
        faults: Vec::new(),
    };
    run_planned(sketch, opts, &drawings, plan)
}

/// Runs the drawings: one formation, or a storyboard of several frames.
fn run_planned(
    sketch: &SketchArgs,
    opts: &RunOptions,
    drawings: &[Vec<u8>],
    plan: Plan,
) -> anyhow::Result<Ending> {
    let frames = sketch.frames();
    anyhow::ensure!(
        drawings.len() > 1 || !opts.looping,
        "--loop plays a storyboard again and again: give more than one drawing (--sketch A.png --sketch B.png)"
    );
    let extracted: Vec<(GrayImage, Extraction)> = frames
        .iter()
        .zip(drawings)
        .map(|(f, bytes)| f.extract_from(bytes))
        .collect::<anyhow::Result<_>>()?;
    let extraction = &extracted[0].1;
    anyhow::ensure!(
        opts.hold < opts.max_sim_time,
        "--hold {} s can never be met within --max-sim-time {} s: give a hold shorter than the time limit",
        opts.hold,
        opts.max_sim_time
    );
    let swarm = opts
        .swarm
        .clone()
        .unwrap_or_else(|| format!("run{}", std::process::id()));
    crate::runtime::remote::check_remote(&opts.remote, sketch.robots)
        .map_err(anyhow::Error::msg)?;
    for (k, ((_, e), f)) in extracted.iter().zip(&frames).enumerate() {
        let n = e.targets.len();
        if extracted.len() > 1 {
            eprint!("frame {}, {}: ", k + 1, f.source());
        }
        eprintln!(
            "{n} targets from the sketch; {} of {} robots form it{}",
            n.min(sketch.robots),
            sketch.robots,
            if sketch.robots > n {
                format!(", {} park", sketch.robots - n)
            } else {
                String::new()
            }
        );
    }
    let travel = opts.travel.travel(&sketch.arena()?)?;
    if let Some(t) = &travel {
        // A storyboard's last frame is the shape that travels.
        let last = &extracted[extracted.len() - 1].1;
        check_travel(t, last, sketch, opts)?;
    }
    check_files(sketch, opts)?;
    eprintln!(
        "swarm {swarm}: `coordinator list` shows it, `coordinator stop --swarm {swarm}` stops it"
    );
    let cfg = RunConfig {
        launch: LaunchConfig {
            swarm,
            robots: sketch.robots,
            seed: opts.seed,
            initial: opts.initial.clone(),
            arena: sketch.arena()?,
            mode: match opts.mode {
                ModeArg::Lockstep => "lockstep",
                ModeArg::Realtime => "realtime",
            }
            .to_string(),
            domain: None,
            remote: opts.remote.clone(),
            hosts: opts.hosts.config(&extraction.targets, &plan.params)?,
            agents: opts.agents.programs(sketch.robots, &opts.remote)?,
        },
        formation: plan.params,
        max_sim_time_s: opts.max_sim_time,
        hold_s: opts.hold,
        record: opts.record.clone(),
        graph_name: sketch.graph.to_string(),
        respawn: opts.respawn,
        experiment: Experiment {
            header: RecordingHeader {
                scenario_toml: plan
                    .scenario
                    .as_ref()
                    .map(Scenario::to_toml)
                    .unwrap_or_default(),
                version: crate::cli::VERSION.to_string(),
                sketch_sha256: drawings_sha256(drawings),
                sketch: drawings[0].clone(),
                ..RecordingHeader::default()
            },
            scenario: plan.scenario.as_ref().map(Scenario::to_json),
            faults: plan.faults,
        },
    };
    let travel = travel.map(|t| TravelRequest {
        path: t.path,
        params: t.params,
        source: t.source,
    });
    let outcome = if extracted.len() > 1 {
        let board = Storyboard {
            frames: extracted
                .iter()
                .zip(&frames)
                .map(|((_, e), f)| Frame {
                    drawing: f.source(),
                    targets: e.targets.clone(),
                })
                .collect(),
            looping: opts.looping,
            travel,
        };
        run_storyboard(&board, &cfg)?
    } else if let Some(request) = travel {
        run_travel(extraction, &request, &cfg)?
    } else {
        run(extraction, &cfg)?
    };
    // The figure shows the frame in force at the end; a storyboard's
    // first pass has one figure a frame besides.
    let ink_of = |k: usize| {
        let (gray, extraction) = &extracted[k];
        planner::strokes::ink_points(gray, &extraction.transform)
    };
    let ink = ink_of(outcome.report.frames.last().map_or(0, |f| f.frame));
    write_outputs(&outcome, &ink, opts)?;
    if let Some(path) = opts.figure.as_deref().filter(|p| p.as_os_str() != "-") {
        for (k, shot) in outcome.frames.iter().enumerate() {
            figure(shot, &ink_of(k), &frame_path(path, k))?;
        }
    }
    let r = &outcome.report;
    if output::any_stdout(&outputs(opts)) {
        eprintln!("{}", r.summary());
    } else {
        println!("{}", r.summary());
    }
    if !r.converged {
        eprintln!("{}", r.outcome);
    }
    if let Some(e) = &r.recording_error {
        anyhow::bail!("{e}");
    }
    Ok(Ending::of(r))
}

/// Refuses a `--path` run that cannot work, before anything starts: a
/// storyboard that ends (its last frame travels; `--loop` has no last
/// frame), and a path the shape of `extraction` (the last
/// frame's) fits along inside the walls. Rust agents and the Python
/// package (python/sketchswarm/reference.py) both follow the motion.
fn check_travel(
    travel: &super::path_args::Travel,
    extraction: &Extraction,
    sketch: &SketchArgs,
    opts: &RunOptions,
) -> anyhow::Result<()> {
    anyhow::ensure!(
        !opts.looping,
        "{} moves a storyboard's last frame, and --loop never comes to it: leave out --loop \
         or the path",
        opts.travel.named()
    );
    check_fits(
        &travel.path,
        &extraction.targets,
        sketch.robots,
        &sketch.arena()?,
    )
    .map_err(|e| {
        anyhow::anyhow!(
            "in {}: {e}: draw a smaller shape or use a larger --arena",
            opts.travel.named()
        )
    })
}

/// The report and the figure (with the sketch's `ink` under the formation).
fn write_outputs(outcome: &RunOutcome, ink: &[Vec2], opts: &RunOptions) -> anyhow::Result<()> {
    if let Some(path) = &opts.report {
        outcome.report.write(path)?;
    }
    if let Some(path) = &opts.figure {
        figure(outcome, ink, path)?;
    }
    Ok(())
}

/// `--figure out.png` of a storyboard: frame K (from 0) also goes to
/// `out-frameK+1.png`.
fn frame_path(path: &std::path::Path, k: usize) -> PathBuf {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy())
        .unwrap_or_default();
    let name = match path.extension() {
        Some(ext) => format!("{stem}-frame{}.{}", k + 1, ext.to_string_lossy()),
        None => format!("{stem}-frame{}", k + 1),
    };
    path.with_file_name(name)
}

/// The run figure of `outcome` with the sketch's `ink` under it.
fn figure(outcome: &RunOutcome, ink: &[Vec2], path: &std::path::Path) -> anyhow::Result<()> {
    let f = &outcome.formation;
    let poses = &outcome.last_poses;
    let at = |r: usize| Vec2::new(poses[r].x, poses[r].y);
    let finals: Vec<[f64; 3]> = f
        .robot_for_target
        .iter()
        .map(|&r| [poses[r].x, poses[r].y, poses[r].theta])
        .collect();
    let parked: Vec<Vec2> = f.parking.iter().map(|&(r, _)| at(r)).collect();
    // Robots neither in the formation nor parked: their agent died.
    let stopped: Vec<Vec2> = (0..poses.len())
        .filter(|r| !f.robot_for_target.contains(r) && !f.parking.iter().any(|(p, _)| p == r))
        .map(at)
        .collect();
    super::figures::run(outcome, &finals, &parked, &stopped, ink, path)?;
    Ok(())
}

/// The output flags of a run.
fn outputs(opts: &RunOptions) -> [Option<&std::path::Path>; 3] {
    [
        opts.report.as_deref(),
        opts.record.as_deref(),
        opts.figure.as_deref(),
    ]
}

/// Checks before anything starts that every output can be written and that
/// the `--initial` poses can be read and fit `--robots` and the arena (the
/// sim reads the same file again).
fn check_files(sketch: &SketchArgs, opts: &RunOptions) -> anyhow::Result<()> {
    output::one_stdout(&outputs(opts))?;
    if let Some(path) = &opts.report {
        output::check(path, "the run report")?;
    }
    if let Some(path) = &opts.figure {
        crate::figure::check_path(path)?;
    }
    let Some(path) = &opts.initial else {
        return Ok(());
    };
    anyhow::ensure!(
        path.as_os_str() != "-",
        "--initial - (standard input) cannot be passed on to the sim: give the path of a file"
    );
    let bytes = swarm_msgs::input::read_bounded(
        path,
        swarm_msgs::input::MAX_POSES_FILE_BYTES,
        "the initial poses",
    )?;
    let in_file =
        |e: &dyn std::fmt::Display| anyhow::anyhow!("in the initial poses {}: {e}", path.display());
    let poses =
        sim::initial::read_poses_csv(&String::from_utf8_lossy(&bytes)).map_err(|e| in_file(&e))?;
    anyhow::ensure!(
        poses.len() == sketch.robots,
        "--robots {} but the initial poses {} give {} robots: give one line per robot",
        sketch.robots,
        path.display(),
        poses.len()
    );
    let spec = swarm_msgs::RobotSpec::default();
    sim::initial::validate_poses(&poses, &sketch.arena()?, spec.diameter)
        .map_err(|e| in_file(&e))?;
    Ok(())
}

/// `coordinator demo`: the bundled house, all 20 robots in the shape.
pub fn demo(args: &DemoArgs) -> anyhow::Result<Ending> {
    let sketch = SketchArgs {
        sketches: vec![PathBuf::from(
            "<bundled house, examples/sketches/big_house.png>",
        )],
        texts: Vec::new(),
        robots: args.robots,
        // Corners, then points along the strokes, 0.3 m apart: 20 on this
        // house (0.35 m, the paper's, gives 17).
        d_min: 0.3,
        arena: ArenaArg::default(),
        graph: GraphKind::BoundedDegree,
        law: Law::Guarded,
        sigma: None,
        // A house reads upright: the placement only shifts it.
        upright: true,
        targets: planner::targets::TargetMode::Strokes,
    };
    run_sketch(&sketch, &args.run, Some(DEMO_SKETCH_PNG))
}

/// The report's `sketch_sha256`: the drawing's SHA-256, or for a
/// storyboard the SHA-256 of its frames' (hex, one a line), so that
/// `--again` notices any frame changed.
fn drawings_sha256(drawings: &[Vec<u8>]) -> String {
    match drawings {
        [one] => crate::output::sha256_hex(one),
        frames => {
            let lines: Vec<String> = frames
                .iter()
                .map(|b| crate::output::sha256_hex(b))
                .collect();
            crate::output::sha256_hex(lines.join("\n").as_bytes())
        }
    }
}
