//! Beyond one host, end to end on loopback: `coordinator run --remote`
//! puts some agents in a second iceoryx2 domain (a second "host") reached
//! through two `bridge` processes talking Zenoh over 127.0.0.1. The swarm
//! still forms; it survives the bridge being killed, the link being cut,
//! and a remote agent being killed; and the remote agents never touch the
//! first domain's shared memory.

use e2e::{
    Run, Snapshots, assert_formed, assert_reformed_without, assert_success, faults, letter_a,
    serial, signal, swarm_process, wait_until,
};
use iceoryx2::node::NodeView;
use iceoryx2::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};
use swarm_msgs::ipc::{self, Svc};

const REMOTE: [usize; 3] = [1, 4, 5];

/// How long a run may take.
const RUN_LIMIT: Duration = Duration::from_secs(90);

/// Starts a 7-robot letter "a" with robots 1, 4, 5 on the second host.
/// Seed 3 forms in about 3 s of simulated time, seed 2 in about 6 s (time
/// for a fault to land while the robots move).
fn start(swarm: &str, mode: &str, seed: &str, extra: &[&str]) -> Run {
    let sketch = letter_a();
    let mut args = vec!["run", "--sketch", &sketch, "--robots", "7", "--seed", seed];
    args.extend(["--mode", mode, "--swarm", swarm, "--remote", "1,4,5"]);
    args.extend_from_slice(extra);
    Run::start(swarm, &args)
}

/// Waits until every remote agent echoes an assignment back across the
/// link (seen in the first domain): the formation is under way.
fn wait_moving(run: &Run) {
    let names = swarm_msgs::Names::new(run.swarm()).unwrap();
    let node = ipc::create_node(&format!("{}-tool-e2e", run.swarm()), None).unwrap();
    let held: Vec<_> = REMOTE
        .iter()
        .map(|&k| {
            ipc::held(&node, &names, k as u32)
                .unwrap()
                .subscriber_builder()
                .create()
                .unwrap()
        })
        .collect();
    let mut echoed = [false; REMOTE.len()];
    let up = wait_until(Duration::from_secs(30), || {
        for (seen, sub) in echoed.iter_mut().zip(&held) {
            while let Ok(Some(a)) = sub.receive() {
                *seen |= a.epoch >= 1;
            }
        }
        echoed.iter().all(|&e| e)
    });
    assert!(up, "the remote agents never echoed an assignment");
    assert!(bridge(run, "a").is_some() && bridge(run, "b").is_some());
}

/// Pid of the run's bridge on `side`.
fn bridge(run: &Run, side: &str) -> Option<u32> {
    e2e::processes_matching(&format!("--swarm {} --side {side}", run.swarm()))
        .into_iter()
        .find(|&pid| {
            std::fs::read_to_string(format!("/proc/{pid}/comm")).is_ok_and(|c| c.trim() == "bridge")
        })
}

/// The names of the live nodes of `swarm` in the first (default) domain.
fn nodes_in_first_domain(swarm: &str) -> Vec<String> {
    let mut names = Vec::new();
    let _ = Node::<Svc>::list(&ipc::config(None), |state| {
        if let NodeState::Alive(view) = &state
            && let Some(d) = view.details()
            && d.name().as_str().starts_with(swarm)
        {
            names.push(d.name().as_str().to_string());
        }
        CallbackProgression::Continue
    });
    names
}

/// Files of `pid` (memory maps and open descriptors) that belong to the
/// first domain: /dev/shm files with its prefix, or anything under its
/// root directory.
fn first_domain_files(pid: u32) -> (Vec<String>, usize) {
    let first = format!("/dev/shm/{}", ipc::domain_prefix(None));
    let mut paths: Vec<String> = std::fs::read_to_string(format!("/proc/{pid}/maps"))
        .unwrap_or_default()
        .lines()
        .filter_map(|l| l.split_whitespace().nth(5).map(str::to_string))
        .collect();
    if let Ok(fds) = std::fs::read_dir(format!("/proc/{pid}/fd")) {
        for fd in fds.flatten() {
            if let Ok(target) = std::fs::read_link(fd.path()) {
                paths.push(target.display().to_string());
            }
        }
    }
    let shm = paths.iter().filter(|p| p.starts_with("/dev/shm/")).count();
    let foreign = paths
        .into_iter()
        .filter(|p| p.starts_with(&first) || p.starts_with(ipc::ROOT))
        .collect();
    (foreign, shm)
}

