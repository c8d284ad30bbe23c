//! One service of a running swarm, read from outside it: what `coordinator
//! echo` prints and `coordinator hz` times. The service is opened, never
//! created (a typo must not leave a new service behind), and the tool's
//! node is an observer: not an agent, the sim, the coordinator or a
//! `-tool-` node, so it neither counts as a robot nor keeps an orphaned sim
//! alive.

use iceoryx2::port::listener::Listener;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use serde::Serialize;
use serde_json::Value;
use std::time::Duration;
use swarm_msgs::ipc::{Svc, create_node};
use swarm_msgs::{Assignment, Command, Names, Pose, Proximity};

/// The services a tool can read, as typed after `--swarm S`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Topic {
    /// `robot/K/pose`: the sim's measurement of robot K.
    Pose(u32),
    /// `robot/K/cmd`: agent K's wheel command.
    Command(u32),
    /// `robot/K/assignment`: the coordinator's assignment to robot K.
    Assignment(u32),
    /// `robot/K/held`: the assignment agent K holds.
    Held(u32),
    /// `robot/K/proximity`: what robot K's proximity sensor reads.
    Proximity(u32),
    /// `robot/K/tick`: the sim's wake-up of agent K (an event).
    Tick(u32),
    /// `sim/stepped`: the sim finished a step (an event).
    Stepped,
}

/// The topics as the help and the errors list them.
pub const TOPICS: &str = "robot/K/pose, robot/K/cmd, robot/K/assignment, robot/K/held, robot/K/proximity, robot/K/tick, sim/stepped";

/// Why a topic could not be read.
#[derive(Debug, thiserror::Error)]
pub enum TopicError {
    #[error("unknown topic {0:?}: give one of {TOPICS} (K a robot id)")]
    Unknown(String),
    #[error(
        "swarm {swarm:?} has no service {topic}: `coordinator list` shows the running swarms, `coordinator inspect --swarm {swarm}` their services"
    )]
    Absent { swarm: String, topic: String },
    #[error("cannot read {topic}: {detail}")]
    Port { topic: String, detail: String },
    #[error(transparent)]
    Ipc(#[from] swarm_msgs::ipc::IpcError),
}

impl std::str::FromStr for Topic {
    type Err = TopicError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let unknown = || TopicError::Unknown(s.to_string());
        let parts: Vec<&str> = s.trim().trim_matches('/').split('/').collect();
        match parts.as_slice() {
            ["sim", "stepped"] => Ok(Topic::Stepped),
            ["robot", k, what] => {
                let k: u32 = k.parse().map_err(|_| unknown())?;
                match *what {
                    "pose" => Ok(Topic::Pose(k)),
                    "cmd" => Ok(Topic::Command(k)),
                    "assignment" => Ok(Topic::Assignment(k)),
                    "held" => Ok(Topic::Held(k)),
                    "proximity" => Ok(Topic::Proximity(k)),
                    "tick" => Ok(Topic::Tick(k)),
                    _ => Err(unknown()),
                }
            }
            _ => Err(unknown()),
        }
    }
}

impl Topic {
    /// The full iceoryx2 service name in swarm `names`.
    pub fn service(self, names: &Names) -> String {
        match self {
            Topic::Pose(k) => names.pose(k),
            Topic::Command(k) => names.command(k),
            Topic::Assignment(k) => names.assignment(k),
            Topic::Held(k) => names.held(k),
            Topic::Proximity(k) => names.proximity(k),
            Topic::Tick(k) => names.tick(k),
            Topic::Stepped => names.stepped(),
        }
    }
}

/// A port reading one topic.
enum Port {
    Pose(Subscriber<Svc, Pose, ()>),
    Command(Subscriber<Svc, Command, ()>),
    Assignment(Subscriber<Svc, Assignment, ()>),
    Proximity(Subscriber<Svc, Proximity, ()>),
    Event(Box<Listener<Svc>>),
}

/// A topic of a running swarm, opened for reading.
pub struct TopicReader {
    // The port before the node: dropped first.
    port: Port,
    _node: Node<Svc>,
    topic: String,
}

impl TopicReader {
    /// Opens `topic` of swarm `names`; the service must exist.
    pub fn open(names: &Names, topic: Topic, label: &str) -> Result<Self, TopicError> {
        let node = create_node(
            &format!("{}-observer-{}", names.swarm(), std::process::id()),
            None,
        )?;
        let service = topic.service(names);
        let absent = || TopicError::Absent {
            swarm: names.swarm().to_string(),
            topic: label.to_string(),
        };
        let name = ServiceName::new(&service).map_err(|_| absent())?;
        // `subscriber` knows the topic, not the swarm.
        let named = |e: TopicError| match e {
            TopicError::Absent { .. } => absent(),
            other => other,
        };
        let port = match topic {
            Topic::Pose(_) => Port::Pose(subscriber(&node, &name, label).map_err(named)?),
            Topic::Command(_) => Port::Command(subscriber(&node, &name, label).map_err(named)?),
            Topic::Assignment(_) | Topic::Held(_) => {
                Port::Assignment(subscriber(&node, &name, label).map_err(named)?)
            }
            Topic::Proximity(_) => Port::Proximity(subscriber(&node, &name, label).map_err(named)?),
            Topic::Tick(_) | Topic::Stepped => {
                let s = node
                    .service_builder(&name)
                    .event()
                    .open()
                    .map_err(|_| absent())?;
                Port::Event(Box::new(
                    s.listener_builder()
                        .create()
                        .map_err(|e| port_error(label, &e))?,
                ))
            }
        };
        Ok(Self {
            port,
            _node: node,
            topic: label.to_string(),
        })
    }

