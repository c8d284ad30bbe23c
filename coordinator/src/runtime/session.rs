//! A running swarm under one coordinator: started once, formed (and
//! re-formed) any number of times, supervised step by step, shut down. The
//! `run` command, the sketch page and fault recovery all drive it.

use super::faults::{DeadNodeWatch, FaultRecord};
use super::launch::{LaunchConfig, LaunchError, Swarm};
use super::ports::{Ports, PortsError, Snapshot};
use crate::plan::Vec2;
use crate::plan::formation::{Formation, FormationError, FormationParams, plan_formation};
use crate::plan::obstacles::{avoid_obstacles, is_clear};
use crate::plan::route::plan_routes;
use std::ops::ControlFlow;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};
use swarm_msgs::{Names, SimCommand};

/// Why a session could not start or form.
#[derive(Debug, thiserror::Error)]
pub enum SessionError {
    #[error(transparent)]
    Names(#[from] swarm_msgs::names::SwarmNameError),
    #[error(transparent)]
    Ports(#[from] PortsError),
    #[error(transparent)]
    Launch(#[from] LaunchError),
    #[error("cannot plan the formation: {0}")]
    Formation(#[from] FormationError),
    #[error("the agents did not take assignment {epoch} within {waited_s:.0} s")]
    AssignmentTimeout { epoch: u64, waited_s: f64 },
    #[error("the sim exited ({0})")]
    SimExited(String),
    #[error("cannot install the signal handler: {0}")]
    Signal(std::io::Error),
    #[error("no robot is left alive to form the shape")]
    NoRobotsAlive,
}

/// Why supervision ended without the caller's answer.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Ended {
    /// The sim process exited.
    SimExited(String),
    /// SIGINT or SIGTERM reached the coordinator.
    Signal,
    /// After a fault the survivors could not be given a new formation.
    Replan(String),
}

pub struct Session {
    pub ports: Ports,
    pub swarm: Swarm,
    pub launch: LaunchConfig,
    pub params: FormationParams,
    /// The newest assignment epoch sent.
    pub epoch: u64,
    pub formation: Option<Formation>,
    /// The newest snapshot seen.
    pub last: Snapshot,
    pub(super) stop: Arc<AtomicBool>,
    pub started: Instant,
    /// How long the processes took to start and answer a first step.
    pub startup: Duration,
    /// Whether each robot's agent is alive (as far as the coordinator knows).
    pub alive: Vec<bool>,
    /// Every agent or sim that died, in order.
    pub faults: Vec<FaultRecord>,
    /// Restart dead agents (and a dead sim) instead of forming without them.
    pub respawn: bool,
    /// The requested shape, strongest target first.
    pub(super) targets: Vec<Vec2>,
    pub(super) dead_watch: DeadNodeWatch,
    /// When the sim process was seen gone (None: it runs).
    pub(super) sim_down: Option<Instant>,
}

impl Session {
    /// Opens the coordinator's ports, starts the sim and the agents, and
    /// waits until every agent answers.
    pub fn start(launch: LaunchConfig, params: FormationParams) -> Result<Self, SessionError> {
        let started = Instant::now();
        let names = Names::new(&launch.swarm)?;
        // Ports first: the coordinator owns the assignment services (one
        // publisher each), so a second coordinator on this swarm fails here.
        let ports = Ports::open(&names, launch.robots, launch.domain.as_deref())?;
        let stop = Arc::new(AtomicBool::new(false));
        let mut swarm = Swarm::spawn(&launch)?;
        let startup = Duration::from_secs(15) + Duration::from_millis(40 * launch.robots as u64);
        let last = swarm.wait_ready(&ports, startup)?;
        let startup = started.elapsed();
        let dead_watch = DeadNodeWatch::new(&names, Duration::from_millis(100));
        let mut alive = vec![true; launch.robots];
        let mut faults = Vec::new();
        for (k, agent) in swarm.agents.iter_mut().enumerate() {
            if let Some(status) = agent.try_exited() {
                eprintln!(
                    "agent {k} exited during start-up ({status}); the swarm forms without it"
                );
                alive[k] = false;
                faults.push(FaultRecord::startup(k, started.elapsed().as_secs_f64()));
            }
        }
        let session = Self {
            alive,
            faults,
            respawn: false,
            targets: Vec::new(),
            dead_watch,
            sim_down: None,
            ports,
            swarm,
            launch,
            params,
            epoch: 0,
            formation: None,
            last,
            stop,
            started,
            startup,
        };
        session.install_signal_handlers()?;
        Ok(session)
    }

    /// Ctrl-C or SIGTERM: stop the swarm cleanly instead of orphaning it.
    pub(super) fn install_signal_handlers(&self) -> Result<(), SessionError> {
        for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
            signal_hook::flag::register(sig, Arc::clone(&self.stop))
                .map_err(SessionError::Signal)?;
        }
        Ok(())
    }

    /// The robots' newest positions, in robot order.
    pub fn positions(&self) -> Vec<Vec2> {
        self.last
            .poses
            .iter()
            .map(|p| Vec2::new(p.x, p.y))
            .collect()
    }

    /// Plans `targets` from where the robots are now, sends every agent its
    /// new assignment, waits until they all act on it, and lets the sim run.
    pub fn form(&mut self, targets: &[Vec2]) -> Result<&Formation, SessionError> {
        self.targets = targets.to_vec();
        self.reform()
    }

    /// Plans the requested shape for the robots alive now: the strongest
    /// targets, as many as there are live robots, placed clear of the dead
    /// robots (which stay where they stopped).
    pub fn reform(&mut self) -> Result<&Formation, SessionError> {
        let all = self.positions();
        let ids: Vec<usize> = (0..all.len()).filter(|&k| self.alive[k]).collect();
        if ids.is_empty() {
            return Err(SessionError::NoRobotsAlive);
        }
        let robots: Vec<Vec2> = ids.iter().map(|&k| all[k]).collect();
        let n = self.targets.len().min(ids.len());
        let obstacles: Vec<Vec2> = (0..all.len())
            .filter(|&k| !self.alive[k])
            .map(|k| all[k])
            .collect();
        let mut targets = self.targets[..n].to_vec();
        let mut formation = loop {
            let mut formation = plan_formation(&targets, &robots, &self.params)?;
            formation.robot_for_target =
                formation.robot_for_target.iter().map(|&i| ids[i]).collect();
            formation.parking = formation
                .parking
                .iter()
                .map(|&(i, p)| (ids[i], p))
                .collect();
            if obstacles.is_empty() {
                break formation;
            }
            let [w, h] = self.params.arena;
            let m = self.params.margin;
            let bounds = [-w / 2.0 + m, w / 2.0 - m, -h / 2.0 + m, h / 2.0 - m];
            let members = formation.robot_for_target.clone();
            let member_pos: Vec<Vec2> = members.iter().map(|&k| all[k]).collect();
            if avoid_obstacles(&mut formation, &member_pos, &members, &obstacles, bounds)
                .map_err(FormationError::from)?
                .is_some()
            {
                break formation;
            }
            // No turn or shift of the whole shape clears the stopped robots:
            // leave out the targets they block (the rest of the shape still
            // forms) rather than send robots where they cannot go.
            let keep: Vec<Vec2> = targets
                .iter()
                .zip(&formation.placed)
                .filter(|(_, q)| is_clear(Vec2::new(q[0], q[1]), &obstacles))
                .map(|(t, _)| *t)
                .collect();
            if keep.len() == targets.len() || keep.len() < 3 {
                tracing::warn!("the formation cannot be placed clear of the stopped robots");
                break formation;
            }
            tracing::warn!(
                "no turn or shift of the formation clears the stopped robots: leaving out {} of its {} targets",
                targets.len() - keep.len(),
                targets.len()
            );
            targets = keep;
        };
        let (routed, no_way) = plan_routes(&mut formation, &all, &obstacles, self.params.arena);
        if no_way > 0 {
            tracing::warn!("{no_way} robots have no way round the stopped robots");
        }
        tracing::debug!(?obstacles, placed = ?formation.placed, routes = ?formation.routes, routed, "re-formed");
        self.epoch += 1;
        formation.epoch = self.epoch;
        let assignments = formation.assignments(self.epoch, self.launch.robots);
        for a in &assignments {
            self.ports.assign(a);
        }
        self.wait_for_epoch(self.epoch, &assignments)?;
        self.ports.control(SimCommand::Run);
        Ok(self.formation.insert(formation))
    }

    /// Waits until every responsive agent echoes `epoch` in its commands.
    /// Re-sends the assignments every half second meanwhile: iceoryx2 hands
    /// its history to a new subscriber (a restarted agent) only when the
    /// publisher sends again.
    fn wait_for_epoch(
        &mut self,
        epoch: u64,
        assignments: &[swarm_msgs::Assignment],
    ) -> Result<(), SessionError> {
        let start = Instant::now();
        let limit = Duration::from_secs(10);
        let mut resent = Instant::now();
        while start.elapsed() < limit {
            if resent.elapsed() > Duration::from_millis(500) {
                for a in assignments {
                    self.ports.assign(a);
                }
                resent = Instant::now();
            }
            if let Some(status) = self.swarm.sim.try_exited() {
                return Err(SessionError::SimExited(status.to_string()));
            }
            self.handle_bridges();
            if let Some(s) = self.ports.next_snapshot(Duration::from_millis(50)) {
                let acked = s.status.min_epoch >= epoch && s.status.epoch_lagging == 0;
                self.last = s;
                if acked {
                    return Ok(());
                }
            }
        }
        Err(SessionError::AssignmentTimeout {
            epoch,
            waited_s: limit.as_secs_f64(),
        })
    }

    /// Hands every new snapshot (oldest first, none skipped unless the
    /// coordinator falls 256 steps behind) to `on_step` until it breaks.
    pub fn supervise<T>(
        &mut self,
        mut on_step: impl FnMut(&Snapshot, &Formation) -> ControlFlow<T>,
    ) -> Result<T, Ended> {
        loop {
            if self.stop.load(Ordering::Relaxed) {
                return Err(Ended::Signal);
            }
            if let Err(e) = self.handle_faults() {
                return Err(Ended::Replan(e.to_string()));
            }
            if self.sim_down.is_some() {
                continue;
            }
            for snap in self.ports.snapshots(Duration::from_millis(100)) {
                if snap.poses.len() != self.launch.robots || snap.status.paused == 1 {
                    continue;
                }
                if self.last.status.step + 1 < snap.status.step && self.last.status.paused == 0 {
                    tracing::warn!(
                        "supervisor fell behind: steps {}..{} not evaluated",
                        self.last.status.step + 1,
                        snap.status.step
                    );
                }
                let flow = match &self.formation {
                    Some(f) => on_step(&snap, f),
                    None => ControlFlow::Continue(()),
                };
                self.last = snap;
                if let ControlFlow::Break(t) = flow {
                    return Ok(t);
                }
            }
        }
    }

    /// Pauses the sim, then stops every process and reaps it.
    pub fn shutdown(&mut self) {
        self.ports.control(SimCommand::Shutdown);
        self.swarm.shutdown(Duration::from_secs(3));
    }
}

impl Drop for Session {
    fn drop(&mut self) {
        self.shutdown();
    }
}
