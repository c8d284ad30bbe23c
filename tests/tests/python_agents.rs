//! Python agents (python/sketchswarm over iceoryx2's own Python bindings,
//! started by `coordinator run --agent-cmd`) in real swarms: the payload
//! mirrors match the Rust types byte for byte; three of seven robots form
//! the letter "a" with the real sim and coordinator along the very
//! trajectories the Rust agents drive (the package's barrier, unicycle map
//! and wheel limits are a port of the Rust ones), and all seven take the
//! places the Rust agents take; a
//! Python agent killed with SIGKILL is a dead robot the others re-form
//! without; one that sends NaN is refused and counted by the sim.
//!
//! The Python is `.venv/bin/python` at the repository root
//! (`examples/python/setup_venv.sh` makes it; `scripts/test.sh` runs
//! that), or `SKETCHSWARM_PYTHON`. Without it every test here FAILS with
//! what to do: none is skipped.

use e2e::python::{agent_cmd, cmdline, command_agents, python};
use e2e::{
    Run, Snapshots, assert_formed_by, assert_reformed_without, assert_success, letter_a,
    run_report, scratch, serial, signal, swarm_process, wait_until,
};
use iceoryx2::prelude::ZeroCopySend;
use serde_json::Value;
use std::mem::{align_of, offset_of, size_of};
use std::process::Command;
use std::time::Duration;
use swarm_msgs::{
    Assignment, Command as Cmd, Neighbour, Pose, Proximity, ProximityReading, SimControl, SimStatus,
};

const RUN_LIMIT: Duration = Duration::from_secs(240);

/// (name, iceoryx2 type name, size, alignment, [(field, offset, size)])
/// of a Rust payload.
type RustLayout = (String, String, usize, usize, Vec<(String, usize, usize)>);

/// The size of the field `get` reads.
fn field_size<T, F>(_get: fn(&T) -> &F) -> usize {
    size_of::<F>()
}

macro_rules! rust_layout {
    ($ty:ident as $name:literal { $($field:ident),* $(,)? }) => {{
        #[allow(dead_code)]
        fn every_field_named(v: $ty) {
            let $ty { $($field: _),* } = v;
        }
        (
            $name.to_string(),
            // SAFETY: type_name only returns the derive's string constant.
            unsafe { <$ty as ZeroCopySend>::type_name() }.to_string(),
            size_of::<$ty>(),
            align_of::<$ty>(),
            vec![$((
                stringify!($field).to_string(),
                offset_of!($ty, $field),
                field_size(|v: &$ty| &v.$field),
            )),*],
        )
    }};
}

fn rust_layouts() -> Vec<RustLayout> {
    vec![
        rust_layout!(Pose as "Pose" { step, time_s, x, y, theta, v, w, robot, flags }),
        rust_layout!(ProximityReading as "ProximityReading" { dx, dy }),
        rust_layout!(Proximity as "Proximity" { step, robot, count, readings }),
        rust_layout!(Cmd as "Command" { step, epoch, v, w, robot, _reserved }),
        rust_layout!(Neighbour as "Neighbour" { robot, _reserved, desired_distance, offset }),
        rust_layout!(Assignment as "Assignment" {
            epoch, robot, role, law, neighbour_count, gain, displacement_gain, max_speed,
            target_index, route_len, target, neighbours, route,
        }),
        rust_layout!(SimControl as "SimControl" { seq, command, _reserved, retired }),
        rust_layout!(SimStatus as "SimStatus" {
            step, time_s, contacts, rejected_commands, clamped_commands, halted, robots,
            step_latency_us, responsive, paused, min_epoch, epoch_lagging, mode, step_period_us,
        }),
    ]
}

#[test]
fn the_python_payloads_are_the_rust_ones_byte_for_byte() {
    let out = Command::new(python())
        .env("PYTHONPATH", e2e::repo_root().join("python"))
        .args([
            "-c",
            "import json, sketchswarm.payloads as p; print(json.dumps(p.layout()))",
        ])
        .output()
        .expect("the Python starts");
    assert_success(&out);
    let py: Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let rust = rust_layouts();
    assert_eq!(py.as_object().unwrap().len(), rust.len(), "{py:#}");
    for (name, type_name, size, align, fields) in rust {
        let p = &py[&name];
        assert_eq!(p["type_name"], type_name.as_str(), "{name}");
        assert_eq!(p["size"], size, "{name}: size");
        assert_eq!(p["align"], align, "{name}: alignment");
        let pf = p["fields"].as_object().unwrap();
        assert_eq!(pf.len(), fields.len(), "{name}: fields {pf:?}");
        for (field, offset, size) in fields {
            assert_eq!(pf[&field][0], offset, "{name}.{field}: offset");
            assert_eq!(pf[&field][1], size, "{name}.{field}: size");
        }
    }
}

/// Every robot's `(x, y, theta)` by step of a `--record` CSV.
fn trajectory(path: &std::path::Path) -> Vec<Vec<f64>> {
    std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|f| f.parse().unwrap()).collect())
        .collect()
}

