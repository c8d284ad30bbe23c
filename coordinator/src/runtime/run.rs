//! `coordinator run`: sketch in, converged swarm (and a report) out.

use super::convergence::{
    ConvergenceWatch, EDGE_TOLERANCE_M, max_edge_error, targets_within_tolerance,
};
use super::cost::CostMeter;
use super::launch::LaunchConfig;
use super::mcap_recorder::{Event, RecordingHeader};
use super::ports::Snapshot;
use super::recording::Recording;
use super::report::RunReport;
use super::session::{Ended, Session};
use crate::stats::percentile_u64;
use indicatif::{ProgressBar, ProgressStyle};
use planner::align::{Alignment, align_with_triangles};
use planner::formation::{Formation, FormationParams};
use planner::graph::FormationGraph;
use planner::targets::Extraction;
use std::ops::ControlFlow;
use std::path::PathBuf;
use std::time::{Duration, Instant};
use swarm_msgs::Vec2;

/// Simulated seconds a re-formed swarm may take before it is re-planned.
const STUCK_S: f64 = 20.0;

/// Everything a run needs beyond the extracted targets.
#[derive(Debug, Clone)]
pub struct RunConfig {
    pub launch: LaunchConfig,
    pub formation: FormationParams,
    pub max_sim_time_s: f64,
    /// How long the criterion must hold, simulated seconds.
    pub hold_s: f64,
    /// Stream every robot's trajectory (CSV) here as the run goes.
    pub record: Option<PathBuf>,
    pub graph_name: String,
    /// Restart dead agents and a dead sim.
    pub respawn: bool,
    /// What fixes the experiment beyond the above (a scenario's extras).
    pub experiment: Experiment,
}

/// The parts of a run a scenario file adds: what the recording and the
/// report carry about the experiment.
#[derive(Debug, Clone, Default)]
pub struct Experiment {
    /// The recording's header: scenario, version, sketch and its hash.
    pub header: RecordingHeader,
    /// The resolved scenario, for the report (null without one).
    pub scenario: Option<serde_json::Value>,
    /// The scenario's fault schedule (see [`super::schedule`]).
    pub faults: Vec<super::schedule::ScheduledFault>,
}

/// What a run produced.
pub struct RunOutcome {
    pub report: RunReport,
    pub formation: Formation,
    /// Every assigned robot's path, in target order (for the figure).
    pub paths: Vec<Vec<Vec2>>,
    /// Every robot's last pose, in robot order.
    pub last_poses: Vec<swarm_msgs::Pose>,
    /// The recording, until [`RunOutcome::close_recording`] ends it.
    recorder: Option<Recording>,
    /// A storyboard's first pass, one outcome a frame as it ended (its
    /// report has the frame's own figures), for one figure per frame.
    pub frames: Vec<RunOutcome>,
}

fn positions_of(snapshot: &Snapshot, robots: &[usize]) -> Vec<Vec2> {
    robots
        .iter()
        .map(|&r| Vec2::new(snapshot.poses[r].x, snapshot.poses[r].y))
        .collect()
}

/// Starts the swarm, plans from the robots' actual poses, supervises until
/// converged or out of time, shuts every process down.
pub fn run(extraction: &Extraction, cfg: &RunConfig) -> anyhow::Result<RunOutcome> {
    let wall = Instant::now();
    let (recorder, mut session) = start_recorded(cfg)?;
    session.form(&extraction.targets)?;
    supervise(session, cfg, wall, recorder)
}

/// The run's recording, opened before anything starts (a path that
/// cannot be written is said at once, not after the run), and its session:
/// the sim and agents started, with the scenario's fault schedule and
/// `--respawn`.
pub fn start_recorded(cfg: &RunConfig) -> anyhow::Result<(Option<Recording>, Session)> {
    let recorder = open_recorder(cfg)?;
    let mut session = Session::start_scheduled(
        cfg.launch.clone(),
        cfg.formation,
        cfg.experiment.faults.clone(),
    )?;
    session.set_respawn(cfg.respawn);
    Ok((recorder, session))
}

/// The `--record` file of `cfg`, opened (None without one).
pub fn open_recorder(cfg: &RunConfig) -> anyhow::Result<Option<Recording>> {
    let header = RecordingHeader {
        robots: cfg.launch.robots,
        diameter: swarm_msgs::RobotSpec::default().diameter,
        ..cfg.experiment.header.clone()
    };
    Ok(cfg
        .record
        .as_deref()
        .map(|p| Recording::create(p, &header))
        .transpose()?)
}

