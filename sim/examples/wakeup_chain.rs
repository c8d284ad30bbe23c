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
//! What one step carries can be varied too, to see what fewer ports per
//! robot would save before the protocol changes:
//!
//! - `--payload pose|separate|sensor`: `pose` is the bare chain (one pose
//!   per agent); `separate` is today's protocol, a pose and a proximity
//!   reading on two services, both read by the agent; `sensor` is one
//!   per-robot sample holding both (own pose + proximity + step).
//! - `--neighbours K`: each agent also reads K other robots' poses (their
//!   sensor samples with `--payload sensor`), as an agent reads its graph
//!   neighbours'.
//! - `--tick robot|swarm`: one tick event per robot (today) or one event
//!   for the whole swarm that every agent listens to (one notify per step).
//! - `--order forward|reverse`: the order in which the sim publishes and
//!   wakes the agents.
//!
//! Run: `cargo run --release -p sim --example wakeup_chain -- [ROUNDS]
//! [--agents K] [--mechanism waitset|listener|semaphore] [--payload P]
//! [--neighbours K] [--tick robot|swarm] [--order forward|reverse]`
//! Prints: `wakeup_chain: mechanism=M agents=K payload=P neighbours=K
//! tick=T order=O rounds=R p50_us=A mean_us=B p99_us=C sim_fds=F` (times
//! per round: the data out and one command back per agent; `sim_fds` is
//! the sim side's open file descriptors once every agent answered).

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
use swarm_msgs::{Command, Names, Pose, Proximity};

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

/// What the sim publishes per robot and step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Payload {
    /// One pose.
    Pose,
    /// A pose and a proximity reading, on two services (today's protocol).
    Separate,
    /// One sample holding both.
    Sensor,
}

impl Payload {
    fn parse(s: &str) -> anyhow::Result<Self> {
        match s {
            "pose" => Ok(Self::Pose),
            "separate" => Ok(Self::Separate),
            "sensor" => Ok(Self::Sensor),
            _ => anyhow::bail!("--payload is pose, separate or sensor, not {s:?}"),
        }
    }

    fn name(self) -> &'static str {
        match self {
            Self::Pose => "pose",
            Self::Separate => "separate",
            Self::Sensor => "sensor",
        }
    }
}

/// One robot's sensor sample: its pose and proximity reading in one.
#[derive(Debug, Clone, Copy, Default, ZeroCopySend)]
#[type_name("wakeup_chain::Sensor")]
#[repr(C)]
struct Sensor {
    pose: Pose,
    proximity: Proximity,
}

/// The settings of one measurement (handed to each agent process too).
#[derive(Debug, Clone, Copy)]
struct Options {
    mechanism: Mechanism,
    payload: Payload,
    neighbours: u32,
    /// One tick event for the whole swarm instead of one per robot.
    swarm_tick: bool,
    reverse: bool,
    agents: u32,
}

impl Options {
    fn args(&self) -> Vec<String> {
        vec![
            self.mechanism.name().into(),
            self.payload.name().into(),
            self.neighbours.to_string(),
            self.swarm_tick.to_string(),
            self.agents.to_string(),
        ]
    }

    fn from_args(a: &[String]) -> anyhow::Result<Self> {
        Ok(Self {
            mechanism: Mechanism::parse(&a[0])?,
            payload: Payload::parse(&a[1])?,
            neighbours: a[2].parse()?,
            swarm_tick: a[3].parse()?,
            reverse: false,
            agents: a[4].parse()?,
        })
    }

