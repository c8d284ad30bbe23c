//! Hosts that join a swarm over a real network stack, on one machine: the
//! coordinator and the sim in network namespace A, `coordinator host` in B
//! (and C), joined by veth pairs with addresses that exist only inside
//! them (192.0.2.0/24), mutual TLS with keys from `coordinator keys init`.
//! Each host runs its agents in its own iceoryx2 domain, reached only
//! through its bridge. The cases: the letter "a" with 3 of 7 robots on a
//! host; a peer without keys, refused, whose commands reach no robot (the
//! sim's counters); a killed host, whose robots become faults while the
//! rest re-form; two hosts and 20 robots; a host that outlives its
//! coordinator, serving the next run or taken over by `coordinator
//! attach`; a host's agent respawned. The misbehaving links are in
//! `hosts_link.rs`.
//!
//! Root is needed (CI runs as root): without it these tests fail.

use e2e::hosts::{
    PORT, command_counters as counters, coordinator, coordinator_cmd, endpoint, finish, host,
    host_b_joined, keyed_host, keys, keys_for, letter_a_with_host_b, netns_of, robots_of, rogue,
    wait_line,
};
use e2e::netns::Net;
use e2e::{Guard, Snapshots, assert_formed, binary, faults, letter_a, serial};
use std::process::{Command, Stdio};
use std::time::Duration;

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
    let keys = keys_for("hosts_letter_a", &["b"]);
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
    // As the README's "Two machines" has it: the host's own keys, its
    // name taken from them.
    let b = keyed_host(&net, &net.spaces[1], &keys.join("host-b"), 3);
    let lines = b.stderr_lines();
    let line = wait_line(
        &lines,
        &format!("swarm {swarm}, robots"),
        Duration::from_secs(60),
    );
    assert!(line.starts_with("host b:"), "{line}");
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
    let rogue = |keys: &str, endpoint: &str| rogue(&net.spaces[1], keys, endpoint, &swarm, &robots);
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

