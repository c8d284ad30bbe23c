//! One agent's iceoryx2 ports. An agent opens only its own services and its
//! graph neighbours' pose services: it cannot see the rest of the swarm.

use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use swarm_msgs::ipc::{self, IpcError, PortError, Svc};
use swarm_msgs::{Assignment, Command, Names, Pose, Proximity};

/// Why an agent could not attach to the swarm.
#[derive(Debug, thiserror::Error)]
pub enum PortsError {
    #[error(transparent)]
    Ipc(#[from] IpcError),
    #[error(transparent)]
    Port(#[from] PortError),
}

fn port_err(port: &'static str, service: String) -> impl FnOnce(String) -> PortsError {
    move |detail| {
        PortsError::Port(PortError {
            port,
            service,
            detail,
            hint: "Is another agent already running with this --id? Each robot takes exactly one agent",
        })
    }
}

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
}

impl Ports {
    pub fn open(names: &Names, robot: u32, domain: Option<&str>) -> Result<Self, PortsError> {
        let node = ipc::create_member_node(&names.agent_node(robot), domain)?;
        let own_pose = ipc::pose(&node, names, robot)?
            .subscriber_builder()
            .create()
            .map_err(|e| port_err("subscriber", names.pose(robot))(format!("{e:?}")))?;
        let proximity = ipc::proximity(&node, names, robot)?
            .subscriber_builder()
            .create()
            .map_err(|e| port_err("subscriber", names.proximity(robot))(format!("{e:?}")))?;
        let tick = ipc::tick(&node, names, robot)?
            .listener_builder()
            .create()
            .map_err(|e| port_err("listener", names.tick(robot))(format!("{e:?}")))?;
        let command = ipc::command(&node, names, robot)?
            .publisher_builder()
            .create()
            .map_err(|e| port_err("publisher", names.command(robot))(format!("{e:?}")))?;
        let command_ready = ipc::command_ready(&node, names)?
            .notifier_builder()
            .default_event_id(EventId::new(robot as usize))
            .create()
            .map_err(|e| port_err("notifier", names.command_ready())(format!("{e:?}")))?;
        let assignment = ipc::assignment(&node, names, robot)?
            .subscriber_builder()
            .create()
            .map_err(|e| port_err("subscriber", names.assignment(robot))(format!("{e:?}")))?;
        let held = ipc::held(&node, names, robot)?
            .publisher_builder()
            .create()
            .map_err(|e| port_err("publisher", names.held(robot))(format!("{e:?}")))?;
        Ok(Self {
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
                .map_err(|e| port_err("subscriber", self.names.pose(r))(format!("{e:?}")))?;
            self.neighbours.push(NeighbourPort {
                robot: r,
                subscriber,
                latest: None,
            });
        }
        Ok(())
    }
}
