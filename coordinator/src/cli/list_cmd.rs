//! `coordinator list`: the swarms running on this machine.

use crate::runtime::swarms::list;
use clap::Args;

#[derive(Debug, Clone, Args)]
#[command(after_help = "Examples:\n  coordinator list\n  coordinator list --json")]
pub struct ListArgs {
    /// JSON instead of a table, to FILE (`--json` alone or `--json -`:
    /// standard output).
    #[arg(long, value_name = "FILE", num_args = 0..=1, default_missing_value = "-")]
    pub json: Option<std::path::PathBuf>,
}

pub fn run(args: &ListArgs) -> anyhow::Result<()> {
    let swarms = list()?;
    if let Some(path) = &args.json {
        let mut json = serde_json::to_vec_pretty(&swarms)?;
        json.push(b'\n');
        crate::output::write(path, "the swarm list", &json)?;
        return Ok(());
    }
    if swarms.is_empty() {
        println!("no swarm runs on this machine");
        return Ok(());
    }
    println!(
        "{:<24} {:>6}  {:<15} {:>9}  {:>11} {:>8}",
        "SWARM", "ROBOTS", "STATE", "UPTIME", "COORDINATOR", "SIM"
    );
    let pid = |p: Option<u32>| p.map_or("-".to_string(), |p| p.to_string());
    for s in &swarms {
        println!(
            "{:<24} {:>6}  {:<15} {:>8.0}s  {:>11} {:>8}",
            s.name,
            s.robots,
            s.state,
            s.uptime_s,
            pid(s.coordinator_pid),
            pid(s.sim_pid)
        );
    }
    Ok(())
}
