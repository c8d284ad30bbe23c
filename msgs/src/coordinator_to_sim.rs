//! Coordinator -> sim traffic: run, pause, shut down, which robots are
//! out of the swarm, and which robots' agents run behind a bridge and live.

use crate::limits::MAX_ROBOTS;

#[cfg(feature = "ipc")]
use iceoryx2::prelude::ZeroCopySend;

/// What the coordinator asks of the simulator.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum SimCommand {
    /// Publish poses but do not integrate.
    Pause = 0,
    /// Integrate steps.
    Run = 1,
    /// Exit.
    Shutdown = 2,
}

/// Words of the [`SimControl::retired`] and [`SimControl::bridged`] bit
/// sets.
pub const RETIRED_WORDS: usize = MAX_ROBOTS.div_ceil(64);

/// Published on `sim/control` (history 1). Each message carries the whole
/// state, so the newest one is all the sim needs.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "ipc",
    derive(ZeroCopySend),
    type_name("sketchswarm::SimControl")
)]
#[repr(C)]
pub struct SimControl {
    /// Increases with every control message.
    pub seq: u64,
    /// A [`SimCommand`] as u32.
    pub command: u32,
    /// With [`SimCommand::Pause`]: pause once the step count reaches this
    /// (0, or a step already reached: at once). A pause at a step fixed
    /// in advance lands on the same step whatever the coordinator's pace,
    /// so a lockstep run stays the same from run to run.
    pub pause_at_step: u32,
    /// Robots out of the swarm, one bit each (robot K: word K / 64, bit
    /// K % 64): their agent died and is not coming back. The sim does not
    /// wait for them, refuses commands for them (whoever sends them) and
    /// holds them still, as the obstacles the planner takes them for.
    pub retired: [u64; RETIRED_WORDS],
    /// Robots whose agent runs in another iceoryx2 domain, behind a bridge
    /// (`--remote`, or a host that joined over Zenoh), and lives as far as
    /// the coordinator knows (its process runs and its host is heard), one
    /// bit each as in `retired`. The sim cannot see such an agent's node,
    /// so in lockstep it waits for these as for a local agent whose node
    /// is alive, while a bridge of the swarm lives next to it.
    pub bridged: [u64; RETIRED_WORDS],
}

/// Robot `k`'s bit in a set of [`RETIRED_WORDS`] words.
fn bit(set: &[u64; RETIRED_WORDS], k: usize) -> bool {
    k < MAX_ROBOTS && set[k / 64] & (1 << (k % 64)) != 0
}

/// Sets or clears robot `k`'s bit (ids past [`MAX_ROBOTS`] are ignored).
fn set_bit(set: &mut [u64; RETIRED_WORDS], k: usize, on: bool) {
    if k >= MAX_ROBOTS {
        return;
    }
    let b = 1 << (k % 64);
    if on {
        set[k / 64] |= b;
    } else {
        set[k / 64] &= !b;
    }
}

impl SimControl {
    /// A control message with no robot retired.
    pub fn new(seq: u64, command: SimCommand) -> Self {
        Self {
            seq,
            command: command as u32,
            pause_at_step: 0,
            retired: [0; RETIRED_WORDS],
            bridged: [0; RETIRED_WORDS],
        }
    }

    /// Whether robot `k` is out of the swarm.
    pub fn is_retired(&self, k: usize) -> bool {
        bit(&self.retired, k)
    }

    /// Marks robot `k` out of the swarm (or back in).
    pub fn set_retired(&mut self, k: usize, retired: bool) {
        set_bit(&mut self.retired, k, retired);
    }

    /// Whether robot `k`'s agent runs behind a bridge and lives (see
    /// [`SimControl::bridged`]).
    pub fn is_bridged(&self, k: usize) -> bool {
        bit(&self.bridged, k)
    }

    /// Marks robot `k`'s agent as one behind a bridge that lives (or not).
    pub fn set_bridged(&mut self, k: usize, bridged: bool) {
        set_bit(&mut self.bridged, k, bridged);
    }

    /// The command, if it is a known one.
    pub fn command(&self) -> Option<SimCommand> {
        match self.command {
            0 => Some(SimCommand::Pause),
            1 => Some(SimCommand::Run),
            2 => Some(SimCommand::Shutdown),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_retired_set_holds_every_robot_id() {
        let mut c = SimControl::new(1, SimCommand::Run);
        for k in [0, 63, 64, 700, MAX_ROBOTS - 1] {
            assert!(!c.is_retired(k));
            c.set_retired(k, true);
            assert!(c.is_retired(k));
        }
        c.set_retired(64, false);
        assert!(!c.is_retired(64) && c.is_retired(63));
        c.set_retired(MAX_ROBOTS, true);
        assert!(!c.is_retired(MAX_ROBOTS));
    }

    #[test]
    fn the_bridged_set_is_apart_from_the_retired_one() {
        let mut c = SimControl::new(1, SimCommand::Run);
        c.set_bridged(65, true);
        assert!(c.is_bridged(65) && !c.is_retired(65) && !c.is_bridged(64));
        c.set_retired(3, true);
        assert!(!c.is_bridged(3));
        c.set_bridged(65, false);
        assert!(!c.is_bridged(65));
        c.set_bridged(MAX_ROBOTS, true);
        assert!(!c.is_bridged(MAX_ROBOTS));
    }
}
