//! What a run writes at its end: the JSON report (`--report`), through
//! [`crate::output`]. The recordings made as it goes are in
//! [`super::recorder`] (CSV) and [`super::mcap_recorder`] (MCAP).

use serde::Serialize;
use std::path::Path;
use swarm_msgs::{Edge, Vec2};

/// The `--report` JSON of `coordinator run`.
#[derive(Debug, Clone, Serialize, Default)]
pub struct RunReport {
    pub converged: bool,
    /// Robots in the swarm (N).
    pub robots: usize,
    /// Targets in the formation (n <= N).
    pub targets: usize,
    /// Simulated time when the run ended, seconds.
    pub sim_time_s: f64,
    /// Simulated time when the criterion was first met for good.
    pub convergence_time_s: Option<f64>,
    pub wall_time_s: f64,
    pub steps: u64,
    pub max_edge_error_m: f64,
    /// Rotation of the realized shape against the drawn one, degrees.
    pub rotation_deg: f64,
    /// Translation of the realized shape against the drawn one, metres.
    pub translation_m: Vec2,
    pub alignment_rms_m: f64,
    pub reflected: bool,
    pub contacts: u64,
    pub rejected_commands: u64,
    pub clamped_commands: u64,
    /// Drawn target positions Q, metres.
    pub target_positions: Vec<Vec2>,
    /// Final positions of the assigned robots, in target order.
    pub final_positions: Vec<Vec2>,
    /// Robot id holding each target.
    pub assignment: Vec<usize>,
    /// [[i, j, d_ij], ...] over target indices.
    pub edges: Vec<Edge>,
    pub law: String,
    pub graph: String,
    pub mode: String,
    pub seed: u64,
    pub swarm: String,
    pub sim_pid: u32,
    pub agent_pids: Vec<u32>,
    /// Step latency (sim publishes poses -> last command in), microseconds.
    pub step_latency_p50_us: u64,
    pub step_latency_p99_us: u64,
    /// Why the run ended, in plain words.
    pub outcome: String,
    /// SIGINT or SIGTERM ended the run (exit status 130).
    pub interrupted: bool,
    /// The assignment epoch in force at the end: 1 plus the re-formations
    /// (after faults, and after a stuck re-formed swarm was planned again).
    pub epoch: u64,
    /// Every process that died during the run.
    pub faults: Vec<super::faults::FaultRecord>,
    /// Why the `--record` trajectory stopped early (a full disk), if it did;
    /// the file then holds every whole step up to that point.
    pub recording_error: Option<String>,
    /// Wall-clock seconds from starting the processes until the sim and
    /// every agent had answered a first step.
    pub startup_s: f64,
    /// The resolved scenario the run was made from (`--again REPORT`
    /// repeats it), null when none was given.
    pub scenario: Option<serde_json::Value>,
    /// The program's version and commit.
    pub version: String,
    /// SHA-256 of the sketch file, hex.
    pub sketch_sha256: String,
    #[serde(flatten)]
    pub cost: super::cost::CostFigures,
    /// A storyboard's frames, one entry each in the order formed (with
    /// `--loop`, every pass); empty for one drawing. The fields above are
    /// the whole run's (`converged`: every frame formed), their shape
    /// fields the last frame's.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub frames: Vec<FrameReport>,
    /// The travel along `--path` once formed (docs/path.md); absent
    /// without one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub travel: Option<TravelReport>,
}

