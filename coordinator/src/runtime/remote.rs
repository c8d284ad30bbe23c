//! Agents on a second host (`coordinator run --remote K1,K2,...`): the
//! listed robots' agents run in a second, separate iceoryx2 domain (its own
//! file prefix and root directory, so they cannot reach this host's shared
//! memory), and a `bridge` process on each side carries what they need
//! over Zenoh on 127.0.0.1. On one machine this stands in for a second
//! computer; on two, start `bridge --side b` and the agents there by hand
//! (README, "Beyond one host").
//!
//! The coordinator supervises the bridges: one that dies is started again
//! (at most once a second) and recorded as a fault. A killed remote agent
//! is a reaped child like any other, so the swarm re-forms without it (or
//! restarts it with `--respawn`).

use super::children::{ChildProcess, ExitTime, SpawnError, program};
use std::time::{Duration, Instant};
use swarm_msgs::Arena;

/// One side's bridge process and when it was last (re)started.
struct Bridge {
    side: &'static str,
    child: ChildProcess,
    started: Instant,
}

/// The second host: its domain and the two bridges.
pub struct RemoteHost {
    /// Robots whose agents run there.
    pub robots: Vec<usize>,
    /// iceoryx2 domain of the second host.
    pub domain: String,
    port: u16,
    bridges: Vec<Bridge>,
    /// Sides restarted and not yet recorded as faults.
    restarted: Vec<(&'static str, Option<ExitTime>)>,
    swarm: String,
    /// This host's iceoryx2 domain (None: the default one).
    local_domain: Option<String>,
}

/// The second host's iceoryx2 domain for a swarm.
pub fn domain_of(swarm: &str) -> String {
    format!("{swarm}-b")
}

/// A free TCP port on 127.0.0.1 for side A to listen on.
fn free_port() -> Result<u16, SpawnError> {
    let no_port = |source| SpawnError::Spawn {
        program: "bridge (no free port on 127.0.0.1)".into(),
        source,
    };
    let listener = std::net::TcpListener::bind("127.0.0.1:0").map_err(no_port)?;
    listener.local_addr().map(|a| a.port()).map_err(no_port)
}

impl RemoteHost {
    /// Starts both bridges of swarm `swarm` (in `local_domain` on this
    /// side) when `robots` names remote robots; None otherwise.
    pub fn start(
        swarm: &str,
        local_domain: Option<&str>,
        robots: &[usize],
    ) -> Result<Option<Self>, SpawnError> {
        if robots.is_empty() {
            return Ok(None);
        }
        program("bridge")?;
        let mut host = Self {
            robots: robots.to_vec(),
            domain: domain_of(swarm),
            port: free_port()?,
            bridges: Vec::new(),
            restarted: Vec::new(),
            swarm: swarm.to_string(),
            local_domain: local_domain.map(str::to_string),
        };
        for side in ["a", "b"] {
            let child = host.spawn_bridge(side)?;
            host.bridges.push(Bridge {
                side,
                child,
                started: Instant::now(),
            });
        }
        Ok(Some(host))
    }

    fn spawn_bridge(&self, side: &'static str) -> Result<ChildProcess, SpawnError> {
        let remote: Vec<String> = self.robots.iter().map(usize::to_string).collect();
        let endpoint = format!("tcp/127.0.0.1:{}", self.port);
        let mut args = vec![
            "--swarm".to_string(),
            self.swarm.clone(),
            "--side".into(),
            side.into(),
            "--remote".into(),
            remote.join(","),
        ];
        let domain = if side == "a" {
            self.local_domain.clone()
        } else {
            Some(self.domain.clone())
        };
        if let Some(d) = domain {
            args.extend(["--domain".into(), d]);
        }
        let label = format!("bridge {side}");
        let bridge = program("bridge")?;
        Ok(if side == "a" {
            args.extend(["--listen".into(), endpoint]);
            ChildProcess::spawn(label, &bridge, &args)?
        } else {
            args.extend(["--connect".into(), endpoint]);
            ChildProcess::spawn_isolated(label, &bridge, &args)?
        })
    }

