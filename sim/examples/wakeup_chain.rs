//! The bare wake-up chain of one lockstep step, timed on this machine: the
//! sim side publishes a pose per agent and notifies each agent's tick; each
//! agent process, asleep, wakes, reads its pose, publishes a command and
//! notifies `cmd_ready`; the sim side wakes on its listener until every
//! command is in. No physics, no control law: this is the floor of what the
//! agents add to a step (scripts/stress.sh divides each N's step time by N
//! times the one-agent chain).
//!
//! `--mechanism` picks how an agent sleeps and which iceoryx2 event
//! mechanism carries the wake-ups:
//!
//! - `waitset`: today's agent (`agent/src/runner.rs`): a WaitSet (epoll) on
//!   the tick listener of `ipc::Service`, whose events are unix datagram
//!   sockets.
//! - `listener`: the same service, the agent blocking on the tick listener
//!   itself (`timed_wait_one`), no WaitSet.
//! - `semaphore`: a service variant of our own, `ipc::Service` with its
//!   event concept replaced by iceoryx2-cal's `SemaphoreShmCountingBitSet`
//!   (a process-shared semaphore in shared memory: a futex, no socket, no
//!   epoll); the agent blocks on the listener. A WaitSet cannot attach such
//!   a listener (it has no file descriptor).
//!
//! Run: `cargo run --release -p sim --example wakeup_chain -- [ROUNDS]
//! [--agents K] [--mechanism waitset|listener|semaphore]`
//! Prints: `wakeup_chain: mechanism=M agents=K rounds=R p50_us=A mean_us=B p99_us=C`
//! (times per round: one pose out and one command back per agent).

use core::fmt::Debug;
use iceoryx2::port::listener::Listener;
use iceoryx2::prelude::*;
use iceoryx2::service::Service;
use iceoryx2_bb_elementary_traits::testing::abandonable::Abandonable;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
use iceoryx2_cal::shm_allocator::bump_allocator::BumpAllocator;
use iceoryx2_cal::shm_allocator::pool_allocator::PoolAllocator;
use iceoryx2_cal::*;
use std::time::{Duration, Instant};
use swarm_msgs::ipc;
use swarm_msgs::{Command, Names, Pose};

/// `ipc::Service` with its events on process-shared semaphores instead of
/// unix datagram sockets: every other concept is `ipc::Service`'s own.
#[derive(Debug, Clone)]
pub struct SemaphoreIpc {}

impl Service for SemaphoreIpc {
    type StaticStorage = static_storage::recommended::Ipc;
    type ConfigSerializer = serialize::recommended::Recommended;
    type PersistentDynamicStorage<T: Debug + Send + Sync + ZeroCopySend + 'static> =
        dynamic_storage::recommended::PersistentIpc<T>;
    type Bag = bag::recommended::Recommended;
    type DynamicStorage<T: Debug + Send + Sync + ZeroCopySend + 'static> =
        dynamic_storage::recommended::Ipc<T>;
    type ServiceNameHasher = hash::recommended::Recommended;
    type SharedMemory = shared_memory::recommended::Ipc<PoolAllocator>;
    type ResizableSharedMemory = resizable_shared_memory::recommended::Ipc<PoolAllocator>;
    type Connection = zero_copy_connection::recommended::Ipc;
    type Event = event::SemaphoreShmCountingBitSet;
    type Monitoring = monitoring::recommended::Ipc;
    type Reactor = reactor::recommended::Ipc;
    type ArcThreadSafetyPolicy<T: Send + Debug + Abandonable> =
        arc_sync_policy::single_threaded::SingleThreaded<T>;
    type BlackboardMgmt<KeyType: Send + Sync + Debug + ZeroCopySend + 'static> =
        dynamic_storage::recommended::Ipc<KeyType>;
    type BlackboardPayload = shared_memory::recommended::Ipc<BumpAllocator>;
    type UniqueId = iceoryx2::unique_id_generator::unique_system_id::UniqueSystemId;
}

impl iceoryx2::service::internal::ServiceInternal<SemaphoreIpc> for SemaphoreIpc {}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mechanism {
    WaitSet,
    Listener,
    Semaphore,
}

impl Mechanism {
    fn parse(s: &str) -> anyhow::Result<Self> {
        match s {
            "waitset" => Ok(Self::WaitSet),
            "listener" => Ok(Self::Listener),
            "semaphore" => Ok(Self::Semaphore),
            _ => anyhow::bail!("--mechanism is waitset, listener or semaphore, not {s:?}"),
        }
    }

