//! The schemas of the MCAP recording's channels and the messages on them,
//! as JSON (message encoding `json`, schema encoding `jsonschema`).
//!
//! The `foxglove.*` schemas are Foxglove's own message types, written out
//! with the field names and meanings Foxglove documents for them
//! (`PoseInFrame`, `SceneUpdate`, `CompressedImage`, `Log`), so the
//! Foxglove app draws them without a plugin: poses and scene entities in a
//! 3D panel, the sketch in an Image panel, the log in a Log panel. The
//! `sketchswarm.*` schemas are this program's own structured channels
//! (commands, the formation of each epoch, events), which the Raw Messages,
//! Plot and Table panels show.

use base64::Engine;
use serde_json::{Value, json};
use swarm_msgs::{Pose, Vec2};

/// The frame every position is in: the arena, metres, x right, y up.
pub const FRAME: &str = "arena";

/// Schema names, as the reader (and Foxglove) sees them.
pub const POSE_IN_FRAME: &str = "foxglove.PoseInFrame";
pub const SCENE_UPDATE: &str = "foxglove.SceneUpdate";
pub const COMPRESSED_IMAGE: &str = "foxglove.CompressedImage";
pub const LOG: &str = "foxglove.Log";
pub const COMMAND: &str = "sketchswarm.Command";
pub const FORMATION: &str = "sketchswarm.Formation";
pub const EVENT: &str = "sketchswarm.Event";

/// The topics.
pub fn pose_topic(robot: usize) -> String {
    format!("/robot/{robot}/pose")
}
pub fn cmd_topic(robot: usize) -> String {
    format!("/robot/{robot}/cmd")
}
pub const ROBOTS_TOPIC: &str = "/robots";
pub const SKETCH_TOPIC: &str = "/sketch";
pub const TARGETS_TOPIC: &str = "/formation/targets";
pub const PLACED_TOPIC: &str = "/formation/placed";
pub const GRAPH_TOPIC: &str = "/formation/graph";
pub const ASSIGNMENT_TOPIC: &str = "/formation/assignment";
pub const LOG_TOPIC: &str = "/log";
pub const EVENTS_TOPIC: &str = "/events";

const TIME: &str = r#"{"type":"object","title":"time","properties":{"sec":{"type":"integer","minimum":0},"nsec":{"type":"integer","minimum":0,"maximum":999999999}}}"#;
const VECTOR3: &str = r#"{"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"}}}"#;
const QUATERNION: &str = r#"{"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"},"w":{"type":"number"}}}"#;
const COLOR: &str = r#"{"type":"object","properties":{"r":{"type":"number"},"g":{"type":"number"},"b":{"type":"number"},"a":{"type":"number"}}}"#;

/// A pose: position and orientation.
fn pose_schema() -> String {
    format!(
        r#"{{"type":"object","properties":{{"position":{VECTOR3},"orientation":{QUATERNION}}}}}"#
    )
}

