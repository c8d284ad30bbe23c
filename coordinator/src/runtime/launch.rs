//! Starting a swarm: the sim and N agents, each its own OS process, and
//! waiting until every agent answers the sim.

use super::children::{ChildProcess, SpawnError, program};
use super::hosts::{HostSet, HostsConfig, HostsError};
use super::ports::{Ports, Snapshot};
use super::remote::RemoteHost;
use std::time::{Duration, Instant};
use swarm_msgs::Arena;

/// What `launch` needs to know.
#[derive(Debug, Clone)]
pub struct LaunchConfig {
    pub swarm: String,
    pub robots: usize,
    pub seed: u64,
    pub initial: Option<std::path::PathBuf>,
    pub arena: Arena,
    /// "lockstep" or "realtime".
    pub mode: String,
    pub domain: Option<String>,
    /// Robots whose agents run on a second host (`--remote`, see remote.rs).
    pub remote: Vec<usize>,
    /// Hosts that join over Zenoh (`--listen`, `--hosts`; see hosts/).
    pub hosts: Option<HostsConfig>,
    /// What drives each robot: the Rust agent (with which law) or a
    /// command of the user's (`--agent-law`, `--agent-cmd`).
    pub agents: AgentPrograms,
}

/// Which program each robot's process runs.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct AgentPrograms {
    /// `agent --law NAME` for every Rust agent (`None`: the agent's
    /// default, "assigned": the law each assignment names).
    pub law: Option<String>,
    /// A command of the user's (`--agent-cmd`), run in place of the Rust
    /// agent for [`AgentPrograms::robots`]: `sh -c 'exec CMD'` with
    /// `SKETCHSWARM_SWARM`, `SKETCHSWARM_ROBOT`, `SKETCHSWARM_ARENA` and
    /// `PYTHONPATH` (the repository's `python/` first) set.
    pub command: Option<String>,
    /// The robots `command` drives (`--agent-robots`); empty: every robot.
    pub robots: Vec<usize>,
}

impl AgentPrograms {
    /// Whether robot `k` runs the user's command.
    pub fn runs_command(&self, k: usize) -> bool {
        self.command.is_some() && (self.robots.is_empty() || self.robots.contains(&k))
    }
}

/// The directory of the `sketchswarm` Python package (`python/` of the
/// repository this coordinator was built from), unless
/// `SKETCHSWARM_PYTHON_DIR` says otherwise.
pub fn python_package_dir() -> std::path::PathBuf {
    if let Some(dir) = std::env::var_os("SKETCHSWARM_PYTHON_DIR") {
        return dir.into();
    }
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../python");
    dir.canonicalize().unwrap_or(dir)
}

