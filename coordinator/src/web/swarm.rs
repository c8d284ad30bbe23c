//! The swarm thread: owns the [`Session`] (the sim and the agent
//! processes), forms each drawing the page sends from where the robots
//! stand, follows the formation in force step by step, and publishes one
//! frame per simulation step for the page's live view.
//!
//! The HTTP side talks to it through a channel of [`SwarmCommand`]s and
//! reads the newest [`Live`] state from a `tokio::sync::watch` channel (a
//! slow page skips frames instead of queueing them).

use super::api_error::ApiError;
use super::live::{Frame, LiveState, idle_text};
use super::recordings::{Drawing, Recordings};
use super::tracker::{FormationReport, Tracker};
use super::travel::{
    DragRequest, Moving, PathRequest, ShapePose, check_path, not_formed, still_travelling,
};
use crate::runtime::launch::LaunchConfig;
use crate::runtime::report::write_atomically;
use crate::runtime::session::{Ended, Session, SessionError};
use planner::formation::{Formation, FormationError, FormationParams};
use std::ops::ControlFlow;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::Duration;
use swarm_msgs::Vec2;
use tokio::sync::{oneshot, watch};

/// How the swarm thread runs.
#[derive(Debug, Clone)]
pub struct SwarmConfig {
    /// The sim and agents to start (realtime mode for the page).
    pub launch: LaunchConfig,
    /// Law, graph and gains of every formation.
    pub formation: FormationParams,
    /// How long every edge must hold within 0.025 m, simulated seconds.
    pub hold_s: f64,
    /// Give a formation up as stuck after this long, simulated seconds.
    pub max_form_time_s: f64,
    /// `serve --record DIR`: one MCAP recording per formation in DIR.
    pub record_dir: Option<PathBuf>,
}

/// A formation that was sent to the robots.
#[derive(Debug, Clone)]
pub struct Formed {
    /// Its assignment epoch.
    pub epoch: u64,
    pub formation: Formation,
    /// What `GET /api/formation` answers for it ([`formation_view`]).
    pub view: serde_json::Value,
}

/// What the HTTP side asks of the swarm.
pub enum SwarmCommand {
    /// Form `targets` from where the robots stand; when this formation
    /// ends (formed, out of time, replaced, server stopped) write its
    /// report to `report` if given.
    Form {
        targets: Vec<Vec2>,
        /// The pairs of `targets` the drawn strokes join.
        outline: Vec<[usize; 2]>,
        /// Shift the shape only, never turn it.
        upright: bool,
        /// The drawing itself, for `serve --record`.
        drawing: Box<Drawing>,
        report: Option<PathBuf>,
        reply: oneshot::Sender<Result<Formed, ApiError>>,
    },
    /// Go: the formed shape travels along a path drawn on the page
    /// (`web/travel.rs`); the answer is the path it will follow.
    Travel {
        request: PathRequest,
        reply: oneshot::Sender<Result<serde_json::Value, ApiError>>,
    },
    /// A drag of the formed shape to a new pose (`web/travel.rs`); the
    /// answer is the pose it goes to, kept off the walls.
    Drag {
        request: DragRequest,
        reply: oneshot::Sender<Result<serde_json::Value, ApiError>>,
    },
}

impl SwarmCommand {
    /// Answers the command with `error` instead of carrying it out.
    fn refuse(self, error: ApiError) {
        match self {
            Self::Form { reply, .. } => {
                let _ = reply.send(Err(error));
            }
            Self::Travel { reply, .. } | Self::Drag { reply, .. } => {
                let _ = reply.send(Err(error));
            }
        }
    }
}

/// The newest state of the swarm, as the page gets it.
#[derive(Debug, Clone)]
pub struct Live {
    /// The newest frame, as JSON.
    pub frame: String,
    /// The newest frame itself (a new one is sent only when it shows
    /// something else: [`Frame::same_view`]).
    pub view: Frame,
    pub state: LiveState,
    pub epoch: u64,
    /// [`formation_view`] of the formation in force, as JSON.
    pub formation: Arc<String>,
    /// The report of the newest formation that ended or formed (the
    /// rotation and translation of the realized shape), as JSON, or null.
    pub report: Arc<String>,
}