    fn name(self) -> &'static str {
        match self {
            Self::WaitSet => "waitset",
            Self::Listener => "listener",
            Self::Semaphore => "semaphore",
        }
    }
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    if args.get(1).map(String::as_str) == Some("--agent") {
        let mechanism = Mechanism::parse(&args[3])?;
        let robot: u32 = args[4].parse()?;
        return match mechanism {
            Mechanism::Semaphore => agent::<SemaphoreIpc>(&args[2], robot, wait_on_listener),
            Mechanism::Listener => agent::<ipc::Svc>(&args[2], robot, wait_on_listener),
            Mechanism::WaitSet => agent::<ipc::Svc>(&args[2], robot, wait_on_waitset),
        };
    }
    let mut rounds = 20_000usize;
    let mut agents = 1u32;
    let mut mechanism = Mechanism::WaitSet;
    let mut rest = args.iter().skip(1);
    while let Some(a) = rest.next() {
        match a.as_str() {
            "--agents" => agents = rest.next().map_or(Ok(1), |s| s.parse())?,
            "--mechanism" => mechanism = Mechanism::parse(rest.next().map_or("", |s| s))?,
            n => rounds = n.parse()?,
        }
    }
    let times = match mechanism {
        Mechanism::Semaphore => sim_side::<SemaphoreIpc>(rounds, agents, mechanism)?,
        m => sim_side::<ipc::Svc>(rounds, agents, m)?,
    };
    let at = |p: f64| times[((times.len() - 1) as f64 * p) as usize] as f64 / 1000.0;
    let mean = times.iter().sum::<u64>() as f64 / times.len() as f64 / 1000.0;
    println!(
        "wakeup_chain: mechanism={} agents={agents} rounds={rounds} p50_us={:.1} mean_us={mean:.1} p99_us={:.1}",
        mechanism.name(),
        at(0.5),
        at(0.99)
    );
    Ok(())
}

fn node<S: Service>(name: &str) -> anyhow::Result<Node<S>> {
    let cfg = ipc::config(None);
    Ok(NodeBuilder::new()
        .name(&NodeName::new(name)?)
        .config(&cfg)
        .create::<S>()?)
}

fn pose_service<S: Service>(
    node: &Node<S>,
    names: &Names,
    robot: u32,
) -> anyhow::Result<iceoryx2::service::port_factory::publish_subscribe::PortFactory<S, Pose, ()>> {
    Ok(node
        .service_builder(&names.pose(robot).as_str().try_into()?)
        .publish_subscribe::<Pose>()
        .history_size(1)
        .subscriber_max_buffer_size(2)
        .open_or_create()?)
}

fn command_service<S: Service>(
    node: &Node<S>,
    names: &Names,
    robot: u32,
) -> anyhow::Result<iceoryx2::service::port_factory::publish_subscribe::PortFactory<S, Command, ()>>
{
    Ok(node
        .service_builder(&names.command(robot).as_str().try_into()?)
        .publish_subscribe::<Command>()
        .history_size(0)
        .subscriber_max_buffer_size(4)
        .open_or_create()?)
}

fn event_service<S: Service>(
    node: &Node<S>,
    name: &str,
    notifiers: usize,
) -> anyhow::Result<iceoryx2::service::port_factory::event::PortFactory<S>> {
    Ok(node
        .service_builder(&name.try_into()?)
        .event()
        .max_notifiers(notifiers)
        .max_listeners(4)
        .event_id_max_value(notifiers)
        .open_or_create()?)
}

