//! The agent's loop: sleep on a WaitSet until the sim's tick, read the
//! robot's sensor sample (own pose, proximity reading, the neighbours'
//! poses it asked for), answer with a command that asks for its graph
//! neighbours' poses again. No busy polling: between ticks the process
//! sleeps in the kernel.

use crate::controller::Controller;
use crate::ports::Ports;
use iceoryx2::node::NodeView;
use iceoryx2::prelude::*;
use iceoryx2::waitset::WaitSetRunResult;
use std::time::{Duration, Instant};
use swarm_msgs::ipc::PortsError;
use swarm_msgs::ipc::Svc;
use swarm_msgs::{Assignment, Pose, Sensor};

/// Why the agent stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Exit {
    /// SIGINT or SIGTERM.
    Signal,
    /// The sim and the coordinator are both gone: nobody is left to serve.
    Orphaned,
}

/// Why the agent's loop failed.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error(transparent)]
    Ports(#[from] PortsError),
    #[error("the agent's WaitSet failed: {0}")]
    WaitSet(String),
}

/// Settings of the loop.
///
/// Liveness costs an agent O(1) work: the sim ticks every step (also while
/// paused) and the coordinator re-sends every robot's assignment each
/// second as its heartbeat, so an agent hears its swarm without looking.
/// Only when it has heard neither for [`RunnerConfig::silence`] does it
/// list the nodes (reading every node's record: work that grows with the
/// swarm) to tell a swarm that is gone from a link that is down (a bridge
/// of a remote host stands in for the sim and the coordinator). Before its
/// first tick it never lists them: hundreds of agents starting together on
/// a loaded machine all wait in silence, and their listings starved the
/// sim they waited for (N = 500 never started). Until then an agent whose
/// parent (the coordinator or host that started it) is gone ends instead.
#[derive(Debug, Clone)]
pub struct RunnerConfig {
    /// How often the agent wakes without a tick to read its assignment
    /// service (the heartbeat) and re-send its echo.
    pub liveness_check: Duration,
    /// Silence from both the sim (no tick) and the coordinator (no
    /// assignment sample) after which the agent looks for them.
    pub silence: Duration,
    /// At least this long between two looks (a look lists every node).
    pub check_every: Duration,
}

impl Default for RunnerConfig {
    fn default() -> Self {
        Self {
            liveness_check: Duration::from_secs(1),
            silence: Duration::from_secs(5),
            check_every: Duration::from_secs(2),
        }
    }
}

/// The agent: its ports, its controller and what it last received.
pub struct Agent {
    ports: Ports,
    controller: Controller,
    cfg: RunnerConfig,
    assignment: Assignment,
    /// The newest valid sensor sample: own pose, proximity reading,
    /// neighbour poses (None until one came).
    sensor: Option<Sensor>,
    neighbour_poses: Vec<Option<Pose>>,
    last_tick: Instant,
    /// Whether a tick came yet.
    ticked: bool,
    /// The process that started this one, at start-up.
    parent: u32,
    /// When the coordinator was last heard (an assignment sample).
    last_heard: Instant,
    next_liveness_check: Instant,
    rejected_assignments: u64,
    rejected_poses: u64,
}

impl Agent {
    pub fn new(ports: Ports, controller: Controller, cfg: RunnerConfig) -> Self {
        let robot = ports.robot;
        let next_liveness_check = Instant::now();
        Self {
            ports,
            controller,
            cfg,
            assignment: Assignment::idle(robot),
            sensor: None,
            neighbour_poses: Vec::new(),
            last_tick: Instant::now(),
            ticked: false,
            parent: std::os::unix::process::parent_id(),
            last_heard: Instant::now(),
            next_liveness_check,
            rejected_assignments: 0,
            rejected_poses: 0,
        }
    }

