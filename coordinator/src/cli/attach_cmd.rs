//! `coordinator attach --swarm NAME`: take over a running swarm whose
//! coordinator died, supervise it to convergence, report, shut it down.

use super::Ending;
use super::host_args::HostArgs;
use super::values;
use crate::runtime::launch::LaunchConfig;
use crate::runtime::run::{RunConfig, supervise_to_end};
use crate::runtime::session::Session;
use clap::Args;
use planner::formation::FormationParams;
use std::path::PathBuf;
use std::time::Instant;
use swarm_msgs::cli::ArenaArg;

#[derive(Debug, Clone, Args)]
#[command(
    after_help = "Examples:\n  coordinator attach --swarm run4242 --report attach.json\n  coordinator attach --swarm run4242 --listen tls/0.0.0.0:7447 --keys keys/coordinator --hosts 1\n\nWith hosts (the dead coordinator ran with --listen and --hosts), give the same\n--listen and --keys: the hosts hold their agents and reconnect there."
)]
pub struct AttachArgs {
    /// The running swarm to take over.
    #[arg(long)]
    pub swarm: String,
    #[command(flatten)]
    pub arena: ArenaArg,
    /// Give up after this much simulated time, seconds (the swarm's clock).
    #[arg(long, default_value_t = 300.0, value_parser = values::seconds, allow_negative_numbers = true)]
    pub max_sim_time: f64,
    /// How long every edge must stay within 0.025 m, simulated seconds.
    #[arg(long, default_value_t = 1.0, value_parser = values::seconds_or_zero, allow_negative_numbers = true)]
    pub hold: f64,
    /// Write the report (JSON) here.
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// The hosts that held their agents (`--listen`, `--hosts`, `--keys`
    /// as the dead coordinator had them).
    #[command(flatten)]
    pub hosts: HostArgs,
}

pub fn run(args: &AttachArgs) -> anyhow::Result<Ending> {
    let wall = Instant::now();
    let params = FormationParams {
        arena: args.arena.arena()?,
        ..FormationParams::default()
    };
    let launch = LaunchConfig {
        swarm: args.swarm.clone(),
        robots: 0,
        seed: 0,
        initial: None,
        arena: args.arena.arena()?,
        mode: String::new(),
        domain: None,
        remote: Vec::new(),
        hosts: args.hosts.config(&[], &params)?,
        agents: Default::default(),
    };
    let session = Session::attach(launch, params)?;
    let cfg = RunConfig {
        launch: session.launch().clone(),
        formation: params,
        max_sim_time_s: args.max_sim_time,
        hold_s: args.hold,
        record: None,
        graph_name: "as held by the agents".into(),
        respawn: false,
        experiment: Default::default(),
    };
    let outcome = supervise_to_end(session, &cfg, wall)?;
    if let Some(path) = &args.report {
        outcome.report.write(path)?;
    }
    let r = &outcome.report;
    if crate::output::any_stdout(&[args.report.as_deref()]) {
        eprintln!("{}", r.summary());
    } else {
        println!("{}", r.summary());
    }
    Ok(Ending::of(r))
}
