//! A recording read back whole: what `coordinator run --record RUN.mcap`
//! wrote ([`crate::runtime::mcap_recorder`]), as a timeline that the
//! replay figure, video and page look moments up in.
//!
//! One pass over the file's records (chunks decompressed on the way), so
//! a file without a summary section (a coordinator killed with SIGKILL)
//! reads the same as a finished one, up to its last whole chunk.

use crate::runtime::mcap_schemas as fx;
use crate::scenario::Scenario;
use mcap::records::Record;
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::Path;
use swarm_msgs::{Arena, Edge, Vec2};

/// Why a file cannot be replayed.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    #[error("cannot read {path}: {source}; check the path")]
    Read {
        path: String,
        source: std::io::Error,
    },
    #[error(
        "{path} is not an MCAP recording ({why}): give a file that `coordinator run --record RUN.mcap` wrote"
    )]
    NotMcap { path: String, why: String },
    #[error(
        "{path} holds no robot pose{cut}: record a run with `coordinator run --record RUN.mcap` and let it run for at least one step"
    )]
    NoPoses { path: String, cut: String },
}

/// The formation handed out at one assignment epoch, as
/// `/formation/assignment` carries it.
#[derive(Debug, Clone, Default)]
pub struct Epoch {
    pub epoch: u64,
    /// When it was handed out, simulated seconds.
    pub time_s: f64,
    /// The same, as the recording's log time (nanoseconds).
    pub log_time: u64,
    /// The drawn targets `Q`, in the drawing's frame, metres.
    pub targets: Vec<Vec2>,
    /// Where the robots are sent (the targets placed), metres.
    pub placed: Vec<Vec2>,
    pub edges: Vec<Edge>,
    /// The robot that holds each target.
    pub robot_for_target: Vec<usize>,
    /// Robots not needed, and where they park.
    pub parking: Vec<(usize, Vec2)>,
    /// Robots whose agent is gone.
    pub stopped: Vec<usize>,
}

/// One thing that happened (`/events`): a fault, a respawn, a re-plan,
/// the formation handed out, convergence, the end.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Event {
    pub time_s: f64,
    pub kind: String,
    pub process: String,
    pub robot: Option<usize>,
    pub epoch: u64,
    pub text: String,
}

/// The whole recording.
#[derive(Debug, Clone, Default)]
pub struct Timeline {
    /// Robots in the swarm (one pose channel each).
    pub robots: usize,
    /// Each recorded step's log time (nanoseconds of simulated time), rising.
    pub step_times: Vec<u64>,
    /// Every robot's `[x, y, theta]` at each step (`poses[step][robot]`);
    /// a robot missing from a step keeps its pose of the step before.
    pub poses: Vec<Vec<[f64; 3]>>,
    /// The formations, in time order.
    pub epochs: Vec<Epoch>,
    /// Everything that happened, in time order.
    pub events: Vec<Event>,
    /// The resolved scenario as TOML (empty when the run had none).
    pub scenario_toml: String,
    /// The program that recorded it.
    pub version: String,
    /// The final report (none when the run was cut short).
    pub report: Option<Value>,
    /// The sketch file's bytes (PNG or JPEG), if recorded.
    pub sketch: Option<Vec<u8>>,
    /// Why reading stopped before the file's end, if it did (a file cut
    /// short by a killed coordinator).
    pub cut_short: Option<String>,
}

fn vec2(v: &Value) -> Option<Vec2> {
    Some(Vec2::new(v.get(0)?.as_f64()?, v.get(1)?.as_f64()?))
}

fn ids(v: &Value) -> Vec<usize> {
    v.as_array()
        .map(|a| {
            a.iter()
                .filter_map(|x| x.as_u64().map(|k| k as usize))
                .collect()
        })
        .unwrap_or_default()
}

