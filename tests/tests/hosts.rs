//! Hosts that join a swarm over a real network stack, on one machine: the
//! coordinator and the sim in network namespace A, `coordinator host` in B
//! (and C), joined by veth pairs with addresses that exist only inside
//! them (192.0.2.0/24), mutual TLS with keys from `coordinator keys init`.
//! Each host runs its agents in its own iceoryx2 domain, reached only
//! through its bridge. The cases: the letter "a" with 3 of 7 robots on a
//! host; a peer without keys, refused, whose commands reach no robot (the
//! sim's counters); a killed host, whose robots become faults while the
//! rest re-form; the link cut for 3 s, and for longer than the host
//! time-out (lost, then back); two hosts and 20 robots; 20 ms of latency
//! and 1% loss each way on the link, in lockstep and in realtime (`tc
//! netem` where the kernel has it, else a userspace wire over TUN: see
//! `e2e::netem`).
//!
//! Root is needed (CI runs as root): without it these tests fail.

use e2e::netem::Impairment;
use e2e::netns::{Net, Ns};
use e2e::{Guard, Snapshots, assert_formed, binary, faults, letter_a, read_json, scratch, serial};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::mpsc::Receiver;
use std::time::{Duration, Instant};

/// The coordinator's port, inside namespace A.
const PORT: u16 = 7447;
/// How long a run may take.
const RUN_LIMIT: Duration = Duration::from_secs(150);

