//! Which program drives each robot: the Rust agent with a law of its own
//! (`--agent-law`), or a user's command, e.g. a Python agent (`--agent-cmd`
//! for the robots `--agent-robots` names), for `run` and `serve` alike.

use crate::runtime::launch::AgentPrograms;
use clap::Args;

#[derive(Debug, Clone, Default, Args)]
pub struct AgentArgs {
    /// The law every Rust agent runs (agent --law; --law still picks the
    /// planner's method): paper, guarded, rendezvous (the example law,
    /// examples/laws/rendezvous.rs) or assigned (the default).
    #[arg(long, value_name = "NAME", value_parser = agent::laws::known_name)]
    pub agent_law: Option<String>,
    /// Run this command as the robots' processes instead of the Rust agent
    /// (e.g. "$PWD/.venv/bin/python examples/python/paper_law.py"): started
    /// as `sh -c 'exec CMD'` (one program and its arguments) with
    /// SKETCHSWARM_SWARM, SKETCHSWARM_ROBOT, SKETCHSWARM_ARENA ("W H") and
    /// PYTHONPATH (the repository's python/ first) set; see docs/python.md.
    #[arg(long, value_name = "CMD")]
    pub agent_cmd: Option<String>,
    /// The robots --agent-cmd drives (e.g. 0,3,5, or all); the others run
    /// the Rust agent. Default: all.
    #[arg(long, value_name = "K1,K2,...|all", requires = "agent_cmd", value_parser = agent_robots)]
    pub agent_robots: Option<AgentRobots>,
}

/// `--agent-robots`: every robot, or a list.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum AgentRobots {
    All,
    Some(Vec<usize>),
}

fn agent_robots(s: &str) -> Result<AgentRobots, String> {
    if s == "all" {
        return Ok(AgentRobots::All);
    }
    s.split(',')
        .map(|k| {
            k.trim()
                .parse::<usize>()
                .map_err(|_| format!("{k:?} is not a robot id: give ids like 0,3,5 (or all)"))
        })
        .collect::<Result<Vec<_>, _>>()
        .map(AgentRobots::Some)
}

impl AgentArgs {
    /// The programs of a swarm of `robots`, `remote` of them on a second
    /// host: the ids checked against both.
    pub fn programs(&self, robots: usize, remote: &[usize]) -> anyhow::Result<AgentPrograms> {
        let listed = match &self.agent_robots {
            Some(AgentRobots::Some(list)) => list.clone(),
            _ => Vec::new(),
        };
        if let Some(k) = listed.iter().find(|&&k| k >= robots) {
            anyhow::bail!(
                "--agent-robots {k}: the swarm has robots 0 to {}; give ids below --robots {robots}",
                robots - 1
            );
        }
        if self.agent_cmd.is_some() {
            let driven = |k: &usize| listed.is_empty() || listed.contains(k);
            if let Some(k) = remote.iter().find(|k| driven(k)) {
                anyhow::bail!(
                    "robot {k} is both --remote and driven by --agent-cmd: a command runs on this host; leave it out of one of them"
                );
            }
        }
        Ok(AgentPrograms {
            law: self.agent_law.clone(),
            command: self.agent_cmd.clone(),
            robots: listed,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn robots_are_checked_against_the_swarm_and_the_remote_host() {
        let args = |cmd: Option<&str>, robots: Option<AgentRobots>| AgentArgs {
            agent_law: None,
            agent_cmd: cmd.map(str::to_string),
            agent_robots: robots,
        };
        let p = args(Some("python3 law.py"), Some(AgentRobots::Some(vec![0, 3])))
            .programs(7, &[])
            .unwrap();
        assert!(p.runs_command(3) && !p.runs_command(1));
        let all = args(Some("python3 law.py"), Some(AgentRobots::All));
        assert!(all.programs(7, &[]).unwrap().runs_command(6));
        let e = args(Some("x"), Some(AgentRobots::Some(vec![7])))
            .programs(7, &[])
            .unwrap_err();
        assert!(e.to_string().contains("robots 0 to 6"), "{e}");
        let e = all.programs(7, &[4]).unwrap_err();
        assert!(e.to_string().contains("both --remote"), "{e}");
        assert!(agent_robots("0, 2").is_ok() && agent_robots("a").is_err());
        assert!(!args(None, None).programs(7, &[]).unwrap().runs_command(0));
    }
}
