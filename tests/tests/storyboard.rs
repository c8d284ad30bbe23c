//! Storyboards end to end (`coordinator run --sketch A --sketch B --sketch
//! C`), with the real binaries in lockstep: the swarm forms each frame in
//! order, each from where the last left it, with no contact and no frame
//! mirrored, and the report has one checked entry per frame; a scenario
//! lists the frames and its report repeats them; `--loop` plays them until
//! the time limit; typed texts are frames too; a storyboard where one
//! drawing is taken is refused.

use e2e::{coordinator, run_report, scratch, serial, sketch};
use serde_json::Value;
use std::time::Duration;

const LIMIT: Duration = Duration::from_secs(240);

/// The report's frames.
fn frames(r: &Value) -> &Vec<Value> {
    r["frames"]
        .as_array()
        .expect("a storyboard report has frames")
}

fn f64_of(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// Every frame formed, in order, unmirrored, without contact, each
/// starting where the one before ended; returns the frames.
#[track_caller]
fn assert_frames_formed_in_order<'a>(r: &'a Value, drawings: &[&str]) -> &'a Vec<Value> {
    assert_eq!(r["converged"], true, "{r:#}");
    assert_eq!(r["reflected"], false);
    assert_eq!(r["contacts"], 0, "robots touched: {r:#}");
    let fs = frames(r);
    assert_eq!(fs.len(), drawings.len(), "{r:#}");
    let mut previous_end = 0.0;
    for (k, (f, name)) in fs.iter().zip(drawings).enumerate() {
        assert_eq!(f["frame"], k as u64, "{f:#}");
        assert_eq!(f["pass"], 0);
        assert!(
            f["drawing"].as_str().unwrap().ends_with(name),
            "frame {k} is {} not {name}",
            f["drawing"]
        );
        assert_eq!(f["converged"], true, "frame {k}: {f:#}");
        assert_eq!(f["reflected"], false, "frame {k} mirrored: {f:#}");
        assert_eq!(f["contacts"], 0, "frame {k}: {f:#}");
        assert!(f64_of(&f["max_edge_error_m"]) <= 0.025 + 1e-9, "{f:#}");
        let (start, end) = (f64_of(&f["started_s"]), f64_of(&f["ended_s"]));
        let to_form = f64_of(&f["time_to_form_s"]);
        assert!(to_form > 0.0 && start + to_form <= end, "{f:#}");
        // The next frame forms from where this one stands: it starts
        // within a second of simulated time of the last one's end.
        assert!(
            start >= previous_end && start - previous_end < 1.0,
            "frame {k} started at {start} s, the last ended at {previous_end} s"
        );
        previous_end = end;
        assert_eq!(f["epoch"], k as u64 + 1, "one assignment epoch a frame");
    }
    fs
}

#[test]
fn a_storyboard_of_three_bundled_sketches_forms_each_frame_in_order() {
    let _serial = serial();
    let (house, star, triangle) = (
        sketch("house.png"),
        sketch("star.png"),
        sketch("triangle.png"),
    );
    let figure = scratch("storyboard-three-figures").join("board.png");
    let (r, out) = run_report(
        "storyboard-three",
        &[
            "--sketch",
            &house,
            "--sketch",
            &star,
            "--sketch",
            &triangle,
            "--robots",
            "10",
            "--hold",
            "0.5",
            "--mode",
            "lockstep",
            "--figure",
            figure.to_str().unwrap(),
        ],
        LIMIT,
    );
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let fs = assert_frames_formed_in_order(&r, &["house.png", "star.png", "triangle.png"]);
    assert_eq!(fs[0]["kept_in_shape"], 0, "the first frame keeps nobody");
    // Who forms each frame: the robots of the frame before (kept in the
    // shape), plus at most the spares of that frame. The house takes all
    // 10 robots, so the star's 8 all come from it.
    for k in [1, 2] {
        let kept = fs[k]["kept_in_shape"].as_u64().unwrap();
        let (before, now) = (
            fs[k - 1]["targets"].as_u64().unwrap(),
            fs[k]["targets"].as_u64().unwrap(),
        );
        assert!(kept <= before.min(now), "frame {k}: {:#}", fs[k]);
        assert!(kept + (10 - before) >= now, "frame {k}: {:#}", fs[k]);
    }
    assert_eq!(fs[1]["kept_in_shape"], fs[1]["targets"]);
    // The figure of the last frame, and one figure a frame beside it.
    for name in [
        "board.png",
        "board-frame1.png",
        "board-frame2.png",
        "board-frame3.png",
    ] {
        let png = std::fs::read(figure.with_file_name(name))
            .unwrap_or_else(|e| panic!("{name} not written: {e}"));
        assert!(
            png.starts_with(b"\x89PNG\r\n\x1a\n") && png.len() > 10_000,
            "{name}"
        );
    }
    // The whole run's shape is the last frame's.
    assert_eq!(r["targets"], fs[2]["targets"]);
    assert_eq!(r["epoch"], 3);
}

