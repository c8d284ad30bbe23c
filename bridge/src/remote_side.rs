//! Side B (`--side b`): the remote host, where some robots' agents run in
//! their own iceoryx2 domain. Towards those agents it stands in for the sim
//! and the coordinator: it publishes the sensor samples (`robot/K/sensor`)
//! and assignments that come over Zenoh (and the motion of a travelling
//! shape, docs/path.md), notifies the swarm's `sim/tick` once per step, as
//! the sim does, and it forwards each agent's commands (woken by
//! `sim/cmd_ready`, as the sim is; their neighbour lists cross with them)
//! and `held` echoes to Zenoh.
//!
//! Its iceoryx2 nodes keep the agents from exiting as orphaned (they count
//! a live `<swarm>-tool-bridge` node as company). It reclaims dead nodes
//! of its domain (a killed agent's ports), since no coordinator runs here.
//! It exits when side A has been silent for `--peer-timeout`.

use crate::BridgeError;
use crate::codec::{self, Message};
use crate::domain::{self, newest, reclaim_dead};
use crate::keyspace::Kind;
use crate::link::{self, Outbox};
use crate::shared::Shared;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use std::collections::HashMap;
use std::time::{Duration, Instant};
use swarm_msgs::ipc::{self, Svc};
use swarm_msgs::{Assignment, Command, Motion, Sensor};

/// How often the held echoes are forwarded and the domain is looked after.
const HOUSEKEEPING: Duration = Duration::from_millis(200);
/// How often the assignments are re-published to the local agents
/// (iceoryx2 hands history to a new subscriber only on a send).
const RESEND: Duration = Duration::from_millis(500);

/// Runs side B until a signal, or until side A has been silent too long.
pub fn run(shared: &Shared, node: Node<Svc>) -> Result<(), BridgeError> {
    reclaim_dead(&node, &shared.names, true);
    shared.run_both(node, inbound, outbound)
}

/// iceoryx2 -> Zenoh: the local agents' commands and echoes.
fn outbound(shared: &Shared, node: Node<Svc>) -> Result<(), BridgeError> {
    let names = &shared.names;
    let ready = domain::listener(&ipc::command_ready(&node, names)?, names.command_ready())?;
    let mut commands: Vec<(u32, Subscriber<Svc, Command, ()>)> = Vec::new();
    let mut held: Vec<(u32, Subscriber<Svc, Assignment, ()>)> = Vec::new();
    for &k in &shared.remote {
        commands.push((
            k,
            domain::subscriber(&ipc::command(&node, names, k)?, names.command(k))?,
        ));
        held.push((
            k,
            domain::subscriber(&ipc::held(&node, names, k)?, names.held(k))?,
        ));
    }
    let mut outbox = Outbox::new(&shared.session, &shared.keys);
    let waitset = domain::waitset()?;
    let ready_guard = waitset
        .attach_notification(&ready)
        .map_err(domain::waitset_error)?;
    let interval = waitset
        .attach_interval(HOUSEKEEPING)
        .map_err(domain::waitset_error)?;
    let mut reclaimed = Instant::now();
    domain::wait_loop(shared, &waitset, |id| {
        if id.has_event_from(&ready_guard) {
            let _ = ready.try_wait(|_| {});
            for (k, sub) in &commands {
                while let Ok(Some(c)) = sub.receive() {
                    outbox.send(Kind::Command, *k, &*c);
                }
            }
        }
        if id.has_event_from(&interval) {
            for (k, sub) in &held {
                if let Some(a) = newest(sub) {
                    outbox.send(Kind::Held, *k, &a);
                }
            }
            if reclaimed.elapsed() > Duration::from_secs(1) {
                reclaimed = Instant::now();
                let n = reclaim_dead(&node, names, true);
                if n > 0 {
                    tracing::info!("bridge B: reclaimed {n} dead node(s) of this domain");
                }
            }
            if shared.silence() > shared.peer_timeout {
                eprintln!(
                    "bridge B: side A silent for {:.0} s (--peer-timeout); exiting",
                    shared.silence().as_secs_f64()
                );
                return Ok(CallbackProgression::Stop);
            }
        }
        Ok(CallbackProgression::Continue)
    })
}

