//! End to end: `coordinator run` starts the real sim and agent processes
//! over real iceoryx2, and the swarm takes the sketch's shape.

use e2e::{Guard, binary, coordinator, processes_matching, read_json, repo_root, scratch};
use serde_json::Value;
use std::process::{Command, Stdio};
use std::sync::Mutex;
use std::time::Duration;

/// The runs share two cores; one at a time keeps lockstep deadlines met.
static SERIAL: Mutex<()> = Mutex::new(());

fn sketch(name: &str) -> String {
    repo_root()
        .join("examples/sketches")
        .join(name)
        .display()
        .to_string()
}

fn run_report(name: &str, extra: &[&str]) -> (Value, std::process::Output) {
    let dir = scratch(name);
    let report = dir.join("report.json");
    let mut args = vec!["run", "--report", report.to_str().unwrap()];
    args.extend_from_slice(extra);
    let out = coordinator(&args, Duration::from_secs(240));
    assert!(
        report.exists(),
        "no report; stderr:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    (read_json(&report), out)
}

fn assert_formed(r: &Value, robots: u64) {
    assert_eq!(r["converged"], true, "report: {r:#}");
    assert_eq!(r["robots"], robots);
    assert_eq!(r["reflected"], false, "mirrored: {r:#}");
    assert_eq!(r["contacts"], 0, "robots touched: {r:#}");
    assert!(r["max_edge_error_m"].as_f64().unwrap() <= 0.025 + 1e-9);
    assert_eq!(r["agent_pids"].as_array().unwrap().len() as u64, robots);
}

#[test]
fn letter_a_with_7_robots_forms_unmirrored_without_contact() {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let (r, out) = run_report(
        "a7",
        &[
            "--sketch",
            &sketch("letter_a.png"),
            "--robots",
            "7",
            "--seed",
            "3",
        ],
    );
    assert!(out.status.success(), "exit {:?}", out.status);
    assert_formed(&r, 7);
    assert_eq!(r["targets"], 7);
}

#[test]
fn letter_a_with_20_robots_forms_and_spares_park() {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let (r, out) = run_report(
        "a20",
        &[
            "--sketch",
            &sketch("letter_a.png"),
            "--robots",
            "20",
            "--seed",
            "5",
        ],
    );
    assert!(out.status.success(), "exit {:?}", out.status);
    assert_formed(&r, 20);
    assert!(r["targets"].as_u64().unwrap() < 20);
}

#[test]
fn a_three_robot_triangle_forms() {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let (r, out) = run_report(
        "tri",
        &[
            "--sketch",
            &sketch("triangle.png"),
            "--robots",
            "3",
            "--seed",
            "2",
        ],
    );
    assert!(out.status.success(), "exit {:?}", out.status);
    assert_formed(&r, 3);
    assert_eq!(r["targets"], 3);
    assert_eq!(r["edges"].as_array().unwrap().len(), 3);
}

#[test]
fn lockstep_runs_with_the_same_seed_end_in_the_same_place() {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let args = [
        "--sketch",
        &sketch("letter_a.png"),
        "--robots",
        "7",
        "--seed",
        "11",
    ];
    let (a, _) = run_report("det1", &args);
    let (b, _) = run_report("det2", &args);
    assert_eq!(a["converged"], true);
    assert_eq!(a["steps"], b["steps"], "step counts differ");
    assert_eq!(a["final_positions"], b["final_positions"]);
    let (c, _) = run_report(
        "det3",
        &[
            "--sketch",
            &sketch("letter_a.png"),
            "--robots",
            "7",
            "--seed",
            "12",
        ],
    );
    assert_ne!(
        a["final_positions"], c["final_positions"],
        "the seed has no effect"
    );
}

#[test]
fn two_named_swarms_run_side_by_side() {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let dir = scratch("two");
    let spawn = |swarm: &str| {
        let report = dir.join(format!("{swarm}.json"));
        let guard = Guard::spawn(
            Command::new(binary("coordinator"))
                .args(["run", "--sketch", &sketch("triangle.png"), "--robots", "4"])
                .args(["--swarm", swarm, "--report", report.to_str().unwrap()])
                .stdout(Stdio::null())
                .stderr(Stdio::piped()),
        );
        (guard, report)
    };
    let (g1, r1) = spawn("left");
    let (g2, r2) = spawn("right");
    let o1 = g1.wait_output(Duration::from_secs(240));
    let o2 = g2.wait_output(Duration::from_secs(240));
    assert!(
        o1.status.success(),
        "{}",
        String::from_utf8_lossy(&o1.stderr)
    );
    assert!(
        o2.status.success(),
        "{}",
        String::from_utf8_lossy(&o2.stderr)
    );
    let (a, b) = (read_json(&r1), read_json(&r2));
    assert_eq!(a["swarm"], "left");
    assert_eq!(b["swarm"], "right");
    assert_formed(&a, 4);
    assert_formed(&b, 4);
}

#[test]
fn no_process_is_left_behind_and_the_next_run_starts_cleanly() {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    for round in 0..2 {
        let (r, out) = run_report(
            &format!("clean{round}"),
            &[
                "--sketch",
                &sketch("triangle.png"),
                "--robots",
                "3",
                "--swarm",
                "cleanrun",
            ],
        );
        assert!(
            out.status.success(),
            "round {round}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            !stderr.to_lowercase().contains("config"),
            "configuration warnings on start: {stderr}"
        );
        let mut pids: Vec<u64> = r["agent_pids"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| p.as_u64().unwrap())
            .collect();
        pids.push(r["sim_pid"].as_u64().unwrap());
        for pid in pids {
            assert!(
                !std::path::Path::new(&format!("/proc/{pid}")).exists()
                    || std::fs::read_to_string(format!("/proc/{pid}/cmdline"))
                        .map(|c| !c.contains("cleanrun"))
                        .unwrap_or(true),
                "process {pid} outlived its coordinator"
            );
        }
        assert!(processes_matching("--swarm cleanrun").is_empty());
    }
}