/// The HTTP side's end of the swarm thread.
pub struct SwarmHandle {
    /// Drawings to form.
    pub commands: mpsc::Sender<SwarmCommand>,
    /// The newest state, one update per simulation step.
    pub live: watch::Receiver<Arc<Live>>,
    /// Ends after the stop flag is set and every process is stopped.
    pub thread: std::thread::JoinHandle<()>,
}

/// The drawing a formation was planned from: its targets and the pairs
/// of them its strokes join.
#[derive(Debug, Clone, Default)]
struct Drawn {
    targets: Vec<Vec2>,
    outline: Vec<[usize; 2]>,
}

/// Where the drawing lands: `placed_i = R(theta) q_i + tau`, from the
/// formation's rotation and the centroids (exact for any rigid placement).
pub fn placement(f: &Formation) -> Option<(f64, Vec2)> {
    if f.targets.is_empty() || f.targets.len() != f.placed.len() {
        return None;
    }
    let theta = f.rotation_deg.to_radians();
    let n = f.targets.len() as f64;
    let mean = |v: &[Vec2]| v.iter().sum::<Vec2>() / n;
    let tau = mean(&f.placed) - nalgebra::Rotation2::new(theta) * mean(&f.targets);
    Some((f.rotation_deg, tau))
}

/// `{"epoch": E, "formation": {...} | null, "placement": {"rotation_deg",
/// "translation": [x, y]} | null, "outline": [[i, j], ...]}`: the
/// formation in force, how the drawing was turned and shifted onto it, and
/// the outline links over its targets (the drawing's, renumbered).
fn formation_view(epoch: u64, f: Option<&Formation>, drawn: &Drawn) -> serde_json::Value {
    let placement = f.and_then(placement).map(
        |(deg, tau)| serde_json::json!({ "rotation_deg": deg, "translation": [tau.x, tau.y] }),
    );
    let outline: Vec<[usize; 2]> = f.map_or_else(Vec::new, |f| {
        let index = |k: usize| {
            let q = drawn.targets.get(k)?;
            f.targets.iter().position(|t| t == q)
        };
        drawn
            .outline
            .iter()
            .filter_map(|&[i, j]| Some([index(i)?, index(j)?]))
            .collect()
    });
    serde_json::json!({
        "epoch": epoch,
        "formation": f,
        "placement": placement,
        "outline": outline,
    })
}

fn formation_json(epoch: u64, f: Option<&Formation>, drawn: &Drawn) -> Arc<String> {
    Arc::new(formation_view(epoch, f, drawn).to_string())
}

/// Starts the swarm (sim and agents) on its own thread and returns once
/// every agent answers, or with the reason it could not start. `stop`
/// (set by SIGINT/SIGTERM or by the server) ends the thread, which then
/// shuts every process down and closes the live channel.
pub fn start(cfg: SwarmConfig, stop: Arc<AtomicBool>) -> Result<SwarmHandle, SessionError> {
    let (cmd_tx, cmd_rx) = mpsc::channel();
    let (ready_tx, ready_rx) = mpsc::channel();
    let thread = std::thread::Builder::new()
        .name("swarm".into())
        .spawn(move || {
            // The session (iceoryx2 ports, child processes) lives and dies
            // on this thread.
            let mut session = match Session::start(cfg.launch.clone(), cfg.formation) {
                Ok(s) => s,
                Err(e) => {
                    let _ = ready_tx.send(Err(e));
                    return;
                }
            };
            // The directory was checked at start-up (serve_cmd); one that
            // went away since is said here and the page runs unrecorded.
            let recordings = cfg.record_dir.as_deref().and_then(|d| {
                Recordings::open(d)
                    .map_err(|e| tracing::error!("{e}; the formations are not recorded"))
                    .ok()
            });
            if let Some(r) = &recordings {
                session.on_fault(r.fault_sink());
            }
            let robots = cfg.launch.robots;
            let view = Frame::new(
                0,
                &session.last().poses,
                LiveState::Idle,
                idle_text(robots),
                0.0,
            );
            let first = Live {
                frame: view.to_json(),
                view,
                state: LiveState::Idle,
                epoch: 0,
                formation: formation_json(0, None, &Drawn::default()),
                report: Arc::new("null".into()),
            };
            let (live_tx, live_rx) = watch::channel(Arc::new(first));
            let _ = ready_tx.send(Ok(live_rx));
            SwarmLoop {
                session,
                commands: cmd_rx,
                live: live_tx,
                stop,
                cfg,
                tracker: None,
                report_path: None,
                drawn: Drawn::default(),
                recordings,
                moving: None,
            }
            .run();
        })
        .expect("the OS can start a thread");
    match ready_rx.recv() {
        Ok(Ok(live)) => Ok(SwarmHandle {
            commands: cmd_tx,
            live,
            thread,
        }),
        Ok(Err(e)) => {
            let _ = thread.join();
            Err(e)
        }
        Err(_) => {
            let _ = thread.join();
            Err(SessionError::SimExited(
                "the swarm thread ended during start-up".into(),
            ))
        }
    }
}

