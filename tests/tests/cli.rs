//! The command line people script against: `--version` names the commit,
//! shell completions, `list` shows a running swarm, `echo` and `hz` read
//! its topics, `stop` ends it from another terminal, and a run stopped that
//! way exits 130 (not 1) with a report that says so.

use e2e::{Run, assert_formed_by, coordinator, letter_a, serial, wait_until};
use serde_json::Value;
use std::time::Duration;

#[test]
fn version_names_the_commit_and_completions_are_printed() {
    let out = coordinator(&["--version"], Duration::from_secs(10));
    let v = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{v}");
    let commit = v.split(['(', ')']).nth(1).unwrap_or("");
    assert!(
        commit == "unknown"
            || commit
                .trim_end_matches("+changes")
                .chars()
                .all(|c| c.is_ascii_hexdigit()),
        "no commit in {v:?}"
    );
    for (shell, marker) in [
        ("bash", "_coordinator()"),
        ("zsh", "#compdef coordinator"),
        ("fish", "complete -c coordinator"),
    ] {
        let out = coordinator(&["completions", shell], Duration::from_secs(10));
        assert!(out.status.success());
        let script = String::from_utf8_lossy(&out.stdout);
        assert!(
            script.contains(marker),
            "{shell}: {}",
            &script[..script.len().min(200)]
        );
        assert!(
            script.contains("trials") && script.contains("stop"),
            "{shell} misses subcommands"
        );
    }
}

