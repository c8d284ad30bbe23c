//! Side A: the host of the sim and the coordinator. For every remote robot
//! K it forwards to Zenoh what K's agent needs and nothing more: K's pose,
//! proximity reading and tick, K's assignment, and the poses of K's graph
//! neighbours (learnt from that assignment). From Zenoh it takes K's
//! commands (published on `robot/K/cmd`, then `sim/cmd_ready` notified
//! with id K, as a local agent does) and K's `held` echoes.
//!
//! Two threads, each with its own iceoryx2 node: `out` (iceoryx2 ->
//! Zenoh) sleeps on a WaitSet woken by the sim's ticks; `in` (Zenoh ->
//! iceoryx2) sleeps on the Zenoh subscriber.

use crate::codec::{self, Message};
use crate::context::{BridgeError, Context, Outbox, any_alive, port_err, reclaim_dead, run_both};
use crate::link::{self, Kind};
use iceoryx2::port::listener::Listener;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::time::{Duration, Instant};
use swarm_msgs::ipc::{self, Svc};
use swarm_msgs::{Assignment, Command, Pose, Proximity};
use zenoh::Wait;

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
    ctx: &'a Context,
    node: Node<Svc>,
    remotes: Vec<Remote>,
    /// Pose subscriptions: every remote robot and its neighbours.
    poses: BTreeMap<u32, Subscriber<Svc, Pose, ()>>,
    outbox: Outbox<'a>,
    orphan_looks: u32,
    looked: Instant,
}

/// Runs side A until a signal, or until it has nobody left to serve.
pub fn run(ctx: &Context, node: Node<Svc>) -> Result<(), BridgeError> {
    reclaim_dead(&node, &ctx.names, false);
    run_both(ctx, "bridge-a-in", run_in, || run_out(ctx, node))
}

fn run_out(ctx: &Context, node: Node<Svc>) -> Result<(), BridgeError> {
    let names = &ctx.names;
    let mut ticks: Vec<Listener<Svc>> = Vec::new();
    let mut remotes = Vec::new();
    for &k in &ctx.remote {
        ticks.push(
            ipc::tick(&node, names, k)?
                .listener_builder()
                .create()
                .map_err(|e| port_err("listener", names.tick(k))(format!("{e:?}")))?,
        );
        remotes.push(Remote {
            robot: k,
            proximity: ipc::proximity(&node, names, k)?
                .subscriber_builder()
                .create()
                .map_err(|e| port_err("subscriber", names.proximity(k))(format!("{e:?}")))?,
            assignment: ipc::assignment(&node, names, k)?
                .subscriber_builder()
                .create()
                .map_err(|e| port_err("subscriber", names.assignment(k))(format!("{e:?}")))?,
            held: None,
        });
    }
    let mut out = Out {
        ctx,
        node,
        remotes,
        poses: BTreeMap::new(),
        outbox: Outbox::new(&ctx.session),
        orphan_looks: 0,
        looked: Instant::now(),
    };
    out.subscribe_poses()?;
    let waitset = WaitSetBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<Svc>()
        .map_err(|e| BridgeError::WaitSet(format!("{e:?}")))?;
    let guards = ticks
        .iter()
        .map(|l| waitset.attach_notification(l))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| BridgeError::WaitSet(format!("{e:?}")))?;
    let interval = waitset
        .attach_interval(HOUSEKEEPING)
        .map_err(|e| BridgeError::WaitSet(format!("{e:?}")))?;
    let mut failure = None;
    let result = crate::context::wait_loop(ctx, &waitset, |id| {
        for (i, guard) in guards.iter().enumerate() {
            if id.has_event_from(guard) {
                // Drain the listener, or the WaitSet wakes again at once.
                let _ = ticks[i].try_wait(|_| {});
                if let Err(e) = out.on_tick(i) {
                    failure = Some(e);
                    return CallbackProgression::Stop;
                }
            }
        }
        if id.has_event_from(&interval) && !out.housekeeping() {
            return CallbackProgression::Stop;
        }
        if ctx.stopping() {
            return CallbackProgression::Stop;
        }
        CallbackProgression::Continue
    });
    if let Some(e) = failure {
        return Err(e);
    }
    result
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
            let names = &self.ctx.names;
            let sub = ipc::pose(&self.node, names, j)?
                .subscriber_builder()
                .create()
                .map_err(|e| port_err("subscriber", names.pose(j))(format!("{e:?}")))?;
            self.poses.insert(j, sub);
        }
        Ok(())
    }

    /// Forwards one pose subscription's new samples; returns the newest step.
    fn forward_pose(&mut self, j: u32) -> Option<u64> {
        let sub = self.poses.get(&j)?;
        let mut newest = None;
        while let Ok(Some(p)) = sub.receive() {
            newest = Some(*p);
        }
        let p = newest?;
        self.outbox
            .put(Kind::Pose.key(&self.ctx.names, j), codec::encode(&p));
        Some(p.step)
    }

    /// The sim ticked remote robot `i`: forward its assignment if new, its
    /// pose, its neighbours' poses, its proximity reading, then the tick
    /// (in that order, so the tick arrives after the data it announces).
    fn on_tick(&mut self, i: usize) -> Result<(), BridgeError> {
        let k = self.remotes[i].robot;
        let mut newest = None;
        while let Ok(Some(a)) = self.remotes[i].assignment.receive() {
            newest = Some(*a);
        }
        // A restarted side A hears no assignment until the next re-plan:
        // it takes the neighbours from what the agent echoes it holds.
        let echo = self.ctx.echoes.lock().ok().and_then(|e| e.get(&k).copied());
        if newest.is_none()
            && let Some(e) = echo
            && self.remotes[i].held.is_none_or(|h| h.epoch < e.epoch)
            && e.validate().is_ok()
        {
            self.remotes[i].held = Some(e);
            self.subscribe_poses()?;
        }
        if let Some(a) = newest
            && a.robot == k
            && a.validate().is_ok()
        {
            let changed = self.remotes[i].held.map(|h| h.neighbours().to_vec())
                != Some(a.neighbours().to_vec());
            self.remotes[i].held = Some(a);
            if changed {
                self.subscribe_poses()?;
            }
            self.outbox
                .put(Kind::Assignment.key(&self.ctx.names, k), codec::encode(&a));
        }
        let step = self.forward_pose(k);
        let neighbours: Vec<u32> = self.remotes[i]
            .held
            .map(|a| a.neighbours().iter().map(|n| n.robot).collect())
            .unwrap_or_default();
        for j in neighbours {
            self.forward_pose(j);
        }
        let mut reading = None;
        while let Ok(Some(p)) = self.remotes[i].proximity.receive() {
            reading = Some(*p);
        }
        if let Some(p) = reading {
            self.outbox
                .put(Kind::Proximity.key(&self.ctx.names, k), codec::encode(&p));
        }
        self.outbox.put(
            Kind::Tick.key(&self.ctx.names, k),
            codec::encode(&step.unwrap_or(0)),
        );
        Ok(())
    }

    /// Re-sends the assignments (a restarted side B gets them), and decides
    /// whether to go on: false once nobody is left to serve.
    fn housekeeping(&mut self) -> bool {
        for r in &self.remotes {
            if let Some(a) = &r.held {
                self.outbox.put(
                    Kind::Assignment.key(&self.ctx.names, r.robot),
                    codec::encode(a),
                );
            }
        }
        if self.looked.elapsed() < Duration::from_secs(2) {
            return true;
        }
        self.looked = Instant::now();
        let names = &self.ctx.names;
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
        if !coordinator_alive && self.ctx.silence() > self.ctx.peer_timeout {
            tracing::warn!(
                "bridge A: no coordinator, and side B silent for {:.0} s; exiting",
                self.ctx.silence().as_secs_f64()
            );
            return false;
        }
        true
    }
}