#[test]
fn letter_a_with_three_agents_on_a_second_host_converges_isolated() {
    let _g = serial();
    let swarm = "bridge7";
    let run = start(swarm, "lockstep", "3", &[]);
    // Watch the first domain and the remote agents' files while it runs.
    let done = AtomicBool::new(false);
    let (seen, leaks, shm_seen) = std::thread::scope(|s| {
        let watcher = s.spawn(|| {
            let mut seen = std::collections::BTreeSet::new();
            let mut leaks = Vec::new();
            let mut shm_seen = 0;
            let start = Instant::now();
            while !done.load(Ordering::Relaxed) && start.elapsed() < Duration::from_secs(90) {
                seen.extend(nodes_in_first_domain(swarm));
                for k in REMOTE {
                    if let Some(pid) = swarm_process("agent", swarm, Some(k)) {
                        let (foreign, shm) = first_domain_files(pid);
                        leaks.extend(foreign);
                        shm_seen = shm_seen.max(shm);
                    }
                }
                std::thread::sleep(Duration::from_millis(100));
            }
            (seen, leaks, shm_seen)
        });
        let finished = run.finish(RUN_LIMIT);
        done.store(true, Ordering::Relaxed);
        let w = watcher.join().unwrap();
        let (r, out) = finished;
        assert_success(&out);
        assert_formed(&r);
        assert_eq!(r["targets"], 7);
        w
    });
    for k in REMOTE {
        let node = format!("{swarm}-agent-{k}");
        assert!(
            !seen.contains(&node),
            "remote agent {k} has a node in the first domain: {seen:?}"
        );
    }
    for k in [0, 2, 3, 6] {
        assert!(
            seen.contains(&format!("{swarm}-agent-{k}")),
            "local agent {k} never seen in the first domain (the watch is blind): {seen:?}"
        );
    }
    assert!(
        seen.iter()
            .any(|n| n.starts_with(&format!("{swarm}-tool-bridge-a"))),
        "no side-A bridge node seen: {seen:?}"
    );
    assert!(
        leaks.is_empty(),
        "remote agents opened first-domain files: {leaks:?}"
    );
    assert!(
        shm_seen > 0,
        "no shared memory seen in the remote agents at all"
    );
}

/// Kills one side's bridge (SIGKILL) while the robots move: the
/// coordinator starts it again and the swarm still forms, losing no agent.
fn bridge_killed_mid_run(side: &str) {
    let _g = serial();
    let run = start(
        &format!("bridgekill{side}"),
        "realtime",
        "2",
        &["--max-sim-time", "60"],
    );
    wait_moving(&run);
    let pid = bridge(&run, side).expect("the bridge runs");
    signal(pid, libc::SIGKILL);
    assert!(
        wait_until(Duration::from_secs(10), || bridge(&run, side)
            .is_some_and(|p| p != pid)),
        "bridge {side} was not started again"
    );
    let (r, out) = run.finish(RUN_LIMIT);
    assert_success(&out);
    assert_formed(&r);
    assert_eq!(r["targets"], 7);
    assert!(
        faults(&r, &format!("bridge-{side}"))
            .iter()
            .any(|f| f["respawned"] == true),
        "{r:#}"
    );
    assert!(faults(&r, "agent").is_empty(), "an agent died: {r:#}");
}

#[test]
fn bridge_b_killed_mid_run_is_started_again_and_the_swarm_converges() {
    bridge_killed_mid_run("b");
}

#[test]
fn bridge_a_killed_mid_run_is_started_again_and_the_swarm_converges() {
    bridge_killed_mid_run("a");
}

#[test]
fn link_cut_for_three_seconds_the_robots_halt_and_the_formation_resumes() {
    let _g = serial();
    let run = start("bridgecut", "realtime", "2", &["--max-sim-time", "60"]);
    wait_moving(&run);
    let mut watch = Snapshots::open(run.swarm(), Duration::from_secs(10));
    let pid = bridge(&run, "a").expect("bridge A runs");
    let cut = Instant::now();
    signal(pid, libc::SIGSTOP);
    // The remote robots' commands stop crossing: within the sim's 0.5 s
    // command timeout (plus a margin) each of them halts, v = w = 0 ...
    let remote_halted = |s: &e2e::watch::Snapshot| {
        REMOTE.iter().all(|&k| {
            let p = &s.poses[k];
            p.flags & swarm_msgs::Pose::FLAG_HALTED != 0 && p.v == 0.0 && p.w == 0.0
        })
    };
    let halted = watch
        .wait_for(Duration::from_millis(1500), remote_halted)
        .unwrap_or_else(|| {
            panic!(
                "the remote robots did not halt within 1.5 s of the cut: {:?}",
                watch.newest().map(|s| s.status)
            )
        });
    assert!(
        halted.status.halted >= REMOTE.len() as u32,
        "{:?}",
        halted.status
    );
    // ... and stays where it stopped while the sim goes on stepping (one
    // second of realtime steps); the local robots are not halted.
    let still = watch
        .wait_for(Duration::from_millis(1500), |s| {
            s.status.step >= halted.status.step + 30
        })
        .expect("the sim stopped stepping during the cut");
    assert!(
        remote_halted(&still),
        "a remote robot moved again during the cut"
    );
    for k in REMOTE {
        assert_eq!(
            still.moved_from(&halted, k),
            0.0,
            "robot {k} moved during the cut"
        );
    }
    for k in [0, 2, 3, 6] {
        assert_eq!(
            still.poses[k].flags & swarm_msgs::Pose::FLAG_HALTED,
            0,
            "local robot {k} halted"
        );
    }
    drop(watch);
    std::thread::sleep(Duration::from_secs(3).saturating_sub(cut.elapsed()));
    signal(pid, libc::SIGCONT);
    let (r, out) = run.finish(RUN_LIMIT);
    assert_success(&out);
    assert_formed(&r);
    assert_eq!(r["targets"], 7);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("heard again after"),
        "the link never came back: {stderr}"
    );
    assert!(faults(&r, "agent").is_empty(), "an agent died: {r:#}");
}

