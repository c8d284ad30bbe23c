//! Where a bridge's traffic lives on Zenoh: its key expressions. A key is
//! the name of the iceoryx2 service it carries
//! (`sketchswarm/<swarm>/robot/3/sensor`, `sketchswarm/<swarm>/sim/tick`),
//! so one name means the same traffic on both transports; a bridge pair of
//! one host among several (`--host NAME`, started by `coordinator run
//! --listen`) puts its keys under `sketchswarm/<swarm>/host/NAME/`, so that
//! each host is sent only what its own robots need, and the router that
//! joins them all keeps one host's traffic from another's subscriptions.

use swarm_msgs::Names;
use swarm_msgs::limits::MAX_ROBOTS;

/// What a key expression carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A remote robot's sensor sample (own pose, proximity reading, the
    /// poses of the neighbours its commands ask for).
    Sensor,
    /// The sim's tick (the step number): one for the swarm, under
    /// `sim/tick`, sent once per step after the step's sensor samples.
    Tick,
    Command,
    Assignment,
    Held,
    /// The swarm-wide motion of a travelling shape (docs/path.md):
    /// `sim/motion`, once per change for the whole pair.
    Motion,
}

impl Kind {
    fn from_suffix(s: &str) -> Option<Self> {
        Some(match s {
            "sensor" => Self::Sensor,
            "tick" => Self::Tick,
            "cmd" => Self::Command,
            "assignment" => Self::Assignment,
            "held" => Self::Held,
            "motion" => Self::Motion,
            _ => return None,
        })
    }

    /// The last segment of the service name.
    pub fn suffix(self) -> &'static str {
        match self {
            Self::Sensor => "sensor",
            Self::Tick => "tick",
            Self::Command => "cmd",
            Self::Assignment => "assignment",
            Self::Held => "held",
            Self::Motion => "motion",
        }
    }

    /// Whether the kind has one key for the swarm (`<root>/sim/<kind>`)
    /// rather than one per robot (`<root>/robot/K/<kind>`).
    pub fn swarm_wide(self) -> bool {
        matches!(self, Self::Tick | Self::Motion)
    }

    /// The side this kind travels to: a remote agent's commands and echoes
    /// to side A, what the agent needs to side B.
    pub fn destination(self) -> crate::Side {
        match self {
            Self::Command | Self::Held => crate::Side::A,
            Self::Sensor | Self::Tick | Self::Assignment | Self::Motion => crate::Side::B,
        }
    }
}

/// Why a `--host` name was refused.
#[derive(Debug, thiserror::Error)]
#[error(
    "--host {0:?}: a host name is 1 to 32 letters, digits, '-' or '_' (it becomes part of Zenoh key expressions)"
)]
pub struct HostNameError(pub String);

/// Checks a host name: 1 to 32 ASCII letters, digits, `-`, `_`.
pub fn check_host_name(name: &str) -> Result<(), HostNameError> {
    let ok = (1..=32).contains(&name.len())
        && name
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'-' || b == b'_');
    if ok {
        Ok(())
    } else {
        Err(HostNameError(name.to_string()))
    }
}

/// The key expressions of one bridge pair.
#[derive(Debug, Clone)]
pub struct Keyspace {
    /// `sketchswarm/<swarm>` or `sketchswarm/<swarm>/host/NAME`.
    root: String,
}

impl Keyspace {
    /// The keys of swarm `names`, under `host`'s own prefix when given.
    pub fn new(names: &Names, host: Option<&str>) -> Self {
        let mut root = format!("{}/{}", swarm_msgs::names::PREFIX, names.swarm());
        if let Some(h) = host {
            root.push_str("/host/");
            root.push_str(h);
        }
        Self { root }
    }

    /// Robot `k`'s key of `kind` (a per-robot kind).
    pub fn key(&self, kind: Kind, k: u32) -> String {
        format!("{}/robot/{k}/{}", self.root, kind.suffix())
    }

    /// The swarm's key of `kind` (a swarm-wide kind): `<root>/sim/<kind>`.
    pub fn swarm_key(&self, kind: Kind) -> String {
        format!("{}/sim/{}", self.root, kind.suffix())
    }

