//! How every process opens its iceoryx2 node and services, in one place, so
//! that all of them agree on the settings (iceoryx2 treats an opener's
//! settings as minimum requirements on an existing service).
//!
//! The configuration is built in code rather than read from
//! `config/iceoryx2.toml`: a process started from any working directory gets
//! the same limits, and iceoryx2 prints no "no config file" warning.

use crate::limits::{
    MAX_ROBOTS, ROBOT_SERVICE_MAX_NODES, SENSOR_MAX_SUBSCRIBERS, TICK_MAX_LISTENERS,
};
use crate::names::Names;
use crate::{Assignment, Command, Pose, Sensor, SimControl, SimStatus};
use iceoryx2::config::Config;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::{event, publish_subscribe};
use std::time::Duration;

/// The iceoryx2 service flavour every process uses (inter-process).
pub type Svc = ipc::Service;
/// A publish-subscribe service of payload `P` (no user header).
pub type PubSub<P> = publish_subscribe::PortFactory<Svc, P, ()>;
/// The snapshot service: all poses, with the step's status as user header.
pub type SnapshotService = publish_subscribe::PortFactory<Svc, [Pose], SimStatus>;
/// An event service.
pub type Event = event::PortFactory<Svc>;

/// Why a node or a service could not be opened. Each variant says what the
/// user can do about it.
#[derive(Debug, thiserror::Error)]
pub enum IpcError {
    #[error(
        "cannot create the iceoryx2 node {name:?}: {detail}. Check that /dev/shm is writable and not full (df -h /dev/shm)"
    )]
    Node { name: String, detail: String },
    #[error(
        "cannot open the iceoryx2 service {service:?}: {detail}. If another swarm with the same --swarm name is running, pick another name"
    )]
    Service { service: String, detail: String },
    #[error("{0:?} is not a valid iceoryx2 name")]
    Name(String),
}

/// Why a port (publisher, subscriber, notifier, listener) could not be
/// created on an open service; `hint` tells the user what to do about it.
#[derive(Debug, thiserror::Error)]
#[error("cannot create the {port} port of {service}: {detail}. {hint}")]
pub struct PortError {
    pub port: &'static str,
    pub service: String,
    pub detail: String,
    pub hint: &'static str,
}