    /// The robots agent `robot` reads besides itself.
    fn neighbours_of(&self, robot: u32) -> impl Iterator<Item = u32> + '_ {
        (1..=self.neighbours.min(self.agents.saturating_sub(1)))
            .map(move |d| (robot + d) % self.agents)
    }
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    if args.get(1).map(String::as_str) == Some("--agent") {
        let o = Options::from_args(&args[4..])?;
        let robot: u32 = args[3].parse()?;
        return match o.mechanism {
            Mechanism::Semaphore => agent::<SemaphoreIpc>(&args[2], robot, o, wait_on_listener),
            Mechanism::Listener => agent::<ipc::Svc>(&args[2], robot, o, wait_on_listener),
            Mechanism::WaitSet => agent::<ipc::Svc>(&args[2], robot, o, wait_on_waitset),
        };
    }
    let mut rounds = 20_000usize;
    let mut o = Options {
        mechanism: Mechanism::WaitSet,
        payload: Payload::Pose,
        neighbours: 0,
        swarm_tick: false,
        reverse: false,
        agents: 1,
    };
    let mut rest = args.iter().skip(1);
    while let Some(a) = rest.next() {
        let mut value = || rest.next().map_or("", |s| s.as_str());
        match a.as_str() {
            "--agents" => o.agents = value().parse()?,
            "--mechanism" => o.mechanism = Mechanism::parse(value())?,
            "--payload" => o.payload = Payload::parse(value())?,
            "--neighbours" => o.neighbours = value().parse()?,
            "--tick" => {
                o.swarm_tick = match value() {
                    "robot" => false,
                    "swarm" => true,
                    s => anyhow::bail!("--tick is robot or swarm, not {s:?}"),
                }
            }
            "--order" => {
                o.reverse = match value() {
                    "forward" => false,
                    "reverse" => true,
                    s => anyhow::bail!("--order is forward or reverse, not {s:?}"),
                }
            }
            n => rounds = n.parse()?,
        }
    }
    let (times, fds) = match o.mechanism {
        Mechanism::Semaphore => sim_side::<SemaphoreIpc>(rounds, o)?,
        _ => sim_side::<ipc::Svc>(rounds, o)?,
    };
    let at = |p: f64| times[((times.len() - 1) as f64 * p) as usize] as f64 / 1000.0;
    let mean = times.iter().sum::<u64>() as f64 / times.len() as f64 / 1000.0;
    println!(
        "wakeup_chain: mechanism={} agents={} payload={} neighbours={} tick={} order={} rounds={rounds} p50_us={:.1} mean_us={mean:.1} p99_us={:.1} sim_fds={fds}",
        o.mechanism.name(),
        o.agents,
        o.payload.name(),
        o.neighbours,
        if o.swarm_tick { "swarm" } else { "robot" },
        if o.reverse { "reverse" } else { "forward" },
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

type PubSub<S, T> = iceoryx2::service::port_factory::publish_subscribe::PortFactory<S, T, ()>;

/// A per-robot service of `T` named `name` (history 1, the newest wins).
fn robot_service<S: Service, T: Debug + ZeroCopySend + 'static>(
    node: &Node<S>,
    name: &str,
    history: usize,
) -> anyhow::Result<PubSub<S, T>> {
    Ok(node
        .service_builder(&name.try_into()?)
        .publish_subscribe::<T>()
        .max_subscribers(24)
        .max_nodes(28)
        .history_size(history)
        .subscriber_max_buffer_size(2)
        .enable_safe_overflow(true)
        .open_or_create()?)
}

/// The chain's own services, named beside the product's: `sensor` and
/// the swarm-wide `tick` as the product has them (with the chain's own
/// payloads), `pose`, `proximity` and a per-robot `tick` as the product
/// had them before (docs/scale.md section 6).
fn sensor_name(names: &Names, robot: u32) -> String {
    format!("{}-chain", names.sensor(robot))
}

fn swarm_tick_name(names: &Names) -> String {
    format!("{}-chain", names.tick())
}

fn pose_name(names: &Names, robot: u32) -> String {
    names.sensor(robot).replace("/sensor", "/pose")
}

fn proximity_name(names: &Names, robot: u32) -> String {
    names.sensor(robot).replace("/sensor", "/proximity")
}

fn robot_tick_name(names: &Names, robot: u32) -> String {
    names.sensor(robot).replace("/sensor", "/tick")
}

