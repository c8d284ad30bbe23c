//! Proof of decentralisation: while a swarm runs, every one of its
//! services (each robot's and the sim's) has exactly the processes the
//! README's table allows attached, and each in the role it allows: robot
//! K's pose goes from the sim to agent K and K's graph neighbours' agents
//! only; the whole swarm (`sim/snapshot`) reaches the coordinator only; no
//! agent listens to another robot's proximity, tick, command or
//! assignment.

use e2e::{Run, assert_success, assignment, coordinator, letter_a};
use iceoryx2::identifiers::UniqueNodeId;
use iceoryx2::node::NodeView;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::PortFactory;
use serde_json::Value;
use std::collections::{BTreeMap, BTreeSet};
use std::time::{Duration, Instant};
use swarm_msgs::Names;
use swarm_msgs::ipc::{self, Svc};

const ROBOTS: u64 = 9;

type Set = BTreeSet<String>;

/// Who may be attached to one service, and in which role: `senders`
/// publish (or notify), `receivers` subscribe (or listen). `attached` is
/// both: the exact set of nodes `coordinator inspect` must list.
#[derive(Debug, Default)]
struct Allowed {
    senders: Set,
    receivers: Set,
}

impl Allowed {
    fn new(senders: &[String], receivers: &[String]) -> Self {
        Self {
            senders: senders.iter().cloned().collect(),
            receivers: receivers.iter().cloned().collect(),
        }
    }

    fn attached(&self) -> Set {
        self.senders.union(&self.receivers).cloned().collect()
    }
}

/// Every service of the swarm and who may be on it; `neighbours[K]` are
/// robot K's graph neighbours.
fn expected(swarm: &str, neighbours: &BTreeMap<u64, Set>) -> BTreeMap<String, Allowed> {
    let names = Names::new(swarm).unwrap();
    let (sim, coordinator) = (names.sim_node(), names.coordinator_node());
    let agent = |k: u64| names.agent_node(k as u32);
    let agents: Vec<String> = (0..ROBOTS).map(agent).collect();
    let mut all = BTreeMap::new();
    for k in 0..ROBOTS {
        let r = k as u32;
        let me = agent(k);
        let mut pose_readers: Vec<String> = vec![me.clone()];
        pose_readers.extend(neighbours.get(&k).into_iter().flatten().cloned());
        let own = || Allowed::new(std::slice::from_ref(&sim), std::slice::from_ref(&me));
        all.insert(
            names.pose(r),
            Allowed::new(std::slice::from_ref(&sim), &pose_readers),
        );
        all.insert(names.proximity(r), own());
        all.insert(names.tick(r), own());
        all.insert(
            names.command(r),
            Allowed::new(std::slice::from_ref(&me), std::slice::from_ref(&sim)),
        );
        all.insert(
            names.assignment(r),
            Allowed::new(
                std::slice::from_ref(&coordinator),
                std::slice::from_ref(&me),
            ),
        );
        // Read only by a later coordinator (`attach`): nobody in a run.
        all.insert(names.held(r), Allowed::new(std::slice::from_ref(&me), &[]));
    }
    // Every agent notifies "my command is out"; only the sim listens.
    all.insert(
        names.command_ready(),
        Allowed::new(&agents, std::slice::from_ref(&sim)),
    );
    for service in [names.snapshot(), names.stepped()] {
        all.insert(
            service,
            Allowed::new(
                std::slice::from_ref(&sim),
                std::slice::from_ref(&coordinator),
            ),
        );
    }
    // The motion of a travelling shape (docs/path.md): every agent
    // listens from its start; the coordinator publishes only in a run
    // with --path, so nobody in this one.
    all.insert(names.motion(), Allowed::new(&[], &agents));
    // Which step the coordinator took off its snapshot queue, so that a
    // lockstep sim does not run past what it can read (docs/protocol.md).
    all.insert(
        names.taken(),
        Allowed::new(
            std::slice::from_ref(&coordinator),
            std::slice::from_ref(&sim),
        ),
    );
    all.insert(
        names.sim_control(),
        Allowed::new(
            std::slice::from_ref(&coordinator),
            std::slice::from_ref(&sim),
        ),
    );
    all
}

/// `coordinator inspect --swarm SWARM --json`, once the agents have made
/// their subscriptions (two looks 200 ms apart agree and some pose has a
/// neighbour on it): service name -> attached node names.
fn inspect_settled(swarm: &str) -> BTreeMap<String, Set> {
    let start = Instant::now();
    let mut previous = Value::Null;
    loop {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "the swarm never formed its graph"
        );
        let out = coordinator(
            &["inspect", "--swarm", swarm, "--json"],
            Duration::from_secs(30),
        );
        assert_success(&out);
        let services: Value = serde_json::from_slice(&out.stdout).unwrap();
        let subscribed = services.as_array().unwrap().iter().any(|s| {
            s["service"].as_str().unwrap().ends_with("/pose")
                && s["nodes"].as_array().unwrap().len() > 2
        });
        if subscribed && services == previous {
            return services
                .as_array()
                .unwrap()
                .iter()
                .map(|s| {
                    assert_eq!(s["dead_nodes"], 0, "{s}");
                    let nodes = s["nodes"]
                        .as_array()
                        .unwrap()
                        .iter()
                        .map(|n| n.as_str().unwrap().to_string())
                        .collect();
                    (s["service"].as_str().unwrap().to_string(), nodes)
                })
                .collect();
        }
        previous = services;
        std::thread::sleep(Duration::from_millis(200));
    }
}

/// The node names of every live node, by id.
fn node_names() -> BTreeMap<UniqueNodeId, String> {
    let mut names = BTreeMap::new();
    let _ = Node::<Svc>::list(&ipc::config(None), |state| {
        if let NodeState::Alive(view) = &state
            && let Some(d) = view.details()
        {
            names.insert(*view.id(), d.name().as_str().to_string());
        }
        CallbackProgression::Continue
    });
    names
}

