//! Network namespaces for the tests of hosts across a network: a few
//! namespaces (`ssw-<pid>-a`, `ssw-<pid>-b`, ...) joined by veth pairs,
//! with addresses from the documentation range 192.0.2.0/24 that exist
//! only inside them, so nothing a test sends leaves the machine.
//!
//! [`Net::new`] first removes the namespaces earlier test runs left behind
//! (their pid is gone), then makes the new ones; [`Net`]'s `Drop` deletes
//! every namespace it made, also when the test panics. Both also remove
//! the iceoryx2 domains of hosts that nothing uses any more
//! ([`crate::host_domains`]). Making them needs
//! root (CI runs as root): when it fails the test fails, naming the
//! command, rather than being skipped.
//!
//! [`Net::impair`] (in `netem.rs`) adds latency and loss to a link.
//!
//! The namespaces share the machine's file system, so the processes in
//! them share `/dev/shm` and `/tmp`: each host of a test runs in its own
//! iceoryx2 domain, as on separate machines.

use std::process::{Command, Output, Stdio};
use std::time::Duration;

/// Every namespace of these tests is named `ssw-<pid>-<letter>`.
const PREFIX: &str = "ssw-";

/// Runs `ip ARGS`; panics with its message when it fails.
#[track_caller]
pub fn ip(args: &[&str]) -> Output {
    let out = Command::new("ip")
        .args(args)
        .stdin(Stdio::null())
        .output()
        .unwrap_or_else(|e| panic!("cannot run `ip {}`: {e} (install iproute2)", args.join(" ")));
    assert!(
        out.status.success(),
        "`ip {}` failed ({}): {}The host tests make network namespaces: run them as root \
         (CI does), with iproute2 installed",
        args.join(" "),
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// The names of the namespaces on this machine.
fn namespaces() -> Vec<String> {
    let out = ip(&["netns", "list"]);
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter_map(|l| l.split_whitespace().next())
        .map(str::to_string)
        .collect()
}

/// Deletes the namespaces `ssw-<pid>-*` whose test process `pid` is gone
/// (left by a run that was killed before its guard could clean up).
/// Returns how many.
pub fn remove_stale() -> usize {
    let mut removed = 0;
    for ns in namespaces() {
        let Some(pid) = ns
            .strip_prefix(PREFIX)
            .and_then(|rest| rest.split('-').next())
            .and_then(|p| p.parse::<u32>().ok())
        else {
            continue;
        };
        if pid != std::process::id() && !std::path::Path::new(&format!("/proc/{pid}")).exists() {
            let _ = Command::new("ip").args(["netns", "delete", &ns]).status();
            removed += 1;
        }
    }
    removed
}

/// One namespace of a [`Net`]: its name and its address on the link.
#[derive(Debug, Clone)]
pub struct Ns {
    pub name: String,
    /// 192.0.2.N (the first namespace .1, the second .2, ...).
    pub addr: String,
    /// The hub's end of the link to this namespace: `vethN` of the veth
    /// pair, or `tunN` once [`Net::impair`] replaced the pair by the
    /// userspace wire (none for the first, the hub).
    pub link: Option<String>,
}

impl Ns {
    /// `cmd` run inside this namespace (`ip netns exec NAME cmd ...`; `ip`
    /// execs the command, so the pid is the command's own).
    pub fn command(&self, program: impl AsRef<std::ffi::OsStr>) -> Command {
        let mut c = Command::new("ip");
        c.args(["netns", "exec", &self.name]).arg(program);
        c
    }

    /// Runs `sh -c SCRIPT` inside the namespace to completion.
    pub fn sh(&self, script: &str) -> Output {
        self.command("sh")
            .args(["-c", script])
            .stdin(Stdio::null())
            .output()
            .expect("ip netns exec runs")
    }

    /// Whether `addr:port` answers from inside this namespace: a TCP
    /// connection that is accepted or refused (a closed port answers with a
    /// reset) within a second, not one that times out or has no route.
    pub fn reaches(&self, addr: &str, port: u16) -> bool {
        let script =
            format!("timeout 1 bash -c 'exec 3<>/dev/tcp/{addr}/{port}' 2>&1; echo \" rc=$?\"");
        let out = String::from_utf8_lossy(&self.sh(&script).stdout).into_owned();
        out.contains("rc=0") || out.contains("Connection refused")
    }
}

/// Network namespaces joined in a star: the first (A, the hub) has a veth
/// pair to each of the others, all in 192.0.2.0/24 (a bridge-free star:
/// each pair is its own /32 route from the hub). Deleted on drop.
pub struct Net {
    pub spaces: Vec<Ns>,
    /// The userspace wires of impaired links ([`Net::impair`]), stopped
    /// before the namespaces are deleted.
    pub(crate) wires: Vec<crate::Guard>,
}

impl Net {
    /// `count` (2 to 9) namespaces `ssw-<pid>-a`, `-b`, ...; `a` is
    /// 192.0.2.1 and the n-th 192.0.2.n, each joined to `a` by a veth pair.
    /// Loopback is up in each (Zenoh listens and connects there too).
    /// Removes stale namespaces of earlier runs first. Panics (the test
    /// fails) when a namespace cannot be made.
    #[track_caller]
    pub fn new(count: usize) -> Self {
        assert!((2..=9).contains(&count), "2 to 9 namespaces");
        let stale = remove_stale();
        if stale > 0 {
            eprintln!("removed {stale} namespace(s) left by earlier test runs");
        }
        let domains = crate::host_domains::remove_dead(None, Duration::ZERO);
        if !domains.is_empty() {
            eprintln!(
                "removed {} host domain(s) left by earlier test runs",
                domains.len()
            );
        }
        let pid = std::process::id();
        // Namespaces of this process already made by an earlier test in
        // the same binary are that test's: a fresh letter range per Net.
        static NEXT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let base = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let mut net = Net {
            spaces: Vec::new(),
            wires: Vec::new(),
        };
        for i in 0..count {
            let name = format!("{PREFIX}{pid}-{base}{}", (b'a' + i as u8) as char);
            ip(&["netns", "add", &name]);
            net.spaces.push(Ns {
                name: name.clone(),
                addr: format!("192.0.2.{}", i + 1),
                link: None,
            });
            ip(&["-n", &name, "link", "set", "lo", "up"]);
        }
        let hub = net.spaces[0].name.clone();
        for i in 1..count {
            // Interface names: at most 15 bytes, unique per namespace.
            let (near, far) = (format!("veth{i}"), "veth0".to_string());
            let ns = net.spaces[i].name.clone();
            ip(&[
                "-n", &hub, "link", "add", &near, "type", "veth", "peer", "name", &far, "netns",
                &ns,
            ]);
            ip(&["-n", &hub, "link", "set", &near, "up"]);
            ip(&["-n", &ns, "link", "set", &far, "up"]);
            let addr = net.spaces[i].addr.clone();
            ip(&["-n", &ns, "addr", "add", &format!("{addr}/24"), "dev", &far]);
            // The hub's address on every pair, with a host route per peer.
            ip(&["-n", &hub, "addr", "add", "192.0.2.1/32", "dev", &near]);
            ip(&[
                "-n",
                &hub,
                "route",
                "add",
                &format!("{addr}/32"),
                "dev",
                &near,
            ]);
            net.spaces[i].link = Some(near);
        }
        net
    }

    /// The hub (namespace A).
    pub fn hub(&self) -> &Ns {
        &self.spaces[0]
    }

    /// Sets the hub's end of the link to namespace `i` down or up.
    pub fn set_link(&self, i: usize, up: bool) {
        let veth = self.spaces[i].link.as_deref().expect("not the hub");
        ip(&[
            "-n",
            &self.spaces[0].name,
            "link",
            "set",
            veth,
            if up { "up" } else { "down" },
        ]);
        if up {
            // The host route goes with the link; put it back.
            let addr = &self.spaces[i].addr;
            let _ = Command::new("ip")
                .args(["-n", &self.spaces[0].name, "route", "replace"])
                .arg(format!("{addr}/32"))
                .args(["dev", veth])
                .status();
        }
    }

    /// Waits until every namespace reaches the hub and the hub reaches
    /// every one (the veth pairs take a moment to come up).
    #[track_caller]
    pub fn wait_linked(&self) {
        let ok = crate::wait_until(Duration::from_secs(10), || {
            self.spaces[1..]
                .iter()
                .all(|ns| ns.reaches("192.0.2.1", 9) && self.hub().reaches(&ns.addr, 9))
        });
        assert!(
            ok,
            "the namespaces do not reach each other over their veth pairs"
        );
    }
}

impl Drop for Net {
    fn drop(&mut self) {
        // A wire's TUN devices hold their namespaces: stop it first.
        self.wires.clear();
        for ns in &self.spaces {
            // Processes still inside keep it alive as a mount only; the
            // tests' guards have killed theirs by now.
            let _ = Command::new("ip")
                .args(["netns", "delete", &ns.name])
                .stderr(Stdio::null())
                .status();
        }
        // The iceoryx2 domains of this test's hosts (SIGKILLed by their
        // guards, they could not remove them): once their processes are
        // gone.
        let owner = std::process::id().to_string();
        crate::host_domains::remove_dead(Some(&owner), Duration::from_secs(5));
    }
}

/// Whether a namespace of that name exists.
pub fn exists(name: &str) -> bool {
    namespaces().iter().any(|n| n == name)
}