enum Interrupt {
    Command(SwarmCommand),
    /// A drag's newest pose may be sent now.
    DragDue,
    Stop,
}

struct SwarmLoop {
    session: Session,
    commands: mpsc::Receiver<SwarmCommand>,
    live: watch::Sender<Arc<Live>>,
    stop: Arc<AtomicBool>,
    cfg: SwarmConfig,
    tracker: Option<Tracker>,
    report_path: Option<PathBuf>,
    drawn: Drawn,
    recordings: Option<Recordings>,
    /// The formation in force moved by the page (Go, a drag).
    moving: Option<Moving>,
}

impl SwarmLoop {
    fn run(mut self) {
        // Let the clock run from the start: the page sees the robots
        // (idle, standing still) at the sim's full step rate.
        self.session.run_sim();
        let mut pending: Option<SwarmCommand> = None;
        let died = loop {
            if self.stop.load(Ordering::Relaxed) {
                break None;
            }
            if let Some(cmd) = pending.take().or_else(|| self.commands.try_recv().ok()) {
                self.handle(cmd);
                continue;
            }
            if self.session.formation().is_none() {
                if let Some(status) = self.session.sim_exited() {
                    break Some(status);
                }
                self.idle_frames();
                continue;
            }
            match self.supervise() {
                Ok(Interrupt::Command(c)) => pending = Some(c),
                Ok(Interrupt::DragDue) => self.send_drag(),
                Ok(Interrupt::Stop) | Err(Ended::Signal) => break None,
                Err(Ended::SimExited(s)) => break Some(s),
                Err(other) => {
                    // Robots failed and the rest could not re-form: drop the
                    // formation, keep streaming, wait for a new drawing.
                    tracing::warn!("formation ended: {other:?}");
                    self.end_formation("robots stopped and the rest could not re-form");
                    self.session.clear_formation();
                    self.publish_error(
                        "Some robots stopped and the others could not re-form: draw again".into(),
                    );
                }
            }
        };
        self.end_formation("the server stopped");
        if let Some(status) = died {
            tracing::error!("the sim exited ({status}); the page can no longer move robots");
            self.publish_error(format!(
                "The simulator stopped ({status}): restart `coordinator serve`"
            ));
            self.refuse_until_stopped();
        }
        self.session.shutdown();
        // Dropping the live sender ends every page's stream.
    }

    /// Before the first drawing: stream the robots as they stand.
    fn idle_frames(&mut self) {
        let robots = self.cfg.launch.robots;
        for snap in self.session.idle_snapshots(Duration::from_millis(100)) {
            if snap.poses.len() != robots {
                continue;
            }
            let frame = Frame::new(0, &snap.poses, LiveState::Idle, idle_text(robots), 0.0);
            self.publish(frame);
        }
    }

