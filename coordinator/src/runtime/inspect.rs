//! `coordinator inspect`: which iceoryx2 nodes are attached to which service
//! of a swarm. It is how a user (and the decentralisation test) checks that
//! an agent sees only its own and its neighbours' services.

use iceoryx2::node::NodeView;
use iceoryx2::prelude::*;
use serde::Serialize;
use swarm_msgs::Names;
use swarm_msgs::ipc::{Svc, config};
use swarm_msgs::names::PREFIX;

/// One service and the nodes attached to it.
#[derive(Debug, Clone, Serialize)]
pub struct ServiceNodes {
    pub service: String,
    pub pattern: String,
    /// Names of the live nodes attached.
    pub nodes: Vec<String>,
    /// How many attached nodes are dead (crashed, not yet cleaned up).
    pub dead_nodes: usize,
}

/// Why a swarm could not be inspected.
#[derive(Debug, thiserror::Error)]
#[error("cannot list the iceoryx2 services: {0}. Check that /dev/shm is readable")]
pub struct InspectError(String);

/// Every service of `swarm` with its attached nodes, sorted by name.
pub fn inspect(names: &Names, domain: Option<&str>) -> Result<Vec<ServiceNodes>, InspectError> {
    let prefix = format!("{PREFIX}/{}/", names.swarm());
    let mut out = Vec::new();
    <Svc as iceoryx2::service::Service>::list(&config(domain), |details| {
        let name = details.static_details.name().as_str().to_string();
        if !name.starts_with(&prefix) {
            return CallbackProgression::Continue;
        }
        let mut nodes = Vec::new();
        let mut dead_nodes = 0;
        if let Some(dynamic) = &details.dynamic_details {
            for state in &dynamic.nodes {
                match state {
                    NodeState::Alive(view) => {
                        if let Some(d) = view.details() {
                            nodes.push(d.name().as_str().to_string());
                        }
                    }
                    NodeState::Dead(_) => dead_nodes += 1,
                    _ => {}
                }
            }
        }
        nodes.sort();
        nodes.dedup();
        out.push(ServiceNodes {
            service: name,
            pattern: format!("{:?}", details.static_details.messaging_pattern()),
            nodes,
            dead_nodes,
        });
        CallbackProgression::Continue
    })
    .map_err(|e| InspectError(format!("{e:?}")))?;
    out.sort_by(|a, b| a.service.cmp(&b.service));
    Ok(out)
}