    /// Runs until a signal or until orphaned.
    pub fn run(&mut self) -> Result<Exit, RunError> {
        let waitset = WaitSetBuilder::new()
            .signal_handling_mode(SignalHandlingMode::HandleTerminationRequests)
            .create::<Svc>()
            .map_err(|e| RunError::WaitSet(format!("{e:?}")))?;
        let listener = self
            .ports
            .tick
            .take()
            .ok_or_else(|| RunError::WaitSet("the agent runs only once".into()))?;
        let tick = waitset
            .attach_notification(&listener)
            .map_err(|e| RunError::WaitSet(format!("{e:?}")))?;
        let interval = waitset
            .attach_interval(self.cfg.liveness_check)
            .map_err(|e| RunError::WaitSet(format!("{e:?}")))?;
        let mut exit = None;
        let mut failure = None;
        // A stop and continue (SIGSTOP, then SIGCONT: a debugger, Ctrl-Z
        // and fg) breaks the wait off as a signal would (EINTR), and
        // iceoryx2 reports it as an interrupt: wait again. A real SIGINT or
        // SIGTERM is seen by the next wait, before it blocks.
        let result = loop {
            let result = waitset.wait_and_process(|id| {
                if id.has_event_from(&tick) {
                    // Drain the listener, or the WaitSet wakes again at once.
                    let _ = listener.try_wait(|_| {});
                    self.last_tick = Instant::now();
                    self.ticked = true;
                    if let Err(e) = self.on_tick() {
                        failure = Some(e);
                        return CallbackProgression::Stop;
                    }
                }
                if id.has_event_from(&interval) {
                    // The coordinator's heartbeat (or a new assignment).
                    if let Err(e) = self.read_assignment() {
                        failure = Some(e);
                        return CallbackProgression::Stop;
                    }
                    // Re-send the echo: iceoryx2 hands history to a new
                    // subscriber (an attaching coordinator) only on a send.
                    if self.assignment.epoch > 0 {
                        let _ = self.ports.held.send_copy(self.assignment);
                    }
                    let silence = self.cfg.silence;
                    if self.last_tick.elapsed() >= silence
                        && self.last_heard.elapsed() >= silence
                        && Instant::now() >= self.next_liveness_check
                        && {
                            self.next_liveness_check = Instant::now() + self.cfg.check_every;
                            self.orphaned()
                        }
                    {
                        exit = Some(Exit::Orphaned);
                        return CallbackProgression::Stop;
                    }
                }
                CallbackProgression::Continue
            });
            if matches!(result, Ok(WaitSetRunResult::Interrupt))
                && exit.is_none()
                && failure.is_none()
            {
                continue;
            }
            break result;
        };
        if let Some(e) = failure {
            return Err(e);
        }
        if let Some(e) = exit {
            return Ok(e);
        }
        match result {
            Ok(_) => Ok(Exit::Signal),
            Err(e) => Err(RunError::WaitSet(format!("{e:?}"))),
        }
    }

    /// One step: read, decide, command.
    fn on_tick(&mut self) -> Result<(), RunError> {
        self.read_assignment()?;
        let robot = self.ports.robot;
        while let Ok(Some(s)) = self.ports.sensor.receive() {
            if s.robot == robot && s.own.robot == robot && s.own.is_finite() {
                self.sensor = Some(*s);
            } else {
                self.rejected_poses += 1;
            }
        }
        // A motion of the formed shape (sent once per motion).
        while let Ok(Some(m)) = self.ports.motion.receive() {
            if let Err(why) = self.controller.set_motion(*m) {
                tracing::warn!("robot {robot}: motion of epoch {} refused: {why}", m.epoch);
            }
        }
        let Some(sensor) = &self.sensor else {
            return Ok(());
        };
        // A neighbour the sample does not carry (asked for only in the last
        // command, after a new assignment) is skipped for this step.
        for (slot, n) in self
            .neighbour_poses
            .iter_mut()
            .zip(self.assignment.neighbours())
        {
            *slot = sensor.neighbour(n.robot).filter(|p| p.is_finite()).copied();
        }
        let cmd = self.controller.answer(
            &self.assignment,
            &sensor.own,
            &self.neighbour_poses,
            &sensor.proximity,
        );
        if let Err(e) = self.ports.command.send_copy(cmd) {
            tracing::warn!("robot {robot}: command not sent: {e:?}");
        }
        let _ = self.ports.command_ready.notify();
        Ok(())
    }

    /// Takes a new assignment if one arrived and it is valid; any sample
    /// (the same assignment again is the coordinator's heartbeat) counts
    /// as hearing the coordinator.
    fn read_assignment(&mut self) -> Result<(), RunError> {
        let mut newest = None;
        while let Ok(Some(a)) = self.ports.assignment.receive() {
            newest = Some(*a);
        }
        let Some(a) = newest else { return Ok(()) };
        self.last_heard = Instant::now();
        if a.epoch == self.assignment.epoch {
            return Ok(());
        }
        let check = if a.robot == self.ports.robot {
            a.validate()
        } else {
            Err("assignment for another robot")
        };
        if let Err(why) = check {
            self.rejected_assignments += 1;
            tracing::warn!(
                "robot {}: assignment epoch {} rejected: {why}",
                self.ports.robot,
                a.epoch
            );
            return Ok(());
        }
        let robots = a.neighbours().len();
        self.neighbour_poses = vec![None; robots];
        self.assignment = a;
        let _ = self.ports.held.send_copy(a);
        tracing::info!(
            "robot {}: assignment epoch {} ({} neighbours)",
            self.ports.robot,
            a.epoch,
            robots
        );
        Ok(())
    }

    /// Whether neither the sim nor the coordinator of this swarm is alive
    /// (on a remote host, the bridge stands in for both). Before the first
    /// tick: whether the process that started this one is gone (O(1); see
    /// [`RunnerConfig`]).
    fn orphaned(&self) -> bool {
        if !self.ticked {
            return std::os::unix::process::parent_id() != self.parent;
        }
        let names = &self.ports.names;
        let wanted = [names.sim_node(), names.coordinator_node()];
        let bridge = names.bridge_node_prefix();
        let mut alive = false;
        let _ = Node::<Svc>::list(self.ports.node.config(), |state| {
            if let NodeState::Alive(view) = &state
                && let Some(details) = view.details()
                && (wanted.iter().any(|w| details.name().as_str() == w)
                    || details.name().as_str().starts_with(&bridge))
            {
                alive = true;
                return CallbackProgression::Stop;
            }
            CallbackProgression::Continue
        });
        !alive
    }
}
