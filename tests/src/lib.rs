//! Helpers for the end-to-end tests: find the real binaries, run them with a
//! time limit, kill them (and reap them) whatever happens, read what they
//! wrote.
//!
//! - [`paths`]: binaries, the repository, bundled sketches, scratch dirs;
//! - [`guard`]: a child in its own process group, output drained, killed
//!   on drop, failing when anything outlives it;
//! - [`procs`]: live processes in /proc, signals;
//! - [`run`]: the coordinator, to completion or in the background;
//! - [`report`]: a run's JSON report and the checks made on it;
//! - [`watch`]: a running swarm's snapshots, to wait on what robots do.
//! - [`netns`]: network namespaces joined by veth pairs, removed on drop;
//! - [`netem`]: latency and loss on such a link (`tc netem`, or a
//!   userspace wire over TUN where the kernel has no netem).
//! - [`host_domains`]: the iceoryx2 domains hosts leave, removed once
//!   nothing uses them;
//! - [`hosts`]: the hosts tests' coordinator, host and keys.

mod drain;
pub mod guard;
pub mod host_domains;
pub mod hosts;
pub mod netem;
pub mod netns;
pub mod paths;
pub mod procs;
pub mod python;
pub mod report;
pub mod run;
pub mod watch;

pub use guard::{Guard, WaitError};
pub use paths::{bin_dir, binary, letter_a, repo_root, scratch, sketch};
pub use procs::{Process, processes_matching, signal, swarm_process};
pub use report::{
    assert_formed, assert_formed_by, assert_reformed_without, assert_success, assignment, faults,
    read_json,
};
pub use run::{Run, coordinator, run_report};
pub use watch::{Assignments, Snapshots};

use std::sync::{Mutex, MutexGuard};
use std::time::{Duration, Instant, SystemTime};

/// Seconds since the Unix epoch now (the system clock, the one the run
/// report's `*_unix_s` fields use).
pub fn unix_now() -> f64 {
    SystemTime::now()
        .duration_since(SystemTime::UNIX_EPOCH)
        .expect("the clock is past 1970")
        .as_secs_f64()
}

/// One run at a time within a test binary (the machine has two cores and
/// lockstep deadlines must be met): hold this for the whole test. A test
/// that failed while holding it does not block the others.
pub fn serial() -> MutexGuard<'static, ()> {
    static SERIAL: Mutex<()> = Mutex::new(());
    SERIAL.lock().unwrap_or_else(|e| e.into_inner())
}

/// Waits until `cond` holds, up to `limit`; false on time-out.
pub fn wait_until(limit: Duration, mut cond: impl FnMut() -> bool) -> bool {
    let start = Instant::now();
    while start.elapsed() < limit {
        if cond() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    false
}
