//! The processes a coordinator starts: found next to its own executable,
//! each its own OS process, killed and reaped when dropped (no zombies, no
//! orphans left behind by a coordinator that exits normally).
//!
//! Each child's end is timed as it happens, not when the coordinator next
//! looks: [`exit_clock`] waits on every child's pidfd (readable the moment
//! the process ends, before anyone reaps it) and notes the instant.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, OnceLock};
use std::time::{Duration, Instant, SystemTime};

pub use exit_clock::{ExitSource, ExitTime};

/// Why a child process could not be started.
#[derive(Debug, thiserror::Error)]
pub enum SpawnError {
    #[error(
        "cannot find the `{0}` program next to the coordinator ({1}). Build the whole workspace: cargo build --release"
    )]
    NotFound(&'static str, PathBuf),
    #[error("cannot start `{program}`: {source}")]
    Spawn {
        program: String,
        source: std::io::Error,
    },
}

/// The directory holding the `sim` and `agent` executables: the
/// coordinator's own, unless `SKETCHSWARM_BIN_DIR` says otherwise.
pub fn bin_dir() -> PathBuf {
    if let Some(dir) = std::env::var_os("SKETCHSWARM_BIN_DIR") {
        return PathBuf::from(dir);
    }
    std::env::current_exe()
        .ok()
        .and_then(|p| p.parent().map(Path::to_path_buf))
        .unwrap_or_else(|| PathBuf::from("."))
}

/// Path of a sibling program, checked to exist.
pub fn program(name: &'static str) -> Result<PathBuf, SpawnError> {
    let dir = bin_dir();
    let path = dir.join(name);
    if path.is_file() {
        Ok(path)
    } else {
        Err(SpawnError::NotFound(name, dir))
    }
}

/// A started child process. Dropping it sends SIGTERM, waits up to two
/// seconds, then SIGKILLs and reaps it.
pub struct ChildProcess {
    pub label: String,
    child: Option<Child>,
    /// When the process ended, set by the exit clock (pidfd).
    ended: Arc<OnceLock<ExitTime>>,
    /// The exit clock's handle on the pidfd (None: no pidfd, e.g. a kernel
    /// before 5.3; then the first reap times the end).
    watch: Option<exit_clock::Token>,
    /// When [`ChildProcess::try_exited`] first saw the process ended.
    reaped: Option<ExitTime>,
}

/// Marks every descriptor of this process from 3 up close-on-exec, so that
/// a child started next inherits none of them. iceoryx2 opens its files
/// (port tags, node monitors, service records, shared memory) without
/// close-on-exec: without this every agent held the coordinator's, about
/// two per robot of the swarm (N = 100: 200 of an agent's 255; N = 1,000
/// would have been 2,000 per agent, two million in all), and a port tag or
/// node monitor held open by a child keeps its lock, so the coordinator's
/// ports would look alive after it died. Done in the parent, so that
/// `Command::spawn` keeps its posix_spawn fast path (a `pre_exec` closing
/// them in the child forces fork and exec); the flag changes nothing for
/// this process itself.
fn close_on_exec_all() {
    // close_range(2) with CLOSE_RANGE_CLOEXEC (Linux 5.11): one call.
    const CLOSE_RANGE_CLOEXEC: libc::c_uint = 1 << 2;
    // SAFETY: close_range only sets a flag on descriptors of this process.
    if unsafe { libc::close_range(3, libc::c_uint::MAX, CLOSE_RANGE_CLOEXEC as libc::c_int) } == 0 {
        return;
    }
    // An older kernel: one fcntl per open descriptor.
    let Ok(dir) = std::fs::read_dir("/proc/self/fd") else {
        return;
    };
    let fds: Vec<i32> = dir
        .flatten()
        .filter_map(|e| e.file_name().to_str()?.parse().ok())
        .filter(|&fd| fd >= 3)
        .collect();
    for fd in fds {
        // SAFETY: F_GETFD/F_SETFD only read and set the descriptor's flags;
        // a descriptor closed meanwhile makes them fail harmlessly.
        unsafe {
            let flags = libc::fcntl(fd, libc::F_GETFD);
            if flags >= 0 {
                libc::fcntl(fd, libc::F_SETFD, flags | libc::FD_CLOEXEC);
            }
        }
    }
}

impl ChildProcess {
    /// Starts `program` with `args`; its stderr goes to ours (so its error
    /// messages reach the user), stdout is discarded.
    pub fn spawn(label: String, program: &Path, args: &[String]) -> Result<Self, SpawnError> {
        Self::start(label, program, Self::command(program, args))
    }

