//! What the hosts tests share (`tests/tests/hosts*.rs`): keys from
//! `coordinator keys init`, the coordinator in namespace A listening on
//! mutual TLS, `coordinator host` in another namespace, and waits on what
//! they print. Every process is a [`Guard`], killed on drop.

use crate::netns::{Net, Ns};
use crate::{Guard, Snapshots, binary, letter_a, read_json, scratch};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::mpsc::Receiver;
use std::time::{Duration, Instant};

/// The coordinator's port, inside namespace A.
pub const PORT: u16 = 7447;
/// How long a run may take.
pub const RUN_LIMIT: Duration = Duration::from_secs(150);

/// `coordinator keys init` into a fresh scratch directory: one
/// certificate all hosts share, `DIR/host`.
pub fn keys(name: &str) -> PathBuf {
    keys_for(name, &[])
}

/// `coordinator keys init DIR --hosts NAMES` (a certificate per host,
/// `DIR/host-NAME`; none given: the shared `DIR/host`) into a fresh
/// scratch directory.
pub fn keys_for(name: &str, hosts: &[&str]) -> PathBuf {
    let dir = scratch(&format!("{name}_keys")).join("keys");
    let mut cmd = Command::new(binary("coordinator"));
    cmd.args(["keys", "init"]).arg(&dir);
    if !hosts.is_empty() {
        cmd.args(["--hosts", &hosts.join(",")]);
    }
    let out = cmd.output().expect("coordinator runs");
    assert!(
        out.status.success(),
        "keys init: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    dir
}

/// The TLS endpoint of the coordinator in namespace A.
pub fn endpoint(net: &Net) -> String {
    format!("tls/{}:{PORT}", net.hub().addr)
}

/// `coordinator run ARGS --listen tls/192.0.2.1:7447 --keys ... --report
/// DIR/report.json` in namespace A; the guard and the report's path.
pub fn coordinator(net: &Net, keys: &Path, name: &str, args: &[&str]) -> (Guard, PathBuf) {
    coordinator_cmd(net, keys, name, "run", args)
}

/// `coordinator SUBCOMMAND ARGS --listen tls/192.0.2.1:7447 --keys ...
/// --report DIR/report.json` in namespace A (`run`, `attach`).
pub fn coordinator_cmd(
    net: &Net,
    keys: &Path,
    name: &str,
    subcommand: &str,
    args: &[&str],
) -> (Guard, PathBuf) {
    let report = scratch(name).join("report.json");
    let guard = Guard::spawn(
        net.hub()
            .command(binary("coordinator"))
            .arg(subcommand)
            .args(args)
            .args(["--listen", &endpoint(net), "--keys"])
            .arg(keys.join("coordinator"))
            .arg("--report")
            .arg(&report)
            .stdout(Stdio::null())
            .stderr(Stdio::piped()),
    );
    (guard, report)
}

/// `coordinator host --keys HOSTKEYS --max-robots MAX` in namespace `ns`,
/// connecting to A, with no `--name`: as the README's "Two machines" has
/// it, the host's name comes from its keys (`keys init --hosts`).
pub fn keyed_host(net: &Net, ns: &Ns, host_keys: &Path, max: u32) -> Guard {
    Guard::spawn(
        ns.command(binary("coordinator"))
            .args(["host", "--connect", &endpoint(net), "--keys"])
            .arg(host_keys)
            .args(["--max-robots", &max.to_string()])
            .stdout(Stdio::null())
            .stderr(Stdio::piped()),
    )
}

/// `coordinator host --name NAME --max-robots MAX` in namespace `ns`,
/// connecting to A with the host keys.
pub fn host(net: &Net, ns: &Ns, keys: &Path, name: &str, max: u32) -> Guard {
    Guard::spawn(
        ns.command(binary("coordinator"))
            .args(["host", "--connect", &endpoint(net), "--keys"])
            .arg(keys.join("host"))
            .args(["--name", name, "--max-robots", &max.to_string()])
            .stdout(Stdio::null())
            .stderr(Stdio::piped()),
    )
}

/// Waits up to `limit` for a line of `lines` containing `needle`; the
/// line, or a panic that shows what came.
#[track_caller]
pub fn wait_line(lines: &Receiver<String>, needle: &str, limit: Duration) -> String {
    let start = Instant::now();
    let mut seen = Vec::new();
    while start.elapsed() < limit {
        if let Ok(line) = lines.recv_timeout(Duration::from_millis(100)) {
            if line.contains(needle) {
                return line;
            }
            seen.push(line);
        }
    }
    panic!(
        "no line with {needle:?} within {limit:?}; saw:\n{}",
        seen.join("\n")
    );
}

/// Starts host "b" (up to 3 robots) in the second namespace and waits
/// until it names the robots of `swarm` it was handed: the host and that
/// line (`robots_of` reads it).
pub fn host_b_joined(net: &Net, keys: &Path, swarm: &str) -> (Guard, String) {
    let b = host(net, &net.spaces[1], keys, "b", 3);
    let line = wait_line(
        &b.stderr_lines(),
        &format!("swarm {swarm}, robots"),
        Duration::from_secs(60),
    );
    (b, line)
}

/// The robots a host line `host b: swarm S, robots [2, 3, 5]` names.
pub fn robots_of(line: &str) -> Vec<u64> {
    let list = line.rsplit('[').next().unwrap_or("").trim_end_matches(']');
    list.split(',')
        .filter_map(|r| r.trim().parse().ok())
        .collect()
}

/// The network namespace of process `pid` (`net:[INODE]`).
pub fn netns_of(pid: u32) -> String {
    std::fs::read_link(format!("/proc/{pid}/ns/net"))
        .map(|p| p.display().to_string())
        .unwrap_or_default()
}

/// Waits for the coordinator, its report (which must exist) and stderr.
#[track_caller]
pub fn finish(guard: Guard, report: &Path) -> (Value, String) {
    let out = guard.wait_output(RUN_LIMIT);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(report.exists(), "no report; stderr:\n{stderr}");
    (read_json(report), stderr)
}

/// Whether every robot of `robots` is halted (no command for 0.5 s).
pub fn halted(s: &crate::watch::Snapshot, robots: &[u64]) -> bool {
    robots.iter().all(|&k| {
        let p = &s.poses[k as usize];
        p.flags & swarm_msgs::Pose::FLAG_HALTED != 0 && p.v == 0.0 && p.w == 0.0
    })
}

/// Starts a 7-robot letter "a" in A with host b (3 robots) in B, extra
/// run flags `extra`; waits until the host has its robots and the swarm
/// moves. The net, the keys, the run, its report, the host, its robots.
pub fn letter_a_with_host_b(
    name: &str,
    extra: &[&str],
) -> (Net, PathBuf, Guard, PathBuf, Guard, Vec<u64>) {
    let net = Net::new(2);
    net.wait_linked();
    let keys = keys(name);
    let swarm = format!("{name}{}", std::process::id());
    let sketch = letter_a();
    let mut args = vec!["--sketch", &sketch, "--robots", "7", "--swarm", &swarm];
    args.extend(["--hosts", "b"]);
    args.extend_from_slice(extra);
    let (run, report) = coordinator(&net, &keys, name, &args);
    let (b, line) = host_b_joined(&net, &keys, &swarm);
    let robots = robots_of(&line);
    assert_eq!(robots.len(), 3, "{line}");
    let mut snaps = Snapshots::open(&swarm, Duration::from_secs(30));
    snaps.wait_moving(0.05, Duration::from_secs(30));
    (net, keys, run, report, b, robots)
}

/// `zenoh_rogue` in namespace `ns` (see `src/bin/zenoh_rogue.rs`): a
/// stranger's Zenoh client on `endpoint` with the keys in `keys` (`-`:
/// none) that listens to `swarm` and sends over-fast commands to `robots`
/// (`2,3,5`) of host b for 2 s; what it printed.
pub fn rogue(ns: &Ns, keys: &str, endpoint: &str, swarm: &str, robots: &str) -> Value {
    let out = ns
        .command(binary("zenoh_rogue"))
        .args([endpoint, keys, swarm, "b", robots, "2"])
        .output()
        .expect("the rogue runs");
    let text = String::from_utf8_lossy(&out.stdout);
    serde_json::from_str(text.trim()).unwrap_or_else(|e| panic!("{e}: {text:?}"))
}

/// The sim's counters of clamped and rejected commands, from the next
/// snapshot.
pub fn command_counters(snaps: &mut Snapshots) -> (u64, u64) {
    let s = snaps
        .wait_for(Duration::from_secs(5), |_| true)
        .expect("snapshots flow");
    (s.status.clamped_commands, s.status.rejected_commands)
}
