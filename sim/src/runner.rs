//! The simulator's main loop: publish the step's sensor samples, wait for
//! the agents' commands (lockstep) or for the next period (realtime),
//! integrate.

use crate::liveness::Liveness;
use crate::orphan_watch::OrphanWatch;
use crate::physics::World;
use crate::ports::Ports;
use crate::step::{advance, observe};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};
use swarm_msgs::ipc::SUPERVISOR_LAG;
use swarm_msgs::limits::MAX_NEIGHBOURS;
use swarm_msgs::{Pose, Proximity, Sensor, SimCommand, SimControl, SimStatus};

/// How simulated time advances.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Mode {
    /// Step t + 1 as soon as every live agent answered step t (and the
    /// coordinator took a step at most `SUPERVISOR_LAG` before it).
    Lockstep,
    /// One step per 1/30 s of wall-clock time.
    Realtime,
}

/// Settings of the loop.
#[derive(Debug, Clone)]
pub struct RunnerConfig {
    pub mode: Mode,
    /// Lockstep: how long to wait for a silent agent before looking whether
    /// its process still lives (its iceoryx2 node is alive). A dead one is
    /// stepped without (and not waited for until it answers again); a live
    /// one is waited for, up to `live_wait`, so that a busy machine never
    /// changes a lockstep run.
    pub deadline: Duration,
    /// Lockstep: the longest a step waits for agents whose process lives
    /// but does not answer (stopped, or hung) before going on without them.
    pub live_wait: Duration,
    /// Realtime: the wall-clock step period.
    pub period: Duration,
    /// While paused, how often the current step is re-published.
    pub paused_period: Duration,
    /// Sensing radius of the proximity reading, metres.
    pub sensing_radius: f64,
    /// Stop after this many steps (None: until told to shut down).
    pub max_steps: Option<u64>,
    /// Start running without waiting for a Run from the coordinator.
    pub start_running: bool,
    /// Lockstep: the longest the sim holds a step back for a coordinator
    /// that takes no new step off its snapshot queue (see
    /// `Runner::wait_for_supervisor`) before going on without it.
    pub supervisor_wait: Duration,
    /// Simulated times at which the sim pauses itself, as if told to, at
    /// the first step whose time reaches each (a scenario's fault
    /// schedule: the coordinator acts there and sends Run again). Sorted.
    pub pause_at: Vec<f64>,
}

impl Default for RunnerConfig {
    fn default() -> Self {
        Self {
            mode: Mode::Lockstep,
            deadline: Duration::from_millis(250),
            live_wait: Duration::from_secs(5),
            period: Duration::from_secs_f64(1.0 / 30.0),
            paused_period: Duration::from_millis(50),
            sensing_radius: 0.5,
            max_steps: None,
            start_running: false,
            supervisor_wait: Duration::from_secs(30),
            pause_at: Vec::new(),
        }
    }
}

/// What a robot's agent last did, as the sim sees it.
#[derive(Debug, Clone, Copy, Default)]
struct AgentState {
    /// Waited for in lockstep (answered recently).
    responsive: bool,
    /// The step of the last command received.
    last_step: Option<u64>,
    /// The epoch the last command echoed.
    epoch: u64,
    /// The command for the current step, if in.
    pending: Option<(f64, f64)>,
    /// When the last command arrived.
    answered: Option<Instant>,
    /// Out of the swarm (the coordinator says its agent died): never
    /// waited for, its commands refused, held still.
    retired: bool,
    /// The robots whose poses the agent's last command asked for (its
    /// graph neighbours): what its sensor samples carry.
    asked: [u32; MAX_NEIGHBOURS],
    asked_count: usize,
}

impl AgentState {
    fn asked(&self) -> &[u32] {
        &self.asked[..self.asked_count.min(MAX_NEIGHBOURS)]
    }
}

/// Why the loop ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Exit {
    Shutdown,
    Signal,
    MaxSteps,
    /// No coordinator and no agent of this swarm is alive: nobody to serve.
    Orphaned,
}

/// How often the sim looks for its coordinator and agents (see
/// `orphan_watch.rs` for how many looks in a row must find nobody).
const ORPHAN_CHECK: Duration = Duration::from_secs(2);

/// Slack of a scheduled pause time against the step's time, seconds (the
/// coordinator compares with the same slack).
pub const PAUSE_EPS: f64 = 1e-9;

/// Lockstep: an agent not waited for is waited for again once it answers
/// a step at most this many steps old.
const REJOIN_STEPS: u64 = 30;

