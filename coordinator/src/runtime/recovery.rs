//! What a dead process of the swarm means, as the session applies it: a
//! dead agent is found through iceoryx2 (its node turns Dead, or the
//! coordinator reaped its process), its resources are reclaimed and the
//! session re-forms without it (or, with `--respawn`, starts it again); a
//! dead sim is restarted from the last poses (`--respawn`) or waited for.

use super::children::ExitTime;
use super::faults::{DeadNodeWatch, DetectedBy};
use super::launch::{LaunchConfig, LaunchError, Swarm};
use super::ports::{Ports, Snapshot};
use std::time::{Duration, Instant};
use swarm_msgs::Names;

/// How long a run waits for a sim that died (and was not restarted by us)
/// to come back before giving up.
pub const SIM_WAIT: Duration = Duration::from_secs(60);

/// An agent found dead.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeadAgent {
    pub robot: usize,
    /// Its node's resources were reclaimed.
    pub cleaned: bool,
    /// What found it: its node listed dead, or the reap of its process.
    pub by: DetectedBy,
    /// When its process ended (None: not our child, or not yet reaped).
    pub exited: Option<ExitTime>,
}

/// The sim as the session sees it.
#[derive(Debug)]
pub enum SimState {
    Running,
    /// Down and not back yet.
    Down,
    /// Snapshots flow again (the first one).
    Back(Snapshot),
    /// Down for longer than [`SIM_WAIT`].
    GaveUp(String),
    /// It exited just now (its exit status, and when it ended).
    Died(String, Option<ExitTime>),
}

/// The recovery policy's own state.
pub struct Recovery {
    dead_watch: DeadNodeWatch,
    /// When the sim process was seen gone (None: it runs).
    sim_down: Option<Instant>,
    /// The pid of our sim child already reported dead: once it was not
    /// restarted by us, a sim started by hand stands in for it, and the
    /// dead child must not be reported again.
    reported_sim: Option<u32>,
    /// Restart dead agents and a dead sim instead of going on without them.
    pub respawn: bool,
}

impl Recovery {
    pub fn new(names: &Names) -> Self {
        Self {
            dead_watch: DeadNodeWatch::new(names, Duration::from_millis(100)),
            sim_down: None,
            reported_sim: None,
            respawn: false,
        }
    }

    /// Whether the sim is down (supervision waits for it).
    pub fn sim_down(&self) -> bool {
        self.sim_down.is_some()
    }

    /// The agents of robots still counted `alive` that died since the last
    /// look: reaped children, and agents whose iceoryx2 node is dead.
    pub fn dead_agents(
        &mut self,
        swarm: &mut Swarm,
        ports: &Ports,
        alive: &[bool],
    ) -> Vec<DeadAgent> {
        // Reap exited agents (so their node locks are released).
        let mut exited: Vec<(usize, Option<ExitTime>)> = Vec::new();
        let mut running = vec![false; alive.len()];
        for (k, child) in swarm.agents.iter_mut().enumerate() {
            if child.try_exited().is_some() {
                if alive[k] {
                    exited.push((k, child.exit_time()));
                }
            } else {
                running[k] = true;
            }
        }
        let mut dead: Vec<(usize, bool, DetectedBy)> = self
            .dead_watch
            .poll(&ports.node)
            .into_iter()
            .map(|(k, cleaned)| (k, cleaned, DetectedBy::Node))
            .collect();
        // A dead node of a robot whose (restarted) agent process runs is the
        // previous instance's: reclaimed above, not a new fault.
        dead.retain(|(k, ..)| *k < alive.len() && alive[*k] && !running[*k]);
        // A child we reaped is dead even if another process's clean-up
        // already removed its node (iceoryx2 reclaims dead nodes whenever a
        // node is created), so the node list never showed it.
        for &(k, _) in &exited {
            if !dead.iter().any(|(d, ..)| *d == k) {
                dead.push((k, true, DetectedBy::Reap));
            }
        }
        // Agents on hosts (`--hosts`): what their host reported, or all
        // of a host lost.
        if let Some(hosts) = swarm.hosts.as_mut() {
            hosts.supervise();
            for k in hosts.take_dead() {
                if k < alive.len() && alive[k] && !dead.iter().any(|(d, ..)| *d == k) {
                    dead.push((k, true, DetectedBy::Host));
                }
            }
        }
        dead.into_iter()
            .map(|(robot, cleaned, by)| DeadAgent {
                robot,
                cleaned,
                by,
                exited: exited
                    .iter()
                    .find(|(k, _)| *k == robot)
                    .and_then(|(_, t)| *t),
            })
            .collect()
    }

