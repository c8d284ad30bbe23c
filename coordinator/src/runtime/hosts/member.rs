//! A host (`coordinator host --connect ENDPOINT`): a machine that joins a
//! coordinator's Zenoh router and runs, in an iceoryx2 domain of its own
//! (`<swarm>-h-<name>`), the agents the coordinator's plan gives it, with
//! its side of their bridge (`bridge --side b --host NAME`).
//!
//! It says hello every 250 ms (name, capacity, each agent's state and
//! deaths), starts an agent again when the plan raises its generation
//! (`run --respawn`), and restarts its bridge if it exits. When the
//! coordinator goes away its agents hold (the bridge keeps them company,
//! no ticks come); a plan of another swarm replaces them, and a release
//! (the run ended) stops them. The agents and the bridge die with the host
//! process, however it ends (`PR_SET_PDEATHSIG`).

use super::protocol::{self, AgentState, Hello, Plan};
use crate::runtime::children::{ChildProcess, SpawnError, program, stop_all};
use bridge::TlsFiles;
use bridge::link::{self, Endpoints, LinkOptions, Mode};
use std::collections::BTreeMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant, SystemTime};
use zenoh::Wait;

/// What `coordinator host` is told.
#[derive(Debug, Clone)]
pub struct HostOptions {
    /// The coordinator's endpoint (`tcp/ADDR:PORT` or `tls/ADDR:PORT`).
    pub connect: String,
    pub name: String,
    pub max_robots: u32,
    pub tls: Option<TlsFiles>,
}

