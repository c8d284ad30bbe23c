//! Side A (`--side a`): the host of the sim and the coordinator. It serves
//! the remote robots' services to Zenoh: for every remote robot K it
//! forwards what K's agent needs and nothing more: K's pose, proximity
//! reading and tick, K's assignment, and the poses of K's graph neighbours
//! (learnt from that assignment), and the swarm-wide motion of a
//! travelling shape (docs/path.md) under each remote robot's key. From
//! Zenoh it takes K's commands
//! (published on `robot/K/cmd`, then `sim/cmd_ready` notified with id K, as
//! a local agent does) and K's `held` echoes.
//!
//! Two threads, each with its own iceoryx2 node: `out` (iceoryx2 ->
//! Zenoh) sleeps on a WaitSet woken by the sim's ticks; `in` (Zenoh ->
//! iceoryx2) sleeps on the Zenoh subscriber.

use crate::BridgeError;
use crate::codec::{self, Message, WireMotion};
use crate::domain::{self, any_alive, newest, reclaim_dead};
use crate::keyspace::Kind;
use crate::link::{self, Outbox};
use crate::shared::Shared;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::time::{Duration, Instant};
use swarm_msgs::ipc::{self, Svc};
use swarm_msgs::{Assignment, Command, Motion, Pose, Proximity};

/// How often the out thread re-sends the assignments (for a restarted
/// side B) and looks at who is alive.
const HOUSEKEEPING: Duration = Duration::from_millis(500);
/// Looks in a row that must find no sim and no coordinator before side A
/// exits (one look every 2 s).
const ORPHAN_LOOKS: u32 = 3;

/// One remote robot as side A serves it.
struct Remote {
    robot: u32,
    proximity: Subscriber<Svc, Proximity, ()>,
    assignment: Subscriber<Svc, Assignment, ()>,
    /// The newest valid assignment the coordinator published for it.
    held: Option<Assignment>,
}

/// The out thread's state.
struct Out<'a> {
    shared: &'a Shared,
    node: Node<Svc>,
    remotes: Vec<Remote>,
    /// Pose subscriptions: every remote robot and its neighbours.
    poses: BTreeMap<u32, Subscriber<Svc, Pose, ()>>,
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

