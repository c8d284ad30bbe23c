//! Side A (`--side a`): the host of the sim and the coordinator. It serves
//! the remote robots' services to Zenoh: for every remote robot K it
//! forwards what K's agent needs and nothing more: K's sensor samples
//! (K's pose, proximity reading and the poses of the neighbours K's
//! commands ask for: the sim puts them in, so no other pose crosses), K's
//! assignment, and the swarm-wide motion of a travelling shape
//! (docs/path.md) under each remote robot's key; then, once per step, the
//! swarm's tick. From Zenoh it takes K's commands (published on
//! `robot/K/cmd`, then `sim/cmd_ready` notified with id K, as a local
//! agent does; their neighbour lists reach the sim with them) and K's
//! `held` echoes.
//!
//! Two threads, each with its own iceoryx2 node: `out` (iceoryx2 ->
//! Zenoh) sleeps on a WaitSet woken by the sim's tick; `in` (Zenoh ->
//! iceoryx2) sleeps on the Zenoh subscriber.

use crate::BridgeError;
use crate::codec::{self, Message, WireMotion, WireSensor};
use crate::domain::{self, any_alive, newest, reclaim_dead};
use crate::keyspace::Kind;
use crate::link::{self, Outbox};
use crate::shared::Shared;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use std::collections::HashMap;
use std::time::{Duration, Instant};
use swarm_msgs::ipc::{self, Svc};
use swarm_msgs::{Assignment, Command, Motion, Sensor};

/// How often the out thread re-sends the assignments (for a restarted
/// side B) and looks at who is alive.
const HOUSEKEEPING: Duration = Duration::from_millis(500);
/// Looks in a row that must find no sim and no coordinator before side A
/// exits (one look every 2 s).
const ORPHAN_LOOKS: u32 = 3;

/// One remote robot as side A serves it.
struct Remote {
    robot: u32,
    sensor: Subscriber<Svc, Sensor, ()>,
    assignment: Subscriber<Svc, Assignment, ()>,
    /// The newest valid assignment the coordinator published for it.
    held: Option<Assignment>,
}

/// The out thread's state.
struct Out<'a> {
    shared: &'a Shared,
    node: Node<Svc>,
    remotes: Vec<Remote>,
    /// The swarm-wide motion, and the newest one the coordinator sent.
    motion: Subscriber<Svc, Motion, ()>,
    held_motion: Option<WireMotion>,
    outbox: Outbox<'a>,
    orphan_looks: u32,
    looked: Instant,
}

/// Runs side A until a signal, or until it has nobody left to serve.
pub fn run(shared: &Shared, node: Node<Svc>) -> Result<(), BridgeError> {
    reclaim_dead(&node, &shared.names, false);
    shared.run_both(node, inbound, outbound)
}

/// iceoryx2 -> Zenoh: what the remote agents need, on each of the sim's
/// ticks.
fn outbound(shared: &Shared, node: Node<Svc>) -> Result<(), BridgeError> {
    let names = &shared.names;
    let tick = domain::listener(&ipc::tick(&node, names)?, names.tick())?;
    let mut remotes = Vec::new();
    for &k in &shared.remote {
        remotes.push(Remote {
            robot: k,
            sensor: domain::subscriber(&ipc::sensor(&node, names, k)?, names.sensor(k))?,
            assignment: domain::subscriber(
                &ipc::assignment(&node, names, k)?,
                names.assignment(k),
            )?,
            held: None,
        });
    }
    let motion = domain::subscriber(&ipc::motion(&node, names)?, names.motion())?;
    let mut out = Out {
        shared,
        node,
        remotes,
        motion,
        held_motion: None,
        outbox: Outbox::new(&shared.session, &shared.keys),
        orphan_looks: 0,
        looked: Instant::now(),
    };
    let waitset = domain::waitset()?;
    let tick_guard = waitset
        .attach_notification(&tick)
        .map_err(domain::waitset_error)?;
    let interval = waitset
        .attach_interval(HOUSEKEEPING)
        .map_err(domain::waitset_error)?;
    domain::wait_loop(shared, &waitset, |id| {
        if id.has_event_from(&tick_guard) {
            // Drain the listener, or the WaitSet wakes again at once.
            let _ = tick.try_wait(|_| {});
            out.on_tick();
        }
        if id.has_event_from(&interval) && !out.housekeeping() {
            return Ok(CallbackProgression::Stop);
        }
        Ok(CallbackProgression::Continue)
    })
}