/// The loop itself. Owns the world and the ports.
pub struct Runner {
    world: World,
    ports: Ports,
    cfg: RunnerConfig,
    agents: Vec<AgentState>,
    proximity: Vec<Proximity>,
    poses: Vec<Pose>,
    paused: bool,
    /// A pause the coordinator asked for at a step still to come
    /// (`SimControl::pause_at_step`).
    pause_at_step: Option<u64>,
    foreign_commands: u64,
    /// Commands refused because their robot is out of the swarm.
    retired_commands: u64,
    last_latency_us: u64,
    /// When the previous step was published, and the period since then.
    last_published: Option<Instant>,
    last_period_us: u64,
    /// Whether anybody of the swarm is left (a thread of its own looks).
    orphan_watch: OrphanWatch,
    /// The newest step the coordinator took off its snapshot queue (None
    /// until one says so: a sim without a coordinator never waits).
    taken: Option<u64>,
    /// The coordinator stopped taking steps for `supervisor_wait`: not
    /// waited for until it takes a new one.
    supervisor_silent: bool,
    /// Whose agents live, for a lockstep step waiting on silent ones.
    liveness: Liveness,
}

impl Runner {
    pub fn new(world: World, ports: Ports, mut cfg: RunnerConfig) -> Self {
        let n = world.len();
        cfg.pause_at.sort_by(f64::total_cmp);
        let paused = !cfg.start_running;
        let liveness = Liveness::new(ports.node.name().as_str());
        let orphan_watch = OrphanWatch::start(
            ports.node.config(),
            ports.node.name().as_str(),
            ORPHAN_CHECK,
        );
        Self {
            world,
            ports,
            cfg,
            agents: vec![AgentState::default(); n],
            proximity: Vec::with_capacity(n),
            poses: vec![Pose::default(); n],
            paused,
            pause_at_step: None,
            foreign_commands: 0,
            retired_commands: 0,
            last_latency_us: 0,
            last_published: None,
            last_period_us: 0,
            orphan_watch,
            taken: None,
            supervisor_silent: false,
            liveness,
        }
    }

    /// Runs until shut down, signalled or out of steps.
    pub fn run(&mut self, stop: &Arc<AtomicBool>) -> Exit {
        loop {
            if stop.load(Ordering::Relaxed) {
                return Exit::Signal;
            }
            if let Some(SimCommand::Shutdown) = self.read_control() {
                return Exit::Shutdown;
            }
            if self.orphan_watch.orphaned() {
                return Exit::Orphaned;
            }
            if let Some(max) = self.cfg.max_steps
                && self.world.step_count() >= max
            {
                return Exit::MaxSteps;
            }
            self.pause_if_scheduled();
            if self.wait_for_supervisor(stop) == Some(SimCommand::Shutdown) {
                return Exit::Shutdown;
            }
            let published = Instant::now();
            self.last_period_us = self
                .last_published
                .map_or(0, |t| published.duration_since(t).as_micros() as u64);
            self.last_published = Some(published);
            self.publish();
            let wait = if self.paused {
                self.cfg.paused_period
            } else {
                match self.cfg.mode {
                    Mode::Lockstep => self.cfg.deadline,
                    Mode::Realtime => self.cfg.period,
                }
            };
            let all_in = self.collect(published + wait, stop);
            self.last_latency_us = all_in.map_or(wait.as_micros() as u64, |t| {
                t.duration_since(published).as_micros() as u64
            });
            if self.paused || self.cfg.mode == Mode::Realtime {
                // Keep the period: sleep out the rest of it.
                let end = published + wait;
                while Instant::now() < end && !stop.load(Ordering::Relaxed) {
                    std::thread::sleep((end - Instant::now()).min(Duration::from_millis(5)));
                }
            }
            if !self.paused {
                self.integrate();
            }
        }
    }

    /// Pauses at the first step whose time reaches the next of
    /// [`RunnerConfig::pause_at`] (before publishing it), so the
    /// coordinator sees that step paused, whatever its own pace; and at
    /// the step a control message asked for (`SimControl::pause_at_step`).
    fn pause_if_scheduled(&mut self) {
        if let Some(at) = self.pause_at_step
            && self.world.step_count() >= at
        {
            self.pause_at_step = None;
            self.paused = true;
        }
        let t = self.world.time_s();
        let due = self
            .cfg
            .pause_at
            .iter()
            .take_while(|&&at| at <= t + PAUSE_EPS)
            .count();
        if due > 0 {
            self.cfg.pause_at.drain(..due);
            if !self.paused {
                tracing::info!(
                    "paused at step {} (t = {t:.3} s) as scheduled",
                    self.world.step_count()
                );
                self.paused = true;
            }
        }
    }