/// Two hosts, B and C, with 7 robots each of 20 (6 stay in A), each with
/// its own certificate: the big house forms, no contact; every host robot
/// has no local pid.
#[test]
fn two_hosts_and_twenty_robots_over_three_namespaces() {
    let _serial = serial();
    let net = Net::new(3);
    net.wait_linked();
    // A certificate per host: the router lets each use only its own keys.
    let keys = keys_for("hoststwo", &["b", "c"]);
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
    let b = keyed_host(&net, &net.spaces[1], &keys.join("host-b"), 7);
    let c = keyed_host(&net, &net.spaces[2], &keys.join("host-c"), 7);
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

/// Only the coordinator SIGKILLed mid-run: the sim and the local agents
/// go on in A, the host holds its agents in B. `coordinator attach` with
/// the same `--listen`, `--keys` and `--hosts b` takes the host over: it
/// keeps the robots the host runs (the same processes: none is started
/// again), their echoes come across a new bridge, and all 7 form the
/// letter with no fault.
#[test]
fn a_new_coordinator_attaches_and_takes_over_the_host() {
    let _serial = serial();
    let net = Net::new(2);
    net.wait_linked();
    let keys = keys("hostsattach");
    let swarm = format!("hat{}", std::process::id());
    let sketch = letter_a();
    let (run, _) = coordinator(
        &net,
        &keys,
        "hostsattach1",
        &[
            "--sketch", &sketch, "--robots", "7", "--seed", "2", "--swarm", &swarm, "--hosts", "b",
            "--mode", "realtime",
        ],
    );
    let (b, line) = host_b_joined(&net, &keys, &swarm);
    let robots = robots_of(&line);
    assert_eq!(robots.len(), 3, "{line}");
    let mut snaps = Snapshots::open(&swarm, Duration::from_secs(30));
    snaps.wait_moving(0.05, Duration::from_secs(30));
    drop(snaps);
    let domain = format!("--domain {swarm}-h-b");
    let before = e2e::processes_matching(&domain);
    assert_eq!(before.len(), 4, "the host runs 3 agents and a bridge");
    e2e::signal(run.pid(), libc::SIGKILL);
    let lines = b.stderr_lines();
    wait_line(
        &lines,
        "no word from the coordinator",
        Duration::from_secs(10),
    );
    let (attach, report) = coordinator_cmd(
        &net,
        &keys,
        "hostsattach2",
        "attach",
        &["--swarm", &swarm, "--hosts", "b"],
    );
    wait_line(
        &attach.stderr_lines(),
        "attached to swarm",
        Duration::from_secs(60),
    );
    let mut after = e2e::processes_matching(&domain);
    after.sort();
    let mut before = before;
    before.sort();
    assert_eq!(
        after, before,
        "the host's agents and bridge are the same processes"
    );
    let (r, stderr) = finish(attach, &report);
    eprintln!("{stderr}");
    assert_eq!(r["converged"], true, "{r:#}\n{stderr}");
    assert_eq!(r["targets"], 7, "{r:#}");
    assert_eq!(r["reflected"], false);
    assert!(faults(&r, "agent").is_empty(), "{r:#}\n{stderr}");
    let kept = stderr
        .lines()
        .find(|l| l.starts_with("host b: robots"))
        .unwrap_or_else(|| panic!("attach names the host's robots:\n{stderr}"));
    let kept: Vec<u64> = kept
        .trim_start_matches("host b: robots ")
        .split(", ")
        .filter_map(|k| k.parse().ok())
        .collect();
    assert_eq!(kept, robots, "the host keeps the robots it ran");
    let host_said: Vec<String> = lines.try_iter().collect();
    assert!(
        !host_said
            .iter()
            .any(|l| l.contains(&format!("swarm {swarm}, robots"))),
        "the host started its agents again: {host_said:?}"
    );
    // Released at the end, the host stops the agents it held all along.
    wait_line(
        &b.stderr_lines(),
        "released by swarm",
        Duration::from_secs(10),
    );
    let gone = e2e::wait_until(Duration::from_secs(10), || {
        e2e::processes_matching(&domain).is_empty()
    });
    assert!(gone, "the released host's agents stopped");
    drop(run);
}

/// Per-host keys (`keys init --hosts b,c`): host b's certificate acts only
/// as b. A peer with host c's keys opens a session (its certificate is the
/// swarm's), but the coordinator's router lets it use only c's keys: it
/// hears nothing of b's robots, and none of its commands for them reaches
/// the sim (the counters stay 0). The same program with b's keys is heard
/// and counted. A host given c's keys and `--name b` is refused before it
/// connects. The letter forms all the same, with b's robots on B.
#[test]
fn a_host_key_acts_only_as_its_own_host() {
    let _serial = serial();
    let net = Net::new(2);
    net.wait_linked();
    let keys = keys_for("hosts_own_key", &["b", "c"]);
    let swarm = format!("hok{}", std::process::id());
    let sketch = letter_a();
    let impostor = net.spaces[1]
        .command(binary("coordinator"))
        .args(["host", "--connect", &endpoint(&net), "--keys"])
        .arg(keys.join("host-c"))
        .args(["--name", "b"])
        .output()
        .expect("coordinator runs");
    let said = String::from_utf8_lossy(&impostor.stderr);
    assert!(!impostor.status.success(), "{said}");
    assert!(said.contains("made for host c"), "{said}");
    let (run, report) = coordinator(
        &net,
        &keys,
        "hosts_own_key",
        &[
            "--sketch", &sketch, "--robots", "7", "--seed", "3", "--swarm", &swarm, "--hosts", "b",
            "--mode", "realtime", "--hold", "2",
        ],
    );
    let b = keyed_host(&net, &net.spaces[1], &keys.join("host-b"), 3);
    let line = wait_line(
        &b.stderr_lines(),
        &format!("swarm {swarm}, robots"),
        Duration::from_secs(60),
    );
    let robots: Vec<String> = robots_of(&line).iter().map(u64::to_string).collect();
    let robots = robots.join(",");
    let mut snaps = Snapshots::open(&swarm, Duration::from_secs(30));
    snaps.wait_moving(0.05, Duration::from_secs(30));
    let as_c = rogue(
        &net.spaces[1],
        &keys.join("host-c").display().to_string(),
        &endpoint(&net),
        &swarm,
        &robots,
    );
    assert_eq!(as_c["opened"], true, "c's keys are the swarm's: {as_c}");
    assert_eq!(as_c["heard"], 0, "c heard b's robots: {as_c}");
    std::thread::sleep(Duration::from_millis(500));
    assert_eq!(
        counters(&mut snaps),
        (0, 0),
        "c's commands for b's robots reached the sim"
    );
    let as_b = rogue(
        &net.spaces[1],
        &keys.join("host-b").display().to_string(),
        &endpoint(&net),
        &swarm,
        &robots,
    );
    assert!(as_b["heard"].as_u64().unwrap() > 0, "{as_b}");
    let counted = e2e::wait_until(Duration::from_secs(5), || counters(&mut snaps).0 > 0);
    assert!(counted, "b's keys command b's robots: counted");
    drop(snaps);
    let (r, stderr) = finish(run, &report);
    assert_formed(&r);
    let pids = r["agent_pids"].as_array().unwrap();
    let remote: Vec<String> = (0..7)
        .filter(|&k| pids[k] == 0)
        .map(|k| k.to_string())
        .collect();
    assert_eq!(remote.join(","), robots, "{stderr}");
}

/// `--path` with a host: host b runs 3 of the star's 8 robots, the motion
/// crosses to it once per change (`sim/motion` under b's keys), and the
/// whole star travels along the wave with the run's travel goals met;
/// every robot, b's too, ends at the path's end.
#[test]
fn a_host_s_robots_travel_along_a_path_with_the_rest() {
    let _serial = serial();
    let net = Net::new(2);
    net.wait_linked();
    let keys = keys_for("hosts_path", &["b"]);
    let swarm = format!("hpa{}", std::process::id());
    let star = e2e::sketch("star.png");
    let wave = e2e::repo_root()
        .join("examples/paths/wave.csv")
        .display()
        .to_string();
    let (run, report) = coordinator(
        &net,
        &keys,
        "hosts_path",
        &[
            "--sketch", &star, "--robots", "8", "--path", &wave, "--hold", "0.5", "--swarm",
            &swarm, "--hosts", "b", "--mode", "lockstep",
        ],
    );
    let b = keyed_host(&net, &net.spaces[1], &keys.join("host-b"), 3);
    let line = wait_line(
        &b.stderr_lines(),
        &format!("swarm {swarm}, robots"),
        Duration::from_secs(60),
    );
    let robots = robots_of(&line);
    assert_eq!(robots.len(), 3, "{line}");
    let (r, _) = finish(run, &report);
    // The star, b's robots in it, ended at the wave's end, whole.
    e2e::report::assert_travelled_whole_to(&r, (0.8, 0.0));
    let pids = r["agent_pids"].as_array().unwrap();
    let remote: Vec<u64> = (0..8u64).filter(|&k| pids[k as usize] == 0).collect();
    assert_eq!(remote, robots, "b's robots were driven from B");
}
