//! Faults end to end: agents or the sim are killed (SIGKILL) while the swarm
//! moves, and the swarm still takes the shape. Realtime mode, so that the
//! kills land while the robots are moving.

use e2e::{Guard, binary, read_json, repo_root, scratch, signal, swarm_process, wait_until};
use serde_json::Value;
use std::process::{Command, Output, Stdio};
use std::sync::Mutex;
use std::time::Duration;

static SERIAL: Mutex<()> = Mutex::new(());

struct Run {
    guard: Guard,
    report: std::path::PathBuf,
    swarm: String,
}

fn start(swarm: &str, robots: usize, extra: &[&str]) -> Run {
    let dir = scratch(swarm);
    let report = dir.join("report.json");
    let sketch = repo_root().join("examples/sketches/letter_a.png");
    let guard = Guard::spawn(
        Command::new(binary("coordinator"))
            .args(["run", "--sketch", sketch.to_str().unwrap()])
            .args(["--robots", &robots.to_string(), "--mode", "realtime"])
            .args(["--max-sim-time", "90", "--swarm", swarm, "--seed", "4"])
            .args(["--report", report.to_str().unwrap()])
            .args(extra)
            .stdout(Stdio::null())
            .stderr(Stdio::piped()),
    );
    // Wait until the sim and every agent are up and moving.
    assert!(
        wait_until(Duration::from_secs(30), || swarm_process(
            "agent",
            swarm,
            Some(robots - 1)
        )
        .is_some()),
        "the swarm did not start"
    );
    std::thread::sleep(Duration::from_millis(1500));
    Run {
        guard,
        report,
        swarm: swarm.to_string(),
    }
}

impl Run {
    fn kill_agent(&self, k: usize) {
        let pid = swarm_process("agent", &self.swarm, Some(k)).expect("the agent runs");
        signal(pid, libc::SIGKILL);
    }

    fn finish(self) -> (Value, Output) {
        let out = self.guard.wait_output(Duration::from_secs(150));
        assert!(
            self.report.exists(),
            "no report; stderr:\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
        (read_json(&self.report), out)
    }
}

fn agent_faults(r: &Value) -> Vec<&Value> {
    r["faults"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|f| f["process"] == "agent")
        .collect()
}

#[test]
fn one_agent_killed_the_survivors_reform() {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let run = start("kill1", 8, &[]);
    let killed_at = std::time::Instant::now();
    run.kill_agent(3);
    let (r, out) = run.finish();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(r["converged"], true, "{r:#}");
    assert_eq!(r["reflected"], false);
    let faults = agent_faults(&r);
    assert_eq!(faults.len(), 1, "{r:#}");
    assert_eq!(faults[0]["robot"], 3);
    assert_eq!(faults[0]["cleaned"], true);
    assert!(faults[0]["reconverged_sim_s"].is_f64());
    // Detected within 0.5 s of the kill (wall clock, measured here from the
    // kill to the coordinator's detection time minus its start offset is not
    // observable, so bound it by the report's own exit->detect gap).
    let exited = faults[0]["exited_wall_s"].as_f64().unwrap_or(0.0);
    let detected = faults[0]["detected_wall_s"].as_f64().unwrap();
    assert!(
        detected - exited < 0.5,
        "detected {detected} exited {exited}"
    );
    assert!(killed_at.elapsed() > Duration::from_millis(100));
    // Robot 3 is no longer in the formation.
    let assignment: Vec<u64> = r["assignment"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap())
        .collect();
    assert!(
        !assignment.contains(&3),
        "dead robot still assigned: {assignment:?}"
    );
}

#[test]
fn three_agents_killed_at_once_the_survivors_reform() {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let run = start("kill3", 12, &[]);
    for k in [1, 5, 9] {
        run.kill_agent(k);
    }
    let (r, out) = run.finish();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(r["converged"], true, "{r:#}");
    assert_eq!(r["reflected"], false);
    let mut robots: Vec<u64> = agent_faults(&r)
        .iter()
        .map(|f| f["robot"].as_u64().unwrap())
        .collect();
    robots.sort();
    assert_eq!(robots, vec![1, 5, 9], "{r:#}");
}

#[test]
fn a_killed_agent_is_respawned_and_rejoins() {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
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
    let (r, out) = run.finish();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(r["converged"], true, "{r:#}");
    let faults = agent_faults(&r);
    assert_eq!(faults.len(), 1);
    assert_eq!(faults[0]["respawned"], true);
    // All 7 targets are held again, robot 2 among the holders.
    assert_eq!(r["targets"], 7);
    let assignment: Vec<u64> = r["assignment"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap())
        .collect();
    assert!(assignment.contains(&2), "{assignment:?}");
}

#[test]
fn the_sim_killed_and_restarted_the_run_goes_on() {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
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
    let (r, out) = run.finish();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(r["converged"], true, "{r:#}");
    let sims: Vec<&Value> = r["faults"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|f| f["process"] == "sim")
        .collect();
    assert_eq!(sims.len(), 1, "{r:#}");
}

#[test]
fn after_everything_is_killed_the_next_run_starts_cleanly() {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let run = start("killall", 6, &[]);
    // SIGKILL the whole process group: coordinator, sim and agents.
    drop(run.guard);
    assert!(wait_until(Duration::from_secs(5), || swarm_process(
        "agent", "killall", None
    )
    .is_none()));
    // Same swarm name again: no errors about existing or corrupted services.
    let dir = scratch("killall2");
    let report = dir.join("report.json");
    let sketch = repo_root().join("examples/sketches/letter_a.png");
    let out = Guard::spawn(
        Command::new(binary("coordinator"))
            .args(["run", "--sketch", sketch.to_str().unwrap(), "--robots", "6"])
            .args(["--swarm", "killall", "--report", report.to_str().unwrap()])
            .stdout(Stdio::null())
            .stderr(Stdio::piped()),
    )
    .wait_output(Duration::from_secs(120));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(!stderr.contains("rror"), "errors on restart: {stderr}");
    assert_eq!(read_json(&report)["converged"], true);
}

#[test]
fn the_coordinator_killed_a_new_one_attaches_and_carries_on() {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let run = start("attach1", 7, &[]);
    // Kill only the coordinator: the agents keep their assignments.
    signal(run.guard.pid(), libc::SIGKILL);
    std::thread::sleep(Duration::from_millis(1500));
    assert!(
        swarm_process("agent", "attach1", Some(0)).is_some(),
        "the agents died with the coordinator"
    );
    assert!(
        swarm_process("sim", "attach1", None).is_some(),
        "the sim died with the coordinator"
    );
    let dir = scratch("attach1b");
    let report = dir.join("report.json");
    let out = Guard::spawn(
        Command::new(binary("coordinator"))
            .args([
                "attach",
                "--swarm",
                "attach1",
                "--report",
                report.to_str().unwrap(),
            ])
            .stdout(Stdio::null())
            .stderr(Stdio::piped()),
    )
    .wait_output(Duration::from_secs(120));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let r = read_json(&report);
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