/// Zenoh -> iceoryx2: the remote agents' commands and echoes.
fn run_in(ctx: &Context) -> Result<(), BridgeError> {
    let names = &ctx.names;
    let node = ipc::create_node(&names.bridge_node("a", "in"), ctx.domain.as_deref())?;
    let ready = ipc::command_ready(&node, names)?
        .notifier_builder()
        .create()
        .map_err(|e| port_err("notifier", names.command_ready())(format!("{e:?}")))?;
    let mut commands: HashMap<u32, Publisher<Svc, Command, ()>> = HashMap::new();
    let mut held: HashMap<u32, Publisher<Svc, Assignment, ()>> = HashMap::new();
    for &k in &ctx.remote {
        commands.insert(
            k,
            ipc::command(&node, names, k)?
                .publisher_builder()
                .create()
                .map_err(|e| port_err("publisher", names.command(k))(format!("{e:?}")))?,
        );
        held.insert(
            k,
            ipc::held(&node, names, k)?
                .publisher_builder()
                .create()
                .map_err(|e| port_err("publisher", names.held(k))(format!("{e:?}")))?,
        );
    }
    let declare = |what: &str| {
        let key = link::all_robots(names, what);
        ctx.session
            .declare_subscriber(key.clone())
            .wait()
            .map_err(|e| BridgeError::Declare(key, e.to_string()))
    };
    let cmd_sub = declare("cmd")?;
    let held_sub = declare("held")?;
    let handle = |sample: zenoh::sample::Sample| {
        let key = sample.key_expr().as_str();
        let Some((k, kind)) = link::parse_key(names, key) else {
            return;
        };
        if !ctx.is_remote(k) {
            ctx.refusals
                .refuse(key, "not a remote robot of this bridge (see --remote)");
            return;
        }
        let silent = ctx.heard();
        if silent > Duration::from_secs(1) {
            eprintln!(
                "bridge A: side B heard again after {:.1} s",
                silent.as_secs_f64()
            );
        }
        match codec::decode(kind, k, &sample.payload().to_bytes()) {
            Ok(Message::Command(c)) => {
                if let Some(p) = commands.get(&k) {
                    let _ = p.send_copy(c);
                    let _ = ready.notify_with_custom_event_id(EventId::new(k as usize));
                }
            }
            Ok(Message::Held(a)) => {
                if let Some(p) = held.get(&k) {
                    let _ = p.send_copy(a);
                }
                if let Ok(mut echoes) = ctx.echoes.lock() {
                    echoes.insert(k, a);
                }
            }
            Ok(_) => {}
            Err(why) => ctx.refusals.refuse(key, &why),
        }
    };
    while !ctx.stopping() {
        if let Ok(Some(s)) = cmd_sub.recv_timeout(link::RECV_SLICE) {
            handle(s);
            while let Ok(Some(s)) = cmd_sub.try_recv() {
                handle(s);
            }
        }
        while let Ok(Some(s)) = held_sub.try_recv() {
            handle(s);
        }
    }
    Ok(())
}