/// `--json` means one thing in every command: JSON, to the file given, or
/// to standard output when given alone (or as `-`).
#[test]
fn json_alone_prints_json_and_json_file_writes_it_in_every_command() {
    let out = coordinator(
        &["plan", "--sketch", &e2e::sketch("star.png"), "--json"],
        Duration::from_secs(30),
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let plan: Value = serde_json::from_slice(&out.stdout).expect("plan --json prints JSON");
    assert!(plan["n"].as_u64().unwrap() >= 3, "{plan}");
    let dir = e2e::scratch("json-everywhere");
    for cmd in [&["list"][..], &["inspect", "--swarm", "nosuchswarm"][..]] {
        let file = dir.join(format!("{}.json", cmd[0]));
        let mut args = cmd.to_vec();
        args.extend(["--json", file.to_str().unwrap()]);
        let out = coordinator(&args, Duration::from_secs(10));
        assert!(
            out.status.success(),
            "{cmd:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(out.stdout.is_empty(), "{cmd:?} printed besides the file");
        let v: Value = serde_json::from_slice(&std::fs::read(&file).unwrap()).unwrap();
        assert!(v.is_array(), "{cmd:?}: {v}");
    }
}

fn listed(swarm: &str) -> Option<Value> {
    let out = coordinator(&["list", "--json"], Duration::from_secs(10));
    assert!(out.status.success());
    let all: Value = serde_json::from_slice(&out.stdout).expect("list --json is JSON");
    all.as_array()?.iter().find(|s| s["name"] == swarm).cloned()
}

/// `echo` prints a robot's poses and sensor samples as JSON lines, `hz`
/// times the sim's steps and ticks, and both refuse, with exit status 2,
/// what the swarm does not have.
fn echo_and_hz_read_the_running_swarm(swarm: &str) {
    // Until the plan is sent, the sim repeats step 0: read until it steps.
    let echo_steps = || {
        let out = coordinator(
            &[
                "echo",
                "--swarm",
                swarm,
                "robot/2/pose",
                "--json",
                "--count",
                "3",
            ],
            Duration::from_secs(20),
        );
        let text = String::from_utf8_lossy(&out.stdout).to_string();
        assert_eq!(
            out.status.code(),
            Some(0),
            "{text}{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let poses: Vec<Value> = text
            .lines()
            .map(|l| serde_json::from_str(l).expect("echo --json prints JSON lines"))
            .collect();
        assert_eq!(poses.len(), 3, "{text}");
        assert!(
            poses.iter().all(|p| p["robot"] == 2 && p["x"].is_f64()),
            "{text}"
        );
        poses
            .iter()
            .map(|p| p["step"].as_u64().unwrap())
            .collect::<Vec<u64>>()
    };
    assert!(
        wait_until(Duration::from_secs(30), || echo_steps()
            .windows(2)
            .all(|w| w[1] > w[0])),
        "echo never showed robot 2's poses step after step"
    );
    // The sample the pose comes from: robot 2's own pose, its proximity
    // readings and its neighbours' poses (those of its newest command).
    let out = coordinator(
        &[
            "echo",
            "--swarm",
            swarm,
            "robot/2/sensor",
            "--json",
            "--count",
            "1",
        ],
        Duration::from_secs(20),
    );
    assert_eq!(out.status.code(), Some(0));
    let sample: Value = serde_json::from_slice(&out.stdout).expect("echo --json prints JSON");
    assert_eq!(sample["robot"], 2, "{sample}");
    assert_eq!(sample["own"]["robot"], 2, "{sample}");
    assert!(sample["own"]["x"].is_f64(), "{sample}");
    assert!(sample["proximity"].is_array(), "{sample}");
    let carried = sample["neighbours"].as_array().expect("neighbours");
    assert!(
        carried.len() <= 16 && carried.iter().all(|p| p["robot"] != 2 && p["x"].is_f64()),
        "{sample}"
    );

    let out = coordinator(
        &[
            "hz",
            "--swarm",
            swarm,
            "sim/stepped",
            "--json",
            "--count",
            "1",
        ],
        Duration::from_secs(20),
    );
    assert_eq!(out.status.code(), Some(0));
    let rate: Value = serde_json::from_slice(&out.stdout).expect("hz --json is JSON");
    // Realtime is 30 steps a second; a loaded machine may lag, never race.
    let hz = rate["hz"].as_f64().unwrap();
    assert!(hz > 3.0 && hz < 45.0, "sim/stepped at {hz} Hz: {rate}");
    // The swarm's one tick, once a step.
    let out = coordinator(
        &["hz", "--swarm", swarm, "sim/tick", "--json", "--count", "1"],
        Duration::from_secs(20),
    );
    assert_eq!(out.status.code(), Some(0));
    let rate: Value = serde_json::from_slice(&out.stdout).expect("hz --json is JSON");
    let hz = rate["hz"].as_f64().unwrap();
    assert!(hz > 3.0 && hz < 45.0, "sim/tick at {hz} Hz: {rate}");

    // Nothing on a topic for longer than --timeout: exit 1.
    let out = coordinator(
        &[
            "echo",
            "--swarm",
            swarm,
            "robot/2/pose",
            "--count",
            "100000",
            "--timeout",
            "0.3",
        ],
        Duration::from_secs(20),
    );
    assert_eq!(out.status.code(), Some(1));
    // The per-robot proximity and tick services are gone (the sensor
    // samples carry the reading; one tick wakes the swarm): the error
    // names what there is.
    for (topic, says) in [
        ("robot/2/speed", "unknown topic"),
        ("robot/2/proximity", "robot/K/sensor"),
        ("robot/2/tick", "sim/tick"),
        ("robot/99/pose", "coordinator inspect"),
        ("robot/99/sensor", "coordinator inspect"),
    ] {
        let out = coordinator(&["echo", "--swarm", swarm, topic], Duration::from_secs(20));
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{topic}: {err}");
        assert!(err.contains(says), "{topic}: {err}");
    }
}

#[test]
fn a_listed_swarm_is_stopped_from_another_terminal_and_its_run_exits_130() {
    let _serial = serial();
    let swarm = format!("clistop{}", std::process::id());
    // Realtime with a long hold: it runs until stopped.
    let run = Run::start(
        "cli-stop",
        &[
            "run",
            "--sketch",
            &letter_a(),
            "--robots",
            "5",
            "--mode",
            "realtime",
            "--hold",
            "50",
            "--max-sim-time",
            "55",
            "--swarm",
            &swarm,
        ],
    );
    assert!(
        wait_until(Duration::from_secs(30), || listed(&swarm)
            .is_some_and(|s| s["robots"] == 5 && s["state"] == "running")),
        "the run never showed in coordinator list"
    );
    let s = listed(&swarm).unwrap();
    assert!(s["coordinator_pid"].as_u64().unwrap() > 0 && s["sim_pid"].as_u64().unwrap() > 0);
    echo_and_hz_read_the_running_swarm(&swarm);
    let out = coordinator(&["stop", "--swarm", &swarm], Duration::from_secs(30));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (r, out) = run.finish(Duration::from_secs(30));
    assert_eq!(
        out.status.code(),
        Some(130),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(r["interrupted"], true, "{r:#}");
    assert!(listed(&swarm).is_none(), "still listed after stop");
    // Stopping a swarm that does not run is an error that says so.
    let out = coordinator(&["stop", "--swarm", &swarm], Duration::from_secs(10));
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("coordinator list"));
}

/// `coordinator demo` needs no file: it forms the bundled house (the same
/// drawing as `examples/sketches/big_house.png`, the same targets as `plan`
/// finds there with the demo's settings) with 20 robots, each its own agent
/// process, every one of them in the shape, upright.
#[test]
fn demo_forms_the_bundled_house_with_all_twenty_robot_processes() {
    let _serial = serial();
    let (r, out) = Run::start("demo", &["demo"]).finish(Duration::from_secs(240));
    assert_eq!(out.status.code(), Some(0), "{r:#}");
    assert_formed_by(&r, 20);
    assert_eq!(r["targets"], 20, "every robot takes part: {r:#}");
    let rotation = r["rotation_deg"].as_f64().unwrap();
    assert!(rotation.abs() < 3.0, "upright, turned {rotation} deg");
    let plan = coordinator(
        &[
            "plan",
            "--sketch",
            &e2e::sketch("big_house.png"),
            "--robots",
            "20",
            "--d-min",
            "0.3",
            "--targets",
            "strokes",
            "--upright",
            "--json",
            "-",
        ],
        Duration::from_secs(30),
    );
    assert!(
        plan.status.success(),
        "{}",
        String::from_utf8_lossy(&plan.stderr)
    );
    let plan: Value = serde_json::from_slice(&plan.stdout).expect("plan --json - is JSON");
    assert_eq!(r["targets"], plan["n"], "demo: {r:#}\nplan: {plan:#}");
    assert_eq!(r["target_positions"], plan["targets"]);
    assert_eq!(
        r["edges"].as_array().map(Vec::len),
        plan["edges"].as_array().map(Vec::len)
    );
    let assigned = r["assignment"].as_array().unwrap();
    assert_eq!(assigned.len() as u64, plan["n"].as_u64().unwrap());
    let mut distinct: Vec<u64> = assigned.iter().map(|a| a.as_u64().unwrap()).collect();
    distinct.sort_unstable();
    distinct.dedup();
    assert_eq!(
        distinct.len(),
        assigned.len(),
        "one robot per target: {assigned:?}"
    );
}
