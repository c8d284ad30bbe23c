//! The bridge: carries a swarm's robot services between two hosts over
//! Zenoh, so that some robots' agents can run on another machine (each host
//! its own iceoryx2 shared memory). One bridge process runs on each side:
//!
//! - side A (`--side a`, [`Side::A`], `sim_side.rs`) on the host of the sim
//!   and the coordinator: it serves the remote robots' services to Zenoh;
//! - side B (`--side b`, [`Side::B`], `remote_side.rs`) on the host of the
//!   remote agents (`--remote`): it stands in for the sim and the
//!   coordinator towards them.
//!
//! Only what a remote agent needs crosses: its sensor samples (its own
//! pose, proximity reading and the poses of the graph neighbours its
//! commands ask for, which the sim puts in: no other pose crosses), the
//! swarm's tick once per step, its assignment, and back its commands (with
//! their neighbour lists) and `held` echoes. Key expressions are the
//! service names (`sketchswarm/<swarm>/robot/K/sensor`,
//! `sketchswarm/<swarm>/sim/tick`). `coordinator run --remote K1,K2`
//! starts both sides on one machine, with side B in a second domain.
//!
//! Each side runs two threads sharing one `Shared` (`shared.rs`): one carries
//! iceoryx2 -> Zenoh, the other Zenoh -> iceoryx2. `link.rs` is the Zenoh
//! end, `domain.rs` the iceoryx2 end, `codec.rs` what crosses and the checks
//! on what arrives.

mod codec;
mod domain;
pub mod keyspace;
pub mod link;
mod remote_side;
pub mod security;
mod shared;
mod sim_side;

pub use keyspace::{HostNameError, Keyspace, check_host_name};
pub use link::{Endpoints, LinkError, LinkOptions, Mode};
pub use security::{KeysError, TlsFiles};

use shared::Shared;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;
use swarm_msgs::Names;
use swarm_msgs::ipc::{self, IpcError, PortsError};
use swarm_msgs::limits::MAX_ROBOTS;
use swarm_msgs::names::SwarmNameError;

/// Which side of the link a bridge process is (`--side a|b`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Side {
    /// The host of the sim and the coordinator.
    A,
    /// The host of the remote agents.
    B,
}

impl Side {
    /// The `--side` value, as node names spell it: "a" or "b".
    pub fn tag(self) -> &'static str {
        match self {
            Self::A => "a",
            Self::B => "b",
        }
    }

    /// The side as messages name it: "A" or "B".
    fn label(self) -> &'static str {
        match self {
            Self::A => "A",
            Self::B => "B",
        }
    }

    /// The side at the other end of the link.
    fn other(self) -> Self {
        match self {
            Self::A => Self::B,
            Self::B => Self::A,
        }
    }
}

/// What one bridge process is told (its command line).
#[derive(Debug, Clone)]
pub struct Config {
    /// Swarm name: every service lives under it.
    pub swarm: String,
    pub side: Side,
    /// The robots whose agents run on side B's host (any order, repeats
    /// allowed).
    pub remote: Vec<u32>,
    /// iceoryx2 domain of this host's swarm (None: the default domain).
    pub domain: Option<String>,
    /// Where this side meets the other one (at least one endpoint), as a
    /// peer or a router's client, with or without TLS.
    pub link: LinkOptions,
    /// The host this pair serves among several (`coordinator run
    /// --listen`): its keys live under `sketchswarm/<swarm>/host/NAME`.
    pub host: Option<String>,
    /// Seconds of silence from the other side after which side B exits
    /// (and side A too, once no coordinator is left).
    pub peer_timeout_s: f64,
}