/// Who sends and who receives on each service of the swarm (the ports
/// themselves, from each service's dynamic configuration), looked at
/// through a tool node that opens every service it expects (it creates
/// no port).
fn roles(swarm: &str) -> BTreeMap<String, (Set, Set)> {
    let names = Names::new(swarm).unwrap();
    let node = ipc::create_node(&format!("{swarm}-tool-e2e-roles"), None).unwrap();
    let by_id = node_names();
    let name = |id: &UniqueNodeId| {
        by_id
            .get(id)
            .cloned()
            .unwrap_or_else(|| format!("unknown node {id:?}"))
    };
    let mut out = BTreeMap::new();
    let mut put = |service: String, senders: Vec<_>, receivers: Vec<_>| {
        let set = |ids: Vec<UniqueNodeId>| ids.iter().map(&name).collect::<Set>();
        out.insert(service, (set(senders), set(receivers)));
    };
    macro_rules! pubsub {
        ($service:expr, $name:expr) => {{
            let f = $service.expect("the service opens");
            let (mut s, mut r) = (Vec::new(), Vec::new());
            f.dynamic_config().list_publishers(|p| {
                s.push(p.node_id);
                CallbackProgression::Continue
            });
            f.dynamic_config().list_subscribers(|p| {
                r.push(p.node_id);
                CallbackProgression::Continue
            });
            put($name, s, r);
        }};
    }
    macro_rules! event {
        ($service:expr, $name:expr) => {{
            let f = $service.expect("the service opens");
            let (mut s, mut r) = (Vec::new(), Vec::new());
            f.dynamic_config().list_notifiers(|p| {
                s.push(p.node_id);
                CallbackProgression::Continue
            });
            f.dynamic_config().list_listeners(|p| {
                r.push(p.node_id);
                CallbackProgression::Continue
            });
            put($name, s, r);
        }};
    }
    for k in 0..ROBOTS as u32 {
        pubsub!(ipc::pose(&node, &names, k), names.pose(k));
        pubsub!(ipc::proximity(&node, &names, k), names.proximity(k));
        pubsub!(ipc::command(&node, &names, k), names.command(k));
        pubsub!(ipc::assignment(&node, &names, k), names.assignment(k));
        pubsub!(ipc::held(&node, &names, k), names.held(k));
        event!(ipc::tick(&node, &names, k), names.tick(k));
    }
    pubsub!(ipc::snapshot(&node, &names), names.snapshot());
    pubsub!(ipc::sim_control(&node, &names), names.sim_control());
    pubsub!(ipc::taken(&node, &names), names.taken());
    pubsub!(ipc::motion(&node, &names), names.motion());
    event!(ipc::command_ready(&node, &names), names.command_ready());
    event!(ipc::stepped(&node, &names), names.stepped());
    out
}

#[test]
fn every_service_has_exactly_the_processes_allowed_on_it() {
    let swarm = "decentral";
    let sketch = letter_a();
    let n = ROBOTS.to_string();
    let mut args = vec!["run", "--sketch", &sketch, "--robots", &n];
    args.extend(["--mode", "realtime", "--max-sim-time", "60"]);
    args.extend(["--swarm", swarm]);
    let run = Run::start(swarm, &args);
    let attached = inspect_settled(swarm);
    // Both looks at the running swarm, before it may end: the ports; a
    // look at the report later maps the graph onto the robots.
    let nodes_then = node_names();
    let ports = roles(swarm);
    let (r, out) = run.finish(Duration::from_secs(120));
    assert_success(&out);

    // Robot adjacency from the report: edges over targets, mapped to robots.
    let names = Names::new(swarm).unwrap();
    let robot_of = assignment(&r);
    let mut neighbours: BTreeMap<u64, Set> = BTreeMap::new();
    for e in r["edges"].as_array().unwrap() {
        let (i, j) = (
            e[0].as_f64().unwrap() as usize,
            e[1].as_f64().unwrap() as usize,
        );
        let (a, b) = (robot_of[i], robot_of[j]);
        neighbours
            .entry(a)
            .or_default()
            .insert(names.agent_node(b as u32));
        neighbours
            .entry(b)
            .or_default()
            .insert(names.agent_node(a as u32));
    }
    assert!(
        neighbours.len() >= 3,
        "the graph has fewer than 3 robots: {r:#}"
    );
    let want = expected(swarm, &neighbours);

    // Every service of the swarm, no more, no fewer.
    assert_eq!(
        attached.keys().collect::<Vec<_>>(),
        want.keys().collect::<Vec<_>>(),
        "the swarm's services are not the expected ones"
    );
    // Each with exactly the nodes allowed on it (the tool node of `roles`
    // came later and is not in `attached`).
    for (service, allowed) in &want {
        assert_eq!(
            attached[service],
            allowed.attached(),
            "{service}: attached nodes differ from those allowed"
        );
    }
    // And each in its role: who sends, who receives.
    assert_eq!(
        ports.keys().collect::<Vec<_>>(),
        want.keys().collect::<Vec<_>>()
    );
    for (service, allowed) in &want {
        let (senders, receivers) = &ports[service];
        assert_eq!(
            senders, &allowed.senders,
            "{service}: the wrong processes publish or notify"
        );
        assert_eq!(
            receivers, &allowed.receivers,
            "{service}: the wrong processes subscribe or listen"
        );
    }
    // The check saw real processes: every agent's node was alive.
    for k in 0..ROBOTS as u32 {
        assert!(
            nodes_then.values().any(|n| *n == names.agent_node(k)),
            "agent {k} was not seen"
        );
    }
}