    /// Every message that arrived since the last call (an event: one per
    /// notification, with its id), waiting up to `wait` for the first.
    pub fn receive(&self, wait: Duration) -> Result<Vec<Value>, TopicError> {
        let label = self.topic.as_str();
        let mut out = Vec::new();
        if let Port::Event(listener) = &self.port {
            // One message per notification (an activation counts how many
            // notifications of its id arrived since the last wait).
            listener
                .timed_wait(
                    |a| {
                        let one = serde_json::json!({ "event_id": a.id.as_value() });
                        out.extend(std::iter::repeat_n(one, a.count.min(100_000) as usize));
                    },
                    wait,
                )
                .map_err(|e| port_error(label, &e))?;
            return Ok(out);
        }
        let deadline = std::time::Instant::now() + wait;
        loop {
            match &self.port {
                Port::Pose(s) => drain(s, label, &mut out, json)?,
                Port::Command(s) => drain(s, label, &mut out, json)?,
                Port::Assignment(s) => drain(s, label, &mut out, json)?,
                Port::Proximity(s) => drain(s, label, &mut out, |p: &Proximity| {
                    serde_json::json!({
                        "step": p.step,
                        "robot": p.robot,
                        "readings": p.readings().iter().map(|r| [r.dx, r.dy]).collect::<Vec<_>>(),
                    })
                })?,
                Port::Event(_) => unreachable!("handled above"),
            }
            if !out.is_empty() || std::time::Instant::now() >= deadline {
                return Ok(out);
            }
            // Publish-subscribe samples carry no wake-up of their own: poll
            // at 2 kHz, finer than any rate a swarm publishes at.
            std::thread::sleep(Duration::from_micros(500));
        }
    }
}

/// A payload as JSON, without its padding fields (`_reserved`).
fn json<T: Serialize>(payload: &T) -> Value {
    let mut v = serde_json::to_value(payload).unwrap_or(Value::Null);
    if let Value::Object(map) = &mut v {
        map.retain(|k, _| !k.starts_with('_'));
    }
    v
}

fn port_error(topic: &str, e: &dyn std::fmt::Debug) -> TopicError {
    TopicError::Port {
        topic: topic.to_string(),
        detail: format!("{e:?}"),
    }
}

/// A subscriber of the existing publish-subscribe service `name`.
fn subscriber<T: std::fmt::Debug + ZeroCopySend + 'static>(
    node: &Node<Svc>,
    name: &ServiceName,
    label: &str,
) -> Result<Subscriber<Svc, T, ()>, TopicError> {
    let service = node
        .service_builder(name)
        .publish_subscribe::<T>()
        .open()
        .map_err(|e| match e {
            iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenError::DoesNotExist => TopicError::Absent {
                swarm: String::new(),
                topic: label.to_string(),
            },
            other => port_error(label, &other),
        })?;
    service
        .subscriber_builder()
        .create()
        .map_err(|e| port_error(label, &e))
}

/// Moves every waiting sample of `s` into `out`, as JSON.
fn drain<T: std::fmt::Debug + ZeroCopySend>(
    s: &Subscriber<Svc, T, ()>,
    label: &str,
    out: &mut Vec<Value>,
    to_json: impl Fn(&T) -> Value,
) -> Result<(), TopicError> {
    while let Some(sample) = s.receive().map_err(|e| port_error(label, &e))? {
        out.push(to_json(&*sample));
    }
    Ok(())
}

/// One message as a line of text: `key value` pairs, numbers with four
/// decimals.
pub fn text_line(v: &Value) -> String {
    let Value::Object(map) = v else {
        return v.to_string();
    };
    map.iter()
        .map(|(k, v)| match v {
            Value::Number(n) if n.is_f64() => format!("{k} {:+.4}", n.as_f64().unwrap_or(0.0)),
            other => format!("{k} {other}"),
        })
        .collect::<Vec<_>>()
        .join("  ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn topics_parse_and_name_their_service() {
        let names = Names::new("demo").unwrap();
        let t: Topic = "robot/3/pose".parse().unwrap();
        assert_eq!(t, Topic::Pose(3));
        assert_eq!(t.service(&names), names.pose(3));
        assert_eq!("/sim/stepped/".parse::<Topic>().unwrap(), Topic::Stepped);
        assert_eq!(
            "robot/12/cmd".parse::<Topic>().unwrap().service(&names),
            names.command(12)
        );
        for bad in ["robot/x/pose", "robot/3/speed", "pose", "sim/snapshot", ""] {
            let e = bad.parse::<Topic>().unwrap_err().to_string();
            assert!(e.contains("robot/K/pose"), "{bad}: {e}");
        }
    }

    #[test]
    fn a_message_prints_as_one_line_without_padding() {
        let cmd = Command {
            step: 7,
            epoch: 1,
            v: 0.1,
            w: -0.25,
            robot: 3,
            _reserved: 0,
        };
        let v = json(&cmd);
        assert!(v.get("_reserved").is_none(), "{v}");
        let line = text_line(&v);
        assert!(line.contains("step 7"), "{line}");
        assert!(line.contains("w -0.2500"), "{line}");
        assert!(!line.contains('\n'));
    }
}
