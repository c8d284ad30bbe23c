//! A scenario's fault schedule as the session applies it: at the first
//! step whose simulated time reaches `at_s`, the sim has paused itself
//! (`sim --pause-at`), the coordinator SIGKILLs the agents of `kill`,
//! waits until it has detected every one of them dead, starts the agents
//! of `respawn` again, re-forms from that step's poses and lets the sim
//! run. Nothing of it depends on the coordinator's pace, so in lockstep
//! the same schedule gives the same run, step for step.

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

    /// Removes and returns every entry due at `t`, merged: the robots to
    /// kill and to start again, each once, in order.
    pub fn take_due(&mut self, t: f64) -> (Vec<usize>, Vec<usize>) {
        let n = self
            .pending
            .iter()
            .take_while(|f| f.at_s <= t + AT_EPS)
            .count();
        let (mut kill, mut respawn) = (Vec::new(), Vec::new());
        for f in self.pending.drain(..n) {
            kill.extend(f.kill);
            respawn.extend(f.respawn);
        }
        kill.sort_unstable();
        kill.dedup();
        respawn.sort_unstable();
        respawn.dedup();
        (kill, respawn)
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
        }
    }

    #[test]
    fn entries_come_due_in_time_order_and_merge() {
        let mut s = Schedule::new(vec![f(4.0, &[1]), f(2.5, &[3, 7]), f(2.5, &[7, 2])]);
        assert_eq!(s.times(), vec![2.5, 4.0]);
        assert!(!s.due(2.4));
        assert!(s.due(2.5));
        assert_eq!(s.take_due(2.5), (vec![2, 3, 7], vec![]));
        assert!(!s.due(3.9) && s.due(4.2));
        assert_eq!(s.take_due(4.2).0, vec![1]);
        assert!(s.is_empty());
    }
}