    /// Lockstep: holds the next step back while the coordinator has taken
    /// no step newer than [`SUPERVISOR_LAG`] steps before it off its
    /// snapshot queue. iceoryx2 keeps [`swarm_msgs::ipc::SNAPSHOT_BUFFER`]
    /// snapshots for the coordinator and drops the oldest past that, so a
    /// coordinator slowed down (writing a recording to a busy disk) would
    /// otherwise miss steps, and judge its criterion late. Waits only for a
    /// coordinator that said what it took, and at most `supervisor_wait`
    /// without progress, and not once its node is dead; a Pause or Shutdown
    /// received meanwhile ends the wait (and is returned).
    fn wait_for_supervisor(&mut self, stop: &Arc<AtomicBool>) -> Option<SimCommand> {
        if self.cfg.mode != Mode::Lockstep {
            return None;
        }
        let step = self.world.step_count();
        let mut since = Instant::now();
        let mut looked = Instant::now();
        loop {
            let mut newest = None;
            while let Ok(Some(s)) = self.ports.taken.receive() {
                newest = Some(*s);
            }
            if let Some(s) = newest
                && Some(s) != self.taken
            {
                self.taken = Some(s);
                self.supervisor_silent = false;
                since = Instant::now();
            }
            let taken = self.taken?;
            if self.paused
                || self.supervisor_silent
                || taken + SUPERVISOR_LAG > step
                || stop.load(Ordering::Relaxed)
            {
                return None;
            }
            if since.elapsed() >= self.cfg.supervisor_wait {
                tracing::warn!(
                    "the coordinator took no step for {:.0} s (newest {taken}, the sim at {step}); stepping on without it",
                    self.cfg.supervisor_wait.as_secs_f64()
                );
                self.supervisor_silent = true;
                return None;
            }
            // A dead coordinator takes no step again: go on at once (a
            // coordinator that attaches later says what it takes).
            if looked.elapsed() >= self.cfg.deadline {
                looked = Instant::now();
                if !self.coordinator_alive() {
                    tracing::info!("the coordinator is gone; stepping on without it");
                    self.supervisor_silent = true;
                    return None;
                }
            }
            match self.read_control() {
                Some(SimCommand::Run) | None => {}
                other => return other,
            }
            std::thread::sleep(Duration::from_millis(1));
        }
    }

    /// Whether this swarm's coordinator node is alive.
    fn coordinator_alive(&self) -> bool {
        let me = self.ports.node.name().as_str().to_string();
        let coordinator = format!("{}-coordinator", me.trim_end_matches("-sim"));
        let mut alive = false;
        let _ = iceoryx2::prelude::Node::<swarm_msgs::ipc::Svc>::list(
            self.ports.node.config(),
            |state| {
                use iceoryx2::node::NodeView;
                if let iceoryx2::prelude::NodeState::Alive(view) = &state
                    && let Some(d) = view.details()
                    && d.name().as_str() == coordinator
                {
                    alive = true;
                    return iceoryx2::prelude::CallbackProgression::Stop;
                }
                iceoryx2::prelude::CallbackProgression::Continue
            },
        );
        alive
    }

    /// Applies the latest control message (its command and the robots it
    /// retires); returns its command.
    fn read_control(&mut self) -> Option<SimCommand> {
        let mut newest = self.liveness.take_unread();
        while let Ok(Some(sample)) = self.ports.control.receive() {
            newest = Some(*sample);
        }
        let last = newest.and_then(|c| c.command());
        if let Some(c) = newest {
            self.apply_retired(&c);
            self.liveness.apply(&c);
        }
        self.rejoin_bridged();
        match last {
            Some(SimCommand::Run) => {
                if self.paused {
                    self.rejoin_all();
                }
                self.paused = false;
                self.pause_at_step = None;
            }
            Some(SimCommand::Pause) => {
                let at = newest.map_or(0, |c| u64::from(c.pause_at_step));
                if at <= self.world.step_count() {
                    self.paused = true;
                    self.pause_at_step = None;
                } else {
                    self.pause_at_step = Some(at);
                }
            }
            _ => {}
        }
        last
    }

