//! `coordinator attach`: a new coordinator takes over a swarm whose
//! coordinator died. The agents kept their assignments and held the
//! formation; each echoes the assignment it holds on `robot/K/held`, so the
//! new coordinator rebuilds the formation from what it observes.

use super::faults::DeadNodeWatch;
use super::launch::{LaunchConfig, Swarm};
use super::ports::Ports;
use super::session::{Session, SessionError};
use crate::plan::Vec2;
use crate::plan::formation::{Formation, FormationParams, LawChoice};
use std::collections::BTreeMap;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};
use swarm_msgs::{Assignment, Law, Names, Role, ipc};

/// Why the swarm could not be taken over.
#[derive(Debug, thiserror::Error)]
pub enum AttachError {
    #[error(transparent)]
    Session(#[from] SessionError),
    #[error(
        "no sim of swarm {0:?} is publishing: is the swarm running? (coordinator inspect --swarm {0})"
    )]
    NoSim(String),
    #[error("the agents of swarm {0:?} hold no formation to supervise")]
    NoFormation(String),
}

/// Rebuilds the formation from the agents' echoes (robot -> assignment).
fn rebuild(held: &BTreeMap<u32, Assignment>, params: &FormationParams) -> Option<Formation> {
    let members: Vec<&Assignment> = held
        .values()
        .filter(|a| a.role() == Some(Role::Formation))
        .collect();
    let n = members.iter().map(|a| a.target_index as usize + 1).max()?;
    let mut placed = vec![[f64::NAN; 2]; n];
    let mut robot_for_target = vec![usize::MAX; n];
    let mut edges = Vec::new();
    for a in &members {
        let i = a.target_index as usize;
        placed[i] = a.target;
        robot_for_target[i] = a.robot as usize;
    }
    let target_of: BTreeMap<u32, usize> = members
        .iter()
        .map(|a| (a.robot, a.target_index as usize))
        .collect();
    for a in &members {
        let i = a.target_index as usize;
        for nb in a.neighbours() {
            if let Some(&j) = target_of.get(&nb.robot)
                && i < j
            {
                edges.push((i, j, nb.desired_distance));
            }
        }
    }
    // A target whose robot's echo is missing cannot be supervised.
    if robot_for_target.contains(&usize::MAX) {
        return None;
    }
    let first = members[0];
    let parking = held
        .values()
        .filter(|a| a.role() == Some(Role::Park))
        .map(|a| (a.robot as usize, a.target))
        .collect();
    Some(Formation {
        epoch: held.values().map(|a| a.epoch).max().unwrap_or(0),
        law: match first.law() {
            Some(Law::Paper) => LawChoice::Paper,
            _ => LawChoice::Guarded,
        },
        targets: placed.clone(),
        placed,
        edges,
        robot_for_target,
        parking,
        routes: held
            .values()
            .filter(|a| a.route_len > 0)
            .map(|a| (a.robot as usize, a.route().to_vec()))
            .collect(),
        rotation_deg: 0.0,
        arena: params.arena,
        gain: first.gain,
        displacement_gain: first.displacement_gain,
        max_speed: first.max_speed,
    })
}

impl Session {
    /// Takes over the running swarm `launch.swarm`.
    pub fn attach(mut launch: LaunchConfig, params: FormationParams) -> Result<Self, AttachError> {
        let started = Instant::now();
        let names = Names::new(&launch.swarm).map_err(SessionError::from)?;
        let mut ports =
            Ports::open(&names, 0, launch.domain.as_deref()).map_err(SessionError::from)?;
        let mut first = None;
        while started.elapsed() < Duration::from_secs(10) && first.is_none() {
            first = ports.next_snapshot(Duration::from_millis(100));
        }
        let first = first.ok_or_else(|| AttachError::NoSim(launch.swarm.clone()))?;
        launch.robots = first.poses.len();
        launch.mode = if first.status.mode == 1 {
            "realtime"
        } else {
            "lockstep"
        }
        .into();
        ports
            .open_assignments(launch.robots)
            .map_err(SessionError::from)?;
        let mut subs = Vec::new();
        for k in 0..launch.robots as u32 {
            let s = ipc::held(&ports.node, &names, k)
                .map_err(|e| SessionError::from(super::ports::PortsError::from(e)))?;
            if let Ok(sub) = s.subscriber_builder().create() {
                subs.push((k, sub));
            }
        }
        // Agents re-send their echo every second.
        let mut held = BTreeMap::new();
        let wait = Instant::now();
        while wait.elapsed() < Duration::from_secs(4) && held.len() < launch.robots {
            for (k, sub) in &subs {
                while let Ok(Some(a)) = sub.receive() {
                    if a.robot == *k && a.validate().is_ok() {
                        held.insert(*k, *a);
                    }
                }
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        let formation = rebuild(&held, &params)
            .ok_or_else(|| AttachError::NoFormation(launch.swarm.clone()))?;
        let epoch = formation.epoch;
        let targets: Vec<Vec2> = formation
            .placed
            .iter()
            .map(|q| Vec2::new(q[0], q[1]))
            .collect();
        let mut alive = vec![false; launch.robots];
        for k in held.keys() {
            alive[*k as usize] = true;
        }
        eprintln!(
            "attached to swarm {:?}: {} robots, {} in the formation (epoch {epoch})",
            launch.swarm,
            launch.robots,
            formation.robot_for_target.len()
        );
        let swarm = Swarm::adopted(&launch);
        let session = Session {
            ports,
            swarm,
            params,
            epoch,
            formation: Some(formation),
            last: first,
            stop: Arc::new(AtomicBool::new(false)),
            started,
            startup: started.elapsed(),
            alive,
            faults: Vec::new(),
            respawn: false,
            targets,
            dead_watch: DeadNodeWatch::new(&names, Duration::from_millis(100)),
            sim_down: None,
            launch,
        };
        session.install_signal_handlers()?;
        Ok(session)
    }
}