/// The JSON schema text of `name` (one of the names above).
pub fn schema(name: &str) -> String {
    let pose = pose_schema();
    match name {
        POSE_IN_FRAME => format!(
            r#"{{"title":"foxglove.PoseInFrame","description":"A timestamped pose for an object or reference frame in 3D space","type":"object","properties":{{"timestamp":{TIME},"frame_id":{{"type":"string"}},"pose":{pose}}}}}"#
        ),
        SCENE_UPDATE => {
            let cylinder = format!(
                r#"{{"type":"object","properties":{{"pose":{pose},"size":{VECTOR3},"bottom_scale":{{"type":"number"}},"top_scale":{{"type":"number"}},"color":{COLOR}}}}}"#
            );
            let sphere = format!(
                r#"{{"type":"object","properties":{{"pose":{pose},"size":{VECTOR3},"color":{COLOR}}}}}"#
            );
            let arrow = format!(
                r#"{{"type":"object","properties":{{"pose":{pose},"shaft_length":{{"type":"number"}},"shaft_diameter":{{"type":"number"}},"head_length":{{"type":"number"}},"head_diameter":{{"type":"number"}},"color":{COLOR}}}}}"#
            );
            let line = format!(
                r#"{{"type":"object","properties":{{"type":{{"type":"integer","description":"0 LINE_STRIP, 1 LINE_LOOP, 2 LINE_LIST"}},"pose":{pose},"thickness":{{"type":"number"}},"scale_invariant":{{"type":"boolean"}},"points":{{"type":"array","items":{VECTOR3}}},"color":{COLOR},"colors":{{"type":"array","items":{COLOR}}},"indices":{{"type":"array","items":{{"type":"integer"}}}}}}}}"#
            );
            let text = format!(
                r#"{{"type":"object","properties":{{"pose":{pose},"billboard":{{"type":"boolean"}},"font_size":{{"type":"number"}},"scale_invariant":{{"type":"boolean"}},"color":{COLOR},"text":{{"type":"string"}}}}}}"#
            );
            let entity = format!(
                r#"{{"type":"object","properties":{{"timestamp":{TIME},"frame_id":{{"type":"string"}},"id":{{"type":"string"}},"lifetime":{TIME},"frame_locked":{{"type":"boolean"}},"metadata":{{"type":"array","items":{{"type":"object","properties":{{"key":{{"type":"string"}},"value":{{"type":"string"}}}}}}}},"arrows":{{"type":"array","items":{arrow}}},"cubes":{{"type":"array","items":{sphere}}},"spheres":{{"type":"array","items":{sphere}}},"cylinders":{{"type":"array","items":{cylinder}}},"lines":{{"type":"array","items":{line}}},"triangles":{{"type":"array"}},"texts":{{"type":"array","items":{text}}},"models":{{"type":"array"}}}}}}"#
            );
            format!(
                r#"{{"title":"foxglove.SceneUpdate","description":"An update to the entities displayed in a 3D scene","type":"object","properties":{{"deletions":{{"type":"array","items":{{"type":"object","properties":{{"timestamp":{TIME},"type":{{"type":"integer"}},"id":{{"type":"string"}}}}}}}},"entities":{{"type":"array","items":{entity}}}}}}}"#
            )
        }
        COMPRESSED_IMAGE => format!(
            r#"{{"title":"foxglove.CompressedImage","description":"A compressed image","type":"object","properties":{{"timestamp":{TIME},"frame_id":{{"type":"string"}},"data":{{"type":"string","contentEncoding":"base64"}},"format":{{"type":"string"}}}}}}"#
        ),
        LOG => format!(
            r#"{{"title":"foxglove.Log","description":"A log message","type":"object","properties":{{"timestamp":{TIME},"level":{{"type":"integer","description":"0 UNKNOWN, 1 DEBUG, 2 INFO, 3 WARNING, 4 ERROR, 5 FATAL"}},"message":{{"type":"string"}},"name":{{"type":"string"}},"file":{{"type":"string"}},"line":{{"type":"integer"}}}}}}"#
        ),
        COMMAND => r#"{"title":"sketchswarm.Command","description":"The wheel command the sim applied to one robot in one step (after limits)","type":"object","properties":{"step":{"type":"integer"},"time_s":{"type":"number"},"robot":{"type":"integer"},"v":{"type":"number","description":"m/s"},"w":{"type":"number","description":"rad/s"},"halted":{"type":"boolean"}}}"#.to_string(),
        FORMATION => r#"{"title":"sketchswarm.Formation","description":"The formation handed out at one assignment epoch","type":"object","properties":{"epoch":{"type":"integer"},"time_s":{"type":"number"},"targets":{"type":"array","description":"drawn targets [x, y], metres"},"placed":{"type":"array","description":"where the robots are sent [x, y]"},"edges":{"type":"array","description":"[i, j, d_ij] over target indices"},"robot_for_target":{"type":"array","items":{"type":"integer"}},"parking":{"type":"array","description":"[robot, [x, y]]"},"stopped":{"type":"array","items":{"type":"integer"},"description":"robots whose agent is gone"}}}"#.to_string(),
        EVENT => r#"{"title":"sketchswarm.Event","description":"Something that happened to the run: start, fault, respawn, replan, converged, end","type":"object","properties":{"time_s":{"type":"number"},"step":{"type":"integer"},"kind":{"type":"string"},"process":{"type":"string"},"robot":{"type":["integer","null"]},"epoch":{"type":"integer"},"text":{"type":"string"}}}"#.to_string(),
        other => panic!("no schema named {other}"),
    }
}