    /// On leaving a pause: every agent of the swarm that ever answered is
    /// waited for again. While paused, one that was slow to answer for a
    /// moment (a busy machine) stops being waited for; without this the
    /// first step after the pause would go on without its command, and a
    /// lockstep run would depend on the machine's load. One that died is
    /// dropped again at the deadline (its node is gone).
    fn rejoin_all(&mut self) {
        for a in &mut self.agents {
            if !a.retired && a.last_step.is_some() {
                a.responsive = true;
            }
        }
    }

    /// Lockstep: a robot behind a bridge that the coordinator says lives,
    /// not waited for, that answered within the deadline (its link is
    /// back): waited for again (see `liveness.rs`).
    fn rejoin_bridged(&mut self) {
        if self.cfg.mode != Mode::Lockstep || !self.liveness.any_marked() {
            return;
        }
        for (k, a) in self.agents.iter_mut().enumerate() {
            if !a.responsive
                && self.liveness.marked(k)
                && a.answered.is_some_and(|t| t.elapsed() < self.cfg.deadline)
            {
                a.responsive = true;
            }
        }
    }

    /// Takes the robots `control` marks out of the swarm (and back in).
    fn apply_retired(&mut self, control: &SimControl) {
        for (k, a) in self.agents.iter_mut().enumerate() {
            let retired = control.is_retired(k);
            if retired && !a.retired {
                tracing::info!("robot {k}: out of the swarm; held still, its commands refused");
                a.responsive = false;
                a.pending = None;
                self.world.set_command(k, 0.0, 0.0);
            }
            a.retired = retired;
        }
    }

    /// Publishes every robot's sensor sample (its pose, its proximity
    /// reading and the poses its agent asked for), the snapshot, then
    /// wakes every agent (one tick for the swarm) and the coordinator.
    fn publish(&mut self) {
        let step = self.world.step_count();
        let time_s = self.world.time_s();
        if let Err(e) = observe(
            &self.world,
            self.cfg.sensing_radius,
            &mut self.poses,
            &mut self.proximity,
        ) {
            tracing::warn!("proximity not computed: {e}");
        }
        for k in 0..self.poses.len() {
            let sensor = Sensor::compose(
                &self.poses[k],
                &self.proximity[k],
                self.agents[k].asked(),
                &self.poses,
            );
            // A send fails only if the shared memory is gone; the next step
            // retries, so a failure is logged and not fatal.
            if let Err(e) = self.ports.sensors[k].send_copy(sensor) {
                tracing::warn!("robot {k}: sensor sample not sent: {e:?}");
            }
        }
        self.send_snapshot(step, time_s);
        if let Err(e) = self.ports.tick.notify() {
            tracing::debug!("tick not delivered: {e:?}");
        }
        let _ = self.ports.stepped.notify();
    }

    fn status(&self, step: u64, time_s: f64) -> SimStatus {
        let counters = self.world.counters();
        let responsive: Vec<&AgentState> = self.agents.iter().filter(|a| a.responsive).collect();
        let min_epoch = responsive.iter().map(|a| a.epoch).min().unwrap_or(0);
        SimStatus {
            step,
            time_s,
            contacts: counters.contacts,
            rejected_commands: counters.rejected_commands
                + self.foreign_commands
                + self.retired_commands,
            clamped_commands: counters.clamped_commands,
            halted: self.world.robots().iter().filter(|r| r.halted).count() as u32,
            robots: self.world.len() as u32,
            step_latency_us: self.last_latency_us,
            responsive: responsive.len() as u32,
            paused: self.paused as u32,
            min_epoch,
            epoch_lagging: responsive.iter().filter(|a| a.epoch != min_epoch).count() as u32,
            mode: (self.cfg.mode == Mode::Realtime) as u32,
            step_period_us: self.last_period_us,
        }
    }

    fn send_snapshot(&mut self, step: u64, time_s: f64) {
        let status = self.status(step, time_s);
        match self.ports.snapshot.loan_slice_uninit(self.poses.len()) {
            Ok(sample) => {
                let poses = &self.poses;
                let mut sample = sample.write_from_fn(|i| poses[i]);
                *sample.user_header_mut() = status;
                let _ = sample.send();
            }
            Err(e) => tracing::warn!("snapshot not sent: {e:?}"),
        }
    }