/// The robots neither holding a target nor parked: their agent is gone.
fn stopped_in(f: &Formation, robots: usize) -> Vec<usize> {
    (0..robots)
        .filter(|r| !f.robot_for_target.contains(r) && !f.parking.iter().any(|(p, _)| p == r))
        .collect()
}

/// An event of the coordinator's own at simulated time `time_s`.
fn coordinator_event(kind: &str, time_s: f64, text: String) -> Event {
    Event {
        time_s,
        step: 0,
        kind: kind.into(),
        process: "coordinator".into(),
        robot: None,
        epoch: 0,
        text,
    }
}

/// Supervises a formed session until it converges or runs out of time,
/// shuts the swarm down and builds the report.
pub fn supervise_to_end(
    session: Session,
    cfg: &RunConfig,
    wall: Instant,
) -> anyhow::Result<RunOutcome> {
    let recorder = open_recorder(cfg)?;
    supervise(session, cfg, wall, recorder)
}

fn supervise(
    mut session: Session,
    cfg: &RunConfig,
    wall: Instant,
    recorder: Option<Recording>,
) -> anyhow::Result<RunOutcome> {
    let mut watcher = Watcher::new(&mut session, cfg, wall, recorder);
    let ended = watcher.until_formed(&mut session, true);
    let mut outcome = watcher.finish(session, ended);
    outcome.close_recording();
    Ok(outcome)
}

/// How [`Watcher::until_formed`] ended without a signal or a lost sim.
#[derive(Debug, Clone)]
pub struct Formed {
    /// Why it ended, in plain words.
    pub text: String,
    /// When the criterion was first met for good (None: out of time).
    pub converged_at: Option<f64>,
}

/// How far past the newest step it evaluated a lockstep coordinator has
/// the sim pause: the sim runs at most [`swarm_msgs::ipc::SUPERVISOR_LAG`]
/// steps ahead of the newest step the coordinator took off its queue, and
/// that is at most as many ahead of the newest it evaluated, so the sim
/// has not reached this step when it is asked (8.5 s simulated; in
/// lockstep a fraction of a second).
pub const PAUSE_AHEAD_STEPS: u64 = 2 * swarm_msgs::ipc::SUPERVISOR_LAG + 1;

/// The supervisor of a run: follows the formation in force step by step
/// (its criterion, the recording, the paths for the figure, the step
/// latencies and the processes' cost) for one formation or, frame after
/// frame, for a storyboard ([`super::storyboard`]), and builds the report
/// at the end.
pub struct Watcher<'a> {
    cfg: &'a RunConfig,
    wall: Instant,
    recorder: Option<Recording>,
    bar: ProgressBar,
    watch: ConvergenceWatch,
    latencies: Vec<u64>,
    cost: CostMeter,
    pids: Vec<u32>,
    /// Every assigned robot's path since the formation in force began.
    paths: Vec<Vec<Vec2>>,
    /// The newest snapshot evaluated.
    last: Snapshot,
    /// The formation the run started with (the report's, if none is left).
    first: Formation,
    /// The epoch in force and the one the current formation started with
    /// (a fault re-forms it under a later epoch).
    epoch: u64,
    frame_epoch: u64,
    epoch_since: f64,
    last_fault_s: f64,
    converged_at: Option<f64>,
}

impl<'a> Watcher<'a> {
    /// Starts watching `session`'s formation in force (it must have one).
    pub fn new(
        session: &mut Session,
        cfg: &'a RunConfig,
        wall: Instant,
        recorder: Option<Recording>,
    ) -> Self {
        let formation = session
            .formation()
            .cloned()
            .expect("form() leaves a formation in force");
        let robots = cfg.launch.robots;
        if let Some(rec) = recorder.as_ref() {
            let t = session.last().status.time_s;
            rec.event(coordinator_event(
                "start",
                t,
                format!("swarm {} of {robots} robots started", cfg.launch.swarm),
            ));
            rec.formation(t, &formation, &stopped_in(&formation, robots));
            if let Some(mcap) = rec.mcap() {
                session.on_fault(move |f| {
                    for e in Event::of_fault(f, 0, 0) {
                        mcap.event(e);
                    }
                });
            }
            if let Some(mcap) = rec.mcap() {
                session.on_scheduled(move |m| {
                    mcap.event(Event {
                        step: m.step,
                        ..coordinator_event("scheduled", m.time_s, m.due.describe())
                    });
                    if m.due.kill_coordinator {
                        mcap.flush_now();
                    }
                });
            }
        }
        let last_fault_s = cfg
            .experiment
            .faults
            .iter()
            .map(|f| f.at_s)
            .fold(f64::NEG_INFINITY, f64::max);
        let pids = {
            let mut p = session.agent_pids();
            p.push(session.sim_pid());
            p
        };
        Self {
            cfg,
            wall,
            recorder,
            bar: progress_bar(),
            watch: ConvergenceWatch::new(EDGE_TOLERANCE_M, cfg.hold_s),
            latencies: Vec::new(),
            cost: CostMeter::new(),
            pids,
            paths: vec![Vec::new(); formation.robot_for_target.len()],
            last: session.last().clone(),
            epoch: formation.epoch,
            frame_epoch: formation.epoch,
            epoch_since: session.last().status.time_s,
            first: formation,
            last_fault_s,
            converged_at: None,
        }
    }

