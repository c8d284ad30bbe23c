//! The coordinator's iceoryx2 ports: it is the supervisor, so it reads the
//! whole swarm's snapshot; it writes each robot's assignment and the sim's
//! control.

use iceoryx2::port::listener::Listener;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use std::cell::{Cell, RefCell};
use std::time::{Duration, Instant};
use swarm_msgs::ipc::{self, PortsError, Svc, port_error};
use swarm_msgs::{Assignment, Names, Pose, SimCommand, SimControl, SimStatus};

/// What to do when a port cannot be created.
const HINT: &str =
    "Only one coordinator may drive a swarm: is another `coordinator run` using this --swarm name?";

/// The newest snapshot: status and every pose in robot order.
#[derive(Debug, Clone, Default)]
pub struct Snapshot {
    pub status: SimStatus,
    pub poses: Vec<Pose>,
}

pub struct Ports {
    pub names: Names,
    pub node: Node<Svc>,
    pub snapshot: Subscriber<Svc, [Pose], SimStatus>,
    pub stepped: Listener<Svc>,
    pub control: Publisher<Svc, SimControl, ()>,
    pub assignments: Vec<Publisher<Svc, Assignment, ()>>,
    /// The newest step taken off the snapshot queue, told to the sim (a
    /// lockstep sim stays within `SUPERVISOR_LAG` steps of it).
    pub taken: Publisher<Svc, u64, ()>,
    /// The newest control message sent (its command and retired robots).
    control_msg: SimControl,
    /// The newest assignment sent to each robot: re-sent every
    /// [`HEARTBEAT`] as the coordinator's heartbeat.
    sent: RefCell<Vec<Option<Assignment>>>,
    next_heartbeat: Cell<Instant>,
}

/// How often the coordinator re-sends every robot's assignment. An agent
/// that hears neither a tick of the sim nor its assignment for a while
/// knows its swarm is gone, with no work that grows with the swarm (a node
/// listing reads every node's record, which at N = 500 agents starved the
/// start-up).
pub const HEARTBEAT: Duration = Duration::from_secs(1);

impl Ports {
    pub fn open(names: &Names, robots: usize, domain: Option<&str>) -> Result<Self, PortsError> {
        let node = ipc::create_node(&names.coordinator_node(), domain)?;
        let snapshot = ipc::snapshot(&node, names)?
            .subscriber_builder()
            .create()
            .map_err(port_error("subscriber", names.snapshot(), HINT))?;
        let stepped = ipc::stepped(&node, names)?
            .listener_builder()
            .create()
            .map_err(port_error("listener", names.stepped(), HINT))?;
        let control = ipc::sim_control(&node, names)?
            .publisher_builder()
            .create()
            .map_err(port_error("publisher", names.sim_control(), HINT))?;
        let taken = ipc::taken(&node, names)?
            .publisher_builder()
            .create()
            .map_err(port_error("publisher", names.taken(), HINT))?;
        let mut assignments = Vec::with_capacity(robots);
        for k in 0..robots as u32 {
            assignments.push(
                ipc::assignment(&node, names, k)?
                    .publisher_builder()
                    .create()
                    .map_err(port_error("publisher", names.assignment(k), HINT))?,
            );
        }
        Ok(Self {
            names: names.clone(),
            node,
            snapshot,
            stepped,
            control,
            assignments,
            taken,
            control_msg: SimControl::new(0, SimCommand::Pause),
            // A swarm this coordinator starts holds idle assignments (epoch
            // 0): saying so again is the heartbeat until the first
            // formation. (An attaching coordinator opens no assignment
            // here and re-sends only what it sends itself.)
            sent: RefCell::new(
                (0..robots as u32)
                    .map(|k| Some(Assignment::idle(k)))
                    .collect(),
            ),
            next_heartbeat: Cell::new(Instant::now()),
        })
    }

    /// Opens assignment publishers up to robot `robots - 1` (an attaching
    /// coordinator learns the swarm's size from the first snapshot).
    pub fn open_assignments(&mut self, robots: usize) -> Result<(), PortsError> {
        for k in self.assignments.len() as u32..robots as u32 {
            self.assignments.push(
                ipc::assignment(&self.node, &self.names, k)?
                    .publisher_builder()
                    .create()
                    .map_err(port_error("publisher", self.names.assignment(k), HINT))?,
            );
        }
        Ok(())
    }