    /// Collects commands until every responsive agent answered the current
    /// step (returns when that happened) or `until` passes (returns None;
    /// the silent agents stop being waited for).
    fn collect(&mut self, until: Instant, stop: &Arc<AtomicBool>) -> Option<Instant> {
        let step = self.world.step_count();
        for a in &mut self.agents {
            a.pending = None;
        }
        // Commands may already be in from agents that answered quickly.
        for k in 0..self.agents.len() {
            self.drain(k, step);
        }
        let mut until = until;
        let live_until = until + self.cfg.live_wait;
        loop {
            if self.all_answered() {
                return Some(Instant::now());
            }
            let now = Instant::now();
            if stop.load(Ordering::Relaxed) {
                break;
            }
            if now >= until {
                // Lockstep waits on for the silent agents that still live.
                if self.cfg.mode == Mode::Lockstep
                    && !self.paused
                    && now < live_until
                    && self.skip_dead_silent(step)
                {
                    until = (now + self.cfg.deadline).min(live_until);
                    continue;
                }
                break;
            }
            let mut woken: Vec<usize> = Vec::new();
            let _ = self.ports.command_ready.timed_wait(
                |ev| woken.push(ev.id.as_value()),
                (until - now).min(Duration::from_millis(20)),
            );
            for k in woken {
                if k < self.agents.len() {
                    self.drain(k, step);
                }
            }
        }
        // While paused the same step is re-published, so a silent agent is
        // judged by how long it has been silent rather than by one step.
        let silent_for = self.cfg.deadline.max(self.cfg.paused_period * 3);
        for (k, a) in self.agents.iter_mut().enumerate() {
            let silent = if self.paused {
                a.answered.is_none_or(|t| t.elapsed() > silent_for)
            } else {
                a.pending.is_none()
            };
            if a.responsive && silent {
                tracing::info!("robot {k}: no command for step {step}; not waiting for it");
                a.responsive = false;
            }
        }
        None
    }

    /// At the deadline: every agent waited for and silent that is not alive
    /// (its process ended, or, behind a bridge, the coordinator no longer
    /// says it lives: `liveness.rs`) is no longer waited for. Whether any
    /// silent one is left that lives.
    fn skip_dead_silent(&mut self, step: u64) -> bool {
        let silent: Vec<usize> = (0..self.agents.len())
            .filter(|&k| self.agents[k].responsive && self.agents[k].pending.is_none())
            .collect();
        if silent.is_empty() {
            return false;
        }
        self.liveness.peek(&self.ports.control);
        let alive = self.liveness.alive(&self.ports.node, self.agents.len());
        let mut waiting = false;
        for k in silent {
            if alive[k] {
                waiting = true;
            } else {
                tracing::info!("robot {k}: no command for step {step} and its agent is gone");
                self.agents[k].responsive = false;
            }
        }
        waiting
    }

    fn all_answered(&self) -> bool {
        let mut any = false;
        for a in &self.agents {
            if a.responsive {
                any = true;
                if a.pending.is_none() {
                    return false;
                }
            }
        }
        any || self.paused
    }

    /// Reads every command robot `k`'s agent sent; keeps the newest.
    fn drain(&mut self, k: usize, step: u64) {
        while let Ok(Some(cmd)) = self.ports.commands[k].receive() {
            if cmd.robot as usize != k {
                self.foreign_commands += 1;
                tracing::warn!("robot {k}: command claims robot {}; rejected", cmd.robot);
                continue;
            }
            if self.agents[k].retired {
                self.retired_commands += 1;
                continue;
            }
            let a = &mut self.agents[k];
            a.answered = Some(Instant::now());
            a.last_step = Some(cmd.step);
            a.epoch = cmd.epoch;
            a.asked = cmd.neighbours;
            a.asked_count = cmd.neighbours().len();
            let current = cmd.step == step;
            if current || self.cfg.mode == Mode::Realtime {
                a.pending = Some((cmd.v, cmd.w));
                a.responsive = true;
            } else if !a.responsive && cmd.step + REJOIN_STEPS >= step {
                // A recent but late answer (an agent behind a slow link that
                // was not waited for): wait for it again from now on, or it
                // could never catch up with the agents on this host.
                a.responsive = true;
            }
        }
    }

    /// Hands the commands to the physics (which refuses or clamps bad ones)
    /// and advances one step.
    fn integrate(&mut self) {
        let pending = self.agents.iter().enumerate();
        advance(
            &mut self.world,
            pending.filter_map(|(k, a)| a.pending.map(|(v, w)| (k, v, w))),
        );
    }
}