    /// Like [`spawn`](Self::spawn), but the child inherits no file
    /// descriptor beyond stdin, stdout and stderr: a process standing for
    /// another host must not hold this host's iceoryx2 files open
    /// (iceoryx2 opens some without close-on-exec).
    pub fn spawn_isolated(
        label: String,
        program: &Path,
        args: &[String],
    ) -> Result<Self, SpawnError> {
        Self::spawn_isolated_as(label, program, args, false)
    }

    /// Like [`spawn_isolated`](Self::spawn_isolated), and the child is
    /// SIGKILLed by the kernel when the thread that started it ends
    /// (`PR_SET_PDEATHSIG`), however this process ends: a host's agents and
    /// bridge must not outlive `coordinator host` (its robots would go on
    /// as if the host were alive). Start them from the main thread.
    pub fn spawn_isolated_tied(
        label: String,
        program: &Path,
        args: &[String],
    ) -> Result<Self, SpawnError> {
        Self::spawn_isolated_as(label, program, args, true)
    }

    fn spawn_isolated_as(
        label: String,
        program: &Path,
        args: &[String],
        tied: bool,
    ) -> Result<Self, SpawnError> {
        use std::os::unix::process::CommandExt;
        let mut cmd = Self::command(program, args);
        // SAFETY: between fork and exec only close_range(2), close(2) and
        // prctl(2), all async-signal-safe, run.
        unsafe {
            cmd.pre_exec(move || {
                if libc::close_range(3, libc::c_uint::MAX, 0) != 0 {
                    for fd in 3..65536 {
                        libc::close(fd);
                    }
                }
                if tied {
                    libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL);
                }
                Ok(())
            });
        }
        Self::start(label, program, cmd)
    }

    /// `program args` with stdin and stdout null and stderr shared.
    fn command(program: &Path, args: &[String]) -> Command {
        let mut cmd = Command::new(program);
        cmd.args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::inherit());
        cmd
    }

    fn start(label: String, program: &Path, mut cmd: Command) -> Result<Self, SpawnError> {
        close_on_exec_all();
        let child = cmd.spawn().map_err(|source| SpawnError::Spawn {
            program: program.display().to_string(),
            source,
        })?;
        // Not reaped before this: the pid is still the child's.
        let ended = Arc::new(OnceLock::new());
        let watch = exit_clock::watch(child.id(), Arc::clone(&ended));
        Ok(Self {
            label,
            child: Some(child),
            ended,
            watch,
            reaped: None,
        })
    }

    /// A placeholder for a process this coordinator did not start (an
    /// attached swarm's sim): never reports an exit, has nothing to stop.
    pub fn none(label: String) -> Self {
        Self {
            label,
            child: None,
            ended: Arc::new(OnceLock::new()),
            watch: None,
            reaped: None,
        }
    }

    pub fn pid(&self) -> u32 {
        self.child.as_ref().map_or(0, Child::id)
    }

    /// The exit status if the process has ended (and reaps it).
    pub fn try_exited(&mut self) -> Option<std::process::ExitStatus> {
        let status = self
            .child
            .as_mut()
            .and_then(|c| c.try_wait().ok().flatten())?;
        self.reaped
            .get_or_insert_with(|| ExitTime::now(ExitSource::Reap));
        Some(status)
    }

    /// When the process ended: the instant the kernel said so (its pidfd
    /// turned readable), or, without a pidfd, when [`Self::try_exited`]
    /// first saw it ended. None while it runs (or before anyone looked).
    pub fn exit_time(&self) -> Option<ExitTime> {
        self.ended.get().copied().or(self.reaped)
    }

    /// Sends a signal (e.g. `libc::SIGKILL`) without waiting.
    pub fn signal(&self, signal: i32) {
        if let Some(c) = &self.child {
            // SAFETY: kill(2) on a pid we own; a stale pid is harmless because
            // the child is not reaped until we wait on it.
            unsafe {
                libc::kill(c.id() as libc::pid_t, signal);
            }
        }
    }

    /// SIGTERM, wait up to `grace`, then SIGKILL; always reaps.
    pub fn stop(&mut self, grace: Duration) -> Option<std::process::ExitStatus> {
        let mut child = self.child.take()?;
        if let Ok(Some(status)) = child.try_wait() {
            return Some(status);
        }
        // SAFETY: as in `signal`.
        unsafe {
            libc::kill(child.id() as libc::pid_t, libc::SIGTERM);
        }
        let start = Instant::now();
        while start.elapsed() < grace {
            if let Ok(Some(status)) = child.try_wait() {
                return Some(status);
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        let _ = child.kill();
        child.wait().ok()
    }
}

impl Drop for ChildProcess {
    fn drop(&mut self) {
        self.stop(Duration::from_secs(2));
        if let Some(token) = self.watch.take() {
            exit_clock::forget(token);
        }
    }
}

/// Stops many children at once: SIGTERM to all first, then reaps each, so a
/// large swarm shuts down in one grace period rather than N of them.
pub fn stop_all(children: &mut [ChildProcess], grace: Duration) {
    for c in children.iter() {
        c.signal(libc::SIGTERM);
    }
    let start = Instant::now();
    for c in children.iter_mut() {
        let left = grace.saturating_sub(start.elapsed());
        c.stop(left.max(Duration::from_millis(1)));
    }
}

/// One thread that times every child's end: each child's pidfd
/// (`pidfd_open(2)`, Linux 5.3+) is in one epoll set; it turns readable
/// the moment the process ends (a zombie, not yet reaped), and the thread
/// notes that instant. The supervisor reaps when it next looks, up to a
/// poll period later; the fault report gives both.
mod exit_clock {
    use super::{Arc, Instant, OnceLock, SystemTime};
    use serde::Serialize;
    use std::collections::HashMap;
    use std::os::fd::{AsRawFd, FromRawFd, OwnedFd, RawFd};
    use std::sync::Mutex;

    /// How a child's end was timed.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
    #[serde(rename_all = "lowercase")]
    pub enum ExitSource {
        /// The kernel's exit notification (the pidfd turned readable):
        /// the moment the process ended, within a scheduling delay.
        Pidfd,
        /// The first `waitpid` that found it ended: up to one supervision
        /// poll after the end (no pidfd on this kernel).
        Reap,
    }

    /// When a child process ended, on both clocks.
    #[derive(Debug, Clone, Copy, PartialEq)]
    pub struct ExitTime {
        pub at: Instant,
        /// Seconds since the Unix epoch (the system clock), to compare
        /// with another process's timestamps.
        pub unix_s: f64,
        pub source: ExitSource,
    }

    impl ExitTime {
        pub fn now(source: ExitSource) -> Self {
            Self {
                at: Instant::now(),
                unix_s: unix_now(),
                source,
            }
        }
    }

    /// Seconds since the Unix epoch now.
    pub fn unix_now() -> f64 {
        SystemTime::now()
            .duration_since(SystemTime::UNIX_EPOCH)
            .map_or(0.0, |d| d.as_secs_f64())
    }

    /// A registration with the clock.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
    pub struct Token(u64);

    struct Clock {
        epoll: OwnedFd,
        watched: Mutex<Watched>,
    }

    #[derive(Default)]
    struct Watched {
        next: u64,
        /// Each token's pidfd and where to note the end.
        by_token: HashMap<u64, (OwnedFd, Arc<OnceLock<ExitTime>>)>,
    }

    /// The clock, its thread started on first use; None if epoll is
    /// unavailable.
    fn clock() -> Option<&'static Clock> {
        static CLOCK: OnceLock<Option<Clock>> = OnceLock::new();
        static THREAD: std::sync::Once = std::sync::Once::new();
        let clock: &'static Clock = CLOCK
            .get_or_init(|| {
                // SAFETY: epoll_create1(2) with a valid flag; the result is
                // checked before it is owned.
                let fd = unsafe { libc::epoll_create1(libc::EPOLL_CLOEXEC) };
                if fd < 0 {
                    return None;
                }
                // SAFETY: `fd` is a new descriptor nobody else owns.
                let epoll = unsafe { OwnedFd::from_raw_fd(fd) };
                Some(Clock {
                    epoll,
                    watched: Mutex::new(Watched::default()),
                })
            })
            .as_ref()?;
        THREAD.call_once(|| {
            let _ = std::thread::Builder::new()
                .name("exit-clock".into())
                .spawn(move || clock.run());
        });
        Some(clock)
    }

    impl Clock {
        fn run(&self) {
            let mut events = [libc::epoll_event { events: 0, u64: 0 }; 64];
            loop {
                // SAFETY: the buffer holds 64 events and outlives the call.
                let n = unsafe {
                    libc::epoll_wait(self.epoll.as_raw_fd(), events.as_mut_ptr(), 64, -1)
                };
                if n < 0 {
                    if std::io::Error::last_os_error().kind() == std::io::ErrorKind::Interrupted {
                        continue;
                    }
                    return;
                }
                let ended = ExitTime::now(ExitSource::Pidfd);
                let mut w = self.watched.lock().unwrap_or_else(|e| e.into_inner());
                for e in &events[..n as usize] {
                    let token = e.u64;
                    if let Some((fd, slot)) = w.by_token.remove(&token) {
                        let _ = slot.set(ended);
                        self.remove(&fd);
                    }
                }
            }
        }

        fn remove(&self, fd: &OwnedFd) {
            // SAFETY: removing a descriptor we own from our epoll set.
            unsafe {
                libc::epoll_ctl(
                    self.epoll.as_raw_fd(),
                    libc::EPOLL_CTL_DEL,
                    fd.as_raw_fd(),
                    std::ptr::null_mut(),
                );
            }
        }
    }

    /// Starts timing the end of child `pid` (not reaped yet) into `slot`.
    /// None when there is no pidfd (old kernel) or no epoll.
    pub fn watch(pid: u32, slot: Arc<OnceLock<ExitTime>>) -> Option<Token> {
        let clock = clock()?;
        // SAFETY: pidfd_open(2) on our own unreaped child; the result is
        // checked before it is owned. It is close-on-exec.
        let raw = unsafe { libc::syscall(libc::SYS_pidfd_open, pid as libc::pid_t, 0) };
        if raw < 0 {
            return None;
        }
        // SAFETY: a new descriptor nobody else owns.
        let fd = unsafe { OwnedFd::from_raw_fd(raw as RawFd) };
        let mut w = clock.watched.lock().unwrap_or_else(|e| e.into_inner());
        let token = w.next;
        w.next += 1;
        let mut event = libc::epoll_event {
            events: libc::EPOLLIN as u32,
            u64: token,
        };
        // SAFETY: adding a descriptor we own to our epoll set.
        let added = unsafe {
            libc::epoll_ctl(
                clock.epoll.as_raw_fd(),
                libc::EPOLL_CTL_ADD,
                fd.as_raw_fd(),
                &mut event,
            )
        };
        if added != 0 {
            return None;
        }
        w.by_token.insert(token, (fd, slot));
        Some(Token(token))
    }

    /// Stops timing (the child was reaped and dropped): closes its pidfd
    /// if the clock has not already.
    pub fn forget(token: Token) {
        if let Some(clock) = clock() {
            let mut w = clock.watched.lock().unwrap_or_else(|e| e.into_inner());
            if let Some((fd, _)) = w.by_token.remove(&token.0) {
                clock.remove(&fd);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sh(script: &str) -> ChildProcess {
        ChildProcess::spawn(
            "sh".into(),
            Path::new("/bin/sh"),
            &["-c".to_string(), script.to_string()],
        )
        .expect("sh starts")
    }

    /// The end is timed when it happens, not when someone reaps: a child
    /// that exits at once, reaped 300 ms later, ended well before.
    #[test]
    fn a_childs_end_is_timed_when_it_happens_not_when_reaped() {
        let started = Instant::now();
        let mut child = sh("exit 3");
        std::thread::sleep(Duration::from_millis(300));
        let status = child.try_exited().expect("it has ended");
        let reaped_after = started.elapsed();
        assert_eq!(status.code(), Some(3));
        let end = child.exit_time().expect("timed");
        assert_eq!(end.source, ExitSource::Pidfd);
        let ended_after = end.at.duration_since(started);
        assert!(
            ended_after < Duration::from_millis(150) && reaped_after >= Duration::from_millis(300),
            "ended {ended_after:?}, reaped {reaped_after:?}"
        );
        let unix = exit_clock::unix_now();
        assert!(
            unix - end.unix_s > 0.1 && unix - end.unix_s < 5.0,
            "{end:?}"
        );
    }

    /// A kill is timed at the kill: SIGKILL after 200 ms of sleep.
    #[test]
    fn a_killed_child_ended_when_the_signal_landed() {
        let child = sh("sleep 30");
        std::thread::sleep(Duration::from_millis(200));
        assert!(child.exit_time().is_none(), "it still runs");
        let killed = Instant::now();
        child.signal(libc::SIGKILL);
        let mut child = child;
        let start = Instant::now();
        while child.exit_time().is_none() && start.elapsed() < Duration::from_secs(5) {
            std::thread::sleep(Duration::from_millis(1));
        }
        let end = child
            .exit_time()
            .expect("the clock saw the end without a reap");
        let after = end.at.duration_since(killed);
        assert!(after < Duration::from_millis(50), "{after:?}");
        assert!(child.try_exited().is_some());
        assert_eq!(child.exit_time(), Some(end), "the reap does not move it");
    }
}
