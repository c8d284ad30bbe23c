//! Added latency and loss on a link of a [`Net`]: each packet that crosses
//! it is delayed by a fixed time and dropped at random with a probability,
//! in both directions (as `tc qdisc add ... netem delay D loss P%` on both
//! ends of a veth pair).
//!
//! Two ways, tried in order ([`Net::impair`]):
//!
//! - **`tc netem`** on both ends of the veth pair, where the kernel has
//!   the netem qdisc (`CONFIG_NET_SCH_NETEM`);
//! - **a userspace wire** where it has not (the kernels of this project's
//!   machines and CI: no netem, no loadable modules): the veth pair is
//!   replaced by two TUN devices, one in each namespace, and the
//!   `netem_wire` program (`src/bin/netem_wire.rs`, [`run_wire`]) carries
//!   every IP packet from one to the other after the delay, dropping each
//!   with the given probability. TUN is in every Linux kernel that runs
//!   containers; the wire needs nothing else.
//!
//! Written by hand: the wire is a few dozen lines over `/dev/net/tun`
//! (one `ioctl`), `setns` and two threads per direction; the TUN crates
//! bring async runtimes and device configuration this needs neither of,
//! and no crate delays and drops packets between two devices. The kernel
//! could drop at random without netem (nftables' `numgen random`, the
//! iptables `statistic` match both work here once installed), but it has
//! no way to delay without it, and the wire does both with nothing to
//! install.
//!
//! `SKETCHSWARM_NETEM=tc` or `=wire` forces one way (to test the wire on a
//! kernel that has netem, or to insist on netem); unset, `tc netem` is
//! tried first. When neither works, the test fails naming both errors.

use crate::Guard;
use crate::netns::{Net, ip};
use std::fs::File;
use std::io::{Read, Write};
use std::os::fd::{AsRawFd, FromRawFd};
use std::process::{Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// What is done to each packet on the link.
#[derive(Debug, Clone, Copy)]
pub struct Impairment {
    /// Added to each packet, each way (a round trip gets twice this).
    pub delay: Duration,
    /// The probability that a packet is dropped, 0 to 1, each way.
    pub loss: f64,
}

/// How a link was impaired.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// The kernel's netem qdisc on both ends of the veth pair.
    TcNetem,
    /// The veth pair replaced by TUN devices and the `netem_wire` program.
    Wire,
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Method::TcNetem => "tc netem",
            Method::Wire => "userspace netem (TUN wire)",
        })
    }
}

/// `tc qdisc add dev DEV root netem delay ... loss ...%` in namespace `ns`.
fn tc_netem(ns: &str, dev: &str, imp: Impairment) -> Result<(), String> {
    let delay = format!("{}us", imp.delay.as_micros());
    let loss = format!("{}%", imp.loss * 100.0);
    let args = [
        "netns", "exec", ns, "tc", "qdisc", "add", "dev", dev, "root", "netem", "delay", &delay,
        "loss", &loss,
    ];
    let out = Command::new("ip")
        .args(args)
        .stdin(Stdio::null())
        .output()
        .map_err(|e| format!("cannot run `ip {}`: {e}", args.join(" ")))?;
    if out.status.success() {
        Ok(())
    } else {
        Err(format!(
            "`ip {}`: {}",
            args.join(" "),
            String::from_utf8_lossy(&out.stderr).trim()
        ))
    }
}

impl Net {
    /// Delays and drops every packet on the link between the hub and
    /// namespace `i`, both ways: `tc netem` where the kernel has it, else
    /// the userspace wire (see the module). Which one it used. Panics (the
    /// test fails) when neither works, naming both errors.
    #[track_caller]
    pub fn impair(&mut self, i: usize, imp: Impairment) -> Method {
        assert!(
            (0.0..=1.0).contains(&imp.loss),
            "loss is a probability, 0 to 1"
        );
        let force = std::env::var("SKETCHSWARM_NETEM").unwrap_or_default();
        let hub = self.spaces[0].name.clone();
        let ns = self.spaces[i].name.clone();
        let near = self.spaces[i].link.clone().expect("not the hub");
        let tc = if force == "wire" {
            Err("not tried (SKETCHSWARM_NETEM=wire)".to_string())
        } else {
            tc_netem(&hub, &near, imp).and_then(|()| tc_netem(&ns, "veth0", imp))
        };
        match tc {
            Ok(()) => Method::TcNetem,
            Err(e) if force == "tc" => {
                panic!("cannot add latency and loss with tc netem (SKETCHSWARM_NETEM=tc): {e}")
            }
            Err(tc_error) => {
                // Undo a half-applied netem (on the hub's end only).
                let undo = ["exec", &hub, "tc", "qdisc", "del", "dev", &near, "root"];
                let _ = Command::new("ip")
                    .arg("netns")
                    .args(undo)
                    .stderr(Stdio::null())
                    .status();
                if let Err(wire_error) = self.wire(i, imp) {
                    panic!(
                        "cannot add latency and loss to the link to {ns}: the kernel's netem \
                         qdisc: {tc_error}; the userspace wire over /dev/net/tun: {wire_error}. \
                         Run the tests as root on a kernel with CONFIG_NET_SCH_NETEM or \
                         CONFIG_TUN (and /dev/net/tun present)"
                    );
                }
                Method::Wire
            }
        }
    }