fn event_service<S: Service>(
    node: &Node<S>,
    name: &str,
    notifiers: usize,
    listeners: usize,
) -> anyhow::Result<iceoryx2::service::port_factory::event::PortFactory<S>> {
    Ok(node
        .service_builder(&name.try_into()?)
        .event()
        .max_notifiers(notifiers)
        .max_listeners(listeners)
        .max_nodes(notifiers + listeners + 4)
        .event_id_max_value(notifiers.max(4))
        .open_or_create()?)
}

/// What the sim side sends to one robot each round.
struct RobotOut<S: Service> {
    pose: Option<iceoryx2::port::publisher::Publisher<S, Pose, ()>>,
    proximity: Option<iceoryx2::port::publisher::Publisher<S, Proximity, ()>>,
    sensor: Option<iceoryx2::port::publisher::Publisher<S, Sensor, ()>>,
    tick: Option<iceoryx2::port::notifier::Notifier<S>>,
}

/// The sim side: `rounds` lockstep rounds over `o.agents` agent processes;
/// the time of each round in nanoseconds (the first 100 left out), and the
/// sim side's open file descriptors.
fn sim_side<S: Service>(rounds: usize, o: Options) -> anyhow::Result<(Vec<u64>, usize)> {
    let swarm = format!("wakeup{}", std::process::id());
    let names = Names::new(&swarm)?;
    let node = node::<S>(&names.sim_node())?;
    let mut out = Vec::new();
    let mut commands = Vec::new();
    for k in 0..o.agents {
        let sensor = o.payload == Payload::Sensor;
        out.push(RobotOut {
            pose: match sensor {
                true => None,
                false => Some(
                    robot_service::<S, Pose>(&node, &pose_name(&names, k), 1)?
                        .publisher_builder()
                        .create()?,
                ),
            },
            proximity: match o.payload {
                Payload::Separate => Some(
                    robot_service::<S, Proximity>(&node, &proximity_name(&names, k), 1)?
                        .publisher_builder()
                        .create()?,
                ),
                _ => None,
            },
            sensor: match sensor {
                true => Some(
                    robot_service::<S, Sensor>(&node, &sensor_name(&names, k), 1)?
                        .publisher_builder()
                        .create()?,
                ),
                false => None,
            },
            tick: match o.swarm_tick {
                true => None,
                false => Some(
                    event_service(&node, &robot_tick_name(&names, k), 4, 4)?
                        .notifier_builder()
                        .create()?,
                ),
            },
        });
        commands.push(
            node.service_builder(&names.command(k).as_str().try_into()?)
                .publish_subscribe::<Command>()
                .history_size(0)
                .subscriber_max_buffer_size(4)
                .open_or_create()?
                .subscriber_builder()
                .create()?,
        );
    }
    let swarm_tick = match o.swarm_tick {
        true => Some(
            event_service(&node, &swarm_tick_name(&names), 4, o.agents as usize + 4)?
                .notifier_builder()
                .create()?,
        ),
        false => None,
    };
    let ready = event_service(&node, &names.command_ready(), o.agents as usize + 16, 4)?
        .listener_builder()
        .create()?;
    let mut children: Vec<std::process::Child> = (0..o.agents)
        .map(|k| {
            std::process::Command::new(std::env::current_exe()?)
                .args(["--agent", &swarm, &k.to_string()])
                .args(o.args())
                .spawn()
        })
        .collect::<Result<_, _>>()?;

    let mut order: Vec<usize> = (0..o.agents as usize).collect();
    if o.reverse {
        order.reverse();
    }
    let mut times = Vec::with_capacity(rounds);
    let mut step = 0u64;
    let started = Instant::now();
    let mut answered = vec![false; o.agents as usize];
    let mut fds = 0;
    while times.len() < rounds {
        step += 1;
        let t0 = Instant::now();
        for &k in &order {
            let pose = Pose {
                step,
                robot: k as u32,
                ..Pose::default()
            };
            let r = &out[k];
            if let Some(p) = &r.pose {
                p.send_copy(pose)?;
            }
            if let Some(p) = &r.proximity {
                p.send_copy(Proximity {
                    step,
                    robot: k as u32,
                    ..Proximity::default()
                })?;
            }
            if let Some(p) = &r.sensor {
                p.send_copy(Sensor {
                    pose,
                    proximity: Proximity {
                        step,
                        robot: k as u32,
                        ..Proximity::default()
                    },
                })?;
            }
        }
        match &swarm_tick {
            Some(t) => {
                t.notify()?;
            }
            None => {
                for &k in &order {
                    if let Some(t) = &out[k].tick {
                        t.notify()?;
                    }
                }
            }
        }
        answered.iter_mut().for_each(|a| *a = false);
        let mut missing = o.agents as usize;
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
            if times.is_empty() {
                fds = std::fs::read_dir("/proc/self/fd").map_or(0, |d| d.count());
            }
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
    Ok((times, fds))
}

/// How an agent sleeps until its tick and answers (`answer`) each one.
type WaitLoop<S> = fn(&Listener<S>, &dyn Fn()) -> anyhow::Result<()>;

/// Newest sample of `sub`, if any came.
fn newest<S: Service, T: Debug + ZeroCopySend + Copy>(
    sub: &iceoryx2::port::subscriber::Subscriber<S, T, ()>,
) -> Option<T> {
    let mut last = None;
    while let Ok(Some(sample)) = sub.receive() {
        last = Some(*sample);
    }
    last
}

/// One agent: wakes on its tick (`wait`: through a WaitSet, as
/// `agent/src/runner.rs` does, or on the listener itself), reads what
/// `o.payload` says (and its neighbours'), answers the newest pose's step.
fn agent<S: Service>(swarm: &str, robot: u32, o: Options, wait: WaitLoop<S>) -> anyhow::Result<()> {
    let names = Names::new(swarm)?;
    let node = node::<S>(&names.agent_node(robot))?;
    let sensor = o.payload == Payload::Sensor;
    let (mut poses, mut sensors) = (Vec::new(), Vec::new());
    for r in std::iter::once(robot).chain(o.neighbours_of(robot)) {
        if sensor {
            sensors.push(
                robot_service::<S, Sensor>(&node, &sensor_name(&names, r), 1)?
                    .subscriber_builder()
                    .create()?,
            );
        } else {
            poses.push(
                robot_service::<S, Pose>(&node, &pose_name(&names, r), 1)?
                    .subscriber_builder()
                    .create()?,
            );
        }
    }
    let proximity = match o.payload {
        Payload::Separate => Some(
            robot_service::<S, Proximity>(&node, &proximity_name(&names, robot), 1)?
                .subscriber_builder()
                .create()?,
        ),
        _ => None,
    };
    let tick = match o.swarm_tick {
        true => event_service(&node, &swarm_tick_name(&names), 4, o.agents as usize + 4)?,
        false => event_service(&node, &robot_tick_name(&names, robot), 4, 4)?,
    }
    .listener_builder()
    .create()?;
    let cmd = node
        .service_builder(&names.command(robot).as_str().try_into()?)
        .publish_subscribe::<Command>()
        .history_size(0)
        .subscriber_max_buffer_size(4)
        .open_or_create()?
        .publisher_builder()
        .create()?;
    let ready = event_service(&node, &names.command_ready(), o.agents as usize + 16, 4)?
        .notifier_builder()
        .create()?;
    let answer = || {
        let own = match sensor {
            true => {
                let own = newest(&sensors[0]).map(|s| s.pose);
                for n in &sensors[1..] {
                    std::hint::black_box(newest(n));
                }
                own
            }
            false => {
                let own = newest(&poses[0]);
                for n in &poses[1..] {
                    std::hint::black_box(newest(n));
                }
                own
            }
        };
        if let Some(p) = &proximity {
            std::hint::black_box(newest(p));
        }
        if let Some(own) = own {
            let _ = cmd.send_copy(Command {
                step: own.step,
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
