//! The simulator's iceoryx2 ports: per robot a sensor publisher and a
//! command subscriber; for the swarm the tick notifier, the command-ready
//! listener, the snapshot publisher, the stepped notifier and the control
//! and taken-step subscribers.

use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use swarm_msgs::ipc::{self, PortsError, Svc, port_error};
use swarm_msgs::{Command, Names, Pose, Sensor, SimControl, SimStatus};

/// What to do when a port cannot be created.
const HINT: &str =
    "Is another sim already running for this swarm? Stop it, or pick another --swarm name";

/// Every port the simulator owns.
pub struct Ports {
    pub node: Node<Svc>,
    pub sensors: Vec<Publisher<Svc, Sensor, ()>>,
    /// The swarm's one tick: notified once per step.
    pub tick: Notifier<Svc>,
    pub commands: Vec<Subscriber<Svc, Command, ()>>,
    pub command_ready: Listener<Svc>,
    pub snapshot: Publisher<Svc, [Pose], SimStatus>,
    pub stepped: Notifier<Svc>,
    pub control: Subscriber<Svc, SimControl, ()>,
    /// The newest step the coordinator took off its snapshot queue.
    pub taken: Subscriber<Svc, u64, ()>,
}

impl Ports {
    /// Opens (or creates) every service of `robots` robots under `names`.
    pub fn open(names: &Names, robots: usize, domain: Option<&str>) -> Result<Self, PortsError> {
        let node = ipc::create_sim_node(&names.sim_node(), domain)?;
        let mut sensors = Vec::with_capacity(robots);
        let mut commands = Vec::with_capacity(robots);
        for k in 0..robots as u32 {
            let s = ipc::sensor(&node, names, k)?;
            sensors.push(s.publisher_builder().create().map_err(port_error(
                "publisher",
                names.sensor(k),
                HINT,
            ))?);
            let s = ipc::command(&node, names, k)?;
            commands.push(s.subscriber_builder().create().map_err(port_error(
                "subscriber",
                names.command(k),
                HINT,
            ))?);
        }
        let tick = ipc::tick(&node, names)?
            .notifier_builder()
            .create()
            .map_err(port_error("notifier", names.tick(), HINT))?;
        let command_ready = ipc::command_ready(&node, names)?
            .listener_builder()
            .create()
            .map_err(port_error("listener", names.command_ready(), HINT))?;
        let snapshot = ipc::snapshot(&node, names)?
            .publisher_builder()
            .initial_max_slice_len(robots.max(1))
            .create()
            .map_err(port_error("publisher", names.snapshot(), HINT))?;
        let stepped = ipc::stepped(&node, names)?
            .notifier_builder()
            .create()
            .map_err(port_error("notifier", names.stepped(), HINT))?;
        let control = ipc::sim_control(&node, names)?
            .subscriber_builder()
            .create()
            .map_err(port_error("subscriber", names.sim_control(), HINT))?;
        let taken = ipc::taken(&node, names)?
            .subscriber_builder()
            .create()
            .map_err(port_error("subscriber", names.taken(), HINT))?;
        Ok(Self {
            node,
            sensors,
            tick,
            commands,
            command_ready,
            snapshot,
            stepped,
            control,
            taken,
        })
    }
}