    /// Every robot's key of one kind: `<root>/robot/*/<kind>`.
    pub fn all_robots(&self, kind: Kind) -> String {
        format!("{}/robot/*/{}", self.root, kind.suffix())
    }

    /// Every key of this bridge pair, the robots' and the swarm's:
    /// `<root>/**`.
    pub fn everything(&self) -> String {
        format!("{}/**", self.root)
    }

    /// Splits `<root>/robot/K/<kind>` into (Some(K), kind) and
    /// `<root>/sim/<kind>` into (None, kind); None for anything else
    /// (another swarm or host, a robot id out of range, a per-robot kind
    /// under `sim/` or a swarm-wide one under a robot).
    pub fn parse(&self, key: &str) -> Option<(Option<u32>, Kind)> {
        let rest = key.strip_prefix(&self.root)?.strip_prefix('/')?;
        if let Some(kind) = rest.strip_prefix("sim/") {
            let kind = Kind::from_suffix(kind)?;
            return kind.swarm_wide().then_some((None, kind));
        }
        let (robot, kind) = rest.strip_prefix("robot/")?.split_once('/')?;
        let robot: u32 = robot.parse().ok()?;
        if robot as usize >= MAX_ROBOTS {
            return None;
        }
        let kind = Kind::from_suffix(kind)?;
        (!kind.swarm_wide()).then_some((Some(robot), kind))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_are_the_service_names() {
        let n = Names::new("s1").unwrap();
        let keys = Keyspace::new(&n, None);
        assert_eq!(keys.key(Kind::Sensor, 3), n.sensor(3));
        assert_eq!(keys.key(Kind::Command, 3), n.command(3));
        assert_eq!(keys.swarm_key(Kind::Tick), n.tick());
        assert_eq!(
            keys.parse("sketchswarm/s1/robot/3/cmd"),
            Some((Some(3), Kind::Command))
        );
        assert_eq!(keys.parse(&n.tick()), Some((None, Kind::Tick)));
        assert_eq!(
            keys.parse("sketchswarm/s1/sim/motion"),
            Some((None, Kind::Motion))
        );
        assert_eq!(keys.parse("sketchswarm/s1/robot/3/motion"), None);
        assert_eq!(keys.parse("sketchswarm/s2/robot/3/cmd"), None);
        assert_eq!(keys.parse("sketchswarm/s1/robot/99999/cmd"), None);
        assert_eq!(keys.parse("sketchswarm/s1/robot/3/other"), None);
        // A kind only under its own kind of key.
        assert_eq!(keys.parse("sketchswarm/s1/robot/3/tick"), None);
        assert_eq!(keys.parse("sketchswarm/s1/sim/cmd"), None);
        assert_eq!(keys.parse("sketchswarm/s1sim/tick"), None);
    }

    #[test]
    fn a_hosts_keys_are_its_own() {
        let n = Names::new("s1").unwrap();
        let b = Keyspace::new(&n, Some("b"));
        assert_eq!(
            b.key(Kind::Sensor, 3),
            "sketchswarm/s1/host/b/robot/3/sensor"
        );
        assert_eq!(b.swarm_key(Kind::Tick), "sketchswarm/s1/host/b/sim/tick");
        assert_eq!(b.everything(), "sketchswarm/s1/host/b/**");
        assert_eq!(
            b.parse("sketchswarm/s1/host/b/robot/3/sensor"),
            Some((Some(3), Kind::Sensor))
        );
        assert_eq!(b.parse("sketchswarm/s1/host/c/robot/3/sensor"), None);
        assert_eq!(b.parse("sketchswarm/s1/host/c/sim/tick"), None);
        assert_eq!(b.parse("sketchswarm/s1/robot/3/sensor"), None);
        assert_eq!(b.parse("sketchswarm/s1/sim/tick"), None);
        let plain = Keyspace::new(&n, None);
        assert_eq!(plain.parse(&b.key(Kind::Sensor, 3)), None);
        assert_eq!(plain.parse(&b.swarm_key(Kind::Tick)), None);
    }

    #[test]
    fn host_names_are_checked() {
        assert!(check_host_name("robot-lab_2").is_ok());
        for bad in ["", "a/b", "a*", "x".repeat(33).as_str(), "é"] {
            assert!(check_host_name(bad).is_err(), "{bad:?}");
        }
    }
}
