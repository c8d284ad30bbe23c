//! Faults end to end: agents or the sim are killed (SIGKILL) while the swarm
//! moves, and the swarm still takes the shape. Realtime mode, so that the
//! kills land while the robots are moving.

use e2e::{
    Run, Snapshots, assert_reformed_without, assert_success, assignment, faults, letter_a, serial,
    signal, swarm_process, wait_until,
};
use serde_json::Value;
use std::time::Duration;

/// How long a run may take.
const RUN_LIMIT: Duration = Duration::from_secs(150);

/// Starts a realtime letter "a" with `robots` robots and waits until the
/// sim and every agent are up and the robots are moving (some robot 5 cm
/// from where it stood once the sim ran).
fn start(swarm: &str, robots: usize, extra: &[&str]) -> Run {
    let (sketch, n) = (letter_a(), robots.to_string());
    let mut args = vec![
        "run", "--sketch", &sketch, "--robots", &n, "--mode", "realtime",
    ];
    args.extend(["--max-sim-time", "90", "--swarm", swarm, "--seed", "4"]);
    args.extend_from_slice(extra);
    let run = Run::start(swarm, &args);
    assert!(
        wait_until(Duration::from_secs(30), || swarm_process(
            "agent",
            swarm,
            Some(robots - 1)
        )
        .is_some()),
        "the swarm did not start"
    );
    Snapshots::open(swarm, Duration::from_secs(30)).wait_moving(0.05, Duration::from_secs(30));
    run
}

/// A report field as seconds.
fn secs(fault: &Value, field: &str) -> f64 {
    fault[field]
        .as_f64()
        .unwrap_or_else(|| panic!("{field} missing: {fault:#}"))
}

#[test]
fn one_agent_killed_the_survivors_reform() {
    let _g = serial();
    let run = start("kill1", 8, &[]);
    let killed = run.kill_agent(3);
    let (r, out) = run.finish(RUN_LIMIT);
    assert_success(&out);
    // Robot 3 is no longer in the formation.
    let fault = assert_reformed_without(&r, 3);
    assert_eq!(fault["cleaned"], true);
    assert!(fault["reconverged_sim_s"].is_f64());
    // All on the system clock, from the moment this test sent SIGKILL.
    // The end is the kernel's (the coordinator's pidfd), at the kill.
    assert_eq!(fault["exited_source"], "pidfd", "{fault:#}");
    let exited = secs(fault, "exited_unix_s") - killed;
    assert!(
        (-0.002..0.1).contains(&exited),
        "ended {exited:.4} s after the kill: {fault:#}"
    );
    // Detected (node listed dead, or the child reaped) within 0.5 s of
    // the kill, after the end (two instants, taken apart).
    let detected = secs(fault, "detected_unix_s") - killed;
    assert!(
        detected > exited && detected < 0.5,
        "detected {detected:.4} s after the kill, ended {exited:.4} s after: {fault:#}"
    );
    assert!(
        ["node", "reap"].contains(&fault["detected_by"].as_str().unwrap_or("")),
        "{fault:#}"
    );
    // The report's own clock (since its start) agrees with its Unix times.
    let gap_wall = secs(fault, "detected_wall_s") - secs(fault, "exited_wall_s");
    assert!(
        (gap_wall - (detected - exited)).abs() < 0.002,
        "wall gap {gap_wall}, Unix gap {}: {fault:#}",
        detected - exited
    );
    eprintln!("kill -> end {exited:.4} s, kill -> detected {detected:.4} s");
}

#[test]
fn three_agents_killed_at_once_the_survivors_reform() {
    let _g = serial();
    let run = start("kill3", 12, &[]);
    for k in [1, 5, 9] {
        run.kill_agent(k);
    }
    let (r, out) = run.finish(RUN_LIMIT);
    assert_success(&out);
    assert_eq!(r["converged"], true, "{r:#}");
    assert_eq!(r["reflected"], false);
    let mut robots: Vec<u64> = faults(&r, "agent")
        .iter()
        .map(|f| f["robot"].as_u64().unwrap())
        .collect();
    robots.sort();
    assert_eq!(robots, vec![1, 5, 9], "{r:#}");
}

