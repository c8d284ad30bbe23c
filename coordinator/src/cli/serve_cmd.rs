//! `coordinator serve`: the sketch page with a live swarm behind it.

use super::values;
use crate::runtime::launch::LaunchConfig;
use crate::web::swarm::SwarmConfig;
use crate::web::upload::Planner;
use crate::web::{ServeConfig, serve};
use clap::Args;
use planner::formation::FormationParams;
use planner::graph::{GraphKind, GraphParams};
use planner::targets::TargetParams;
use std::io::Write;
use std::net::SocketAddr;
use std::path::PathBuf;
use swarm_msgs::{Arena, Law};

#[derive(Debug, Clone, Args)]
#[command(
    after_help = "Examples:\n  coordinator serve                 # then open http://127.0.0.1:8080/\n  coordinator serve --robots 20 --study study-dir\n  coordinator serve --record runs/   # one MCAP per formation: coordinator replay runs/formation-0001.mcap\n  coordinator serve --agent-cmd \"$PWD/.venv/bin/python examples/python/paper_law.py\"   # Python agents behind the page"
)]
pub struct ServeArgs {
    /// Robots in the swarm (N): at most this many targets per drawing.
    #[arg(long, default_value_t = 12)]
    pub robots: usize,
    /// Address to listen on. Anything but a loopback address lets other
    /// computers move the robots.
    #[arg(long, default_value = "127.0.0.1:8080")]
    pub bind: SocketAddr,
    /// Study mode: instructions, drawings, the SUS questionnaire; every
    /// submission and answer is stored under this directory.
    #[arg(long)]
    pub study: Option<PathBuf>,
    /// Minimum distance between targets, metres (the paper's 0.35).
    #[arg(long, default_value_t = 0.35, allow_negative_numbers = true)]
    pub d_min: f64,
    /// Seed of the robots' random starting poses.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Swarm name (services live under it); default: unique per server.
    #[arg(long)]
    pub swarm: Option<String>,
    /// Give a formation up after this many seconds.
    #[arg(long, default_value_t = 120.0, value_parser = values::seconds, allow_negative_numbers = true)]
    pub max_form_time: f64,
    /// Formation graph.
    #[arg(long, value_enum, default_value_t = GraphKind::DelaunayKnn)]
    pub graph: GraphKind,
    /// Control method: guarded (the shape placed with the assignment, never
    /// mirrored) or paper (the paper's).
    #[arg(long, value_enum, default_value_t = Law::Guarded)]
    pub law: Law,
    /// Record every formation into this directory, one MCAP file each
    /// (formation-0001.mcap, ...): `coordinator replay` and Foxglove open
    /// them. Made if missing.
    #[arg(long, value_name = "DIR")]
    pub record: Option<PathBuf>,
    #[command(flatten)]
    pub agents: super::agent_args::AgentArgs,
}

impl ServeArgs {
    fn config(&self) -> anyhow::Result<ServeConfig> {
        anyhow::ensure!(
            (1..=swarm_msgs::limits::MAX_ROBOTS).contains(&self.robots),
            "--robots must be between 1 and {} (it is the number of robots in the swarm)",
            swarm_msgs::limits::MAX_ROBOTS
        );
        anyhow::ensure!(
            self.d_min.is_finite() && self.d_min > 0.0,
            "--d-min must be a positive distance in metres (the paper uses 0.35), not {}",
            self.d_min
        );
        anyhow::ensure!(
            self.max_form_time.is_finite() && self.max_form_time > 0.0,
            "--max-form-time must be a positive number of seconds"
        );
        let arena = Arena::default();
        let formation = FormationParams {
            law: self.law,
            graph: GraphParams::with_kind(self.graph),
            arena,
            ..FormationParams::default()
        };
        let targets = TargetParams {
            d_min: self.d_min,
            max_targets: self.robots,
            arena,
            margin: formation.margin,
            ..TargetParams::default()
        };
        Ok(ServeConfig {
            swarm: SwarmConfig {
                launch: LaunchConfig {
                    swarm: self
                        .swarm
                        .clone()
                        .unwrap_or_else(|| format!("serve{}", std::process::id())),
                    robots: self.robots,
                    seed: self.seed,
                    initial: None,
                    arena,
                    mode: "realtime".into(),
                    domain: None,
                    remote: Vec::new(),
                    hosts: None,
                    agents: self.agents.programs(self.robots, &[])?,
                },
                formation,
                hold_s: 1.0,
                max_form_time_s: self.max_form_time,
                record_dir: self.record.clone(),
            },
            planner: Planner {
                targets,
                formation,
                limits: Planner::web_limits(),
            },
            bind: self.bind,
            study: self.study.clone(),
        })
    }
}

/// Runs the server until Ctrl-C; prints `listening on http://ADDR/` on
/// stdout once the page can be opened.
pub fn run(args: &ServeArgs) -> anyhow::Result<()> {
    let cfg = args.config()?;
    if let Some(dir) = &args.record {
        // Said now, not after the first drawing.
        crate::web::recordings::Recordings::open(dir)?;
        eprintln!(
            "recording every formation into {} (one MCAP file each)",
            dir.display()
        );
    }
    eprintln!(
        "starting {} robots (one sim and {} agent processes, realtime)...",
        args.robots, args.robots
    );
    let study = cfg.study.clone();
    serve(cfg, |addr| {
        println!("listening on http://{addr}/");
        let _ = std::io::stdout().flush();
        eprintln!("open http://{addr}/ in a browser; Ctrl-C stops the robots and the server");
        if let Some(dir) = &study {
            eprintln!(
                "study mode: submissions and answers go to {} (`coordinator study report {}` summarises them)",
                dir.display(),
                dir.display()
            );
        }
    })?;
    eprintln!("stopped");
    Ok(())
}
