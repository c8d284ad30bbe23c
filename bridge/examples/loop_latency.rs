//! The sensor-to-command loop of one agent on this host and one behind the
//! bridge, measured the way the lockstep sim sees it: publish the robot's
//! sensor sample and the swarm's tick, wait for its command for that step,
//! repeat.
//!
//! ```sh
//! cargo build --release --workspace --bins --examples
//! target/release/examples/loop_latency [STEPS]      # default 3000
//! ```
//!
//! This program plays the sim (node `<swarm>-sim`) for robot 0, whose
//! agent runs in this host's domain, and for robot 1, whose agent runs in
//! a second domain reached through `bridge --side a` and `bridge --side b`
//! over Zenoh on 127.0.0.1. It prints p50, p99 and max per robot.
//!
//! Across network namespaces (or machines' worth of network stack), run it
//! inside namespace A with side B and the remote agent in namespace B:
//!
//! ```sh
//! coordinator keys init /tmp/k
//! LOOP_LATENCY_NETNS_B=NS-B LOOP_LATENCY_ENDPOINT=tls/192.0.2.1:7447 \
//!   LOOP_LATENCY_KEYS=/tmp/k ip netns exec NS-A target/release/examples/loop_latency
//! ```
//!
//! Side A listens on the endpoint with `--keys /tmp/k/coordinator`, side B
//! connects from namespace B with `--keys /tmp/k/host` (mutual TLS).

use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use std::path::PathBuf;
use std::process::{Child, Command as Process, Stdio};
use std::time::{Duration, Instant};
use swarm_msgs::ipc::{self, Svc};
use swarm_msgs::{Command, Names, Pose, Proximity, Sensor};

/// The sim's ports for one robot.
struct Robot {
    id: u32,
    sensor: Publisher<Svc, Sensor, ()>,
    command: Subscriber<Svc, Command, ()>,
}

fn bin(name: &str) -> PathBuf {
    let dir = std::env::var_os("SKETCHSWARM_BIN_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            let exe = std::env::current_exe().expect("own path");
            // target/<profile>/examples/loop_latency -> target/<profile>
            exe.parent()
                .and_then(|p| p.parent())
                .expect("in target/")
                .to_path_buf()
        });
    let path = dir.join(name);
    assert!(
        path.is_file(),
        "{} is missing: cargo build --release --workspace --bins",
        path.display()
    );
    path
}

fn spawn(name: &str, args: &[String]) -> Child {
    spawn_in(None, name, args)
}

/// `name args`, inside network namespace `netns` when given.
fn spawn_in(netns: Option<&str>, name: &str, args: &[String]) -> Child {
    let mut cmd = match netns {
        Some(ns) => {
            let mut c = Process::new("ip");
            c.args(["netns", "exec", ns]).arg(bin(name));
            c
        }
        None => Process::new(bin(name)),
    };
    cmd.args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .spawn()
        .unwrap_or_else(|e| panic!("cannot start {name}: {e}"))
}

fn open(node: &Node<Svc>, names: &Names, id: u32) -> Robot {
    Robot {
        id,
        sensor: ipc::sensor(node, names, id)
            .unwrap()
            .publisher_builder()
            .create()
            .unwrap(),
        command: ipc::command(node, names, id)
            .unwrap()
            .subscriber_builder()
            .create()
            .unwrap(),
    }
}

/// One step for one robot: its sensor sample and the swarm's tick out (the
/// tick wakes both agents; the one measured is the one whose sample is
/// new), then wait for the command answering this step. Returns the loop
/// time, None on a 1 s time-out.
fn step(robot: &Robot, tick: &Notifier<Svc>, ready: &Listener<Svc>, step: u64) -> Option<Duration> {
    let pose = Pose {
        step,
        time_s: step as f64 * 0.033,
        robot: robot.id,
        ..Pose::default()
    };
    let reading = Proximity {
        step,
        robot: robot.id,
        ..Proximity::default()
    };
    let sample = Sensor::compose(&pose, &reading, &[], &[]);
    let start = Instant::now();
    robot.sensor.send_copy(sample).ok()?;
    tick.notify().ok()?;
    while start.elapsed() < Duration::from_secs(1) {
        let _ = ready.timed_wait(|_| {}, Duration::from_millis(20));
        while let Ok(Some(c)) = robot.command.receive() {
            if c.step == step {
                return Some(start.elapsed());
            }
        }
    }
    None
}