    /// Follows the formation in force until a command arrives or the
    /// server stops.
    fn supervise(&mut self) -> Result<Interrupt, Ended> {
        let Self {
            session,
            commands,
            live,
            stop,
            tracker,
            report_path,
            cfg,
            drawn,
            recordings,
            moving,
        } = self;
        let (hold_s, max_form_time_s) = (&cfg.hold_s, &cfg.max_form_time_s);
        session.supervise(|snap, formation| {
            if stop.load(Ordering::Relaxed) {
                return ControlFlow::Break(Interrupt::Stop);
            }
            if let Ok(cmd) = commands.try_recv() {
                return ControlFlow::Break(Interrupt::Command(cmd));
            }
            // The session re-plans by itself when a robot fails: follow the
            // new formation from here.
            if let Some(tr) = tracker.as_mut()
                && !tr.follows(formation)
            {
                if let Some(r) = tr.finish("re-formed without a robot that stopped") {
                    write_report(report_path.as_ref(), &r);
                    keep_report(live, &r);
                }
                *tr = Tracker::new(tr.epoch, formation, snap, *hold_s, *max_form_time_s);
                if let Some(rec) = recordings.as_ref() {
                    rec.formation(
                        snap.status.time_s,
                        formation,
                        &formation.stopped_robots(snap.poses.len()),
                    );
                }
                let json = formation_json(tr.epoch, Some(formation), drawn);
                live.send_if_modified(|l| {
                    let mut next = (**l).clone();
                    next.formation = json;
                    *l = Arc::new(next);
                    false
                });
            }
            if let Some(rec) = recordings.as_ref() {
                rec.step(&snap.poses);
            }
            // A re-plan (a fault) ends the motion: the robots re-formed
            // where they stood.
            if moving.as_ref().is_some_and(|m| m.epoch != formation.epoch) {
                *moving = None;
            }
            if let Some(tr) = tracker.as_mut() {
                let (mut verdict, report) = tr.step(snap);
                if let Some(r) = report {
                    write_report(report_path.as_ref(), &r);
                    keep_report(live, &r);
                    if let Some(rec) = recordings.as_ref() {
                        rec.report(snap.status.time_s, &r);
                    }
                }
                let mut reference = None;
                if let Some(m) = moving.as_mut() {
                    let t = snap.status.time_s;
                    let out = m.step(
                        t,
                        tr.positions(),
                        tr.worst_edge(),
                        snap.status.contacts,
                        &verdict,
                    );
                    if let Some(v) = out.verdict {
                        verdict = v;
                    }
                    if let Some(travel) = out.travel_report {
                        let mut r = tr.report_now("travelled along the path drawn on the page");
                        r.travel = Some(travel);
                        write_report(report_path.as_ref(), &r);
                        keep_report(live, &r);
                    }
                    if out.settled {
                        let r = tr.report_now("moved by hand and formed again where it was put");
                        write_report(report_path.as_ref(), &r);
                        keep_report(live, &r);
                    }
                    if out.follow_afresh {
                        *tr = Tracker::new(tr.epoch, formation, snap, *hold_s, *max_form_time_s);
                    }
                    reference = Some(m.pose_at(t).triple());
                }
                let frame = Frame::new(
                    tr.epoch,
                    &snap.poses,
                    verdict.state,
                    verdict.text,
                    verdict.worst_edge_m,
                )
                .with_reference(reference);
                send(live, frame);
            }
            if moving.as_ref().is_some_and(Moving::drag_due) {
                return ControlFlow::Break(Interrupt::DragDue);
            }
            ControlFlow::Continue(())
        })
    }

