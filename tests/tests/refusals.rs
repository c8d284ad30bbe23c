//! Input that can never work is refused at once, with a sentence naming the
//! problem (exit status 2), before any process starts: flags no run can
//! meet, `plan --initial` files that do not match `--robots`, a sim with no
//! robots, an agent for a robot no swarm has.

use e2e::{binary, coordinator, letter_a, scratch};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// `coordinator ARGS` must fail with status 2 within `limit`; its stderr.
#[track_caller]
fn refused(args: &[&str], limit: Duration) -> String {
    let started = Instant::now();
    let out = coordinator(args, limit);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(
        out.status.code(),
        Some(2),
        "{args:?} was not refused: {stderr}"
    );
    assert!(
        started.elapsed() < limit,
        "{args:?} took {:?} to be refused",
        started.elapsed()
    );
    stderr
}

#[track_caller]
fn run_refused(extra: &[&str]) -> String {
    let sketch = letter_a();
    let mut args = vec!["run", "--sketch", &sketch, "--robots", "7"];
    args.extend_from_slice(extra);
    refused(&args, Duration::from_secs(30))
}

#[test]
fn hold_and_time_limits_that_can_never_be_met_are_refused() {
    for bad in ["nan", "-1", "1e9", "inf"] {
        let e = run_refused(&["--hold", bad]);
        assert!(
            e.contains("--hold") && e.contains("seconds"),
            "--hold {bad}: {e}"
        );
    }
    let e = run_refused(&["--hold", "30", "--max-sim-time", "20"]);
    assert!(e.contains("can never be met"), "{e}");
    for bad in ["0", "-5", "nan"] {
        let e = run_refused(&["--max-sim-time", bad]);
        assert!(e.contains("--max-sim-time"), "--max-sim-time {bad}: {e}");
    }
}

#[test]
fn an_absurd_arena_is_called_too_large_not_a_straight_line() {
    let sketch = letter_a();
    let e = refused(
        &["plan", "--sketch", &sketch, "--arena", "1e300", "1e300"],
        Duration::from_secs(30),
    );
    assert!(e.contains("too large"), "{e}");
    assert!(!e.contains("straight line"), "{e}");
    let e = refused(
        &["plan", "--sketch", &sketch, "--arena", "-3", "2"],
        Duration::from_secs(30),
    );
    assert!(e.contains("arena"), "{e}");
}

#[test]
fn plan_initial_must_hold_one_line_per_robot_and_a_huge_file_is_refused_fast() {
    let dir = scratch("refusals-initial");
    let sketch = letter_a();
    let rows = |n: usize| -> String {
        (0..n)
            .map(|i| {
                format!(
                    "{:.3},{:.3}\n",
                    -1.5 + 3.0 * (i % 100) as f64 / 100.0,
                    -0.9 + 0.01 * (i / 100) as f64
                )
            })
            .collect()
    };
    let many = dir.join("many.csv");
    std::fs::write(&many, rows(2000)).unwrap();
    let e = refused(
        &[
            "plan",
            "--sketch",
            &sketch,
            "--robots",
            "20",
            "--initial",
            many.to_str().unwrap(),
        ],
        Duration::from_secs(20),
    );
    assert!(e.contains("2000 robots") && e.contains("--robots"), "{e}");
    // 200,000 rows: refused by size before it is parsed, in a few seconds
    // (it was OOM-killed at 23.6 GB).
    let huge = dir.join("huge.csv");
    std::fs::write(&huge, rows(200_000)).unwrap();
    let e = refused(
        &[
            "plan",
            "--sketch",
            &sketch,
            "--robots",
            "1024",
            "--initial",
            huge.to_str().unwrap(),
        ],
        Duration::from_secs(20),
    );
    assert!(e.contains("larger than"), "{e}");
}

/// Runs a workspace binary to completion within `limit`, its open-file
/// limit set to `files` (soft, hard) when given. Output goes to files, so
/// a full pipe cannot stall it and children cannot hold a pipe open.
fn run_binary_with(
    name: &str,
    args: &[&str],
    files: Option<(u64, u64)>,
    limit: Duration,
) -> Output {
    use std::os::unix::process::CommandExt;
    use std::sync::atomic::{AtomicUsize, Ordering};
    static CALLS: AtomicUsize = AtomicUsize::new(0);
    let dir = scratch(&format!(
        "refusals-{name}-{}",
        CALLS.fetch_add(1, Ordering::Relaxed)
    ));
    let (out_path, err_path) = (dir.join("stdout"), dir.join("stderr"));
    let mut cmd = Command::new(binary(name));
    cmd.args(args)
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&out_path).unwrap())
        .stderr(std::fs::File::create(&err_path).unwrap())
        .process_group(0);
    if let Some((soft, hard)) = files {
        // SAFETY: only setrlimit(2), async-signal-safe, runs between fork
        // and exec.
        unsafe {
            cmd.pre_exec(move || {
                let lim = libc::rlimit {
                    rlim_cur: soft,
                    rlim_max: hard,
                };
                if libc::setrlimit(libc::RLIMIT_NOFILE, &lim) != 0 {
                    return Err(std::io::Error::last_os_error());
                }
                Ok(())
            });
        }
    }
    let mut child = cmd.spawn().expect("the binary starts");
    let started = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().expect("waitable") {
            break status;
        }
        if started.elapsed() > limit {
            // SAFETY: kill(2) on the process group we created.
            unsafe { libc::kill(-(child.id() as i32), libc::SIGKILL) };
            let _ = child.wait();
            panic!("{name} {args:?} still runs after {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    Output {
        status,
        stdout: std::fs::read(&out_path).unwrap(),
        stderr: std::fs::read(&err_path).unwrap(),
    }
}

