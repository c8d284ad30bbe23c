//! The coordinator's side of the hosts of a run (`run --listen ADDR
//! --hosts N`): a Zenoh router the hosts and the bridges connect to, the
//! wait for the hosts, the placement of robots on them, one `bridge --side
//! a --host NAME` per host next to the sim, each host's plan, and what
//! becomes of a host's robots when the host dies, is cut off or comes back.
//!
//! The session sees a host's robots as agents that are not its children:
//! [`HostSet::take_dead`] hands it the robots whose agent a host reported
//! dead, and every robot of a host lost (silent for `--host-timeout`);
//! [`HostSet::take_back`] the robots of a lost host that came back, their
//! agents running again.

use super::config::{HostsConfig, Wanted};
use super::placement;
use super::protocol::{self, Hello, Plan, PlannedRobot};
use crate::runtime::children::{ChildProcess, SpawnError, program};
use crate::runtime::launch::LaunchConfig;
use bridge::link::{self, Endpoints, Inbox, LinkOptions, Mode};
use bridge::security::{is_loopback, is_tls};
use planner::formation::Formation;
use std::collections::BTreeMap;
use std::time::{Duration, Instant};
use swarm_msgs::Vec2;
use zenoh::Wait;

/// Why the hosts of a run could not be had.
#[derive(Debug, thiserror::Error)]
pub enum HostsError {
    #[error(transparent)]
    Link(#[from] bridge::LinkError),
    #[error(transparent)]
    Spawn(#[from] SpawnError),
    #[error(
        "{joined} of {wanted} hosts joined within {waited_s:.0} s ({names}). Start `coordinator host --connect {endpoint}` on the others (with --keys when the coordinator has them), check the port is open between the machines, or give fewer --hosts"
    )]
    Missing {
        joined: usize,
        wanted: usize,
        waited_s: f64,
        names: String,
        endpoint: String,
    },
    #[error(
        "{joined} of {wanted} hosts holding swarm {swarm} came back within {waited_s:.0} s ({names}). A host keeps a swarm's agents when its coordinator dies and reconnects to the same endpoint: give --listen {endpoint} the endpoint the dead coordinator used, the same --keys, and --hosts the hosts still running (a host restarted since holds nothing to take over)"
    )]
    NotHolding {
        joined: usize,
        wanted: usize,
        waited_s: f64,
        names: String,
        swarm: String,
        endpoint: String,
    },
    #[error("the initial poses for the placement: {0}")]
    Initial(String),
    #[error(
        "--agent-cmd runs the user's program on this machine only: leave it out with --hosts, or give it --agent-robots of robots this machine keeps"
    )]
    AgentCommand,
}

/// One host as the coordinator knows it.
struct Member {
    name: String,
    /// Its robots, and the generation each should run.
    robots: BTreeMap<usize, u32>,
    /// Robots whose agent is wanted running (an agent that died without
    /// --respawn is not).
    wanted: BTreeMap<usize, bool>,
    /// Deaths of each robot's agent the host reported so far.
    deaths: BTreeMap<usize, u32>,
    started_unix_s: f64,
    heard: Instant,
    last: Option<Hello>,
    /// The robots it had when it was lost (None: not lost).
    lost: Option<Vec<usize>>,
    bridge: ChildProcess,
    bridge_started: Instant,
}

/// The hosts of a run.
pub struct HostSet {
    session: zenoh::Session,
    hellos: Inbox,
    members: Vec<Member>,
    swarm: String,
    local_domain: Option<String>,
    arena: [f64; 2],
    law: Option<String>,
    /// Where the bridges on this machine reach the router.
    local_endpoint: String,
    timeout: Duration,
    plans_sent: Instant,
    dead: Vec<usize>,
    back: Vec<usize>,
    /// Robot k's part: 0 this machine, i + 1 the i-th host.
    part_of: Vec<usize>,
    /// The crossing edges last reported.
    reported: Option<(usize, usize)>,
}

/// A host not heard for this long (4 hellos) no longer has its robots
/// waited for by a lockstep sim ([`HostSet::linked`]): while its link is
/// down the local robots go on, as they do in realtime. Well above the
/// hello's delays across a slow, lossy link (p99 0.3 s at 20 ms and 1%
/// loss each way); `--host-timeout` then decides when it is lost.
const QUIET: Duration = Duration::from_secs(1);