    fn handle(&mut self, cmd: SwarmCommand) {
        let (targets, outline, upright, drawing, report, reply) = match cmd {
            SwarmCommand::Form {
                targets,
                outline,
                upright,
                drawing,
                report,
                reply,
            } => (targets, outline, upright, drawing, report, reply),
            SwarmCommand::Travel { request, reply } => {
                let _ = reply.send(self.travel(&request));
                return;
            }
            SwarmCommand::Drag { request, reply } => {
                let _ = reply.send(self.drag(&request));
                return;
            }
        };
        self.session.set_formation_params(FormationParams {
            upright,
            ..self.cfg.formation
        });
        let result = self.session.form(&targets).cloned();
        let answer = match result {
            Ok(formation) => {
                self.end_formation("superseded by a new drawing");
                // The new shape is planned from where the robots stand; a
                // motion of the old one ends with its epoch.
                self.moving = None;
                let epoch = self.session.epoch();
                self.tracker = Some(Tracker::new(
                    epoch,
                    &formation,
                    self.session.last(),
                    self.cfg.hold_s,
                    self.cfg.max_form_time_s,
                ));
                self.report_path = report;
                if let Some(rec) = self.recordings.as_mut() {
                    let last = self.session.last();
                    rec.start(
                        &drawing,
                        self.cfg.launch.robots,
                        last.status.time_s,
                        &formation,
                        &formation.stopped_robots(last.poses.len()),
                    );
                }
                self.drawn = Drawn { targets, outline };
                let view = formation_view(epoch, Some(&formation), &self.drawn);
                let json = Arc::new(view.to_string());
                self.live.send_modify(|live| {
                    let mut l = (**live).clone();
                    l.formation = json;
                    l.epoch = epoch;
                    *live = Arc::new(l);
                });
                Ok(Formed {
                    epoch,
                    formation,
                    view,
                })
            }
            Err(e) => Err(session_error(&e)),
        };
        // The page may have gone away meanwhile; nothing to do then.
        let _ = reply.send(answer);
    }

    /// The formation in force and its tracker, if a shape was sent.
    fn in_force(&self) -> Result<(Formation, &Tracker), ApiError> {
        match (self.session.formation(), self.tracker.as_ref()) {
            (Some(f), Some(tr)) if f.epoch == tr.epoch => Ok((f.clone(), tr)),
            _ => Err(ApiError::new(
                axum::http::StatusCode::CONFLICT,
                "There is no shape to move yet: draw one, press Done, and wait until it has formed",
            )),
        }
    }

    /// The motion of the formation in force, if the page moved it.
    fn moving_now(&self, epoch: u64) -> Option<&Moving> {
        self.moving.as_ref().filter(|m| m.epoch == epoch)
    }

    /// Go: plans the travel along the drawn path from where the shape
    /// stands and publishes its motion; the path it follows (kept off the
    /// walls) as the answer.
    fn travel(&mut self, request: &PathRequest) -> Result<serde_json::Value, ApiError> {
        let (formation, tr) = self.in_force()?;
        let t = self.session.last().status.time_s;
        let formed = tr.formed();
        let base = match self.moving_now(formation.epoch) {
            Some(m) if m.travelling() => return Err(still_travelling()),
            Some(m) if !m.at_rest(t) || !formed => return Err(not_formed()),
            Some(m) => m.pose_at(t),
            None if !formed => return Err(not_formed()),
            None => ShapePose::default(),
        };
        if formation.edges.is_empty() {
            return Err(ApiError::drawing(
                "A single dot has no shape to carry along a path: draw a shape of two or more points",
            ));
        }
        let arena = self.cfg.formation.arena;
        let (path, speed) = check_path(request, &arena)?;
        let contacts = self.session.last().status.contacts;
        let (m, answer) = Moving::travel(&formation, base, &path, speed, &arena, t, contacts)?;
        self.session
            .publish_motion(*m.motion())
            .map_err(|e| session_error(&e))?;
        self.moving = Some(m);
        Ok(answer)
    }

    /// A drag: the shape goes to the hand's pose (kept off the walls), at
    /// most one motion every [`super::travel::DRAG_INTERVAL`].
    fn drag(&mut self, request: &DragRequest) -> Result<serde_json::Value, ApiError> {
        let (formation, tr) = self.in_force()?;
        let t = self.session.last().status.time_s;
        let formed = tr.formed();
        let epoch = formation.epoch;
        let start = match self.moving_now(epoch) {
            Some(m) if m.travelling() => return Err(still_travelling()),
            Some(m) if m.drag_target().is_some() => None,
            Some(m) if formed => Some(m.pose_at(t)),
            None if formed => Some(ShapePose::default()),
            _ => {
                return Err(ApiError::new(
                    axum::http::StatusCode::CONFLICT,
                    "The shape has not formed yet: wait until the status says Formed, then drag it",
                ));
            }
        };
        if let Some(base) = start {
            self.moving = Some(Moving::drag(&formation, base, t));
        }
        let arena = self.cfg.formation.arena;
        let m = self.moving.as_mut().expect("a drag in force");
        let pose = m.clamp(
            ShapePose {
                offset: request.offset,
                turn: request.turn,
            },
            &arena,
            t,
        );
        if m.drag_to(pose, request.release, t) {
            let motion = *m.motion();
            self.session
                .publish_motion(motion)
                .map_err(|e| session_error(&e))?;
        }
        Ok(serde_json::json!({ "epoch": epoch, "offset": pose.offset, "turn": pose.turn }))
    }

