//! The swarms running on this machine, read from iceoryx2's node list: each
//! process of a swarm holds a node named after it (`<swarm>-coordinator`,
//! `<swarm>-sim`, `<swarm>-agent-K`, `<swarm>-tool-...`), and a node knows
//! the pid and start time of its process. `coordinator list` prints them,
//! `coordinator stop` ends one.

use iceoryx2::node::NodeView;
use iceoryx2::prelude::*;
use serde::Serialize;
use std::collections::BTreeMap;
use swarm_msgs::ipc::{Svc, config};

/// What one process of a swarm is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Role {
    Coordinator,
    Sim,
    Agent,
    Tool,
}

/// The role and swarm a node name says (None: not a swarm's node).
fn parse(name: &str) -> Option<(&str, Role)> {
    if let Some(swarm) = name.strip_suffix("-coordinator") {
        return Some((swarm, Role::Coordinator));
    }
    if let Some(swarm) = name.strip_suffix("-sim") {
        return Some((swarm, Role::Sim));
    }
    if let Some((swarm, k)) = name.rsplit_once("-agent-")
        && !k.is_empty()
        && k.bytes().all(|b| b.is_ascii_digit())
    {
        return Some((swarm, Role::Agent));
    }
    if let Some((swarm, _)) = name.split_once("-tool-") {
        return Some((swarm, Role::Tool));
    }
    None
}

/// One swarm as its live nodes show it.
#[derive(Debug, Clone, Default, Serialize)]
pub struct SwarmView {
    pub name: String,
    /// Agent processes alive.
    pub robots: usize,
    pub coordinator_pid: Option<u32>,
    pub sim_pid: Option<u32>,
    pub agent_pids: Vec<u32>,
    /// Tools attached (bridges, inspectors, test tools).
    pub tools: usize,
    /// `running`, `no coordinator` (the agents hold the formation: `attach`
    /// takes it over), `no sim`, or `agents only`.
    pub state: String,
    /// Seconds since its oldest process started.
    pub uptime_s: f64,
}

/// Why the swarms could not be listed.
#[derive(Debug, thiserror::Error)]
#[error(
    "cannot list the iceoryx2 nodes: {0}. Check that {root} is readable",
    root = swarm_msgs::ipc::ROOT
)]
pub struct ListError(String);

/// Every swarm with a live process on this machine (the default domain),
/// by name.
pub fn list() -> Result<Vec<SwarmView>, ListError> {
    // (the swarm, the age of its oldest process in seconds)
    let mut swarms: BTreeMap<String, (SwarmView, f64)> = BTreeMap::new();
    Node::<Svc>::list(&config(None), |state| {
        let NodeState::Alive(view) = &state else {
            return CallbackProgression::Continue;
        };
        let Some(details) = view.details() else {
            return CallbackProgression::Continue;
        };
        let Some((swarm, role)) = parse(details.name().as_str()) else {
            return CallbackProgression::Continue;
        };
        let pid = view.id().pid::<Svc>().ok().map(|p| p.value() as u32);
        let age = (view.id().creation_time::<Svc>().ok())
            .and_then(|t| t.elapsed().ok())
            .map_or(0.0, |d| d.as_secs_f64());
        let (s, oldest) = swarms
            .entry(swarm.to_string())
            .or_insert_with(|| (SwarmView::default(), 0.0));
        *oldest = oldest.max(age);
        match role {
            Role::Coordinator => s.coordinator_pid = pid,
            Role::Sim => s.sim_pid = pid,
            Role::Agent => {
                s.robots += 1;
                s.agent_pids.extend(pid);
            }
            Role::Tool => s.tools += 1,
        }
        CallbackProgression::Continue
    })
    .map_err(|e| ListError(format!("{e:?}")))?;
    Ok(swarms
        .into_iter()
        .filter(|(_, (s, _))| s.coordinator_pid.is_some() || s.sim_pid.is_some() || s.robots > 0)
        .map(|(name, (mut s, oldest))| {
            s.name = name;
            s.agent_pids.sort_unstable();
            s.uptime_s = oldest;
            s.state = match (s.coordinator_pid, s.sim_pid) {
                (Some(_), Some(_)) => "running",
                (None, Some(_)) => "no coordinator",
                (Some(_), None) => "no sim",
                (None, None) => "agents only",
            }
            .into();
            s
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn node_names_say_their_swarm_and_role() {
        assert_eq!(
            parse("run12-coordinator"),
            Some(("run12", Role::Coordinator))
        );
        assert_eq!(parse("my-swarm-sim"), Some(("my-swarm", Role::Sim)));
        assert_eq!(parse("a-b-agent-17"), Some(("a-b", Role::Agent)));
        assert_eq!(parse("s-tool-bridge-a-out"), Some(("s", Role::Tool)));
        assert_eq!(parse("s-agent-x"), None);
        assert_eq!(parse("unrelated"), None);
    }
}
