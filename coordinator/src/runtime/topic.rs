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
use swarm_msgs::{Assignment, Command, Names, Pose, Sensor};

/// The services a tool can read, as typed after `--swarm S`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Topic {
    /// `robot/K/sensor`: robot K's sensor sample (its own pose, its
    /// proximity reading and the neighbours' poses it asked for).
    Sensor(u32),
    /// `robot/K/pose`: the sim's measurement of robot K, read off its
    /// sensor samples (there is no pose service of its own).
    Pose(u32),
    /// `robot/K/cmd`: agent K's wheel command.
    Command(u32),
    /// `robot/K/assignment`: the coordinator's assignment to robot K.
    Assignment(u32),
    /// `robot/K/held`: the assignment agent K holds.
    Held(u32),
    /// `sim/tick`: the sim's wake-up of every agent (an event).
    Tick,
    /// `sim/stepped`: the sim finished a step (an event).
    Stepped,
}

/// The topics as the help and the errors list them.
pub const TOPICS: &str = "robot/K/sensor, robot/K/pose (the own pose of robot/K/sensor), robot/K/cmd, robot/K/assignment, robot/K/held, sim/tick, sim/stepped";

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
            ["sim", "tick"] => Ok(Topic::Tick),
            ["robot", k, what] => {
                let k: u32 = k.parse().map_err(|_| unknown())?;
                match *what {
                    "sensor" => Ok(Topic::Sensor(k)),
                    "pose" => Ok(Topic::Pose(k)),
                    "cmd" => Ok(Topic::Command(k)),
                    "assignment" => Ok(Topic::Assignment(k)),
                    "held" => Ok(Topic::Held(k)),
                    _ => Err(unknown()),
                }
            }
            _ => Err(unknown()),
        }
    }
}

impl Topic {
    /// The full iceoryx2 service name in swarm `names` (`robot/K/pose`
    /// reads `robot/K/sensor`).
    pub fn service(self, names: &Names) -> String {
        match self {
            Topic::Sensor(k) | Topic::Pose(k) => names.sensor(k),
            Topic::Command(k) => names.command(k),
            Topic::Assignment(k) => names.assignment(k),
            Topic::Held(k) => names.held(k),
            Topic::Tick => names.tick(),
            Topic::Stepped => names.stepped(),
        }
    }
}

/// A port reading one topic.
enum Port {
    Sensor(Subscriber<Svc, Sensor, ()>),
    /// The same samples, of which only the own pose is shown.
    Pose(Subscriber<Svc, Sensor, ()>),
    Command(Subscriber<Svc, Command, ()>),
    Assignment(Subscriber<Svc, Assignment, ()>),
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
            Topic::Sensor(_) => Port::Sensor(subscriber(&node, &name, label).map_err(named)?),
            Topic::Pose(_) => Port::Pose(subscriber(&node, &name, label).map_err(named)?),
            Topic::Command(_) => Port::Command(subscriber(&node, &name, label).map_err(named)?),
            Topic::Assignment(_) | Topic::Held(_) => {
                Port::Assignment(subscriber(&node, &name, label).map_err(named)?)
            }
            Topic::Tick | Topic::Stepped => {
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
                Port::Sensor(s) => drain(s, label, &mut out, sensor_json)?,
                Port::Pose(s) => drain(s, label, &mut out, |s: &Sensor| json(&s.own))?,
                Port::Command(s) => drain(s, label, &mut out, command_json)?,
                Port::Assignment(s) => drain(s, label, &mut out, json)?,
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

/// A sensor sample as JSON: only its valid proximity readings (as `[dx,
/// dy]`) and neighbour poses.
fn sensor_json(s: &Sensor) -> Value {
    serde_json::json!({
        "step": s.step,
        "robot": s.robot,
        "own": json(&s.own),
        "proximity": s.proximity.readings().iter().map(|r| [r.dx, r.dy]).collect::<Vec<_>>(),
        "neighbours": s.neighbours().iter().map(json::<Pose>).collect::<Vec<_>>(),
    })
}

/// A command as JSON: only the valid entries of the robots it asks for.
fn command_json(c: &Command) -> Value {
    let mut v = json(c);
    if let Value::Object(map) = &mut v {
        map.remove("neighbour_count");
        map.insert("neighbours".into(), serde_json::json!(c.neighbours()));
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
        let t: Topic = "robot/3/sensor".parse().unwrap();
        assert_eq!(t, Topic::Sensor(3));
        assert_eq!(t.service(&names), names.sensor(3));
        // The pose is read off the sensor samples.
        let t: Topic = "robot/3/pose".parse().unwrap();
        assert_eq!(t, Topic::Pose(3));
        assert_eq!(t.service(&names), names.sensor(3));
        assert_eq!("/sim/stepped/".parse::<Topic>().unwrap(), Topic::Stepped);
        assert_eq!(
            "sim/tick".parse::<Topic>().unwrap().service(&names),
            names.tick()
        );
        assert_eq!(
            "robot/12/cmd".parse::<Topic>().unwrap().service(&names),
            names.command(12)
        );
        // The per-robot proximity and tick services are gone.
        assert!(!TOPICS.contains("proximity") && !TOPICS.contains("robot/K/tick"));
        for bad in [
            "robot/x/pose",
            "robot/3/speed",
            "robot/3/proximity",
            "robot/3/tick",
            "pose",
            "sim/snapshot",
            "",
        ] {
            let e = bad.parse::<Topic>().unwrap_err().to_string();
            for topic in ["robot/K/sensor", "robot/K/pose", "sim/tick", "sim/stepped"] {
                assert!(e.contains(topic), "{bad}: {e}");
            }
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
            ..Command::default()
        }
        .with_neighbours([4, 9]);
        let v = command_json(&cmd);
        assert_eq!(v["neighbours"], serde_json::json!([4, 9]), "{v}");
        assert!(v.get("neighbour_count").is_none(), "{v}");
        let line = text_line(&v);
        assert!(line.contains("step 7"), "{line}");
        assert!(line.contains("w -0.2500"), "{line}");
        assert!(line.contains("neighbours [4,9]"), "{line}");
        assert!(!line.contains('\n'));
    }

    #[test]
    fn a_sensor_sample_shows_only_its_valid_readings_and_neighbours() {
        let poses: Vec<Pose> = (0..4)
            .map(|k| Pose {
                step: 5,
                robot: k,
                x: k as f64,
                ..Pose::default()
            })
            .collect();
        let mut proximity = swarm_msgs::Proximity {
            step: 5,
            robot: 1,
            count: 1,
            ..Default::default()
        };
        proximity.readings[0].dx = 0.25;
        let s = Sensor::compose(&poses[1], &proximity, &[3, 0], &poses);
        let v = sensor_json(&s);
        assert_eq!(v["robot"], 1);
        assert_eq!(v["own"]["x"], 1.0);
        assert_eq!(v["proximity"], serde_json::json!([[0.25, 0.0]]));
        let carried: Vec<u64> = v["neighbours"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| p["robot"].as_u64().unwrap())
            .collect();
        assert_eq!(carried, [3, 0]);
    }
}
