//! What a coordinator and its hosts tell each other over Zenoh, beside the
//! bridges' robot traffic. Two key expressions per host, JSON payloads
//! (small, a few a second, and readable with any Zenoh tool):
//!
//! - `sketchswarm-hosts/NAME/hello`, host -> coordinator, every
//!   [`HELLO_PERIOD`]: who it is, how many robots it takes, and the state
//!   of each agent it runs (running, deaths so far);
//! - `sketchswarm-hosts/NAME/plan`, coordinator -> host, every
//!   [`PLAN_PERIOD`]: the swarm, the robots whose agents it runs (each
//!   with a generation: a higher one restarts a dead agent), the arena and
//!   the agents' law. A plan with no robots releases the host.
//!
//! Whatever arrives is checked before it is acted on ([`Hello::check`],
//! [`Plan::check`]): a plan names at most the robots a host accepted, and
//! only a law by name, never a program or argument of the sender's choice.

use serde::{Deserialize, Serialize};
use std::time::Duration;
use swarm_msgs::limits::MAX_ROBOTS;

/// Key expression prefix of the host protocol.
pub const ROOT: &str = "sketchswarm-hosts";
/// How often a host says hello.
pub const HELLO_PERIOD: Duration = Duration::from_millis(250);
/// How often the coordinator re-sends each host its plan.
pub const PLAN_PERIOD: Duration = Duration::from_millis(500);
/// Largest payload taken from the link, bytes.
pub const MAX_PAYLOAD: usize = 64 * 1024;

/// `sketchswarm-hosts/NAME/hello`.
pub fn hello_key(name: &str) -> String {
    format!("{ROOT}/{name}/hello")
}

/// Every host's hello.
pub fn every_hello() -> String {
    format!("{ROOT}/*/hello")
}

/// `sketchswarm-hosts/NAME/plan`.
pub fn plan_key(name: &str) -> String {
    format!("{ROOT}/{name}/plan")
}

/// A host's agent as it reports it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct AgentState {
    pub robot: u32,
    /// Its process runs.
    pub running: bool,
    /// How many times its process has ended on this host.
    pub deaths: u32,
    /// The generation its running (or last) process was started for.
    pub generation: u32,
}

/// A host's hello.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Hello {
    pub name: String,
    /// The most robots it runs (`--max-robots`).
    pub max_robots: u32,
    /// The swarm whose agents it runs now, if any.
    pub swarm: Option<String>,
    pub agents: Vec<AgentState>,
    /// This host process's start, seconds since the Unix epoch: a host
    /// that was restarted says so by a new value.
    pub started_unix_s: f64,
}

/// One robot of a plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct PlannedRobot {
    pub robot: u32,
    /// Raised by the coordinator to have a dead agent started again.
    pub generation: u32,
    /// Whether its agent should run (false: it died and its robot was
    /// stopped; the bridge still serves it).
    pub run: bool,
}

/// The coordinator's plan for one host.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    pub swarm: String,
    pub robots: Vec<PlannedRobot>,
    /// Arena width and height, metres (the agents' `--arena`).
    pub arena: [f64; 2],
    /// The agents' `--law NAME`, if any.
    pub law: Option<String>,
}

/// Why a message from the link was refused.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum Refused {
    #[error("{0} bytes, more than {MAX_PAYLOAD}")]
    TooLarge(usize),
    #[error("not the expected JSON: {0}")]
    Json(String),
    #[error("{0}")]
    Invalid(String),
}

/// Decodes a JSON payload of at most [`MAX_PAYLOAD`] bytes.
pub fn decode<T: for<'de> Deserialize<'de>>(bytes: &[u8]) -> Result<T, Refused> {
    if bytes.len() > MAX_PAYLOAD {
        return Err(Refused::TooLarge(bytes.len()));
    }
    serde_json::from_slice(bytes).map_err(|e| Refused::Json(e.to_string()))
}

/// Encodes a message (the protocol's types always encode).
pub fn encode<T: Serialize>(value: &T) -> Vec<u8> {
    serde_json::to_vec(value).unwrap_or_default()
}