#[test]
fn a_killed_agent_is_respawned_and_rejoins() {
    let _g = serial();
    let run = start("respawn", 7, &["--respawn"]);
    let old = swarm_process("agent", "respawn", Some(2)).unwrap();
    run.kill_agent(2);
    assert!(
        wait_until(Duration::from_secs(10), || swarm_process(
            "agent",
            "respawn",
            Some(2)
        )
        .is_some_and(|p| p != old)),
        "agent 2 was not restarted"
    );
    let (r, out) = run.finish(RUN_LIMIT);
    assert_success(&out);
    assert_eq!(r["converged"], true, "{r:#}");
    let faults = faults(&r, "agent");
    assert_eq!(faults.len(), 1);
    assert_eq!(faults[0]["respawned"], true);
    // All 7 targets are held again, robot 2 among the holders.
    assert_eq!(r["targets"], 7);
    let assignment = assignment(&r);
    assert!(assignment.contains(&2), "{assignment:?}");
}

#[test]
fn the_sim_killed_and_restarted_the_run_goes_on() {
    let _g = serial();
    let run = start("simkill", 7, &["--respawn"]);
    let old = swarm_process("sim", "simkill", None).unwrap();
    signal(old, libc::SIGKILL);
    assert!(
        wait_until(Duration::from_secs(10), || swarm_process(
            "sim", "simkill", None
        )
        .is_some_and(|p| p != old)),
        "the sim was not restarted"
    );
    let (r, out) = run.finish(RUN_LIMIT);
    assert_success(&out);
    assert_eq!(r["converged"], true, "{r:#}");
    assert_eq!(faults(&r, "sim").len(), 1, "{r:#}");
}

#[test]
fn after_everything_is_killed_the_next_run_starts_cleanly() {
    let _g = serial();
    let run = start("killall", 6, &[]);
    // SIGKILL the whole process group: coordinator, sim and agents.
    drop(run.guard);
    assert!(wait_until(Duration::from_secs(5), || swarm_process(
        "agent", "killall", None
    )
    .is_none()));
    // Same swarm name again: no errors about existing or corrupted services.
    let sketch = letter_a();
    let again = [
        "run", "--sketch", &sketch, "--robots", "6", "--swarm", "killall",
    ];
    let (r, out) = Run::start("killall2", &again).finish(Duration::from_secs(120));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(!stderr.contains("rror"), "errors on restart: {stderr}");
    assert_eq!(r["converged"], true);
}

#[test]
fn the_coordinator_killed_a_new_one_attaches_and_carries_on() {
    let _g = serial();
    let run = start("attach1", 7, &[]);
    // Kill only the coordinator: the agents keep their assignments.
    let mut watch = Snapshots::open("attach1", Duration::from_secs(10));
    let coordinator = run.guard.pid();
    signal(coordinator, libc::SIGKILL);
    assert!(
        wait_until(Duration::from_secs(10), || !e2e::procs::processes()
            .iter()
            .any(|p| p.pid == coordinator)),
        "the coordinator outlived SIGKILL"
    );
    // The sim keeps stepping for the agents after the coordinator is gone
    // (half a second of realtime steps), and every agent answers it.
    let gone = watch.poll().map_or(0, |s| s.status.step);
    let stepping = watch.wait_for(Duration::from_secs(10), |s| {
        s.status.step >= gone + 15 && s.status.responsive == 7
    });
    assert!(
        stepping.is_some(),
        "the swarm stopped with the coordinator: {:?}",
        watch.newest().map(|s| s.status)
    );
    assert!(
        (0..7).all(|k| swarm_process("agent", "attach1", Some(k)).is_some()),
        "an agent died with the coordinator"
    );
    drop(watch);
    let (r, out) =
        Run::start("attach1b", &["attach", "--swarm", "attach1"]).finish(Duration::from_secs(120));
    assert_success(&out);
    assert_eq!(r["converged"], true, "{r:#}");
    assert_eq!(r["targets"], 7);
    assert_eq!(r["reflected"], false);
    // With the attached coordinator gone too, the swarm winds itself down.
    assert!(
        wait_until(Duration::from_secs(10), || swarm_process(
            "agent", "attach1", None
        )
        .is_none()
            && swarm_process("sim", "attach1", None).is_none()),
        "processes outlived the swarm"
    );
    drop(run);
}

