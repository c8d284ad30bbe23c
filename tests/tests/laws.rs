//! A formation law chosen by name: `agent --law NAME` and
//! `coordinator run --agent-law NAME` refuse a name they do not know (and
//! list the ones they do), and the example law written from scratch
//! (examples/laws/rendezvous.rs) really drives the robots of a real run:
//! they gather, closer together than any edge of the drawing asks, which
//! the shape's laws never do.

use e2e::{binary, coordinator, letter_a, run_report, scratch, serial};
use serde_json::Value;
use std::time::Duration;

const ROBOTS: usize = 7;

#[test]
fn an_unknown_law_is_refused_with_the_names_known() {
    let out = e2e::Guard::spawn(
        std::process::Command::new(binary("agent"))
            .args(["--id", "0", "--swarm", "laws-unknown", "--law", "nope"])
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped()),
    )
    .wait_output(Duration::from_secs(20));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    for name in ["assigned", "paper", "guarded", "rendezvous"] {
        assert!(err.contains(name), "{name} not listed: {err}");
    }
    let out = coordinator(
        &[
            "run",
            "--sketch",
            &letter_a(),
            "--robots",
            "3",
            "--agent-law",
            "nope",
        ],
        Duration::from_secs(20),
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("rendezvous") && err.contains("guarded"),
        "{err}"
    );
}

/// `[x, y]` of a report's point.
fn point(v: &Value) -> [f64; 2] {
    [v[0].as_f64().unwrap(), v[1].as_f64().unwrap()]
}

/// Root-mean-square distance of `points` from their centroid, metres.
fn spread(points: &[[f64; 2]]) -> f64 {
    let n = points.len() as f64;
    let c = points
        .iter()
        .fold([0.0, 0.0], |a, p| [a[0] + p[0] / n, a[1] + p[1] / n]);
    (points
        .iter()
        .map(|p| (p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2))
        .sum::<f64>()
        / n)
        .sqrt()
}

/// Every robot's position at the first step of a `--record` CSV
/// (`step,time_s,robot,x,y,theta,v,w`).
fn first_positions(csv: &str) -> Vec<[f64; 2]> {
    let mut out = Vec::new();
    for line in csv.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        if f[0] != "0" {
            break;
        }
        out.push([f[3].parse().unwrap(), f[4].parse().unwrap()]);
    }
    out
}

#[test]
fn the_rendezvous_example_gathers_the_swarm_instead_of_forming_the_shape() {
    let _serial = serial();
    let dir = scratch("laws-rendezvous");
    let record = dir.join("run.csv");
    let swarm = format!("laws-rdv-{}", std::process::id());
    let (r, out) = run_report(
        "laws-rendezvous-run",
        &[
            "--sketch",
            &letter_a(),
            "--robots",
            &ROBOTS.to_string(),
            "--swarm",
            &swarm,
            "--agent-law",
            "rendezvous",
            "--max-sim-time",
            "25",
            "--record",
            record.to_str().unwrap(),
        ],
        Duration::from_secs(240),
    );
    let err = String::from_utf8_lossy(&out.stderr);
    // The law ignores the drawing's distances: the run does not form it.
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert_eq!(r["converged"], false, "{r:#}");
    assert_eq!(
        r["contacts"], 0,
        "the barrier still keeps them apart: {r:#}"
    );
    let finals: Vec<[f64; 2]> = r["final_positions"]
        .as_array()
        .unwrap()
        .iter()
        .map(point)
        .collect();
    assert_eq!(finals.len(), ROBOTS);
    let start = first_positions(&std::fs::read_to_string(&record).unwrap());
    assert_eq!(start.len(), ROBOTS);
    let (before, after) = (spread(&start), spread(&finals));
    assert!(
        after < 0.5 * before,
        "the swarm gathered: spread {before:.3} m at the start, {after:.3} m at the end"
    );
    // Closer together than the drawing: the shape's laws end with the
    // spread of the targets.
    let targets: Vec<[f64; 2]> = r["target_positions"]
        .as_array()
        .unwrap()
        .iter()
        .map(point)
        .collect();
    let shape = spread(&targets);
    assert!(
        after < 0.6 * shape,
        "spread {after:.3} m at the end, the drawing's {shape:.3} m: the robots did not gather"
    );
    eprintln!(
        "rendezvous: spread {before:.3} m at the start, {after:.3} m at the end, the drawing's {shape:.3} m, sim time {} s",
        r["sim_time_s"]
    );
}
