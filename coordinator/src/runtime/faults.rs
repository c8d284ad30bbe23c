//! Noticing dead agents with iceoryx2's dead-node detection: every node
//! holds a lock the OS drops when its process dies, so `Node::list` reports
//! a killed agent as Dead at once. The coordinator reclaims the dead node's
//! resources and records the fault.

use super::children::{ExitSource, ExitTime};
use iceoryx2::node::NodeView;
use iceoryx2::prelude::*;
use serde::Serialize;
use std::time::{Duration, Instant};
use swarm_msgs::Names;
use swarm_msgs::ipc::Svc;

/// One process that died during a run. Two moments, on two clocks each
/// (seconds since the run started, and since the Unix epoch, to compare
/// with another process's timestamps, e.g. a test's kill):
///
/// - when it **ended** (`exited_*`): timed by the coordinator's exit clock,
///   which waits on every child's pidfd (`exited_source` "pidfd": within a
///   scheduling delay of the end) or, without pidfds, when a reap first
///   found it ended ("reap": up to one supervision poll late). Null for a
///   process that is not the coordinator's child (an attached swarm's).
/// - when the coordinator **detected** it (`detected_*`): iceoryx2 listed
///   its node as dead, or the supervisor reaped it (`detected_by` "node"
///   or "reap"), and acted on it.
#[derive(Debug, Clone, Serialize)]
pub struct FaultRecord {
    /// "agent", "sim", "bridge-a" or "bridge-b".
    pub process: String,
    /// The robot whose agent died (None for the sim).
    pub robot: Option<usize>,
    /// Wall-clock seconds since the run started when the process ended.
    pub exited_wall_s: Option<f64>,
    /// The same instant, seconds since the Unix epoch.
    pub exited_unix_s: Option<f64>,
    /// How the end was timed: "pidfd" or "reap".
    pub exited_source: Option<ExitSource>,
    /// Wall-clock seconds since the start when the coordinator detected it.
    pub detected_wall_s: f64,
    /// The same instant, seconds since the Unix epoch.
    pub detected_unix_s: f64,
    /// What told the coordinator: "node" or "reap".
    pub detected_by: DetectedBy,
    /// Simulated time at detection.
    pub detected_sim_s: f64,
    /// Whether the dead node's resources were reclaimed.
    pub cleaned: bool,
    /// Simulated time when the re-formed swarm converged (None: never).
    pub reconverged_sim_s: Option<f64>,
    pub reconverged_wall_s: Option<f64>,
    /// Whether the agent was started again (`--respawn`).
    pub respawned: bool,
}

/// What told the coordinator a process had died.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum DetectedBy {
    /// iceoryx2's node list showed its node dead (the OS released the
    /// node's lock when the process died).
    Node,
    /// The coordinator reaped its child process.
    Reap,
    /// Its host reported it dead, or the host was lost (`run --hosts`).
    Host,
}

impl FaultRecord {
    /// `process` (of `robot`, for an agent) detected dead now, by `by`, at
    /// simulated time `sim_s`; it ended at `exited` if known. `started` is
    /// the run's start. Not cleaned, not respawned, not re-converged yet.
    pub fn detected(
        process: impl Into<String>,
        robot: Option<usize>,
        by: DetectedBy,
        exited: Option<ExitTime>,
        started: Instant,
        sim_s: f64,
    ) -> Self {
        let now = ExitTime::now(ExitSource::Reap);
        let since_start = |at: Instant| at.saturating_duration_since(started).as_secs_f64();
        Self {
            process: process.into(),
            robot,
            exited_wall_s: exited.map(|e| since_start(e.at)),
            exited_unix_s: exited.map(|e| e.unix_s),
            exited_source: exited.map(|e| e.source),
            detected_wall_s: since_start(now.at),
            detected_unix_s: now.unix_s,
            detected_by: by,
            detected_sim_s: sim_s,
            cleaned: false,
            reconverged_sim_s: None,
            reconverged_wall_s: None,
            respawned: false,
        }
    }

    /// An agent that exited before the swarm's first step (seen when
    /// reaped; its node may never have existed).
    pub fn startup(robot: usize, exited: Option<ExitTime>, started: Instant) -> Self {
        Self {
            cleaned: true,
            ..Self::detected("agent", Some(robot), DetectedBy::Reap, exited, started, 0.0)
        }
    }
}

/// Polls the node list for dead agents of one swarm.
pub struct DeadNodeWatch {
    agent_prefix: String,
    base: Duration,
    period: Duration,
    last: Instant,
}

impl DeadNodeWatch {
    /// Looks at most every `period` (100 ms keeps detection under 0.5 s).
    pub fn new(names: &Names, period: Duration) -> Self {
        Self {
            agent_prefix: format!("{}-agent-", names.swarm()),
            base: period,
            period,
            last: Instant::now() - period,
        }
    }

    /// The robots whose agent node is dead, reclaiming each dead node.
    /// Returns (robot, cleaned) pairs; empty between periods.
    pub fn poll(&mut self, node: &Node<Svc>) -> Vec<(usize, bool)> {
        if self.last.elapsed() < self.period {
            return Vec::new();
        }
        let started = Instant::now();
        self.last = started;
        let mut dead = Vec::new();
        let _ = Node::<Svc>::list(node.config(), |state| {
            if let NodeState::Dead(view) = state {
                let robot = view.details().as_ref().and_then(|d| {
                    d.name()
                        .as_str()
                        .strip_prefix(&self.agent_prefix)
                        .and_then(|k| k.parse::<usize>().ok())
                });
                if let Some(robot) = robot {
                    let cleaned = view.try_remove_stale_resources().is_ok();
                    dead.push((robot, cleaned));
                }
            }
            CallbackProgression::Continue
        });
        // Listing reads every node's record, so it takes time in proportion
        // to the swarm (about 25 ms at N = 500): poll at most a fifth of
        // the time, so supervising a large swarm does not spend a core on it.
        self.period = self.base.max(started.elapsed() * 5);
        dead
    }
}
