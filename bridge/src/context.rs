//! What both threads of one bridge side share: the swarm, the remote
//! robots, the Zenoh session, the stop flag, when the other side was last
//! heard, and the helpers both sides use on iceoryx2 (dead-node clean-up,
//! looking for the processes a side serves).

use crate::codec::Refusals;
use iceoryx2::node::NodeView;
use iceoryx2::prelude::*;
use iceoryx2::waitset::WaitSetRunResult;
use std::collections::HashMap;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};
use swarm_msgs::ipc::{IpcError, PortError, Svc};
use swarm_msgs::{Assignment, Names};
use zenoh::Wait;

/// Why a bridge side failed.
#[derive(Debug, thiserror::Error)]
pub enum BridgeError {
    #[error(transparent)]
    Ipc(#[from] IpcError),
    #[error(transparent)]
    Port(#[from] PortError),
    #[error(transparent)]
    Link(#[from] crate::link::LinkError),
    #[error("Zenoh refused to declare {0}: {1}")]
    Declare(String, String),
    #[error("the bridge's WaitSet failed: {0}. Check `ulimit -n`")]
    WaitSet(String),
}

/// A port error with the bridge's hint.
pub fn port_err(port: &'static str, service: String) -> impl FnOnce(String) -> PortError {
    move |detail| PortError {
        port,
        service,
        detail,
        hint: "Is another bridge of this swarm running on this host (or an agent of a remote robot started here too)? Stop it first",
    }
}

/// Shared by the two threads of a side.
pub struct Context {
    pub names: Names,
    pub domain: Option<String>,
    /// The robots whose agents run on the remote host (side B's host).
    pub remote: Vec<u32>,
    pub session: zenoh::Session,
    pub stop: AtomicBool,
    pub refusals: Refusals,
    /// Milliseconds after `started` when the other side was last heard.
    heard_ms: AtomicU64,
    pub started: Instant,
    /// Silence from the other side after which a side gives up.
    pub peer_timeout: Duration,
    /// Side A: the assignment each remote agent echoes (`held`), so that a
    /// restarted side A learns the neighbours without a new assignment.
    pub echoes: Mutex<HashMap<u32, Assignment>>,
}

impl Context {
    pub fn new(
        names: Names,
        domain: Option<String>,
        remote: Vec<u32>,
        session: zenoh::Session,
        peer_timeout: Duration,
    ) -> Self {
        Self {
            names,
            domain,
            remote,
            session,
            stop: AtomicBool::new(false),
            refusals: Refusals::default(),
            heard_ms: AtomicU64::new(0),
            started: Instant::now(),
            peer_timeout,
            echoes: Mutex::new(HashMap::new()),
        }
    }

    pub fn stopping(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }

    /// Notes a message from the other side; returns how long it had been
    /// silent before (zero for the first message).
    pub fn heard(&self) -> Duration {
        let now = (self.started.elapsed().as_millis() as u64).max(1);
        let before = self.heard_ms.swap(now, Ordering::Relaxed);
        if before == 0 {
            return Duration::ZERO;
        }
        Duration::from_millis(now.saturating_sub(before))
    }

    /// How long the other side has been silent.
    pub fn silence(&self) -> Duration {
        let now = self.started.elapsed().as_millis() as u64;
        Duration::from_millis(now.saturating_sub(self.heard_ms.load(Ordering::Relaxed)))
    }

    pub fn is_remote(&self, k: u32) -> bool {
        self.remote.contains(&k)
    }
}

/// Zenoh publishers, declared on first use, one per key expression.
pub struct Outbox<'a> {
    session: &'a zenoh::Session,
    publishers: HashMap<String, zenoh::pubsub::Publisher<'static>>,
}

impl<'a> Outbox<'a> {
    pub fn new(session: &'a zenoh::Session) -> Self {
        Self {
            session,
            publishers: HashMap::new(),
        }
    }

    /// Puts `bytes` on `key`. A failed put is logged, not fatal: the next
    /// step sends again.
    pub fn put(&mut self, key: String, bytes: Vec<u8>) {
        if !self.publishers.contains_key(&key) {
            match self.session.declare_publisher(key.clone()).wait() {
                Ok(p) => {
                    self.publishers.insert(key.clone(), p);
                }
                Err(e) => {
                    tracing::warn!("bridge: cannot declare the Zenoh publisher {key}: {e}");
                    return;
                }
            }
        }
        if let Some(p) = self.publishers.get(&key)
            && let Err(e) = p.put(bytes).wait()
        {
            tracing::debug!("bridge: {key} not sent: {e}");
        }
    }
}

/// Reclaims the resources of dead nodes of this swarm in this domain
/// (`all`) or only of dead bridge nodes (a killed bridge's ports, so that
/// its restarted self can take them again). Returns how many.
pub fn reclaim_dead(node: &Node<Svc>, names: &Names, all: bool) -> usize {
    let prefix = if all {
        format!("{}-", names.swarm())
    } else {
        names.bridge_node_prefix()
    };
    let mut n = 0;
    let _ = Node::<Svc>::list(node.config(), |state| {
        if let NodeState::Dead(view) = state
            && view
                .details()
                .as_ref()
                .is_some_and(|d| d.name().as_str().starts_with(&prefix))
            && view.try_remove_stale_resources().is_ok()
        {
            n += 1;
        }
        CallbackProgression::Continue
    });
    n
}

/// Whether a live node whose name `matches` exists in `node`'s domain.
pub fn any_alive(node: &Node<Svc>, matches: impl Fn(&str) -> bool) -> bool {
    let mut found = false;
    let _ = Node::<Svc>::list(node.config(), |state| {
        if let NodeState::Alive(view) = &state
            && let Some(d) = view.details()
            && matches(d.name().as_str())
        {
            found = true;
            return CallbackProgression::Stop;
        }
        CallbackProgression::Continue
    });
    found
}

/// Runs `waitset` with `callback` until the callback stops it, the stop
/// flag is set, or the WaitSet fails. A system call interrupted by a signal
/// that is not a stop request (SIGSTOP then SIGCONT: the link "cut" by
/// stopping a bridge) does not end the loop.
pub fn wait_loop(
    ctx: &Context,
    waitset: &WaitSet<Svc>,
    mut callback: impl FnMut(WaitSetAttachmentId<Svc>) -> CallbackProgression,
) -> Result<(), BridgeError> {
    loop {
        match waitset.wait_and_process(&mut callback) {
            Ok(WaitSetRunResult::Interrupt | WaitSetRunResult::TerminationRequest)
                if !ctx.stopping() =>
            {
                std::thread::sleep(Duration::from_millis(1));
            }
            Ok(_) => return Ok(()),
            Err(e) => return Err(BridgeError::WaitSet(format!("{e:?}"))),
        }
    }
}

/// Runs one side's two directions: `inbound` (Zenoh -> iceoryx2) on a
/// thread of its own named `thread`, `outbound` (iceoryx2 -> Zenoh, which
/// owns the node and so stays on this thread) here. Whichever ends first
/// sets `ctx.stop`, so the other ends too; the first error wins.
pub fn run_both(
    ctx: &Context,
    thread: &str,
    inbound: impl FnOnce(&Context) -> Result<(), BridgeError> + Send,
    outbound: impl FnOnce() -> Result<(), BridgeError>,
) -> Result<(), BridgeError> {
    std::thread::scope(|scope| {
        let inbound = std::thread::Builder::new()
            .name(thread.into())
            .spawn_scoped(scope, || {
                let r = inbound(ctx);
                ctx.stop.store(true, Ordering::Relaxed);
                r
            })
            .map_err(|e| BridgeError::WaitSet(e.to_string()))?;
        let out = outbound();
        ctx.stop.store(true, Ordering::Relaxed);
        let inbound = inbound
            .join()
            .unwrap_or_else(|_| Err(BridgeError::WaitSet("the in thread panicked".into())));
        out.and(inbound)
    })
}
