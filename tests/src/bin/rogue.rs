//! `rogue`: plays a misbehaving process on a swarm's services, for the
//! hostile-input tests. Each mode prints one JSON line saying what happened.
//!
//! ```text
//! rogue SWARM command ROBOT nan|inf|huge|foreign COUNT   # publish bad commands
//! rogue SWARM assignment ROBOT                           # try to publish an assignment
//! rogue SWARM pose ROBOT                                 # try to publish a pose
//! rogue SWARM watch SECONDS                              # read the sim's counters
//! ```

use std::time::{Duration, Instant};
use swarm_msgs::ipc::{self};
use swarm_msgs::{Assignment, Command, Names, Pose};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 4 {
        eprintln!("usage: rogue SWARM command|assignment|pose|watch ...");
        std::process::exit(2);
    }
    let names = Names::new(&args[1]).expect("a valid swarm name");
    let node = ipc::create_node(
        &format!("{}-tool-rogue-{}", args[1], std::process::id()),
        None,
    )
    .expect("a node");
    let num = |i: usize| -> u64 { args.get(i).and_then(|a| a.parse().ok()).unwrap_or(0) };
    match args[2].as_str() {
        "command" => {
            let robot = num(3) as u32;
            let kind = args.get(4).map(String::as_str).unwrap_or("nan");
            let count = num(5).max(1);
            let publisher = match ipc::command(&node, &names, robot)
                .map_err(|e| format!("{e}"))
                .and_then(|s| s.publisher_builder().create().map_err(|e| format!("{e:?}")))
            {
                Ok(p) => p,
                Err(e) => {
                    println!("{{\"mode\":\"command\",\"refused\":true,\"why\":{e:?}}}");
                    return;
                }
            };
            let notifier = ipc::command_ready(&node, &names)
                .unwrap()
                .notifier_builder()
                .default_event_id(iceoryx2::prelude::EventId::new(robot as usize))
                .create()
                .unwrap();
            let pose = ipc::pose(&node, &names, robot)
                .unwrap()
                .subscriber_builder()
                .create()
                .unwrap();
            let mut sent = 0;
            let start = Instant::now();
            while sent < count && start.elapsed() < Duration::from_secs(20) {
                let mut step = None;
                while let Ok(Some(p)) = pose.receive() {
                    step = Some(p.step);
                }
                let Some(step) = step else {
                    std::thread::sleep(Duration::from_millis(5));
                    continue;
                };
                let (v, w, claimed) = match kind {
                    "inf" => (f64::INFINITY, f64::NEG_INFINITY, robot),
                    "huge" => (1e9, -1e9, robot),
                    "foreign" => (0.1, 0.0, robot + 1000),
                    _ => (f64::NAN, f64::NAN, robot),
                };
                let cmd = Command {
                    step,
                    epoch: 0,
                    v,
                    w,
                    robot: claimed,
                    _reserved: 0,
                };
                if publisher.send_copy(cmd).is_ok() {
                    let _ = notifier.notify();
                    sent += 1;
                }
                std::thread::sleep(Duration::from_millis(34));
            }
            println!("{{\"mode\":\"command\",\"refused\":false,\"sent\":{sent}}}");
        }
        "assignment" => {
            let robot = num(3) as u32;
            let result = ipc::assignment(&node, &names, robot)
                .map_err(|e| format!("{e}"))
                .and_then(|s| s.publisher_builder().create().map_err(|e| format!("{e:?}")));
            match result {
                Ok(p) => {
                    let mut a = Assignment::idle(robot);
                    a.epoch = 999;
                    let _ = p.send_copy(a);
                    println!("{{\"mode\":\"assignment\",\"refused\":false}}");
                }
                Err(e) => println!("{{\"mode\":\"assignment\",\"refused\":true,\"why\":{e:?}}}"),
            }
        }
        "pose" => {
            let robot = num(3) as u32;
            let result = ipc::pose(&node, &names, robot)
                .map_err(|e| format!("{e}"))
                .and_then(|s| s.publisher_builder().create().map_err(|e| format!("{e:?}")));
            match result {
                Ok(p) => {
                    let bad = Pose {
                        x: f64::NAN,
                        robot,
                        ..Pose::default()
                    };
                    for _ in 0..10 {
                        let _ = p.send_copy(bad);
                        std::thread::sleep(Duration::from_millis(30));
                    }
                    println!("{{\"mode\":\"pose\",\"refused\":false}}");
                }
                Err(e) => println!("{{\"mode\":\"pose\",\"refused\":true,\"why\":{e:?}}}"),
            }
        }
        "watch" => {
            let seconds = num(3).max(1);
            let sub = ipc::snapshot(&node, &names)
                .unwrap()
                .subscriber_builder()
                .create()
                .unwrap();
            let start = Instant::now();
            let (mut rejected, mut clamped, mut finite, mut step) = (0, 0, true, 0);
            while start.elapsed() < Duration::from_secs(seconds) {
                while let Ok(Some(s)) = sub.receive() {
                    let h = s.user_header();
                    rejected = h.rejected_commands;
                    clamped = h.clamped_commands;
                    step = h.step;
                    finite &= s.payload().iter().all(Pose::is_finite);
                }
                std::thread::sleep(Duration::from_millis(20));
            }
            println!(
                "{{\"mode\":\"watch\",\"step\":{step},\"rejected\":{rejected},\"clamped\":{clamped},\"finite\":{finite}}}"
            );
        }
        other => {
            eprintln!("unknown mode {other}");
            std::process::exit(2);
        }
    }
}
