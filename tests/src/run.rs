//! Running the coordinator: to completion with captured output, or as a
//! run in the background that writes a report in its own scratch
//! directory.

use crate::guard::Guard;
use crate::paths::{binary, scratch};
use crate::procs::{signal, swarm_process};
use crate::report::read_json;
use crate::unix_now;
use serde_json::Value;
use std::path::PathBuf;
use std::process::{Command, Output, Stdio};
use std::time::Duration;

/// Runs `coordinator ARGS` to completion within `limit`, capturing output.
pub fn coordinator(args: &[&str], limit: Duration) -> Output {
    Guard::spawn(
        Command::new(binary("coordinator"))
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped()),
    )
    .wait_output(limit)
}

/// A coordinator running in the background (`run` or `attach`), writing its
/// report to `DIR/report.json` in a fresh scratch directory; stderr is
/// captured, stdout dropped.
pub struct Run {
    pub guard: Guard,
    /// The scratch directory.
    pub dir: PathBuf,
    pub report: PathBuf,
    swarm: Option<String>,
}

impl Run {
    /// Starts `coordinator ARGS --report DIR/report.json`, DIR being the
    /// scratch directory `name`.
    pub fn start(name: &str, args: &[&str]) -> Self {
        Self::spawn(name, Command::new(binary("coordinator")), args)
    }

    /// [`Run::start`] pinned to CPUs 0 and 1 (`taskset -c 0,1` execs the
    /// coordinator, whose sim and agents inherit the mask): a stress run
    /// as the 2-core machines of the house see it.
    pub fn start_pinned(name: &str, args: &[&str]) -> Self {
        let mut taskset = Command::new("taskset");
        taskset.args(["-c", "0,1"]).arg(binary("coordinator"));
        Self::spawn(name, taskset, args)
    }

    fn spawn(name: &str, mut command: Command, args: &[&str]) -> Self {
        let dir = scratch(name);
        let report = dir.join("report.json");
        let guard = Guard::spawn(
            command
                .args(args)
                .args(["--report", report.to_str().unwrap()])
                .stdout(Stdio::null())
                .stderr(Stdio::piped()),
        );
        let swarm = args
            .windows(2)
            .find(|w| w[0] == "--swarm")
            .map(|w| w[1].to_string());
        Self {
            guard,
            dir,
            report,
            swarm,
        }
    }

    /// The swarm named by `--swarm`.
    pub fn swarm(&self) -> &str {
        self.swarm.as_deref().expect("the run names its swarm")
    }

    /// SIGKILLs agent `k` of the swarm; the moment it sent the signal,
    /// in seconds since the Unix epoch (the clock the report's `*_unix_s`
    /// use).
    pub fn kill_agent(&self, k: usize) -> f64 {
        let pid = swarm_process("agent", self.swarm(), Some(k))
            .unwrap_or_else(|| panic!("agent {k} of {} runs", self.swarm()));
        let at = unix_now();
        signal(pid, libc::SIGKILL);
        at
    }

    /// Waits up to `limit` for the coordinator; the report (which must have
    /// been written) and the output.
    #[track_caller]
    pub fn finish(self, limit: Duration) -> (Value, Output) {
        let out = self.guard.wait_output(limit);
        assert!(
            self.report.exists(),
            "no report; stderr:\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
        (read_json(&self.report), out)
    }
}

/// `coordinator run ARGS` to completion within `limit`, in scratch
/// directory `name`: its report and output.
#[track_caller]
pub fn run_report(name: &str, args: &[&str], limit: Duration) -> (Value, Output) {
    let args = [&["run"], args].concat();
    Run::start(name, &args).finish(limit)
}