/// The largest difference in position between two recordings over the
/// steps both hold, metres.
fn max_apart(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(r, s)| {
            assert_eq!((r[0], r[2]), (s[0], s[2]), "the same step and robot");
            (r[3] - s[3]).hypot(r[4] - s[4])
        })
        .fold(0.0, f64::max)
}

/// A lockstep letter "a" with 7 robots in swarm `swarm`, `extra` added;
/// its report, output, recorded trajectory, and each robot's command line
/// as seen while the swarm ran.
fn letter_a_run(
    swarm: &str,
    extra: &[&str],
) -> (Value, std::process::Output, Vec<Vec<f64>>, Vec<String>) {
    let dir = scratch(swarm);
    let record = dir.join("run.csv");
    let (sketch, record_arg) = (letter_a(), record.display().to_string());
    let mut args = vec!["run", "--sketch", &sketch, "--robots", "7", "--seed", "3"];
    args.extend(["--record", &record_arg, "--swarm", swarm]);
    args.extend_from_slice(extra);
    let run = Run::start(swarm, &args);
    let mut lines = vec![String::new(); 7];
    let seen = wait_until(Duration::from_secs(60), || {
        for (k, line) in lines.iter_mut().enumerate() {
            if line.is_empty() {
                let pid = command_agents(swarm, Some(k))
                    .first()
                    .copied()
                    .or_else(|| swarm_process("agent", swarm, Some(k)));
                *line = pid.map(|p| cmdline(p as u64)).unwrap_or_default();
            }
        }
        lines.iter().all(|l| !l.is_empty())
    });
    assert!(seen, "not every robot's process was seen: {lines:?}");
    let (r, out) = run.finish(RUN_LIMIT);
    (r, out, trajectory(&record), lines)
}

#[track_caller]
fn assert_same_paths(python: &[Vec<f64>], rust: &[Vec<f64>]) {
    let apart = max_apart(python, rust);
    assert!(
        apart < 1e-6,
        "the Python agents drove {apart:.3e} m away from the Rust agents' paths"
    );
    let steps = |t: &[Vec<f64>]| t.last().map_or(0.0, |r| r[0]);
    assert!(
        (steps(python) - steps(rust)).abs() <= 2.0,
        "converged at step {} (Python) and {} (Rust)",
        steps(python),
        steps(rust)
    );
}

#[test]
fn three_python_agents_among_seven_form_the_letter_as_the_rust_ones_do() {
    let _serial = serial();
    let swarm = format!("py3-{}", std::process::id());
    let cmd = agent_cmd("paper_law.py");
    let (r, out, python, lines) = letter_a_run(
        &swarm,
        &[
            "--law",
            "paper",
            "--agent-cmd",
            &cmd,
            "--agent-robots",
            "1,3,5",
        ],
    );
    assert_success(&out);
    assert_formed_by(&r, 7);
    // Robots 1, 3 and 5 were Python processes, the others Rust agents.
    for (k, line) in lines.iter().enumerate() {
        let python_robot = [1, 3, 5].contains(&k);
        assert_eq!(
            line.contains("paper_law.py"),
            python_robot,
            "robot {k}: {line}"
        );
        assert_eq!(line.contains("--id"), !python_robot, "robot {k}: {line}");
    }
    // Each stopped with SIGTERM and exited: none is left.
    assert!(
        wait_until(Duration::from_secs(5), || command_agents(&swarm, None)
            .is_empty()),
        "Python agents outlived the run: {:?}",
        command_agents(&swarm, None)
    );
    let rust_swarm = format!("py3rust-{}", std::process::id());
    let (rr, out, rust, _) = letter_a_run(&rust_swarm, &["--law", "paper"]);
    assert_success(&out);
    assert_formed_by(&rr, 7);
    assert_same_paths(&python, &rust);
}

#[test]
fn seven_python_agents_form_the_letter_with_the_guarded_law() {
    let _serial = serial();
    let swarm = format!("py7-{}", std::process::id());
    let cmd = agent_cmd("guarded_law.py");
    let (r, out, python, lines) = letter_a_run(&swarm, &["--agent-cmd", &cmd]);
    assert_success(&out);
    assert_formed_by(&r, 7);
    for line in &lines {
        assert!(line.contains("guarded_law.py"), "{line}");
    }
    // The same places as the Rust agents take. (Not always along the very
    // same paths: seven Python processes on two busy cores can answer the
    // first steps of an epoch late, and a robot that starts a step later
    // drives another path to the same place.)
    let rust_swarm = format!("py7rust-{}", std::process::id());
    let (rr, out, rust, _) = letter_a_run(&rust_swarm, &[]);
    assert_success(&out);
    assert_formed_by(&rr, 7);
    let apart = max_apart(&python[..7], &rust[..7]);
    assert!(apart < 1e-9, "the runs started apart ({apart} m)");
    let finals = |r: &Value| -> Vec<(f64, f64)> {
        r["final_positions"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| (p[0].as_f64().unwrap(), p[1].as_f64().unwrap()))
            .collect()
    };
    for (k, (p, q)) in finals(&r).iter().zip(finals(&rr)).enumerate() {
        let d = (p.0 - q.0).hypot(p.1 - q.1);
        assert!(d < 0.05, "target {k}: Python {p:?}, Rust {q:?}");
    }
    eprintln!(
        "seven Python agents: {:.3e} m at most from the Rust agents' paths",
        max_apart(&python, &rust)
    );
}

