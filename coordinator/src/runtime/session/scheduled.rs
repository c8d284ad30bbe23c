//! The session's scheduled-fault policy (a scenario's `[[fault]]`
//! entries, see [`crate::runtime::schedule`]): what happens at a step the
//! sim paused itself at.

use super::{Session, SessionError};
use std::time::{Duration, Instant};
use swarm_msgs::SimCommand;

impl Session {
    /// Applies the schedule's entries due at the step the sim paused at
    /// (`self.last`): SIGKILLs their agents, waits until each is detected
    /// dead (recorded as any fault), starts the `respawn` ones again,
    /// re-forms from this step's poses, waits for every live agent to act
    /// on it, and lets the sim run.
    pub(super) fn apply_scheduled(&mut self) -> Result<(), SessionError> {
        let t = self.last.status.time_s;
        let (kill, respawn) = self.schedule.take_due(t);
        // Held paused whatever control goes out meanwhile (a retirement
        // re-sends the command in force).
        self.ports.control(SimCommand::Pause);
        let robots = self.launch.robots;
        let kill: Vec<usize> = kill
            .into_iter()
            .filter(|&k| {
                let ok = k < robots && self.alive[k] && k < self.swarm.agents.len();
                if !ok {
                    eprintln!("scheduled kill of robot {k} at {t:.3} s: its agent is not running; nothing to kill");
                }
                ok
            })
            .collect();
        eprintln!(
            "t = {t:.3} s (step {}): scheduled kill {kill:?}, respawn {respawn:?}",
            self.last.status.step
        );
        for &k in &kill {
            self.swarm.agents[k].signal(libc::SIGKILL);
        }
        let limit = Instant::now() + Duration::from_secs(10);
        while kill.iter().any(|&k| self.alive[k]) {
            if Instant::now() > limit {
                eprintln!("warning: a scheduled kill was not detected within 10 s; going on");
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
        for k in respawn {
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
        if !self.schedule.due(t) {
            self.ports.control(SimCommand::Run);
        }
        Ok(())
    }
}
