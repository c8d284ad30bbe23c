//! `agent --id K`: one robot's controller as its own process. Started by
//! `coordinator run`; see the README for what it subscribes to.

use agent::controller::{Controller, ControllerParams};
use agent::ports::Ports;
use agent::runner::{Agent, Exit, RunnerConfig};
use clap::Parser;
use swarm_msgs::Names;
use swarm_msgs::cli::ArenaArg;
use swarm_msgs::limits::MAX_ROBOTS;

/// Drives one robot of a swarm into its place in the formation.
#[derive(Debug, Parser)]
#[command(version, about, after_help = EXIT_HELP)]
struct Args {
    /// This robot's id (0-based).
    #[arg(long)]
    id: u32,
    /// Swarm name: every service lives under it.
    #[arg(long, default_value = "default")]
    swarm: String,
    #[command(flatten)]
    arena: ArenaArg,
    /// iceoryx2 domain (a separate shared-memory namespace).
    #[arg(long)]
    domain: Option<String>,
    /// The formation law: "assigned" (the one each assignment names, set by
    /// `coordinator run --law paper|guarded`), "paper", "guarded", or
    /// "rendezvous" (the example of examples/laws/rendezvous.rs).
    #[arg(long, default_value = "assigned", value_parser = agent::laws::known_name)]
    law: String,
}

const EXIT_HELP: &str = "\
Exit status:
  0    its sim and coordinator are gone (the swarm ended)
  2    a usage or start-up error (the message says what to fix)
  130  stopped by SIGINT or SIGTERM (how the coordinator ends a run)

Started by `coordinator run`, one per robot; docs/protocol.md says what it does.";

fn main() -> std::process::ExitCode {
    swarm_msgs::process::init_logging();
    match run(Args::parse()) {
        Ok(Exit::Signal) => std::process::ExitCode::from(130),
        Ok(Exit::Orphaned) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("agent: error: {e:#}");
            std::process::ExitCode::from(2)
        }
    }
}

fn run(args: Args) -> anyhow::Result<Exit> {
    let names = Names::new(&args.swarm)?;
    anyhow::ensure!(
        (args.id as usize) < MAX_ROBOTS,
        "--id {} is not a robot of any swarm: robot ids go from 0 to {}",
        args.id,
        MAX_ROBOTS - 1
    );
    let params = ControllerParams::for_arena(args.arena.arena()?);
    let ports = Ports::open(&names, args.id, args.domain.as_deref())?;
    let law = agent::laws::by_name(&args.law)
        .ok_or_else(|| anyhow::anyhow!(agent::laws::known_name(&args.law).unwrap_err()))?;
    let controller = Controller::with_law(params, law);
    let mut agent = Agent::new(ports, controller, RunnerConfig::default());
    let exit = agent.run()?;
    match exit {
        Exit::Signal => tracing::info!("agent {}: stopped by a signal", args.id),
        Exit::Orphaned => {
            tracing::warn!("agent {}: sim and coordinator are gone; exiting", args.id)
        }
    }
    Ok(exit)
}