/// The ports side B publishes on, for the local agents.
struct Local {
    sensors: HashMap<u32, Publisher<Svc, Sensor, ()>>,
    /// The swarm's tick, notified once per step side A forwards.
    tick: Notifier<Svc>,
    assignments: HashMap<u32, Publisher<Svc, Assignment, ()>>,
    /// The newest assignment of each robot, re-sent every [`RESEND`].
    held: HashMap<u32, Assignment>,
    /// The swarm-wide motion, and the newest one (re-sent with them).
    motion: Publisher<Svc, Motion, ()>,
    held_motion: Option<Motion>,
    /// Keeps the ports' node alive.
    _node: Node<Svc>,
}

impl Local {
    fn open(shared: &Shared, node: Node<Svc>) -> Result<Self, BridgeError> {
        let names = &shared.names;
        let (mut sensors, mut assignments) = (HashMap::new(), HashMap::new());
        for &k in &shared.remote {
            sensors.insert(
                k,
                domain::publisher(&ipc::sensor(&node, names, k)?, names.sensor(k))?,
            );
            assignments.insert(
                k,
                domain::publisher(&ipc::assignment(&node, names, k)?, names.assignment(k))?,
            );
        }
        let tick = domain::notifier(&ipc::tick(&node, names)?, names.tick())?;
        let motion = domain::publisher(&ipc::motion(&node, names)?, names.motion())?;
        Ok(Self {
            sensors,
            tick,
            assignments,
            held: HashMap::new(),
            motion,
            held_motion: None,
            _node: node,
        })
    }

    /// Publishes one message from side A. `codec::accept` checked that a
    /// robot's message names the remote robot of its key.
    fn publish(&mut self, msg: Message) {
        match msg {
            Message::Sensor(s) => {
                if let Some(p) = self.sensors.get(&s.robot) {
                    let _ = p.send_copy(s);
                }
            }
            // One tick per step for every agent here, after the step's
            // samples (side A sends them first, on one subscriber here).
            Message::Tick(_) => {
                let _ = self.tick.notify();
            }
            Message::Assignment(a) => {
                if let Some(p) = self.assignments.get(&a.robot) {
                    let _ = p.send_copy(a);
                }
                self.held.insert(a.robot, a);
            }
            // The motion arrives once per change (and again with side A's
            // re-sends): published when it changed.
            Message::Motion(m) => {
                if self.held_motion != Some(m) {
                    let _ = self.motion.send_copy(m);
                    self.held_motion = Some(m);
                }
            }
            // Side A's traffic: `codec::accept` keeps it from this side.
            Message::Command(_) | Message::Held(_) => {}
        }
    }

    fn resend_assignments(&self) {
        // The motion first, as the coordinator sends it (a restarted
        // agent gets both).
        if let Some(m) = &self.held_motion {
            let _ = self.motion.send_copy(*m);
        }
        for (k, a) in &self.held {
            if let Some(p) = self.assignments.get(k) {
                let _ = p.send_copy(*a);
            }
        }
    }
}

/// Zenoh -> iceoryx2: what the local agents need.
fn inbound(shared: &Shared, node: Node<Svc>) -> Result<(), BridgeError> {
    let mut local = Local::open(shared, node)?;
    // One subscriber for everything, the robots' keys and the swarm's, so
    // the arrival order (the samples, then the tick announcing them) is
    // kept.
    let inbox = link::subscribe(&shared.session, shared.keys.everything())?;
    let mut resent = Instant::now();
    while !shared.stopping() {
        link::receive(&inbox, |sample| {
            if let Some(msg) = codec::accept(shared, &sample) {
                local.publish(msg);
            }
            Ok::<(), BridgeError>(())
        })?;
        if resent.elapsed() >= RESEND {
            resent = Instant::now();
            local.resend_assignments();
        }
    }
    Ok(())
}