    /// Sends the drag's pose that waited for its turn.
    fn send_drag(&mut self) {
        let t = self.session.last().status.time_s;
        let Some(m) = self.moving.as_mut() else {
            return;
        };
        m.send_pending(t);
        let motion = *m.motion();
        if let Err(e) = self.session.publish_motion(motion) {
            tracing::warn!("the drag's motion was not sent: {e}");
        }
    }

    /// Ends the formation in force (if any) for `outcome`.
    fn end_formation(&mut self, outcome: &str) {
        if let Some(mut tr) = self.tracker.take()
            && let Some(r) = tr.finish(outcome)
        {
            write_report(self.report_path.as_ref(), &r);
            keep_report(&self.live, &r);
            if let Some(rec) = self.recordings.as_ref() {
                rec.report(self.session.last().status.time_s, &r);
            }
        }
        if let Some(rec) = self.recordings.as_ref() {
            rec.finish();
        }
        self.report_path = None;
    }

    fn publish(&self, frame: Frame) {
        send(&self.live, frame);
    }

    fn publish_error(&self, text: String) {
        let poses = self.session.last().poses.clone();
        let epoch = self.session.epoch();
        self.publish(Frame::new(epoch, &poses, LiveState::Error, text, 0.0));
    }

    /// After the sim died: answer every drawing with the reason.
    fn refuse_until_stopped(&mut self) {
        while !self.stop.load(Ordering::Relaxed) {
            match self.commands.recv_timeout(Duration::from_millis(200)) {
                Ok(cmd) => cmd.refuse(ApiError::unavailable(
                    "The simulator stopped: restart `coordinator serve`",
                )),
                Err(mpsc::RecvTimeoutError::Timeout) => {}
                Err(mpsc::RecvTimeoutError::Disconnected) => break,
            }
        }
    }
}

/// Publishes `frame`, unless it shows what the last one showed (robots
/// standing still): the page is sent a frame only on a change.
fn send(live: &watch::Sender<Arc<Live>>, frame: Frame) {
    live.send_if_modified(|l| {
        if l.view.same_view(&frame) {
            return false;
        }
        *l = Arc::new(Live {
            frame: frame.to_json(),
            state: frame.state,
            view: frame,
            epoch: l.epoch,
            formation: Arc::clone(&l.formation),
            report: Arc::clone(&l.report),
        });
        true
    });
}

/// Keeps `report` as the newest (`GET /api/report`), without waking the
/// pages' streams.
fn keep_report(live: &watch::Sender<Arc<Live>>, report: &FormationReport) {
    let json = Arc::new(serde_json::to_string(report).expect("a report always serializes"));
    live.send_if_modified(|l| {
        let mut next = (**l).clone();
        next.report = json;
        *l = Arc::new(next);
        false
    });
}

fn write_report(path: Option<&PathBuf>, report: &FormationReport) {
    let Some(path) = path else { return };
    let json = serde_json::to_vec_pretty(report).expect("a report always serializes");
    if let Err(e) = write_atomically(path, &json) {
        tracing::error!("{e}");
    }
}

/// The sentence for a formation the session refused.
fn session_error(e: &SessionError) -> ApiError {
    match e {
        SessionError::Formation(FormationError::Graph(g)) => super::upload::graph_error(g),
        SessionError::Formation(FormationError::NoTargets) => {
            ApiError::drawing("Draw something first")
        }
        SessionError::Formation(other) => ApiError::drawing(other.to_string()),
        other => ApiError::unavailable(format!(
            "The robots did not take the new shape ({other}): press Done again"
        )),
    }
}
