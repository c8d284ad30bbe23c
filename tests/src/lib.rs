//! Helpers for the end-to-end tests: find the real binaries, run them with a
//! time limit, kill them (and reap them) whatever happens.

use std::path::PathBuf;
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

/// The directory of the workspace's binaries (target/debug or
/// target/release, next to the test executable's `deps/`), unless
/// `SKETCHSWARM_BIN_DIR` says otherwise.
pub fn bin_dir() -> PathBuf {
    if let Some(dir) = std::env::var_os("SKETCHSWARM_BIN_DIR") {
        return PathBuf::from(dir);
    }
    let exe = std::env::current_exe().expect("the test knows its own path");
    let deps = exe.parent().expect("tests live in target/<profile>/deps");
    deps.parent().expect("deps has a parent").to_path_buf()
}

/// Path of a workspace binary; panics with the command to build it.
pub fn binary(name: &str) -> PathBuf {
    let path = bin_dir().join(name);
    assert!(
        path.is_file(),
        "{} is missing: run `cargo build --workspace --bins` first (scripts/test.sh does)",
        path.display()
    );
    path
}

/// The repository root.
pub fn repo_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ is inside the repository")
        .to_path_buf()
}

/// A fresh, empty scratch directory for one test.
pub fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sketchswarm-e2e-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir is writable");
    dir
}

/// A child started in its own process group; when dropped (or timed out)
/// the whole group, the coordinator and every sim and agent it started, is
/// killed with SIGKILL and reaped, so a failing test leaves nothing running.
pub struct Guard(pub Option<Child>);

impl Guard {
    /// Starts `cmd` as the leader of a new process group.
    pub fn spawn(cmd: &mut Command) -> Self {
        use std::os::unix::process::CommandExt;
        Self(Some(
            cmd.stdin(Stdio::null())
                .process_group(0)
                .spawn()
                .expect("the binary starts"),
        ))
    }

    fn kill_group(pid: u32) {
        // SAFETY: kill(2) on the process group this guard created.
        unsafe {
            libc::kill(-(pid as libc::pid_t), libc::SIGKILL);
        }
    }

    pub fn pid(&self) -> u32 {
        self.0.as_ref().map_or(0, Child::id)
    }

    /// Waits up to `limit`; on time-out kills the process and panics.
    pub fn wait_output(mut self, limit: Duration) -> Output {
        let mut child = self.0.take().expect("not yet waited");
        let start = Instant::now();
        loop {
            match child.try_wait() {
                Ok(Some(_)) => return child.wait_with_output().expect("output readable"),
                Ok(None) if start.elapsed() < limit => {
                    std::thread::sleep(Duration::from_millis(50))
                }
                _ => {
                    Self::kill_group(child.id());
                    let out = child.wait_with_output().expect("output readable");
                    panic!(
                        "timed out after {limit:?}; stderr:\n{}",
                        String::from_utf8_lossy(&out.stderr)
                    );
                }
            }
        }
    }
}

impl Drop for Guard {
    fn drop(&mut self) {
        if let Some(mut c) = self.0.take() {
            Self::kill_group(c.id());
            let _ = c.wait();
        }
    }
}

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

/// Reads a JSON file written by a run.
pub fn read_json(path: &std::path::Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("{} not written: {e}", path.display()));
    serde_json::from_str(&text).expect("valid JSON")
}

/// Pids of live processes whose command line contains `needle`.
pub fn processes_matching(needle: &str) -> Vec<u32> {
    let mut out = Vec::new();
    let Ok(dir) = std::fs::read_dir("/proc") else {
        return out;
    };
    for entry in dir.flatten() {
        let Ok(pid) = entry.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        let Ok(cmdline) = std::fs::read(entry.path().join("cmdline")) else {
            continue;
        };
        let cmdline = String::from_utf8_lossy(&cmdline).replace('\0', " ");
        let state = std::fs::read_to_string(entry.path().join("stat")).unwrap_or_default();
        let zombie = state.split(") ").nth(1).is_some_and(|s| s.starts_with('Z'));
        if cmdline.contains(needle) && !zombie {
            out.push(pid);
        }
    }
    out
}

/// Pid of the live process whose program name is `program` and whose
/// arguments contain `--swarm SWARM` (and `--id ID` when given).
pub fn swarm_process(program: &str, swarm: &str, id: Option<usize>) -> Option<u32> {
    for entry in std::fs::read_dir("/proc").ok()?.flatten() {
        let Ok(pid) = entry.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        let Ok(raw) = std::fs::read(entry.path().join("cmdline")) else {
            continue;
        };
        let args: Vec<String> = raw
            .split(|b| *b == 0)
            .map(|a| String::from_utf8_lossy(a).into_owned())
            .collect();
        let is_program = args
            .first()
            .is_some_and(|a| a.rsplit('/').next() == Some(program));
        let has = |flag: &str, value: &str| args.windows(2).any(|w| w[0] == flag && w[1] == value);
        let state = std::fs::read_to_string(entry.path().join("stat")).unwrap_or_default();
        let zombie = state.split(") ").nth(1).is_some_and(|s| s.starts_with('Z'));
        if is_program
            && !zombie
            && has("--swarm", swarm)
            && id.is_none_or(|k| has("--id", &k.to_string()))
        {
            return Some(pid);
        }
    }
    None
}

/// Sends `signal` to `pid`.
pub fn signal(pid: u32, signal: i32) {
    // SAFETY: kill(2) with a pid read from /proc; at worst it is gone.
    unsafe {
        libc::kill(pid as libc::pid_t, signal);
    }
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
