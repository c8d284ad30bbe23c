//! What a recording leaves behind when its coordinator dies: a coordinator
//! SIGKILLed in the middle of a run with `--record x.mcap` leaves a file
//! the `mcap` crate reads (no summary section: the coordinator never wrote
//! one), holding the robots' poses up to about a second before the kill
//! (chunks are closed every 0.5 s).

use e2e::{Run, Snapshots, letter_a, serial, signal, wait_until};
use std::time::Duration;

#[test]
fn a_coordinator_killed_mid_run_leaves_an_mcap_readable_to_about_a_second_before() {
    let _g = serial();
    let swarm = "mcapkill";
    let dir = e2e::scratch("replay-mcap-kill");
    let mcap_path = dir.join("run.mcap");
    let sketch = letter_a();
    let args = [
        "run",
        "--sketch",
        &sketch,
        "--robots",
        "8",
        "--mode",
        "realtime",
        "--max-sim-time",
        "60",
        "--swarm",
        swarm,
        "--record",
        mcap_path.to_str().unwrap(),
    ];
    let run = Run::start("replay-mcap-kill-run", &args);
    let mut watch = Snapshots::open(swarm, Duration::from_secs(30));
    watch.wait_moving(0.05, Duration::from_secs(30));
    // A few chunks' worth of run (realtime: 30 steps a second).
    let moving = watch
        .wait_for(Duration::from_secs(20), |s| s.status.time_s >= 3.0)
        .expect("the run reached 3 s of simulated time");
    assert_eq!(moving.status.paused, 0);
    let coordinator = run.guard.pid();
    signal(coordinator, libc::SIGKILL);
    // The sim runs on without its coordinator: its clock now is the
    // simulated time of the kill.
    let killed_at = watch
        .wait_for(Duration::from_secs(5), |_| true)
        .expect("the sim publishes")
        .status
        .time_s;
    assert!(
        wait_until(Duration::from_secs(10), || !e2e::procs::processes()
            .iter()
            .any(|p| p.pid == coordinator)),
        "the coordinator outlived SIGKILL"
    );
    let bytes = std::fs::read(&mcap_path).expect("the recording exists");
    // The sim and agents it left are killed with their process group.
    drop(run);

    let mut last_pose_s = f64::NEG_INFINITY;
    let mut poses = 0usize;
    let mut error = None;
    for m in mcap::MessageStream::new(&bytes).expect("an MCAP file (its magic)") {
        match m {
            Ok(m) => {
                if m.channel.topic.starts_with("/robot/") && m.channel.topic.ends_with("/pose") {
                    poses += 1;
                    last_pose_s = last_pose_s.max(m.log_time as f64 * 1e-9);
                    let v: serde_json::Value =
                        serde_json::from_slice(&m.data).expect("a JSON pose message");
                    assert!(v["pose"]["position"]["x"].is_f64(), "{v}");
                }
            }
            Err(e) => {
                // Only at the end: the file stops where the coordinator did.
                error = Some(e.to_string());
                break;
            }
        }
    }
    eprintln!(
        "killed at {killed_at:.3} s simulated; last pose recorded at {last_pose_s:.3} s; {poses} pose messages; reader's end: {error:?}"
    );
    assert!(poses >= 8 * 60, "{poses} pose messages");
    assert!(
        last_pose_s <= killed_at + 0.05,
        "a pose after the kill ({last_pose_s} > {killed_at})"
    );
    assert!(
        killed_at - last_pose_s <= 1.0,
        "the recording ends {:.3} s of simulated time before the kill",
        killed_at - last_pose_s
    );
}

/// `coordinator replay RUN.mcap --figure OUT.png --at T` draws the moment
/// at T: the formation in force then, the robots stopped by then.
#[test]
fn replay_draws_the_moment_asked_for() {
    let _g = serial();
    let dir = e2e::scratch("replay-figure");
    let mcap_path = dir.join("run.mcap");
    let scenario = e2e::repo_root().join("examples/scenarios/letter_a_faults.toml");
    let args = [
        "--scenario",
        scenario.to_str().unwrap(),
        "--swarm",
        "replayfig",
        "--record",
        mcap_path.to_str().unwrap(),
    ];
    let (r, out) = e2e::run_report("replay-figure-run", &args, Duration::from_secs(120));
    e2e::assert_success(&out);
    let end = r["sim_time_s"].as_f64().unwrap();
    let replay = |at: Option<&str>, name: &str| {
        let png = dir.join(name);
        let mut args = vec![
            "replay",
            mcap_path.to_str().unwrap(),
            "--figure",
            png.to_str().unwrap(),
        ];
        if let Some(at) = at {
            args.extend(["--at", at]);
        }
        let out = e2e::coordinator(&args, Duration::from_secs(60));
        let stderr = String::from_utf8_lossy(&out.stderr).to_string();
        assert_eq!(out.status.code(), Some(0), "{stderr}");
        let bytes = std::fs::read(&png).expect("the figure was written");
        assert!(bytes.starts_with(b"\x89PNG"), "not a PNG");
        stderr
    };
    // Before the kills at 2.5 s: the first formation, nobody stopped.
    let before = replay(Some("1.0"), "at1.png");
    assert!(
        before.contains("at 0.990 s (assignment 1, 7 robots in the shape, 0 stopped)"),
        "{before}"
    );
    // After them: robots 3 and 7 stopped, the second formation.
    let after = replay(Some("3"), "at3.png");
    assert!(
        after.contains("(assignment 2,") && after.contains(", 2 stopped)"),
        "{after}"
    );
    // The end (no --at): robot 3 back, the third formation, the report's time.
    let last = replay(None, "end.png");
    assert!(
        last.contains("(assignment 3,") && last.contains(", 1 stopped)"),
        "{last}"
    );
    assert!(
        last.contains(&format!("at {end:.3} s")),
        "{last} (report: {end})"
    );
}
