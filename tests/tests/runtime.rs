//! End to end: `coordinator run` starts the real sim and agent processes
//! over real iceoryx2, and the swarm takes the sketch's shape.

use e2e::{
    Run, Snapshots, assert_formed_by, assert_success, letter_a, processes_matching, run_report,
    serial, signal, sketch, swarm_process,
};
use std::time::Duration;

/// How long a run may take.
const RUN_LIMIT: Duration = Duration::from_secs(240);

/// `coordinator run` of the letter a by 7 robots (seed 11, lockstep) as
/// swarm `swarm`, once it steps (10 steps, not paused), with a watch on its
/// snapshots.
fn stepping_letter_a(swarm: &str, max_sim_time: &str) -> (Run, Snapshots) {
    let sketch = letter_a();
    let args = [
        "run",
        "--sketch",
        &sketch,
        "--robots",
        "7",
        "--seed",
        "11",
        "--swarm",
        swarm,
        "--max-sim-time",
        max_sim_time,
    ];
    let run = Run::start(swarm, &args);
    let mut watch = Snapshots::open(swarm, Duration::from_secs(30));
    watch
        .wait_for(Duration::from_secs(60), |s| {
            s.status.paused == 0 && s.status.step >= 10
        })
        .expect("the run does not step");
    (run, watch)
}

#[test]
fn letter_a_with_7_robots_forms_unmirrored_without_contact() {
    let _g = serial();
    let args = ["--sketch", &letter_a(), "--robots", "7", "--seed", "3"];
    let (r, out) = run_report("a7", &args, RUN_LIMIT);
    assert_success(&out);
    assert_formed_by(&r, 7);
    assert_eq!(r["targets"], 7);
}

#[test]
fn letter_a_with_20_robots_forms_and_spares_park() {
    let _g = serial();
    let args = ["--sketch", &letter_a(), "--robots", "20", "--seed", "5"];
    let (r, out) = run_report("a20", &args, RUN_LIMIT);
    assert_success(&out);
    assert_formed_by(&r, 20);
    assert!(r["targets"].as_u64().unwrap() < 20);
}

#[test]
fn a_three_robot_triangle_forms() {
    let _g = serial();
    let args = [
        "--sketch",
        &sketch("triangle.png"),
        "--robots",
        "3",
        "--seed",
        "2",
    ];
    let (r, out) = run_report("tri", &args, RUN_LIMIT);
    assert_success(&out);
    assert_formed_by(&r, 3);
    assert_eq!(r["targets"], 3);
    assert_eq!(r["edges"].as_array().unwrap().len(), 3);
}

#[test]
fn lockstep_runs_with_the_same_seed_end_in_the_same_place() {
    let _g = serial();
    let args = ["--sketch", &letter_a(), "--robots", "7", "--seed", "11"];
    let (a, _) = run_report("det1", &args, RUN_LIMIT);
    let (b, _) = run_report("det2", &args, RUN_LIMIT);
    assert_eq!(a["converged"], true);
    assert_eq!(a["steps"], b["steps"], "step counts differ");
    assert_eq!(a["final_positions"], b["final_positions"]);
    let args = ["--sketch", &letter_a(), "--robots", "7", "--seed", "12"];
    let (c, _) = run_report("det3", &args, RUN_LIMIT);
    assert_ne!(
        a["final_positions"], c["final_positions"],
        "the seed has no effect"
    );
}

