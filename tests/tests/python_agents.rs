//! Python agents (python/sketchswarm over iceoryx2's own Python bindings,
//! started by `coordinator run --agent-cmd`) in real swarms: the payload
//! mirrors match the Rust types byte for byte (a command asking for
//! neighbours, a sensor sample carrying them); three of seven robots form
//! the letter "a" with the real sim and coordinator along the very
//! trajectories the Rust agents drive (the package's barrier, unicycle map
//! and wheel limits are a port of the Rust ones), and all seven take the
//! places the Rust agents take; a
//! Python agent killed with SIGKILL is a dead robot the others re-form
//! without; one that sends NaN is refused and counted by the sim; and
//! along a path (`run --path`, docs/path.md) the Python agents follow the
//! motion as the Rust ones do: the star travels along the wave on the very
//! trajectory of the Rust agents, and with every robot a Python process
//! meets both tracking goals.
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
    Assignment, Command as Cmd, Motion, MotionSample, Neighbour, Pose, Proximity, ProximityReading,
    Sensor, SimControl, SimStatus,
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
        rust_layout!(Sensor as "Sensor" { step, robot, neighbour_count, own, proximity, neighbours }),
        rust_layout!(Cmd as "Command" { step, epoch, v, w, robot, neighbour_count, neighbours }),
        rust_layout!(Neighbour as "Neighbour" { robot, _reserved, desired_distance, offset }),
        rust_layout!(Assignment as "Assignment" {
            epoch, robot, role, law, neighbour_count, gain, displacement_gain, max_speed,
            target_index, route_len, target, neighbours, route,
        }),
        rust_layout!(SimControl as "SimControl" { seq, command, pause_at_step, retired, bridged }),
        rust_layout!(SimStatus as "SimStatus" {
            step, time_s, contacts, rejected_commands, clamped_commands, halted, robots,
            step_latency_us, responsive, paused, min_epoch, epoch_lagging, mode, step_period_us,
        }),
        rust_layout!(MotionSample as "MotionSample" { t, offset, turn }),
        rust_layout!(Motion as "Motion" { epoch, start_s, pivot, flags, len, samples }),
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