/// Why a process could not open its ports: its node or a service
/// ([`IpcError`]), or one port on an open service ([`PortError`]).
#[derive(Debug, thiserror::Error)]
pub enum PortsError {
    #[error(transparent)]
    Ipc(#[from] IpcError),
    #[error(transparent)]
    Port(#[from] PortError),
}

/// Turns the iceoryx2 error of creating one `port` (publisher, subscriber,
/// notifier, listener) of `service` into a [`PortsError`] that tells the
/// user what to do (`hint`, one per process kind):
/// `.create().map_err(port_error("subscriber", names.pose(k), HINT))?`.
pub fn port_error<E: core::fmt::Debug>(
    port: &'static str,
    service: String,
    hint: &'static str,
) -> impl FnOnce(E) -> PortsError {
    move |e| {
        PortsError::Port(PortError {
            port,
            service,
            detail: format!("{e:?}"),
            hint,
        })
    }
}

/// Connections a subscriber keeps to publishers that are gone while it
/// still holds samples from them. iceoryx2 allocates room for these on the
/// heap for every subscriber, beside one per possible publisher, and each
/// takes about 3.6 KiB: its default of 128 made every subscriber 460 KiB,
/// two thirds of an agent's private memory (ten subscribers) and most of
/// the sim's (one per robot). This product's subscribers hold at most the
/// 2 samples iceoryx2 lets them borrow (`subscriber_max_borrowed_samples`,
/// which the buffer must not be smaller than), and a publisher goes away
/// only when its process ends or a port is replaced, so a few suffice. A
/// local setting: processes with other values still connect.
const EXPIRED_CONNECTIONS: usize = 4;

/// The iceoryx2 configuration of this product, for one domain. A domain is
/// a separate iceoryx2 namespace on the host: its own file prefix (shared
/// memory under /dev/shm) and its own root directory ([`domain_root`]: node
/// and service records, event files), so two domains share no file at all,
/// as if they were two hosts. The default domain's root is [`ROOT`], not
/// iceoryx2's /tmp/iceoryx2/ (see there why).
pub fn config(domain: Option<&str>) -> Config {
    let mut cfg = Config::default();
    let event = &mut cfg.defaults.event;
    event.max_listeners = 16;
    event.max_notifiers = MAX_ROBOTS + 16;
    event.max_nodes = MAX_ROBOTS + 32;
    event.event_id_max_value = MAX_ROBOTS + 16;
    let ps = &mut cfg.defaults.publish_subscribe;
    ps.max_subscribers = SENSOR_MAX_SUBSCRIBERS;
    ps.max_nodes = ROBOT_SERVICE_MAX_NODES;
    ps.subscriber_expired_connection_buffer = EXPIRED_CONNECTIONS;
    if let Some(domain) = domain
        && let Ok(prefix) = FileName::new(domain_prefix(Some(domain)).as_bytes())
    {
        cfg.global.prefix = prefix;
    }
    let root = domain.map_or_else(|| ROOT.to_string(), domain_root);
    if let Ok(root) = Path::new(root.as_bytes()) {
        cfg.global.set_root_path(&root);
    }
    cfg
}

/// The iceoryx2 root directory of the default domain: node and service
/// records, port and service tags, event sockets.
///
/// In memory (tmpfs), not iceoryx2's default /tmp/iceoryx2/, which is on
/// the disk on most machines: iceoryx2 creates and fsyncs a few files there
/// for every service, port and node, and removes them when they close
/// (about 6,000 files for the sim of 500 robots, 20 per agent). Measured on
/// this project's 2-core VM under a build's load: 4.4 ms to create and
/// fsync a file on /tmp (ext4) and 3.4 ms to remove it, against 22 and 9 us
/// on /dev/shm. That made a 500-robot swarm take minutes to start and to
/// stop (docs/scale.md). Python agents set the same root
/// (python/sketchswarm/agent.py).
pub const ROOT: &str = "/dev/shm/sketchswarm/iox2/";

/// The iceoryx2 root directory of a named domain, beside [`ROOT`] in
/// memory. Short: an event socket's path (this, the domain's prefix and a
/// 36-character name) must fit in the 108 bytes of a unix socket address.
pub fn domain_root(domain: &str) -> String {
    format!("/dev/shm/sketchswarm/d/{domain}/")
}

/// The file prefix of a domain's shared memory under /dev/shm. A named
/// domain's prefix does not start with the default domain's `iox2_`, so no
/// file of one can be taken for the other's.
pub fn domain_prefix(domain: Option<&str>) -> String {
    match domain {
        Some(d) => format!("ioxd_{d}_"),
        None => "iox2_".to_string(),
    }
}

/// Removes every file of the named `domain`: its root directory
/// ([`domain_root`]) and its shared memory under /dev/shm (files starting
/// with [`domain_prefix`]). Only for when no process of the domain is left:
/// iceoryx2 reclaims a dead process's resources only when another node of
/// the same domain is created, and a domain made for one run gets none.
/// Returns how many entries were removed.
pub fn remove_domain(domain: &str) -> std::io::Result<usize> {
    let mut removed = 0;
    let root = domain_root(domain);
    if std::path::Path::new(&root).exists() {
        std::fs::remove_dir_all(&root)?;
        removed += 1;
    }
    let prefix = domain_prefix(Some(domain));
    for entry in std::fs::read_dir("/dev/shm")?.flatten() {
        if entry.file_name().to_string_lossy().starts_with(&prefix) {
            std::fs::remove_file(entry.path())?;
            removed += 1;
        }
    }
    Ok(removed)
}

/// Reclaims the resources of the dead nodes in `domain` whose name starts
/// with `prefix` (a killed agent's ports), so that a process started in its
/// place can take them again. Agents do not do this for others (see
/// [`create_member_node`]), so whoever restarts one calls this first.
/// Another process may be reclaiming the same node at the same moment (a
/// bridge, the coordinator), and then the node is not gone yet: looks
/// again until none is left or `within` has passed. Whether none is left.
/// Each look lists the domain's nodes: O(nodes), once per restart.
pub fn reclaim_dead_nodes(domain: Option<&str>, prefix: &str, within: Duration) -> bool {
    use iceoryx2::node::NodeView;
    let deadline = std::time::Instant::now() + within;
    loop {
        let mut left = 0;
        let _ = Node::<Svc>::list(&config(domain), |state| {
            if let NodeState::Dead(view) = state
                && view
                    .details()
                    .as_ref()
                    .is_some_and(|d| d.name().as_str().starts_with(prefix))
            {
                left += 1;
                let _ = view.try_remove_stale_resources();
            }
            CallbackProgression::Continue
        });
        if left == 0 {
            return true;
        }
        if std::time::Instant::now() >= deadline {
            return false;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Creates the node of one process. Logging from iceoryx2 itself is limited
/// to errors; the product logs through `tracing`. The node reclaims the
/// resources of dead nodes when it is created and when it is dropped
/// (iceoryx2's default), which is what the coordinator, the bridge and the
/// tools want.
pub fn create_node(name: &str, domain: Option<&str>) -> Result<Node<Svc>, IpcError> {
    build_node(name, domain, Cleanup::Always)
}

/// Creates the node of an agent without iceoryx2's clean-up of dead nodes
/// on creation and destruction: that clean-up lists every node and parses
/// each one's record, so with N agents starting together it costs O(N^2)
/// (seconds at N = 500). Nor when it opens a service: iceoryx2 then looks
/// at every node attached to the service to see whether it died, and a
/// swarm-wide service such as `cmd_ready` has all N agents attached: N
/// agents opening it cost O(N^2) again (each look is three file lookups;
/// at N = 500 the agents spent minutes at it). The coordinator does the
/// clean-up instead: when its node is created (before it starts the swarm)
/// and when it watches for dead agents (before it restarts one).
pub fn create_member_node(name: &str, domain: Option<&str>) -> Result<Node<Svc>, IpcError> {
    build_node(name, domain, Cleanup::Never)
}

/// Creates the sim's node: no clean-up on creation and destruction (as
/// [`create_member_node`]), but when it opens a service, so that a sim
/// started after one that crashed takes over its ports (one sim among the
/// nodes of each service: a single process's cost, not N's).
pub fn create_sim_node(name: &str, domain: Option<&str>) -> Result<Node<Svc>, IpcError> {
    build_node(name, domain, Cleanup::OnOpen)
}

/// When a node reclaims what dead nodes left.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Cleanup {
    /// On creation, on destruction and on opening a service (iceoryx2's
    /// default).
    Always,
    /// Only on opening a service.
    OnOpen,
    Never,
}

/// A shared-memory file iceoryx2 is still creating has only its owner's
/// write permission (iceoryx2-cal's `INIT_PERMISSIONS`) until its creator
/// has initialised it; creation gives up after `creation_timeout` (1 s).
/// One still write-only this long after its last change was left by a
/// creator that died in between.
const ABANDONED_AFTER: Duration = Duration::from_secs(10);

/// Removes the shared-memory files of `domain` that a process killed while
/// creating them left half made ([`ABANDONED_AFTER`]); returns how many.
///
/// Written by hand because iceoryx2 (0.10) does not: its clean-up of a
/// dead node opens each of the node's connections to detach the dead
/// port, and it waits for a half-made one to be initialised, which never
/// happens. Every later coordinator then hangs while creating its node,
/// before it starts anything (seen after a test SIGKILLed a swarm: the
/// next runs on the machine hung until the file was removed).
pub fn remove_abandoned_shm(domain: Option<&str>) -> usize {
    use std::os::unix::fs::PermissionsExt;
    let prefix = domain_prefix(domain);
    let Ok(entries) = std::fs::read_dir("/dev/shm") else {
        return 0;
    };
    let mut removed = 0;
    for entry in entries.flatten() {
        if !entry.file_name().to_string_lossy().starts_with(&prefix) {
            continue;
        }
        let Ok(meta) = entry.metadata() else {
            continue;
        };
        let write_only = meta.permissions().mode() & 0o777 == 0o200;
        let old = meta
            .modified()
            .ok()
            .and_then(|t| t.elapsed().ok())
            .is_some_and(|age| age >= ABANDONED_AFTER);
        if meta.is_file() && write_only && old && std::fs::remove_file(entry.path()).is_ok() {
            eprintln!(
                "removed {}: a shared-memory file a killed process left half made",
                entry.path().display()
            );
            removed += 1;
        }
    }
    removed
}

fn build_node(name: &str, domain: Option<&str>, cleanup: Cleanup) -> Result<Node<Svc>, IpcError> {
    set_log_level(LogLevel::Error);
    if cleanup != Cleanup::Never {
        // Before iceoryx2's own clean-up, which would wait on them.
        remove_abandoned_shm(domain);
    }
    let node_name = NodeName::new(name).map_err(|_| IpcError::Name(name.to_string()))?;
    let mut cfg = config(domain);
    let always = cleanup == Cleanup::Always;
    cfg.global.node.cleanup_dead_nodes_on_creation = always;
    cfg.global.node.cleanup_dead_nodes_on_destruction = always;
    cfg.global.service.cleanup_dead_nodes_on_open = cleanup != Cleanup::Never;
    NodeBuilder::new()
        .name(&node_name)
        .config(&cfg)
        // The processes handle SIGINT/SIGTERM themselves (signal-hook).
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<Svc>()
        .map_err(|e| IpcError::Node {
            name: name.to_string(),
            detail: format!("{e:?}"),
        })
}

fn service_name(name: &str) -> Result<ServiceName, IpcError> {
    ServiceName::new(name).map_err(|_| IpcError::Name(name.to_string()))
}

fn service_error(service: &str) -> impl FnOnce(String) -> IpcError + '_ {
    move |detail| IpcError::Service {
        service: service.to_string(),
        detail,
    }
}

/// The settings that differ between the per-robot publish-subscribe
/// services.
struct Qos {
    publishers: usize,
    subscribers: usize,
    nodes: usize,
    history: usize,
    buffer: usize,
}

/// A per-robot service with one writer, read by the robot's own agent (and
/// a few observers: a restarted agent's new port, tools); history 1 so a
/// late reader gets the newest sample at once.
const NEWEST_FOR_ONE: Qos = Qos {
    publishers: 1,
    subscribers: 4,
    nodes: 8,
    history: 1,
    buffer: 2,
};

/// Opens (or creates) a publish-subscribe service of a fixed-size payload
/// with `qos`; safe overflow always on (the newest sample wins).
fn pubsub<T: core::fmt::Debug + ZeroCopySend + 'static>(
    node: &Node<Svc>,
    name: &str,
    qos: Qos,
) -> Result<PubSub<T>, IpcError> {
    node.service_builder(&service_name(name)?)
        .publish_subscribe::<T>()
        .max_publishers(qos.publishers)
        .max_subscribers(qos.subscribers)
        .max_nodes(qos.nodes)
        .history_size(qos.history)
        .subscriber_max_buffer_size(qos.buffer)
        .enable_safe_overflow(true)
        .open_or_create()
        .map_err(|e| service_error(name)(format!("{e:?}")))
}

/// One robot's sensor sample (sim -> the robot's agent only): its own
/// pose, proximity reading and the neighbour poses it asked for. History 1
/// so a late or restarted agent sees the last sample at once.
pub fn sensor(node: &Node<Svc>, names: &Names, robot: u32) -> Result<PubSub<Sensor>, IpcError> {
    pubsub::<Sensor>(
        node,
        &names.sensor(robot),
        Qos {
            publishers: 1,
            subscribers: SENSOR_MAX_SUBSCRIBERS,
            nodes: ROBOT_SERVICE_MAX_NODES,
            history: 1,
            buffer: 2,
        },
    )
}

/// One robot's command (the robot's agent -> sim). One publisher: a second
/// process claiming to drive the same robot is refused.
pub fn command(node: &Node<Svc>, names: &Names, robot: u32) -> Result<PubSub<Command>, IpcError> {
    pubsub::<Command>(
        node,
        &names.command(robot),
        Qos {
            publishers: 1,
            subscribers: 4,
            nodes: 8,
            history: 0,
            buffer: 4,
        },
    )
}

/// One robot's assignment (coordinator -> the robot). One publisher: only
/// the coordinator; history 1 so a restarted agent gets it at once.
pub fn assignment(
    node: &Node<Svc>,
    names: &Names,
    robot: u32,
) -> Result<PubSub<Assignment>, IpcError> {
    pubsub::<Assignment>(node, &names.assignment(robot), NEWEST_FOR_ONE)
}

/// Snapshots a slow coordinator may fall behind before it loses one (it
/// evaluates every step, so that lockstep runs are reproducible).
pub const SNAPSHOT_BUFFER: usize = 256;

/// How many steps a lockstep sim may run ahead of the newest step the
/// coordinator took off its snapshot queue ([`taken`]): half of
/// [`SNAPSHOT_BUFFER`], so a coordinator slowed down (a recording on a busy
/// disk) never has a step pushed out of its queue unread.
pub const SUPERVISOR_LAG: u64 = (SNAPSHOT_BUFFER / 2) as u64;

/// The newest step the coordinator took off its snapshot queue
/// (coordinator -> sim), sent each time it drains the queue. One
/// publisher, history 1, the newest wins.
pub fn taken(node: &Node<Svc>, names: &Names) -> Result<PubSub<u64>, IpcError> {
    pubsub::<u64>(node, &names.taken(), NEWEST_FOR_ONE)
}

/// The assignment robot K holds, echoed by its agent (agent -> a later
/// coordinator). One publisher, history 1.
pub fn held(node: &Node<Svc>, names: &Names, robot: u32) -> Result<PubSub<Assignment>, IpcError> {
    pubsub::<Assignment>(node, &names.held(robot), NEWEST_FOR_ONE)
}

/// The whole swarm once per step (sim -> coordinator).
pub fn snapshot(node: &Node<Svc>, names: &Names) -> Result<SnapshotService, IpcError> {
    slice_pubsub::<Pose, SimStatus>(node, &names.snapshot(), 8, 16, SNAPSHOT_BUFFER)
}

/// Opens (or creates) a publish-subscribe service of slices of `T` with a
/// user header `H`: one publisher, history 1, safe overflow.
fn slice_pubsub<T, H>(
    node: &Node<Svc>,
    name: &str,
    subscribers: usize,
    nodes: usize,
    buffer: usize,
) -> Result<publish_subscribe::PortFactory<Svc, [T], H>, IpcError>
where
    T: core::fmt::Debug + ZeroCopySend + 'static,
    H: core::fmt::Debug + ZeroCopySend + 'static,
{
    node.service_builder(&service_name(name)?)
        .publish_subscribe::<[T]>()
        .user_header::<H>()
        .max_publishers(1)
        .max_subscribers(subscribers)
        .max_nodes(nodes)
        .history_size(1)
        .subscriber_max_buffer_size(buffer)
        .enable_safe_overflow(true)
        .open_or_create()
        .map_err(|e| service_error(name)(format!("{e:?}")))
}

/// Run / pause / shut down (coordinator -> sim).
pub fn sim_control(node: &Node<Svc>, names: &Names) -> Result<PubSub<SimControl>, IpcError> {
    pubsub::<SimControl>(
        node,
        &names.sim_control(),
        Qos {
            publishers: 1,
            subscribers: 4,
            nodes: 8,
            history: 1,
            buffer: 4,
        },
    )
}

/// The plan in force as a postcard record (coordinator -> a later one).
pub fn plan(node: &Node<Svc>, names: &Names) -> Result<PubSub<[u8]>, IpcError> {
    slice_pubsub::<u8, ()>(node, &names.plan(), 4, 8, 2)
}

/// A motion of the formed shape (coordinator -> every agent): one
/// publisher, every agent subscribed from its start, history 1, the newest
/// sample wins (`crate::motion`).
pub fn motion(node: &Node<Svc>, names: &Names) -> Result<PubSub<crate::Motion>, IpcError> {
    use crate::limits::MOTION_MAX_SUBSCRIBERS;
    pubsub::<crate::Motion>(
        node,
        &names.motion(),
        Qos {
            publishers: 1,
            subscribers: MOTION_MAX_SUBSCRIBERS,
            nodes: MOTION_MAX_SUBSCRIBERS + 8,
            history: 1,
            buffer: 1,
        },
    )
}

fn event_service(
    node: &Node<Svc>,
    name: &str,
    notifiers: usize,
    listeners: usize,
) -> Result<Event, IpcError> {
    node.service_builder(&service_name(name)?)
        .event()
        .max_notifiers(notifiers)
        .max_listeners(listeners)
        .max_nodes(notifiers + listeners + 8)
        .event_id_max_value(MAX_ROBOTS + 16)
        .open_or_create()
        .map_err(|e| service_error(name)(format!("{e:?}")))
}

/// Sim -> every agent: "a new step's sensor samples are out". One event
/// for the swarm: the sim notifies once per step (iceoryx2 wakes each
/// listener), and holds no service per robot for it.
pub fn tick(node: &Node<Svc>, names: &Names) -> Result<Event, IpcError> {
    event_service(node, &names.tick(), 4, TICK_MAX_LISTENERS)
}

/// Agents -> sim: "my command is out" (event id = robot id).
pub fn command_ready(node: &Node<Svc>, names: &Names) -> Result<Event, IpcError> {
    event_service(node, &names.command_ready(), MAX_ROBOTS + 16, 8)
}

/// Sim -> coordinator: "a snapshot is out".
pub fn stepped(node: &Node<Svc>, names: &Names) -> Result<Event, IpcError> {
    event_service(node, &names.stepped(), 4, 8)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_old_write_only_files_of_the_domain_are_removed_as_abandoned() {
        use std::os::unix::fs::PermissionsExt;
        let domain = format!("abandoned{}", std::process::id());
        let prefix = domain_prefix(Some(&domain));
        let make = |name: &str, mode: u32, age_s: u64| {
            let path = std::path::PathBuf::from(format!("/dev/shm/{prefix}{name}"));
            let f = std::fs::File::create(&path).unwrap();
            f.set_modified(std::time::SystemTime::now() - Duration::from_secs(age_s))
                .unwrap();
            std::fs::set_permissions(&path, std::fs::Permissions::from_mode(mode)).unwrap();
            path
        };
        let abandoned = make("half.connection", 0o200, 60);
        let fresh = make("creating.connection", 0o200, 0);
        let made = make("made.connection", 0o600, 60);
        assert_eq!(remove_abandoned_shm(Some(&domain)), 1);
        assert!(!abandoned.exists(), "the old half-made file is removed");
        assert!(fresh.exists(), "one being made now is kept");
        assert!(made.exists(), "a finished one is kept");
        assert_eq!(remove_domain(&domain).unwrap(), 2);
    }
}
