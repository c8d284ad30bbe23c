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

/// `coordinator replay RUN.mcap --video out.gif` draws the whole run: an
/// animated GIF of more than one frame, each of the width asked for and
/// the run figure's proportions; `--video DIR/` writes the same frames as
/// PNGs. Files that are no recording, or hold no step, are refused with
/// the reason.
#[test]
fn replay_draws_the_whole_run_as_a_gif_and_refuses_what_is_no_recording() {
    use image::AnimationDecoder;
    let _g = serial();
    let dir = e2e::scratch("replay-video");
    let mcap_path = dir.join("run.mcap");
    // A short run with one kill, lockstep.
    let scenario = dir.join("short.toml");
    std::fs::write(
        &scenario,
        format!(
            "sketch = {:?}\nrobots = 6\nseed = 2\nmode = \"lockstep\"\nmax_sim_time = 4\n\n[[fault]]\nat = 1.0\nkill = [2]\n",
            letter_a()
        ),
    )
    .unwrap();
    let args = [
        "--scenario",
        scenario.to_str().unwrap(),
        "--swarm",
        "replayvideo",
        "--record",
        mcap_path.to_str().unwrap(),
    ];
    let (r, _) = e2e::run_report("replay-video-run", &args, Duration::from_secs(120));
    let end = r["sim_time_s"].as_f64().unwrap();
    let gif = dir.join("run.gif");
    let out = e2e::coordinator(
        &[
            "replay",
            mcap_path.to_str().unwrap(),
            "--video",
            gif.to_str().unwrap(),
            "--fps",
            "5",
            "--width",
            "480",
        ],
        Duration::from_secs(300),
    );
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    let file = std::fs::File::open(&gif).expect("the GIF was written");
    let decoder =
        image::codecs::gif::GifDecoder::new(std::io::BufReader::new(file)).expect("a GIF");
    let frames = decoder
        .into_frames()
        .collect_frames()
        .expect("every frame decodes");
    // One frame every 0.2 s of the run, and its last step.
    let expected = (end / 0.2).floor() as usize + 1;
    assert!(
        frames.len() >= 2 && frames.len().abs_diff(expected) <= 2,
        "{} frames for {end} s at 5 fps ({stderr})",
        frames.len()
    );
    // The run figure is 1400 x 1020: 480 x 350.
    for f in &frames {
        assert_eq!(f.buffer().dimensions(), (480, 350));
    }
    assert!(
        stderr.contains(&format!("{} frames of 480x350 px", frames.len())),
        "{stderr}"
    );

    // The same as PNG frames in a directory.
    let pngs = dir.join("frames/");
    let out = e2e::coordinator(
        &[
            "replay",
            mcap_path.to_str().unwrap(),
            "--video",
            pngs.to_str().unwrap(),
            "--fps",
            "1",
            "--width",
            "320",
        ],
        Duration::from_secs(120),
    );
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut names: Vec<String> = std::fs::read_dir(&pngs)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    // One a second from the start, and the last step.
    let whole = end.floor() as usize;
    assert!(
        (whole + 1..=whole + 2).contains(&names.len()),
        "{} frames for {end} s: {names:?}",
        names.len()
    );
    assert_eq!(names[0], "frame_00000.png");
    let first = image::open(pngs.join(&names[0])).expect("a PNG frame");
    assert_eq!((first.width(), first.height()), (320, 233));

    // Not a recording; one cut before its first step.
    let refused = |file: &std::path::Path, why: &str| {
        let out = e2e::coordinator(
            &[
                "replay",
                file.to_str().unwrap(),
                "--figure",
                dir.join("x.png").to_str().unwrap(),
            ],
            Duration::from_secs(30),
        );
        let stderr = String::from_utf8_lossy(&out.stderr).to_string();
        assert_eq!(out.status.code(), Some(2), "{stderr}");
        assert!(stderr.contains(why), "{stderr}");
    };
    let report = dir.join("replay-video-run-report.json");
    std::fs::write(&report, r.to_string()).unwrap();
    refused(&report, "is not an MCAP recording");
    let bytes = std::fs::read(&mcap_path).unwrap();
    let cut = dir.join("cut.mcap");
    std::fs::write(&cut, &bytes[..64]).unwrap();
    refused(&cut, "holds no robot pose");
    // Cut in the middle: what it holds replays, and it says so.
    let half = dir.join("half.mcap");
    std::fs::write(&half, &bytes[..bytes.len() / 2]).unwrap();
    let out = e2e::coordinator(
        &[
            "replay",
            half.to_str().unwrap(),
            "--figure",
            dir.join("half.png").to_str().unwrap(),
        ],
        Duration::from_secs(30),
    );
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(stderr.contains("ends early"), "{stderr}");
}
