//! Scenario files end to end (`coordinator run --scenario FILE.toml`,
//! `--again REPORT.json`), real processes: a fault schedule applied at
//! simulated times in lockstep gives the same run twice; a bad key is
//! refused naming it and its line; a report repeats its run; a changed
//! sketch is refused; a scheduled sim crash keeps the clock, and a
//! scheduled coordinator crash leaves a swarm that `attach` takes over;
//! a scenario's `path` (relative to the file), `speed` and
//! `turn_with_path` make the formed shape travel, and `--again` repeats
//! the motion.

use e2e::{coordinator, faults, letter_a, read_json, run_report, serial};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::time::Duration;

const LIMIT: Duration = Duration::from_secs(120);

/// A scenario of the letter "a" with 8 robots in lockstep: robots 3 and 7
/// killed at 2.5 s, robot 3 started again at 6 s.
fn scenario(dir: &Path, sketch: &str) -> PathBuf {
    let text = format!(
        r#"sketch = "{sketch}"
robots = 8
seed = 4
mode = "lockstep"
max_sim_time = 60

[[fault]]
at = 2.5
kill = [3, 7]

[[fault]]
at = 6.0
respawn = [3]
"#
    );
    let path = dir.join("exp.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn path_str(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The lines of a trajectory CSV.
fn rows(path: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(path).expect("the trajectory was written");
    text.lines().map(str::to_string).collect()
}

/// The agent faults of a report: (robot, simulated time detected), sorted.
fn agent_faults(r: &Value) -> Vec<(u64, f64)> {
    let mut v: Vec<(u64, f64)> = faults(r, "agent")
        .iter()
        .map(|f| {
            (
                f["robot"].as_u64().unwrap(),
                f["detected_sim_s"].as_f64().unwrap(),
            )
        })
        .collect();
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    v
}

#[test]
fn the_same_scenario_with_a_fault_schedule_gives_the_same_run_twice() {
    let _g = serial();
    let dir = e2e::scratch("scenario-twice");
    let exp = scenario(&dir, &letter_a());
    let mut reports = Vec::new();
    let mut csvs = Vec::new();
    for i in 0..2 {
        let csv = dir.join(format!("run{i}.csv"));
        let swarm = format!("scen2x{i}");
        let args = [
            "--scenario",
            path_str(&exp),
            "--swarm",
            &swarm,
            "--record",
            path_str(&csv),
        ];
        let (r, out) = run_report(&format!("scenario-twice-{i}"), &args, LIMIT);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{stderr}");
        assert!(stderr.contains("scheduled: kill agents [3, 7]"), "{stderr}");
        reports.push(r);
        csvs.push(rows(&csv));
    }
    let (a, b) = (&reports[0], &reports[1]);
    // The schedule took effect: robots 3 and 7 died at the first step at
    // or after 2.5 s (step 76, 2.508 s), 3 came back and holds a target.
    let fa = agent_faults(a);
    assert_eq!(fa.len(), 2, "{a:#}");
    assert_eq!((fa[0].0, fa[1].0), (3, 7), "{fa:?}");
    for (_, t) in &fa {
        assert!((2.5..2.54).contains(t), "{fa:?}");
    }
    assert_eq!(
        a["epoch"], 3,
        "formed, re-formed at 2.5 s and at 6 s: {a:#}"
    );
    assert!(
        e2e::assignment(a).contains(&3),
        "robot 3 was started again and rejoined: {a:#}"
    );
    assert!(!e2e::assignment(a).contains(&7), "{a:#}");
    // ... and the second run is the first, step for step.
    assert_eq!(fa, agent_faults(b));
    for key in [
        "steps",
        "final_positions",
        "assignment",
        "epoch",
        "sim_time_s",
    ] {
        assert_eq!(a[key], b[key], "{key} differs");
    }
    assert_eq!(csvs[0].len(), csvs[1].len(), "trajectory lengths");
    assert!(csvs[0] == csvs[1], "the trajectories differ");
    // The report embeds the resolved scenario: the schedule, the sketch
    // by absolute path, every value in force.
    let s = &a["scenario"];
    assert_eq!(s["robots"], 8);
    assert_eq!(s["fault"][0]["kill"], serde_json::json!([3, 7]));
    assert_eq!(s["mode"], "lockstep");
    assert!(
        Path::new(s["sketch"].as_str().unwrap()).is_absolute(),
        "{s}"
    );
    assert!(s["gains"]["guarded"].is_f64(), "{s}");
}

#[test]
fn a_scenario_with_a_bad_key_or_value_is_refused_naming_it() {
    let dir = e2e::scratch("scenario-bad");
    let sketch = letter_a();
    // (file, what the message must say, whether it names a line)
    for (text, says, line) in [
        (format!("sketch = \"{sketch}\"\nrobts = 7\n"), "robts", true),
        (
            format!("sketch = \"{sketch}\"\n[[fault]]\nat = 1\nkil = [2]\n"),
            "kil",
            true,
        ),
        (
            format!("sketch = \"{sketch}\"\nd_min = -0.3\n"),
            "d_min = -0.3",
            true,
        ),
        (
            format!("sketch = \"{sketch}\"\nrobots = 7\n[[fault]]\nat = 1\nkill = [9]\n"),
            "kill = [9]",
            false,
        ),
        (
            "sketch = \"nowhere.png\"\n".to_string(),
            "nowhere.png",
            true,
        ),
        (
            format!("sketch = \"{sketch}\"\npath = \"nowhere.csv\"\n"),
            "path = \"nowhere.csv\"",
            true,
        ),
        (
            format!("sketch = \"{sketch}\"\npath = \"{sketch}\"\nspeed = 0.5\n"),
            "speed = 0.5 m/s cannot be followed",
            true,
        ),
        (
            format!("sketch = \"{sketch}\"\nturn_with_path = true\n"),
            "no path is given: add path = ",
            true,
        ),
    ] {
        let path = dir.join("bad.toml");
        std::fs::write(&path, &text).unwrap();
        let out = coordinator(
            &["run", "--scenario", path_str(&path)],
            Duration::from_secs(30),
        );
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{text}: {stderr}");
        assert!(stderr.contains(says), "{text}: {stderr}");
        assert!(
            !line || stderr.contains("line "),
            "{text}: no line named: {stderr}"
        );
    }
}

#[test]
fn again_repeats_a_run_from_its_report_and_refuses_a_changed_sketch() {
    let _g = serial();
    let dir = e2e::scratch("scenario-again");
    let sketch = dir.join("drawing.png");
    std::fs::copy(letter_a(), &sketch).unwrap();
    let exp = scenario(&dir, "drawing.png");
    let args = ["--scenario", path_str(&exp), "--swarm", "again0"];
    let (first, out) = run_report("scenario-again-0", &args, LIMIT);
    assert_eq!(out.status.code(), Some(0));
    let first_report = dir.join("first.json");
    std::fs::write(&first_report, serde_json::to_vec(&first).unwrap()).unwrap();

    // From the report alone (the scenario file is gone, and another
    // directory is current): the same run.
    std::fs::remove_file(&exp).unwrap();
    let args = ["--again", path_str(&first_report), "--swarm", "again1"];
    let (again, out) = run_report("scenario-again-1", &args, LIMIT);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    for key in ["steps", "final_positions", "assignment", "epoch"] {
        assert_eq!(first[key], again[key], "{key} differs");
    }
    assert_eq!(agent_faults(&first), agent_faults(&again));
    assert_eq!(first["sketch_sha256"], again["sketch_sha256"]);
    // A flag overrides the report's scenario.
    let args = [
        "--again",
        path_str(&first_report),
        "--swarm",
        "again2",
        "--max-sim-time",
        "3",
    ];
    let (short, _) = run_report("scenario-again-2", &args, LIMIT);
    assert_eq!(short["scenario"]["max_sim_time"], 3.0, "{short:#}");
    assert_eq!(short["converged"], false);

    // The drawing changed since: refused, saying so.
    let mut bytes = std::fs::read(&sketch).unwrap();
    bytes.extend_from_slice(b"changed");
    std::fs::write(&sketch, bytes).unwrap();
    let out = coordinator(
        &["run", "--again", path_str(&first_report)],
        Duration::from_secs(30),
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("changed since the report"), "{stderr}");
    let report = read_json(&first_report);
    assert!(
        stderr.contains(report["sketch_sha256"].as_str().unwrap()),
        "{stderr}"
    );
}

/// The events of a recording: (simulated time, kind, process, text).
fn events(mcap_bytes: &[u8]) -> Vec<(f64, String, String, String)> {
    let mut v = Vec::new();
    for m in mcap::MessageStream::new(mcap_bytes).expect("an MCAP file") {
        let Ok(m) = m else { break };
        if m.channel.topic == "/events" {
            let e: Value = serde_json::from_slice(&m.data).expect("a JSON event");
            v.push((
                e["time_s"].as_f64().unwrap(),
                e["kind"].as_str().unwrap().to_string(),
                e["process"].as_str().unwrap().to_string(),
                e["text"].as_str().unwrap_or_default().to_string(),
            ));
        }
    }
    v
}

#[test]
fn a_scheduled_sim_crash_keeps_the_clock_and_a_coordinator_crash_is_taken_over() {
    use std::os::unix::process::ExitStatusExt;
    let _g = serial();
    let dir = e2e::scratch("scenario-crashes");
    let exp = dir.join("crashes.toml");
    std::fs::write(
        &exp,
        format!(
            r#"sketch = "{}"
robots = 8
seed = 4
mode = "lockstep"
max_sim_time = 60

[[fault]]
at = 1.5
kill_sim = true

[[fault]]
at = 3.0
kill_coordinator = true
"#,
            letter_a()
        ),
    )
    .unwrap();
    let mcap_path = dir.join("run.mcap");
    let swarm = "scencrash";
    let mut run = e2e::Run::start(
        "scenario-crashes-run",
        &[
            "run",
            "--scenario",
            path_str(&exp),
            "--swarm",
            swarm,
            "--record",
            path_str(&mcap_path),
        ],
    );
    let mut status = None;
    assert!(
        e2e::wait_until(LIMIT, || {
            status = run.guard.try_wait();
            status.is_some()
        }),
        "the coordinator did not end at its scheduled crash"
    );
    let status = status.unwrap();
    let stderr: Vec<String> = run.guard.stderr_lines().try_iter().collect();
    let stderr = stderr.join("\n");
    assert_eq!(status.signal(), Some(libc::SIGKILL), "{status:?}\n{stderr}");
    // The first step at or after 1.5 s: dt is 0.033 s.
    assert!(
        stderr.contains("the sim started again at step 46 "),
        "{stderr}"
    );
    assert!(
        stderr.contains("coordinator attach --swarm scencrash"),
        "{stderr}"
    );

    // The recording holds both moments, the sim's death as a fault, and
    // poses past the sim's restart on the same clock (step 46).
    let bytes = std::fs::read(&mcap_path).expect("the recording exists");
    let ev = events(&bytes);
    let scheduled: Vec<_> = ev.iter().filter(|e| e.1 == "scheduled").collect();
    assert_eq!(scheduled.len(), 2, "{ev:?}");
    assert!(
        (1.5..1.54).contains(&scheduled[0].0) && scheduled[0].3.contains("kill the sim"),
        "{ev:?}"
    );
    assert!(
        (3.0..3.04).contains(&scheduled[1].0) && scheduled[1].3.contains("kill the coordinator"),
        "{ev:?}"
    );
    assert!(
        ev.iter()
            .any(|e| e.1 == "fault" && e.2 == "sim" && (1.5..1.54).contains(&e.0)),
        "{ev:?}"
    );

    // The swarm held at 3 s; a new coordinator takes it over, lets the sim
    // run and forms the letter on the same clock.
    let (r, out) =
        e2e::Run::start("scenario-crashes-attach", &["attach", "--swarm", swarm]).finish(LIMIT);
    let attach_err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{attach_err}");
    assert_eq!(r["converged"], true, "{r:#}");
    assert_eq!(r["reflected"], false, "{r:#}");
    assert!(
        r["sim_time_s"].as_f64().unwrap() > 3.0,
        "the clock went on from the crash: {r:#}"
    );
    drop(run);
}

#[test]
fn a_scenario_with_a_path_travels_and_again_repeats_the_motion() {
    let _g = serial();
    let dir = e2e::scratch("scenario-path");
    std::fs::create_dir_all(dir.join("paths")).unwrap();
    std::fs::copy(e2e::sketch("star.png"), dir.join("star.png")).unwrap();
    let wave = e2e::repo_root().join("examples/paths/wave.csv");
    std::fs::copy(&wave, dir.join("paths/wave.csv")).unwrap();
    let exp = dir.join("travel.toml");
    std::fs::write(
        &exp,
        "sketch = \"star.png\"\nrobots = 8\nmode = \"lockstep\"\nhold = 0.5\n\
         path = \"paths/wave.csv\"\nspeed = 0.08\nturn_with_path = false\n",
    )
    .unwrap();
    let args = ["--scenario", path_str(&exp), "--swarm", "scenpath0"];
    let (first, out) = run_report("scenario-path-0", &args, LIMIT);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    let t = &first["travel"];
    assert!(
        t.is_object(),
        "the scenario's path was not travelled: {first:#}"
    );
    assert_eq!(t["goals_met"], true, "{t:#}");
    assert_eq!(t["speed_mps"], 0.08, "{t:#}");
    assert_eq!(t["turn_with_path"], false, "{t:#}");
    // The path was taken relative to the scenario file; the report's
    // scenario holds it by absolute path, with the speed in force.
    let resolved = &first["scenario"];
    let embedded = resolved["path"].as_str().unwrap_or_default();
    assert_eq!(
        Path::new(embedded),
        dir.join("paths/wave.csv").canonicalize().unwrap(),
        "{resolved:#}"
    );
    assert_eq!(resolved["speed"], 0.08, "{resolved:#}");
    // At 0.08 m/s the 1.66 m of the wave take at least 20 s once on it.
    let on_path = t["on_path_s"].as_f64().unwrap();
    let arrived = t["arrived_s"].as_f64().unwrap();
    assert!(arrived - on_path >= 1.66 / 0.08 - 0.5, "{t:#}");

    // --again from the report alone (the scenario file gone): the same
    // run, motion and all. (The same formation step for step; the motion
    // sets off once the sim has paused, which in lockstep lands a step or
    // two apart from run to run, so the travel is the same within that.)
    let first_report = dir.join("first.json");
    std::fs::write(&first_report, serde_json::to_vec(&first).unwrap()).unwrap();
    std::fs::remove_file(&exp).unwrap();
    let args = ["--again", path_str(&first_report), "--swarm", "scenpath1"];
    let (again, out) = run_report("scenario-path-1", &args, LIMIT);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert_eq!(first["assignment"], again["assignment"]);
    for key in ["path", "speed", "turn_with_path", "sketch"] {
        assert_eq!(first["scenario"][key], again["scenario"][key], "{key}");
    }
    let ta = &again["travel"];
    assert_eq!(ta["goals_met"], true, "{ta:#}");
    for key in ["path", "speed_mps", "turn_with_path", "path_length_m"] {
        assert_eq!(t[key], ta[key], "travel.{key} differs");
    }
    let near = |key: &str, by: f64| {
        let (a, b) = (t[key].as_f64().unwrap(), ta[key].as_f64().unwrap());
        assert!((a - b).abs() <= by, "travel.{key}: {a} then {b}");
    };
    near("started_s", 0.1);
    near("arrived_s", 0.1);
    near("centroid_error_max_m", 0.005);
    near("edge_error_max_m", 0.005);
    let finals = |r: &Value| r["final_positions"].as_array().unwrap().clone();
    for (p, q) in finals(&first).iter().zip(finals(&again)) {
        let d = (p[0].as_f64().unwrap() - q[0].as_f64().unwrap())
            .hypot(p[1].as_f64().unwrap() - q[1].as_f64().unwrap());
        assert!(d < 0.01, "ended {d} m apart: {p} and {q}");
    }
    // A flag overrides the report's speed, and its path is checked again.
    let out = coordinator(
        &["run", "--again", path_str(&first_report), "--speed", "0.3"],
        Duration::from_secs(30),
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("--speed 0.3 m/s cannot be followed"),
        "{stderr}"
    );
}