impl Epoch {
    /// A `sketchswarm.Formation` message logged at `log_time`.
    fn from_json(v: &Value, log_time: u64) -> Self {
        let list = |k: &str| v[k].as_array().cloned().unwrap_or_default();
        let points = |k: &str| list(k).iter().filter_map(vec2).collect();
        Self {
            epoch: v["epoch"].as_u64().unwrap_or(0),
            time_s: log_time as f64 * 1e-9,
            log_time,
            targets: points("targets"),
            placed: points("placed"),
            edges: list("edges")
                .iter()
                .filter_map(|e| {
                    Some(Edge {
                        i: e.get(0)?.as_u64()? as usize,
                        j: e.get(1)?.as_u64()? as usize,
                        desired_distance: e.get(2)?.as_f64()?,
                    })
                })
                .collect(),
            robot_for_target: ids(&v["robot_for_target"]),
            parking: list("parking")
                .iter()
                .filter_map(|p| Some((p.get(0)?.as_u64()? as usize, vec2(p.get(1)?)?)))
                .collect(),
            stopped: ids(&v["stopped"]),
        }
    }
}

/// The heading of a unit quaternion about z.
fn yaw(q: &Value) -> f64 {
    let (z, w) = (
        q["z"].as_f64().unwrap_or(0.0),
        q["w"].as_f64().unwrap_or(1.0),
    );
    2.0 * z.atan2(w)
}

/// The robot of a `/robot/K/pose` topic.
fn pose_robot(topic: &str) -> Option<usize> {
    topic
        .strip_prefix("/robot/")?
        .strip_suffix("/pose")?
        .parse()
        .ok()
}

impl Timeline {
    /// Reads the recording at `path`.
    pub fn open(path: &Path) -> Result<Self, ReplayError> {
        let bytes = std::fs::read(path).map_err(|source| ReplayError::Read {
            path: path.display().to_string(),
            source,
        })?;
        Self::from_bytes(&bytes, &path.display().to_string())
    }

    /// Reads a recording from its bytes; `name` is how errors call it.
    pub fn from_bytes(bytes: &[u8], name: &str) -> Result<Self, ReplayError> {
        let not_mcap = |why: String| ReplayError::NotMcap {
            path: name.to_string(),
            why,
        };
        if !bytes.starts_with(mcap::MAGIC) {
            return Err(not_mcap(if bytes.is_empty() {
                "the file is empty".into()
            } else {
                "it does not start with MCAP's magic bytes".into()
            }));
        }
        let records =
            mcap::read::ChunkFlattener::new(bytes).map_err(|e| not_mcap(e.to_string()))?;
        let mut tl = Timeline::default();
        let mut topics: BTreeMap<u16, String> = BTreeMap::new();
        // Poses grouped by log time: one step per time.
        let mut steps: BTreeMap<u64, BTreeMap<usize, [f64; 3]>> = BTreeMap::new();
        for r in records {
            let r = match r {
                Ok(r) => r,
                Err(e) => {
                    tl.cut_short = Some(e.to_string());
                    break;
                }
            };
            match r {
                Record::Channel(c) => {
                    topics.insert(c.id, c.topic);
                }
                Record::Message { header, data } => {
                    let Some(topic) = topics.get(&header.channel_id) else {
                        continue;
                    };
                    tl.message(topic, header.log_time, &data, &mut steps);
                }
                Record::Metadata(meta) => {
                    let get = |k: &str| meta.metadata.get(k).cloned().unwrap_or_default();
                    match meta.name.as_str() {
                        "scenario" => {
                            tl.scenario_toml = get("scenario_toml");
                            tl.version = get("version");
                        }
                        "report" => {
                            tl.report = serde_json::from_str(&get("report_json")).ok();
                        }
                        _ => {}
                    }
                }
                _ => {}
            }
        }
        tl.robots = steps
            .values()
            .filter_map(|s| s.keys().next_back())
            .max()
            .map_or(0, |k| k + 1);
        if tl.robots == 0 {
            return Err(ReplayError::NoPoses {
                path: name.to_string(),
                cut: tl
                    .cut_short
                    .as_ref()
                    .map_or(String::new(), |e| format!(" (it ends early: {e})")),
            });
        }
        // Carry each robot's pose forward over steps it is missing from
        // (and back over the first ones, before it was first seen).
        let first: Vec<[f64; 3]> = (0..tl.robots)
            .map(|k| {
                steps
                    .values()
                    .find_map(|s| s.get(&k).copied())
                    .unwrap_or([0.0; 3])
            })
            .collect();
        let mut last = first;
        for (t, s) in steps {
            for (&k, &p) in &s {
                last[k] = p;
            }
            tl.step_times.push(t);
            tl.poses.push(last.clone());
        }
        tl.epochs.sort_by_key(|e| e.log_time);
        tl.events.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
        Ok(tl)
    }

