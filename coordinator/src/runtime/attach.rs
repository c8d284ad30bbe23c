//! `coordinator attach`: a new coordinator takes over a swarm whose
//! coordinator died. The agents kept their assignments and held the
//! formation; each echoes the assignment it holds on `robot/K/held`, so the
//! new coordinator rebuilds the formation from what it observes
//! ([`planner::formation::Formation::from_held`]). With `--listen` and
//! `--hosts` it also takes over the hosts that held their agents through
//! the coordinator's death ([`HostSet::adopt`]): their robots' echoes come
//! across a fresh bridge per host.

use super::hosts::{HostSet, HostsError};
use super::launch::LaunchConfig;
use super::ports::{Ports, Snapshot};
use planner::formation::Formation;
use std::collections::BTreeMap;
use std::time::{Duration, Instant};
use swarm_msgs::ipc::PortsError;
use swarm_msgs::{Arena, Names, SimCommand, ipc};

/// Why the swarm could not be taken over.
#[derive(Debug, thiserror::Error)]
pub enum AttachError {
    #[error(transparent)]
    Names(#[from] swarm_msgs::names::SwarmNameError),
    #[error(transparent)]
    Ports(#[from] PortsError),
    #[error(
        "no sim of swarm {0:?} is publishing: is the swarm running? (coordinator inspect --swarm {0})"
    )]
    NoSim(String),
    #[error(transparent)]
    Hosts(#[from] HostsError),
    #[error("the agents of swarm {0:?} hold no formation to supervise")]
    NoFormation(String),
}

/// What a running swarm told the new coordinator.
pub struct HeldFormation {
    pub ports: Ports,
    /// The first snapshot seen.
    pub first: Snapshot,
    /// The formation the agents hold.
    pub formation: Formation,
    /// Which robots echoed (their agents are alive).
    pub alive: Vec<bool>,
    /// `launch` with the swarm's size and mode as observed.
    pub launch: LaunchConfig,
    /// The hosts taken over, with `--hosts`.
    pub hosts: Option<HostSet>,
}

/// How long the agents' echoes are collected: they re-send every second;
/// a host's come once its new bridge is up and linked.
const ECHOES: Duration = Duration::from_secs(4);
const HOST_ECHOES: Duration = Duration::from_secs(8);

/// Opens the ports of swarm `launch.swarm`, learns its size and mode from
/// the sim's first snapshot, and collects every agent's echo (agents re-send
/// it every second).
pub fn take_over(mut launch: LaunchConfig, arena: Arena) -> Result<HeldFormation, AttachError> {
    let started = Instant::now();
    let names = Names::new(&launch.swarm)?;
    let mut ports = Ports::open(&names, 0, launch.domain.as_deref())?;
    let mut first = None;
    while started.elapsed() < Duration::from_secs(10) && first.is_none() {
        first = ports.next_snapshot(Duration::from_millis(100));
    }
    let first = first.ok_or_else(|| AttachError::NoSim(launch.swarm.clone()))?;
    launch.robots = first.poses.len();
    launch.mode = if first.status.mode == 1 {
        "realtime"
    } else {
        "lockstep"
    }
    .into();
    ports.open_assignments(launch.robots)?;
    let mut hosts = HostSet::adopt(&launch)?;
    ports.assume_command(if first.status.paused == 1 {
        SimCommand::Pause
    } else {
        SimCommand::Run
    });
    let mut subs = Vec::new();
    for k in 0..launch.robots as u32 {
        let s = ipc::held(&ports.node, &names, k).map_err(PortsError::from)?;
        if let Ok(sub) = s.subscriber_builder().create() {
            subs.push((k, sub));
        }
    }
    let mut held = BTreeMap::new();
    let wait = Instant::now();
    let limit = if hosts.is_some() { HOST_ECHOES } else { ECHOES };
    while wait.elapsed() < limit && held.len() < launch.robots {
        if let Some(h) = hosts.as_mut() {
            h.supervise();
        }
        for (k, sub) in &subs {
            while let Ok(Some(a)) = sub.receive() {
                if a.robot == *k && a.validate().is_ok() && held.insert(*k, *a).is_none() {
                    // Published again: the same assignment is no news to
                    // its agent, and whoever subscribes later learns it (a
                    // host's new bridge keeps only the graph neighbours of
                    // a remote robot's command).
                    ports.assign(&a);
                }
            }
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let formation = Formation::from_held(&held, arena)
        .ok_or_else(|| AttachError::NoFormation(launch.swarm.clone()))?;
    let mut alive = vec![false; launch.robots];
    for k in held.keys() {
        alive[*k as usize] = true;
    }
    Ok(HeldFormation {
        ports,
        first,
        formation,
        alive,
        launch,
        hosts,
    })
}