    /// Whether the sim runs, came back, or just died.
    pub fn sim_state(&mut self, swarm: &mut Swarm, ports: &Ports) -> SimState {
        if let Some(since) = self.sim_down {
            // Back when snapshots flow again.
            if let Some(s) = ports.next_snapshot(Duration::from_millis(50)) {
                self.sim_down = None;
                return SimState::Back(s);
            }
            if since.elapsed() > SIM_WAIT {
                return SimState::GaveUp(format!(
                    "no sim came back within {} s",
                    SIM_WAIT.as_secs()
                ));
            }
            return SimState::Down;
        }
        match swarm.sim.try_exited() {
            Some(status) if self.reported_sim != Some(swarm.sim.pid()) => {
                self.sim_down = Some(Instant::now());
                self.reported_sim = Some(swarm.sim.pid());
                SimState::Died(status.to_string(), swarm.sim.exit_time())
            }
            _ => SimState::Running,
        }
    }

    /// After the sim died: saves the last poses and restarts it from them
    /// (`--respawn`), or says how to start one by hand. Either way the new
    /// sim goes on from the last step seen (`sim --start-step`), so
    /// simulated times, and the schedule's moments still ahead
    /// (`pause_at`), keep their meaning.
    pub fn restart_sim(
        &mut self,
        swarm: &mut Swarm,
        launch: &LaunchConfig,
        last: &Snapshot,
        pause_at: &[f64],
        status: &str,
    ) -> Result<(), LaunchError> {
        let poses = save_last_poses(launch, last);
        match poses {
            Some(poses) if self.respawn => {
                eprintln!("the sim exited ({status}); restarting it from the last poses");
                swarm.respawn_sim(&poses, last.status.step, pause_at)?;
            }
            _ => {
                // The same world as ours: swarm, domain, arena, mode, clock.
                let domain = launch
                    .domain
                    .as_ref()
                    .map_or(String::new(), |d| format!(" --domain {d}"));
                let initial =
                    poses.map_or(String::new(), |p| format!(" --initial {}", p.display()));
                eprintln!(
                    "the sim exited ({status}); the agents hold still. Start a sim to go on: \
                     sim --swarm {}{domain} --robots {} --arena {} {} --mode {}{initial} --start-step {}",
                    launch.swarm,
                    launch.robots,
                    launch.arena.width(),
                    launch.arena.height(),
                    launch.mode,
                    last.status.step
                );
            }
        }
        Ok(())
    }
}

/// Writes the last poses where a restarted sim reads them (`sim
/// --initial`): a name of our own in the temporary directory, a fresh file
/// renamed over it, never written through a link someone planted there.
/// None (the reason printed) when it cannot be written.
pub fn save_last_poses(launch: &LaunchConfig, last: &Snapshot) -> Option<std::path::PathBuf> {
    let poses = std::env::temp_dir().join(format!("sketchswarm-{}-poses.csv", launch.swarm));
    let mut csv = String::from("x,y,theta\n");
    for p in &last.poses {
        csv.push_str(&format!("{},{},{}\n", p.x, p.y, p.theta));
    }
    match crate::output::write_private(&poses, "the last poses", csv.as_bytes()) {
        Ok(()) => Some(poses),
        Err(e) => {
            eprintln!("{e}");
            None
        }
    }
}