/// Lockstep waits for an agent whose process lives, however slow: agent 3
/// stopped (SIGSTOP) for 0.6 s in mid-run, more than twice the 250 ms
/// deadline, and the run ends exactly as an undisturbed one (same steps,
/// same final positions, bit for bit); meanwhile no step was taken.
#[test]
fn a_lockstep_run_with_a_stalled_agent_ends_as_an_undisturbed_one() {
    let _g = serial();
    let sketch = letter_a();
    let args = |swarm: &'static str| {
        vec![
            "run", "--sketch", &sketch, "--robots", "7", "--seed", "11", "--swarm", swarm,
        ]
    };
    let (calm, out) = Run::start("stall-calm", &args("stallcalm")).finish(RUN_LIMIT);
    assert_success(&out);
    let run = Run::start("stall", &args("stall"));
    let mut watch = Snapshots::open("stall", Duration::from_secs(30));
    let mut agent = None;
    assert!(
        e2e::wait_until(Duration::from_secs(30), || {
            agent = swarm_process("agent", "stall", Some(3));
            agent.is_some()
        }),
        "agent 3 never ran"
    );
    let agent = agent.unwrap();
    watch
        .wait_for(Duration::from_secs(60), |s| {
            s.status.paused == 0 && s.status.step >= 10
        })
        .expect("the run does not step");
    signal(agent, libc::SIGSTOP);
    // After 0.3 s the sim waits at the step agent 3 cannot answer; 0.3 s
    // later (past the deadline) it still does.
    std::thread::sleep(Duration::from_millis(300));
    watch.poll();
    let early = watch.newest().cloned().expect("a snapshot");
    std::thread::sleep(Duration::from_millis(300));
    watch.poll();
    let late = watch.newest().cloned().expect("a snapshot");
    signal(agent, libc::SIGCONT);
    let after = watch
        .wait_for(Duration::from_secs(10), |s| {
            s.status.step > late.status.step
        })
        .expect("the run did not go on after SIGCONT");
    drop(watch);
    let (stalled, out) = run.finish(RUN_LIMIT);
    assert_success(&out);
    assert_eq!(
        early.status.step, late.status.step,
        "the sim stepped on without agent 3 while it was stopped"
    );
    assert!(
        late.status.step < stalled["steps"].as_u64().unwrap(),
        "the stall came after the run's end"
    );
    // Stopped and continued, agent 3 lives on (no fault, all answer).
    assert!(e2e::faults(&stalled, "agent").is_empty(), "{stalled:#}");
    assert_eq!(after.status.responsive, 7, "{:?}", after.status);
    assert_eq!(calm["steps"], stalled["steps"], "step counts differ");
    assert_eq!(calm["final_positions"], stalled["final_positions"]);
}

/// An agent that died is not waited for beyond the deadline: SIGKILL in
/// mid-run (lockstep) and the next steps come within a second.
#[test]
fn a_lockstep_run_steps_on_without_an_agent_that_died() {
    let _g = serial();
    let (run, mut watch) = stepping_letter_a("lockdead", "60");
    run.kill_agent(3);
    let killed = watch.poll().map_or(0, |s| s.status.step);
    let on = watch.wait_for(Duration::from_secs(1), |s| {
        s.status.paused == 0 && s.status.step >= killed + 3
    });
    assert!(
        on.is_some(),
        "no step within 1 s of the kill: {:?}",
        watch.newest().map(|s| s.status)
    );
    drop(watch);
    let (r, out) = run.finish(RUN_LIMIT);
    assert_success(&out);
    e2e::assert_reformed_without(&r, 3);
}

#[test]
fn two_named_swarms_run_side_by_side() {
    let _g = serial();
    let triangle = sketch("triangle.png");
    let spawn = |swarm: &str| {
        let args = [
            "run", "--sketch", &triangle, "--robots", "4", "--swarm", swarm,
        ];
        Run::start(&format!("two-{swarm}"), &args)
    };
    let (left, right) = (spawn("left"), spawn("right"));
    let (a, o1) = left.finish(RUN_LIMIT);
    let (b, o2) = right.finish(RUN_LIMIT);
    assert_success(&o1);
    assert_success(&o2);
    assert_eq!(a["swarm"], "left");
    assert_eq!(b["swarm"], "right");
    assert_formed_by(&a, 4);
    assert_formed_by(&b, 4);
}