    /// One message on `topic`, logged at `t` (nanoseconds).
    fn message(
        &mut self,
        topic: &str,
        t: u64,
        data: &[u8],
        steps: &mut BTreeMap<u64, BTreeMap<usize, [f64; 3]>>,
    ) {
        let json = || serde_json::from_slice::<Value>(data).unwrap_or_default();
        if let Some(k) = pose_robot(topic) {
            // Robots beyond the swarm's limit are no robot of this program.
            if k >= swarm_msgs::limits::MAX_ROBOTS {
                return;
            }
            let v = json();
            let p = &v["pose"]["position"];
            if let (Some(x), Some(y)) = (p["x"].as_f64(), p["y"].as_f64()) {
                let theta = yaw(&v["pose"]["orientation"]);
                steps.entry(t).or_default().insert(k, [x, y, theta]);
            }
            return;
        }
        match topic {
            fx::ASSIGNMENT_TOPIC => self.epochs.push(Epoch::from_json(&json(), t)),
            fx::EVENTS_TOPIC => {
                let v = json();
                self.events.push(Event {
                    time_s: v["time_s"].as_f64().unwrap_or(t as f64 * 1e-9),
                    kind: v["kind"].as_str().unwrap_or("").to_string(),
                    process: v["process"].as_str().unwrap_or("").to_string(),
                    robot: v["robot"].as_u64().map(|k| k as usize),
                    epoch: v["epoch"].as_u64().unwrap_or(0),
                    text: v["text"].as_str().unwrap_or("").to_string(),
                });
            }
            fx::SKETCH_TOPIC => {
                use base64::Engine;
                self.sketch = json()["data"]
                    .as_str()
                    .and_then(|d| base64::engine::general_purpose::STANDARD.decode(d).ok());
            }
            _ => {}
        }
    }

    /// The recorded scenario, if it parses.
    pub fn scenario(&self) -> Option<Scenario> {
        if self.scenario_toml.is_empty() {
            return None;
        }
        Scenario::from_toml(&self.scenario_toml, "the recording").ok()
    }

    /// The arena the run had (the scenario's, else the default).
    pub fn arena(&self) -> Arena {
        self.scenario()
            .and_then(|s| s.arena)
            .and_then(|[w, h]| Arena::centered(w, h).ok())
            .unwrap_or_default()
    }

    /// Simulated seconds of the first and the last step.
    pub fn span_s(&self) -> (f64, f64) {
        let s = |t: Option<&u64>| t.map_or(0.0, |&t| t as f64 * 1e-9);
        (s(self.step_times.first()), s(self.step_times.last()))
    }

    /// The last step at or before `at` seconds (the first step when `at`
    /// is before it; the last when `at` is `None`).
    pub fn step_at(&self, at: Option<f64>) -> usize {
        let Some(at) = at else {
            return self.step_times.len() - 1;
        };
        let limit = fx::nanos(at);
        self.step_times
            .partition_point(|&t| t <= limit)
            .saturating_sub(1)
    }

    /// Whether any step is at or before `at` seconds.
    pub fn has_step_by(&self, at: f64) -> bool {
        self.step_times.first().is_some_and(|&t| t <= fx::nanos(at))
    }

    /// The step's simulated time, seconds.
    pub fn time_of(&self, step: usize) -> f64 {
        self.step_times[step] as f64 * 1e-9
    }

    /// The formation in force at `step` (the last handed out by then).
    pub fn epoch_at(&self, step: usize) -> Option<&Epoch> {
        let t = self.step_times[step];
        let n = self.epochs.partition_point(|e| e.log_time <= t);
        n.checked_sub(1).map(|i| &self.epochs[i])
    }