/// How the formed shape travelled along `--path` (docs/path.md). Errors
/// are measured at every step of the motion, from its start until the
/// shape arrived at the path's end (or the run ended).
#[derive(Debug, Clone, Serialize, Default, PartialEq)]
pub struct TravelReport {
    /// The path's file.
    pub path: String,
    /// `--speed`, m/s, and `--turn-with-path`.
    pub speed_mps: f64,
    pub turn_with_path: bool,
    /// Length of the path followed (kept off the walls), metres, and how
    /// far keeping off the walls moved the given path.
    pub path_length_m: f64,
    pub wall_shift_m: f64,
    /// The straight way from where the shape formed to the path's start.
    pub approach_m: f64,
    /// The shape's total turn along the path, degrees (0 without
    /// `--turn-with-path`).
    pub turn_deg: f64,
    /// The assignment epoch of the motion.
    pub epoch: u64,
    /// Simulated times: the motion started, its centroid reached the path,
    /// the reference ended, the shape arrived at the end (None: it did not).
    pub started_s: f64,
    pub on_path_s: f64,
    pub reference_end_s: f64,
    pub arrived_s: Option<f64>,
    /// The shape's centroid's distance to the path, metres: the largest
    /// and the mean over the steps on the path (after the approach).
    pub centroid_error_max_m: f64,
    pub centroid_error_mean_m: f64,
    /// The centroid's largest distance to where the reference had it at
    /// the same moment, metres (how far it lagged).
    pub lag_max_m: f64,
    /// The worst edge error while moving: the largest over every step
    /// of the motion of the largest | |p_i - p_j| - d_ij | over the edges.
    pub edge_error_max_m: f64,
    /// Contacts during the motion.
    pub contacts: u64,
    /// Both goals met: centroid within [`TRAVEL_GOAL_M`] of the path and
    /// every edge within it of its length, at every step, and arrived.
    pub goals_met: bool,
    /// Why the travel ended, in plain words.
    pub outcome: String,
}

/// The travel's goal for both errors, metres (issue 18).
pub const TRAVEL_GOAL_M: f64 = 0.05;

impl TravelReport {
    /// The line `run` prints for the travel.
    pub fn summary(&self) -> String {
        format!(
            "travel along {}: {:.2} m at {:.2} m/s{}, {}; centroid within {:.4} m of the path (mean {:.4} m), worst edge error {:.4} m while moving, contacts {}: {}",
            self.path,
            self.path_length_m,
            self.speed_mps,
            if self.turn_with_path {
                format!(", turning {:.0} deg with it", self.turn_deg)
            } else {
                String::new()
            },
            self.outcome,
            self.centroid_error_max_m,
            self.centroid_error_mean_m,
            self.edge_error_max_m,
            self.contacts,
            if self.goals_met {
                format!("both within {TRAVEL_GOAL_M} m")
            } else {
                format!("NOT both within {TRAVEL_GOAL_M} m")
            }
        )
    }
}

/// One frame of a storyboard run (docs/storyboard.md).
#[derive(Debug, Clone, Serialize, Default, PartialEq)]
pub struct FrameReport {
    /// Its place in the storyboard, from 0, and the pass (from 0; more
    /// than one with `--loop`).
    pub frame: usize,
    pub pass: usize,
    /// The sketch file or the text it was made from.
    pub drawing: String,
    /// Every edge within 0.025 m for the hold time.
    pub converged: bool,
    /// The run's time limit (or a signal) ended it before it formed: the
    /// last frame of a `--loop` run.
    pub cut_short: bool,
    pub targets: usize,
    /// Simulated time when its assignment went out, seconds.
    pub started_s: f64,
    /// Simulated seconds from then until the criterion was first met for
    /// good (None: not formed).
    pub time_to_form_s: Option<f64>,
    /// Simulated time when the next frame started (or the run ended).
    pub ended_s: f64,
    pub max_edge_error_m: f64,
    /// The realized shape against the drawing, when the frame ended.
    pub rotation_deg: f64,
    pub translation_m: Vec2,
    pub reflected: bool,
    /// Contacts during this frame.
    pub contacts: u64,
    /// Robots of the previous frame's shape that are in this one's too
    /// (the continuity of the transition; the first frame: 0).
    pub kept_in_shape: usize,
    /// The assignment epoch it went out as.
    pub epoch: u64,
}

