//! `coordinator replay RUN.mcap --figure OUT.png --at SECONDS`: one moment
//! of a recorded run, drawn with the run figure: every robot where it was
//! at that simulated time, the formation in force then (targets aligned
//! onto the robots, its edges), the paths so far, parked and stopped
//! robots, and the recorded sketch's ink faintly under them. Reads a file
//! cut short by a killed coordinator too, up to its last whole chunk.

use crate::figure::{RunFigure, draw_run_figure};
use crate::scenario::Scenario;
use clap::{Args, ValueEnum};
use planner::align::align;
use planner::targets::TargetMode;
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::PathBuf;
use swarm_msgs::{Arena, Edge, Vec2};

#[derive(Debug, Clone, Args)]
#[command(
    after_help = "Examples:\n  coordinator run --scenario examples/scenarios/letter_a_faults.toml --record run.mcap\n  coordinator replay run.mcap --figure at2.png --at 2.5\n  coordinator replay run.mcap --figure end.png"
)]
pub struct ReplayArgs {
    /// The recording (`coordinator run --record RUN.mcap`).
    pub recording: PathBuf,
    /// Draw the moment here (.png or .svg).
    #[arg(long)]
    pub figure: PathBuf,
    /// The moment, simulated seconds (default: the recording's last).
    #[arg(long, value_parser = super::values::seconds_or_zero, allow_negative_numbers = true)]
    pub at: Option<f64>,
}

/// The formation in force, as `/formation/assignment` carries it.
#[derive(Debug, Clone, Default)]
struct Epoch {
    epoch: u64,
    targets: Vec<Vec2>,
    edges: Vec<Edge>,
    robot_for_target: Vec<usize>,
    parking: Vec<usize>,
    stopped: Vec<usize>,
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
    fn from_json(v: &Value) -> Self {
        let list = |k: &str| v[k].as_array().cloned().unwrap_or_default();
        Self {
            epoch: v["epoch"].as_u64().unwrap_or(0),
            targets: list("targets").iter().filter_map(vec2).collect(),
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
                .filter_map(|p| p.get(0)?.as_u64().map(|k| k as usize))
                .collect(),
            stopped: ids(&v["stopped"]),
        }
    }
}

/// What the recording says up to the moment.
#[derive(Default)]
struct Moment {
    poses: BTreeMap<usize, [f64; 3]>,
    paths: BTreeMap<usize, Vec<Vec2>>,
    epoch: Option<Epoch>,
    sketch: Option<Vec<u8>>,
    scenario: Option<Scenario>,
    /// The last pose's time.
    time_s: f64,
}

fn yaw(q: &Value) -> f64 {
    let (z, w) = (
        q["z"].as_f64().unwrap_or(0.0),
        q["w"].as_f64().unwrap_or(1.0),
    );
    2.0 * z.atan2(w)
}

fn read(bytes: &[u8], at: Option<f64>) -> anyhow::Result<Moment> {
    let mut m = Moment::default();
    let limit = at.map_or(u64::MAX, crate::runtime::mcap_schemas::nanos);
    let stream = mcap::MessageStream::new(bytes)
        .map_err(|e| anyhow::anyhow!("not an MCAP recording: {e}"))?;
    let mut counts: BTreeMap<usize, u64> = BTreeMap::new();
    for msg in stream {
        // A file cut short (a killed coordinator) ends in an error.
        let Ok(msg) = msg else { break };
        let topic = msg.channel.topic.as_str();
        if topic == "/sketch" {
            let v: Value = serde_json::from_slice(&msg.data).unwrap_or_default();
            use base64::Engine;
            m.sketch = v["data"]
                .as_str()
                .and_then(|d| base64::engine::general_purpose::STANDARD.decode(d).ok());
            continue;
        }
        if msg.log_time > limit {
            continue;
        }
        if topic == "/formation/assignment" {
            let v: Value = serde_json::from_slice(&msg.data).unwrap_or_default();
            m.epoch = Some(Epoch::from_json(&v));
        } else if let Some(k) = topic
            .strip_prefix("/robot/")
            .and_then(|t| t.strip_suffix("/pose"))
            .and_then(|k| k.parse::<usize>().ok())
        {
            let v: Value = serde_json::from_slice(&msg.data).unwrap_or_default();
            let p = &v["pose"]["position"];
            let (Some(x), Some(y)) = (p["x"].as_f64(), p["y"].as_f64()) else {
                continue;
            };
            let theta = yaw(&v["pose"]["orientation"]);
            m.poses.insert(k, [x, y, theta]);
            let n = counts.entry(k).or_default();
            if n.is_multiple_of(3) {
                m.paths.entry(k).or_default().push(Vec2::new(x, y));
            }
            *n += 1;
            m.time_s = m.time_s.max(msg.log_time as f64 * 1e-9);
        }
    }
    if let Ok(records) = mcap::read::ChunkFlattener::new(bytes) {
        for r in records {
            let Ok(r) = r else { break };
            if let mcap::records::Record::Metadata(meta) = r
                && meta.name == "scenario"
                && let Some(text) = meta.metadata.get("scenario_toml")
                && !text.is_empty()
            {
                m.scenario = Scenario::from_toml(text, "the recording").ok();
            }
        }
    }
    Ok(m)
}