/// A free TCP port on 127.0.0.1.
fn free_port() -> Result<u16, SpawnError> {
    let no_port = |source| SpawnError::Spawn {
        program: "coordinator (no free port on 127.0.0.1)".into(),
        source,
    };
    let listener = std::net::TcpListener::bind("127.0.0.1:0").map_err(no_port)?;
    listener.local_addr().map(|a| a.port()).map_err(no_port)
}

impl HostSet {
    /// Opens the router, waits for the hosts, places the robots, starts a
    /// bridge per host and hands each host its plan. None without hosts.
    pub fn start(launch: &LaunchConfig) -> Result<Option<Self>, HostsError> {
        let Some(cfg) = &launch.hosts else {
            return Ok(None);
        };
        if launch.agents.command.is_some() && launch.agents.robots.is_empty() {
            return Err(HostsError::AgentCommand);
        }
        let mut set = Self::open(launch, cfg)?;
        let joined = set.wait_for_hosts(cfg, None)?;
        set.place(launch, joined)?;
        set.send_plans();
        Ok(Some(set))
    }

    /// `coordinator attach` with hosts: the swarm's coordinator died and
    /// its hosts hold their agents. Opens the router on the endpoint the
    /// dead one used, waits for the hosts whose hello names this swarm,
    /// keeps on each the robots it already runs (each at the generation it
    /// runs), starts a bridge per host and sends the plans: for the same
    /// swarm a host lets its agents go on. None without hosts.
    pub fn adopt(launch: &LaunchConfig) -> Result<Option<Self>, HostsError> {
        let Some(cfg) = &launch.hosts else {
            return Ok(None);
        };
        let mut set = Self::open(launch, cfg)?;
        let joined = set.wait_for_hosts(cfg, Some(&launch.swarm))?;
        for hello in joined {
            let mut robots = BTreeMap::new();
            let mut wanted = BTreeMap::new();
            for a in &hello.agents {
                let k = a.robot as usize;
                if k < set.part_of.len() && !set.owns(k) {
                    robots.insert(k, a.generation);
                    wanted.insert(k, a.running);
                }
            }
            set.enrol(hello, robots, wanted)?;
        }
        set.send_plans();
        Ok(Some(set))
    }

    /// The router, listening for hosts, and the subscription to their
    /// hellos; no member yet.
    fn open(launch: &LaunchConfig, cfg: &HostsConfig) -> Result<Self, HostsError> {
        program("bridge")?;
        let (listen, local_endpoint) = Self::endpoints(cfg)?;
        let session = link::open(&LinkOptions {
            endpoints: Endpoints {
                connect: Vec::new(),
                listen,
            },
            mode: Mode::Router,
            tls: cfg.tls.clone(),
            access_control: cfg
                .tls
                .as_ref()
                .and_then(|t| t.hosts.as_deref())
                .map(super::access::access_control),
        })?;
        let hellos = link::subscribe(&session, protocol::every_hello())?;
        Ok(Self {
            session,
            hellos,
            members: Vec::new(),
            swarm: launch.swarm.clone(),
            local_domain: launch.domain.clone(),
            arena: [launch.arena.width(), launch.arena.height()],
            law: launch.agents.law.clone(),
            local_endpoint,
            timeout: cfg.timeout,
            plans_sent: Instant::now(),
            dead: Vec::new(),
            back: Vec::new(),
            part_of: vec![0; launch.robots],
            reported: None,
        })
    }

    /// The router's listening endpoints, and the one the bridges on this
    /// machine connect to (plain TCP on the loopback).
    fn endpoints(cfg: &HostsConfig) -> Result<(Vec<String>, String), HostsError> {
        if is_loopback(&cfg.listen) && !is_tls(&cfg.listen) {
            return Ok((vec![cfg.listen.clone()], cfg.listen.clone()));
        }
        let local = format!("tcp/127.0.0.1:{}", free_port()?);
        Ok((vec![cfg.listen.clone(), local.clone()], local))
    }

