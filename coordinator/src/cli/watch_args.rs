//! What `echo` and `hz` share: which swarm, which topic, and Ctrl-C.

use crate::runtime::swarms::list;
use crate::runtime::topic::{Topic, TopicReader};
use clap::Args;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use swarm_msgs::Names;

/// The swarm and the topic a watching command reads.
#[derive(Debug, Clone, Args)]
pub struct WatchArgs {
    /// The swarm (`coordinator list` shows the names); may be left out when
    /// exactly one swarm runs on this machine.
    #[arg(long)]
    pub swarm: Option<String>,
    /// What to read: robot/K/sensor (robot K's own pose, proximity reading
    /// and neighbours' poses), robot/K/pose (its own pose alone),
    /// robot/K/cmd, robot/K/assignment, robot/K/held, sim/tick or
    /// sim/stepped.
    pub topic: String,
}

impl WatchArgs {
    /// The swarm to read: the one named, or the only one running.
    pub fn swarm(&self) -> anyhow::Result<String> {
        if let Some(s) = &self.swarm {
            return Ok(s.clone());
        }
        let running = list()?;
        match running.as_slice() {
            [one] => Ok(one.name.clone()),
            [] => anyhow::bail!("no swarm runs on this machine: start one (coordinator demo)"),
            many => anyhow::bail!(
                "{} swarms run on this machine ({}): say which with --swarm NAME",
                many.len(),
                many.iter()
                    .map(|s| s.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        }
    }

    /// The topic, opened.
    pub fn open(&self) -> anyhow::Result<TopicReader> {
        let topic: Topic = self.topic.parse()?;
        let swarm = self.swarm()?;
        let names = Names::new(&swarm)?;
        Ok(TopicReader::open(&names, topic, &self.topic)?)
    }
}

/// Set by SIGINT or SIGTERM.
pub fn stop_flag() -> anyhow::Result<Arc<AtomicBool>> {
    let stop = Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(sig, Arc::clone(&stop))?;
    }
    Ok(stop)
}