impl Out<'_> {
    /// The sim ticked: forward the motion if new, then for each remote
    /// robot its assignment if new and its sensor sample, then one tick
    /// for them all (in that order, so the tick arrives after the data it
    /// announces). The tick carries the newest step forwarded.
    fn on_tick(&mut self) {
        // A new motion crosses once, before the assignments of its epoch
        // (the coordinator sends them in that order).
        if let Some(m) = newest(&self.motion) {
            let m = WireMotion::from(&m);
            self.outbox.send_swarm(Kind::Motion, &m);
            self.held_motion = Some(m);
        }
        let mut step = None;
        for r in &mut self.remotes {
            if let Some(a) = newest(&r.assignment)
                && a.robot == r.robot
                && a.validate().is_ok()
            {
                r.held = Some(a);
                self.shared.assigned(&a);
                self.outbox.send(Kind::Assignment, r.robot, &a);
            }
            if let Some(s) = newest(&r.sensor) {
                step = step.max(Some(s.step));
                self.outbox
                    .send(Kind::Sensor, r.robot, &WireSensor::from(&s));
            }
        }
        self.outbox.send_swarm(Kind::Tick, &step.unwrap_or(0));
    }

    /// Re-sends the assignments and the motion (a restarted side B gets
    /// them), and decides whether to go on: false once nobody is left to
    /// serve.
    fn housekeeping(&mut self) -> bool {
        if let Some(m) = &self.held_motion {
            self.outbox.send_swarm(Kind::Motion, m);
        }
        for r in &self.remotes {
            if let Some(a) = &r.held {
                self.outbox.send(Kind::Assignment, r.robot, a);
            }
        }
        if self.looked.elapsed() < Duration::from_secs(2) {
            return true;
        }
        self.looked = Instant::now();
        let names = &self.shared.names;
        let (sim, coordinator) = (names.sim_node(), names.coordinator_node());
        let coordinator_alive = any_alive(&self.node, |n| n == coordinator);
        let served = coordinator_alive || any_alive(&self.node, |n| n == sim);
        self.orphan_looks = if served { 0 } else { self.orphan_looks + 1 };
        if self.orphan_looks >= ORPHAN_LOOKS {
            tracing::warn!("bridge A: no sim and no coordinator of the swarm is left; exiting");
            return false;
        }
        // Without a coordinator, the sim is served only while the remote
        // agents still answer.
        if !coordinator_alive && self.shared.silence() > self.shared.peer_timeout {
            tracing::warn!(
                "bridge A: no coordinator, and side B silent for {:.0} s; exiting",
                self.shared.silence().as_secs_f64()
            );
            return false;
        }
        true
    }
}

/// Zenoh -> iceoryx2: the remote agents' commands (with the neighbours
/// whose poses their sensor samples should carry) and echoes.
fn inbound(shared: &Shared, node: Node<Svc>) -> Result<(), BridgeError> {
    let names = &shared.names;
    let ready = domain::notifier(&ipc::command_ready(&node, names)?, names.command_ready())?;
    let mut commands: HashMap<u32, Publisher<Svc, Command, ()>> = HashMap::new();
    let mut held: HashMap<u32, Publisher<Svc, Assignment, ()>> = HashMap::new();
    for &k in &shared.remote {
        commands.insert(
            k,
            domain::publisher(&ipc::command(&node, names, k)?, names.command(k))?,
        );
        held.insert(
            k,
            domain::publisher(&ipc::held(&node, names, k)?, names.held(k))?,
        );
    }
    let cmd_inbox = link::subscribe(&shared.session, shared.keys.all_robots(Kind::Command))?;
    let held_inbox = link::subscribe(&shared.session, shared.keys.all_robots(Kind::Held))?;
    // `codec::accept` checked that the message names the remote robot of
    // its key.
    let mut handle = |sample: zenoh::sample::Sample| -> Result<(), BridgeError> {
        match codec::accept(shared, &sample) {
            Some(Message::Command(mut c)) => {
                let dropped = shared.only_neighbours(&mut c);
                if dropped > 0 {
                    let why = if shared.knows_assignment(c.robot) {
                        format!(
                            "asked for {dropped} robots that are not its graph neighbours; left out"
                        )
                    } else {
                        format!(
                            "asked for {dropped} robots before its assignment reached this bridge; left out until it does"
                        )
                    };
                    shared.refusals.refuse(&shared.names.command(c.robot), &why);
                }
                if let Some(p) = commands.get(&c.robot) {
                    let _ = p.send_copy(c);
                    let _ = ready.notify_with_custom_event_id(EventId::new(c.robot as usize));
                }
            }
            Some(Message::Held(a)) => {
                if let Some(p) = held.get(&a.robot) {
                    let _ = p.send_copy(a);
                }
            }
            Some(_) | None => {}
        }
        Ok(())
    };
    while !shared.stopping() {
        link::receive(&cmd_inbox, &mut handle)?;
        link::drain(&held_inbox, &mut handle)?;
    }
    Ok(())
}
