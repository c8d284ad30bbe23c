//! Hosts across a link that misbehaves, between network namespaces as in
//! `hosts.rs`: the veth link to B cut for 3 s (realtime and lockstep), cut
//! for longer than the host time-out (lost, then back), and 20 ms of
//! latency and 1% loss each way, in lockstep and in realtime (`tc netem`
//! where the kernel has it, else a userspace wire over TUN: see
//! `e2e::netem`).
//!
//! Root is needed (CI runs as root): without it these tests fail.

use e2e::hosts::{
    coordinator, finish, halted, host_b_joined, keys, letter_a_with_host_b, robots_of,
};
use e2e::netem::Impairment;
use e2e::netns::Net;
use e2e::{Snapshots, assert_formed, faults, letter_a, serial};
use std::time::{Duration, Instant};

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
