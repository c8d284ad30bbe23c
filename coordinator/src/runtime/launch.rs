//! Starting a swarm: the sim and N agents, each its own OS process, and
//! waiting until every agent answers the sim.

use super::children::{ChildProcess, SpawnError, program};
use super::ports::{Ports, Snapshot};
use std::time::{Duration, Instant};

/// What `launch` needs to know.
#[derive(Debug, Clone)]
pub struct LaunchConfig {
    pub swarm: String,
    pub robots: usize,
    pub seed: u64,
    pub initial: Option<std::path::PathBuf>,
    pub arena: [f64; 2],
    /// "lockstep" or "realtime".
    pub mode: String,
    pub domain: Option<String>,
}

/// Why the swarm did not come up.
#[derive(Debug, thiserror::Error)]
pub enum LaunchError {
    #[error(transparent)]
    Spawn(#[from] SpawnError),
    #[error("the sim exited during start-up ({0}); its message is above")]
    SimExited(String),
    #[error(
        "only {answered} of {robots} agents answered within {waited_s:.0} s. Check `ulimit -n` (at least 8 x robots) and the agents' messages above"
    )]
    AgentsSilent {
        answered: u32,
        robots: usize,
        waited_s: f64,
    },
    #[error("the sim published nothing within {0:.0} s")]
    SimSilent(f64),
}

/// The running processes of one swarm.
pub struct Swarm {
    pub sim: ChildProcess,
    pub agents: Vec<ChildProcess>,
}

impl Swarm {
    /// Starts the sim and the agents.
    pub fn spawn(cfg: &LaunchConfig) -> Result<Self, LaunchError> {
        let sim_bin = program("sim")?;
        let agent_bin = program("agent")?;
        let arena = [cfg.arena[0].to_string(), cfg.arena[1].to_string()];
        let mut common = vec!["--swarm".to_string(), cfg.swarm.clone()];
        if let Some(d) = &cfg.domain {
            common.extend(["--domain".to_string(), d.clone()]);
        }
        let mut sim_args = common.clone();
        sim_args.extend([
            "--robots".into(),
            cfg.robots.to_string(),
            "--seed".into(),
            cfg.seed.to_string(),
            "--mode".into(),
            cfg.mode.clone(),
            "--arena".into(),
            arena[0].clone(),
            arena[1].clone(),
        ]);
        if let Some(path) = &cfg.initial {
            sim_args.extend(["--initial".into(), path.display().to_string()]);
        }
        let sim = ChildProcess::spawn("sim".into(), &sim_bin, &sim_args)?;
        let mut agents = Vec::with_capacity(cfg.robots);
        for k in 0..cfg.robots {
            let mut args = common.clone();
            args.extend([
                "--id".into(),
                k.to_string(),
                "--arena".into(),
                arena[0].clone(),
                arena[1].clone(),
            ]);
            agents.push(ChildProcess::spawn(
                format!("agent {k}"),
                &agent_bin,
                &args,
            )?);
        }
        Ok(Self { sim, agents })
    }

    pub fn agent_pids(&self) -> Vec<u32> {
        self.agents.iter().map(ChildProcess::pid).collect()
    }

    /// Waits until the sim publishes and every agent answered a step.
    pub fn wait_ready(
        &mut self,
        ports: &Ports,
        timeout: Duration,
    ) -> Result<Snapshot, LaunchError> {
        let start = Instant::now();
        let mut last: Option<Snapshot> = None;
        while start.elapsed() < timeout {
            if let Some(status) = self.sim.try_exited() {
                return Err(LaunchError::SimExited(status.to_string()));
            }
            if let Some(s) = ports.next_snapshot(Duration::from_millis(50)) {
                if s.status.responsive as usize == self.agents.len() {
                    return Ok(s);
                }
                last = Some(s);
            }
        }
        let waited_s = start.elapsed().as_secs_f64();
        match last {
            Some(s) => Err(LaunchError::AgentsSilent {
                answered: s.status.responsive,
                robots: self.agents.len(),
                waited_s,
            }),
            None => Err(LaunchError::SimSilent(waited_s)),
        }
    }

    /// Stops every process: agents and sim get SIGTERM together, then each
    /// is reaped (SIGKILL after the grace period).
    pub fn shutdown(&mut self, grace: Duration) {
        self.sim.signal(libc::SIGTERM);
        super::children::stop_all(&mut self.agents, grace);
        self.sim.stop(grace);
    }
}