fn robot_ok(k: u32) -> Result<(), Refused> {
    if (k as usize) < MAX_ROBOTS {
        Ok(())
    } else {
        Err(Refused::Invalid(format!("robot {k} is out of range")))
    }
}

impl Hello {
    /// Checks a hello that came on `name`'s key.
    pub fn check(&self, name: &str) -> Result<(), Refused> {
        if self.name != name {
            return Err(Refused::Invalid(format!(
                "a hello on host {name:?}'s key names {:?}",
                self.name
            )));
        }
        if self.agents.len() > MAX_ROBOTS {
            return Err(Refused::Invalid("too many agents".into()));
        }
        self.agents.iter().try_for_each(|a| robot_ok(a.robot))
    }

    /// The state of robot `k`'s agent, if this host runs it.
    pub fn agent(&self, k: u32) -> Option<&AgentState> {
        self.agents.iter().find(|a| a.robot == k)
    }
}

impl Plan {
    /// Checks a plan for a host that takes at most `max_robots`.
    pub fn check(&self, max_robots: u32) -> Result<(), Refused> {
        swarm_msgs::Names::new(&self.swarm).map_err(|e| Refused::Invalid(e.to_string()))?;
        if self.robots.len() > max_robots as usize {
            return Err(Refused::Invalid(format!(
                "{} robots, more than this host's --max-robots {max_robots}",
                self.robots.len()
            )));
        }
        self.robots.iter().try_for_each(|r| robot_ok(r.robot))?;
        let mut ids: Vec<u32> = self.robots.iter().map(|r| r.robot).collect();
        ids.sort_unstable();
        if ids.windows(2).any(|w| w[0] == w[1]) {
            return Err(Refused::Invalid("a robot is listed twice".into()));
        }
        if !self
            .arena
            .iter()
            .all(|v| v.is_finite() && *v > 0.0 && *v < 1000.0)
        {
            return Err(Refused::Invalid(format!("arena {:?}", self.arena)));
        }
        if let Some(law) = &self.law {
            let ok = !law.is_empty()
                && law.len() <= 32
                && law
                    .bytes()
                    .all(|b| b.is_ascii_alphanumeric() || b == b'-' || b == b'_');
            if !ok {
                return Err(Refused::Invalid(format!("law {law:?}")));
            }
        }
        Ok(())
    }

    /// A plan that releases the host (the swarm ended).
    pub fn release(swarm: &str) -> Self {
        Self {
            swarm: swarm.to_string(),
            robots: Vec::new(),
            arena: [1.0, 1.0],
            law: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan() -> Plan {
        Plan {
            swarm: "s1".into(),
            robots: vec![
                PlannedRobot {
                    robot: 1,
                    generation: 0,
                    run: true,
                },
                PlannedRobot {
                    robot: 4,
                    generation: 2,
                    run: false,
                },
            ],
            arena: [3.2, 2.0],
            law: Some("guarded".into()),
        }
    }

    #[test]
    fn a_plan_round_trips_and_is_checked() {
        let p = plan();
        let back: Plan = decode(&encode(&p)).unwrap();
        assert_eq!(back, p);
        assert!(p.check(2).is_ok());
        assert!(p.check(1).is_err(), "more robots than the host takes");
        let mut bad = plan();
        bad.law = Some("x; rm -rf /".into());
        assert!(bad.check(8).is_err());
        let mut bad = plan();
        bad.robots[1].robot = 1;
        assert!(bad.check(8).is_err());
        let mut bad = plan();
        bad.swarm = "../x".into();
        assert!(bad.check(8).is_err());
        assert!(decode::<Plan>(&vec![b' '; MAX_PAYLOAD + 1]).is_err());
        assert!(decode::<Plan>(b"{}").is_err());
    }

    #[test]
    fn a_hello_must_name_its_own_host() {
        let h = Hello {
            name: "b".into(),
            max_robots: 3,
            swarm: None,
            agents: vec![AgentState {
                robot: 2,
                running: true,
                deaths: 0,
                generation: 0,
            }],
            started_unix_s: 1.0,
        };
        assert!(h.check("b").is_ok());
        assert!(h.check("c").is_err());
        assert_eq!(h.agent(2).map(|a| a.running), Some(true));
    }
}