fn run_binary(name: &str, args: &[&str]) -> Output {
    run_binary_with(name, args, None, Duration::from_secs(10))
}

/// The hard open-file limit of this test process.
fn hard_file_limit() -> u64 {
    let mut lim = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    // SAFETY: getrlimit(2) writes the struct we pass.
    assert_eq!(unsafe { libc::getrlimit(libc::RLIMIT_NOFILE, &mut lim) }, 0);
    lim.rlim_max
}

#[test]
fn a_file_limit_too_low_for_the_swarm_is_named_with_the_command_that_fixes_it() {
    let sketch = letter_a();
    let out = run_binary_with(
        "coordinator",
        &[
            "run",
            "--sketch",
            &sketch,
            "--robots",
            "100",
            "--swarm",
            &format!("fdlow{}", std::process::id()),
        ],
        Some((1024, 1024)),
        Duration::from_secs(30),
    );
    let e = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{e}");
    assert!(e.contains("ulimit -n") && e.contains("100 robots"), "{e}");
    assert!(!e.contains("InternalFailure"), "{e}");
}

#[test]
fn a_low_soft_file_limit_is_raised_and_the_swarm_forms() {
    let _serial = e2e::serial();
    let hard = hard_file_limit();
    assert!(
        hard >= 1024,
        "the test needs a hard open-file limit of 1024 or more, not {hard}"
    );
    let sketch = letter_a();
    // 12 robots: the sim alone holds about 380 descriptors, more than 256.
    let out = run_binary_with(
        "coordinator",
        &[
            "run",
            "--sketch",
            &sketch,
            "--robots",
            "12",
            "--swarm",
            &format!("fdraise{}", std::process::id()),
        ],
        Some((256, hard)),
        Duration::from_secs(120),
    );
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "the run failed under a soft limit of 256: {e}"
    );
    assert!(
        String::from_utf8_lossy(&out.stdout).starts_with("converged"),
        "{e}"
    );
}

#[test]
fn a_sim_without_robots_and_an_agent_of_no_robot_say_so_and_exit() {
    let swarm = format!("refused{}", std::process::id());
    let out = run_binary("sim", &["--swarm", &swarm, "--robots", "0"]);
    assert_eq!(
        out.status.code(),
        Some(2),
        "sim --robots 0: {:?}",
        out.status
    );
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains("--robots 0"), "{e}");
    let out = run_binary("agent", &["--swarm", &swarm, "--id", "99999"]);
    assert_eq!(
        out.status.code(),
        Some(2),
        "agent --id 99999: {:?}",
        out.status
    );
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains("--id 99999"), "{e}");
}

/// The exit statuses `sim --help` and `agent --help` promise: 130 when a
/// signal stops them (not 0, not 1), and the help says so.
#[test]
fn a_sim_and_an_agent_stopped_by_sigterm_exit_130() {
    for name in ["sim", "agent", "bridge"] {
        let out = run_binary(name, &["--help"]);
        let help = String::from_utf8_lossy(&out.stdout);
        assert!(
            help.contains("Exit status") && help.contains("130"),
            "{name} --help: {help}"
        );
    }
    let swarm = format!("sigterm{}", std::process::id());
    let mut sim = e2e::Guard::spawn(
        Command::new(binary("sim"))
            .args([
                "--swarm", &swarm, "--robots", "1", "--mode", "realtime", "--run",
            ])
            .stdout(Stdio::null())
            .stderr(Stdio::piped()),
    );
    let mut agent = e2e::Guard::spawn(
        Command::new(binary("agent"))
            .args(["--swarm", &swarm, "--id", "0"])
            .stdout(Stdio::null())
            .stderr(Stdio::piped()),
    );
    std::thread::sleep(Duration::from_secs(2));
    assert!(
        sim.try_wait().is_none() && agent.try_wait().is_none(),
        "both run"
    );
    e2e::signal(agent.pid(), libc::SIGTERM);
    e2e::signal(sim.pid(), libc::SIGTERM);
    for (name, g) in [("agent", agent), ("sim", sim)] {
        let out = g.wait_output(Duration::from_secs(15));
        assert_eq!(
            out.status.code(),
            Some(130),
            "{name}: {:?} {}",
            out.status,
            String::from_utf8_lossy(&out.stderr)
        );
    }
}