/// Stopped and continued (SIGSTOP, SIGCONT: a debugger, Ctrl-Z and fg),
/// an agent is not a fault: it lives on and the swarm forms without a
/// re-plan. (The continue broke the agent's wait off; it took that for
/// SIGINT and exited.)
#[test]
fn an_agent_stopped_and_continued_lives_on() {
    let _g = serial();
    let run = start("stopcont", 7, &[]);
    let pid = swarm_process("agent", "stopcont", Some(2)).expect("agent 2 runs");
    signal(pid, libc::SIGSTOP);
    std::thread::sleep(Duration::from_millis(300));
    signal(pid, libc::SIGCONT);
    std::thread::sleep(Duration::from_millis(500));
    assert_eq!(
        swarm_process("agent", "stopcont", Some(2)),
        Some(pid),
        "agent 2 exited after SIGCONT"
    );
    let (r, out) = run.finish(RUN_LIMIT);
    assert_success(&out);
    assert_eq!(r["converged"], true, "{r:#}");
    assert!(faults(&r, "agent").is_empty(), "{r:#}");
}

/// Robot 3 starts behind robots 0, 1 and 2, which stand 0.3 m apart across
/// its way to everything else (no gap the planner lets a robot through),
/// so close to the left wall that no target fits behind them (the shape
/// keeps 0.2 m from the walls, and its targets clear of stopped robots);
/// the others start clear, on the right.
const WALLED_IN: &str =
    "-1.25,-0.3,0\n-1.25,0.0,0\n-1.25,0.3,0\n-1.5,0.0,0\n0.6,-0.6,0\n0.9,0.0,0\n0.6,0.6,0\n";

/// Routing round stopped robots across real processes: the three agents of
/// the wall are killed as soon as the robots move, so robots 0 to 2 stop
/// where they stand; the coordinator re-forms without them and hands robot
/// 3 a route round the wall (seen on its real assignment service), its
/// agent drives it, and the survivors form with no contact.
#[test]
fn a_robot_walled_in_by_stopped_robots_is_routed_round_them() {
    let _g = serial();
    let dir = e2e::scratch("routed");
    let initial = dir.join("initial.csv");
    std::fs::write(&initial, WALLED_IN).unwrap();
    let sketch = letter_a();
    let args = [
        "run",
        "--sketch",
        &sketch,
        "--robots",
        "7",
        "--seed",
        "4",
        "--mode",
        "realtime",
        "--max-sim-time",
        "120",
        "--swarm",
        "routed",
        "--initial",
        initial.to_str().unwrap(),
    ];
    let run = Run::start("routed-run", &args);
    assert!(
        wait_until(Duration::from_secs(30), || swarm_process(
            "agent",
            "routed",
            Some(6)
        )
        .is_some()),
        "the swarm did not start"
    );
    let mut robot3 = e2e::Assignments::open("routed", 3, Duration::from_secs(30));
    Snapshots::open("routed", Duration::from_secs(30)).wait_moving(0.01, Duration::from_secs(30));
    for k in 0..3 {
        run.kill_agent(k);
    }
    let routed = robot3.wait_for(Duration::from_secs(30), |a| a.epoch >= 2 && a.route_len > 0);
    let (r, out) = run.finish(RUN_LIMIT);
    assert_success(&out);
    let routed = routed.unwrap_or_else(|| {
        panic!(
            "robot 3 was never given a route round the stopped robots; stderr:\n{}",
            String::from_utf8_lossy(&out.stderr)
        )
    });
    // Every waypoint keeps clear of the wall (the planner keeps 0.19 m),
    // where its robots stopped: they drove a little before their agents
    // were killed, and the further the later the kills land.
    let at = |k: usize| -> [f64; 2] {
        let p = &r["final_positions"][k];
        [p[0].as_f64().unwrap(), p[1].as_f64().unwrap()]
    };
    for w in &routed.route[..routed.route_len as usize] {
        for p in (0..3).map(at) {
            assert!(
                (w[0] - p[0]).hypot(w[1] - p[1]) > 0.15,
                "waypoint {w:?} is on a stopped robot at {p:?}"
            );
        }
    }
    assert_eq!(r["converged"], true, "{r:#}");
    assert_eq!(r["reflected"], false);
    let mut dead: Vec<u64> = faults(&r, "agent")
        .iter()
        .map(|f| f["robot"].as_u64().unwrap())
        .collect();
    // Killed within a few milliseconds: detected in any order.
    dead.sort_unstable();
    assert_eq!(dead, [0, 1, 2], "{r:#}");
    let held = assignment(&r);
    assert!(
        dead.iter().all(|k| !held.contains(k)),
        "a stopped robot is assigned: {held:?}"
    );
    assert_eq!(r["contacts"], 0);
}
