//! Side B: the remote host, where some robots' agents run in their own
//! iceoryx2 domain. Towards those agents it stands in for the sim and the
//! coordinator: it publishes the poses, proximity readings, ticks and
//! assignments that come over Zenoh, and it forwards each agent's commands
//! (woken by `sim/cmd_ready`, as the sim is) and `held` echoes to Zenoh.
//!
//! Its iceoryx2 nodes keep the agents from exiting as orphaned (they count
//! a live `<swarm>-tool-bridge` node as company). It reclaims dead nodes
//! of its domain (a killed agent's ports), since no coordinator runs here.
//! It exits when side A has been silent for `--peer-timeout`.

use crate::codec::{self, Message};
use crate::context::{BridgeError, Context, Outbox, port_err, reclaim_dead, run_both};
use crate::link::{self, Kind};
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use std::collections::HashMap;
use std::time::{Duration, Instant};
use swarm_msgs::ipc::{self, Svc};
use swarm_msgs::{Assignment, Command, Pose, Proximity};
use zenoh::Wait;

/// How often the held echoes are forwarded and the domain is looked after.
const HOUSEKEEPING: Duration = Duration::from_millis(200);
/// How often the assignments are re-published to the local agents
/// (iceoryx2 hands history to a new subscriber only on a send).
const RESEND: Duration = Duration::from_millis(500);

/// Runs side B until a signal, or until side A has been silent too long.
pub fn run(ctx: &Context, node: Node<Svc>) -> Result<(), BridgeError> {
    reclaim_dead(&node, &ctx.names, true);
    run_both(ctx, "bridge-b-in", run_in, || run_out(ctx, node))
}

/// iceoryx2 -> Zenoh: the local agents' commands and echoes.
fn run_out(ctx: &Context, node: Node<Svc>) -> Result<(), BridgeError> {
    let names = &ctx.names;
    let ready = ipc::command_ready(&node, names)?
        .listener_builder()
        .create()
        .map_err(|e| port_err("listener", names.command_ready())(format!("{e:?}")))?;
    let mut commands: Vec<(u32, Subscriber<Svc, Command, ()>)> = Vec::new();
    let mut held: Vec<(u32, Subscriber<Svc, Assignment, ()>)> = Vec::new();
    for &k in &ctx.remote {
        commands.push((
            k,
            ipc::command(&node, names, k)?
                .subscriber_builder()
                .create()
                .map_err(|e| port_err("subscriber", names.command(k))(format!("{e:?}")))?,
        ));
        held.push((
            k,
            ipc::held(&node, names, k)?
                .subscriber_builder()
                .create()
                .map_err(|e| port_err("subscriber", names.held(k))(format!("{e:?}")))?,
        ));
    }
    let mut outbox = Outbox::new(&ctx.session);
    let waitset = WaitSetBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<Svc>()
        .map_err(|e| BridgeError::WaitSet(format!("{e:?}")))?;
    let ready_guard = waitset
        .attach_notification(&ready)
        .map_err(|e| BridgeError::WaitSet(format!("{e:?}")))?;
    let interval = waitset
        .attach_interval(HOUSEKEEPING)
        .map_err(|e| BridgeError::WaitSet(format!("{e:?}")))?;
    let mut reclaimed = Instant::now();
    crate::context::wait_loop(ctx, &waitset, |id| {
        if id.has_event_from(&ready_guard) {
            let _ = ready.try_wait(|_| {});
            for (k, sub) in &commands {
                while let Ok(Some(c)) = sub.receive() {
                    outbox.put(Kind::Command.key(names, *k), codec::encode(&*c));
                }
            }
        }
        if id.has_event_from(&interval) {
            for (k, sub) in &held {
                let mut newest = None;
                while let Ok(Some(a)) = sub.receive() {
                    newest = Some(*a);
                }
                if let Some(a) = newest {
                    outbox.put(Kind::Held.key(names, *k), codec::encode(&a));
                }
            }
            if reclaimed.elapsed() > Duration::from_secs(1) {
                reclaimed = Instant::now();
                let n = reclaim_dead(&node, names, true);
                if n > 0 {
                    tracing::info!("bridge B: reclaimed {n} dead node(s) of this domain");
                }
            }
            if ctx.silence() > ctx.peer_timeout {
                eprintln!(
                    "bridge B: side A silent for {:.0} s (--peer-timeout); exiting",
                    ctx.silence().as_secs_f64()
                );
                return CallbackProgression::Stop;
            }
        }
        if ctx.stopping() {
            return CallbackProgression::Stop;
        }
        CallbackProgression::Continue
    })
}

/// The ports side B publishes on, for the local agents.
struct Local {
    node: Node<Svc>,
    poses: HashMap<u32, Publisher<Svc, Pose, ()>>,
    proximity: HashMap<u32, Publisher<Svc, Proximity, ()>>,
    ticks: HashMap<u32, Notifier<Svc>>,
    assignments: HashMap<u32, Publisher<Svc, Assignment, ()>>,
    /// The newest assignment of each robot, re-sent every [`RESEND`].
    held: HashMap<u32, Assignment>,
}