    /// Waits until the wanted hosts said hello (with `serving`, only hosts
    /// whose hello names that swarm); returns their hellos, in the order
    /// of `--hosts NAMES` (or of joining).
    fn wait_for_hosts(
        &mut self,
        cfg: &HostsConfig,
        serving: Option<&str>,
    ) -> Result<Vec<Hello>, HostsError> {
        let start = Instant::now();
        let mut joined: Vec<Hello> = Vec::new();
        match serving {
            None => eprintln!(
                "waiting up to {:.0} s for {} host(s) on {}: start `coordinator host --connect {}{}` on each",
                cfg.wait.as_secs_f64(),
                cfg.wanted.count(),
                cfg.listen,
                reachable(&cfg.listen),
                if cfg.tls.is_some() {
                    " --keys DIR (a copy of the keys' host/)"
                } else {
                    ""
                }
            ),
            Some(swarm) => eprintln!(
                "waiting up to {:.0} s on {} for {} host(s) still holding swarm {swarm}",
                cfg.wait.as_secs_f64(),
                cfg.listen,
                cfg.wanted.count(),
            ),
        }
        while joined.len() < cfg.wanted.count() && start.elapsed() < cfg.wait {
            let _ = link::receive::<()>(&self.hellos, |sample| {
                if let Some(h) = accept_hello(&sample)
                    && cfg.wanted.admits(&h.name)
                    && serving.is_none_or(|s| h.swarm.as_deref() == Some(s))
                    && !joined.iter().any(|j| j.name == h.name)
                    && joined.len() < cfg.wanted.count()
                {
                    eprintln!(
                        "host {} joined (takes up to {} robots)",
                        h.name, h.max_robots
                    );
                    joined.push(h);
                }
                Ok(())
            });
        }
        if joined.len() < cfg.wanted.count() {
            let names: Vec<&str> = joined.iter().map(|h| h.name.as_str()).collect();
            let names = match &cfg.wanted {
                Wanted::Names(want) => {
                    let missing: Vec<&str> = want
                        .iter()
                        .map(String::as_str)
                        .filter(|w| !names.contains(w))
                        .collect();
                    format!("missing: {}", missing.join(", "))
                }
                Wanted::Count(_) if names.is_empty() => "none joined".into(),
                Wanted::Count(_) => format!("joined: {}", names.join(", ")),
            };
            if let Some(swarm) = serving {
                return Err(HostsError::NotHolding {
                    joined: joined.len(),
                    wanted: cfg.wanted.count(),
                    waited_s: start.elapsed().as_secs_f64(),
                    names,
                    swarm: swarm.to_string(),
                    endpoint: cfg.listen.clone(),
                });
            }
            return Err(HostsError::Missing {
                joined: joined.len(),
                wanted: cfg.wanted.count(),
                waited_s: start.elapsed().as_secs_f64(),
                names,
                endpoint: reachable(&cfg.listen),
            });
        }
        if let Wanted::Names(order) = &cfg.wanted {
            joined.sort_by_key(|h| order.iter().position(|n| *n == h.name));
        }
        Ok(joined)
    }

    /// Where the robots start (the sim's own generator, or the CSV).
    fn initial_positions(launch: &LaunchConfig) -> Result<Vec<Vec2>, HostsError> {
        let poses = match &launch.initial {
            Some(path) => {
                let text = std::fs::read_to_string(path)
                    .map_err(|e| HostsError::Initial(format!("{}: {e}", path.display())))?;
                sim::initial::read_poses_csv(&text)
                    .map_err(|e| HostsError::Initial(e.to_string()))?
            }
            None => sim::initial::random_poses(launch.robots, &launch.arena, 0.2, launch.seed)
                .map_err(|e| HostsError::Initial(e.to_string()))?,
        };
        Ok(poses.iter().map(|p| Vec2::new(p[0], p[1])).collect())
    }

    /// Where each robot will be once the first formation holds: its target
    /// or parking spot in the plan the run will make from `start` (the
    /// same planner on the same poses), or where it starts if that plan
    /// fails here.
    fn destinations(cfg: &HostsConfig, start: &[Vec2]) -> Vec<Vec2> {
        let Some((targets, params)) = &cfg.shape else {
            return start.to_vec();
        };
        let Ok(f) = planner::formation::plan_formation(targets, start, &[], params) else {
            return start.to_vec();
        };
        let mut at = start.to_vec();
        for (t, &k) in f.robot_for_target.iter().enumerate() {
            if let (Some(slot), Some(p)) = (at.get_mut(k), f.placed.get(t)) {
                *slot = *p;
            }
        }
        for &(k, spot) in &f.parking {
            if let Some(slot) = at.get_mut(k) {
                *slot = spot;
            }
        }
        at
    }

