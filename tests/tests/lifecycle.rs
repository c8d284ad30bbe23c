//! The sim's life without a supervisor to restart it: killed during a run
//! without `--respawn` (the agents hold still, the run waits and says how
//! to start one; started by hand, the run goes on), and a sim left alone
//! (no coordinator, no agents) exiting by itself.

use e2e::{Guard, Run, Snapshots, assert_success, binary, faults, letter_a, serial, signal};
use e2e::{swarm_process, wait_until};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use swarm_msgs::Names;
use swarm_msgs::ipc;

const ROBOTS: usize = 7;

#[test]
fn the_sim_killed_without_respawn_the_agents_hold_still_until_one_is_started_by_hand() {
    let _g = serial();
    let swarm = "simdown";
    let (sketch, n) = (letter_a(), ROBOTS.to_string());
    let mut args = vec!["run", "--sketch", &sketch, "--robots", &n, "--seed", "4"];
    args.extend([
        "--mode",
        "realtime",
        "--max-sim-time",
        "90",
        "--swarm",
        swarm,
    ]);
    let mut run = Run::start(swarm, &args);
    let lines = run.guard.stderr_lines();
    let mut watch = Snapshots::open(swarm, Duration::from_secs(30));
    watch.wait_moving(0.05, Duration::from_secs(30));
    // Every robot's command, as the sim would receive it.
    let names = Names::new(swarm).unwrap();
    let node = ipc::create_node(&format!("{swarm}-tool-e2e-cmd"), None).unwrap();
    let commands: Vec<_> = (0..ROBOTS as u32)
        .map(|k| {
            ipc::command(&node, &names, k)
                .unwrap()
                .subscriber_builder()
                .create()
                .unwrap()
        })
        .collect();

    let sim = swarm_process("sim", swarm, None).expect("the sim runs");
    signal(sim, libc::SIGKILL);
    // The run says what happened and how to go on.
    let deadline = Instant::now() + Duration::from_secs(10);
    let told = loop {
        let line = lines
            .recv_timeout(deadline.saturating_duration_since(Instant::now()))
            .expect("the coordinator said within 10 s how to start a sim");
        if let Some(rest) = line
            .split("the agents hold still. Start a sim to go on: ")
            .nth(1)
        {
            break rest.to_string();
        }
    };
    let by_hand: Vec<&str> = told.split_whitespace().collect();
    assert_eq!(by_hand[0], "sim", "{told}");
    let poses_file = by_hand
        .windows(2)
        .find(|w| w[0] == "--initial")
        .map(|w| w[1].to_string())
        .unwrap_or_else(|| panic!("no --initial in {told}"));
    // ... and from which step, so the clock goes on.
    let start_step: u64 = by_hand
        .windows(2)
        .find(|w| w[0] == "--start-step")
        .and_then(|w| w[1].parse().ok())
        .unwrap_or_else(|| panic!("no --start-step in {told}"));
    // The agents hold still: alive, and not one command in a second
    // (those in flight at the kill drained first).
    for c in &commands {
        while let Ok(Some(_)) = c.receive() {}
    }
    let quiet = Instant::now();
    while quiet.elapsed() < Duration::from_secs(1) {
        for (k, c) in commands.iter().enumerate() {
            assert!(
                c.receive().unwrap().is_none(),
                "robot {k}'s agent sent a command with no sim"
            );
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    for k in 0..ROBOTS {
        assert!(
            swarm_process("agent", swarm, Some(k)).is_some(),
            "agent {k} died with the sim"
        );
    }
    assert!(run.guard.try_wait().is_none(), "the run did not wait");
    drop(commands);
    drop(node);
    // The poses it saved are where the robots stood when the sim died.
    watch.poll();
    let before = watch.newest().cloned().expect("a snapshot");
    let saved: Vec<Vec<f64>> = std::fs::read_to_string(&poses_file)
        .expect("the poses file exists")
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(saved.len(), ROBOTS);
    for (k, p) in saved.iter().enumerate() {
        let d = (p[0] - before.poses[k].x).hypot(p[1] - before.poses[k].y);
        assert!(d < 0.01, "robot {k} saved {d:.4} m from where it was");
    }

    // Started by hand as told, the run goes on from those poses.
    let hand = Guard::spawn(
        Command::new(binary("sim"))
            .args(&by_hand[1..])
            .stdout(Stdio::null())
            .stderr(Stdio::piped()),
    );
    // The old sim is dead: whatever comes now is the new one's, and its
    // clock goes on from the step it was told (the coordinator's last,
    // at most the newest the test saw).
    let back = watch
        .wait_for(Duration::from_secs(20), |_| true)
        .expect("no snapshot from the new sim");
    assert!(
        back.status.step >= start_step && start_step <= before.status.step,
        "the new sim's first step {} (told {start_step}; the old one's last {})",
        back.status.step,
        before.status.step
    );
    assert_eq!(
        back.status.mode, 1,
        "the sim started as told is not realtime like the run"
    );
    for (k, p) in saved.iter().enumerate() {
        let d = (p[0] - back.poses[k].x).hypot(p[1] - back.poses[k].y);
        assert!(d < 0.01, "robot {k} starts {d:.4} m from where it stopped");
    }
    drop(watch);
    let (r, out) = run.finish(Duration::from_secs(120));
    assert_success(&out);
    assert_eq!(r["converged"], true, "{r:#}");
    let sim_faults = faults(&r, "sim");
    assert_eq!(sim_faults.len(), 1, "{r:#}");
    assert_eq!(sim_faults[0]["respawned"], false);
    assert_eq!(sim_faults[0]["exited_source"], "pidfd");
    // The coordinator shut the hand-started sim down at the end.
    let hand_out = hand.wait_output(Duration::from_secs(15));
    assert!(hand_out.status.success(), "{:?}", hand_out.status);
}

#[test]
fn a_sim_left_alone_exits_by_itself_but_not_while_someone_is_attached() {
    let swarm = format!("lonesim{}", std::process::id());
    let mut sim = Guard::spawn(
        Command::new(binary("sim"))
            .args([
                "--swarm", &swarm, "--robots", "2", "--mode", "realtime", "--run",
            ])
            .stdout(Stdio::null())
            .stderr(Stdio::piped()),
    );
    // With a tool attached (company) it keeps stepping past the three
    // looks, 2 s apart, after which a lone sim gives up.
    let mut watch = Snapshots::open(&swarm, Duration::from_secs(10));
    let first = watch
        .wait_for(Duration::from_secs(10), |_| true)
        .expect("the sim steps");
    let company = Instant::now();
    while company.elapsed() < Duration::from_secs(7) {
        assert!(sim.try_wait().is_none(), "the sim exited with company");
        std::thread::sleep(Duration::from_millis(100));
    }
    let later = watch.poll().cloned().expect("the sim still steps");
    assert!(
        later.status.step >= first.status.step + 150,
        "{:?}",
        later.status
    );
    // Alone: it exits by itself, cleanly, within its three looks.
    drop(watch);
    let alone = Instant::now();
    assert!(
        wait_until(Duration::from_secs(12), || sim.try_wait().is_some()),
        "a lone sim still runs 12 s later"
    );
    let took = alone.elapsed();
    assert!(
        took >= Duration::from_secs(3),
        "it left after {took:?}: too soon"
    );
    let out = sim.wait_output(Duration::from_secs(5));
    assert!(out.status.success(), "{:?}", out.status);
}
