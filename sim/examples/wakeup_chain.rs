//! The bare wake-up chain of one lockstep step for one agent, timed on this
//! machine: the sim side publishes a pose and notifies the robot's tick; the
//! agent process, asleep on a WaitSet, wakes, reads the pose, publishes a
//! command and notifies `cmd_ready`; the sim side wakes on its listener and
//! takes the command. No physics, no control law: this is the lower bound
//! of what one agent adds to a step (scripts/stress.sh divides each N's
//! step time by N times it).
//!
//! Uses the product's own services and settings (`swarm_msgs::ipc`).
//!
//! Run: `cargo run --release -p sim --example wakeup_chain -- [ROUNDS]`
//! Prints: `wakeup_chain: rounds=R p50_us=A mean_us=B p99_us=C`

use iceoryx2::prelude::*;
use std::time::{Duration, Instant};
use swarm_msgs::ipc::{self, Svc};
use swarm_msgs::{Command, Names, Pose};

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    if args.get(1).map(String::as_str) == Some("--agent") {
        return agent(&args[2]);
    }
    let rounds: usize = args.get(1).map_or(Ok(20_000), |s| s.parse())?;
    let swarm = format!("wakeup{}", std::process::id());
    let names = Names::new(&swarm)?;
    let node = ipc::create_node(&names.sim_node(), None)?;
    let pose = ipc::pose(&node, &names, 0)?.publisher_builder().create()?;
    let tick = ipc::tick(&node, &names, 0)?.notifier_builder().create()?;
    let cmd = ipc::command(&node, &names, 0)?
        .subscriber_builder()
        .create()?;
    let ready = ipc::command_ready(&node, &names)?
        .listener_builder()
        .create()?;
    let mut child = std::process::Command::new(std::env::current_exe()?)
        .args(["--agent", &swarm])
        .spawn()?;

    // Wait until the agent answers, then time `rounds` round trips.
    let mut times = Vec::with_capacity(rounds);
    let mut step = 0u64;
    let started = Instant::now();
    while times.len() < rounds {
        step += 1;
        let t0 = Instant::now();
        pose.send_copy(Pose {
            step,
            ..Pose::default()
        })?;
        tick.notify()?;
        let mut answered = false;
        while !answered {
            let mut woke = false;
            ready.timed_wait(|_| woke = true, Duration::from_millis(200))?;
            if !woke {
                break;
            }
            while let Some(sample) = cmd.receive()? {
                answered |= sample.step == step;
            }
        }
        if answered && step > 100 {
            times.push(t0.elapsed().as_nanos() as u64);
        }
        if started.elapsed() > Duration::from_secs(60) {
            anyhow::bail!("the agent side stopped answering");
        }
    }
    let _ = child.kill();
    let _ = child.wait();
    times.sort_unstable();
    let at = |p: f64| times[((times.len() - 1) as f64 * p) as usize] as f64 / 1000.0;
    let mean = times.iter().sum::<u64>() as f64 / times.len() as f64 / 1000.0;
    println!(
        "wakeup_chain: rounds={rounds} p50_us={:.1} mean_us={mean:.1} p99_us={:.1}",
        at(0.5),
        at(0.99)
    );
    Ok(())
}

/// The agent side: the same WaitSet wake-up as `agent/src/runner.rs`.
fn agent(swarm: &str) -> anyhow::Result<()> {
    let names = Names::new(swarm)?;
    let node = ipc::create_node(&names.agent_node(0), None)?;
    let pose = ipc::pose(&node, &names, 0)?.subscriber_builder().create()?;
    let tick = ipc::tick(&node, &names, 0)?.listener_builder().create()?;
    let cmd = ipc::command(&node, &names, 0)?
        .publisher_builder()
        .create()?;
    let ready = ipc::command_ready(&node, &names)?
        .notifier_builder()
        .create()?;
    let waitset = WaitSetBuilder::new().create::<Svc>()?;
    let guard = waitset.attach_notification(&tick)?;
    waitset.wait_and_process(|id| {
        if id.has_event_from(&guard) {
            let _ = tick.try_wait(|_| {});
            let mut last = None;
            while let Ok(Some(sample)) = pose.receive() {
                last = Some(sample.step);
            }
            if let Some(step) = last {
                let _ = cmd.send_copy(Command {
                    step,
                    ..Command::default()
                });
                let _ = ready.notify_with_custom_event_id(EventId::new(0));
            }
        }
        CallbackProgression::Continue
    })?;
    Ok(())
}
