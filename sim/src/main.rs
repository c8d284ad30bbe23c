//! `sim`: the physics process of a swarm. Started by `coordinator run`; see
//! the README for the services it offers.

use anyhow::Context;
use clap::Parser;
use sim::initial::{random_poses, read_poses_csv};
use sim::physics::World;
use sim::ports::Ports;
use sim::runner::{Exit, Mode, Runner, RunnerConfig};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Duration;
use swarm_msgs::Names;
use swarm_msgs::RobotSpec;
use swarm_msgs::cli::ArenaArg;
use swarm_msgs::limits::MAX_ROBOTS;

/// Simulates a swarm of differential-drive robots (Robotarium GRITSbots).
#[derive(Debug, Parser)]
#[command(version, about, after_help = EXIT_HELP)]
struct Args {
    /// Swarm name: every service lives under it.
    #[arg(long, default_value = "default")]
    swarm: String,
    /// Number of robots.
    #[arg(long)]
    robots: usize,
    /// Seed of the random initial poses.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Initial poses, CSV `x,y[,theta]` one robot a line (instead of random).
    #[arg(long)]
    initial: Option<std::path::PathBuf>,
    #[command(flatten)]
    arena: ArenaArg,
    /// lockstep: step when every agent answered; realtime: 30 steps/s.
    #[arg(long, value_enum, default_value_t = Mode::Lockstep)]
    mode: Mode,
    /// Lockstep: milliseconds to wait for a silent agent.
    #[arg(long, default_value_t = 250)]
    deadline_ms: u64,
    /// Start integrating at once instead of waiting for the coordinator.
    #[arg(long)]
    run: bool,
    /// Stop after this many steps.
    #[arg(long)]
    max_steps: Option<u64>,
    /// iceoryx2 domain (a separate shared-memory namespace).
    #[arg(long)]
    domain: Option<String>,
    /// Pause at the first step whose simulated time reaches each of these
    /// seconds (e.g. 2.5,4), as if the coordinator had said Pause; its Run
    /// goes on (a scenario's fault schedule is applied there).
    #[arg(long, value_delimiter = ',', value_name = "SECONDS")]
    pause_at: Vec<f64>,
    /// Continue an earlier sim's clock: the first step is this one (its
    /// time is step x dt). A sim restarted after a crash gets it, so a
    /// fault schedule's later times still mean the same moments.
    #[arg(long, default_value_t = 0)]
    start_step: u64,
}

const EXIT_HELP: &str = "\
Exit status:
  0    the coordinator shut it down, --max-steps were taken, or it was left alone
  2    a usage or start-up error (the message says what to fix)
  130  stopped by SIGINT or SIGTERM

Started by `coordinator run`; see the README for the services it offers.";

fn main() -> std::process::ExitCode {
    swarm_msgs::process::init_logging();
    match run(Args::parse()) {
        Ok(Exit::Signal) => std::process::ExitCode::from(130),
        Ok(Exit::Shutdown | Exit::MaxSteps | Exit::Orphaned) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("sim: error: {e:#}");
            std::process::ExitCode::from(2)
        }
    }
}

fn run(args: Args) -> anyhow::Result<Exit> {
    let names = Names::new(&args.swarm)?;
    anyhow::ensure!(
        (1..=MAX_ROBOTS).contains(&args.robots),
        "--robots {} is not usable: a swarm has 1 to {MAX_ROBOTS} robots",
        args.robots
    );
    let arena = args.arena.arena()?;
    anyhow::ensure!(
        args.pause_at.iter().all(|t| t.is_finite() && *t >= 0.0),
        "--pause-at takes simulated times in seconds, 0 or more"
    );
    let params = RobotSpec::default();
    let poses = match &args.initial {
        Some(path) => {
            let bytes = swarm_msgs::input::read_bounded(
                path,
                swarm_msgs::input::MAX_POSES_FILE_BYTES,
                "the initial poses",
            )?;
            read_poses_csv(&String::from_utf8_lossy(&bytes))
                .with_context(|| format!("in the initial poses {}", path.display()))?
        }
        None => random_poses(args.robots, &arena, 0.2, args.seed)?,
    };
    anyhow::ensure!(
        poses.len() == args.robots,
        "--robots {} but the initial poses give {} robots",
        args.robots,
        poses.len()
    );
    let mut world = World::new(arena, params, &poses)?;
    world.start_at_step(args.start_step);
    let ports = Ports::open(&names, args.robots, args.domain.as_deref())?;
    let cfg = RunnerConfig {
        mode: args.mode,
        deadline: Duration::from_millis(args.deadline_ms),
        max_steps: args.max_steps,
        start_running: args.run,
        pause_at: args.pause_at,
        ..RunnerConfig::default()
    };
    let stop = Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(sig, Arc::clone(&stop))?;
    }
    let exit = Runner::new(world, ports, cfg).run(&stop);
    tracing::info!("sim exits: {exit:?}");
    Ok(exit)
}
