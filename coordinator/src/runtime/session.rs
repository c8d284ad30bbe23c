//! A running swarm under one coordinator, its whole life in one place:
//! [`Session::start`] (spawn the sim and the agents, wait for every agent)
//! or [`Session::attach`] (take over a swarm whose coordinator died),
//! [`Session::form`] (plan from where the robots stand and hand out the
//! assignments), [`Session::supervise`] (every step to the caller, with
//! fault recovery in between, `session/recover.rs`), [`Session::shutdown`]. The `run` command,
//! the sketch page and `attach` all drive it.
//!
//! The policies it applies live in their own modules: planning in the
//! `planner` crate, what a dead process means in [`super::recovery`], the
//! second host's bridges in [`super::remote`], reading the agents' echoes
//! in [`super::attach`].

use super::attach::{AttachError, HeldFormation};
use super::faults::FaultRecord;
use super::launch::{LaunchConfig, LaunchError, Swarm};
use super::ports::{Ports, Snapshot};
use super::recovery::Recovery;
use super::schedule::{Schedule, ScheduledFault};
use planner::formation::{Formation, FormationError, FormationParams, plan_formation};
use std::ops::ControlFlow;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};
use swarm_msgs::ipc::PortsError;
use swarm_msgs::{Names, SimCommand, Vec2};