/// iceoryx2 -> Zenoh: what the remote agents need, on each of their ticks.
fn outbound(shared: &Shared, node: Node<Svc>) -> Result<(), BridgeError> {
    let names = &shared.names;
    let mut ticks: Vec<Listener<Svc>> = Vec::new();
    let mut remotes = Vec::new();
    for &k in &shared.remote {
        ticks.push(domain::listener(
            &ipc::tick(&node, names, k)?,
            names.tick(k),
        )?);
        remotes.push(Remote {
            robot: k,
            proximity: domain::subscriber(&ipc::proximity(&node, names, k)?, names.proximity(k))?,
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
        poses: BTreeMap::new(),
        motion,
        held_motion: None,
        outbox: Outbox::new(&shared.session, &shared.keys),
        orphan_looks: 0,
        looked: Instant::now(),
    };
    out.subscribe_poses()?;
    let waitset = domain::waitset()?;
    let guards = ticks
        .iter()
        .map(|l| waitset.attach_notification(l))
        .collect::<Result<Vec<_>, _>>()
        .map_err(domain::waitset_error)?;
    let interval = waitset
        .attach_interval(HOUSEKEEPING)
        .map_err(domain::waitset_error)?;
    domain::wait_loop(shared, &waitset, |id| {
        for (i, guard) in guards.iter().enumerate() {
            if id.has_event_from(guard) {
                // Drain the listener, or the WaitSet wakes again at once.
                let _ = ticks[i].try_wait(|_| {});
                out.on_tick(i)?;
            }
        }
        if id.has_event_from(&interval) && !out.housekeeping() {
            return Ok(CallbackProgression::Stop);
        }
        Ok(CallbackProgression::Continue)
    })
}

impl Out<'_> {
    /// The robots whose poses cross: the remote robots and their neighbours.
    fn needed(&self) -> BTreeSet<u32> {
        let mut set: BTreeSet<u32> = self.remotes.iter().map(|r| r.robot).collect();
        for r in &self.remotes {
            if let Some(a) = &r.held {
                set.extend(a.neighbours().iter().map(|n| n.robot));
            }
        }
        set
    }

    /// Subscribes to exactly the needed poses.
    fn subscribe_poses(&mut self) -> Result<(), BridgeError> {
        let needed = self.needed();
        self.poses.retain(|k, _| needed.contains(k));
        for j in needed {
            if self.poses.contains_key(&j) {
                continue;
            }
            let names = &self.shared.names;
            let sub = domain::subscriber(&ipc::pose(&self.node, names, j)?, names.pose(j))?;
            self.poses.insert(j, sub);
        }
        Ok(())
    }

    /// Forwards one pose subscription's new samples; returns the newest step.
    fn forward_pose(&mut self, j: u32) -> Option<u64> {
        let p = newest(self.poses.get(&j)?)?;
        self.outbox.send(Kind::Pose, j, &p);
        Some(p.step)
    }

    /// The sim ticked remote robot `i`: forward its assignment if new, its
    /// pose, its neighbours' poses, its proximity reading, then the tick
    /// (in that order, so the tick arrives after the data it announces).
    fn on_tick(&mut self, i: usize) -> Result<(), BridgeError> {
        // A new motion goes to every remote robot before the assignment
        // of its epoch (the coordinator sends them in that order).
        if let Some(m) = newest(&self.motion) {
            let m = WireMotion::from(&m);
            for r in &self.remotes {
                self.outbox.send(Kind::Motion, r.robot, &m);
            }
            self.held_motion = Some(m);
        }
        let k = self.remotes[i].robot;
        let assignment = newest(&self.remotes[i].assignment);
        // A restarted side A hears no assignment until the next re-plan:
        // it takes the neighbours from what the agent echoes it holds.
        let echo = self
            .shared
            .echoes
            .lock()
            .ok()
            .and_then(|e| e.get(&k).copied());
        if assignment.is_none()
            && let Some(e) = echo
            && self.remotes[i].held.is_none_or(|h| h.epoch < e.epoch)
            && e.validate().is_ok()
        {
            self.remotes[i].held = Some(e);
            self.subscribe_poses()?;
        }
        if let Some(a) = assignment
            && a.robot == k
            && a.validate().is_ok()
        {
            let changed = self.remotes[i].held.map(|h| h.neighbours().to_vec())
                != Some(a.neighbours().to_vec());
            self.remotes[i].held = Some(a);
            if changed {
                self.subscribe_poses()?;
            }
            self.outbox.send(Kind::Assignment, k, &a);
        }
        let step = self.forward_pose(k);
        let neighbours: Vec<u32> = self.remotes[i]
            .held
            .map(|a| a.neighbours().iter().map(|n| n.robot).collect())
            .unwrap_or_default();
        for j in neighbours {
            self.forward_pose(j);
        }
        if let Some(p) = newest(&self.remotes[i].proximity) {
            self.outbox.send(Kind::Proximity, k, &p);
        }
        self.outbox.send(Kind::Tick, k, &step.unwrap_or(0));
        Ok(())
    }

    /// Re-sends the assignments and the motion (a restarted side B gets
    /// them), and decides whether to go on: false once nobody is left to
    /// serve.
    fn housekeeping(&mut self) -> bool {
        for r in &self.remotes {
            if let Some(m) = &self.held_motion {
                self.outbox.send(Kind::Motion, r.robot, m);
            }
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

/// Zenoh -> iceoryx2: the remote agents' commands and echoes.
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
    let mut handle = |sample: zenoh::sample::Sample| -> Result<(), BridgeError> {
        match codec::accept(shared, &sample) {
            Some((k, Message::Command(c))) => {
                if let Some(p) = commands.get(&k) {
                    let _ = p.send_copy(c);
                    let _ = ready.notify_with_custom_event_id(EventId::new(k as usize));
                }
            }
            Some((k, Message::Held(a))) => {
                if let Some(p) = held.get(&k) {
                    let _ = p.send_copy(a);
                }
                if let Ok(mut echoes) = shared.echoes.lock() {
                    echoes.insert(k, a);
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