/// A simulated time as Foxglove's `time`.
pub fn time(t_s: f64) -> Value {
    let ns = nanos(t_s);
    json!({"sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000})
}

/// Simulated seconds as the recording's log time, nanoseconds.
pub fn nanos(t_s: f64) -> u64 {
    (t_s.max(0.0) * 1e9).round() as u64
}

fn point(x: f64, y: f64) -> Value {
    json!({"x": x, "y": y, "z": 0.0})
}

/// A heading about z as a quaternion.
fn yaw(theta: f64) -> Value {
    let h = theta / 2.0;
    json!({"x": 0.0, "y": 0.0, "z": h.sin(), "w": h.cos()})
}

fn pose_at(x: f64, y: f64, theta: f64) -> Value {
    json!({"position": point(x, y), "orientation": yaw(theta)})
}

fn color(r: f64, g: f64, b: f64, a: f64) -> Value {
    json!({"r": r, "g": g, "b": b, "a": a})
}

/// One robot's pose as `foxglove.PoseInFrame`.
pub fn pose_in_frame(p: &Pose) -> Value {
    json!({
        "timestamp": time(p.time_s),
        "frame_id": FRAME,
        "pose": pose_at(p.x, p.y, p.theta),
    })
}

/// One robot's applied command as `sketchswarm.Command`.
pub fn command(p: &Pose) -> Value {
    json!({
        "step": p.step,
        "time_s": p.time_s,
        "robot": p.robot,
        "v": p.v,
        "w": p.w,
        "halted": p.flags & Pose::FLAG_HALTED != 0,
    })
}

/// What a robot is doing, for its colour in the scene.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// Holds a target.
    Formation,
    /// Not needed: parked.
    Parked,
    /// Its agent is gone: it stands still.
    Stopped,
}

/// Every robot as a disc with a heading arrow (`foxglove.SceneUpdate`),
/// coloured by `role(robot)`.
pub fn robots_scene(poses: &[Pose], diameter: f64, role: impl Fn(usize) -> Role) -> Value {
    let t = poses.first().map_or(0.0, |p| p.time_s);
    let mut cylinders = Vec::with_capacity(poses.len());
    let mut arrows = Vec::with_capacity(poses.len());
    let mut texts = Vec::with_capacity(poses.len());
    for p in poses {
        let c = match role(p.robot as usize) {
            Role::Formation => color(0.12, 0.47, 0.71, 1.0),
            Role::Parked => color(0.6, 0.6, 0.6, 1.0),
            Role::Stopped => color(0.05, 0.05, 0.05, 1.0),
        };
        cylinders.push(json!({
            "pose": pose_at(p.x, p.y, p.theta),
            "size": {"x": diameter, "y": diameter, "z": 0.04},
            "bottom_scale": 1.0, "top_scale": 1.0, "color": c,
        }));
        arrows.push(json!({
            "pose": {"position": {"x": p.x, "y": p.y, "z": 0.05}, "orientation": yaw(p.theta)},
            "shaft_length": diameter * 0.5, "shaft_diameter": 0.01,
            "head_length": diameter * 0.25, "head_diameter": 0.03,
            "color": color(1.0, 1.0, 1.0, 1.0),
        }));
        // The robot's id above its disc, as the page and the figures show it.
        texts.push(json!({
            "pose": {"position": {"x": p.x, "y": p.y, "z": 0.1}, "orientation": yaw(0.0)},
            "billboard": true, "font_size": 14.0, "scale_invariant": true,
            "color": color(0.0, 0.0, 0.0, 1.0), "text": p.robot.to_string(),
        }));
    }
    scene(
        "robots",
        t,
        json!({"cylinders": cylinders, "arrows": arrows, "texts": texts}),
    )
}

/// Points as small spheres (drawn or placed targets).
pub fn points_scene(id: &str, t_s: f64, points: &[Vec2], rgba: [f64; 4]) -> Value {
    let spheres: Vec<Value> = points
        .iter()
        .map(|q| {
            json!({
                "pose": pose_at(q.x, q.y, 0.0),
                "size": {"x": 0.06, "y": 0.06, "z": 0.06},
                "color": color(rgba[0], rgba[1], rgba[2], rgba[3]),
            })
        })
        .collect();
    scene(id, t_s, json!({"spheres": spheres}))
}

/// The formation graph as a line list between the placed targets.
pub fn graph_scene(t_s: f64, placed: &[Vec2], edges: &[swarm_msgs::Edge]) -> Value {
    let mut points = Vec::with_capacity(edges.len() * 2);
    for e in edges {
        for k in [e.i, e.j] {
            if let Some(q) = placed.get(k) {
                points.push(point(q.x, q.y));
            }
        }
    }
    let line = json!({
        "type": 2, "pose": pose_at(0.0, 0.0, 0.0), "thickness": 0.01,
        "scale_invariant": false, "points": points,
        "color": color(0.85, 0.37, 0.01, 1.0), "colors": [], "indices": [],
    });
    scene("graph", t_s, json!({"lines": [line]}))
}

/// One entity with the given primitives, replacing the entity of that id.
fn scene(id: &str, t_s: f64, primitives: Value) -> Value {
    let mut entity = json!({
        "timestamp": time(t_s),
        "frame_id": FRAME,
        "id": id,
        "lifetime": {"sec": 0, "nsec": 0},
        "frame_locked": false,
        "metadata": [],
        "arrows": [], "cubes": [], "spheres": [], "cylinders": [],
        "lines": [], "triangles": [], "texts": [], "models": [],
    });
    if let (Some(e), Value::Object(p)) = (entity.as_object_mut(), primitives) {
        e.extend(p);
    }
    json!({"deletions": [], "entities": [entity]})
}

/// The sketch file as `foxglove.CompressedImage` (`format` "png" or "jpeg").
pub fn compressed_image(t_s: f64, bytes: &[u8]) -> Value {
    let format = if bytes.starts_with(&[0xff, 0xd8]) {
        "jpeg"
    } else {
        "png"
    };
    json!({
        "timestamp": time(t_s),
        "frame_id": "sketch",
        "data": base64::engine::general_purpose::STANDARD.encode(bytes),
        "format": format,
    })
}

/// Foxglove's log levels.
#[derive(Debug, Clone, Copy)]
pub enum Level {
    Info = 2,
    Warning = 3,
    Error = 4,
}

/// A `foxglove.Log` line.
pub fn log(t_s: f64, level: Level, message: &str) -> Value {
    json!({
        "timestamp": time(t_s),
        "level": level as u8,
        "message": message,
        "name": "coordinator",
        "file": "",
        "line": 0,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_schema_is_json_and_titled_by_its_name() {
        for name in [
            POSE_IN_FRAME,
            SCENE_UPDATE,
            COMPRESSED_IMAGE,
            LOG,
            COMMAND,
            FORMATION,
            EVENT,
        ] {
            let v: Value = serde_json::from_str(&schema(name)).unwrap_or_else(|e| {
                panic!("{name}: {e}");
            });
            assert_eq!(v["title"], name);
            assert_eq!(v["type"], "object");
        }
    }

    #[test]
    fn a_pose_carries_its_heading_as_a_unit_quaternion_about_z() {
        let p = Pose {
            step: 3,
            time_s: 1.25,
            x: 0.5,
            y: -0.25,
            theta: std::f64::consts::FRAC_PI_2,
            robot: 4,
            ..Pose::default()
        };
        let v = pose_in_frame(&p);
        assert_eq!(v["timestamp"]["sec"], 1);
        assert_eq!(v["timestamp"]["nsec"], 250_000_000);
        let q = &v["pose"]["orientation"];
        let (z, w) = (q["z"].as_f64().unwrap(), q["w"].as_f64().unwrap());
        assert!((z * z + w * w - 1.0).abs() < 1e-12);
        assert!((2.0 * z.atan2(w) - p.theta).abs() < 1e-12);
        assert_eq!(v["pose"]["position"]["x"], 0.5);
    }

    #[test]
    fn the_robots_scene_draws_each_robot_with_its_id() {
        let poses: Vec<Pose> = (0..3)
            .map(|k| Pose {
                robot: k,
                x: f64::from(k),
                ..Pose::default()
            })
            .collect();
        let v = robots_scene(&poses, 0.11, |k| {
            if k == 2 {
                Role::Stopped
            } else {
                Role::Formation
            }
        });
        let e = &v["entities"][0];
        assert_eq!(e["frame_id"], FRAME);
        assert_eq!(e["cylinders"].as_array().unwrap().len(), 3);
        let texts: Vec<&str> = e["texts"]
            .as_array()
            .unwrap()
            .iter()
            .map(|t| t["text"].as_str().unwrap())
            .collect();
        assert_eq!(texts, ["0", "1", "2"]);
        assert_eq!(e["texts"][1]["pose"]["position"]["x"], 1.0);
        assert_eq!(e["cylinders"][2]["color"]["r"], 0.05);
    }
}