#[test]
fn a_python_agent_killed_is_a_dead_robot_and_the_others_reform() {
    let _serial = serial();
    let swarm = format!("pykill-{}", std::process::id());
    let (sketch, cmd) = (letter_a(), agent_cmd("guarded_law.py"));
    let args = [
        "run",
        "--sketch",
        &sketch,
        "--robots",
        "8",
        "--mode",
        "realtime",
        "--max-sim-time",
        "90",
        "--seed",
        "4",
        "--swarm",
        &swarm,
        "--agent-cmd",
        &cmd,
    ];
    let run = Run::start(&swarm, &args);
    assert!(
        wait_until(Duration::from_secs(30), || command_agents(&swarm, None)
            .len()
            == 8),
        "the 8 Python agents did not start"
    );
    Snapshots::open(&swarm, Duration::from_secs(30)).wait_moving(0.05, Duration::from_secs(30));
    let pids = command_agents(&swarm, Some(3));
    assert_eq!(pids.len(), 1, "robot 3's process: {pids:?}");
    assert!(
        cmdline(pids[0] as u64).contains("python"),
        "{}",
        cmdline(pids[0] as u64)
    );
    signal(pids[0], libc::SIGKILL);
    let (r, out) = run.finish(RUN_LIMIT);
    assert_success(&out);
    let fault = assert_reformed_without(&r, 3);
    assert_eq!(fault["cleaned"], true, "{fault:#}");
    assert!(fault["reconverged_sim_s"].is_f64(), "{fault:#}");
}

/// With --respawn, a Python agent SIGKILLed is started again, as the same
/// command, and the whole swarm forms.
#[test]
fn a_python_agent_killed_under_respawn_comes_back_as_python() {
    let _serial = serial();
    let swarm = format!("pyrespawn-{}", std::process::id());
    let (sketch, cmd) = (letter_a(), agent_cmd("guarded_law.py"));
    let args = [
        "run",
        "--sketch",
        &sketch,
        "--robots",
        "7",
        "--mode",
        "realtime",
        "--max-sim-time",
        "90",
        "--seed",
        "4",
        "--swarm",
        &swarm,
        "--agent-cmd",
        &cmd,
        "--respawn",
    ];
    let run = Run::start(&swarm, &args);
    assert!(
        wait_until(Duration::from_secs(30), || command_agents(&swarm, None)
            .len()
            == 7),
        "the 7 Python agents did not start"
    );
    Snapshots::open(&swarm, Duration::from_secs(30)).wait_moving(0.05, Duration::from_secs(30));
    let first = command_agents(&swarm, Some(2));
    assert_eq!(first.len(), 1, "robot 2's process: {first:?}");
    signal(first[0], libc::SIGKILL);
    assert!(
        wait_until(Duration::from_secs(30), || {
            let now = command_agents(&swarm, Some(2));
            now.len() == 1 && now[0] != first[0] && cmdline(u64::from(now[0])).contains("python")
        }),
        "robot 2's Python agent was not started again"
    );
    let (r, out) = run.finish(RUN_LIMIT);
    assert_success(&out);
    assert_formed_by(&r, 7);
    let respawned: Vec<&Value> = r["faults"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|f| f["robot"] == 2 && f["respawned"] == true)
        .collect();
    assert_eq!(respawned.len(), 1, "{r:#}");
}

#[test]
fn a_python_agent_that_sends_nan_is_refused_and_counted() {
    let _serial = serial();
    let dir = scratch("pynan-law");
    let script = dir.join("nan_law.py");
    std::fs::write(
        &script,
        "import math\nfrom sketchswarm import Agent\nagent = Agent.from_env()\n\
         for tick in agent.ticks():\n    agent.set_unicycle(math.nan, math.nan)\n",
    )
    .unwrap();
    let cmd = format!("{} {}", python().display(), script.display());
    let sketch = letter_a();
    let (r, out) = run_report(
        "pynan",
        &[
            "--sketch",
            &sketch,
            "--robots",
            "4",
            "--max-sim-time",
            "4",
            "--agent-cmd",
            &cmd,
            "--agent-robots",
            "0",
        ],
        RUN_LIMIT,
    );
    // Robot 0 never moves, so the shape is not formed; its NaN commands
    // were refused and counted, and it was never taken for dead.
    assert_eq!(out.status.code(), Some(1), "{r:#}");
    let rejected = r["rejected_commands"].as_u64().unwrap();
    assert!(rejected >= 60, "rejected {rejected}: {r:#}");
    assert!(r["faults"].as_array().unwrap().is_empty(), "{r:#}");
}
