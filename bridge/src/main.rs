//! `bridge`: carries a swarm's robot services between two hosts over Zenoh,
//! so that some robots' agents can run on another machine (each host its
//! own iceoryx2 shared memory). One bridge process runs on each side:
//!
//! - side A (`--side a`) on the host of the sim and the coordinator;
//! - side B (`--side b`) on the host of the remote agents (`--remote`).
//!
//! Only what a remote agent needs crosses: its own pose, proximity reading,
//! tick and assignment, its graph neighbours' poses, and back its commands
//! and `held` echoes. Key expressions are the service names
//! (`sketchswarm/<swarm>/robot/K/pose`). `coordinator run --remote K1,K2`
//! starts both sides on one machine, with side B in a second domain.

mod codec;
mod context;
mod link;
mod side_a;
mod side_b;

use clap::{Parser, ValueEnum};
use context::Context;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Duration;
use swarm_msgs::Names;
use swarm_msgs::ipc;
use swarm_msgs::limits::MAX_ROBOTS;

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Side {
    /// The host of the sim and the coordinator.
    A,
    /// The host of the remote agents.
    B,
}

/// Bridges a swarm's robot services between this host's iceoryx2 and Zenoh.
#[derive(Debug, Parser)]
#[command(version, about)]
struct Args {
    /// Swarm name: every service lives under it.
    #[arg(long)]
    swarm: String,
    /// Which side of the link this process is.
    #[arg(long, value_enum)]
    side: Side,
    /// The robots whose agents run on side B's host, e.g. 1,4,5.
    #[arg(long, value_delimiter = ',', required = true)]
    remote: Vec<u32>,
    /// iceoryx2 domain of this host's swarm (default: the default domain).
    #[arg(long)]
    domain: Option<String>,
    /// Zenoh endpoint to connect to, tcp/HOST:PORT (repeatable).
    #[arg(long)]
    connect: Vec<String>,
    /// Zenoh endpoint to listen on, tcp/HOST:PORT (repeatable).
    #[arg(long)]
    listen: Vec<String>,
    /// Seconds of silence from the other side after which side B exits (and
    /// side A too, once no coordinator is left).
    #[arg(long, default_value_t = 30.0)]
    peer_timeout: f64,
}

fn main() {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| "warn".into()),
        )
        .with_writer(std::io::stderr)
        .init();
    let args = Args::parse();
    if let Err(e) = run(args) {
        eprintln!("bridge: {e:#}");
        std::process::exit(2);
    }
}

fn run(args: Args) -> anyhow::Result<()> {
    let names = Names::new(&args.swarm)?;
    anyhow::ensure!(
        !args.connect.is_empty() || !args.listen.is_empty(),
        "give the bridge somewhere to meet the other side: --listen tcp/HOST:PORT on one side, --connect tcp/HOST:PORT on the other"
    );
    anyhow::ensure!(
        args.peer_timeout.is_finite() && args.peer_timeout > 0.0,
        "--peer-timeout must be a positive number of seconds"
    );
    let mut remote = args.remote.clone();
    remote.sort_unstable();
    remote.dedup();
    if let Some(k) = remote.iter().find(|&&k| k as usize >= MAX_ROBOTS) {
        anyhow::bail!("--remote {k}: robot ids go up to {}", MAX_ROBOTS - 1);
    }
    let side = match args.side {
        Side::A => "a",
        Side::B => "b",
    };
    // The node first: side B's agents count it as company, so a restarted
    // bridge is seen at once, before its Zenoh link is up.
    let node = ipc::create_node(&names.bridge_node(side, "out"), args.domain.as_deref())?;
    let session = link::open(&link::Endpoints {
        connect: args.connect.clone(),
        listen: args.listen.clone(),
    })?;
    let ctx = Arc::new(Context::new(
        names,
        args.domain.clone(),
        remote,
        session,
        Duration::from_secs_f64(args.peer_timeout),
    ));
    let stop = Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(sig, Arc::clone(&stop))?;
    }
    {
        // Mirror the signal flag into the context, which both threads poll.
        let ctx = Arc::clone(&ctx);
        std::thread::spawn(move || {
            while !stop.load(std::sync::atomic::Ordering::Relaxed) && !ctx.stopping() {
                std::thread::sleep(Duration::from_millis(50));
            }
            ctx.stop.store(true, std::sync::atomic::Ordering::Relaxed);
        });
    }
    tracing::info!(
        "bridge {side}: swarm {}, remote robots {:?}",
        ctx.names.swarm(),
        ctx.remote
    );
    let result = match args.side {
        Side::A => side_a::run(&ctx, node),
        Side::B => side_b::run(&ctx, node),
    };
    let refused = ctx.refusals.count();
    if refused > 0 {
        eprintln!("bridge {side}: {refused} message(s) from the link were refused");
    }
    let _ = zenoh::Wait::wait(ctx.session.close());
    Ok(result?)
}
