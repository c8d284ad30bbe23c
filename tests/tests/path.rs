//! A formed shape travelling along a path (`coordinator run --path`,
//! docs/path.md), with the real binaries in lockstep: the star forms,
//! travels along the bundled wave and meets both tracking goals (its
//! centroid within 0.05 m of the path and every edge within 0.05 m of its
//! length at every step of the motion), with no contact and not mirrored,
//! and ends at the path's end; a storyboard plays its three frames and
//! then its last frame travels the same way; robots whose agents run
//! beyond a bridge (`--remote`) get the motion and travel with the rest;
//! a path that cannot be followed is refused before anything starts.

use e2e::{coordinator, repo_root, run_report, scratch, serial, sketch};
use serde_json::Value;
use std::time::Duration;

const LIMIT: Duration = Duration::from_secs(240);

fn f64_of(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

fn wave() -> String {
    repo_root()
        .join("examples/paths/wave.csv")
        .display()
        .to_string()
}

#[test]
fn a_formed_star_travels_along_the_wave_within_both_goals() {
    let _serial = serial();
    let path = wave();
    let (r, out) = run_report(
        "path-wave",
        &[
            "--sketch",
            &sketch("star.png"),
            "--robots",
            "8",
            "--path",
            &path,
            "--hold",
            "0.5",
            "--mode",
            "lockstep",
        ],
        LIMIT,
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert_eq!(r["converged"], true, "{r:#}");
    assert_eq!(r["reflected"], false);
    assert_eq!(r["contacts"], 0, "robots touched: {r:#}");
    let t = &r["travel"];
    assert!(t.is_object(), "no travel in the report: {r:#}");
    let (centroid, edge) = (
        f64_of(&t["centroid_error_max_m"]),
        f64_of(&t["edge_error_max_m"]),
    );
    assert!(
        centroid <= 0.05,
        "centroid {centroid} m off the path: {t:#}"
    );
    assert!(
        edge <= 0.05,
        "an edge {edge} m off its length while moving: {t:#}"
    );
    assert_eq!(t["goals_met"], true, "{t:#}");
    assert_eq!(t["contacts"], 0, "{t:#}");
    // It moved the whole way: the wave is 1.66 m long, and the motion took
    // about that over 0.1 m/s after the shape formed.
    let length = f64_of(&t["path_length_m"]);
    assert!((length - 1.66).abs() < 0.02, "{t:#}");
    let started = f64_of(&t["started_s"]);
    assert!(started > 0.0 && started < f64_of(&t["on_path_s"]), "{t:#}");
    let arrived = f64_of(&t["arrived_s"]);
    assert!(
        arrived - f64_of(&t["on_path_s"]) >= length / 0.1 - 0.5,
        "{t:#}"
    );
    // And it stands at the path's end, (0.8, 0), in the drawn shape.
    let (cx, cy) = e2e::report::final_centroid(&r);
    assert!(
        (cx - 0.8).abs() < 0.03 && cy.abs() < 0.03,
        "the shape ended at ({cx}, {cy})"
    );
    assert!(f64_of(&r["max_edge_error_m"]) <= 0.025);
}

#[test]
fn a_path_that_cannot_be_followed_is_refused_before_anything_starts() {
    let dir = scratch("path-refused");
    let bad = dir.join("bad.csv");
    std::fs::write(&bad, "0,0\n0.5,zero\n").unwrap();
    let star = sketch("star.png");
    let wave = wave();
    let triangle = sketch("triangle.png");
    let cases: [(&[&str], &str); 3] = [
        (&["--path", bad.to_str().unwrap()], "line 2 of the path CSV"),
        (&["--path", &wave, "--speed", "0.5"], "--speed 0.5"),
        (
            &["--sketch", &triangle, "--loop", "--path", &wave],
            "--loop never comes to it",
        ),
    ];
    for (extra, says) in cases {
        let args = [&["run", "--sketch", &star, "--robots", "8"], extra].concat();
        let out = coordinator(&args, Duration::from_secs(30));
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{extra:?}: {stderr}");
        assert!(stderr.contains(says), "{extra:?}: {stderr}");
        assert!(!stderr.contains("swarm run"), "a swarm started: {stderr}");
    }
}

#[test]
fn a_storyboard_plays_its_frames_and_then_the_last_travels_along_the_wave() {
    let _serial = serial();
    let path = wave();
    let frames = ["house.png", "letter_a.png", "star.png"].map(sketch);
    let (r, out) = run_report(
        "path-board",
        &[
            "--sketch",
            &frames[0],
            "--sketch",
            &frames[1],
            "--sketch",
            &frames[2],
            "--robots",
            "8",
            "--path",
            &path,
            "--hold",
            "0.5",
            "--mode",
            "lockstep",
            "--max-sim-time",
            "240",
        ],
        LIMIT,
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert_eq!(r["converged"], true, "{r:#}");
    assert_eq!(r["contacts"], 0, "robots touched: {r:#}");
    // Every frame formed, in order, none mirrored.
    let played = r["frames"].as_array().expect("frames in the report");
    assert_eq!(played.len(), 3, "{r:#}");
    for (k, (f, drawing)) in played.iter().zip(&frames).enumerate() {
        assert_eq!(f["frame"], k, "{f:#}");
        assert_eq!(f["drawing"], drawing.as_str(), "{f:#}");
        assert_eq!(f["converged"], true, "frame {k}: {f:#}");
        assert_eq!(f["reflected"], false, "frame {k}: {f:#}");
    }
    // Then the last frame, the star, travelled along the wave within both
    // goals, setting off once it had formed.
    let t = &r["travel"];
    assert!(t.is_object(), "no travel in the report: {r:#}");
    assert_eq!(t["goals_met"], true, "{t:#}");
    assert_eq!(t["contacts"], 0, "{t:#}");
    let star = &played[2];
    let formed = f64_of(&star["started_s"]) + f64_of(&star["time_to_form_s"]);
    assert!(f64_of(&t["started_s"]) >= formed, "{t:#} {star:#}");
    assert!((f64_of(&t["path_length_m"]) - 1.66).abs() < 0.02, "{t:#}");
    let (cx, cy) = e2e::report::final_centroid(&r);
    assert!(
        (cx - 0.8).abs() < 0.03 && cy.abs() < 0.03,
        "the shape ended at ({cx}, {cy})"
    );
}

#[test]
fn remote_robots_get_the_motion_over_the_bridge_and_travel_with_the_rest() {
    let _serial = serial();
    let path = wave();
    let (r, out) = run_report(
        "path-remote",
        &[
            "--sketch",
            &sketch("star.png"),
            "--robots",
            "8",
            "--path",
            &path,
            "--remote",
            "1,4,6",
            "--hold",
            "0.5",
            "--mode",
            "lockstep",
        ],
        LIMIT,
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(r["faults"].as_array().unwrap().is_empty(), "{r:#}");
    // Every robot, the three beyond the bridge too, ended at the wave's
    // end, whole.
    e2e::report::assert_travelled_whole_to(&r, (0.8, 0.0));
}