    /// Sends a control command to the sim (with the robots retired so far).
    pub fn control(&mut self, command: SimCommand) {
        self.control_msg.command = command as u32;
        self.control_msg.pause_at_step = 0;
        self.send_control();
    }

    /// Asks the sim to pause once its step count reaches `step` (at once
    /// if it has; see [`swarm_msgs::SimControl::pause_at_step`]).
    pub fn pause_at(&mut self, step: u64) {
        self.control_msg.command = SimCommand::Pause as u32;
        self.control_msg.pause_at_step = u32::try_from(step).unwrap_or(u32::MAX);
        self.send_control();
    }

    /// Takes robot `k` out of the swarm at the sim (its agent died and is
    /// not restarted), or back in; the command in force is unchanged.
    pub fn retire(&mut self, k: usize, retired: bool) {
        self.control_msg.set_retired(k, retired);
        self.send_control();
    }

    /// Tells the sim which robots' agents run behind a bridge and live
    /// (`bridged`: their ids; see [`SimControl::bridged`]): a lockstep sim
    /// waits for those as for local agents whose nodes it sees alive.
    /// Sends only when the set changed.
    pub fn set_bridged(&mut self, bridged: &[usize]) {
        let mut next = self.control_msg;
        next.bridged = [0; swarm_msgs::coordinator_to_sim::RETIRED_WORDS];
        for &k in bridged {
            next.set_bridged(k, true);
        }
        if next.bridged != self.control_msg.bridged {
            self.control_msg = next;
            self.send_control();
        }
    }

    /// Records the command in force without sending it (a coordinator that
    /// attaches to a running swarm starts from what the sim does).
    pub fn assume_command(&mut self, command: SimCommand) {
        self.control_msg.command = command as u32;
    }

    fn send_control(&mut self) {
        self.control_msg.seq += 1;
        if let Err(e) = self.control.send_copy(self.control_msg) {
            tracing::warn!("sim control not sent: {e:?}");
        }
    }

    /// Publishes one robot's assignment.
    pub fn assign(&self, a: &Assignment) {
        let k = a.robot as usize;
        if let Some(p) = self.assignments.get(k)
            && let Err(e) = p.send_copy(*a)
        {
            tracing::warn!("robot {}: assignment not sent: {e:?}", a.robot);
        }
        let mut sent = self.sent.borrow_mut();
        if sent.len() <= k {
            sent.resize(k + 1, None);
        }
        sent[k] = Some(*a);
    }

    /// Re-sends every assignment sent so far, at most every [`HEARTBEAT`].
    fn heartbeat(&self) {
        let now = Instant::now();
        if now < self.next_heartbeat.get() {
            return;
        }
        self.next_heartbeat.set(now + HEARTBEAT);
        for (p, a) in self.assignments.iter().zip(self.sent.borrow().iter()) {
            if let Some(a) = a {
                let _ = p.send_copy(*a);
            }
        }
    }

    /// Waits up to `timeout` for the sim to step, then returns the newest
    /// snapshot (None if nothing new arrived).
    pub fn next_snapshot(&self, timeout: Duration) -> Option<Snapshot> {
        self.snapshots(timeout).pop()
    }

    /// Waits up to `timeout` for the sim to step, then returns every
    /// snapshot received since the last call, oldest first, and tells the
    /// sim the newest step taken (so that a lockstep sim never runs so far
    /// ahead that iceoryx2 drops a snapshot this coordinator has not read).
    pub fn snapshots(&self, timeout: Duration) -> Vec<Snapshot> {
        // Every loop of the coordinator waits here: the heartbeat goes out
        // whatever it is doing (starting, forming, supervising, idle).
        self.heartbeat();
        if !matches!(self.snapshot.has_samples(), Ok(true)) {
            let _ = self.stepped.timed_wait(|_| {}, timeout);
        } else {
            let _ = self.stepped.try_wait(|_| {});
        }
        let mut out = Vec::new();
        while let Ok(Some(sample)) = self.snapshot.receive() {
            out.push(Snapshot {
                status: *sample.user_header(),
                poses: sample.payload().to_vec(),
            });
        }
        if let Some(s) = out.last()
            && let Err(e) = self.taken.send_copy(s.status.step)
        {
            tracing::warn!("the step taken not told to the sim: {e:?}");
        }
        out
    }
}