    /// Replaces the veth pair to namespace `i` by the userspace wire: the
    /// hub gets `tunI`, the namespace `tun0`, with the same addresses and
    /// routes the veth ends had.
    fn wire(&mut self, i: usize, imp: Impairment) -> Result<(), String> {
        let hub = self.spaces[0].name.clone();
        let ns = self.spaces[i].name.clone();
        let addr = self.spaces[i].addr.clone();
        let near = format!("tun{i}");
        let exe = crate::binary("netem_wire");
        let guard = Guard::spawn(
            Command::new(&exe)
                .args([&hub, &near, &ns, "tun0"])
                .arg(imp.delay.as_secs_f64().to_string())
                .arg(imp.loss.to_string())
                .stdout(Stdio::piped())
                .stderr(Stdio::piped()),
        );
        let lines = guard.stdout_lines();
        match lines.recv_timeout(Duration::from_secs(10)) {
            Ok(l) if l == "ready" => {}
            other => {
                let why = match guard.try_wait_output(Duration::from_secs(2)) {
                    Ok(out) => String::from_utf8_lossy(&out.stderr).trim().to_string(),
                    Err(e) => e.to_string(),
                };
                return Err(format!(
                    "{} did not start ({other:?}): {why}",
                    exe.display()
                ));
            }
        }
        let veth = self.spaces[i].link.take().expect("not the hub");
        let (route, own) = (format!("{addr}/32"), format!("{addr}/24"));
        ip(&["-n", &hub, "link", "del", &veth]); // its peer goes with it
        ip(&["-n", &hub, "addr", "add", "192.0.2.1/32", "dev", &near]);
        ip(&["-n", &hub, "link", "set", &near, "up"]);
        ip(&["-n", &hub, "route", "add", &route, "dev", &near]);
        ip(&["-n", &ns, "addr", "add", &own, "dev", "tun0"]);
        ip(&["-n", &ns, "link", "set", "tun0", "up"]);
        self.spaces[i].link = Some(near);
        self.wires.push(guard);
        Ok(())
    }

    /// The shortest of five TCP handshakes from namespace `i` to the hub (a
    /// connection to a closed port, answered by a reset: one round trip),
    /// or None when none was answered (within a second each).
    pub fn round_trip(&self, i: usize) -> Option<Duration> {
        let to = std::net::SocketAddr::from(([192, 0, 2, 1], 9));
        in_netns(&self.spaces[i].name, move || {
            (0..5)
                .filter_map(|_| {
                    let start = Instant::now();
                    match std::net::TcpStream::connect_timeout(&to, Duration::from_secs(1)) {
                        Ok(_) => Some(start.elapsed()),
                        Err(e) if e.kind() == std::io::ErrorKind::ConnectionRefused => {
                            Some(start.elapsed())
                        }
                        Err(_) => None, // timed out, or no route: no round trip
                    }
                })
                .min()
        })
        .ok()
        .flatten()
    }

    /// What the wires counted so far, one line per wire (`a->b N packets D
    /// dropped, b->a ...`); empty for links impaired by `tc netem` (see
    /// `tc -s qdisc` there).
    pub fn wire_counts(&self) -> Vec<String> {
        self.wires
            .iter()
            .filter_map(|w| {
                w.stdout_lines()
                    .try_iter()
                    .filter(|l| l.contains("packets"))
                    .last()
            })
            .collect()
    }
}

/// Runs `f` on a thread of its own inside network namespace `ns` (the
/// `ip netns` name); what it returned. Sockets and devices it opens stay
/// in that namespace, whichever thread uses them later.
pub fn in_netns<T: Send>(ns: &str, f: impl FnOnce() -> T + Send) -> std::io::Result<T> {
    let path = format!("/run/netns/{ns}");
    std::thread::scope(|s| {
        s.spawn(|| {
            let handle = File::open(&path)?;
            // SAFETY: setns on a file of /run/netns changes only this
            // thread's network namespace; the thread ends with `f`.
            if unsafe { libc::setns(handle.as_raw_fd(), libc::CLONE_NEWNET) } != 0 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(f())
        })
        .join()
        .expect("the thread in the namespace did not panic")
    })
}

