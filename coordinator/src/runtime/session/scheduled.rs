//! The session's scheduled-fault policy (a scenario's `[[fault]]`
//! entries, see [`crate::runtime::schedule`]): what happens at a step the
//! sim paused itself at.

use super::{Session, SessionError};
use crate::runtime::faults::{DetectedBy, FaultRecord};
use crate::runtime::schedule::Due;
use std::time::{Duration, Instant};
use swarm_msgs::SimCommand;

/// One scheduled moment as it is applied.
#[derive(Debug, Clone)]
pub struct ScheduledMoment {
    /// The step the sim paused at, and its simulated time.
    pub step: u64,
    pub time_s: f64,
    pub due: Due,
}

/// What [`Session::on_scheduled`] calls with every scheduled moment, once
/// its processes are killed and before anything is started again (so a
/// recording has it before a `kill_coordinator`).
pub type ScheduledHook = Box<dyn FnMut(&ScheduledMoment) + Send>;

/// How long a scheduled kill may take to be seen.
const KILL_SEEN_WITHIN: Duration = Duration::from_secs(10);

impl Session {
    /// Calls `hook` with every scheduled moment as it is applied.
    pub fn on_scheduled(&mut self, hook: impl FnMut(&ScheduledMoment) + Send + 'static) {
        self.scheduled_hook = Some(Box::new(hook));
    }

    /// A paused step: the schedule's moment if one is due; an attached
    /// session lets the sim go on from pauses a dead coordinator's
    /// schedule left in it (nobody else would).
    pub(super) fn on_paused(
        &mut self,
        snap: crate::runtime::ports::Snapshot,
    ) -> Result<(), SessionError> {
        if self.formation.is_none() {
            return Ok(());
        }
        if self.schedule.due(snap.status.time_s) {
            self.last = snap;
            return self.apply_scheduled();
        }
        // Once a step: the sim re-publishes a paused step every 50 ms.
        let seen = self.last.status.paused == 1 && self.last.status.step == snap.status.step;
        if self.adopted && self.schedule.is_empty() && !seen {
            self.resume_adopted(snap);
        }
        Ok(())
    }

    /// An attached session's sim paused (its dead coordinator paused it,
    /// or its schedule did): nobody else would let it run, so this does.
    pub(super) fn resume_adopted(&mut self, snap: crate::runtime::ports::Snapshot) {
        eprintln!(
            "the sim is paused at step {} (t = {:.3} s), left so by the coordinator that died; letting it run",
            snap.status.step, snap.status.time_s
        );
        self.last = snap;
        self.ports.control(SimCommand::Run);
    }

    /// Applies the schedule's entries due at the step the sim paused at
    /// (`self.last`): SIGKILLs their agents (and the sim, `kill_sim`),
    /// waits until each is detected dead (recorded as any fault), starts
    /// the sim again from this step's poses and the `respawn` agents,
    /// re-forms from this step's poses, waits for every live agent to act
    /// on it, and lets the sim run; or, with `kill_coordinator`, SIGKILLs
    /// this process there, the sim held paused.
    pub(super) fn apply_scheduled(&mut self) -> Result<(), SessionError> {
        let t = self.last.status.time_s;
        let step = self.last.status.step;
        let mut due = self.schedule.take_due(t);
        // Held paused whatever control goes out meanwhile (a retirement
        // re-sends the command in force).
        self.ports.control(SimCommand::Pause);
        let robots = self.launch.robots;
        due.kill.retain(|&k| {
            let ok = k < robots && self.alive[k] && k < self.swarm.agents.len();
            if !ok {
                eprintln!(
                    "scheduled kill of robot {k} at {t:.3} s: its agent is not running; nothing to kill"
                );
            }
            ok
        });
        eprintln!("t = {t:.3} s (step {step}): scheduled: {}", due.describe());
        self.kill_agents(&due.kill, t)?;
        if due.kill_sim {
            self.kill_and_restart_sim(t)?;
        }
        if let Some(hook) = self.scheduled_hook.as_mut() {
            hook(&ScheduledMoment {
                step,
                time_s: t,
                due: due.clone(),
            });
        }
        for &k in &due.respawn {
            if k >= robots || self.alive[k] || k >= self.swarm.agents.len() {
                eprintln!(
                    "scheduled respawn of robot {k} at {t:.3} s: its agent runs; nothing to start"
                );
                continue;
            }
            self.swarm.respawn_agent(k)?;
            self.alive[k] = true;
            self.ports.retire(k, false);
            eprintln!("agent {k} started again as scheduled; it rejoins the formation");
        }
        self.reform_then(true)?;
        if due.kill_coordinator {
            self.kill_self(t);
        }
        if !self.schedule.due(t) {
            self.ports.control(SimCommand::Run);
        }
        Ok(())
    }

