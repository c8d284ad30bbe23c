//! What `coordinator run --listen ... --hosts ...` asks for: where the
//! coordinator's Zenoh router listens, which hosts it waits for, with
//! which keys, and when a silent host counts as lost.

use bridge::TlsFiles;
use planner::formation::FormationParams;
use std::time::Duration;
use swarm_msgs::Vec2;

/// The hosts a run waits for.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Wanted {
    /// Any this many hosts (`--hosts 2`).
    Count(usize),
    /// These hosts, by `--name` (`--hosts b,c`).
    Names(Vec<String>),
}

impl Wanted {
    pub fn count(&self) -> usize {
        match self {
            Self::Count(n) => *n,
            Self::Names(v) => v.len(),
        }
    }

    /// Whether a host of this name is one of them (any, for a count).
    pub fn admits(&self, name: &str) -> bool {
        match self {
            Self::Count(_) => true,
            Self::Names(v) => v.iter().any(|n| n == name),
        }
    }
}

/// Hosts of a run (`--listen`, `--hosts`, `--keys`, `--host-timeout`).
#[derive(Debug, Clone)]
pub struct HostsConfig {
    /// Zenoh endpoint the coordinator listens on for hosts.
    pub listen: String,
    pub wanted: Wanted,
    /// Mutual TLS (required off the loopback unless `--insecure`).
    pub tls: Option<TlsFiles>,
    /// A host silent this long is lost: its robots are faults.
    pub timeout: Duration,
    /// How long the run waits for its hosts at the start.
    pub wait: Duration,
    /// The shape the run forms first, and how it is planned: the placement
    /// plans it from the start poses, as the run will, and keeps the
    /// robots of one patch of the shape on one host.
    pub shape: Option<(Vec<Vec2>, FormationParams)>,
}