/// The sim side: `rounds` lockstep rounds over `agents` agent processes;
/// the time of each round in nanoseconds (the first 100 left out).
fn sim_side<S: Service>(
    rounds: usize,
    agents: u32,
    mechanism: Mechanism,
) -> anyhow::Result<Vec<u64>> {
    let swarm = format!("wakeup{}", std::process::id());
    let names = Names::new(&swarm)?;
    let node = node::<S>(&names.sim_node())?;
    let mut poses = Vec::new();
    let mut ticks = Vec::new();
    let mut commands = Vec::new();
    for k in 0..agents {
        poses.push(
            pose_service(&node, &names, k)?
                .publisher_builder()
                .create()?,
        );
        ticks.push(
            event_service(&node, &names.tick(k), 4)?
                .notifier_builder()
                .create()?,
        );
        commands.push(
            command_service(&node, &names, k)?
                .subscriber_builder()
                .create()?,
        );
    }
    let ready = event_service(&node, &names.command_ready(), agents as usize + 16)?
        .listener_builder()
        .create()?;
    let mut children: Vec<std::process::Child> = (0..agents)
        .map(|k| {
            std::process::Command::new(std::env::current_exe()?)
                .args(["--agent", &swarm, mechanism.name(), &k.to_string()])
                .spawn()
        })
        .collect::<Result<_, _>>()?;

    let mut times = Vec::with_capacity(rounds);
    let mut step = 0u64;
    let started = Instant::now();
    let mut answered = vec![false; agents as usize];
    while times.len() < rounds {
        step += 1;
        let t0 = Instant::now();
        for (k, (p, t)) in poses.iter().zip(&ticks).enumerate() {
            p.send_copy(Pose {
                step,
                robot: k as u32,
                ..Pose::default()
            })?;
            t.notify()?;
        }
        answered.iter_mut().for_each(|a| *a = false);
        let mut missing = agents as usize;
        while missing > 0 {
            let mut woken = Vec::new();
            ready.timed_wait(
                |id| woken.push(id.id.as_value()),
                Duration::from_millis(200),
            )?;
            if woken.is_empty() {
                break;
            }
            for k in woken {
                let Some(c) = commands.get(k) else { continue };
                while let Some(sample) = c.receive()? {
                    if sample.step == step && !answered[k] {
                        answered[k] = true;
                        missing -= 1;
                    }
                }
            }
        }
        if missing == 0 && step > 100 {
            times.push(t0.elapsed().as_nanos() as u64);
        }
        if started.elapsed() > Duration::from_secs(120) {
            anyhow::bail!("the agents stopped answering");
        }
    }
    for c in &mut children {
        let _ = c.kill();
        let _ = c.wait();
    }
    times.sort_unstable();
    Ok(times)
}

/// How an agent sleeps until its tick and answers (`answer`) each one.
type WaitLoop<S> = fn(&Listener<S>, &dyn Fn()) -> anyhow::Result<()>;

/// One agent: wakes on its tick (`wait`: through a WaitSet, as
/// `agent/src/runner.rs` does, or on the listener itself), answers the
/// newest pose.
fn agent<S: Service>(swarm: &str, robot: u32, wait: WaitLoop<S>) -> anyhow::Result<()> {
    let names = Names::new(swarm)?;
    let node = node::<S>(&names.agent_node(robot))?;
    let pose = pose_service(&node, &names, robot)?
        .subscriber_builder()
        .create()?;
    let tick = event_service(&node, &names.tick(robot), 4)?
        .listener_builder()
        .create()?;
    let cmd = command_service(&node, &names, robot)?
        .publisher_builder()
        .create()?;
    let ready = event_service(&node, &names.command_ready(), 1)?
        .notifier_builder()
        .create()?;
    let answer = || {
        let mut last = None;
        while let Ok(Some(sample)) = pose.receive() {
            last = Some(sample.step);
        }
        if let Some(step) = last {
            let _ = cmd.send_copy(Command {
                step,
                robot,
                ..Command::default()
            });
            let _ = ready.notify_with_custom_event_id(EventId::new(robot as usize));
        }
    };
    wait(&tick, &answer)
}

/// The agent blocking on its tick listener itself.
fn wait_on_listener<S: Service>(tick: &Listener<S>, answer: &dyn Fn()) -> anyhow::Result<()> {
    loop {
        let mut woke = false;
        tick.timed_wait(|_| woke = true, Duration::from_secs(1))?;
        if woke {
            answer();
        }
    }
}

/// Today's agent loop: the tick listener attached to a WaitSet (epoll).
fn wait_on_waitset(tick: &Listener<ipc::Svc>, answer: &dyn Fn()) -> anyhow::Result<()> {
    let waitset = WaitSetBuilder::new().create::<ipc::Svc>()?;
    let guard = waitset.attach_notification(tick)?;
    waitset.wait_and_process(|id| {
        if id.has_event_from(&guard) {
            let _ = tick.try_wait(|_| {});
            answer();
        }
        CallbackProgression::Continue
    })?;
    Ok(())
}