/// Why a bridge could not start, or why a side failed.
#[derive(Debug, thiserror::Error)]
pub enum BridgeError {
    #[error(transparent)]
    Swarm(#[from] SwarmNameError),
    #[error(
        "give the bridge somewhere to meet the other side: --listen tcp/HOST:PORT on one side, --connect tcp/HOST:PORT on the other"
    )]
    NoEndpoint,
    #[error("--peer-timeout must be a positive number of seconds")]
    PeerTimeout,
    #[error("--remote {0}: robot ids go up to {max}", max = MAX_ROBOTS - 1)]
    RemoteRobot(u32),
    /// This host's iceoryx2 node, a service, or a port on it.
    #[error(transparent)]
    Ports(#[from] PortsError),
    #[error(transparent)]
    Link(#[from] LinkError),
    #[error(transparent)]
    HostName(#[from] HostNameError),
    #[error("the bridge's WaitSet failed: {0}. Check `ulimit -n`")]
    WaitSet(String),
    /// The SIGINT/SIGTERM handlers could not be installed.
    #[error(transparent)]
    Signals(#[from] std::io::Error),
}

impl From<IpcError> for BridgeError {
    fn from(e: IpcError) -> Self {
        Self::Ports(e.into())
    }
}

/// Runs one side of the bridge until a signal, or until it has nobody left
/// to serve (side A: no sim and no coordinator; side B: side A silent for
/// the peer time-out). Logs how many messages from the link were refused.
pub fn run(config: Config) -> Result<Ended, BridgeError> {
    let names = Names::new(&config.swarm)?;
    let endpoints = &config.link.endpoints;
    if endpoints.connect.is_empty() && endpoints.listen.is_empty() {
        return Err(BridgeError::NoEndpoint);
    }
    if let Some(h) = &config.host {
        check_host_name(h)?;
    }
    let keys = Keyspace::new(&names, config.host.as_deref());
    if !(config.peer_timeout_s.is_finite() && config.peer_timeout_s > 0.0) {
        return Err(BridgeError::PeerTimeout);
    }
    let mut remote = config.remote;
    remote.sort_unstable();
    remote.dedup();
    if let Some(&k) = remote.iter().find(|&&k| k as usize >= MAX_ROBOTS) {
        return Err(BridgeError::RemoteRobot(k));
    }
    let side = config.side;
    // The node first: side B's agents count it as company, so a restarted
    // bridge is seen at once, before its Zenoh link is up.
    let node = ipc::create_node(
        &names.bridge_node(side.tag(), "out"),
        config.domain.as_deref(),
    )?;
    let session = link::open(&config.link)?;
    let shared = Arc::new(Shared::new(
        side,
        names,
        keys,
        config.domain,
        remote,
        session,
        Duration::from_secs_f64(config.peer_timeout_s),
    ));
    let signalled = stop_on_signals(&shared)?;
    tracing::info!(
        "bridge {}: swarm {}, remote robots {:?}",
        side.tag(),
        shared.names.swarm(),
        shared.remote
    );
    let result = match side {
        Side::A => sim_side::run(&shared, node),
        Side::B => remote_side::run(&shared, node),
    };
    let refused = shared.refusals.count();
    if refused > 0 {
        eprintln!(
            "bridge {}: {refused} message(s) from the link were refused",
            side.tag()
        );
    }
    let _ = zenoh::Wait::wait(shared.session.close());
    result.map(|()| {
        if signalled.load(Ordering::Relaxed) {
            Ended::Signal
        } else {
            Ended::Done
        }
    })
}

/// How a bridge that did not fail ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ended {
    /// The swarm ended or the other side went away for good.
    Done,
    /// SIGINT or SIGTERM.
    Signal,
}

/// Makes SIGINT and SIGTERM stop both threads: a watcher mirrors the
/// signal flag into the shared stop flag, which both threads poll. Returns
/// the signal flag.
fn stop_on_signals(shared: &Arc<Shared>) -> Result<Arc<AtomicBool>, BridgeError> {
    let signalled = Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(sig, Arc::clone(&signalled))?;
    }
    let shared = Arc::clone(shared);
    let flag = Arc::clone(&signalled);
    std::thread::spawn(move || {
        while !flag.load(Ordering::Relaxed) && !shared.stopping() {
            std::thread::sleep(Duration::from_millis(50));
        }
        shared.request_stop();
    });
    Ok(signalled)
}
