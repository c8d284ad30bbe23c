//! What the replay page gets of a recording (`GET /api/replay`), built
//! once when the server starts: every step's time and poses, each
//! formation with the step it took effect at, how the drawing was placed
//! onto it and its outline, the events, the report, the scenario and the
//! sketch's ink.

use super::outline::outline;
use crate::replay::drawing::Drawing;
use crate::replay::timeline::{Epoch, Timeline};
use serde_json::{Value, json};

/// Ink points sent at most (the page draws each as a faint disc).
pub const INK_POINTS: usize = 12_000;

/// Pose numbers (3 per robot per step) sent at most; a longer recording
/// sends every n-th step.
pub const MAX_POSE_NUMBERS: usize = 6_000_000;

/// Rounds to 0.1 mm (metres) or 1e-4 rad, as the live frames do.
fn r4(v: f64) -> f64 {
    (v * 1e4).round() / 1e4
}

fn point(p: &swarm_msgs::Vec2) -> [f64; 2] {
    [p.x, p.y]
}

/// How the drawn targets `Q` were turned and shifted onto the placed ones
/// (the least-squares rigid fit, exact for a rigid placement), as the live
/// page's `placement`.
fn placement(e: &Epoch) -> Value {
    match planner::align::align(&e.targets, &e.placed) {
        Ok(a) => json!({"rotation_deg": a.theta_deg(), "translation": [a.tau.x, a.tau.y]}),
        Err(_) => Value::Null,
    }
}

/// One formation as the page draws it (the live page's formation JSON,
/// plus the step it took effect at and the stopped robots).
fn epoch_view(tl: &Timeline, e: &Epoch, drawing: Option<&Drawing>) -> Value {
    let from_step = tl.step_times.partition_point(|&t| t < e.log_time);
    let outline = drawing.map_or_else(Vec::new, |d| outline(&d.gray, &d.transform, &e.targets));
    json!({
        "epoch": e.epoch,
        "time_s": e.time_s,
        "from_step": from_step,
        "formation": {
            "epoch": e.epoch,
            "targets": e.targets.iter().map(point).collect::<Vec<_>>(),
            "placed": e.placed.iter().map(point).collect::<Vec<_>>(),
            "edges": e.edges.iter().map(|d| json!([d.i, d.j, d.desired_distance])).collect::<Vec<_>>(),
            "robot_for_target": e.robot_for_target,
            "parking": e.parking.iter().map(|(r, q)| json!([r, point(q)])).collect::<Vec<_>>(),
        },
        "stopped": e.stopped,
        "placement": placement(e),
        "outline": outline,
    })
}

/// The whole recording as the page reads it.
pub fn replay_json(tl: &Timeline) -> Value {
    let drawing = Drawing::of(tl);
    let every = (tl.step_times.len() * tl.robots * 3)
        .div_ceil(MAX_POSE_NUMBERS)
        .max(1);
    let mut kept: Vec<usize> = (0..tl.step_times.len()).step_by(every).collect();
    if kept.last() != Some(&(tl.step_times.len() - 1)) {
        kept.push(tl.step_times.len() - 1);
    }
    let times: Vec<f64> = kept.iter().map(|&s| tl.time_of(s)).collect();
    let poses: Vec<Vec<f64>> = kept
        .iter()
        .map(|&s| tl.poses[s].iter().flat_map(|p| p.map(r4)).collect())
        .collect();
    // The page's step numbers are positions in `kept`.
    let mut epochs: Vec<Value> = tl
        .epochs
        .iter()
        .map(|e| epoch_view(tl, e, drawing.as_ref()))
        .collect();
    for e in &mut epochs {
        let from = e["from_step"].as_u64().unwrap_or(0) as usize;
        e["from_step"] = kept.partition_point(|&s| s < from).into();
    }
    let ink: Vec<[f64; 2]> = drawing.as_ref().map_or_else(Vec::new, |d| {
        d.ink(INK_POINTS)
            .iter()
            .map(|p| [r4(p.x), r4(p.y)])
            .collect()
    });
    json!({
        "robots": tl.robots,
        "every": every,
        "times": times,
        "poses": poses,
        "epochs": epochs,
        "events": tl.events,
        "report": tl.report,
        "scenario_toml": tl.scenario_toml,
        "version": tl.version,
        "ink": ink,
        "cut_short": tl.cut_short,
    })
}
