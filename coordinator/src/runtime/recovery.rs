//! What the coordinator does when a process of its swarm dies: a dead agent
//! is detected through iceoryx2 (its node turns Dead), its resources are
//! reclaimed and the survivors re-form (or, with `--respawn`, the agent is
//! started again and rejoins); a dead sim is restarted from the last poses
//! (`--respawn`) or waited for.

use super::faults::FaultRecord;
use super::report::write_atomically;
use super::session::{Session, SessionError};
use std::time::{Duration, Instant};

/// How long a run waits for a sim that died (and was not restarted by us)
/// to come back before giving up.
pub const SIM_WAIT: Duration = Duration::from_secs(60);

impl Session {
    fn wall_s(&self) -> f64 {
        self.started.elapsed().as_secs_f64()
    }

    /// Checks for dead agents and a dead sim; re-forms when needed.
    pub(super) fn handle_faults(&mut self) -> Result<(), SessionError> {
        self.handle_sim()?;
        self.handle_bridges();
        // Reap exited agents (so their node locks are released) and note when.
        let mut exited = Vec::new();
        let mut running = vec![false; self.alive.len()];
        for (k, child) in self.swarm.agents.iter_mut().enumerate() {
            if child.try_exited().is_some() {
                if self.alive[k] {
                    exited.push(k);
                }
            } else {
                running[k] = true;
            }
        }
        let mut dead: Vec<(usize, bool)> = self.dead_watch.poll(&self.ports.node);
        // A dead node of a robot whose (restarted) agent process runs is the
        // previous instance's: reclaimed above, not a new fault.
        dead.retain(|(k, _)| *k < self.alive.len() && self.alive[*k] && !running[*k]);
        // A child we reaped is dead even if another process's clean-up
        // already removed its node (iceoryx2 reclaims dead nodes whenever a
        // node is created), so the node list never showed it.
        for &k in &exited {
            if !dead.iter().any(|(d, _)| *d == k) {
                dead.push((k, true));
            }
        }
        if dead.is_empty() {
            return Ok(());
        }
        for &(k, cleaned) in &dead {
            self.alive[k] = false;
            tracing::warn!(
                "agent {k} died (iceoryx2 reports its node dead); re-forming without it"
            );
            eprintln!("agent {k} died; the swarm re-forms without it");
            self.faults.push(FaultRecord {
                process: "agent".into(),
                robot: Some(k),
                exited_wall_s: exited.contains(&k).then(|| self.wall_s()),
                detected_wall_s: self.wall_s(),
                detected_sim_s: self.last.status.time_s,
                cleaned,
                reconverged_sim_s: None,
                reconverged_wall_s: None,
                respawned: false,
            });
        }
        if self.respawn {
            for &(k, _) in &dead {
                self.swarm.respawn_agent(k)?;
                self.alive[k] = true;
                if let Some(f) = self.faults.iter_mut().rev().find(|f| f.robot == Some(k)) {
                    f.respawned = true;
                }
                eprintln!("agent {k} restarted; it rejoins the formation");
            }
        }
        self.reform()?;
        Ok(())
    }

    /// A dead sim: restart it from the last poses (`--respawn`) or wait for
    /// one to be started by hand.
    fn handle_sim(&mut self) -> Result<(), SessionError> {
        if let Some(since) = self.sim_down {
            // Back when snapshots flow again.
            if let Some(s) = self.ports.next_snapshot(Duration::from_millis(50)) {
                eprintln!("the sim is back at step {}; the run goes on", s.status.step);
                self.last = s;
                self.sim_down = None;
                self.ports.control(swarm_msgs::SimCommand::Run);
            } else if since.elapsed() > SIM_WAIT {
                return Err(SessionError::SimExited(format!(
                    "no sim came back within {} s",
                    SIM_WAIT.as_secs()
                )));
            }
            return Ok(());
        }
        let Some(status) = self.swarm.sim.try_exited() else {
            return Ok(());
        };
        let poses =
            std::env::temp_dir().join(format!("sketchswarm-{}-poses.csv", self.launch.swarm));
        let mut csv = String::from("x,y,theta\n");
        for p in &self.last.poses {
            csv.push_str(&format!("{},{},{}\n", p.x, p.y, p.theta));
        }
        let wrote = write_atomically(&poses, csv.as_bytes()).is_ok();
        self.faults.push(FaultRecord {
            process: "sim".into(),
            robot: None,
            exited_wall_s: Some(self.wall_s()),
            detected_wall_s: self.wall_s(),
            detected_sim_s: self.last.status.time_s,
            cleaned: false,
            reconverged_sim_s: None,
            reconverged_wall_s: None,
            respawned: self.respawn,
        });
        self.sim_down = Some(Instant::now());
        if self.respawn && wrote {
            eprintln!("the sim exited ({status}); restarting it from the last poses");
            self.swarm.respawn_sim(&poses)?;
        } else {
            eprintln!(
                "the sim exited ({status}); the agents hold still. Start a sim to go on: \
                 sim --swarm {} --robots {} --initial {}",
                self.launch.swarm,
                self.launch.robots,
                poses.display()
            );
        }
        Ok(())
    }

    /// Marks every fault not yet re-converged as re-converged now.
    pub fn mark_reconverged(&mut self, sim_s: f64) {
        let wall = self.wall_s();
        for f in &mut self.faults {
            if f.reconverged_sim_s.is_none() {
                f.reconverged_sim_s = Some(sim_s);
                f.reconverged_wall_s = Some(wall);
            }
        }
    }
}
