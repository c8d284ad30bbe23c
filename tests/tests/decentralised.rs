//! Proof of decentralisation: while a swarm runs, every one of its
//! services (each robot's and the sim's) has exactly the processes the
//! README's table allows attached, and each in the role it allows: robot
//! K's sensor samples go from the sim to agent K only; the whole swarm
//! (`sim/snapshot`) reaches the coordinator only; no agent opens another
//! robot's sensor, command, assignment or held service. And what flows is
//! as allowed: robot K's samples carry the poses of K's graph neighbours
//! (those of its assignment, the report's graph) and of no other robot,
//! each the pose that robot had at that step.

use e2e::{Run, assert_success, assignment, coordinator, letter_a};
use iceoryx2::identifiers::UniqueNodeId;
use iceoryx2::node::NodeView;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::PortFactory;
use serde_json::Value;
use std::collections::{BTreeMap, BTreeSet};
use std::time::{Duration, Instant};
use swarm_msgs::ipc::{self, Svc};
use swarm_msgs::{Assignment, Names, Pose, Sensor};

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

/// Every service of the swarm and who may be on it. No robot's service
/// depends on the graph: agent K is on its own robot's services and the
/// swarm-wide ones only, whoever its neighbours are.
fn expected(swarm: &str) -> BTreeMap<String, Allowed> {
    let names = Names::new(swarm).unwrap();
    let (sim, coordinator) = (names.sim_node(), names.coordinator_node());
    let agent = |k: u64| names.agent_node(k as u32);
    let agents: Vec<String> = (0..ROBOTS).map(agent).collect();
    let mut all = BTreeMap::new();
    for k in 0..ROBOTS {
        let r = k as u32;
        let me = agent(k);
        // Robot K's pose, proximity reading and neighbours' poses: from
        // the sim, to agent K alone.
        all.insert(
            names.sensor(r),
            Allowed::new(std::slice::from_ref(&sim), std::slice::from_ref(&me)),
        );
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
    // The sim wakes every agent with one tick per step.
    all.insert(
        names.tick(),
        Allowed::new(std::slice::from_ref(&sim), &agents),
    );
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
/// their ports (two looks 200 ms apart agree and every agent is on the
/// swarm's tick): service name -> attached node names.
fn inspect_settled(swarm: &str) -> BTreeMap<String, Set> {
    let tick = Names::new(swarm).unwrap().tick();
    let start = Instant::now();
    let mut previous = Value::Null;
    loop {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "the agents never all listened to the swarm's tick"
        );
        let out = coordinator(
            &["inspect", "--swarm", swarm, "--json"],
            Duration::from_secs(30),
        );
        assert_success(&out);
        let services: Value = serde_json::from_slice(&out.stdout).unwrap();
        let all_listen = services.as_array().unwrap().iter().any(|s| {
            s["service"] == tick.as_str()
                && s["nodes"].as_array().unwrap().len() as u64 == ROBOTS + 1
        });
        if all_listen && services == previous {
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
        pubsub!(ipc::sensor(&node, &names, k), names.sensor(k));
        pubsub!(ipc::command(&node, &names, k), names.command(k));
        pubsub!(ipc::assignment(&node, &names, k), names.assignment(k));
        pubsub!(ipc::held(&node, &names, k), names.held(k));
    }
    event!(ipc::tick(&node, &names), names.tick());
    pubsub!(ipc::snapshot(&node, &names), names.snapshot());
    pubsub!(ipc::sim_control(&node, &names), names.sim_control());
    pubsub!(ipc::taken(&node, &names), names.taken());
    pubsub!(ipc::motion(&node, &names), names.motion());
    event!(ipc::command_ready(&node, &names), names.command_ready());
    event!(ipc::stepped(&node, &names), names.stepped());
    out
}

/// What robot K's sensor samples carried, as an observer saw them.
#[derive(Debug, Default)]
struct Carried {
    /// The neighbours, in order, of the newest assignment the coordinator
    /// sent K, and its epoch.
    assigned: Vec<u32>,
    epoch: u64,
    /// Every robot any assignment seen named as K's neighbour.
    ever_assigned: BTreeSet<u32>,
    /// Samples received, and those (of a formation epoch) that carried
    /// exactly the newest assignment's neighbours, in its order.
    samples: u64,
    exact: u64,
}

/// Subscribes, as a tool node, to every robot's sensor samples and
/// assignments and checks each sample as it comes: it is robot K's, it
/// carries no pose of a robot no assignment made K's neighbour, and each
/// pose it carries is the one that robot's own sample of the same step
/// holds. Returns once every robot's samples carried exactly its
/// assignment's neighbours for a second (or after `limit`).
fn watch_sensors(swarm: &str, limit: Duration) -> BTreeMap<u32, Carried> {
    let names = Names::new(swarm).unwrap();
    let node = ipc::create_node(&format!("{swarm}-tool-e2e-sensors"), None).unwrap();
    let mut sensors: Vec<Subscriber<Svc, Sensor, ()>> = Vec::new();
    let mut assignments: Vec<Subscriber<Svc, Assignment, ()>> = Vec::new();
    for k in 0..ROBOTS as u32 {
        let service = ipc::sensor(&node, &names, k).expect("the sensor service opens");
        sensors.push(
            service
                .subscriber_builder()
                .create()
                .expect("a sensor subscriber"),
        );
        let service = ipc::assignment(&node, &names, k).expect("the assignment service opens");
        assignments.push(
            service
                .subscriber_builder()
                .create()
                .expect("an assignment subscriber"),
        );
    }
    let mut carried: BTreeMap<u32, Carried> = (0..ROBOTS as u32)
        .map(|k| (k, Carried::default()))
        .collect();
    let drain_assignments = |carried: &mut BTreeMap<u32, Carried>| {
        for (k, sub) in assignments.iter().enumerate() {
            while let Ok(Some(a)) = sub.receive() {
                assert_eq!(
                    a.robot, k as u32,
                    "robot {k}'s assignment names {}",
                    a.robot
                );
                let c = carried.get_mut(&(k as u32)).unwrap();
                c.assigned = a.neighbours().iter().map(|n| n.robot).collect();
                c.epoch = a.epoch;
                c.ever_assigned.extend(c.assigned.iter().copied());
            }
        }
    };
    // Each robot's own pose by step, and the poses others' samples carried
    // of it, until its own sample of that step is seen.
    // iceoryx2 hands a late subscriber the history on the publisher's next
    // send: the coordinator's heartbeat, within a second.
    let start = Instant::now();
    while carried.values().any(|c| c.epoch == 0) {
        assert!(
            start.elapsed() < limit,
            "not every robot's assignment came: {carried:?}"
        );
        drain_assignments(&mut carried);
        std::thread::sleep(Duration::from_millis(5));
    }
    let mut own: BTreeMap<(u32, u64), Pose> = BTreeMap::new();
    let mut seen_of: Vec<(u32, Pose)> = Vec::new();
    let mut compared = 0u64;
    let start = Instant::now();
    while start.elapsed() < limit {
        drain_assignments(&mut carried);
        for (k, sub) in sensors.iter().enumerate() {
            let k = k as u32;
            while let Ok(Some(s)) = sub.receive() {
                assert_eq!((s.robot, s.own.robot), (k, k), "robot {k}'s sample: {s:?}");
                let robots: Vec<u32> = s.neighbours().iter().map(|p| p.robot).collect();
                if !robots.iter().all(|j| carried[&k].ever_assigned.contains(j)) {
                    // An assignment sent since the last look: look again.
                    drain_assignments(&mut carried);
                }
                let c = carried.get_mut(&k).unwrap();
                for j in &robots {
                    assert!(
                        c.ever_assigned.contains(j),
                        "robot {k}'s sample of step {} carries robot {j}'s pose, not a neighbour of any of its assignments ({:?}); it carries {robots:?}",
                        s.step,
                        c.ever_assigned
                    );
                }
                c.samples += 1;
                if c.epoch > 0 && robots == c.assigned {
                    c.exact += 1;
                }
                own.insert((k, s.step), s.own);
                seen_of.extend(s.neighbours().iter().map(|p| (k, *p)));
            }
        }
        // A carried pose is the robot's own pose of the same step, copied.
        seen_of.retain(|(k, p)| match own.get(&(p.robot, p.step)) {
            Some(o) => {
                assert_eq!(
                    p, o,
                    "robot {k}'s sample carries robot {}'s pose of step {} other than robot {}'s own",
                    p.robot, p.step, p.robot
                );
                compared += 1;
                false
            }
            None => true,
        });
        if compared >= 100 && carried.values().all(|c| c.exact >= 30) {
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    assert!(
        compared >= 100,
        "only {compared} carried poses could be compared with their robots' own"
    );
    carried
}

#[test]
fn every_service_has_exactly_the_processes_allowed_on_it() {
    let swarm = "decentral";
    let sketch = letter_a();
    let n = ROBOTS.to_string();
    let mut args = vec!["run", "--sketch", &sketch, "--robots", &n];
    // Held for 10 s once formed, so that the samples are still coming
    // when the services have been looked at.
    args.extend(["--mode", "realtime", "--max-sim-time", "60", "--hold", "10"]);
    args.extend(["--swarm", swarm]);
    let run = Run::start(swarm, &args);
    let attached = inspect_settled(swarm);
    // Both looks at the running swarm, before it may end: the ports; a
    // look at the report later maps the graph onto the robots.
    let nodes_then = node_names();
    let ports = roles(swarm);
    // Then what flows on the robots' sensors (this tool's subscribers came
    // after both looks).
    let carried = watch_sensors(swarm, Duration::from_secs(40));
    let (r, out) = run.finish(Duration::from_secs(120));
    assert_success(&out);

    // Robot adjacency from the report: edges over targets, mapped to robots.
    let names = Names::new(swarm).unwrap();
    let robot_of = assignment(&r);
    let mut neighbours: BTreeMap<u32, BTreeSet<u32>> = BTreeMap::new();
    for e in r["edges"].as_array().unwrap() {
        let (i, j) = (
            e[0].as_f64().unwrap() as usize,
            e[1].as_f64().unwrap() as usize,
        );
        let (a, b) = (robot_of[i] as u32, robot_of[j] as u32);
        neighbours.entry(a).or_default().insert(b);
        neighbours.entry(b).or_default().insert(a);
    }
    assert!(
        neighbours.len() >= 3,
        "the graph has fewer than 3 robots: {r:#}"
    );
    // What robot K's samples carried: its assignment's neighbours, which
    // are its neighbours in the report's graph, and nobody else's poses.
    for (k, c) in &carried {
        let graph = neighbours.get(k).cloned().unwrap_or_default();
        assert!(
            c.epoch > 0,
            "robot {k} never got a formation assignment: {c:?}"
        );
        assert_eq!(
            c.assigned.iter().copied().collect::<BTreeSet<u32>>(),
            graph,
            "robot {k}'s assignment names other neighbours than the report's graph"
        );
        assert!(
            c.exact >= 30,
            "robot {k}'s samples did not settle on its neighbours' poses {:?}: {c:?}",
            c.assigned
        );
    }
    let want = expected(swarm);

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