/// Creates TUN device `name` (IP packets, no extra header) inside network
/// namespace `ns`; the open file carries its packets. The device lives as
/// long as the file is open.
pub fn open_tun(ns: &str, name: &str) -> std::io::Result<File> {
    if name.len() >= libc::IFNAMSIZ {
        return Err(std::io::Error::other(format!(
            "device name {name:?} is longer than 15 bytes"
        )));
    }
    in_netns(ns, || {
        let path = c"/dev/net/tun";
        // SAFETY: a plain open of a NUL-terminated path.
        let fd = unsafe { libc::open(path.as_ptr(), libc::O_RDWR | libc::O_CLOEXEC) };
        if fd < 0 {
            return Err(std::io::Error::last_os_error());
        }
        // SAFETY: fd was just opened and is owned by nobody else.
        let file = unsafe { File::from_raw_fd(fd) };
        // SAFETY: ifreq is plain data; all zeroes is a valid value.
        let mut req: libc::ifreq = unsafe { std::mem::zeroed() };
        for (dst, src) in req.ifr_name.iter_mut().zip(name.bytes()) {
            *dst = src as libc::c_char;
        }
        req.ifr_ifru.ifru_flags = (libc::IFF_TUN | libc::IFF_NO_PI) as libc::c_short;
        // SAFETY: TUNSETIFF reads and writes one ifreq, which lives here.
        if unsafe { libc::ioctl(file.as_raw_fd(), libc::TUNSETIFF, &mut req) } != 0 {
            return Err(std::io::Error::last_os_error());
        }
        Ok(file)
    })?
}

/// Packets that crossed one way, and those dropped on the way.
#[derive(Default)]
pub struct Counts {
    pub packets: AtomicU64,
    pub dropped: AtomicU64,
}

/// Whether to drop this packet: true with probability `p` (the kernel's
/// random numbers, as netem's).
fn lose(p: f64) -> bool {
    let mut r = [0u8; 4];
    // SAFETY: getrandom writes at most r.len() bytes into r.
    let n = unsafe { libc::getrandom(r.as_mut_ptr().cast(), r.len(), 0) };
    n == 4 && (u32::from_ne_bytes(r) as f64) < p * (u32::MAX as f64 + 1.0)
}

/// Carries every packet read from `from` to `to` after `imp.delay`,
/// dropping each with probability `imp.loss`; in order (the delay is the
/// same for all). Runs until reading `from` fails. Two threads: one reads
/// and stamps, one waits out each packet's delay and writes it.
pub fn carry(from: Arc<File>, to: Arc<File>, imp: Impairment, counts: Arc<Counts>) {
    let (tx, rx) = mpsc::channel::<(Instant, Vec<u8>)>();
    std::thread::spawn(move || {
        for (due, packet) in rx {
            std::thread::sleep(due.saturating_duration_since(Instant::now()));
            // A device that is down refuses the write: the packet is lost,
            // as on a cable that is cut.
            let _ = (&*to).write(&packet);
        }
    });
    let mut buf = vec![0u8; 65536];
    while let Ok(n) = (&*from).read(&mut buf) {
        if n == 0 {
            break;
        }
        let due = Instant::now() + imp.delay;
        counts.packets.fetch_add(1, Ordering::Relaxed);
        if lose(imp.loss) {
            counts.dropped.fetch_add(1, Ordering::Relaxed);
            continue;
        }
        if tx.send((due, buf[..n].to_vec())).is_err() {
            break;
        }
    }
}

/// The wire between TUN device `dev_a` in namespace `ns_a` and `dev_b` in
/// `ns_b`: creates both, prints `ready`, then carries packets both ways
/// and prints the counts once a second (`a->b N packets D dropped, b->a N
/// packets D dropped`). Runs until killed; an error when a device cannot
/// be made.
pub fn run_wire(
    (ns_a, dev_a): (&str, &str),
    (ns_b, dev_b): (&str, &str),
    imp: Impairment,
) -> std::io::Result<()> {
    let a = Arc::new(
        open_tun(ns_a, dev_a)
            .map_err(|e| std::io::Error::other(format!("TUN {dev_a} in {ns_a}: {e}")))?,
    );
    let b = Arc::new(
        open_tun(ns_b, dev_b)
            .map_err(|e| std::io::Error::other(format!("TUN {dev_b} in {ns_b}: {e}")))?,
    );
    let (ab, ba) = (Arc::new(Counts::default()), Arc::new(Counts::default()));
    for (from, to, counts) in [(&a, &b, &ab), (&b, &a, &ba)] {
        let (from, to, counts) = (from.clone(), to.clone(), counts.clone());
        std::thread::spawn(move || carry(from, to, imp, counts));
    }
    println!("ready");
    let show = |c: &Counts| {
        format!(
            "{} packets {} dropped",
            c.packets.load(Ordering::Relaxed),
            c.dropped.load(Ordering::Relaxed)
        )
    };
    loop {
        std::thread::sleep(Duration::from_secs(1));
        println!("a->b {}, b->a {}", show(&ab), show(&ba));
    }
}