#[test]
fn no_process_is_left_behind_and_the_next_run_starts_cleanly() {
    let _g = serial();
    let triangle = sketch("triangle.png");
    for round in 0..2 {
        let args = [
            "--sketch", &triangle, "--robots", "3", "--swarm", "cleanrun",
        ];
        let (r, out) = run_report(&format!("clean{round}"), &args, RUN_LIMIT);
        assert!(
            out.status.success(),
            "round {round}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            !stderr.to_lowercase().contains("config"),
            "configuration warnings on start: {stderr}"
        );
        let mut pids: Vec<u64> = r["agent_pids"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| p.as_u64().unwrap())
            .collect();
        pids.push(r["sim_pid"].as_u64().unwrap());
        for pid in pids {
            assert!(
                !std::path::Path::new(&format!("/proc/{pid}")).exists()
                    || std::fs::read_to_string(format!("/proc/{pid}/cmdline"))
                        .map(|c| !c.contains("cleanrun"))
                        .unwrap_or(true),
                "process {pid} outlived its coordinator"
            );
        }
        assert!(processes_matching("--swarm cleanrun").is_empty());
    }
}

/// The cap on waiting for a live agent: agent 3 stopped (SIGSTOP) and not
/// continued. For the first 3 s the sim waits (no step); after the 5 s cap
/// it steps on without it, the others still answering; continued, agent 3
/// answers again and the run forms with all seven.
#[test]
fn a_hung_agent_is_waited_for_five_seconds_then_stepped_without() {
    let _g = serial();
    let (run, mut watch) = stepping_letter_a("hung", "90");
    let agent = swarm_process("agent", "hung", Some(3)).expect("agent 3 runs");
    signal(agent, libc::SIGSTOP);
    let stopped_at = std::time::Instant::now();
    std::thread::sleep(Duration::from_millis(300));
    watch.poll();
    let frozen = watch.newest().expect("a snapshot").status.step;
    std::thread::sleep(Duration::from_millis(2700));
    watch.poll();
    let still = watch.newest().expect("a snapshot").status.step;
    let on = watch.wait_for(Duration::from_secs(15), |s| {
        s.status.step >= frozen + 5 && s.status.responsive == 6
    });
    let waited = stopped_at.elapsed();
    signal(agent, libc::SIGCONT);
    let back = watch.wait_for(Duration::from_secs(15), |s| s.status.responsive == 7);
    drop(watch);
    let (r, out) = run.finish(RUN_LIMIT);
    assert_success(&out);
    assert_eq!(
        frozen, still,
        "the sim stepped on within 3 s of agent 3 stopping"
    );
    let on = on.expect("the sim never stepped on without the hung agent");
    assert!(
        waited >= Duration::from_secs(5),
        "stepped on after {waited:?}, before the 5 s cap (at step {})",
        on.status.step
    );
    back.expect("agent 3, continued, never answered again");
    assert!(e2e::faults(&r, "agent").is_empty(), "{r:#}");
    assert_formed_by(&r, 7);
}