    /// Spreads the robots over this machine and the hosts (see
    /// `placement.rs`: patches of the planned shape) and starts each
    /// host's bridge.
    fn place(&mut self, launch: &LaunchConfig, joined: Vec<Hello>) -> Result<(), HostsError> {
        let mut start = Self::initial_positions(launch)?;
        start.resize(launch.robots, Vec2::zeros());
        let positions = match &launch.hosts {
            Some(cfg) => Self::destinations(cfg, &start),
            None => start,
        };
        // Robots the user's command drives stay here.
        let movable: Vec<usize> = (0..launch.robots)
            .filter(|&k| !launch.agents.runs_command(k) && !launch.remote.contains(&k))
            .collect();
        let caps: Vec<usize> = joined.iter().map(|h| h.max_robots as usize).collect();
        let sizes = placement::shares(movable.len(), &caps);
        let subset: Vec<Vec2> = movable.iter().map(|&k| positions[k]).collect();
        let parts = placement::partition(&subset, &sizes);
        for (i, hello) in joined.into_iter().enumerate() {
            let robots: Vec<usize> = parts[i + 1].iter().map(|&j| movable[j]).collect();
            let planned = robots.iter().map(|&k| (k, 0)).collect();
            let wanted = robots.iter().map(|&k| (k, true)).collect();
            self.enrol(hello, planned, wanted)?;
        }
        Ok(())
    }

    /// Makes `hello`'s host a member running `robots` (each at its
    /// generation) with `wanted` telling which agents should run, and
    /// starts its bridge.
    fn enrol(
        &mut self,
        hello: Hello,
        robots: BTreeMap<usize, u32>,
        wanted: BTreeMap<usize, bool>,
    ) -> Result<(), HostsError> {
        let part = self.members.len() + 1;
        for &k in robots.keys() {
            self.part_of[k] = part;
        }
        let label: Vec<String> = robots.keys().map(usize::to_string).collect();
        eprintln!(
            "host {}: robots {}",
            hello.name,
            if label.is_empty() {
                "none".to_string()
            } else {
                label.join(", ")
            }
        );
        let mut m = Member {
            name: hello.name.clone(),
            robots,
            wanted,
            deaths: BTreeMap::new(),
            started_unix_s: hello.started_unix_s,
            heard: Instant::now(),
            last: None,
            lost: None,
            bridge: ChildProcess::none(String::new()),
            bridge_started: Instant::now(),
        };
        // Deaths before this coordinator heard it are not ours to count.
        for a in &hello.agents {
            m.deaths.insert(a.robot as usize, a.deaths);
        }
        m.last = Some(hello);
        if !m.robots.is_empty() {
            m.bridge = self.spawn_bridge(&m)?;
        }
        self.members.push(m);
        Ok(())
    }

    /// `bridge --side a --host NAME` for member `m`'s robots, next to the sim.
    fn spawn_bridge(&self, m: &Member) -> Result<ChildProcess, SpawnError> {
        let remote: Vec<String> = m.robots.keys().map(usize::to_string).collect();
        let mut args = vec![
            "--swarm".to_string(),
            self.swarm.clone(),
            "--side".into(),
            "a".into(),
            "--remote".into(),
            remote.join(","),
            "--host".into(),
            m.name.clone(),
            "--client".into(),
            "--connect".into(),
            self.local_endpoint.clone(),
        ];
        if let Some(d) = &self.local_domain {
            args.extend(["--domain".into(), d.clone()]);
        }
        // Tied to this process (PR_SET_PDEATHSIG): it reaches its host
        // only through this process's router, so once the coordinator is
        // gone it is useless, and it holds the ports of the host's robots
        // that `coordinator attach` starts a new bridge on. Started from
        // the thread that runs the session (`run`, `demo`, `attach`: the
        // main thread), which lives as long as the bridge is needed.
        ChildProcess::spawn_isolated_tied(
            format!("bridge a (host {})", m.name),
            &program("bridge")?,
            &args,
        )
    }