/// `coordinator keys init` into a fresh scratch directory.
fn keys(name: &str) -> PathBuf {
    let dir = scratch(&format!("{name}_keys")).join("keys");
    let out = Command::new(binary("coordinator"))
        .args(["keys", "init"])
        .arg(&dir)
        .output()
        .expect("coordinator runs");
    assert!(
        out.status.success(),
        "keys init: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    dir
}

/// The TLS endpoint of the coordinator in namespace A.
fn endpoint(net: &Net) -> String {
    format!("tls/{}:{PORT}", net.hub().addr)
}

/// `coordinator run ARGS --listen tls/192.0.2.1:7447 --keys ... --report
/// DIR/report.json` in namespace A; the guard and the report's path.
fn coordinator(net: &Net, keys: &Path, name: &str, args: &[&str]) -> (Guard, PathBuf) {
    let report = scratch(name).join("report.json");
    let guard = Guard::spawn(
        net.hub()
            .command(binary("coordinator"))
            .arg("run")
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

/// `coordinator host --name NAME --max-robots MAX` in namespace `ns`,
/// connecting to A with the host keys.
fn host(net: &Net, ns: &Ns, keys: &Path, name: &str, max: u32) -> Guard {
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
fn wait_line(lines: &Receiver<String>, needle: &str, limit: Duration) -> String {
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
fn host_b_joined(net: &Net, keys: &Path, swarm: &str) -> (Guard, String) {
    let b = host(net, &net.spaces[1], keys, "b", 3);
    let line = wait_line(
        &b.stderr_lines(),
        &format!("swarm {swarm}, robots"),
        Duration::from_secs(60),
    );
    (b, line)
}

/// The robots a host line `host b: swarm S, robots [2, 3, 5]` names.
fn robots_of(line: &str) -> Vec<u64> {
    let list = line.rsplit('[').next().unwrap_or("").trim_end_matches(']');
    list.split(',')
        .filter_map(|r| r.trim().parse().ok())
        .collect()
}

/// The network namespace of process `pid` (`net:[INODE]`).
fn netns_of(pid: u32) -> String {
    std::fs::read_link(format!("/proc/{pid}/ns/net"))
        .map(|p| p.display().to_string())
        .unwrap_or_default()
}

/// Waits for the coordinator, its report (which must exist) and stderr.
#[track_caller]
fn finish(guard: Guard, report: &Path) -> (Value, String) {
    let out = guard.wait_output(RUN_LIMIT);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(report.exists(), "no report; stderr:\n{stderr}");
    (read_json(report), stderr)
}

/// The harness itself: namespaces made, joined, and removed on drop.
#[test]
fn namespaces_are_made_joined_and_removed() {
    let names;
    {
        let net = Net::new(3);
        net.wait_linked();
        names = net
            .spaces
            .iter()
            .map(|n| n.name.clone())
            .collect::<Vec<_>>();
        for n in &names {
            assert!(e2e::netns::exists(n), "{n} was made");
        }
        // B and C reach A, not each other's address through it unless
        // routed: what matters is that every host reaches the hub.
        assert!(net.spaces[1].reaches("192.0.2.1", 9));
        assert!(net.spaces[2].reaches("192.0.2.1", 9));
        // Nothing of it outside: this process's namespace has no 192.0.2.1.
        let here = Command::new("ip").args(["-o", "addr"]).output().unwrap();
        assert!(!String::from_utf8_lossy(&here.stdout).contains("192.0.2.1/"));
    }
    for n in &names {
        assert!(!e2e::netns::exists(n), "{n} was removed on drop");
    }
}

/// A `sim` holding an iceoryx2 node and services in `domain` (it exits by
/// itself some seconds after, with nobody to serve).
fn sim_in(domain: &str) -> Guard {
    let g = Guard::spawn(
        Command::new(binary("sim"))
            .args(["--swarm", "hdom", "--robots", "1", "--domain", domain])
            .stdout(Stdio::null())
            .stderr(Stdio::piped()),
    );
    let made = e2e::wait_until(Duration::from_secs(10), || {
        e2e::host_domains::in_use(domain) && e2e::host_domains::files_of(domain) > 2
    });
    assert!(made, "the sim made its files in {domain}");
    g
}

/// The iceoryx2 domains of hosts: a dead one left by an earlier run is
/// removed when a `Net` is made, a live one is not; the files of a real
/// host SIGKILLed by its guard (so it could not remove them) are there
/// until the test's `Net` is dropped, and gone after.
#[test]
fn host_domains_are_removed_once_nothing_uses_them() {
    use e2e::host_domains::files_of;
    let _serial = serial();
    let pid = std::process::id();
    let (stale, live) = (format!("old{pid}-h-x"), format!("cur{pid}-h-y"));
    drop(sim_in(&stale)); // SIGKILL: its files stay, its node is dead
    assert!(files_of(&stale) > 0, "a killed sim leaves its files");
    let running = sim_in(&live);
    let domain;
    {
        let net = Net::new(2);
        assert_eq!(files_of(&stale), 0, "the dead domain was removed");
        assert!(files_of(&live) > 0, "the live domain was kept");
        drop(running);
        net.wait_linked();
        let keys = keys("hosts_domains");
        let swarm = format!("hdm{pid}");
        domain = format!("{swarm}-h-b");
        let (_run, _report) = coordinator(
            &net,
            &keys,
            "hosts_domains",
            &[
                "--sketch",
                &letter_a(),
                "--robots",
                "7",
                "--swarm",
                &swarm,
                "--hosts",
                "b",
                "--mode",
                "realtime",
                "--hold",
                "60",
            ],
        );
        let (_b, _) = host_b_joined(&net, &keys, &swarm);
        let made = e2e::wait_until(Duration::from_secs(20), || files_of(&domain) > 10);
        assert!(made, "the host's agents made their files in {domain}");
        // The guards go first (SIGKILL to the host and its agents), then
        // the net.
    }
    assert_eq!(files_of(&domain), 0, "the host's domain {domain} is gone");
    assert_eq!(files_of(&live), 0, "so is the sim's, once it was killed");
}

/// The coordinator and the sim in A, a host with 3 of the 7 robots in B:
/// the letter "a" forms, no contact; the host's agents run in B, in the
/// host's own domain, and crossing edges are reported.
#[test]
fn a_host_in_another_namespace_forms_the_letter_a() {
    let _serial = serial();
    let net = Net::new(2);
    net.wait_linked();
    let keys = keys("hosts_letter_a");
    let swarm = format!("hla{}", std::process::id());
    let sketch = letter_a();
    let (run, report) = coordinator(
        &net,
        &keys,
        "hosts_letter_a",
        &[
            "--sketch", &sketch, "--robots", "7", "--seed", "3", "--swarm", &swarm, "--hosts", "b",
        ],
    );
    let b = host(&net, &net.spaces[1], &keys, "b", 3);
    let lines = b.stderr_lines();
    let line = wait_line(
        &lines,
        &format!("swarm {swarm}, robots"),
        Duration::from_secs(60),
    );
    let robots = robots_of(&line);
    assert_eq!(robots.len(), 3, "{line}");
    // The host's agents: in namespace B, in the host's domain.
    let domain = format!("{swarm}-h-b");
    let ok = e2e::wait_until(Duration::from_secs(20), || {
        e2e::processes_matching(&format!("--domain {domain}"))
            .iter()
            .filter(|&&p| netns_of(p) == netns_of(b.pid()))
            .count()
            >= 4 // 3 agents and the bridge
    });
    assert!(ok, "the host's agents and bridge run in namespace B");
    let (r, stderr) = finish(run, &report);
    assert_formed(&r);
    assert_eq!(r["robots"], 7);
    let pids = r["agent_pids"].as_array().unwrap();
    let remote: Vec<u64> = (0..7u64).filter(|&k| pids[k as usize] == 0).collect();
    assert_eq!(
        remote, robots,
        "the robots without a local pid are the host's"
    );
    assert!(stderr.contains("graph edges cross hosts"), "{stderr}");
    assert!(faults(&r, "agent").is_empty(), "{r:#}");
    // Released at the end: the host stops its agents, and lives on.
    wait_line(&lines, "released by swarm", Duration::from_secs(10));
    let gone = e2e::wait_until(Duration::from_secs(10), || {
        e2e::processes_matching(&format!("--domain {domain}")).is_empty()
    });
    assert!(gone, "the released host's agents stopped");
}

/// A peer without the keys connects to the coordinator's port from B: the
/// TLS handshake refuses it (with plain TCP too), it hears nothing, and
/// none of its commands reaches the sim (its clamped-command counter stays
/// 0). The same program with the host's keys is heard and counted: the
/// counter can fail the test.
#[test]
fn a_peer_without_keys_is_refused_and_reaches_no_robot() {
    let _serial = serial();
    let net = Net::new(2);
    net.wait_linked();
    let keys = keys("hosts_rogue");
    let swarm = format!("hrg{}", std::process::id());
    let sketch = letter_a();
    let (run, _report) = coordinator(
        &net,
        &keys,
        "hosts_rogue",
        &[
            "--sketch",
            &sketch,
            "--robots",
            "7",
            "--seed",
            "3",
            "--swarm",
            &swarm,
            "--hosts",
            "b",
            "--mode",
            "realtime",
            "--hold",
            "60",
            "--max-sim-time",
            "90",
        ],
    );
    let (_b, line) = host_b_joined(&net, &keys, &swarm);
    let robots: Vec<String> = robots_of(&line).iter().map(u64::to_string).collect();
    let robots = robots.join(",");
    let mut snaps = Snapshots::open(&swarm, Duration::from_secs(30));
    snaps.wait_moving(0.05, Duration::from_secs(30));
    let rogue = |keys: &str, endpoint: &str| -> Value {
        let out = net.spaces[1]
            .command(binary("zenoh_rogue"))
            .args([endpoint, keys, &swarm, "b", &robots, "2"])
            .output()
            .expect("the rogue runs");
        let text = String::from_utf8_lossy(&out.stdout);
        serde_json::from_str(text.trim()).unwrap_or_else(|e| panic!("{e}: {text:?}"))
    };
    let counters = |snaps: &mut Snapshots| {
        let s = snaps
            .wait_for(Duration::from_secs(5), |_| true)
            .expect("snapshots flow");
        (s.status.clamped_commands, s.status.rejected_commands)
    };
    for ep in [endpoint(&net), format!("tcp/{}:{PORT}", net.hub().addr)] {
        let r = rogue("-", &ep);
        assert_eq!(r["opened"], false, "a peer without keys on {ep}: {r}");
        assert_eq!(r["heard"], 0, "{r}");
    }
    std::thread::sleep(Duration::from_millis(500));
    assert_eq!(
        counters(&mut snaps),
        (0, 0),
        "nothing of the refused peer reached the sim"
    );
    // With the keys it is a host like any other: heard, and counted.
    let r = rogue(&keys.join("host").display().to_string(), &endpoint(&net));
    assert_eq!(r["opened"], true, "{r}");
    assert!(r["heard"].as_u64().unwrap() > 0, "{r}");
    let counted = e2e::wait_until(Duration::from_secs(5), || counters(&mut snaps).0 > 0);
    assert!(
        counted,
        "the keyed peer's commands reach the sim and are counted"
    );
    drop(snaps);
    e2e::signal(run.pid(), libc::SIGINT);
    let out = run.wait_output(Duration::from_secs(30));
    assert_eq!(out.status.code(), Some(130));
}

/// The host process SIGKILLed while the swarm forms: its agents and bridge
/// die with it, it falls silent, and after --host-timeout its 3 robots
/// are faults (detected by "host") and the other 4 re-form.
/// Realtime: --host-timeout is wall-clock, and a lockstep sim, which stops
/// waiting for a silent host's robots after a second, could run out of
/// simulated time before the host counts as lost.
#[test]
fn a_killed_host_is_a_fault_of_its_robots() {
    let _serial = serial();
    let net = Net::new(2);
    net.wait_linked();
    let keys = keys("hosts_killed");
    let swarm = format!("hkl{}", std::process::id());
    let sketch = letter_a();
    let (run, report) = coordinator(
        &net,
        &keys,
        "hosts_killed",
        &[
            "--sketch",
            &sketch,
            "--robots",
            "7",
            "--seed",
            "2",
            "--swarm",
            &swarm,
            "--hosts",
            "b",
            "--host-timeout",
            "2",
            "--mode",
            "realtime",
            "--max-sim-time",
            "60",
        ],
    );
    let (b, line) = host_b_joined(&net, &keys, &swarm);
    let robots = robots_of(&line);
    let mut snaps = Snapshots::open(&swarm, Duration::from_secs(30));
    snaps.wait_moving(0.05, Duration::from_secs(30));
    drop(snaps);
    let domain = format!("{swarm}-h-b");
    e2e::signal(b.pid(), libc::SIGKILL);
    let gone = e2e::wait_until(Duration::from_secs(5), || {
        e2e::processes_matching(&format!("--domain {domain}")).is_empty()
    });
    assert!(gone, "the host's agents and bridge died with it");
    let (r, stderr) = finish(run, &report);
    assert_eq!(r["converged"], true, "{r:#}\n{stderr}");
    assert_eq!(r["contacts"], 0);
    let f = faults(&r, "agent");
    let mut dead: Vec<u64> = f.iter().map(|f| f["robot"].as_u64().unwrap()).collect();
    dead.sort_unstable();
    assert_eq!(dead, robots, "{r:#}");
    assert!(f.iter().all(|f| f["detected_by"] == "host"), "{r:#}");
    let assigned = e2e::assignment(&r);
    assert!(
        robots.iter().all(|k| !assigned.contains(k)),
        "a dead host's robot holds a target: {assigned:?}"
    );
    assert!(stderr.contains("host b lost"), "{stderr}");
}

/// Whether every robot of `robots` is halted (no command for 0.5 s).
fn halted(s: &e2e::watch::Snapshot, robots: &[u64]) -> bool {
    robots.iter().all(|&k| {
        let p = &s.poses[k as usize];
        p.flags & swarm_msgs::Pose::FLAG_HALTED != 0 && p.v == 0.0 && p.w == 0.0
    })
}

/// Starts a 7-robot letter "a" in A with host b (3 robots) in B, extra
/// run flags `extra`; waits until the host has its robots and the swarm
/// moves. The net, the keys, the run, its report, the host, its robots.
fn letter_a_with_host_b(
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

/// The veth link to B set down for 3 s (shorter than --host-timeout),
/// then up, in `mode`: the host's robots halt while it is down (the local
/// ones do not), and the formation resumes and forms with every robot, no
/// fault. `halt_within`: how long after the cut they must have halted.
fn link_down_for_three_seconds(name: &str, mode: &str, max_sim: &str, halt_within: Duration) {
    let _serial = serial();
    let (net, _keys, run, report, _b, robots) = letter_a_with_host_b(
        name,
        &["--seed", "2", "--mode", mode, "--max-sim-time", max_sim],
    );
    let swarm = format!("{name}{}", std::process::id());
    let mut watch = Snapshots::open(&swarm, Duration::from_secs(10));
    let cut = Instant::now();
    net.set_link(1, false);
    let stopped = watch
        .wait_for(halt_within, |s| halted(s, &robots))
        .unwrap_or_else(|| {
            panic!("the host's robots did not halt within {halt_within:?} of the cut")
        });
    eprintln!(
        "{mode}: the host's robots halted {:.2} s after the cut",
        cut.elapsed().as_secs_f64()
    );
    let later = watch
        .wait_for(Duration::from_millis(1500), |s| {
            s.status.step >= stopped.status.step + 30
        })
        .expect("the sim went on stepping during the cut");
    for &k in &robots {
        assert_eq!(
            later.moved_from(&stopped, k as usize),
            0.0,
            "robot {k} moved during the cut"
        );
    }
    let local: Vec<u64> = (0..7).filter(|k| !robots.contains(k)).collect();
    assert!(
        local
            .iter()
            .all(|&k| later.poses[k as usize].flags & swarm_msgs::Pose::FLAG_HALTED == 0),
        "a local robot halted"
    );
    drop(watch);
    std::thread::sleep(Duration::from_secs(3).saturating_sub(cut.elapsed()));
    net.set_link(1, true);
    let (r, stderr) = finish(run, &report);
    assert_formed(&r);
    assert_eq!(r["targets"], 7, "{r:#}");
    assert!(faults(&r, "agent").is_empty(), "{r:#}\n{stderr}");
    assert!(!stderr.contains("lost"), "{stderr}");
}

/// Realtime: the link down for 3 s (see [`link_down_for_three_seconds`]).
#[test]
fn the_link_down_for_three_seconds_the_host_robots_halt_and_the_formation_resumes() {
    link_down_for_three_seconds("hostscut", "realtime", "60", Duration::from_millis(1500));
}

/// Lockstep: the sim waits for the host's robots only while their host is
/// heard, so a second after the cut it steps on without them (the local
/// robots go on, the host's halt), and once the link is back and they
/// answer again it waits for them again and the letter forms. The local
/// robots race on during the cut: room in --max-sim-time.
#[test]
fn the_link_down_for_three_seconds_in_lockstep_the_local_robots_go_on() {
    link_down_for_three_seconds("hostscutls", "lockstep", "600", Duration::from_secs(4));
}

/// The link cut for longer than --host-timeout: the host is lost, its
/// robots are faults and the rest re-form; when the link is back the host
/// is back, its robots rejoin, and all 7 form the letter.
#[test]
fn a_host_cut_off_past_the_timeout_is_lost_then_its_robots_rejoin() {
    let _serial = serial();
    let (net, _keys, run, report, _b, robots) = letter_a_with_host_b(
        "hostslost",
        &[
            "--seed",
            "2",
            "--mode",
            "realtime",
            "--host-timeout",
            "1.5",
            "--hold",
            "6",
            "--max-sim-time",
            "90",
        ],
    );
    net.set_link(1, false);
    std::thread::sleep(Duration::from_secs(4));
    net.set_link(1, true);
    let (r, stderr) = finish(run, &report);
    assert!(stderr.contains("host b lost"), "{stderr}");
    assert!(stderr.contains("host b is back"), "{stderr}");
    assert_formed(&r);
    let f = faults(&r, "agent");
    let mut dead: Vec<u64> = f.iter().map(|f| f["robot"].as_u64().unwrap()).collect();
    dead.sort_unstable();
    assert_eq!(dead, robots, "{r:#}");
    assert!(f.iter().all(|f| f["detected_by"] == "host"), "{r:#}");
    let assigned = e2e::assignment(&r);
    assert!(
        robots.iter().all(|k| assigned.contains(k)),
        "the host's robots rejoined the formation: {assigned:?}"
    );
    assert_eq!(r["targets"], 7);
}

/// Two hosts, B and C, with 7 robots each of 20 (6 stay in A): the big
/// house forms, no contact; every host robot has no local pid.
#[test]
fn two_hosts_and_twenty_robots_over_three_namespaces() {
    let _serial = serial();
    let net = Net::new(3);
    net.wait_linked();
    let keys = keys("hoststwo");
    let swarm = format!("htw{}", std::process::id());
    let sketch = e2e::sketch("big_house.png");
    let (run, report) = coordinator(
        &net,
        &keys,
        "hoststwo",
        &[
            "--sketch", &sketch, "--robots", "20", "--seed", "1", "--swarm", &swarm, "--hosts",
            "b,c",
        ],
    );
    let b = host(&net, &net.spaces[1], &keys, "b", 7);
    let c = host(&net, &net.spaces[2], &keys, "c", 7);
    let needle = format!("swarm {swarm}, robots");
    let on_b = robots_of(&wait_line(
        &b.stderr_lines(),
        &needle,
        Duration::from_secs(60),
    ));
    let on_c = robots_of(&wait_line(
        &c.stderr_lines(),
        &needle,
        Duration::from_secs(60),
    ));
    assert_eq!((on_b.len(), on_c.len()), (7, 7));
    assert!(on_b.iter().all(|k| !on_c.contains(k)));
    let (r, stderr) = finish(run, &report);
    assert_formed(&r);
    assert_eq!(r["robots"], 20);
    let pids = r["agent_pids"].as_array().unwrap();
    let mut remote: Vec<u64> = (0..20u64).filter(|&k| pids[k as usize] == 0).collect();
    let mut hosts = [on_b, on_c].concat();
    hosts.sort_unstable();
    remote.sort_unstable();
    assert_eq!(remote, hosts);
    let edges = stderr
        .lines()
        .find(|l| l.contains("graph edges cross hosts"))
        .unwrap_or_else(|| panic!("{stderr}"));
    eprintln!("{edges}");
}

/// Everything in A SIGKILLed mid-run (the coordinator's machine gone):
/// the host's agents hold, alive, and the host says so; a new
/// coordinator's run (another swarm) then gets the host, which drops the
/// old agents and forms the new run with 3 robots of its own.
#[test]
fn a_host_outlives_its_coordinator_and_serves_the_next_one() {
    let _serial = serial();
    let net = Net::new(2);
    net.wait_linked();
    let keys = keys("hostsnext");
    let first = format!("hnx1{}", std::process::id());
    let second = format!("hnx2{}", std::process::id());
    let sketch = letter_a();
    let run = |swarm: &str, name: &str| {
        coordinator(
            &net,
            &keys,
            name,
            &[
                "--sketch", &sketch, "--robots", "7", "--seed", "2", "--swarm", swarm, "--hosts",
                "1",
            ],
        )
    };
    let (run1, _) = run(&first, "hostsnext1");
    let b = host(&net, &net.spaces[1], &keys, "b", 3);
    let lines = b.stderr_lines();
    wait_line(
        &lines,
        &format!("swarm {first}, robots"),
        Duration::from_secs(60),
    );
    let mut snaps = Snapshots::open(&first, Duration::from_secs(30));
    snaps.wait_moving(0.05, Duration::from_secs(30));
    drop(snaps);
    drop(run1); // SIGKILL to the coordinator and everything it started
    let old = format!("--domain {first}-h-b");
    wait_line(
        &lines,
        "no word from the coordinator",
        Duration::from_secs(10),
    );
    std::thread::sleep(Duration::from_secs(2));
    assert_eq!(
        e2e::processes_matching(&old).len(),
        4,
        "the old swarm's 3 agents and bridge hold on the host"
    );
    let (run2, report) = run(&second, "hostsnext2");
    let line = wait_line(
        &lines,
        &format!("swarm {second}, robots"),
        Duration::from_secs(60),
    );
    assert_eq!(robots_of(&line).len(), 3, "{line}");
    let (r, _) = finish(run2, &report);
    assert_formed(&r);
    let pids = r["agent_pids"].as_array().unwrap();
    assert_eq!(pids.iter().filter(|p| **p == 0).count(), 3);
    assert!(
        e2e::processes_matching(&old).is_empty(),
        "the old swarm's agents were stopped for the new one"
    );
}

/// One of the host's agents SIGKILLed under --respawn: the host reports
/// the death, the coordinator raises its generation, the host starts it
/// again, and all 7 robots form; one fault, detected by the host,
/// respawned.
#[test]
fn a_host_agent_killed_under_respawn_is_started_again_by_its_host() {
    let _serial = serial();
    let (_net, _keys, run, report, b, robots) = letter_a_with_host_b(
        "hostsrsp",
        &[
            "--seed",
            "2",
            "--respawn",
            "--mode",
            "realtime",
            "--max-sim-time",
            "60",
        ],
    );
    let swarm = format!("hostsrsp{}", std::process::id());
    let k = robots[0];
    let pid = e2e::procs::processes()
        .into_iter()
        .find(|p| {
            p.is("agent")
                && p.has("--domain", &format!("{swarm}-h-b"))
                && p.has("--id", &k.to_string())
        })
        .map(|p| p.pid)
        .expect("the host runs the agent");
    e2e::signal(pid, libc::SIGKILL);
    let (r, stderr) = finish(run, &report);
    assert_formed(&r);
    let f = faults(&r, "agent");
    assert_eq!(f.len(), 1, "{r:#}\n{stderr}");
    assert_eq!(f[0]["robot"], k);
    assert_eq!(f[0]["detected_by"], "host");
    assert_eq!(f[0]["respawned"], true);
    assert!(e2e::assignment(&r).contains(&k), "robot {k} rejoined");
    drop(b);
}

/// What the impaired-link tests put on the link to B, each way: as `tc
/// qdisc add dev ... netem delay 20ms loss 1%` on both ends.
const IMPAIRED: Impairment = Impairment {
    delay: Duration::from_millis(20),
    loss: 0.01,
};

/// The letter "a" in `mode` with host b holding 3 of the 7 robots across a
/// link that delays every packet 20 ms and drops 1%, each way: the link is
/// impaired (a TCP handshake across it takes at least the two delays), and
/// the letter forms with every robot, no contact, no fault, the host's
/// robots driven from B. Prints how long it took (no timing is asserted).
fn letter_a_across_an_impaired_link(name: &str, mode: &str) {
    let _serial = serial();
    let mut net = Net::new(2);
    let method = net.impair(1, IMPAIRED);
    net.wait_linked();
    let rtt = net
        .round_trip(1)
        .expect("a TCP handshake across the impaired link is answered");
    assert!(
        rtt + Duration::from_millis(1) >= IMPAIRED.delay * 2,
        "the link is not delayed ({method}): a handshake took {rtt:?}"
    );
    let keys = keys(name);
    let swarm = format!("{name}{}", std::process::id());
    let sketch = letter_a();
    let started = Instant::now();
    let (run, report) = coordinator(
        &net,
        &keys,
        name,
        &[
            "--sketch", &sketch, "--robots", "7", "--seed", "3", "--swarm", &swarm, "--hosts", "b",
            "--mode", mode,
        ],
    );
    let (_b, line) = host_b_joined(&net, &keys, &swarm);
    let robots = robots_of(&line);
    assert_eq!(robots.len(), 3, "{line}");
    let (r, stderr) = finish(run, &report);
    let took = started.elapsed();
    assert_formed(&r);
    assert_eq!(r["robots"], 7);
    assert_eq!(r["targets"], 7, "{r:#}");
    assert!(faults(&r, "agent").is_empty(), "{r:#}\n{stderr}");
    let pids = r["agent_pids"].as_array().unwrap();
    let remote: Vec<u64> = (0..7u64).filter(|&k| pids[k as usize] == 0).collect();
    assert_eq!(remote, robots, "the host's robots were driven from B");
    eprintln!(
        "{mode} across 20 ms + 1% loss each way ({method}, handshake {:.1} ms): formed in {:.1} s \
         wall from the coordinator's start ({:.2} s of the run's own wall time, {} steps, \
         {:.0} steps/s, step period p50 {:.1} ms p99 {:.1} ms, {:.2} s simulated)",
        rtt.as_secs_f64() * 1e3,
        took.as_secs_f64(),
        r["wall_time_s"].as_f64().unwrap_or(f64::NAN),
        r["steps"],
        r["steps_per_s"].as_f64().unwrap_or(f64::NAN),
        r["step_period_p50_us"].as_f64().unwrap_or(f64::NAN) / 1e3,
        r["step_period_p99_us"].as_f64().unwrap_or(f64::NAN) / 1e3,
        r["convergence_time_s"].as_f64().unwrap_or(f64::NAN),
    );
    for counts in net.wire_counts() {
        eprintln!("the wire counted: {counts}");
    }
}

/// Lockstep across 20 ms and 1% loss each way: each step waits for the
/// host's commands, a round trip of at least 40 ms.
#[test]
fn latency_and_loss_on_the_link_lockstep_still_forms() {
    letter_a_across_an_impaired_link("hnetls", "lockstep");
}

/// Realtime across 20 ms and 1% loss each way: the host's commands come
/// more than a 33 ms step late, and the letter forms all the same.
#[test]
fn latency_and_loss_on_the_link_realtime_still_forms() {
    letter_a_across_an_impaired_link("hnetrt", "realtime");
}