/// Realtime mode steps at 30 Hz of wall-clock time (never faster; simulated
/// time is steps x 0.033 s), where lockstep steps as fast as the agents
/// answer; and the report's cost fields agree with each other.
#[test]
fn realtime_steps_at_thirty_hertz_and_the_cost_fields_add_up() {
    let _g = serial();
    let sketch = letter_a();
    let base = ["--sketch", &sketch, "--robots", "7", "--seed", "3"];
    let (rt, out) = run_report(
        "rt30",
        &[&base[..], &["--mode", "realtime"]].concat(),
        RUN_LIMIT,
    );
    assert_success(&out);
    let (ls, out) = run_report("ls30", &base, RUN_LIMIT);
    assert_success(&out);
    let f = |r: &serde_json::Value, k: &str| {
        r[k].as_f64()
            .unwrap_or_else(|| panic!("{k} missing or not a number: {r:#}"))
    };
    for r in [&rt, &ls] {
        assert_formed_by(r, 7);
        let steps = f(r, "steps");
        assert!((f(r, "sim_time_s") - steps * 0.033).abs() < 1e-6, "{r:#}");
        // The cost fields: start-up before stepping, the rate from the
        // stepping phase, latencies and periods ordered, memory plausible.
        assert!(f(r, "startup_s") > 0.0 && f(r, "startup_s") < f(r, "wall_time_s"));
        assert!(f(r, "stepping_wall_s") > 0.0 && f(r, "stepping_wall_s") <= f(r, "wall_time_s"));
        assert!(f(r, "stepping_steps") <= steps);
        let rate = f(r, "stepping_steps") / f(r, "stepping_wall_s");
        assert!((f(r, "steps_per_s") - rate).abs() < 1e-6 * rate, "{r:#}");
        assert!(f(r, "cpu_s_per_step") > 0.0, "{r:#}");
        assert!(f(r, "step_latency_p50_us") <= f(r, "step_latency_p99_us"));
        assert!(f(r, "step_period_p50_us") <= f(r, "step_period_p99_us"));
        let (mean, max) = (
            f(r, "agent_private_mib_mean"),
            f(r, "agent_private_mib_max"),
        );
        assert!(mean > 0.5 && mean <= max && max < 200.0, "{r:#}");
    }
    assert_eq!(rt["mode"], "realtime");
    // 30 Hz: never faster (1.5% slack for the clock), and the median period
    // at least the 33.3 ms of the rate.
    assert!(f(&rt, "steps_per_s") <= 30.5, "{rt:#}");
    assert!(f(&rt, "step_period_p50_us") >= 33_000.0, "{rt:#}");
    // Lockstep is not held to the clock.
    assert!(
        f(&ls, "steps_per_s") > 2.0 * f(&rt, "steps_per_s"),
        "lockstep {} steps/s, realtime {}",
        f(&ls, "steps_per_s"),
        f(&rt, "steps_per_s")
    );
}

/// `run` of `robots` robots on the dense grid at d_min 0.3 m in an arena of
/// `arena` metres (seed 1), then `extra`: the stress runs' settings
/// (scripts/stress.sh).
fn dense_grid(robots: usize, arena: [&str; 2], extra: &[&str]) -> Vec<String> {
    grid_run("grid_dense.png", robots, arena, extra)
}

/// `run` arguments for `robots` robots on the lattice sketch `file`.
fn grid_run(file: &str, robots: usize, arena: [&str; 2], extra: &[&str]) -> Vec<String> {
    let grid = sketch(file);
    let n = robots.to_string();
    let base = ["run", "--sketch", &grid, "--robots", &n, "--arena"];
    let tail = ["--d-min", "0.3", "--seed", "1"];
    [&base[..], &arena[..], &tail[..], extra]
        .concat()
        .into_iter()
        .map(str::to_string)
        .collect()
}

/// The largest run of the suite: 200 robots, 201 processes (the sim and
/// an agent each; the coordinator makes 202), pinned to two cores, form
/// the dense grid within their bounds. The suite's debug build, not a
/// release one: a release build of the three binaries would add a second
/// cold build of every dependency to the suite (BENCHMARKS "The test
/// suite"); `scripts/stress.sh` measures the release build at this size.
#[test]
fn two_hundred_robot_processes_on_two_cores_form_the_dense_grid() {
    let _g = serial();
    let args = dense_grid(200, ["9.6", "6"], &["--max-sim-time", "120"]);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let (r, out) = Run::start_pinned("n200", &args).finish(Duration::from_secs(420));
    assert_success(&out);
    assert_formed_by(&r, 200);
    assert_eq!(
        r["targets"], 200,
        "grid_dense gives 303 targets here: all 200 robots hold one"
    );
    let pids = r["agent_pids"].as_array().unwrap();
    let mut distinct: Vec<u64> = pids.iter().map(|p| p.as_u64().unwrap()).collect();
    distinct.sort_unstable();
    distinct.dedup();
    assert_eq!(distinct.len(), 200, "one process per robot");
}

/// Nodes of iceoryx2's default domain whose name starts with `swarm`'s
/// (its sim, coordinator and agents), dead or alive.
fn nodes_of(swarm: &str) -> usize {
    use iceoryx2::node::NodeView;
    use iceoryx2::prelude::*;
    let prefix = format!("{swarm}-");
    let mut count = 0;
    let _ = Node::<swarm_msgs::ipc::Svc>::list(&swarm_msgs::ipc::config(None), |state| {
        let details = match &state {
            NodeState::Alive(v) => v.details().clone(),
            NodeState::Dead(v) => v.details().clone(),
            _ => None,
        };
        if details.is_some_and(|d| d.name().as_str().starts_with(&prefix)) {
            count += 1;
        }
        CallbackProgression::Continue
    });
    count
}

