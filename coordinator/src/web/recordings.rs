//! `coordinator serve --record DIR`: one MCAP recording per formation the
//! page asks for, `DIR/formation-0001.mcap`, `-0002`, ... (numbers go on
//! after the files already there, so a restarted server never overwrites
//! one). A file starts when a drawing is formed and ends when the next
//! drawing replaces it or the server stops; it holds what `coordinator run
//! --record x.mcap` holds (the drawing, every robot's pose each step, the
//! formation of each epoch, faults, the report attached) and opens in
//! `coordinator replay` and Foxglove the same way.

use super::tracker::FormationReport;
use super::upload::Planner;
use crate::output::WriteError;
use crate::runtime::mcap_recorder::{Event, McapRecorder, RecordingHeader};
use crate::scenario::Scenario;
use planner::formation::Formation;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, MutexGuard};
use swarm_msgs::Pose;

/// The drawing a formation comes from, as the page sent it.
#[derive(Debug, Clone)]
pub struct Drawing {
    /// The image's bytes (PNG or JPEG).
    pub image: Vec<u8>,
    /// The planner the drawing was planned with (its target mode).
    pub planner: Planner,
    pub upright: bool,
}

/// Why `--record DIR` cannot be used.
#[derive(Debug, thiserror::Error)]
#[error(
    "cannot record into {dir}: {source}. Give --record a directory you can write to (it is made if missing)"
)]
pub struct RecordDirError {
    dir: String,
    source: std::io::Error,
}

/// The recordings of one server's life.
pub struct Recordings {
    dir: PathBuf,
    next: u32,
    /// The recording of the formation in force; shared with the session's
    /// fault hook.
    current: Arc<Mutex<Option<Open>>>,
}

struct Open {
    recorder: McapRecorder,
    path: PathBuf,
    /// The formation's report, once it formed or ended.
    report: Option<Vec<u8>>,
}

/// The number after the highest `formation-NNNN.mcap` in `dir`.
fn next_number(dir: &Path) -> std::io::Result<u32> {
    let mut highest = 0;
    for entry in std::fs::read_dir(dir)? {
        let name = entry?.file_name();
        let Some(n) = name
            .to_str()
            .and_then(|n| n.strip_prefix("formation-"))
            .and_then(|n| n.strip_suffix(".mcap"))
            .and_then(|n| n.parse::<u32>().ok())
        else {
            continue;
        };
        highest = highest.max(n);
    }
    Ok(highest + 1)
}

fn lock(m: &Mutex<Option<Open>>) -> MutexGuard<'_, Option<Open>> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

impl Recordings {
    /// Makes `dir` if missing and checks it can be written to (a file is
    /// created and removed), so that a bad path is said at start-up.
    pub fn open(dir: &Path) -> Result<Self, RecordDirError> {
        let err = |source| RecordDirError {
            dir: dir.display().to_string(),
            source,
        };
        std::fs::create_dir_all(dir).map_err(err)?;
        let probe = dir.join(format!(".write-test-{}", std::process::id()));
        std::fs::write(&probe, b"").map_err(err)?;
        let _ = std::fs::remove_file(&probe);
        Ok(Self {
            dir: dir.to_path_buf(),
            next: next_number(dir).map_err(err)?,
            current: Arc::new(Mutex::new(None)),
        })
    }

    /// What the session's fault hook writes to: the current recording.
    pub fn fault_sink(&self) -> impl FnMut(&crate::runtime::faults::FaultRecord) + Send + 'static {
        let current = Arc::clone(&self.current);
        move |f| {
            if let Some(open) = lock(&current).as_ref() {
                for e in Event::of_fault(f, 0, 0) {
                    open.recorder.event(e);
                }
            }
        }
    }

    /// Starts the recording of a new formation (the previous one must have
    /// been finished). A file that cannot be created is logged and the
    /// formation goes on unrecorded: the robots matter more.
    pub fn start(
        &mut self,
        drawing: &Drawing,
        robots: usize,
        t_s: f64,
        formation: &Formation,
        stopped: &[usize],
    ) {
        let path = self.dir.join(format!("formation-{:04}.mcap", self.next));
        self.next += 1;
        let header = RecordingHeader {
            scenario_toml: scenario_of(drawing, robots).to_toml(),
            version: crate::cli::VERSION.to_string(),
            sketch_sha256: crate::output::sha256_hex(&drawing.image),
            sketch: drawing.image.clone(),
            robots,
            diameter: swarm_msgs::RobotSpec::default().diameter,
        };
        match McapRecorder::create(&path, &header) {
            Ok(recorder) => {
                recorder.event(Event {
                    time_s: t_s,
                    step: 0,
                    kind: "start".into(),
                    process: "coordinator".into(),
                    robot: None,
                    epoch: formation.epoch,
                    text: "a drawing from the page".into(),
                });
                recorder.formation(t_s, formation, stopped);
                tracing::info!("recording this formation in {}", path.display());
                *lock(&self.current) = Some(Open {
                    recorder,
                    path,
                    report: None,
                });
            }
            Err(e) => tracing::error!("{}", record_error(e)),
        }
    }

    /// One step of the formation in force.
    pub fn step(&self, poses: &[Pose]) {
        if let Some(open) = lock(&self.current).as_ref() {
            open.recorder.record(poses);
        }
    }

    /// The formation re-planned (a robot stopped).
    pub fn formation(&self, t_s: f64, formation: &Formation, stopped: &[usize]) {
        if let Some(open) = lock(&self.current).as_ref() {
            open.recorder.formation(t_s, formation, stopped);
        }
    }

    /// The formation's report (formed, or ended): kept for the file's end,
    /// and an event.
    pub fn report(&self, t_s: f64, report: &FormationReport) {
        if let Some(open) = lock(&self.current).as_mut() {
            open.recorder.event(Event {
                time_s: t_s,
                step: 0,
                kind: if report.converged { "converged" } else { "end" }.into(),
                process: "coordinator".into(),
                robot: None,
                epoch: report.epoch,
                text: report.outcome.clone(),
            });
            open.report = serde_json::to_vec_pretty(report).ok();
        }
    }

    /// Ends the current recording, its report attached.
    pub fn finish(&self) {
        let Some(open) = lock(&self.current).take() else {
            return;
        };
        match open.recorder.finish(open.report.as_deref()) {
            Ok(()) => eprintln!("recorded: {}", open.path.display()),
            Err(e) => tracing::error!("the recording {} is cut short: {e}", open.path.display()),
        }
    }
}

fn record_error(e: WriteError) -> String {
    format!("{e}; this formation is not recorded")
}

/// The settings a formation from the page was planned with, as a scenario
/// (what `coordinator replay` reads to draw the drawing's ink).
fn scenario_of(drawing: &Drawing, robots: usize) -> Scenario {
    let t = &drawing.planner.targets;
    Scenario {
        robots: Some(robots),
        arena: Some([t.arena.width(), t.arena.height()]),
        d_min: Some(t.d_min),
        targets: Some(t.mode.name().to_string()),
        upright: Some(drawing.upright),
        sigma: Some(t.sigma),
        law: Some(drawing.planner.formation.law.to_string()),
        mode: Some("realtime".into()),
        ..Scenario::default()
    }
}