    /// Starts robot `k`'s agent of swarm `swarm` in the second host's
    /// domain, holding no file of this host's domain.
    /// Starts robot `k`'s agent on side B; `extra` is appended to its
    /// arguments (e.g. `--law NAME`).
    pub fn spawn_agent(
        swarm: &str,
        arena: &Arena,
        k: usize,
        extra: &[String],
    ) -> Result<ChildProcess, SpawnError> {
        let mut args = vec![
            "--swarm".to_string(),
            swarm.to_string(),
            "--domain".into(),
            domain_of(swarm),
            "--arena".into(),
            arena.width().to_string(),
            arena.height().to_string(),
            "--id".into(),
            k.to_string(),
        ];
        args.extend_from_slice(extra);
        ChildProcess::spawn_isolated(format!("agent {k}"), &program("agent")?, &args)
    }

    /// Pids of the bridge processes (side A, side B).
    pub fn bridge_pids(&self) -> Vec<u32> {
        self.bridges.iter().map(|b| b.child.pid()).collect()
    }

    /// Restarts every bridge that exited (each at most once a second).
    /// Called while the swarm starts, forms and runs.
    pub fn supervise(&mut self) {
        if let Err(e) = self.restart_dead() {
            eprintln!("a bridge exited and could not be started again: {e}");
        }
    }

    /// The remote robots whose agents live as far as this coordinator
    /// knows: both bridges run and the agent's process (`agents[k]`, a
    /// child of ours) runs. The sim waits for exactly these in lockstep
    /// (`SimControl::bridged`).
    pub fn linked(&mut self, agents: &mut [ChildProcess]) -> Vec<usize> {
        let bridges = self
            .bridges
            .iter_mut()
            .all(|b| b.child.pid() != 0 && b.child.try_exited().is_none());
        if !bridges {
            return Vec::new();
        }
        self.robots
            .iter()
            .copied()
            .filter(|&k| {
                agents
                    .get_mut(k)
                    .is_some_and(|a| a.pid() != 0 && a.try_exited().is_none())
            })
            .collect()
    }

    /// The sides restarted since the last call (each one a fault), and
    /// when the bridge that was replaced had ended.
    pub fn take_restarted(&mut self) -> Vec<(&'static str, Option<ExitTime>)> {
        std::mem::take(&mut self.restarted)
    }

    fn restart_dead(&mut self) -> Result<(), SpawnError> {
        for i in 0..self.bridges.len() {
            let b = &mut self.bridges[i];
            if b.child.pid() != 0 && b.child.try_exited().is_none() {
                continue;
            }
            if b.started.elapsed() < Duration::from_secs(1) {
                continue;
            }
            let side = b.side;
            let ended = b.child.exit_time();
            let child = self.spawn_bridge(side)?;
            let b = &mut self.bridges[i];
            b.child = child;
            b.started = Instant::now();
            self.restarted.push((side, ended));
            eprintln!(
                "bridge {side} exited; started it again (the remote agents hold still until the link is back)"
            );
        }
        Ok(())
    }

    /// Stops both bridges (after the agents, so their last words cross),
    /// then removes every file of the second host's domain: nothing of a
    /// run is left in /dev/shm afterwards.
    pub fn shutdown(&mut self, grace: Duration) {
        for b in &mut self.bridges {
            b.child.stop(grace);
        }
        if let Err(e) = swarm_msgs::ipc::remove_domain(&self.domain) {
            tracing::warn!(
                "the second host's files ({}) were not all removed: {e}",
                self.domain
            );
        }
    }
}

/// Checks `--remote` against the swarm size.
pub fn check_remote(remote: &[usize], robots: usize) -> Result<(), String> {
    if let Some(k) = remote.iter().find(|&&k| k >= robots) {
        return Err(format!(
            "--remote {k}: the swarm has {robots} robots, ids 0 to {}; pick remote robots among them",
            robots.saturating_sub(1)
        ));
    }
    Ok(())
}
