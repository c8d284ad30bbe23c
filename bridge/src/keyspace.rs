//! Where a bridge's traffic lives on Zenoh: its key expressions. A key is
//! the name of the iceoryx2 service it carries
//! (`sketchswarm/<swarm>/robot/3/pose`), so one name means the same
//! traffic on both transports; a bridge pair of one host among several
//! (`--host NAME`, started by `coordinator run --listen`) puts its keys
//! under `sketchswarm/<swarm>/host/NAME/`, so that each host is sent only
//! what its own robots need, and the router that joins them all keeps one
//! host's traffic from another's subscriptions.

use swarm_msgs::Names;
use swarm_msgs::limits::MAX_ROBOTS;

/// What a key expression carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Pose,
    Proximity,
    Tick,
    Command,
    Assignment,
    Held,
    /// The swarm-wide motion of a travelling shape (docs/path.md), sent
    /// under each remote robot's key so that it crosses like the rest.
    Motion,
}

impl Kind {
    fn from_suffix(s: &str) -> Option<Self> {
        Some(match s {
            "pose" => Self::Pose,
            "proximity" => Self::Proximity,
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
            Self::Pose => "pose",
            Self::Proximity => "proximity",
            Self::Tick => "tick",
            Self::Command => "cmd",
            Self::Assignment => "assignment",
            Self::Held => "held",
            Self::Motion => "motion",
        }
    }

    /// The side this kind travels to: a remote agent's commands and echoes
    /// to side A, what the agent needs to side B.
    pub fn destination(self) -> crate::Side {
        match self {
            Self::Command | Self::Held => crate::Side::A,
            Self::Pose | Self::Proximity | Self::Tick | Self::Assignment | Self::Motion => {
                crate::Side::B
            }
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

    /// Robot `k`'s key of `kind`.
    pub fn key(&self, kind: Kind, k: u32) -> String {
        format!("{}/robot/{k}/{}", self.root, kind.suffix())
    }

    /// Every robot's key of one kind: `<root>/robot/*/<kind>`.
    pub fn all_robots(&self, kind: Kind) -> String {
        format!("{}/robot/*/{}", self.root, kind.suffix())
    }

    /// Every robot key: `<root>/robot/**`.
    pub fn every_robot(&self) -> String {
        format!("{}/robot/**", self.root)
    }

    /// Splits `<root>/robot/K/<kind>` into (K, kind); None for anything
    /// else (another swarm or host, a robot id out of range).
    pub fn parse(&self, key: &str) -> Option<(u32, Kind)> {
        let rest = key.strip_prefix(&self.root)?.strip_prefix("/robot/")?;
        let (robot, kind) = rest.split_once('/')?;
        let robot: u32 = robot.parse().ok()?;
        if robot as usize >= MAX_ROBOTS {
            return None;
        }
        Some((robot, Kind::from_suffix(kind)?))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_are_the_service_names() {
        let n = Names::new("s1").unwrap();
        let keys = Keyspace::new(&n, None);
        assert_eq!(keys.key(Kind::Pose, 3), n.pose(3));
        assert_eq!(keys.key(Kind::Command, 3), n.command(3));
        assert_eq!(
            keys.parse("sketchswarm/s1/robot/3/cmd"),
            Some((3, Kind::Command))
        );
        assert_eq!(keys.parse("sketchswarm/s2/robot/3/cmd"), None);
        assert_eq!(keys.parse("sketchswarm/s1/robot/99999/cmd"), None);
        assert_eq!(keys.parse("sketchswarm/s1/robot/3/other"), None);
    }

    #[test]
    fn a_hosts_keys_are_its_own() {
        let n = Names::new("s1").unwrap();
        let b = Keyspace::new(&n, Some("b"));
        assert_eq!(b.key(Kind::Pose, 3), "sketchswarm/s1/host/b/robot/3/pose");
        assert_eq!(
            b.parse("sketchswarm/s1/host/b/robot/3/pose"),
            Some((3, Kind::Pose))
        );
        assert_eq!(b.parse("sketchswarm/s1/host/c/robot/3/pose"), None);
        assert_eq!(b.parse("sketchswarm/s1/robot/3/pose"), None);
        assert_eq!(Keyspace::new(&n, None).parse(&b.key(Kind::Pose, 3)), None);
    }

    #[test]
    fn host_names_are_checked() {
        assert!(check_host_name("robot-lab_2").is_ok());
        for bad in ["", "a/b", "a*", "x".repeat(33).as_str(), "é"] {
            assert!(check_host_name(bad).is_err(), "{bad:?}");
        }
    }
}