impl Local {
    fn open(ctx: &Context) -> Result<Self, BridgeError> {
        let names = &ctx.names;
        let node = ipc::create_node(&names.bridge_node("b", "in"), ctx.domain.as_deref())?;
        let (mut proximity, mut ticks, mut assignments) =
            (HashMap::new(), HashMap::new(), HashMap::new());
        for &k in &ctx.remote {
            proximity.insert(
                k,
                ipc::proximity(&node, names, k)?
                    .publisher_builder()
                    .create()
                    .map_err(|e| port_err("publisher", names.proximity(k))(format!("{e:?}")))?,
            );
            ticks.insert(
                k,
                ipc::tick(&node, names, k)?
                    .notifier_builder()
                    .create()
                    .map_err(|e| port_err("notifier", names.tick(k))(format!("{e:?}")))?,
            );
            assignments.insert(
                k,
                ipc::assignment(&node, names, k)?
                    .publisher_builder()
                    .create()
                    .map_err(|e| port_err("publisher", names.assignment(k))(format!("{e:?}")))?,
            );
        }
        Ok(Self {
            node,
            poses: HashMap::new(),
            proximity,
            ticks,
            assignments,
            held: HashMap::new(),
        })
    }

    /// Robot `j`'s pose publisher, opened on first use (a neighbour's pose
    /// crosses only once a remote robot needs it).
    fn pose(&mut self, ctx: &Context, j: u32) -> Result<&Publisher<Svc, Pose, ()>, BridgeError> {
        if !self.poses.contains_key(&j) {
            let names = &ctx.names;
            let p = ipc::pose(&self.node, names, j)?
                .publisher_builder()
                .create()
                .map_err(|e| port_err("publisher", names.pose(j))(format!("{e:?}")))?;
            self.poses.insert(j, p);
        }
        Ok(&self.poses[&j])
    }

    fn publish(&mut self, ctx: &Context, k: u32, msg: Message) -> Result<(), BridgeError> {
        match msg {
            Message::Pose(p) => {
                let _ = self.pose(ctx, k)?.send_copy(p);
            }
            Message::Proximity(p) => {
                if let Some(pub_) = self.proximity.get(&k) {
                    let _ = pub_.send_copy(p);
                }
            }
            Message::Tick(_) => {
                if let Some(n) = self.ticks.get(&k) {
                    let _ = n.notify();
                }
            }
            Message::Assignment(a) => {
                if let Some(pub_) = self.assignments.get(&k) {
                    let _ = pub_.send_copy(a);
                }
                self.held.insert(k, a);
            }
            // Side B's own traffic, seen by its own subscriber.
            Message::Command(_) | Message::Held(_) => {}
        }
        Ok(())
    }

    fn resend_assignments(&self) {
        for (k, a) in &self.held {
            if let Some(p) = self.assignments.get(k) {
                let _ = p.send_copy(*a);
            }
        }
    }
}

/// Zenoh -> iceoryx2: what the local agents need.
fn run_in(ctx: &Context) -> Result<(), BridgeError> {
    let names = &ctx.names;
    let mut local = Local::open(ctx)?;
    // One subscriber for everything, so the arrival order (data, then the
    // tick announcing it) is kept.
    let key = link::every_robot_service(names);
    let sub = ctx
        .session
        .declare_subscriber(key.clone())
        .wait()
        .map_err(|e| BridgeError::Declare(key, e.to_string()))?;
    let mut resent = Instant::now();
    while !ctx.stopping() {
        if let Ok(Some(sample)) = sub.recv_timeout(link::RECV_SLICE) {
            let mut next = Some(sample);
            while let Some(sample) = next {
                handle(ctx, &mut local, &sample)?;
                next = sub.try_recv().ok().flatten();
            }
        }
        if resent.elapsed() >= RESEND {
            resent = Instant::now();
            local.resend_assignments();
        }
    }
    Ok(())
}

fn handle(
    ctx: &Context,
    local: &mut Local,
    sample: &zenoh::sample::Sample,
) -> Result<(), BridgeError> {
    let key = sample.key_expr().as_str();
    let Some((k, kind)) = link::parse_key(&ctx.names, key) else {
        return Ok(());
    };
    if matches!(kind, Kind::Command | Kind::Held) {
        return Ok(());
    }
    if kind != Kind::Pose && !ctx.is_remote(k) {
        ctx.refusals
            .refuse(key, "not a remote robot of this bridge (see --remote)");
        return Ok(());
    }
    let silent = ctx.heard();
    if silent > Duration::from_secs(1) {
        eprintln!(
            "bridge B: side A heard again after {:.1} s",
            silent.as_secs_f64()
        );
    }
    match codec::decode(kind, k, &sample.payload().to_bytes()) {
        Ok(msg) => local.publish(ctx, k, msg)?,
        Err(why) => ctx.refusals.refuse(key, &why),
    }
    Ok(())
}