/// Start-up and shutdown at scale (issue 20): 500 agent processes pinned to
/// two cores start, every one answers a step, and the swarm stops again,
/// leaving no process and no iceoryx2 node behind, all within the bound.
/// Before the sim was started ahead of the agents and iceoryx2's records
/// moved to memory (docs/scale.md), this run ended "the sim published
/// nothing within 35 s" after 11 minutes, 7 of them spent stopping agents.
#[test]
fn five_hundred_agent_processes_start_and_stop_within_the_bound() {
    start_and_stop_pinned(500, "grid_dense.png", ["12", "8"]);
}

/// The same with 1,000 agent processes on `grid_huge.png`: before the sim
/// held one port per robot and no child inherited the coordinator's files
/// (docs/scale.md section 6) it needed about 28,000 open files and could
/// not start under a hard limit of 20,000.
#[test]
fn a_thousand_agent_processes_start_and_stop_within_the_bound() {
    start_and_stop_pinned(1000, "grid_huge.png", ["20", "12.5"]);
}

/// `n` agents pinned to two cores start on `file` in `arena`, each
/// answers a step, and the swarm stops within the bound, leaving nothing.
fn start_and_stop_pinned(n: usize, file: &str, arena: [&str; 2]) {
    let _g = serial();
    let hard = {
        let mut l = libc::rlimit {
            rlim_cur: 0,
            rlim_max: 0,
        };
        // SAFETY: getrlimit writes into the struct given.
        unsafe { libc::getrlimit(libc::RLIMIT_NOFILE, &mut l) };
        l.rlim_max
    };
    // As `coordinator/src/runtime/fd_limit.rs` asks.
    let need = 16 * n as u64 + 256;
    assert!(
        hard >= need,
        "{n} robots need about {need} open files (the sim holds about 12 per robot) but the hard limit is {hard}: raise it (ulimit -Hn 65536 as root) and run again"
    );
    let swarm = format!("n{n}x{}", std::process::id());
    let extra = ["--max-sim-time", "1", "--hold", "0.5", "--swarm", &swarm];
    let args = grid_run(file, n, arena, &extra);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let started = std::time::Instant::now();
    let (r, out) = Run::start_pinned(&format!("n{n}"), &args).finish(Duration::from_secs(300));
    let took = started.elapsed();
    // Exit 1: the 1 s limit ends the run before the shape forms, as it
    // should; a start-up failure would be exit 2 and no report.
    assert_eq!(
        out.status.code(),
        Some(1),
        "stderr:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(r["converged"], false, "{r:#}");
    assert_eq!(r["robots"], n, "{r:#}");
    let pids = r["agent_pids"].as_array().expect("agent_pids");
    let mut distinct: Vec<u64> = pids.iter().filter_map(|p| p.as_u64()).collect();
    distinct.sort_unstable();
    distinct.dedup();
    assert_eq!(distinct.len(), n, "one process per robot");
    assert!(
        r["stepping_steps"].as_u64().unwrap_or(0) > 0,
        "the swarm never stepped: {r:#}"
    );
    assert!(
        r["faults"].as_array().is_some_and(|f| f.is_empty()),
        "no agent may be lost at start-up: {:#}",
        r["faults"]
    );
    let left = processes_matching(&format!("--swarm {swarm} "));
    assert!(left.is_empty(), "processes left: {left:?}");
    assert_eq!(nodes_of(&swarm), 0, "iceoryx2 nodes of {swarm} left");
    eprintln!(
        "{n} agents: start-up {:.1} s, the whole run {:.1} s",
        r["startup_s"].as_f64().unwrap_or(f64::NAN),
        took.as_secs_f64()
    );
}
