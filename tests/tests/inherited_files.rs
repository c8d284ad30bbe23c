//! The coordinator's children inherit none of its iceoryx2 files. iceoryx2
//! opens its port tags, node monitors and shared memory without
//! close-on-exec, and `coordinator run` starts the sim and one agent per
//! robot: once, each agent held the coordinator's files too, two per robot
//! of the swarm (N = 1,000 would have been two million descriptors), and a
//! port tag held open by a child keeps the lock that says the port lives.
//! Here every port tag the sim or an agent holds lies in its own node's
//! directory, and an agent's open files do not grow with the swarm.

use e2e::{Run, letter_a, serial, swarm_process, wait_until};
use std::collections::BTreeSet;
use std::path::PathBuf;
use std::time::Duration;

const ROBOTS: usize = 12;

/// The directories of the port tags (`*.port_tag`) process `pid` holds
/// open, and how many descriptors it holds in all.
fn port_tag_dirs(pid: u32) -> (BTreeSet<PathBuf>, usize) {
    let mut dirs = BTreeSet::new();
    let mut open = 0;
    if let Ok(fds) = std::fs::read_dir(format!("/proc/{pid}/fd")) {
        for fd in fds.flatten() {
            open += 1;
            if let Ok(target) = std::fs::read_link(fd.path())
                && target.extension().is_some_and(|e| e == "port_tag")
                && let Some(dir) = target.parent()
            {
                dirs.insert(dir.to_path_buf());
            }
        }
    }
    (dirs, open)
}

#[test]
fn the_sim_and_the_agents_hold_only_their_own_iceoryx2_files() {
    let _g = serial();
    let swarm = format!("inherit{}", std::process::id());
    let a = letter_a();
    let robots = ROBOTS.to_string();
    let run = Run::start(
        "inherited-files",
        &[
            "run",
            "--sketch",
            &a,
            "--robots",
            &robots,
            "--mode",
            "realtime",
            "--max-sim-time",
            "30",
            "--swarm",
            &swarm,
        ],
    );
    // Every process up with its ports open (each holds some port tag).
    let pids = || -> Option<Vec<(String, u32)>> {
        let mut all = vec![("sim".to_string(), swarm_process("sim", &swarm, None)?)];
        for k in 0..ROBOTS {
            all.push((
                format!("agent {k}"),
                swarm_process("agent", &swarm, Some(k))?,
            ));
        }
        all.iter()
            .all(|(_, pid)| !port_tag_dirs(*pid).0.is_empty())
            .then_some(all)
    };
    let mut found = None;
    assert!(
        wait_until(Duration::from_secs(60), || {
            found = pids();
            found.is_some()
        }),
        "the sim and {ROBOTS} agents of {swarm} never all had their ports open"
    );
    let mut agent_files = Vec::new();
    for (who, pid) in found.unwrap() {
        let (dirs, open) = port_tag_dirs(pid);
        assert_eq!(
            dirs.len(),
            1,
            "{who} (pid {pid}) holds port tags of {} nodes, not only its own: {dirs:?}",
            dirs.len()
        );
        if who != "sim" {
            agent_files.push(open);
        }
    }
    // An agent's own ports: its robot's four services, the swarm's three
    // and its node, about 40 descriptors. Inherited ones were two per
    // robot of the swarm on top.
    let most = agent_files.iter().copied().max().unwrap();
    assert!(
        most < 60,
        "an agent holds {most} descriptors (all: {agent_files:?}); expected about 40"
    );
    drop(run);
}