    /// Whether robot `k`'s agent runs on a host.
    pub fn owns(&self, k: usize) -> bool {
        self.host_of(k).is_some()
    }

    /// The name of the host that runs robot `k`.
    pub fn host_of(&self, k: usize) -> Option<&str> {
        self.members
            .iter()
            .find(|m| m.robots.contains_key(&k))
            .map(|m| m.name.as_str())
    }

    fn plan_for(&self, m: &Member) -> Plan {
        Plan {
            swarm: self.swarm.clone(),
            robots: m
                .robots
                .iter()
                .map(|(&k, &generation)| PlannedRobot {
                    robot: k as u32,
                    generation,
                    run: m.wanted.get(&k).copied().unwrap_or(false),
                })
                .collect(),
            arena: self.arena,
            law: self.law.clone(),
        }
    }

    fn send_plans(&mut self) {
        for m in &self.members {
            let plan = self.plan_for(m);
            let _ = self
                .session
                .put(protocol::plan_key(&m.name), protocol::encode(&plan))
                .wait();
        }
        self.plans_sent = Instant::now();
    }

    /// Reads the hosts' hellos, re-sends the plans, restarts a dead bridge,
    /// and notes dead agents, lost hosts and hosts back.
    pub fn supervise(&mut self) {
        let mut hellos = Vec::new();
        let _ = link::drain::<()>(&self.hellos, |s| {
            if let Some(h) = accept_hello(&s) {
                hellos.push(h);
            }
            Ok(())
        });
        for h in hellos {
            self.on_hello(h);
        }
        for i in 0..self.members.len() {
            self.check_lost(i);
            self.check_bridge(i);
        }
        if self.plans_sent.elapsed() >= protocol::PLAN_PERIOD {
            self.send_plans();
        }
    }

    fn on_hello(&mut self, h: Hello) {
        let Some(m) = self.members.iter_mut().find(|m| m.name == h.name) else {
            return;
        };
        m.heard = Instant::now();
        if h.started_unix_s != m.started_unix_s {
            eprintln!("host {} was restarted", m.name);
            m.started_unix_s = h.started_unix_s;
            m.deaths.clear();
        }
        let serving = h.swarm.as_deref() == Some(self.swarm.as_str());
        if serving {
            for a in &h.agents {
                let k = a.robot as usize;
                if !m.robots.contains_key(&k) {
                    continue;
                }
                let seen = m.deaths.entry(k).or_insert(0);
                if a.deaths > *seen {
                    *seen = a.deaths;
                    if m.lost.is_none() && m.wanted.get(&k).copied().unwrap_or(false) {
                        eprintln!("host {}: agent {k} died", m.name);
                        m.wanted.insert(k, false);
                        self.dead.push(k);
                    }
                }
            }
        }
        if let Some(lost) = &m.lost {
            let running = serving
                && lost
                    .iter()
                    .all(|&k| h.agent(k as u32).is_some_and(|a| a.running));
            if running {
                eprintln!(
                    "host {} is back; its robots {:?} rejoin the formation",
                    m.name, lost
                );
                self.back.extend(lost.iter().copied());
                m.lost = None;
            }
        }
        m.last = Some(h);
    }

    fn check_lost(&mut self, i: usize) {
        let m = &mut self.members[i];
        if m.lost.is_some() || m.robots.is_empty() || m.heard.elapsed() < self.timeout {
            return;
        }
        let robots: Vec<usize> = m
            .wanted
            .iter()
            .filter(|(_, w)| **w)
            .map(|(&k, _)| k)
            .collect();
        eprintln!(
            "host {} lost (silent for {:.1} s, --host-timeout): its robots {:?} stop; the rest re-form",
            m.name,
            m.heard.elapsed().as_secs_f64(),
            robots
        );
        self.dead.extend(robots.iter().copied());
        m.lost = Some(robots);
    }