    /// SIGKILLs the agents of `kill` and waits until each is detected dead.
    fn kill_agents(&mut self, kill: &[usize], t: f64) -> Result<(), SessionError> {
        for &k in kill {
            self.swarm.agents[k].signal(libc::SIGKILL);
        }
        let limit = Instant::now() + KILL_SEEN_WITHIN;
        while kill.iter().any(|&k| self.alive[k]) {
            if Instant::now() > limit {
                eprintln!(
                    "warning: a scheduled kill at {t:.3} s was not detected within 10 s; going on"
                );
                break;
            }
            let dead = self
                .recovery
                .dead_agents(&mut self.swarm, &self.ports, &self.alive);
            if dead.is_empty() {
                std::thread::sleep(Duration::from_millis(5));
            } else {
                self.note_dead(&dead)?;
            }
        }
        Ok(())
    }

    /// SIGKILLs the sim, records it as a fault, and starts a new one from
    /// this step's poses at this step (`sim --start-step`), pausing at the
    /// schedule's later moments; returns once it publishes.
    fn kill_and_restart_sim(&mut self, t: f64) -> Result<(), SessionError> {
        self.swarm.sim.signal(libc::SIGKILL);
        let limit = Instant::now() + KILL_SEEN_WITHIN;
        while self.swarm.sim.try_exited().is_none() {
            if Instant::now() > limit {
                return Err(SessionError::SimExited(format!(
                    "the sim did not die of the scheduled SIGKILL at {t:.3} s within 10 s"
                )));
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        self.faults.push(FaultRecord {
            respawned: true,
            ..FaultRecord::detected(
                "sim",
                None,
                DetectedBy::Reap,
                self.swarm.sim.exit_time(),
                self.started,
                t,
            )
        });
        self.tell_faults();
        let Some(poses) = crate::runtime::recovery::save_last_poses(&self.launch, &self.last)
        else {
            return Err(SessionError::SimExited(
                "the scheduled sim kill: the last poses could not be saved for a new sim".into(),
            ));
        };
        let step = self.last.status.step;
        self.swarm
            .respawn_sim(&poses, step, &self.schedule.times())?;
        let limit = Instant::now() + Duration::from_secs(15);
        loop {
            if let Some(s) = self.ports.next_snapshot(Duration::from_millis(100))
                && s.status.step == step
                && s.poses.len() == self.launch.robots
            {
                self.last = s;
                break;
            }
            if let Some(status) = self.swarm.sim.try_exited() {
                return Err(SessionError::SimExited(format!(
                    "the sim started again after the scheduled kill exited ({status})"
                )));
            }
            if Instant::now() > limit {
                return Err(SessionError::SimExited(
                    "the sim started again after the scheduled kill published nothing within 15 s"
                        .into(),
                ));
            }
        }
        eprintln!("the sim started again at step {step} (t = {t:.3} s) from the last poses");
        Ok(())
    }

    /// A scenario's `kill_coordinator`: this process SIGKILLs itself, as a
    /// crash would end it. The sim stays paused at this step and the agents
    /// hold their new formation; `coordinator attach` takes over.
    fn kill_self(&mut self, t: f64) -> ! {
        eprintln!(
            "t = {t:.3} s: the coordinator kills itself as scheduled (SIGKILL). The swarm holds; \
             take it over with: coordinator attach --swarm {}",
            self.launch.swarm
        );
        // SAFETY: kill(2) on our own pid; an unblockable signal sent to
        // oneself is delivered before kill returns.
        unsafe {
            libc::kill(libc::getpid(), libc::SIGKILL);
        }
        loop {
            std::thread::sleep(Duration::from_secs(1));
        }
    }
}