fn measure(robot: &Robot, tick: &Notifier<Svc>, ready: &Listener<Svc>, steps: u64) -> Vec<f64> {
    // Until the agent answers at all (the bridge connects, the agent starts).
    let mut s = 0;
    let deadline = Instant::now() + Duration::from_secs(30);
    while step(robot, tick, ready, s).is_none() {
        s += 1;
        assert!(
            Instant::now() < deadline,
            "robot {} never answered",
            robot.id
        );
    }
    for _ in 0..200 {
        s += 1;
        step(robot, tick, ready, s);
    }
    let mut out = Vec::new();
    for _ in 0..steps {
        s += 1;
        if let Some(d) = step(robot, tick, ready, s) {
            out.push(d.as_secs_f64() * 1e6);
        }
    }
    out.sort_by(f64::total_cmp);
    out
}

fn pct(sorted: &[f64], p: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * p / 100.0).round() as usize]
}

fn main() {
    let steps: u64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(3000);
    let swarm = format!("lat{}", std::process::id());
    let names = Names::new(&swarm).unwrap();
    let node = ipc::create_node(&names.sim_node(), None).unwrap();
    let ready = ipc::command_ready(&node, &names)
        .unwrap()
        .listener_builder()
        .create()
        .unwrap();
    let tick = ipc::tick(&node, &names)
        .unwrap()
        .notifier_builder()
        .create()
        .unwrap();
    let local = open(&node, &names, 0);
    let remote = open(&node, &names, 1);
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .unwrap()
        .port();
    let env = |k: &str| std::env::var(k).ok().filter(|v| !v.is_empty());
    let netns_b = env("LOOP_LATENCY_NETNS_B");
    let keys = env("LOOP_LATENCY_KEYS");
    let endpoint = env("LOOP_LATENCY_ENDPOINT").unwrap_or(format!("tcp/127.0.0.1:{port}"));
    let keys_of = |side: &str| -> Vec<String> {
        keys.as_ref()
            .map(|k| vec!["--keys".to_string(), format!("{k}/{side}")])
            .unwrap_or_default()
    };
    let domain_b = format!("{swarm}-b");
    let s = |v: &str| v.to_string();
    let mut children = vec![
        spawn("agent", &[s("--swarm"), swarm.clone(), s("--id"), s("0")]),
        spawn(
            "bridge",
            &[
                s("--swarm"),
                swarm.clone(),
                s("--side"),
                s("a"),
                s("--remote"),
                s("1"),
                s("--listen"),
                endpoint.clone(),
            ]
            .into_iter()
            .chain(keys_of("coordinator"))
            .collect::<Vec<_>>(),
        ),
        spawn_in(
            netns_b.as_deref(),
            "bridge",
            &[
                s("--swarm"),
                swarm.clone(),
                s("--side"),
                s("b"),
                s("--remote"),
                s("1"),
                s("--domain"),
                domain_b.clone(),
                s("--connect"),
                endpoint,
            ]
            .into_iter()
            .chain(keys_of("host"))
            .collect::<Vec<_>>(),
        ),
        spawn_in(
            netns_b.as_deref(),
            "agent",
            &[
                s("--swarm"),
                swarm.clone(),
                s("--id"),
                s("1"),
                s("--domain"),
                domain_b,
            ],
        ),
    ];
    for (label, robot) in [("local agent", &local), ("remote agent", &remote)] {
        let us = measure(robot, &tick, &ready, steps);
        println!(
            "{label} (robot {}): {} loops, p50 {:.0} us, p99 {:.0} us, max {:.0} us",
            robot.id,
            us.len(),
            pct(&us, 50.0),
            pct(&us, 99.0),
            us.last().copied().unwrap_or(0.0)
        );
    }
    for c in &mut children {
        let _ = c.kill();
        let _ = c.wait();
    }
}