    /// The caller formed a new shape (the next frame of a storyboard): the
    /// criterion, the paths and the stuck clock start over for it.
    pub fn begin(&mut self, session: &Session) {
        let Some(f) = session.formation() else {
            return;
        };
        self.epoch = f.epoch;
        self.frame_epoch = f.epoch;
        self.epoch_since = session.last().status.time_s;
        self.watch.reset();
        self.converged_at = None;
        self.paths = vec![Vec::new(); f.robot_for_target.len()];
        if let Some(rec) = self.recorder.as_ref() {
            rec.formation(self.epoch_since, f, &stopped_in(f, self.cfg.launch.robots));
        }
    }

    /// Pauses the sim at once (see [`Session::pause_sim`]): on the step
    /// it has reached, which varies by a few from run to run. The steps it
    /// made before the pause took effect go into the recording.
    pub fn pause(&mut self, session: &mut Session) {
        let stepped = session.pause_sim(Duration::from_secs(5));
        self.record_steps(stepped);
    }

    /// Pauses a lockstep sim [`PAUSE_AHEAD_STEPS`] after the newest step
    /// evaluated, a step it cannot have passed yet, so that what starts
    /// there (a travel) starts on the same step on every run, whatever the
    /// coordinator's pace; the steps until then go into the recording.
    pub fn pause_ahead(&mut self, session: &mut Session) {
        let at = self.last.status.step + PAUSE_AHEAD_STEPS;
        let stepped = session.pause_sim_at(at, Duration::from_secs(30));
        self.record_steps(stepped);
    }

    fn record_steps(&mut self, stepped: Vec<Snapshot>) {
        for snap in stepped {
            if let Some(rec) = self.recorder.as_mut() {
                rec.step(&snap.poses);
            }
        }
    }

    /// The newest snapshot evaluated.
    pub fn last(&self) -> &Snapshot {
        &self.last
    }

    /// Every assigned robot's path since the formation in force began, in
    /// target order (sampled every third step).
    pub fn paths(&self) -> &[Vec<Vec2>] {
        &self.paths
    }

    /// Writes a coordinator event at simulated time `time_s` into the
    /// recording (if any).
    pub fn event(&self, kind: &str, time_s: f64, text: String) {
        if let Some(rec) = self.recorder.as_ref() {
            rec.event(coordinator_event(kind, time_s, text));
        }
    }

    /// Supervises until the formation in force meets the criterion for the
    /// hold time (with `after_faults`, not before the fault schedule is
    /// through: a scenario's faults always happen) or the run's time
    /// limit; re-plans a re-formed swarm stuck for [`STUCK_S`].
    pub fn until_formed(
        &mut self,
        session: &mut Session,
        after_faults: bool,
    ) -> Result<Formed, Ended> {
        let cfg = self.cfg;
        let last_fault_s = if after_faults {
            self.last_fault_s
        } else {
            f64::NEG_INFINITY
        };
        self.converged_at = None;
        loop {
            let r = session.supervise(|snap, f| {
                // After a fault the survivors can wedge behind a stopped
                // robot: if they have not formed within STUCK_S, plan
                // again from here.
                let (positions, err) = self.note(snap, f);
                if f.epoch > self.frame_epoch && snap.status.time_s - self.epoch_since > STUCK_S {
                    return ControlFlow::Break(None);
                }
                let (time_s, step) = (snap.status.time_s, snap.status.step);
                if let Some(t) = self.watch.update(time_s, err)
                    && time_s + super::schedule::AT_EPS >= last_fault_s
                {
                    self.converged_at = Some(t);
                    if let Some(rec) = self.recorder.as_ref() {
                        rec.event(coordinator_event(
                            "converged",
                            time_s,
                            format!("every edge within {EDGE_TOLERANCE_M} m for {} s", cfg.hold_s),
                        ));
                    }
                    return ControlFlow::Break(Some(format!(
                        "formed in {t:.1} s of simulated time"
                    )));
                }
                if time_s >= cfg.max_sim_time_s {
                    return ControlFlow::Break(Some(format!(
                        "not formed within {:.0} s (worst edge {err:.3} m)",
                        cfg.max_sim_time_s
                    )));
                }
                if step % 10 == 0 {
                    let in_place =
                        targets_within_tolerance(&positions, &f.edges, EDGE_TOLERANCE_M);
                    self.bar.set_message(format!(
                        "step {step}  t = {time_s:.1} s  worst edge {err:.3} m  {in_place}/{} robots in place",
                        f.robot_for_target.len()
                    ));
                }
                ControlFlow::Continue(())
            });
            match r {
                Ok(Some(text)) => {
                    return Ok(Formed {
                        text,
                        converged_at: self.converged_at,
                    });
                }
                Ok(None) => {
                    tracing::warn!(
                        "the re-formed swarm is stuck; planning again from where it stands"
                    );
                    self.epoch_since = session.last().status.time_s;
                    self.event(
                        "replan",
                        self.epoch_since,
                        format!("not formed within {STUCK_S} s after a fault: planning again"),
                    );
                    if let Err(e) = session.reform() {
                        return Err(Ended::Replan(e.to_string()));
                    }
                }
                Err(e) => return Err(e),
            }
        }
    }

