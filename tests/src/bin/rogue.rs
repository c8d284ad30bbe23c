//! `rogue`: plays a misbehaving process on a swarm's services, for the
//! hostile-input tests. Each mode prints one JSON line saying what happened.
//!
//! ```text
//! rogue SWARM command ROBOT nan|inf|huge|foreign COUNT   # publish bad commands
//! rogue SWARM command ROBOT ask|overlong COUNT [IDS]     # ask for other robots' poses
//! rogue SWARM assignment ROBOT                           # try to publish an assignment
//! rogue SWARM sensor ROBOT                               # try to publish a sensor sample
//! rogue SWARM watch SECONDS                              # read the sim's counters
//! ```
//!
//! `ask` sends still commands asking for the poses of IDS (comma
//! separated), `overlong` ones whose `neighbour_count` is u32::MAX and
//! whose entries are IDS's first 16; both print the robots the newest
//! sensor sample carried once the sim had the list (`carried`) and the
//! most any sample carried (`most`).

use std::time::{Duration, Instant};
use swarm_msgs::ipc::{self};
use swarm_msgs::limits::MAX_NEIGHBOURS;
use swarm_msgs::{Assignment, Command, Names, Pose, Sensor};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 4 {
        eprintln!("usage: rogue SWARM command|assignment|sensor|watch ...");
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
            let sensor = ipc::sensor(&node, &names, robot)
                .unwrap()
                .subscriber_builder()
                .create()
                .unwrap();
            let ids: Vec<u32> = args
                .get(6)
                .map(|a| a.split(',').filter_map(|i| i.parse().ok()).collect())
                .unwrap_or_default();
            let mut sent = 0;
            // The step of the first command that asked, and what the
            // samples from the step after it on carried.
            let mut first_ask: Option<u64> = None;
            let (mut carried, mut most): (Option<Vec<u32>>, usize) = (None, 0);
            let start = Instant::now();
            while sent < count && start.elapsed() < Duration::from_secs(20) {
                let mut newest: Option<Sensor> = None;
                while let Ok(Some(s)) = sensor.receive() {
                    newest = Some(*s);
                }
                let Some(sample) = newest else {
                    std::thread::sleep(Duration::from_millis(5));
                    continue;
                };
                if first_ask.is_some_and(|s| sample.step > s) {
                    most = most.max(sample.neighbours().len());
                    carried = Some(sample.neighbours().iter().map(|p| p.robot).collect());
                }
                let (v, w, claimed) = match kind {
                    "inf" => (f64::INFINITY, f64::NEG_INFINITY, robot),
                    "huge" => (1e9, -1e9, robot),
                    "foreign" => (0.1, 0.0, robot + 1000),
                    "ask" | "overlong" => (0.0, 0.0, robot),
                    _ => (f64::NAN, f64::NAN, robot),
                };
                let mut cmd = Command {
                    step: sample.step,
                    epoch: 0,
                    v,
                    w,
                    robot: claimed,
                    ..Command::default()
                };
                match kind {
                    "ask" => cmd = cmd.with_neighbours(ids.iter().copied()),
                    "overlong" => {
                        for (slot, id) in cmd.neighbours.iter_mut().zip(&ids) {
                            *slot = *id;
                        }
                        cmd.neighbour_count = u32::MAX;
                    }
                    _ => {}
                }
                if publisher.send_copy(cmd).is_ok() {
                    let _ = notifier.notify();
                    sent += 1;
                    first_ask.get_or_insert(sample.step);
                }
                std::thread::sleep(Duration::from_millis(34));
            }
            let carried = match carried {
                Some(c) => format!("{c:?}"),
                None => "null".to_string(),
            };
            println!(
                "{{\"mode\":\"command\",\"refused\":false,\"sent\":{sent},\"carried\":{carried},\"most\":{most}}}"
            );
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
        "sensor" => {
            let robot = num(3) as u32;
            let result = ipc::sensor(&node, &names, robot)
                .map_err(|e| format!("{e}"))
                .and_then(|s| s.publisher_builder().create().map_err(|e| format!("{e:?}")));
            match result {
                Ok(p) => {
                    // A non-finite own pose and a ghost neighbour's.
                    let own = Pose {
                        x: f64::NAN,
                        robot,
                        ..Pose::default()
                    };
                    let ghost = Pose {
                        robot: robot.wrapping_add(1),
                        x: 1e9,
                        ..Pose::default()
                    };
                    let mut bad = Sensor {
                        robot,
                        own,
                        neighbour_count: u32::MAX,
                        ..Sensor::default()
                    };
                    bad.neighbours = [ghost; MAX_NEIGHBOURS];
                    for _ in 0..10 {
                        let _ = p.send_copy(bad);
                        std::thread::sleep(Duration::from_millis(30));
                    }
                    println!("{{\"mode\":\"sensor\",\"refused\":false}}");
                }
                Err(e) => println!("{{\"mode\":\"sensor\",\"refused\":true,\"why\":{e:?}}}"),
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
