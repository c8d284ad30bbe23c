//! The session's fault policy between steps: dead agents (stopped at the
//! sim and re-formed without, or started again), a dead sim (restarted or
//! waited for), dead bridges (restarted), and the hook that tells the
//! recording of every fault. What a dead process means is
//! [`crate::runtime::recovery`]; this applies it to the session.

use super::{Session, SessionError};
use crate::runtime::faults::{DetectedBy, FaultRecord};
use crate::runtime::recovery::{DeadAgent, SimState};
use swarm_msgs::SimCommand;

impl Session {
    /// Looks for dead processes and acts on them (see [`super::recovery`]).
    pub(super) fn recover(&mut self) -> Result<(), SessionError> {
        self.recover_sim()?;
        self.recover_bridges();
        // Robots of a host that came back (`--hosts`) rejoin.
        let back = self.swarm.robots_back();
        if !back.is_empty() {
            for &k in &back {
                self.alive[k] = true;
                self.ports.retire(k, false);
            }
            self.reform()?;
        }
        let dead = self
            .recovery
            .dead_agents(&mut self.swarm, &self.ports, &self.alive);
        if dead.is_empty() {
            return Ok(());
        }
        self.note_dead(&dead)?;
        self.reform()?;
        Ok(())
    }

    /// Records each dead agent as a fault, then restarts it (`--respawn`)
    /// or takes its robot out of the swarm at the sim.
    pub(super) fn note_dead(&mut self, dead: &[DeadAgent]) -> Result<(), SessionError> {
        for &DeadAgent {
            robot,
            cleaned,
            by,
            exited,
        } in dead
        {
            self.alive[robot] = false;
            tracing::warn!(
                "agent {robot} died (iceoryx2 reports its node dead); re-forming without it"
            );
            eprintln!("agent {robot} died; the swarm re-forms without it");
            let sim_s = self.last.status.time_s;
            self.faults.push(FaultRecord {
                cleaned,
                ..FaultRecord::detected("agent", Some(robot), by, exited, self.started, sim_s)
            });
        }
        if self.recovery.respawn {
            for d in dead {
                self.swarm.respawn_agent(d.robot)?;
                self.alive[d.robot] = true;
                if let Some(f) = self
                    .faults
                    .iter_mut()
                    .rev()
                    .find(|f| f.robot == Some(d.robot))
                {
                    f.respawned = true;
                }
                eprintln!("agent {} restarted; it rejoins the formation", d.robot);
            }
        } else {
            // Its robot stays where it stopped, an obstacle: the sim must
            // not wait for it, nor move it on anyone else's commands.
            for d in dead {
                self.ports.retire(d.robot, true);
            }
        }
        self.tell_faults();
        Ok(())
    }

    /// Calls `hook` with every fault recorded so far and every later one
    /// as it is recorded (after its respawn, if any).
    pub fn on_fault(&mut self, hook: impl FnMut(&FaultRecord) + Send + 'static) {
        self.fault_hook = Some(Box::new(hook));
        self.faults_told = 0;
        self.tell_faults();
    }

    pub(super) fn tell_faults(&mut self) {
        if let Some(hook) = self.fault_hook.as_mut() {
            for f in &self.faults[self.faults_told..] {
                hook(f);
            }
            self.faults_told = self.faults.len();
        }
    }

    /// A dead sim: restart it from the last poses (`--respawn`) or wait for
    /// one to be started by hand.
    fn recover_sim(&mut self) -> Result<(), SessionError> {
        match self.recovery.sim_state(&mut self.swarm, &self.ports) {
            SimState::Running | SimState::Down => Ok(()),
            SimState::Back(s) => {
                eprintln!("the sim is back at step {}; the run goes on", s.status.step);
                self.last = s;
                self.ports.control(SimCommand::Run);
                Ok(())
            }
            SimState::GaveUp(why) => Err(SessionError::SimExited(why)),
            SimState::Died(status, exited) => {
                let sim_s = self.last.status.time_s;
                self.faults.push(FaultRecord {
                    respawned: self.recovery.respawn,
                    ..FaultRecord::detected(
                        "sim",
                        None,
                        DetectedBy::Reap,
                        exited,
                        self.started,
                        sim_s,
                    )
                });
                self.tell_faults();
                self.recovery.restart_sim(
                    &mut self.swarm,
                    &self.launch,
                    &self.last,
                    &self.schedule.times(),
                    &status,
                )?;
                Ok(())
            }
        }
    }

    /// Restarts a dead bridge and records the fault; the remote agents hold
    /// still meanwhile (no ticks) and go on when the link is back. Tells
    /// the sim which agents behind bridges live (a lockstep sim waits for
    /// them).
    pub(super) fn recover_bridges(&mut self) {
        let bridged = self.swarm.bridged();
        self.ports.set_bridged(&bridged);
        let Some(host) = self.swarm.remote.as_mut() else {
            return;
        };
        host.supervise();
        let sim_s = self.last.status.time_s;
        for (side, exited) in host.take_restarted() {
            self.faults.push(FaultRecord {
                respawned: true,
                ..FaultRecord::detected(
                    format!("bridge-{side}"),
                    None,
                    DetectedBy::Reap,
                    exited,
                    self.started,
                    sim_s,
                )
            });
        }
        self.tell_faults();
    }

    /// Marks every fault not yet re-converged as re-converged now.
    pub fn mark_reconverged(&mut self, sim_s: f64) {
        let wall = self.wall_s();
        for f in &mut self.faults {
            if f.reconverged_sim_s.is_none() {
                f.reconverged_sim_s = Some(sim_s);
                f.reconverged_wall_s = Some(wall);
            }
        }
    }
}
