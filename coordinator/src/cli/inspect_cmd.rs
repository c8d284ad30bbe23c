//! `coordinator inspect --swarm NAME`: the services of a running swarm and
//! the processes attached to each.

use crate::runtime::inspect::inspect;
use clap::Args;
use swarm_msgs::Names;

#[derive(Debug, Clone, Args)]
#[command(
    after_help = "Examples:\n  coordinator inspect --swarm run4242\n  coordinator inspect --swarm run4242 --json"
)]
pub struct InspectArgs {
    /// The swarm to look at.
    #[arg(long)]
    pub swarm: String,
    /// JSON instead of a table, to FILE (`--json` alone or `--json -`:
    /// standard output).
    #[arg(long, value_name = "FILE", num_args = 0..=1, default_missing_value = "-")]
    pub json: Option<std::path::PathBuf>,
}

pub fn run(args: &InspectArgs) -> anyhow::Result<()> {
    let names = Names::new(&args.swarm)?;
    let services = inspect(&names, None)?;
    if let Some(path) = &args.json {
        let mut json = serde_json::to_vec_pretty(&services)?;
        json.push(b'\n');
        crate::output::write(path, "the swarm's services", &json)?;
        return Ok(());
    }
    if services.is_empty() {
        println!("no services for swarm {:?}: is it running?", args.swarm);
    }
    for s in &services {
        println!("{}  [{}]", s.service, s.nodes.join(", "));
    }
    Ok(())
}
