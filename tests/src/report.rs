//! Reading what a run wrote (its JSON report) and the checks many tests
//! make on it.

use serde_json::Value;
use std::process::Output;

/// Reads a JSON file written by a run.
pub fn read_json(path: &std::path::Path) -> Value {
    let text = std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("{} not written: {e}", path.display()));
    serde_json::from_str(&text).expect("valid JSON")
}

/// The report's assignment: the robot holding each target.
pub fn assignment(r: &Value) -> Vec<u64> {
    r["assignment"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap())
        .collect()
}

/// The report's faults of one kind of process (`agent`, `sim`, ...).
pub fn faults<'a>(r: &'a Value, process: &str) -> Vec<&'a Value> {
    r["faults"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|f| f["process"] == process)
        .collect()
}

/// The process exited with status 0; else fails with its stderr.
#[track_caller]
pub fn assert_success(out: &Output) {
    assert!(
        out.status.success(),
        "exit {:?}; stderr:\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The swarm took the shape: converged, not mirrored, no robot touched
/// another.
#[track_caller]
pub fn assert_formed(r: &Value) {
    assert_eq!(r["converged"], true, "report: {r:#}");
    assert_eq!(r["reflected"], false, "mirrored: {r:#}");
    assert_eq!(r["contacts"], 0, "robots touched: {r:#}");
}

/// [`assert_formed`] by `robots` robots, each with its own agent process,
/// every edge within 0.025 m of its length.
#[track_caller]
pub fn assert_formed_by(r: &Value, robots: u64) {
    assert_formed(r);
    assert_eq!(r["robots"], robots);
    assert!(r["max_edge_error_m"].as_f64().unwrap() <= 0.025 + 1e-9);
    assert_eq!(r["agent_pids"].as_array().unwrap().len() as u64, robots);
}

/// After agent `robot` was killed, the survivors re-formed: the run
/// converged, unmirrored, with that one agent fault, and the dead robot
/// holds no target. The fault.
#[track_caller]
pub fn assert_reformed_without(r: &Value, robot: u64) -> &Value {
    assert_eq!(r["converged"], true, "{r:#}");
    assert_eq!(r["reflected"], false);
    let faults = faults(r, "agent");
    assert_eq!(faults.len(), 1, "{r:#}");
    assert_eq!(faults[0]["robot"], robot);
    let assignment = assignment(r);
    assert!(
        !assignment.contains(&robot),
        "dead robot still assigned: {assignment:?}"
    );
    faults[0]
}

/// The centroid of the report's `final_positions` (every robot's).
pub fn final_centroid(r: &Value) -> (f64, f64) {
    let finals = r["final_positions"]
        .as_array()
        .unwrap_or_else(|| panic!("no final_positions: {r:#}"));
    let n = finals.len() as f64;
    let coord = |p: &Value, i: usize| {
        p[i].as_f64()
            .unwrap_or_else(|| panic!("not a position: {p}"))
    };
    finals.iter().fold((0.0, 0.0), |(x, y), p| {
        (x + coord(p, 0) / n, y + coord(p, 1) / n)
    })
}

/// A run that travelled along a path and stands whole at its end `end`:
/// formed, the travel's goals met with no contact, the centroid of every
/// robot within 0.03 m of `end`, and every edge within 0.025 m. A robot
/// that missed the motion (one beyond a bridge, say) would have stayed
/// behind, moving the centroid and stretching its edges.
#[track_caller]
pub fn assert_travelled_whole_to(r: &Value, end: (f64, f64)) {
    assert_eq!(r["converged"], true, "{r:#}");
    let t = &r["travel"];
    assert_eq!(t["goals_met"], true, "{t:#}");
    assert_eq!(t["contacts"], 0, "{t:#}");
    let (cx, cy) = final_centroid(r);
    assert!(
        (cx - end.0).abs() < 0.03 && (cy - end.1).abs() < 0.03,
        "the shape ended at ({cx}, {cy}), not at {end:?}"
    );
    let edge = r["max_edge_error_m"].as_f64().unwrap_or(f64::NAN);
    assert!(edge <= 0.025, "an edge {edge} m off at the end: {r:#}");
}