    /// The bookkeeping of one supervised step of formation `f`: a new epoch
    /// (a fault re-formed it) starts the criterion and the paths over; the
    /// step goes into the recording, the paths, the latencies and the
    /// costs. Returns the formation robots' positions (target order) and
    /// the worst edge error.
    fn note(&mut self, snap: &Snapshot, f: &Formation) -> (Vec<Vec2>, f64) {
        if f.epoch != self.epoch {
            self.epoch = f.epoch;
            self.epoch_since = snap.status.time_s;
            self.watch.reset();
            self.paths = vec![Vec::new(); f.robot_for_target.len()];
            if let Some(rec) = self.recorder.as_ref() {
                rec.formation(
                    snap.status.time_s,
                    f,
                    &stopped_in(f, self.cfg.launch.robots),
                );
            }
        }
        let positions = positions_of(snap, &f.robot_for_target);
        let err = max_edge_error(&positions, &f.edges);
        if let Some(rec) = self.recorder.as_mut() {
            rec.step(&snap.poses);
        }
        if snap.status.step.is_multiple_of(3) {
            for (path, p) in self.paths.iter_mut().zip(&positions) {
                path.push(*p);
            }
        }
        self.latencies.push(snap.status.step_latency_us);
        let pids = &self.pids;
        self.cost.on_step(snap, || pids.clone());
        self.last = snap.clone();
        (positions, err)
    }

    /// Supervises step by step with the run's bookkeeping (recording,
    /// paths, costs; [`Watcher::until_formed`] does the same) and hands
    /// each step, its formation, the formation robots' positions and the
    /// worst edge error to `on_step` until it breaks (a travelling shape,
    /// [`super::travel`]).
    pub fn follow<T>(
        &mut self,
        session: &mut Session,
        mut on_step: impl FnMut(&Snapshot, &Formation, &[Vec2], f64) -> ControlFlow<T>,
    ) -> Result<T, Ended> {
        session.supervise(|snap, f| {
            let (positions, err) = self.note(snap, f);
            on_step(snap, f, &positions, err)
        })
    }

    /// Shuts the swarm down and builds the report of the formation in
    /// force, `ended` being how the last [`Watcher::until_formed`] ended.
    pub fn finish(self, mut session: Session, ended: Result<Formed, Ended>) -> RunOutcome {
        let cfg = self.cfg;
        self.bar.finish_and_clear();
        let interrupted = matches!(ended, Err(Ended::Signal));
        let (outcome, converged_at) = match ended {
            Ok(f) => (f.text, f.converged_at),
            Err(Ended::Signal) => ("stopped by a signal".to_string(), None),
            Err(Ended::SimExited(status)) => (format!("the sim exited ({status})"), None),
            Err(Ended::Replan(why)) => (
                format!("the swarm could not re-form after a fault: {why}"),
                None,
            ),
        };
        if let Some(t) = converged_at {
            session.mark_reconverged(t);
        }
        // Report on the formation in force at the end (a fault re-forms it).
        let formation = session.formation().cloned().unwrap_or(self.first);
        let faults = session.faults().to_vec();
        let sim_pid = session.sim_pid();
        let agent_pids = session.agent_pids();
        let cost = self.cost.finish(sim_pid, &agent_pids);
        let startup_s = session.startup().as_secs_f64();
        session.shutdown();

        let last = self.last;
        let mut latencies = self.latencies;
        let last_poses = last.poses.clone();
        let mut report = build_report(
            &formation,
            cfg,
            &last,
            converged_at,
            outcome,
            self.wall,
            sim_pid,
            agent_pids,
            &mut latencies,
        );
        report.faults = faults;
        report.interrupted = interrupted;
        report.epoch = formation.epoch;
        report.startup_s = startup_s;
        report.cost = cost;
        report.scenario = cfg.experiment.scenario.clone();
        report.version = crate::cli::VERSION.to_string();
        report.sketch_sha256 = cfg.experiment.header.sketch_sha256.clone();
        RunOutcome {
            report,
            formation,
            paths: self.paths,
            last_poses,
            recorder: self.recorder,
            frames: Vec::new(),
        }
    }
}