#[test]
fn a_scenario_lists_the_frames_and_its_report_repeats_them() {
    let _serial = serial();
    let dir = scratch("storyboard-scenario");
    let toml = dir.join("board.toml");
    std::fs::write(
        &toml,
        format!(
            "sketches = [{:?}, {:?}]\nrobots = 8\nhold = 0.5\nseed = 3\nmode = \"lockstep\"\n",
            sketch("square.png"),
            sketch("letter_a.png")
        ),
    )
    .unwrap();
    let (first, out) = run_report(
        "storyboard-scenario-run",
        &["--scenario", toml.to_str().unwrap()],
        LIMIT,
    );
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_frames_formed_in_order(&first, &["square.png", "letter_a.png"]);
    let listed = first["scenario"]["sketches"].as_array().unwrap();
    assert_eq!(listed.len(), 2, "{:#}", first["scenario"]);
    let saved = dir.join("first.json");
    std::fs::write(&saved, first.to_string()).unwrap();
    let (again, out) = run_report(
        "storyboard-scenario-again",
        &["--again", saved.to_str().unwrap()],
        LIMIT,
    );
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_frames_formed_in_order(&again, &["square.png", "letter_a.png"]);
    assert_eq!(again["sketch_sha256"], first["sketch_sha256"]);
    assert_eq!(again["scenario"]["sketches"], first["scenario"]["sketches"]);
    assert_eq!(again["scenario"]["hold"], 0.5);
}

#[test]
fn loop_plays_the_frames_again_until_the_time_limit() {
    let _serial = serial();
    let (r, out) = run_report(
        "storyboard-loop",
        &[
            "--sketch",
            &sketch("triangle.png"),
            "--sketch",
            &sketch("square.png"),
            "--robots",
            "6",
            "--hold",
            "0.3",
            "--loop",
            "--max-sim-time",
            "25",
        ],
        LIMIT,
    );
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(r["converged"], true, "{r:#}");
    let fs = frames(&r);
    assert!(fs.len() >= 4, "two passes in 25 s: {r:#}");
    for (k, f) in fs.iter().enumerate() {
        assert_eq!(f["frame"], (k % 2) as u64);
        assert_eq!(f["pass"], (k / 2) as u64);
        assert_eq!(f["reflected"], false, "{f:#}");
        assert_eq!(f["contacts"], 0, "{f:#}");
        if k + 1 < fs.len() {
            assert_eq!(f["converged"], true, "{f:#}");
        } else {
            // The time limit ends the run, most likely mid-frame.
            assert!(f["converged"] == true || f["cut_short"] == true, "{f:#}");
        }
    }
    assert!(f64_of(&r["sim_time_s"]) >= 25.0 - 1e-6);
}

#[test]
fn typed_texts_are_frames_too() {
    let _serial = serial();
    let (r, out) = run_report(
        "storyboard-texts",
        &[
            "--text",
            "L",
            "--text",
            "T",
            "--robots",
            "6",
            "--targets",
            "strokes",
            "--upright",
            "--hold",
            "0.3",
        ],
        LIMIT,
    );
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_frames_formed_in_order(&r, &["\"L\"", "\"T\""]);
    assert_eq!(r["scenario"]["texts"], serde_json::json!(["L", "T"]));
}

#[test]
fn one_drawing_where_a_storyboard_needs_more_and_two_where_one_is_taken_are_refused() {
    for (args, says) in [
        (
            vec![
                "run".to_string(),
                "--sketch".into(),
                sketch("star.png"),
                "--loop".into(),
            ],
            "give more than one drawing",
        ),
        (
            vec![
                "plan".to_string(),
                "--sketch".into(),
                sketch("star.png"),
                "--sketch".into(),
                sketch("square.png"),
            ],
            "takes one",
        ),
    ] {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let out = coordinator(&args, Duration::from_secs(30));
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(says), "{args:?}: {err}");
    }
}

#[test]
fn trials_run_storyboards_in_process_and_count_each_frame() {
    let files = [
        sketch("house.png"),
        sketch("star.png"),
        sketch("letter_a.png"),
    ]
    .join(",");
    let out = coordinator(
        &[
            "trials",
            "--storyboard",
            &files,
            "--trials",
            "6",
            "--robots",
            "12",
            "--quiet",
            "--json",
            "-",
        ],
        Duration::from_secs(120),
    );
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: Value = serde_json::from_slice(&out.stdout).expect("--json - is JSON");
    let s = &j["summary"];
    assert_eq!(s["sequences"], 6);
    assert_eq!(s["mirrored"], 0);
    let per_frame = s["frames"].as_array().unwrap();
    assert_eq!(per_frame.len(), 3);
    let records = j["records"].as_array().unwrap();
    assert_eq!(records.len(), 6);
    for (k, f) in per_frame.iter().enumerate() {
        // Each frame's counts add up to the sequences.
        let total: u64 = [
            "correct",
            "mirrored",
            "wrong_shape",
            "timeout",
            "errors",
            "not_reached",
        ]
        .iter()
        .map(|key| f[*key].as_u64().unwrap())
        .sum();
        assert_eq!(total, 6, "frame {k}: {f:#}");
        // ... and agree with the records.
        let correct = records
            .iter()
            .filter(|r| r["frames"][k]["outcome"] == "correct")
            .count() as u64;
        assert_eq!(f["correct"], correct);
    }
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("storyboard: frame=3 T=6"), "{err}");
    // The first sequence is the run with the same seed: its frames are the
    // three sketches in order.
    let first: Vec<&str> = records[0]["frames"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["sketch"].as_str().unwrap())
        .collect();
    assert_eq!(first, ["house", "star", "letter_a"]);
}