impl FrameReport {
    /// The line `run` prints for the frame.
    pub fn summary(&self) -> String {
        let formed = match (self.converged, self.cut_short, self.time_to_form_s) {
            (true, _, Some(t)) => format!("formed in {t:.1} s"),
            (_, true, _) => "cut short by the time limit".to_string(),
            _ => "NOT formed".to_string(),
        };
        format!(
            "frame {}{} ({}): {formed}, {} targets, rotation {:.2} deg, translation ({:+.3}, {:+.3}) m, max edge error {:.4} m, reflected {}, contacts {}, {} kept in the shape",
            self.frame + 1,
            if self.pass > 0 {
                format!(" pass {}", self.pass + 1)
            } else {
                String::new()
            },
            self.drawing,
            self.targets,
            self.rotation_deg,
            self.translation_m.x,
            self.translation_m.y,
            self.max_edge_error_m,
            self.reflected,
            self.contacts,
            self.kept_in_shape
        )
    }
}

pub use crate::output::WriteError;

/// Writes a result file through [`crate::output::write`] (atomic replace
/// for regular files, in place for devices and FIFOs, `-` for stdout).
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), WriteError> {
    crate::output::write(path, "the file", bytes)
}

impl RunReport {
    /// What `run`, `demo` and `attach` print at the end: one line, after
    /// one line per frame of a storyboard.
    pub fn summary(&self) -> String {
        let mut out = String::new();
        for f in &self.frames {
            out.push_str(&f.summary());
            out.push('\n');
        }
        if let Some(t) = &self.travel {
            out.push_str(&t.summary());
            out.push('\n');
        }
        out.push_str(&self.whole());
        out
    }

    /// The one line of the whole run.
    fn whole(&self) -> String {
        let storyboard = match self.frames.as_slice() {
            [] => String::new(),
            frames => format!(
                "storyboard of {} frames ({} formed): ",
                frames.iter().map(|f| f.frame).max().unwrap_or(0) + 1,
                frames.iter().filter(|f| f.converged).count()
            ),
        };
        format!(
            "{storyboard}{}: {} robots, {} targets, {:.1} s simulated in {:.1} s, rotation {:.2} deg, translation ({:+.3}, {:+.3}) m, max edge error {:.4} m, reflected {}, contacts {}",
            if self.converged {
                "converged"
            } else {
                "NOT converged"
            },
            self.robots,
            self.targets,
            self.sim_time_s,
            self.wall_time_s,
            self.rotation_deg,
            self.translation_m.x,
            self.translation_m.y,
            self.max_edge_error_m,
            self.reflected,
            self.contacts
        )
    }

    pub fn write(&self, path: &Path) -> Result<(), WriteError> {
        let json = serde_json::to_vec_pretty(self).expect("a report always serializes");
        crate::output::write(path, "the run report", &json)
    }
}

pub use super::recorder::{RECORD_FLUSH_EVERY, RECORD_HEADER, Recorder};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_storyboard_summary_has_a_line_per_frame_then_the_whole_run() {
        let frame = |frame, pass, converged, cut_short| FrameReport {
            frame,
            pass,
            drawing: format!("f{frame}.png"),
            converged,
            cut_short,
            time_to_form_s: converged.then_some(2.5),
            ..FrameReport::default()
        };
        let r = RunReport {
            converged: true,
            frames: vec![
                frame(0, 0, true, false),
                frame(1, 0, true, false),
                frame(0, 1, false, true),
            ],
            ..RunReport::default()
        };
        let text = r.summary();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 4, "{text}");
        assert!(
            lines[0].starts_with("frame 1 (f0.png): formed in 2.5 s"),
            "{text}"
        );
        assert!(
            lines[1].starts_with("frame 2 (f1.png): formed in 2.5 s"),
            "{text}"
        );
        assert!(
            lines[2].starts_with("frame 1 pass 2 (f0.png): cut short"),
            "{text}"
        );
        assert!(
            lines[3].starts_with("storyboard of 2 frames (2 formed): converged"),
            "{text}"
        );
        // One drawing: the one line, as before.
        let one = RunReport::default().summary();
        assert!(
            one.starts_with("NOT converged") && !one.contains('\n'),
            "{one}"
        );
    }
}