    fn check_bridge(&mut self, i: usize) {
        let m = &mut self.members[i];
        if m.robots.is_empty() || m.bridge.try_exited().is_none() {
            return;
        }
        if m.bridge_started.elapsed() < Duration::from_secs(1) {
            return;
        }
        eprintln!("bridge a of host {} exited; starting it again", m.name);
        match self.spawn_bridge(&self.members[i]) {
            Ok(child) => {
                let m = &mut self.members[i];
                m.bridge = child;
                m.bridge_started = Instant::now();
            }
            Err(e) => eprintln!(
                "bridge a of host {} could not start: {e}",
                self.members[i].name
            ),
        }
    }

    /// The robots whose agents run on a host and live as far as this
    /// coordinator knows: the host is heard (within [`QUIET`]) and not
    /// lost, its hello for this swarm says the agent runs, the coordinator
    /// wants it running, and the host's bridge here runs. The sim waits
    /// for exactly these in lockstep (`SimControl::bridged`).
    pub fn linked(&mut self) -> Vec<usize> {
        let quiet = QUIET.min(self.timeout);
        let mut linked = Vec::new();
        for m in &mut self.members {
            if m.lost.is_some() || m.heard.elapsed() >= quiet || m.bridge.try_exited().is_some() {
                continue;
            }
            let Some(h) = m
                .last
                .as_ref()
                .filter(|h| h.swarm.as_deref() == Some(self.swarm.as_str()))
            else {
                continue;
            };
            linked.extend(m.robots.keys().copied().filter(|&k| {
                m.wanted.get(&k).copied().unwrap_or(false)
                    && h.agent(k as u32).is_some_and(|a| a.running)
            }));
        }
        linked
    }

    /// Robots whose agent a host reported dead, or whose host was lost,
    /// since the last call.
    pub fn take_dead(&mut self) -> Vec<usize> {
        std::mem::take(&mut self.dead)
    }

    /// Robots of a lost host that came back, running again.
    pub fn take_back(&mut self) -> Vec<usize> {
        std::mem::take(&mut self.back)
    }

    /// Has robot `k`'s host start its agent again (`--respawn`): a higher
    /// generation in the next plan. A lost host starts it when back.
    pub fn respawn(&mut self, k: usize) {
        for m in &mut self.members {
            if let Some(g) = m.robots.get_mut(&k) {
                *g += 1;
                m.wanted.insert(k, true);
            }
        }
        self.send_plans();
    }

    /// Prints how many edges of `formation`'s graph cross hosts (once per
    /// change).
    pub fn report_edges(&mut self, formation: &Formation) {
        let counts = placement::crossing_edges(formation, &self.part_of);
        if self.reported == Some(counts) {
            return;
        }
        self.reported = Some(counts);
        eprintln!(
            "placement: {} of {} graph edges cross hosts",
            counts.0, counts.1
        );
    }

    /// Releases the hosts (their agents stop), stops the bridges, closes
    /// the router.
    pub fn shutdown(&mut self, grace: Duration) {
        for _ in 0..3 {
            for m in &self.members {
                let release = Plan::release(&self.swarm);
                let _ = self
                    .session
                    .put(protocol::plan_key(&m.name), protocol::encode(&release))
                    .wait();
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        for m in &mut self.members {
            m.bridge.stop(grace);
        }
        let _ = self.session.close().wait();
    }
}

/// The endpoint as a host writes it: a wildcard listening address
/// (0.0.0.0, [::]) becomes "ADDRESS-OF-THIS-MACHINE".
fn reachable(listen: &str) -> String {
    listen
        .replace("/0.0.0.0:", "/ADDRESS-OF-THIS-MACHINE:")
        .replace("/[::]:", "/ADDRESS-OF-THIS-MACHINE:")
}

/// A hello from the link, checked against the host name in its key.
fn accept_hello(sample: &zenoh::sample::Sample) -> Option<Hello> {
    let key = sample.key_expr().as_str();
    let name = key
        .strip_prefix(protocol::ROOT)?
        .strip_prefix('/')?
        .strip_suffix("/hello")?;
    let hello: Hello = match protocol::decode(&sample.payload().to_bytes()) {
        Ok(h) => h,
        Err(e) => {
            tracing::warn!("a hello on {key} refused: {e}");
            return None;
        }
    };
    match hello.check(name) {
        Ok(()) => Some(hello),
        Err(e) => {
            tracing::warn!("a hello on {key} refused: {e}");
            None
        }
    }
}