/// Why the swarm did not come up.
#[derive(Debug, thiserror::Error)]
pub enum LaunchError {
    #[error(transparent)]
    Spawn(#[from] SpawnError),
    #[error(transparent)]
    Hosts(#[from] HostsError),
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
    #[error("every agent exited during start-up; their messages are above")]
    AllAgentsExited,
}

/// The running processes of one swarm.
pub struct Swarm {
    pub sim: ChildProcess,
    pub agents: Vec<ChildProcess>,
    /// The second host's bridges, when some agents run there.
    pub remote: Option<RemoteHost>,
    /// The hosts that joined over Zenoh, when some agents run there.
    pub hosts: Option<HostSet>,
    cfg: LaunchConfig,
}

impl Swarm {
    fn common_args(cfg: &LaunchConfig) -> Vec<String> {
        let mut common = vec!["--swarm".to_string(), cfg.swarm.clone()];
        if let Some(d) = &cfg.domain {
            common.extend(["--domain".to_string(), d.clone()]);
        }
        common.extend([
            "--arena".into(),
            cfg.arena.width().to_string(),
            cfg.arena.height().to_string(),
        ]);
        common
    }

    /// Starts a sim process; `initial` overrides the configured initial
    /// poses (a restarted sim continues from the last known poses).
    pub fn spawn_sim(
        cfg: &LaunchConfig,
        initial: Option<&std::path::Path>,
    ) -> Result<ChildProcess, LaunchError> {
        Self::spawn_sim_pausing(cfg, initial, &[], 0)
    }

    /// [`Self::spawn_sim`], the sim pausing itself at the simulated times
    /// `pause_at` (`sim --pause-at`: a fault schedule's moments).
    /// `start_step` continues an earlier sim's clock (`sim --start-step`).
    fn spawn_sim_pausing(
        cfg: &LaunchConfig,
        initial: Option<&std::path::Path>,
        pause_at: &[f64],
        start_step: u64,
    ) -> Result<ChildProcess, LaunchError> {
        let mut args = Self::common_args(cfg);
        args.extend([
            "--robots".into(),
            cfg.robots.to_string(),
            "--seed".into(),
            cfg.seed.to_string(),
            "--mode".into(),
            cfg.mode.clone(),
        ]);
        if let Some(path) = initial.or(cfg.initial.as_deref()) {
            args.extend(["--initial".into(), path.display().to_string()]);
        }
        if !pause_at.is_empty() {
            let times: Vec<String> = pause_at.iter().map(f64::to_string).collect();
            args.extend(["--pause-at".into(), times.join(",")]);
        }
        if start_step > 0 {
            args.extend(["--start-step".into(), start_step.to_string()]);
        }
        Ok(ChildProcess::spawn("sim".into(), &program("sim")?, &args)?)
    }

    /// Starts the agent process of robot `k`.
    pub fn spawn_agent(cfg: &LaunchConfig, k: usize) -> Result<ChildProcess, LaunchError> {
        if let Some(command) = &cfg.agents.command
            && cfg.agents.runs_command(k)
        {
            return Self::spawn_command(cfg, k, command);
        }
        let law = match &cfg.agents.law {
            Some(law) => vec!["--law".to_string(), law.clone()],
            None => Vec::new(),
        };
        if cfg.remote.contains(&k) {
            return Ok(RemoteHost::spawn_agent(&cfg.swarm, &cfg.arena, k, &law)?);
        }
        let mut args = Self::common_args(cfg);
        args.extend(["--id".into(), k.to_string()]);
        args.extend(law);
        Ok(ChildProcess::spawn(
            format!("agent {k}"),
            &program("agent")?,
            &args,
        )?)
    }

    /// Starts the user's `command` as robot `k`'s process: through
    /// `env` (which sets the variables and execs) and `sh -c 'exec
    /// CMD'`, so the process the coordinator supervises, signals and
    /// times is the command itself, not a shell above it.
    fn spawn_command(
        cfg: &LaunchConfig,
        k: usize,
        command: &str,
    ) -> Result<ChildProcess, LaunchError> {
        let package = python_package_dir();
        let pythonpath = match std::env::var_os("PYTHONPATH") {
            Some(old) if !old.is_empty() => {
                format!("{}:{}", package.display(), old.to_string_lossy())
            }
            _ => package.display().to_string(),
        };
        let args = vec![
            format!("SKETCHSWARM_SWARM={}", cfg.swarm),
            format!("SKETCHSWARM_ROBOT={k}"),
            format!(
                "SKETCHSWARM_ARENA={} {}",
                cfg.arena.width(),
                cfg.arena.height()
            ),
            format!("PYTHONPATH={pythonpath}"),
            "/bin/sh".into(),
            "-c".into(),
            format!("exec {command}"),
        ];
        Ok(ChildProcess::spawn(
            format!("agent {k}"),
            std::path::Path::new("/usr/bin/env"),
            &args,
        )?)
    }

    /// Starts the sim (pausing itself at `pause_at`) and what remote agents
    /// need (bridges, joined hosts); [`Self::wait_ready`] starts the agents
    /// once the sim is up.
    pub fn spawn_pausing(cfg: &LaunchConfig, pause_at: &[f64]) -> Result<Self, LaunchError> {
        // Fail before starting anything if a program is missing.
        program("sim")?;
        program("agent")?;
        let remote = RemoteHost::start(&cfg.swarm, cfg.domain.as_deref(), &cfg.remote)?;
        let hosts = HostSet::start(cfg)?;
        let sim = Self::spawn_sim_pausing(cfg, None, pause_at, 0)?;
        // The agents start in `wait_ready`, once the sim is up.
        Ok(Self {
            sim,
            agents: Vec::new(),
            remote,
            hosts,
            cfg: cfg.clone(),
        })
    }

    /// Starts every agent of this machine (those of a joined host are its
    /// host's to start: a placeholder stands for each).
    fn spawn_agents(&mut self) -> Result<(), LaunchError> {
        let cfg = &self.cfg;
        let hosts = self.hosts.as_ref();
        self.agents = (0..cfg.robots)
            .map(|k| match hosts.and_then(|h| h.host_of(k)) {
                // Not a child of ours: its host reports its death.
                Some(host) => Ok(ChildProcess::none(format!("agent {k} (host {host})"))),
                None => Self::spawn_agent(cfg, k),
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(())
    }

    /// A swarm whose processes someone else started (`coordinator attach`).
    pub fn adopted(cfg: &LaunchConfig) -> Self {
        Self {
            sim: ChildProcess::none("sim".into()),
            agents: Vec::new(),
            remote: None,
            hosts: None,
            cfg: cfg.clone(),
        }
    }

    /// Replaces robot `k`'s agent with a fresh process.
    pub fn respawn_agent(&mut self, k: usize) -> Result<(), LaunchError> {
        if let Some(hosts) = self.hosts.as_mut().filter(|h| h.owns(k)) {
            hosts.respawn(k);
            return Ok(());
        }
        let placeholder = ChildProcess::none(format!("agent {k}"));
        let mut old = std::mem::replace(&mut self.agents[k], placeholder);
        old.stop(Duration::from_millis(100));
        // The dead agent's ports, or the new one cannot take them (agents
        // leave cleaning up to the coordinator: docs/scale.md).
        let domain = if self.cfg.remote.contains(&k) {
            Some(super::remote::domain_of(&self.cfg.swarm))
        } else {
            self.cfg.domain.clone()
        };
        let node = swarm_msgs::Names::new(&self.cfg.swarm).map(|n| n.agent_node(k as u32));
        if let Ok(node) = node {
            swarm_msgs::ipc::reclaim_dead_nodes(domain.as_deref(), &node, Duration::from_secs(1));
        }
        self.agents[k] = Self::spawn_agent(&self.cfg, k)?;
        Ok(())
    }

    /// Replaces the sim with a fresh process starting from `initial` at
    /// step `start_step` (the old one's clock goes on), pausing at the
    /// schedule's moments still ahead, `pause_at`.
    pub fn respawn_sim(
        &mut self,
        initial: &std::path::Path,
        start_step: u64,
        pause_at: &[f64],
    ) -> Result<(), LaunchError> {
        let new = Self::spawn_sim_pausing(&self.cfg, Some(initial), pause_at, start_step)?;
        let mut old = std::mem::replace(&mut self.sim, new);
        old.stop(Duration::from_millis(100));
        Ok(())
    }

    pub fn agent_pids(&self) -> Vec<u32> {
        self.agents.iter().map(ChildProcess::pid).collect()
    }

    /// Waits until the sim publishes, then starts the agents and waits until
    /// every agent still running answered a step; each of the two within
    /// `timeout`.
    ///
    /// The sim comes first: it opens four services per robot, and with
    /// hundreds of agents starting beside it on two cores it got so little
    /// of them that it did not publish in time (N = 500). Once it is up an
    /// agent opens services that exist and hears its tick at once.
    pub fn wait_ready(
        &mut self,
        ports: &Ports,
        timeout: Duration,
    ) -> Result<Snapshot, LaunchError> {
        let start = Instant::now();
        let mut last: Option<Snapshot> = None;
        if self.agents.is_empty() && self.cfg.robots > 0 {
            while last.is_none() {
                if let Some(status) = self.sim.try_exited() {
                    return Err(LaunchError::SimExited(status.to_string()));
                }
                if start.elapsed() >= timeout {
                    return Err(LaunchError::SimSilent(start.elapsed().as_secs_f64()));
                }
                last = ports.next_snapshot(Duration::from_millis(50));
            }
            self.spawn_agents()?;
        }
        let start = Instant::now();
        while start.elapsed() < timeout {
            if let Some(status) = self.sim.try_exited() {
                return Err(LaunchError::SimExited(status.to_string()));
            }
            if let Some(remote) = &mut self.remote {
                remote.supervise();
            }
            if let Some(hosts) = &mut self.hosts {
                hosts.supervise();
            }
            // An agent that dies during start-up is not waited for: the
            // session starts without it and reports the fault.
            let running = self
                .agents
                .iter_mut()
                .filter_map(|a| a.try_exited().is_none().then_some(()))
                .count();
            if running == 0 {
                return Err(LaunchError::AllAgentsExited);
            }
            if let Some(s) = ports.next_snapshot(Duration::from_millis(50)) {
                if s.status.responsive as usize >= running {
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
        if let Some(remote) = &mut self.remote {
            remote.shutdown(grace);
        }
        if let Some(hosts) = &mut self.hosts {
            hosts.shutdown(grace);
        }
    }

    /// Tells the hosts, if any, of the formation in force (they report the
    /// graph edges that cross hosts).
    pub fn formed(&mut self, formation: &planner::formation::Formation) {
        if let Some(hosts) = &mut self.hosts {
            hosts.report_edges(formation);
        }
    }

    /// The robots whose agents run in another domain, behind a bridge, and
    /// live as far as this coordinator knows (`--remote`: see
    /// [`RemoteHost::linked`]; hosts: [`HostSet::linked`]).
    pub fn bridged(&mut self) -> Vec<usize> {
        let mut bridged = Vec::new();
        if let Some(remote) = &mut self.remote {
            bridged.extend(remote.linked(&mut self.agents));
        }
        if let Some(hosts) = &mut self.hosts {
            bridged.extend(hosts.linked());
        }
        bridged
    }

    /// Robots of a lost host that came back (see [`HostSet::take_back`]).
    pub fn robots_back(&mut self) -> Vec<usize> {
        self.hosts
            .as_mut()
            .map(HostSet::take_back)
            .unwrap_or_default()
    }
}
