//! One agent's iceoryx2 ports. An agent opens only its own services and its
//! graph neighbours' pose services: it cannot see the rest of the swarm.

use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use swarm_msgs::ipc::{self, PortsError, Svc, port_error};
use swarm_msgs::{Assignment, Command, Motion, Names, Pose, Proximity};

/// What to do when a port cannot be created.
const HINT: &str =
    "Is another agent already running with this --id? Each robot takes exactly one agent";

/// A neighbour's pose subscription.
pub struct NeighbourPort {
    pub robot: u32,
    pub subscriber: Subscriber<Svc, Pose, ()>,
    /// The newest pose received from it.
    pub latest: Option<Pose>,
}

/// Every port one agent owns.
pub struct Ports {
    pub robot: u32,
    pub names: Names,
    pub node: Node<Svc>,
    pub own_pose: Subscriber<Svc, Pose, ()>,
    pub proximity: Subscriber<Svc, Proximity, ()>,
    /// Taken by the run loop (the WaitSet borrows it).
    pub tick: Option<Listener<Svc>>,
    pub command: Publisher<Svc, Command, ()>,
    pub command_ready: Notifier<Svc>,
    pub assignment: Subscriber<Svc, Assignment, ()>,
    /// Echo of the assignment held, for a coordinator that attaches later.
    pub held: Publisher<Svc, Assignment, ()>,
    pub neighbours: Vec<NeighbourPort>,
    /// The swarm-wide motion of the formed shape (docs/path.md).
    pub motion: Subscriber<Svc, Motion, ()>,
}

impl Ports {
    pub fn open(names: &Names, robot: u32, domain: Option<&str>) -> Result<Self, PortsError> {
        let node = ipc::create_member_node(&names.agent_node(robot), domain)?;
        let own_pose = ipc::pose(&node, names, robot)?
            .subscriber_builder()
            .create()
            .map_err(port_error("subscriber", names.pose(robot), HINT))?;
        let proximity = ipc::proximity(&node, names, robot)?
            .subscriber_builder()
            .create()
            .map_err(port_error("subscriber", names.proximity(robot), HINT))?;
        let tick = ipc::tick(&node, names, robot)?
            .listener_builder()
            .create()
            .map_err(port_error("listener", names.tick(robot), HINT))?;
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
            own_pose,
            proximity,
            tick: Some(tick),
            command,
            command_ready,
            assignment,
            neighbours: Vec::new(),
        })
    }

    /// Subscribes to exactly the poses of `robots` (the new neighbour set),
    /// keeping subscriptions that stay and dropping the others.
    pub fn set_neighbours(&mut self, robots: &[u32]) -> Result<(), PortsError> {
        let mut old = std::mem::take(&mut self.neighbours);
        for &r in robots {
            if let Some(pos) = old.iter().position(|n| n.robot == r) {
                self.neighbours.push(old.swap_remove(pos));
                continue;
            }
            let subscriber = ipc::pose(&self.node, &self.names, r)?
                .subscriber_builder()
                .create()
                .map_err(port_error("subscriber", self.names.pose(r), HINT))?;
            self.neighbours.push(NeighbourPort {
                robot: r,
                subscriber,
                latest: None,
            });
        }
        Ok(())
    }
}