impl RunOutcome {
    /// What a frame of a storyboard left: its `report`, the formation in
    /// force, the paths since it began and every robot's pose then.
    pub fn frame(
        report: RunReport,
        formation: Formation,
        paths: Vec<Vec<Vec2>>,
        last_poses: Vec<swarm_msgs::Pose>,
    ) -> Self {
        Self {
            report,
            formation,
            paths,
            last_poses,
            recorder: None,
            frames: Vec::new(),
        }
    }

    /// Ends the recording (if any) with the `end` event and the report
    /// attached; a recording that could not be written is said in the
    /// report's `recording_error`. Call once the report is final.
    pub fn close_recording(&mut self) {
        if let Some(rec) = self.recorder.take() {
            rec.event(coordinator_event(
                "end",
                self.report.sim_time_s,
                self.report.outcome.clone(),
            ));
            let json = serde_json::to_vec_pretty(&self.report).expect("a report always serializes");
            self.report.recording_error = rec.finish(Some(&json)).err();
        }
    }
}

fn progress_bar() -> ProgressBar {
    let bar = ProgressBar::new_spinner();
    bar.set_style(
        ProgressStyle::with_template("{spinner} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_spinner()),
    );
    bar.enable_steady_tick(Duration::from_millis(200));
    bar
}

/// Where the robots of `formation` stand in `snapshot` (in target order)
/// and how that shape is turned, shifted and possibly mirrored against the
/// drawing (the rigid fit over the graph's triangles).
pub fn realized_shape(
    formation: &Formation,
    snapshot: &Snapshot,
) -> (Vec<Vec2>, Option<Alignment>) {
    let positions = positions_of(snapshot, &formation.robot_for_target);
    let graph = FormationGraph {
        n: formation.targets.len(),
        edges: formation.edges.clone(),
    };
    let alignment = align_with_triangles(&formation.targets, &positions, &graph.triangles()).ok();
    (positions, alignment)
}

#[allow(clippy::too_many_arguments)]
fn build_report(
    formation: &Formation,
    cfg: &RunConfig,
    last: &Snapshot,
    converged_at: Option<f64>,
    outcome: String,
    wall: Instant,
    sim_pid: u32,
    agent_pids: Vec<u32>,
    latencies: &mut [u64],
) -> RunReport {
    let (final_positions, alignment) = realized_shape(formation, last);
    let targets = &formation.targets;
    RunReport {
        converged: converged_at.is_some(),
        robots: cfg.launch.robots,
        targets: targets.len(),
        sim_time_s: last.status.time_s,
        convergence_time_s: converged_at,
        wall_time_s: wall.elapsed().as_secs_f64(),
        steps: last.status.step,
        max_edge_error_m: max_edge_error(&final_positions, &formation.edges),
        rotation_deg: alignment.as_ref().map_or(0.0, |a| a.theta_deg()),
        translation_m: alignment.as_ref().map_or(Vec2::zeros(), |a| a.tau),
        alignment_rms_m: alignment.as_ref().map_or(0.0, |a| a.rms_residual),
        reflected: alignment.as_ref().is_some_and(|a| a.reflected),
        contacts: last.status.contacts,
        rejected_commands: last.status.rejected_commands,
        clamped_commands: last.status.clamped_commands,
        target_positions: formation.targets.clone(),
        final_positions,
        assignment: formation.robot_for_target.clone(),
        edges: formation.edges.clone(),
        law: formation.law.name().to_string(),
        graph: cfg.graph_name.clone(),
        mode: cfg.launch.mode.clone(),
        seed: cfg.launch.seed,
        swarm: cfg.launch.swarm.clone(),
        sim_pid,
        agent_pids,
        step_latency_p50_us: percentile_u64(latencies, 50.0),
        step_latency_p99_us: percentile_u64(latencies, 99.0),
        outcome,
        ..RunReport::default()
    }
}