/// The bytes of a payload without padding (`Command`, `Sensor`).
fn bytes_of<T: Copy>(v: &T) -> Vec<u8> {
    // SAFETY: T is a #[repr(C)] payload without padding (the layout test
    // above checks every field's offset), so every byte is initialised.
    unsafe { std::slice::from_raw_parts((v as *const T).cast::<u8>(), size_of::<T>()) }.to_vec()
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// Runs `code` in the Python with the package on its path; its standard
/// output, trimmed.
fn python_says(code: &str) -> String {
    let out = Command::new(python())
        .env("PYTHONPATH", e2e::repo_root().join("python"))
        .args(["-c", code])
        .output()
        .expect("the Python starts");
    assert_success(&out);
    String::from_utf8(out.stdout).unwrap().trim().to_string()
}

/// A command the Python package builds asks for its neighbours in the very
/// bytes `Command::with_neighbours` writes, and the package reads a sensor
/// sample `Sensor::compose` made as `Sensor::neighbour` does.
#[test]
fn the_python_command_and_sensor_sample_carry_neighbours_as_the_rust_ones() {
    assert_eq!(
        size_of::<Cmd>(),
        104,
        "Command: docs/python.md and payloads.py say 104 bytes"
    );
    let cmd = Cmd {
        step: 41,
        epoch: 3,
        v: 0.125,
        w: -0.5,
        robot: 2,
        ..Cmd::default()
    }
    .with_neighbours([4, 0, 9]);
    let py = python_says(
        "import sketchswarm.payloads as p, ctypes\n\
         c = p.Command(step=41, epoch=3, v=0.125, w=-0.5, robot=2)\n\
         c.set_neighbours(iter([4, 0, 9]))\n\
         print(bytes(c).hex(), c.neighbour_list())",
    );
    assert_eq!(py, format!("{} [4, 0, 9]", hex(&bytes_of(&cmd))));
    // At most MAX_NEIGHBOURS are asked for, as in Rust.
    let many = Cmd::default().with_neighbours(0..40);
    let py = python_says(
        "import sketchswarm.payloads as p\n\
         print(bytes(p.Command().set_neighbours(range(40))).hex())",
    );
    assert_eq!(py, hex(&bytes_of(&many)));

    let poses: Vec<Pose> = (0..6)
        .map(|k| Pose {
            step: 9,
            robot: k,
            x: f64::from(k) + 0.5,
            y: -f64::from(k),
            ..Pose::default()
        })
        .collect();
    let proximity = Proximity {
        step: 9,
        robot: 2,
        count: 1,
        readings: [ProximityReading {
            dx: 0.25,
            dy: -0.125,
        }; 8],
    };
    let s = Sensor::compose(&poses[2], &proximity, &[5, 2, 7, 0], &poses);
    let code = format!(
        "import sketchswarm.payloads as p\n\
         s = p.Sensor.from_buffer_copy(bytes.fromhex('{}'))\n\
         print(s.step, s.robot, s.own.robot, s.own.x, s.proximity.count, \
         s.proximity.readings[0].dx, [q.robot for q in s.neighbour_list()], \
         s.neighbour(5).x, s.neighbour(1))",
        hex(&bytes_of(&s))
    );
    assert_eq!(python_says(&code), "9 2 2 2.5 1 0.25 [5, 0] 5.5 None");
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

/// The star (8 robots, seed 1) formed and then travelling along the
/// bundled wave in lockstep, `extra` added: its report, output and
/// recorded trajectory.
fn star_wave_run(name: &str, extra: &[&str]) -> (Value, std::process::Output, Vec<Vec<f64>>) {
    let dir = scratch(name);
    let record = dir.join("run.csv");
    let (star, record_arg) = (e2e::sketch("star.png"), record.display().to_string());
    let wave = e2e::repo_root().join("examples/paths/wave.csv");
    let wave = wave.display().to_string();
    let mut args = vec!["--sketch", &star, "--robots", "8", "--path", &wave];
    args.extend([
        "--hold",
        "0.5",
        "--mode",
        "lockstep",
        "--record",
        &record_arg,
    ]);
    args.extend_from_slice(extra);
    let (r, out) = run_report(name, &args, RUN_LIMIT);
    (r, out, trajectory(&record))
}

/// The report's travel met both goals (centroid within 0.05 m of the path,
/// every edge within 0.05 m of its length over the motion) and arrived.
#[track_caller]
fn assert_travelled(r: &Value) {
    let t = &r["travel"];
    assert!(t.is_object(), "no travel in the report: {r:#}");
    let number = |k: &str| t[k].as_f64().unwrap_or_else(|| panic!("{k}: {t:#}"));
    let (centroid, edge) = (number("centroid_error_max_m"), number("edge_error_max_m"));
    assert!(
        centroid <= 0.05,
        "centroid {centroid} m off the path: {t:#}"
    );
    assert!(
        edge <= 0.05,
        "an edge {edge} m off its length while moving: {t:#}"
    );
    assert!(t["arrived_s"].is_f64(), "did not arrive: {t:#}");
    assert_eq!(t["goals_met"], true, "{t:#}");
    assert_eq!(t["contacts"], 0, "{t:#}");
    assert!((number("path_length_m") - 1.66).abs() < 0.02, "{t:#}");
}

#[test]
fn three_python_agents_among_eight_travel_along_a_path_as_the_rust_ones_do() {
    let _serial = serial();
    let cmd = agent_cmd("guarded_law.py");
    let (r, out, python) =
        star_wave_run("pypath3", &["--agent-cmd", &cmd, "--agent-robots", "1,4,6"]);
    assert_success(&out);
    assert_formed_by(&r, 8);
    assert_travelled(&r);
    let (rr, out, rust) = star_wave_run("pypath3rust", &[]);
    assert_success(&out);
    assert_travelled(&rr);
    // The same evaluation of the motion (sketchswarm/reference.py, a port
    // of agent/src/reference.rs): the same trajectory. The formation is
    // the same step for step, and so is the travel (the sim pauses on a
    // step fixed in advance, where the motion starts); the travel is
    // compared from each run's own start all the same.
    let start = |r: &Value| r["travel"]["started_s"].as_f64().unwrap();
    let (formed, travel) = split_at_travel(&python, &rust, start(&r), start(&rr));
    assert!(
        formed < 1e-6,
        "the Python agents formed {formed:.3e} m away from the Rust agents' paths"
    );
    assert!(
        travel < 1e-3,
        "the Python agents travelled {travel:.3e} m away from the Rust agents' paths"
    );
    eprintln!("apart: {formed:.3e} m while forming, {travel:.3e} m while travelling");
}

/// How far apart two recorded runs are, metres: the largest distance over
/// the steps before either's motion started (`a_start_s`, `b_start_s`,
/// simulated seconds), and over the motion, each run's steps counted from
/// its own start (as long as both last).
fn split_at_travel(a: &[Vec<f64>], b: &[Vec<f64>], a_start_s: f64, b_start_s: f64) -> (f64, f64) {
    use std::collections::HashMap;
    let at = |t: &[Vec<f64>]| -> HashMap<(i64, i64), (f64, f64)> {
        t.iter()
            .map(|r| ((r[0] as i64, r[2] as i64), (r[3], r[4])))
            .collect()
    };
    let (pa, pb) = (at(a), at(b));
    let step_of = |t: &[Vec<f64>], s: f64| {
        t.iter()
            .find(|r| r[1] >= s - 1e-9)
            .map_or(i64::MAX, |r| r[0] as i64)
    };
    let (sa, sb) = (step_of(a, a_start_s), step_of(b, b_start_s));
    let apart = |p: (f64, f64), q: (f64, f64)| (p.0 - q.0).hypot(p.1 - q.1);
    let (mut formed, mut travel) = (0.0f64, 0.0f64);
    for (&(step, robot), &p) in &pb {
        if step < sa.min(sb) {
            if let Some(&q) = pa.get(&(step, robot)) {
                formed = formed.max(apart(p, q));
            }
        } else if step >= sb
            && let Some(&q) = pa.get(&(step - sb + sa, robot))
        {
            travel = travel.max(apart(p, q));
        }
    }
    (formed, travel)
}

#[test]
fn eight_python_agents_travel_along_a_path_within_both_goals() {
    let _serial = serial();
    let cmd = agent_cmd("guarded_law.py");
    let (r, out, _) = star_wave_run("pypath8", &["--agent-cmd", &cmd]);
    assert_success(&out);
    assert_formed_by(&r, 8);
    assert_eq!(r["reflected"], false, "{r:#}");
    assert_travelled(&r);
    // It stands at the path's end, (0.8, 0).
    let (cx, cy) = e2e::report::final_centroid(&r);
    assert!(
        (cx - 0.8).abs() < 0.03 && cy.abs() < 0.03,
        "the shape ended at ({cx}, {cy})"
    );
}