#[test]
fn remote_agent_killed_the_survivors_reform() {
    let _g = serial();
    let run = start("bridgeagent", "realtime", "2", &["--max-sim-time", "60"]);
    wait_moving(&run);
    run.kill_agent(4);
    let (r, out) = run.finish(RUN_LIMIT);
    assert_success(&out);
    assert_reformed_without(&r, 4);
}

/// What crosses for a remote robot is its sensor sample, and that carries
/// exactly the poses its agent asks for: in the second domain, each
/// remote robot's samples hold the poses of its assignment's neighbours
/// (no other), which the sim put in because the agent's commands, which
/// crossed the other way with their neighbour lists intact, asked for them.
#[test]
fn a_remote_robots_commands_ask_across_the_link_for_the_poses_its_samples_carry() {
    let _g = serial();
    let run = start("bridgenb", "realtime", "2", &["--max-sim-time", "60"]);
    wait_moving(&run);
    let swarm = run.swarm().to_string();
    let names = swarm_msgs::Names::new(&swarm).unwrap();
    let domain_b = format!("{swarm}-b");
    let node_a = ipc::create_node(&format!("{swarm}-tool-e2e"), None).unwrap();
    let node_b = ipc::create_node(&format!("{swarm}-tool-e2e"), Some(&domain_b)).unwrap();
    struct Watch {
        held: iceoryx2::port::subscriber::Subscriber<Svc, swarm_msgs::Assignment, ()>,
        cmd: iceoryx2::port::subscriber::Subscriber<Svc, swarm_msgs::Command, ()>,
        sensor: iceoryx2::port::subscriber::Subscriber<Svc, swarm_msgs::Sensor, ()>,
        assignment: Option<swarm_msgs::Assignment>,
        /// The neighbours asked for by a command of the assignment's epoch.
        asked: Option<Vec<u32>>,
        /// The neighbours carried by the newest sample of the second domain.
        carried: Option<Vec<u32>>,
    }
    let mut watches: Vec<Watch> = REMOTE
        .iter()
        .map(|&k| {
            let k = k as u32;
            Watch {
                held: (ipc::held(&node_a, &names, k).unwrap().subscriber_builder())
                    .create()
                    .unwrap(),
                cmd: (ipc::command(&node_a, &names, k)
                    .unwrap()
                    .subscriber_builder())
                .create()
                .unwrap(),
                sensor: (ipc::sensor(&node_b, &names, k)
                    .unwrap()
                    .subscriber_builder())
                .create()
                .unwrap(),
                assignment: None,
                asked: None,
                carried: None,
            }
        })
        .collect();
    let wanted = |w: &Watch| -> Option<Vec<u32>> {
        Some(w.assignment?.neighbours().iter().map(|n| n.robot).collect())
    };
    let agreed = wait_until(Duration::from_secs(20), || {
        for w in &mut watches {
            while let Ok(Some(a)) = w.held.receive() {
                if w.assignment.is_none_or(|h| h.epoch != a.epoch) {
                    (w.asked, w.carried) = (None, None);
                }
                w.assignment = Some(*a);
            }
            while let Ok(Some(c)) = w.cmd.receive() {
                if w.assignment.is_some_and(|a| a.epoch == c.epoch) {
                    w.asked = Some(c.neighbours().to_vec());
                }
            }
            while let Ok(Some(s)) = w.sensor.receive() {
                w.carried = Some(s.neighbours().iter().map(|p| p.robot).collect());
            }
        }
        watches.iter().all(|w| {
            let want = wanted(w);
            want.as_ref().is_some_and(|n| !n.is_empty()) && w.asked == want && w.carried == want
        })
    });
    let seen: Vec<_> = watches
        .iter()
        .map(|w| (wanted(w), w.asked.clone(), w.carried.clone()))
        .collect();
    drop(watches);
    drop((node_a, node_b));
    assert!(
        agreed,
        "(neighbours, asked across, carried across) per remote robot: {seen:?}"
    );
    let (r, out) = run.finish(RUN_LIMIT);
    assert_success(&out);
    assert_formed(&r);
}
