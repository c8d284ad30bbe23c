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
}

pub use crate::output::WriteError;

/// Writes a result file through [`crate::output::write`] (atomic replace
/// for regular files, in place for devices and FIFOs, `-` for stdout).
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), WriteError> {
    crate::output::write(path, "the file", bytes)
}

impl RunReport {
    /// The one line `run`, `demo` and `attach` print at the end.
    pub fn summary(&self) -> String {
        format!(
            "{}: {} robots, {} targets, {:.1} s simulated in {:.1} s, rotation {:.2} deg, translation ({:+.3}, {:+.3}) m, max edge error {:.4} m, reflected {}, contacts {}",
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
