//! The run's `--record` file, whichever format its name asks for: a path
//! ending in `.mcap` gets the MCAP recording ([`super::mcap_recorder`]),
//! any other the trajectory CSV ([`super::recorder`]). Both stream as the
//! run goes and survive a full disk the same way.

use super::mcap_recorder::{Event, McapRecorder, RecordingHeader};
use super::recorder::Recorder;
use crate::output::WriteError;
use planner::formation::Formation;
use std::path::Path;
use swarm_msgs::Pose;

/// An open recording.
pub enum Recording {
    Csv(Recorder),
    Mcap(McapRecorder),
}

/// Whether `path` names an MCAP recording (by its extension).
pub fn is_mcap(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("mcap"))
}

impl Recording {
    /// Opens `path`: MCAP (with `header`) or CSV.
    pub fn create(path: &Path, header: &RecordingHeader) -> Result<Self, WriteError> {
        if is_mcap(path) {
            Ok(Self::Mcap(McapRecorder::create(path, header)?))
        } else {
            Ok(Self::Csv(Recorder::create(path)?))
        }
    }

    /// One step: every robot's pose.
    pub fn step(&mut self, poses: &[Pose]) {
        match self {
            Self::Csv(r) => r.record(poses),
            Self::Mcap(r) => r.record(poses),
        }
    }

    /// A formation handed out (MCAP only).
    pub fn formation(&self, t_s: f64, f: &Formation, stopped: &[usize]) {
        if let Self::Mcap(r) = self {
            r.formation(t_s, f, stopped);
        }
    }

    /// An event (MCAP only).
    pub fn event(&self, e: Event) {
        if let Self::Mcap(r) = self {
            r.event(e);
        }
    }

    /// A handle on the MCAP recording (for the session's fault hook).
    pub fn mcap(&self) -> Option<McapRecorder> {
        match self {
            Self::Mcap(r) => Some(r.clone()),
            Self::Csv(_) => None,
        }
    }

    /// Closes the recording (the MCAP one with the report attached); the
    /// error that stopped it early, if one did.
    pub fn finish(self, report_json: Option<&[u8]>) -> Result<(), String> {
        match self {
            Self::Csv(r) => r.finish(),
            Self::Mcap(r) => r.finish(report_json),
        }
    }
}
