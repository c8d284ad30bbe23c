//! Lockstep: whether a silent robot's agent still lives, so that the sim
//! waits on for it (`Runner::collect`) rather than stepping without it.
//!
//! A local agent lives while its iceoryx2 node `<swarm>-agent-K` is alive in
//! the sim's domain. An agent in another domain (`--remote`, or a host that
//! joined over Zenoh) has no node the sim can see: its commands come from a
//! bridge (side A, whose in thread's node is `<swarm>-tool-bridge-a-in`).
//! The coordinator, which knows where each agent runs, whether its process
//! runs and whether its host is heard, marks those it knows alive in
//! [`SimControl::bridged`]; such a robot counts as alive while its mark
//! stands, it is not retired, and a bridge of the swarm lives next to the
//! sim. A host that falls silent loses its marks within about a second (the
//! coordinator's hello time-out), so the local robots go on without its
//! robots while the link is down, as they do when a local agent dies.
//!
//! A marked robot the sim stopped waiting for (its host was silent a
//! moment) is waited for again as soon as it answers anything
//! ([`Liveness::marked`]): behind a link its answers arrive a round trip
//! late, and a sim not waiting for it (its local agents answering within a
//! millisecond) would be more than the 30 steps ahead by which a late
//! answer makes a local robot waited for again, every step.
//!
//! The sim reads `sim/control` once a step; while it waits on within a step
//! the coordinator's newest word is looked at here too ([`Liveness::peek`]),
//! and kept for the loop ([`Liveness::take_unread`]).

use iceoryx2::node::NodeView;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use swarm_msgs::SimControl;
use swarm_msgs::ipc::Svc;

/// What the sim knows of who lives.
pub struct Liveness {
    /// `<swarm>-agent-`: a local agent's node is this and its robot id.
    agent_prefix: String,
    /// The node of a side-A bridge's in thread, which publishes the
    /// bridged robots' commands.
    bridge_node: String,
    /// The newest control message seen (its `bridged` and `retired`).
    control: Option<SimControl>,
    /// A control message read by [`Liveness::peek`] that the loop has not
    /// acted on yet.
    unread: Option<SimControl>,
}

impl Liveness {
    /// For the sim whose node is `sim_node` (`<swarm>-sim`).
    pub fn new(sim_node: &str) -> Self {
        let swarm = sim_node.strip_suffix("-sim").unwrap_or(sim_node);
        let (agent_prefix, bridge_node) = match swarm_msgs::Names::new(swarm) {
            // As `Names::agent_node` spells it, without the id.
            Ok(names) => (
                format!("{}-agent-", names.swarm()),
                names.bridge_node("a", "in"),
            ),
            // Not a swarm name (cannot happen for a sim that opened its
            // ports): no node matches, nobody is waited for past the
            // deadline.
            Err(_) => (String::from("\0"), String::from("\0")),
        };
        Self {
            agent_prefix,
            bridge_node,
            control: None,
            unread: None,
        }
    }

    /// Takes note of the control message the sim acted on.
    pub fn apply(&mut self, control: &SimControl) {
        self.control = Some(*control);
    }

    /// Whether robot `k`'s agent is behind a bridge and the coordinator
    /// says it lives (marked in [`SimControl::bridged`], not retired).
    pub fn marked(&self, k: usize) -> bool {
        self.control
            .is_some_and(|c| c.is_bridged(k) && !c.is_retired(k))
    }

    /// Whether any robot is [`Liveness::marked`].
    pub fn any_marked(&self) -> bool {
        self.control
            .is_some_and(|c| c.bridged.iter().any(|&w| w != 0))
    }

    /// Reads what arrived on `sim/control` meanwhile (in the middle of a
    /// step), uses its newest message's marks, and keeps it for
    /// [`Liveness::take_unread`].
    pub fn peek(&mut self, control: &Subscriber<Svc, SimControl, ()>) {
        while let Ok(Some(sample)) = control.receive() {
            self.unread = Some(*sample);
        }
        if let Some(c) = self.unread {
            self.control = Some(c);
        }
    }

    /// The control message [`Liveness::peek`] read and the loop has not
    /// acted on (the loop acts on it as if it had just arrived).
    pub fn take_unread(&mut self) -> Option<SimControl> {
        self.unread.take()
    }

    /// Which of `robots` robots' agents live, as far as the sim can tell
    /// now: a local agent by its node in `node`'s domain, an agent behind a
    /// bridge by the coordinator's mark and a live bridge node.
    pub fn alive(&self, node: &Node<Svc>, robots: usize) -> Vec<bool> {
        let mut alive = vec![false; robots];
        let mut bridge = false;
        let _ = Node::<Svc>::list(node.config(), |state| {
            if let NodeState::Alive(view) = &state
                && let Some(d) = view.details()
            {
                let name = d.name().as_str();
                if name == self.bridge_node {
                    bridge = true;
                } else if let Some(k) = name
                    .strip_prefix(&self.agent_prefix)
                    .and_then(|k| k.parse::<usize>().ok())
                    && k < robots
                {
                    alive[k] = true;
                }
            }
            CallbackProgression::Continue
        });
        if bridge {
            for (k, a) in alive.iter_mut().enumerate() {
                *a |= self.marked(k);
            }
        }
        alive
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use swarm_msgs::SimCommand;
    use swarm_msgs::ipc;

    #[test]
    fn a_robot_is_marked_while_bridged_and_not_retired() {
        let mut l = Liveness::new("s-sim");
        assert!(!l.any_marked() && !l.marked(3));
        let mut c = SimControl::new(1, SimCommand::Run);
        c.set_bridged(3, true);
        c.set_bridged(700, true);
        l.apply(&c);
        assert!(l.any_marked() && l.marked(3) && l.marked(700) && !l.marked(4));
        c.set_retired(3, true);
        l.apply(&c);
        assert!(!l.marked(3) && l.marked(700));
    }

    #[test]
    fn names_come_from_the_sim_node() {
        let l = Liveness::new("run7-sim");
        assert_eq!(l.agent_prefix, "run7-agent-");
        assert_eq!(l.bridge_node, "run7-tool-bridge-a-in");
    }

    /// In a domain of its own: a local agent by its node; a bridged robot
    /// only with its mark, not retired, and while the bridge's node lives.
    #[test]
    fn a_bridged_robot_lives_by_its_mark_and_the_bridge() {
        let domain = format!("livetest{}", std::process::id());
        let swarm = format!("lv{}", std::process::id());
        let sim = ipc::create_node(&format!("{swarm}-sim"), Some(&domain)).unwrap();
        let mut l = Liveness::new(&format!("{swarm}-sim"));
        let agent = ipc::create_node(&format!("{swarm}-agent-1"), Some(&domain)).unwrap();
        let mut c = SimControl::new(1, SimCommand::Run);
        c.set_bridged(2, true);
        c.set_bridged(3, true);
        c.set_retired(3, true);
        l.apply(&c);
        assert_eq!(
            l.alive(&sim, 4),
            [false, true, false, false],
            "no bridge yet"
        );
        let bridge = ipc::create_node(&format!("{swarm}-tool-bridge-a-in"), Some(&domain)).unwrap();
        assert_eq!(l.alive(&sim, 4), [false, true, true, false]);
        c.set_bridged(2, false);
        l.apply(&c);
        assert_eq!(
            l.alive(&sim, 4),
            [false, true, false, false],
            "mark cleared"
        );
        drop((agent, bridge, sim));
        let _ = ipc::remove_domain(&domain);
    }
}
