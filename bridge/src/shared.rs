//! What the two threads of one bridge side share: the swarm, the remote
//! robots, the Zenoh session, the stop flag, when the other side was last
//! heard, the count of refused messages; and [`Shared::run_both`], which
//! runs the two threads.

use crate::codec::Refusals;
use crate::keyspace::Keyspace;
use crate::{BridgeError, Side};
use iceoryx2::prelude::*;
use std::collections::HashMap;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};
use swarm_msgs::Names;
use swarm_msgs::ipc::{self, Svc};
use swarm_msgs::{Assignment, Command};

/// Shared by the two threads of a side.
pub struct Shared {
    /// Which side this process is.
    pub side: Side,
    pub names: Names,
    /// The key expressions of this bridge pair on Zenoh.
    pub keys: Keyspace,
    pub domain: Option<String>,
    /// The robots whose agents run on the remote host (side B's host).
    pub remote: Vec<u32>,
    pub session: zenoh::Session,
    stop: AtomicBool,
    pub refusals: Refusals,
    /// Milliseconds after `started` when the other side was last heard.
    heard_ms: AtomicU64,
    started: Instant,
    /// Silence from the other side after which a side gives up.
    pub peer_timeout: Duration,
    /// Side A: each remote robot's graph neighbours, from the newest valid
    /// assignment the coordinator published for it (see
    /// [`Shared::only_neighbours`]).
    neighbours: Mutex<HashMap<u32, Vec<u32>>>,
}

impl Shared {
    pub fn new(
        side: Side,
        names: Names,
        keys: Keyspace,
        domain: Option<String>,
        remote: Vec<u32>,
        session: zenoh::Session,
        peer_timeout: Duration,
    ) -> Self {
        Self {
            side,
            names,
            keys,
            domain,
            remote,
            session,
            stop: AtomicBool::new(false),
            refusals: Refusals::default(),
            heard_ms: AtomicU64::new(0),
            started: Instant::now(),
            peer_timeout,
            neighbours: Mutex::new(HashMap::new()),
        }
    }

    /// Side A: notes the neighbours of `assignment`'s robot.
    pub fn assigned(&self, assignment: &Assignment) {
        let robots = assignment.neighbours().iter().map(|n| n.robot).collect();
        if let Ok(mut map) = self.neighbours.lock() {
            map.insert(assignment.robot, robots);
        }
    }

    /// Side A: `command` asking only for the poses of its robot's graph
    /// neighbours (in the order asked). A host's agent could otherwise ask
    /// the sim for any robot's pose, and its sensor samples would carry
    /// them across the link; the local sim serves what it is asked, as it
    /// does for local agents, which can open any service anyway. Returns
    /// how many robots were dropped from the list.
    pub fn only_neighbours(&self, command: &mut Command) -> usize {
        match self.neighbours.lock() {
            Ok(map) => keep_only(command, map.get(&command.robot).map_or(&[], Vec::as_slice)),
            Err(_) => keep_only(command, &[]),
        }
    }

    /// Side A: whether an assignment of `robot` has arrived.
    pub fn knows_assignment(&self, robot: u32) -> bool {
        self.neighbours
            .lock()
            .is_ok_and(|map| map.contains_key(&robot))
    }

    pub fn stopping(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }

    /// Asks both threads to stop.
    pub fn request_stop(&self) {
        self.stop.store(true, Ordering::Relaxed);
    }

    /// Notes a message from the other side, and says so on stderr when it
    /// had been silent for more than a second before.
    pub fn heard(&self) {
        let now = (self.started.elapsed().as_millis() as u64).max(1);
        let before = self.heard_ms.swap(now, Ordering::Relaxed);
        if before == 0 {
            return;
        }
        let silent = Duration::from_millis(now.saturating_sub(before));
        if silent > Duration::from_secs(1) {
            eprintln!(
                "bridge {}: side {} heard again after {:.1} s",
                self.side.label(),
                self.side.other().label(),
                silent.as_secs_f64()
            );
        }
    }

    /// How long the other side has been silent.
    pub fn silence(&self) -> Duration {
        let now = self.started.elapsed().as_millis() as u64;
        Duration::from_millis(now.saturating_sub(self.heard_ms.load(Ordering::Relaxed)))
    }

    pub fn is_remote(&self, k: u32) -> bool {
        self.remote.contains(&k)
    }

    /// Runs the side's two directions: `inbound` (Zenoh -> iceoryx2) on a
    /// thread of its own (`bridge-<side>-in`, with its own node
    /// `<swarm>-tool-bridge-<side>-in`), `outbound` (iceoryx2 -> Zenoh,
    /// with `node`, which stays on the thread that created it) here.
    /// Whichever ends first stops the other; the first error wins.
    pub fn run_both(
        &self,
        node: Node<Svc>,
        inbound: impl FnOnce(&Self, Node<Svc>) -> Result<(), BridgeError> + Send,
        outbound: impl FnOnce(&Self, Node<Svc>) -> Result<(), BridgeError>,
    ) -> Result<(), BridgeError> {
        let tag = self.side.tag();
        std::thread::scope(|scope| {
            let inbound = std::thread::Builder::new()
                .name(format!("bridge-{tag}-in"))
                .spawn_scoped(scope, || {
                    let r = ipc::create_node(
                        &self.names.bridge_node(tag, "in"),
                        self.domain.as_deref(),
                    )
                    .map_err(BridgeError::from)
                    .and_then(|node| inbound(self, node));
                    self.request_stop();
                    r
                })
                .map_err(|e| BridgeError::WaitSet(e.to_string()))?;
            let out = outbound(self, node);
            self.request_stop();
            let inbound = inbound
                .join()
                .unwrap_or_else(|_| Err(BridgeError::WaitSet("the in thread panicked".into())));
            out.and(inbound)
        })
    }
}

/// Leaves in `command`'s neighbour list only the robots of `allowed`, in
/// the order asked; how many were dropped.
fn keep_only(command: &mut Command, allowed: &[u32]) -> usize {
    // A copy of the fixed-size list (no allocation per command).
    let asked = command.neighbours;
    let count = command.neighbours().len();
    let kept = asked[..count]
        .iter()
        .copied()
        .filter(|r| allowed.contains(r));
    *command = command.with_neighbours(kept);
    count - command.neighbours().len()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_remote_command_keeps_only_its_graph_neighbours() {
        let asked = Command {
            robot: 3,
            ..Command::default()
        }
        .with_neighbours([1, 7, 2]);
        // No assignment known yet: nothing asked is kept.
        let mut c = asked;
        assert_eq!(keep_only(&mut c, &[]), 3);
        assert!(c.neighbours().is_empty());
        let mut c = asked;
        assert_eq!(keep_only(&mut c, &[2, 1, 5]), 1);
        assert_eq!(c.neighbours(), &[1, 2]);
        assert_eq!((c.robot, c.v, c.w), (asked.robot, asked.v, asked.w));
    }
}