    /// The faults (`kind` "fault"), in time order.
    pub fn faults(&self) -> impl Iterator<Item = &Event> {
        self.events.iter().filter(|e| e.kind == "fault")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_that_is_not_mcap_is_named_as_such() {
        let e = Timeline::from_bytes(b"step,time_s\n0,0\n", "x.csv").unwrap_err();
        let text = e.to_string();
        assert!(text.contains("x.csv is not an MCAP recording"), "{text}");
        assert!(text.contains("magic"), "{text}");
        let e = Timeline::from_bytes(b"", "empty.mcap").unwrap_err();
        assert!(e.to_string().contains("the file is empty"), "{e}");
    }

    #[test]
    fn a_recording_cut_before_any_pose_says_so() {
        // The magic and nothing else: cut short at once.
        let e = Timeline::from_bytes(mcap::MAGIC, "cut.mcap").unwrap_err();
        let text = e.to_string();
        assert!(text.contains("cut.mcap holds no robot pose"), "{text}");
    }

    /// What the run's own recorder writes comes back: poses per step
    /// (headings too), the formation with its time and stopped robots,
    /// the fault, the scenario and the report.
    #[test]
    fn a_recording_written_by_the_recorder_reads_back() {
        use crate::runtime::mcap_recorder::{Event as RecEvent, McapRecorder, RecordingHeader};
        use planner::formation::Formation;
        use swarm_msgs::{Law, Pose};
        let dir = std::env::temp_dir().join(format!("sketchswarm-timeline-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("run.mcap");
        let header = RecordingHeader {
            scenario_toml: "robots = 3\narena = [4.0, 2.0]\n".into(),
            version: "test".into(),
            robots: 3,
            diameter: 0.11,
            ..RecordingHeader::default()
        };
        let rec = McapRecorder::create(&path, &header).unwrap();
        let step = |k: u64| -> Vec<Pose> {
            (0..3)
                .map(|r| Pose {
                    step: k,
                    time_s: k as f64 * 0.033,
                    x: r as f64 + 0.01 * k as f64,
                    y: -0.5,
                    theta: 0.25 * r as f64,
                    robot: r,
                    ..Pose::default()
                })
                .collect()
        };
        rec.record(&step(0));
        let q = |x: f64, y: f64| Vec2::new(x, y);
        let f = Formation {
            epoch: 1,
            law: Law::Guarded,
            targets: vec![q(0.0, 0.0), q(1.0, 0.0)],
            placed: vec![q(0.5, 0.5), q(1.5, 0.5)],
            edges: vec![Edge {
                i: 0,
                j: 1,
                desired_distance: 1.0,
            }],
            robot_for_target: vec![0, 1],
            parking: Vec::new(),
            routes: Vec::new(),
            rotation_deg: 0.0,
            arena: Arena::default(),
            gain: 1.0,
            displacement_gain: 1.0,
            max_speed: 0.2,
        };
        rec.formation(0.033, &f, &[2]);
        rec.record(&step(1));
        rec.record(&step(2));
        rec.event(RecEvent {
            time_s: 0.05,
            step: 1,
            kind: "fault".into(),
            process: "agent".into(),
            robot: Some(2),
            epoch: 1,
            text: "agent 2 died".into(),
        });
        rec.finish(Some(br#"{"converged": true}"#)).unwrap();

        let tl = Timeline::open(&path).unwrap();
        let _ = std::fs::remove_dir_all(&dir);
        assert_eq!(tl.robots, 3);
        assert_eq!(tl.step_times.len(), 3);
        assert!(tl.cut_short.is_none(), "{:?}", tl.cut_short);
        let p = tl.poses[2][1];
        assert!((p[0] - 1.02).abs() < 1e-12 && (p[1] + 0.5).abs() < 1e-12);
        assert!((p[2] - 0.25).abs() < 1e-12, "heading {}", p[2]);
        assert!(tl.epoch_at(0).is_none(), "before the first formation");
        let e = tl.epoch_at(1).expect("the formation from its step on");
        assert_eq!((e.epoch, e.stopped.clone()), (1, vec![2]));
        assert_eq!(e.placed[1], q(1.5, 0.5));
        assert_eq!(tl.faults().count(), 1);
        assert_eq!(tl.faults().next().unwrap().robot, Some(2));
        assert_eq!(tl.arena().width(), 4.0, "the scenario's arena");
        assert_eq!(tl.report.as_ref().unwrap()["converged"], true);
        assert_eq!(tl.step_at(Some(0.04)), 1);
        assert_eq!(tl.step_at(None), 2);
    }

    #[test]
    fn headings_come_back_from_quaternions() {
        let h = 0.7_f64 / 2.0;
        let q = serde_json::json!({"x": 0.0, "y": 0.0, "z": h.sin(), "w": h.cos()});
        assert!((yaw(&q) - 0.7).abs() < 1e-12);
        assert_eq!(pose_robot("/robot/12/pose"), Some(12));
        assert_eq!(pose_robot("/robot/12/cmd"), None);
    }
}
