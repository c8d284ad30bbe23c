//! One agent's iceoryx2 ports. An agent opens only its own robot's services
//! (its sensor samples carry the poses of the neighbours it asks for) and
//! the swarm's tick, command-ready and motion: it cannot see the rest of
//! the swarm.

use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use swarm_msgs::ipc::{self, PortsError, Svc, port_error};
use swarm_msgs::{Assignment, Command, Motion, Names, Sensor};

/// What to do when a port cannot be created.
const HINT: &str =
    "Is another agent already running with this --id? Each robot takes exactly one agent";

/// Every port one agent owns.
pub struct Ports {
    pub robot: u32,
    pub names: Names,
    pub node: Node<Svc>,
    /// The robot's sensor samples: own pose, proximity, neighbours' poses.
    pub sensor: Subscriber<Svc, Sensor, ()>,
    /// The swarm's tick. Taken by the run loop (the WaitSet borrows it).
    pub tick: Option<Listener<Svc>>,
    pub command: Publisher<Svc, Command, ()>,
    pub command_ready: Notifier<Svc>,
    pub assignment: Subscriber<Svc, Assignment, ()>,
    /// Echo of the assignment held, for a coordinator that attaches later.
    pub held: Publisher<Svc, Assignment, ()>,
    /// The swarm-wide motion of the formed shape (docs/path.md).
    pub motion: Subscriber<Svc, Motion, ()>,
}

impl Ports {
    pub fn open(names: &Names, robot: u32, domain: Option<&str>) -> Result<Self, PortsError> {
        let node = ipc::create_member_node(&names.agent_node(robot), domain)?;
        let sensor = ipc::sensor(&node, names, robot)?
            .subscriber_builder()
            .create()
            .map_err(port_error("subscriber", names.sensor(robot), HINT))?;
        let tick = ipc::tick(&node, names)?
            .listener_builder()
            .create()
            .map_err(port_error("listener", names.tick(), HINT))?;
        let command = ipc::command(&node, names, robot)?
            .publisher_builder()
            .create()
            .map_err(port_error("publisher", names.command(robot), HINT))?;
        let command_ready = ipc::command_ready(&node, names)?
            .notifier_builder()
            .default_event_id(EventId::new(robot as usize))
            .create()
            .map_err(port_error("notifier", names.command_ready(), HINT))?;
        let assignment = ipc::assignment(&node, names, robot)?
            .subscriber_builder()
            .create()
            .map_err(port_error("subscriber", names.assignment(robot), HINT))?;
        let held = ipc::held(&node, names, robot)?
            .publisher_builder()
            .create()
            .map_err(port_error("publisher", names.held(robot), HINT))?;
        let motion = ipc::motion(&node, names)?
            .subscriber_builder()
            .create()
            .map_err(port_error("subscriber", names.motion(), HINT))?;
        Ok(Self {
            motion,
            held,
            robot,
            names: names.clone(),
            node,
            sensor,
            tick: Some(tick),
            command,
            command_ready,
            assignment,
        })
    }
}
