//! Service names. Every service of a swarm lives under
//! `sketchswarm/<swarm>/`, so two named swarms on one host never meet.

/// The prefix every service of this product starts with.
pub const PREFIX: &str = "sketchswarm";

/// Builds the service names of one swarm.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Names {
    swarm: String,
}

/// Why a swarm name was refused.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum SwarmNameError {
    #[error("the swarm name is empty: pass --swarm NAME with letters, digits, '-' or '_'")]
    Empty,
    #[error("the swarm name {0:?} is too long (at most 48 characters)")]
    TooLong(String),
    #[error("the swarm name {0:?} may only hold letters, digits, '-' and '_'")]
    BadCharacter(String),
}

impl Names {
    /// Checks `swarm` and returns the names under it.
    pub fn new(swarm: &str) -> Result<Self, SwarmNameError> {
        if swarm.is_empty() {
            return Err(SwarmNameError::Empty);
        }
        if swarm.len() > 48 {
            return Err(SwarmNameError::TooLong(swarm.to_string()));
        }
        if !swarm
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
        {
            return Err(SwarmNameError::BadCharacter(swarm.to_string()));
        }
        Ok(Self {
            swarm: swarm.to_string(),
        })
    }

    pub fn swarm(&self) -> &str {
        &self.swarm
    }

    fn robot(&self, robot: u32, what: &str) -> String {
        format!("{PREFIX}/{}/robot/{robot}/{what}", self.swarm)
    }

    /// Sim -> agent K: K's sensor sample (own pose, proximity reading,
    /// the poses of the neighbours K asked for), once per step.
    pub fn sensor(&self, robot: u32) -> String {
        self.robot(robot, "sensor")
    }
    /// Agent K -> sim: K's wheel command for a step.
    pub fn command(&self, robot: u32) -> String {
        self.robot(robot, "cmd")
    }
    /// Coordinator -> agent K: K's role, target and neighbours.
    pub fn assignment(&self, robot: u32) -> String {
        self.robot(robot, "assignment")
    }
    /// Agent K -> a later coordinator (`attach`): the assignment K holds.
    pub fn held(&self, robot: u32) -> String {
        self.robot(robot, "held")
    }
    /// Sim -> every agent (event): a new step's sensor samples are out.
    pub fn tick(&self) -> String {
        format!("{PREFIX}/{}/sim/tick", self.swarm)
    }
    /// Agents -> sim (event, id = robot): "my command for this step is out".
    pub fn command_ready(&self) -> String {
        format!("{PREFIX}/{}/sim/cmd_ready", self.swarm)
    }
    /// Sim -> coordinator: every pose plus the step's status, once per step.
    pub fn snapshot(&self) -> String {
        format!("{PREFIX}/{}/sim/snapshot", self.swarm)
    }
    /// Sim -> coordinator (event): a snapshot is out.
    pub fn stepped(&self) -> String {
        format!("{PREFIX}/{}/sim/stepped", self.swarm)
    }
    /// Coordinator -> sim: run, pause, shut down.
    pub fn sim_control(&self) -> String {
        format!("{PREFIX}/{}/sim/control", self.swarm)
    }
    /// Coordinator -> sim: the newest step the coordinator took off its
    /// snapshot queue (a lockstep sim stays within reach of it).
    pub fn taken(&self) -> String {
        format!("{PREFIX}/{}/sim/taken", self.swarm)
    }
    /// Coordinator -> every agent: a motion of the formed shape (a path to
    /// travel along), once per motion.
    pub fn motion(&self) -> String {
        format!("{PREFIX}/{}/motion", self.swarm)
    }
    /// Coordinator -> a later coordinator (`attach`): the plan in force.
    pub fn plan(&self) -> String {
        format!("{PREFIX}/{}/coordinator/plan", self.swarm)
    }

    /// The iceoryx2 node name of agent K.
    pub fn agent_node(&self, robot: u32) -> String {
        format!("{}-agent-{robot}", self.swarm)
    }
    pub fn sim_node(&self) -> String {
        format!("{}-sim", self.swarm)
    }
    pub fn coordinator_node(&self) -> String {
        format!("{}-coordinator", self.swarm)
    }
    /// The iceoryx2 node names of the cross-host bridge (`bridge`) start
    /// with this; a tool node, so the sim's orphan check counts it.
    pub fn bridge_node_prefix(&self) -> String {
        format!("{}-tool-bridge", self.swarm)
    }
    /// One node of the bridge's side `side` ("a" or "b"); `role` tells its
    /// two threads apart ("out", "in").
    pub fn bridge_node(&self, side: &str, role: &str) -> String {
        format!("{}-{side}-{role}", self.bridge_node_prefix())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_scoped_by_swarm() {
        let a = Names::new("a").unwrap();
        let b = Names::new("b").unwrap();
        assert_ne!(a.sensor(3), b.sensor(3));
        assert_eq!(a.sensor(3), "sketchswarm/a/robot/3/sensor");
        assert_eq!(a.tick(), "sketchswarm/a/sim/tick");
    }

    #[test]
    fn bad_names_are_refused() {
        assert_eq!(Names::new(""), Err(SwarmNameError::Empty));
        assert!(matches!(
            Names::new("a/b"),
            Err(SwarmNameError::BadCharacter(_))
        ));
        assert!(matches!(
            Names::new(&"x".repeat(49)),
            Err(SwarmNameError::TooLong(_))
        ));
    }
}