mod motion;
mod recover;
mod scheduled;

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
    #[error(transparent)]
    Attach(#[from] AttachError),
    #[error(transparent)]
    FdLimit(#[from] super::fd_limit::FdLimitError),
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

/// Paused steps a lockstep formation waits after every agent acted on it
/// (see [`Session::wait_for_epoch`]); the sim re-publishes one every 50 ms.
const SETTLE_STEPS: u32 = 4;
/// ... and at least this long.
const SETTLE_TIME: Duration = Duration::from_millis(300);

/// What [`Session::on_fault`] calls with every fault as it is recorded.
type FaultHook = Box<dyn FnMut(&FaultRecord) + Send>;

/// How the session plans a formation: the requested targets, every robot's
/// position, the stopped robots, the parameters, and the formation in
/// force (if any). By default [`plan_formation`], which does not look at
/// the formation in force; a storyboard plans with continuity between
/// frames ([`super::storyboard::continuity::plan_transition`]).
pub type PlanFn = fn(
    &[Vec2],
    &[Vec2],
    &[usize],
    &FormationParams,
    Option<&Formation>,
) -> Result<Formation, FormationError>;

/// [`plan_formation`] as a [`PlanFn`].
fn plan_fresh(
    targets: &[Vec2],
    positions: &[Vec2],
    stopped: &[usize],
    params: &FormationParams,
    _in_force: Option<&Formation>,
) -> Result<Formation, FormationError> {
    plan_formation(targets, positions, stopped, params)
}

/// The coordinator's side of a running swarm.
pub struct Session {
    ports: Ports,
    swarm: Swarm,
    launch: LaunchConfig,
    params: FormationParams,
    /// The requested shape, strongest target first.
    targets: Vec<Vec2>,
    /// The newest assignment epoch sent, and the formation it carried.
    epoch: u64,
    formation: Option<Formation>,
    /// The newest snapshot seen.
    last: Snapshot,
    /// Whether each robot's agent is alive (as far as the coordinator knows).
    alive: Vec<bool>,
    /// Every agent, sim or bridge that died, in order.
    faults: Vec<FaultRecord>,
    recovery: Recovery,
    stop: Arc<AtomicBool>,
    started: Instant,
    /// How long the processes took to start and answer a first step.
    startup: Duration,
    /// Told of every fault as it is recorded (the MCAP recording's events).
    fault_hook: Option<FaultHook>,
    /// Faults already told to the hook.
    faults_told: usize,
    /// The scenario's faults not applied yet.
    schedule: Schedule,
    /// Told of every scheduled moment as it is applied.
    scheduled_hook: Option<scheduled::ScheduledHook>,
    /// A session attached to a swarm whose coordinator died: it lets the
    /// sim run past pauses the dead coordinator's schedule left in it.
    adopted: bool,
    /// How every formation is planned (see [`PlanFn`]).
    plan: PlanFn,
    /// The `motion` publisher, opened by the first travel (`session/motion.rs`).
    motion:
        Option<iceoryx2::port::publisher::Publisher<swarm_msgs::ipc::Svc, swarm_msgs::Motion, ()>>,
}

impl Session {
    /// Opens the coordinator's ports, starts the sim and the agents, and
    /// waits until every agent answers.
    pub fn start(launch: LaunchConfig, params: FormationParams) -> Result<Self, SessionError> {
        Self::start_scheduled(launch, params, Vec::new())
    }

    /// [`Session::start`] with a fault schedule: the sim pauses itself at
    /// each entry's time and [`Session::supervise`] applies it there
    /// (see [`super::schedule`]).
    pub fn start_scheduled(
        launch: LaunchConfig,
        params: FormationParams,
        faults: Vec<ScheduledFault>,
    ) -> Result<Self, SessionError> {
        let schedule = Schedule::new(faults);
        let started = Instant::now();
        let stop = stop_on_signal()?;
        let names = Names::new(&launch.swarm)?;
        super::fd_limit::raise_for(launch.robots)?;
        warn_if_in_use(&names, launch.domain.as_deref());
        // Ports first: the coordinator owns the assignment services (one
        // publisher each), so a second coordinator on this swarm fails here.
        let ports = Ports::open(&names, launch.robots, launch.domain.as_deref())?;
        let mut swarm = Swarm::spawn_pausing(&launch, &schedule.times())?;
        let startup = Duration::from_secs(15) + Duration::from_millis(40 * launch.robots as u64);
        let last = swarm.wait_ready(&ports, startup)?;
        let mut alive = vec![true; launch.robots];
        let mut faults = Vec::new();
        for (k, agent) in swarm.agents.iter_mut().enumerate() {
            if let Some(status) = agent.try_exited() {
                eprintln!(
                    "agent {k} exited during start-up ({status}); the swarm forms without it"
                );
                alive[k] = false;
                faults.push(FaultRecord::startup(k, agent.exit_time(), started));
            }
        }
        let mut session = Self::assemble(
            ports, swarm, launch, params, last, alive, faults, started, stop,
        )?;
        session.schedule = schedule;
        Ok(session)
    }

    /// Takes over the running swarm `launch.swarm`, whose coordinator died:
    /// the formation is rebuilt from what the agents echo on `held`.
    pub fn attach(launch: LaunchConfig, params: FormationParams) -> Result<Self, SessionError> {
        let started = Instant::now();
        let stop = stop_on_signal()?;
        let HeldFormation {
            ports,
            first,
            formation,
            alive,
            launch,
            hosts,
        } = super::attach::take_over(launch, params.arena)?;
        eprintln!(
            "attached to swarm {:?}: {} robots, {} in the formation (epoch {})",
            launch.swarm,
            launch.robots,
            formation.robot_for_target.len(),
            formation.epoch
        );
        let mut swarm = Swarm::adopted(&launch);
        swarm.hosts = hosts;
        let mut session = Self::assemble(
            ports,
            swarm,
            launch,
            params,
            first,
            alive,
            Vec::new(),
            started,
            stop,
        )?;
        session.targets = formation.placed.clone();
        session.epoch = formation.epoch;
        session.formation = Some(formation);
        session.adopted = true;
        if session.last.status.paused == 1 {
            session.resume_adopted(session.last.clone());
        }
        Ok(session)
    }

    #[allow(clippy::too_many_arguments)]
    fn assemble(
        ports: Ports,
        swarm: Swarm,
        launch: LaunchConfig,
        params: FormationParams,
        last: Snapshot,
        alive: Vec<bool>,
        faults: Vec<FaultRecord>,
        started: Instant,
        stop: Arc<AtomicBool>,
    ) -> Result<Self, SessionError> {
        let names = Names::new(&launch.swarm)?;
        let mut ports = ports;
        for (k, _) in alive.iter().enumerate().filter(|(_, a)| !**a) {
            ports.retire(k, true);
        }
        Ok(Self {
            ports,
            swarm,
            launch,
            params,
            targets: Vec::new(),
            epoch: 0,
            formation: None,
            last,
            alive,
            faults,
            recovery: Recovery::new(&names),
            stop,
            started,
            startup: started.elapsed(),
            fault_hook: None,
            faults_told: 0,
            schedule: Schedule::default(),
            scheduled_hook: None,
            adopted: false,
            plan: plan_fresh,
            motion: None,
        })
    }

    /// Plans `targets` from where the robots are now, sends every agent its
    /// new assignment, waits until they all act on it, and lets the sim run.
    pub fn form(&mut self, targets: &[Vec2]) -> Result<&Formation, SessionError> {
        self.targets = targets.to_vec();
        self.reform()
    }

    /// Plans the requested shape again for the robots alive now (the dead
    /// ones stay where they stopped, as obstacles) and hands it out.
    pub fn reform(&mut self) -> Result<&Formation, SessionError> {
        // A paused lockstep sim (the first formation) waits for every live
        // agent, so the first step is the same whatever the machine's pace.
        let held = self.launch.mode == "lockstep" && self.last.status.paused == 1;
        self.reform_then(held)?;
        // Not past a scheduled pause the sim is holding (it is applied
        // when supervision sees it).
        if !(self.last.status.paused == 1 && self.schedule.due(self.last.status.time_s)) {
            self.ports.control(SimCommand::Run);
        }
        Ok(self.formation.as_ref().expect("just formed"))
    }

    /// Plans and hands out the shape (see [`Session::reform`]) and waits
    /// until every responsive agent acts on it or, with `every_agent`,
    /// until every live agent does (a restarted one too); leaves the sim
    /// as it is.
    fn reform_then(&mut self, every_agent: bool) -> Result<(), SessionError> {
        loop {
            if !self.alive.contains(&true) {
                return Err(SessionError::NoRobotsAlive);
            }
            let positions: Vec<Vec2> = self
                .last
                .poses
                .iter()
                .map(|p| Vec2::new(p.x, p.y))
                .collect();
            let stopped: Vec<usize> = (0..positions.len()).filter(|&k| !self.alive[k]).collect();
            let mut formation = (self.plan)(
                &self.targets,
                &positions,
                &stopped,
                &self.params,
                self.formation.as_ref(),
            )?;
            self.epoch += 1;
            formation.epoch = self.epoch;
            let assignments = formation.assignments(self.epoch, self.launch.robots);
            for a in &assignments {
                self.ports.assign(a);
            }
            if self.wait_for_epoch(self.epoch, &assignments, every_agent)? {
                self.swarm.formed(&formation);
                self.formation = Some(formation);
                return Ok(());
            }
            // An agent died while the assignments went out (one that could
            // not open its ports, say): plan again without it.
        }
    }

    /// Waits until every responsive agent (with `every_agent`: every live
    /// one) echoes `epoch` in its commands.
    /// Re-sends the assignments every half second meanwhile: iceoryx2 hands
    /// its history to a new subscriber (a restarted agent) only when the
    /// publisher sends again.
    fn wait_for_epoch(
        &mut self,
        epoch: u64,
        assignments: &[swarm_msgs::Assignment],
        every_agent: bool,
    ) -> Result<bool, SessionError> {
        let live = self.alive.iter().filter(|a| **a).count() as u32;
        let lockstep = self.launch.mode == "lockstep";
        let mut settle = SETTLE_STEPS;
        let mut acked_at: Option<Instant> = None;
        let start = Instant::now();
        // Every agent opens its new neighbours' pose services on the way:
        // a few seconds per hundred agents on two cores in a debug build.
        let limit = Duration::from_secs(10) + Duration::from_millis(20 * live as u64);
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
            self.recover_bridges();
            let dead = self
                .recovery
                .dead_agents(&mut self.swarm, &self.ports, &self.alive);
            if !dead.is_empty() {
                self.note_dead(&dead)?;
                return Ok(false);
            }
            if let Some(s) = self.ports.next_snapshot(Duration::from_millis(50)) {
                let acked = s.status.min_epoch >= epoch
                    && s.status.epoch_lagging == 0
                    && (!every_agent || s.status.responsive >= live);
                let paused = s.status.paused == 1;
                self.last = s;
                if acked {
                    // A paused lockstep sim: a few more paused steps, so
                    // that every agent answers again with its new
                    // neighbours' poses in (an agent subscribes to them
                    // when its assignment arrives, and its first answer
                    // may miss them): the step after the pause then takes
                    // the same commands whatever the machine's pace.
                    let since = *acked_at.get_or_insert_with(Instant::now);
                    if !paused || !lockstep || (settle == 0 && since.elapsed() >= SETTLE_TIME) {
                        return Ok(true);
                    }
                    settle = settle.saturating_sub(1);
                } else {
                    acked_at = None;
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
    /// Between steps it recovers from faults: a dead agent's robot stops
    /// and the rest re-form (or the agent is restarted), a dead sim is
    /// restarted or waited for, a dead bridge is restarted.
    pub fn supervise<T>(
        &mut self,
        mut on_step: impl FnMut(&Snapshot, &Formation) -> ControlFlow<T>,
    ) -> Result<T, Ended> {
        loop {
            if self.stop.load(Ordering::Relaxed) {
                return Err(Ended::Signal);
            }
            if let Err(e) = self.recover() {
                return Err(Ended::Replan(e.to_string()));
            }
            if self.recovery.sim_down() {
                continue;
            }
            for snap in self.ports.snapshots(Duration::from_millis(100)) {
                if snap.poses.len() != self.launch.robots {
                    continue;
                }
                if snap.status.paused == 1 {
                    if let Err(e) = self.on_paused(snap) {
                        return Err(Ended::Replan(e.to_string()));
                    }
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

    /// Lets the sim's clock run (the page streams idle robots before the
    /// first drawing).
    pub fn run_sim(&mut self) {
        self.ports.control(SimCommand::Run);
    }

    /// Pauses the sim and waits (up to `limit`) for its first paused
    /// snapshot, which becomes [`Session::last`], so that the next
    /// [`Session::form`] hands out its formation with the clock held (a
    /// storyboard's next frame, in lockstep). Returns the steps the sim
    /// made before the pause took effect, oldest first.
    pub fn pause_sim(&mut self, limit: Duration) -> Vec<Snapshot> {
        self.ports.control(SimCommand::Pause);
        self.wait_paused(limit)
    }

    /// [`Session::pause_sim`] at step `step`, fixed in advance: the sim
    /// steps on until its count reaches it, then pauses (at once if it
    /// has), so the pause lands on the same step on every run.
    pub fn pause_sim_at(&mut self, step: u64, limit: Duration) -> Vec<Snapshot> {
        self.ports.pause_at(step);
        self.wait_paused(limit)
    }

    /// Waits (up to `limit`) for the sim's first paused snapshot, which
    /// becomes [`Session::last`]; the steps before it, oldest first.
    fn wait_paused(&mut self, limit: Duration) -> Vec<Snapshot> {
        let mut stepped = Vec::new();
        let start = Instant::now();
        while start.elapsed() < limit {
            for s in self.ports.snapshots(Duration::from_millis(50)) {
                if s.poses.len() != self.launch.robots {
                    continue;
                }
                let paused = s.status.paused == 1;
                self.last = s.clone();
                if paused {
                    return stepped;
                }
                stepped.push(s);
            }
        }
        stepped
    }

    /// Every snapshot since the last call (waiting up to `timeout`), for a
    /// caller that streams the robots while no formation is in force; the
    /// newest becomes [`Session::last`].
    pub fn idle_snapshots(&mut self, timeout: Duration) -> Vec<Snapshot> {
        let snaps = self.ports.snapshots(timeout);
        if let Some(s) = snaps
            .iter()
            .rev()
            .find(|s| s.poses.len() == self.launch.robots)
        {
            self.last = s.clone();
        }
        snaps
    }

    /// Why the sim process exited, if it did.
    pub fn sim_exited(&mut self) -> Option<String> {
        self.swarm.sim.try_exited().map(|s| s.to_string())
    }

    /// Drops the formation in force (the page waits for a new drawing).
    pub fn clear_formation(&mut self) {
        self.formation = None;
    }

    /// The formation parameters of the next [`Session::form`] (the page's
    /// upright option, per drawing).
    pub fn set_formation_params(&mut self, params: FormationParams) {
        self.params = params;
    }

    /// Plans every later formation with `plan` (see [`PlanFn`]).
    pub fn set_planner(&mut self, plan: PlanFn) {
        self.plan = plan;
    }

    /// Restart dead agents (and a dead sim) instead of forming without them.
    pub fn set_respawn(&mut self, respawn: bool) {
        self.recovery.respawn = respawn;
    }

    pub fn formation(&self) -> Option<&Formation> {
        self.formation.as_ref()
    }

    /// The newest assignment epoch sent.
    pub fn epoch(&self) -> u64 {
        self.epoch
    }

    /// The newest snapshot seen.
    pub fn last(&self) -> &Snapshot {
        &self.last
    }

    pub fn launch(&self) -> &LaunchConfig {
        &self.launch
    }

    pub fn faults(&self) -> &[FaultRecord] {
        &self.faults
    }

    /// How long the processes took to start and answer a first step.
    pub fn startup(&self) -> Duration {
        self.startup
    }

    /// The sim's pid (0 when the session adopted a running swarm).
    pub fn sim_pid(&self) -> u32 {
        self.swarm.sim.pid()
    }

    /// Every agent's pid, in robot order (empty for an adopted swarm).
    pub fn agent_pids(&self) -> Vec<u32> {
        self.swarm.agent_pids()
    }

    fn wall_s(&self) -> f64 {
        self.started.elapsed().as_secs_f64()
    }

    /// Pauses the sim, then stops every process and reaps it.
    pub fn shutdown(&mut self) {
        self.ports.control(SimCommand::Shutdown);
        self.swarm.shutdown(Duration::from_secs(3));
    }
}

/// Ctrl-C or SIGTERM: a flag the session checks, so the swarm is stopped
/// cleanly instead of orphaned. Installed before any process starts: a
/// signal during start-up then ends the run as soon as it supervises.
fn stop_on_signal() -> Result<Arc<AtomicBool>, SessionError> {
    let stop = Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(sig, Arc::clone(&stop)).map_err(SessionError::Signal)?;
    }
    Ok(stop)
}

/// Warns when services of this swarm name already exist and live
/// processes hold them (another run, a tool, or a process squatting on a
/// robot's service): such a process can stand in for one of this run's
/// robots or keep an agent from opening its ports.
fn warn_if_in_use(names: &Names, domain: Option<&str>) {
    let Ok(services) = super::inspect::inspect(names, domain) else {
        return;
    };
    let held: Vec<&super::inspect::ServiceNodes> =
        services.iter().filter(|s| !s.nodes.is_empty()).collect();
    if held.is_empty() {
        return;
    }
    let mut nodes: Vec<&str> = held
        .iter()
        .flat_map(|s| s.nodes.iter().map(String::as_str))
        .collect();
    nodes.sort_unstable();
    nodes.dedup();
    eprintln!(
        "warning: swarm {:?} is already in use: {} of its services are held by live processes ({}), e.g. {}. \
         They can stand in for this run's robots or keep its agents from starting: stop them \
         (coordinator inspect --swarm {} shows them) or pick another --swarm name",
        names.swarm(),
        held.len(),
        nodes.join(", "),
        held[0].service,
        names.swarm()
    );
}

impl Drop for Session {
    fn drop(&mut self) {
        self.shutdown();
    }
}
