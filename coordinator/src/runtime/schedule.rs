//! A scenario's fault schedule as the session applies it: at the first
//! step whose simulated time reaches `at_s`, the sim has paused itself
//! (`sim --pause-at`), the coordinator SIGKILLs the agents of `kill`,
//! waits until it has detected every one of them dead, starts the agents
//! of `respawn` again, re-forms from that step's poses and lets the sim
//! run. Nothing of it depends on the coordinator's pace, so in lockstep
//! the same schedule gives the same run, step for step.
//!
//! Two entries stand for crashes of the runtime itself: `kill_sim`
//! SIGKILLs the sim, which the coordinator starts again from the last
//! poses at the next step (`sim --start-step`, so the clock and the later
//! entries keep their meaning); `kill_coordinator` makes the coordinator
//! SIGKILL itself, leaving the agents holding and the sim paused for
//! `coordinator attach` to take over.

use serde::{Deserialize, Serialize};

/// Slack of a scheduled time against a step's time (the sim's own).
pub const AT_EPS: f64 = 1e-9;

/// One entry of the schedule.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScheduledFault {
    /// Simulated seconds.
    pub at_s: f64,
    /// Robots whose agent is SIGKILLed.
    pub kill: Vec<usize>,
    /// Robots whose agent (killed before) is started again.
    pub respawn: Vec<usize>,
    /// SIGKILL the sim (started again from the last poses).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub kill_sim: bool,
    /// The coordinator SIGKILLs itself (after the recording is flushed).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub kill_coordinator: bool,
}

/// What is due at one moment, every entry of it merged.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Due {
    /// Robots to SIGKILL, each once, in order.
    pub kill: Vec<usize>,
    /// Robots to start again, each once, in order.
    pub respawn: Vec<usize>,
    pub kill_sim: bool,
    pub kill_coordinator: bool,
}

impl Due {
    /// The moment in words, for the log and the recording's events.
    pub fn describe(&self) -> String {
        let mut parts = Vec::new();
        if !self.kill.is_empty() {
            parts.push(format!("kill agents {:?}", self.kill));
        }
        if !self.respawn.is_empty() {
            parts.push(format!("start agents {:?} again", self.respawn));
        }
        if self.kill_sim {
            parts.push("kill the sim".to_string());
        }
        if self.kill_coordinator {
            parts.push("kill the coordinator".to_string());
        }
        if parts.is_empty() {
            "nothing".to_string()
        } else {
            parts.join(", ")
        }
    }
}

/// The entries not applied yet, earliest first.
#[derive(Debug, Clone, Default)]
pub struct Schedule {
    pending: Vec<ScheduledFault>,
}

impl Schedule {
    pub fn new(mut faults: Vec<ScheduledFault>) -> Self {
        faults.sort_by(|a, b| a.at_s.total_cmp(&b.at_s));
        Self { pending: faults }
    }

    /// The times the sim must pause at (`sim --pause-at`).
    pub fn times(&self) -> Vec<f64> {
        let mut t: Vec<f64> = self.pending.iter().map(|f| f.at_s).collect();
        t.dedup();
        t
    }

    /// Whether an entry is due at simulated time `t`.
    pub fn due(&self, t: f64) -> bool {
        self.pending.first().is_some_and(|f| f.at_s <= t + AT_EPS)
    }

    /// Removes and returns every entry due at `t`, merged.
    pub fn take_due(&mut self, t: f64) -> Due {
        let n = self
            .pending
            .iter()
            .take_while(|f| f.at_s <= t + AT_EPS)
            .count();
        let mut due = Due::default();
        for f in self.pending.drain(..n) {
            due.kill.extend(f.kill);
            due.respawn.extend(f.respawn);
            due.kill_sim |= f.kill_sim;
            due.kill_coordinator |= f.kill_coordinator;
        }
        due.kill.sort_unstable();
        due.kill.dedup();
        due.respawn.sort_unstable();
        due.respawn.dedup();
        due
    }

    pub fn is_empty(&self) -> bool {
        self.pending.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn f(at_s: f64, kill: &[usize]) -> ScheduledFault {
        ScheduledFault {
            at_s,
            kill: kill.to_vec(),
            respawn: Vec::new(),
            kill_sim: false,
            kill_coordinator: false,
        }
    }

    #[test]
    fn entries_come_due_in_time_order_and_merge() {
        let mut s = Schedule::new(vec![f(4.0, &[1]), f(2.5, &[3, 7]), f(2.5, &[7, 2])]);
        assert_eq!(s.times(), vec![2.5, 4.0]);
        assert!(!s.due(2.4));
        assert!(s.due(2.5));
        assert_eq!(s.take_due(2.5).kill, vec![2, 3, 7]);
        assert!(!s.due(3.9) && s.due(4.2));
        assert_eq!(s.take_due(4.2).kill, vec![1]);
        assert!(s.is_empty());
    }

    #[test]
    fn crashes_of_the_runtime_merge_into_their_moment() {
        let mut sim = f(3.0, &[]);
        sim.kill_sim = true;
        let mut s = Schedule::new(vec![sim, f(3.0, &[4]), f(5.0, &[])]);
        let due = s.take_due(3.0);
        assert!(due.kill_sim && !due.kill_coordinator);
        assert_eq!(due.kill, vec![4]);
        assert_eq!(due.describe(), "kill agents [4], kill the sim");
        assert_eq!(s.times(), vec![5.0]);
    }
}