/// The recorded sketch's ink in the targets' frame, metres: the sketch
/// extracted again with the recorded scenario's options (none without a
/// scenario or a sketch).
fn ink(m: &Moment, arena: Arena) -> Vec<Vec2> {
    let (Some(bytes), Some(s)) = (&m.sketch, &m.scenario) else {
        return Vec::new();
    };
    let mut p = planner::targets::TargetParams {
        d_min: s.d_min.unwrap_or(0.35),
        max_targets: s.robots.unwrap_or(20),
        arena,
        margin: planner::scaling::DEFAULT_MARGIN,
        mode: s
            .targets
            .as_deref()
            .and_then(|t| TargetMode::from_str(t, false).ok())
            .unwrap_or_default(),
        ..planner::targets::TargetParams::default()
    };
    if let Some(sigma) = s.sigma {
        p.sigma = sigma;
    }
    match planner::targets::sketch_to_targets(bytes, &planner::sketch::DecodeLimits::default(), &p)
    {
        Ok((gray, e)) => planner::strokes::ink_points(&gray, &e.transform),
        Err(_) => Vec::new(),
    }
}

pub fn run(args: &ReplayArgs) -> anyhow::Result<()> {
    crate::figure::check_path(&args.figure)?;
    let bytes = std::fs::read(&args.recording)
        .map_err(|e| anyhow::anyhow!("cannot read {}: {e}", args.recording.display()))?;
    let m = read(&bytes, args.at)?;
    anyhow::ensure!(
        !m.poses.is_empty(),
        "{} holds no robot pose{}: give an --at within the run",
        args.recording.display(),
        args.at
            .map_or(String::new(), |t| format!(" at or before {t} s"))
    );
    let arena = m
        .scenario
        .as_ref()
        .and_then(|s| s.arena)
        .and_then(|[w, h]| Arena::centered(w, h).ok())
        .unwrap_or_default();
    let f = m.epoch.clone().unwrap_or_default();
    let at = |r: &usize| m.poses.get(r).map(|p| Vec2::new(p[0], p[1]));
    let finals: Vec<[f64; 3]> = f
        .robot_for_target
        .iter()
        .map(|r| m.poses.get(r).copied().unwrap_or([0.0; 3]))
        .collect();
    let realized: Vec<Vec2> = finals.iter().map(|p| Vec2::new(p[0], p[1])).collect();
    let ink = ink(&m, arena);
    let (aligned, ink) = match align(&f.targets, &realized) {
        Ok(a) => (
            f.targets.iter().map(|q| a.apply(*q)).collect(),
            ink.iter().map(|q| a.apply(*q)).collect(),
        ),
        Err(_) => (f.targets.clone(), ink),
    };
    let paths: Vec<Vec<Vec2>> = f
        .robot_for_target
        .iter()
        .map(|r| m.paths.get(r).cloned().unwrap_or_default())
        .collect();
    let parked: Vec<Vec2> = f.parking.iter().filter_map(at).collect();
    let stopped: Vec<Vec2> = f.stopped.iter().filter_map(at).collect();
    draw_run_figure(
        &RunFigure {
            arena,
            targets_aligned: &aligned,
            edges: &f.edges,
            final_poses: &finals,
            robot_ids: &f.robot_for_target,
            paths: &paths,
            parked: &parked,
            stopped: &stopped,
            ink: &ink,
            title: format!(
                "t = {:.2} s, assignment {}: {} robots in the shape, {} stopped",
                m.time_s,
                f.epoch,
                f.robot_for_target.len(),
                f.stopped.len()
            ),
        },
        &args.figure,
    )?;
    eprintln!(
        "{}: the moment at {:.3} s (assignment {}, {} robots in the shape, {} stopped) drawn in {}",
        args.recording.display(),
        m.time_s,
        f.epoch,
        f.robot_for_target.len(),
        f.stopped.len(),
        args.figure.display()
    );
    Ok(())
}