/// Why a host could not run.
#[derive(Debug, thiserror::Error)]
pub enum HostError {
    #[error(transparent)]
    Link(#[from] bridge::LinkError),
    #[error(transparent)]
    Name(#[from] bridge::HostNameError),
    #[error(transparent)]
    Spawn(#[from] SpawnError),
    #[error("cannot install the signal handler: {0}")]
    Signal(std::io::Error),
}

/// The coordinator silent this long: the host says its agents hold.
const COORDINATOR_SILENT: Duration = Duration::from_secs(3);

/// Waiting this long for a first coordinator, the host says so.
const WAIT_NOTICE: Duration = Duration::from_secs(2);

/// One agent the host runs.
struct Agent {
    child: ChildProcess,
    generation: u32,
    running: bool,
}

/// The swarm a host serves now.
struct Active {
    plan: Plan,
    domain: String,
    agents: BTreeMap<u32, Agent>,
    bridge: ChildProcess,
    bridge_started: Instant,
}

/// The host's state.
struct Host {
    opts: HostOptions,
    session: zenoh::Session,
    active: Option<Active>,
    deaths: BTreeMap<u32, u32>,
    started_unix_s: f64,
    /// When the last plan came (None: none yet).
    planned: Option<Instant>,
    said_silent: bool,
}

/// Runs the host until SIGINT or SIGTERM.
pub fn run(opts: HostOptions) -> Result<(), HostError> {
    bridge::check_host_name(&opts.name)?;
    program("agent")?;
    program("bridge")?;
    let stop = Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(sig, Arc::clone(&stop)).map_err(HostError::Signal)?;
    }
    eprintln!(
        "host {}: joining the coordinator at {} (up to {} robots); Ctrl-C stops",
        opts.name, opts.connect, opts.max_robots
    );
    let link = LinkOptions {
        endpoints: Endpoints {
            connect: vec![opts.connect.clone()],
            listen: Vec::new(),
        },
        mode: Mode::Client,
        tls: opts.tls.clone(),
        access_control: None,
    };
    // Until a coordinator listens there, Zenoh's open waits; a signal
    // still stops the host.
    let waiting = || {
        eprintln!(
            "host {}: no coordinator answers at {} yet; waiting for one (start `coordinator run ... --listen` there{})",
            opts.name,
            opts.connect,
            if opts.tls.is_some() {
                ", with the keys this host's were made with"
            } else {
                ""
            }
        )
    };
    let Some(session) = link::open_unless_stopped(&link, &stop, WAIT_NOTICE, waiting)? else {
        eprintln!("host {}: stopping", opts.name);
        return Ok(());
    };
    let plans = link::subscribe(&session, protocol::plan_key(&opts.name))?;
    let mut host = Host {
        opts,
        session,
        active: None,
        deaths: BTreeMap::new(),
        started_unix_s: SystemTime::now()
            .duration_since(SystemTime::UNIX_EPOCH)
            .map_or(0.0, |d| d.as_secs_f64()),
        planned: None,
        said_silent: false,
    };
    let mut said = Instant::now() - protocol::HELLO_PERIOD;
    while !stop.load(Ordering::Relaxed) {
        let mut newest: Option<Plan> = None;
        let _ = link::receive::<()>(&plans, |sample| {
            match protocol::decode::<Plan>(&sample.payload().to_bytes())
                .and_then(|p| p.check(host.opts.max_robots).map(|()| p))
            {
                Ok(p) => newest = Some(p),
                Err(e) => eprintln!("host {}: a plan was refused: {e}", host.opts.name),
            }
            Ok(())
        });
        if let Some(plan) = newest {
            host.heard_plan();
            host.apply(plan)?;
        }
        host.reap();
        host.watch_coordinator();
        if said.elapsed() >= protocol::HELLO_PERIOD {
            host.say_hello();
            said = Instant::now();
        }
    }
    eprintln!("host {}: stopping", host.opts.name);
    host.teardown();
    let _ = host.session.close().wait();
    Ok(())
}

impl Host {
    fn heard_plan(&mut self) {
        if self.said_silent {
            eprintln!("host {}: the coordinator is back", self.opts.name);
            self.said_silent = false;
        }
        self.planned = Some(Instant::now());
    }

    /// Says once when the coordinator has gone silent: the agents hold.
    fn watch_coordinator(&mut self) {
        if let Some(t) = self.planned
            && !self.said_silent
            && self.active.is_some()
            && t.elapsed() > COORDINATOR_SILENT
        {
            eprintln!(
                "host {}: no word from the coordinator for {:.0} s; the agents hold until it is back",
                self.opts.name,
                t.elapsed().as_secs_f64()
            );
            self.said_silent = true;
        }
    }

    /// Makes what runs match `plan`.
    fn apply(&mut self, plan: Plan) -> Result<(), HostError> {
        let same_swarm = self
            .active
            .as_ref()
            .is_some_and(|a| a.plan.swarm == plan.swarm);
        if plan.robots.is_empty() {
            if same_swarm {
                eprintln!(
                    "host {}: released by swarm {}; its agents stop",
                    self.opts.name, plan.swarm
                );
                self.teardown();
            }
            return Ok(());
        }
        if !same_swarm {
            self.teardown();
            self.deaths.clear();
            let domain = format!("{}-h-{}", plan.swarm, self.opts.name);
            eprintln!(
                "host {}: swarm {}, robots {:?}",
                self.opts.name,
                plan.swarm,
                plan.robots.iter().map(|r| r.robot).collect::<Vec<_>>()
            );
            let bridge = self.spawn_bridge(&plan, &domain)?;
            self.active = Some(Active {
                plan: plan.clone(),
                domain,
                agents: BTreeMap::new(),
                bridge,
                bridge_started: Instant::now(),
            });
        }
        let active = self.active.as_mut().expect("just set");
        let ids = |p: &Plan| p.robots.iter().map(|r| r.robot).collect::<Vec<_>>();
        if ids(&active.plan) != ids(&plan) {
            // The robot set changed: the bridge serves the new one.
            active.plan = plan.clone();
            let bridge = self.spawn_bridge(&plan, &self.active.as_ref().expect("set").domain)?;
            let active = self.active.as_mut().expect("set");
            let mut old = std::mem::replace(&mut active.bridge, bridge);
            old.stop(Duration::from_millis(500));
            active.bridge_started = Instant::now();
        }
        let active = self.active.as_mut().expect("set");
        active.plan = plan.clone();
        // Agents no longer planned to run stop.
        let planned: Vec<u32> = plan
            .robots
            .iter()
            .filter(|r| r.run)
            .map(|r| r.robot)
            .collect();
        let gone: Vec<u32> = active
            .agents
            .keys()
            .copied()
            .filter(|k| !planned.contains(k))
            .collect();
        for k in gone {
            if let Some(mut a) = active.agents.remove(&k) {
                a.child.stop(Duration::from_millis(500));
            }
        }
        // Planned agents that do not run start, the first time or when
        // the plan raised their generation.
        for r in plan.robots.iter().filter(|r| r.run) {
            let start = match active.agents.get(&r.robot) {
                None => true,
                Some(a) => !a.running && r.generation > a.generation,
            };
            if start {
                if active.agents.contains_key(&r.robot) {
                    // The dead agent's ports, or the new one cannot take
                    // them (agents do not clean up after others).
                    let node = format!("{}-agent-{}", plan.swarm, r.robot);
                    swarm_msgs::ipc::reclaim_dead_nodes(
                        Some(&active.domain),
                        &node,
                        Duration::from_secs(1),
                    );
                }
                let child = spawn_agent(&plan, &active.domain, r.robot)?;
                active.agents.insert(
                    r.robot,
                    Agent {
                        child,
                        generation: r.generation,
                        running: true,
                    },
                );
            }
        }
        Ok(())
    }

    fn spawn_bridge(&self, plan: &Plan, domain: &str) -> Result<ChildProcess, SpawnError> {
        let remote: Vec<String> = plan.robots.iter().map(|r| r.robot.to_string()).collect();
        let mut args = vec![
            "--swarm".to_string(),
            plan.swarm.clone(),
            "--side".into(),
            "b".into(),
            "--remote".into(),
            remote.join(","),
            "--host".into(),
            self.opts.name.clone(),
            "--client".into(),
            "--connect".into(),
            self.opts.connect.clone(),
            "--domain".into(),
            domain.to_string(),
            // The host, not the bridge, decides when to give up: never.
            "--peer-timeout".into(),
            "86400".into(),
        ];
        if let Some(tls) = &self.opts.tls {
            args.extend(["--keys".into(), tls.dir.display().to_string()]);
        }
        ChildProcess::spawn_isolated_tied("bridge b".into(), &program("bridge")?, &args)
    }

    /// Notes agents that ended, and restarts the bridge if it did.
    fn reap(&mut self) {
        let Some(active) = self.active.as_mut() else {
            return;
        };
        for (&k, a) in &mut active.agents {
            if a.running && a.child.try_exited().is_some() {
                a.running = false;
                *self.deaths.entry(k).or_insert(0) += 1;
                eprintln!("host {}: agent {k} exited", self.opts.name);
            }
        }
        if active.bridge.try_exited().is_some()
            && active.bridge_started.elapsed() > Duration::from_secs(1)
        {
            eprintln!(
                "host {}: its bridge exited; starting it again",
                self.opts.name
            );
            let plan = active.plan.clone();
            let domain = active.domain.clone();
            match self.spawn_bridge(&plan, &domain) {
                Ok(child) => {
                    let active = self.active.as_mut().expect("set");
                    active.bridge = child;
                    active.bridge_started = Instant::now();
                }
                Err(e) => eprintln!("host {}: {e}", self.opts.name),
            }
        }
    }

    fn say_hello(&self) {
        let hello = Hello {
            name: self.opts.name.clone(),
            max_robots: self.opts.max_robots,
            swarm: self.active.as_ref().map(|a| a.plan.swarm.clone()),
            agents: self
                .active
                .as_ref()
                .map(|a| {
                    a.agents
                        .iter()
                        .map(|(&robot, agent)| AgentState {
                            robot,
                            running: agent.running,
                            deaths: self.deaths.get(&robot).copied().unwrap_or(0),
                            generation: agent.generation,
                        })
                        .collect()
                })
                .unwrap_or_default(),
            started_unix_s: self.started_unix_s,
        };
        let _ = self
            .session
            .put(
                protocol::hello_key(&self.opts.name),
                protocol::encode(&hello),
            )
            .wait();
    }

    /// Stops the agents, then the bridge, and removes the domain's files.
    fn teardown(&mut self) {
        let Some(mut active) = self.active.take() else {
            return;
        };
        let mut children: Vec<ChildProcess> = std::mem::take(&mut active.agents)
            .into_values()
            .map(|a| a.child)
            .collect();
        stop_all(&mut children, Duration::from_secs(2));
        active.bridge.stop(Duration::from_secs(2));
        if let Err(e) = swarm_msgs::ipc::remove_domain(&active.domain) {
            tracing::warn!("domain {} not all removed: {e}", active.domain);
        }
    }
}

/// Starts robot `k`'s agent of `plan` in this host's domain.
fn spawn_agent(plan: &Plan, domain: &str, k: u32) -> Result<ChildProcess, SpawnError> {
    let mut args = vec![
        "--swarm".to_string(),
        plan.swarm.clone(),
        "--domain".into(),
        domain.to_string(),
        "--arena".into(),
        plan.arena[0].to_string(),
        plan.arena[1].to_string(),
        "--id".into(),
        k.to_string(),
    ];
    if let Some(law) = &plan.law {
        args.extend(["--law".into(), law.clone()]);
    }
    ChildProcess::spawn_isolated_tied(format!("agent {k}"), &program("agent")?, &args)
}
