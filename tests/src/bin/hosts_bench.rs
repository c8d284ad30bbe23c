//! `hosts_bench`: what hosts cost, measured as the tests run them
//! (BENCHMARKS.md "Hosts across network namespaces"). It builds three
//! network namespaces joined by veth pairs (`e2e::netns`, removed at the
//! end, whatever happens), makes per-host keys, and
//!
//! 1. runs the 20-robot lockstep big house (seed 1) with 0, 1 and 2 hosts
//!    (`--max-robots 7` each: 20, then 13 + 7, then 6 + 7 + 7 robots),
//!    `--trials` times each, the coordinator and the sim in namespace A
//!    and each host in a namespace of its own, and prints each run's
//!    steps/s and step period from its report;
//! 2. runs `loop_latency` in namespace A with its remote agent and side B
//!    in namespace B over mutual TLS (the bridge pair alone), and prints
//!    its lines.
//!
//! ```sh
//! cargo build --release --workspace --bins --examples
//! taskset -c 0,1 target/release/hosts_bench [--trials 3] [--loops 3000]
//! ```
//!
//! Needs root (network namespaces). Nothing leaves the machine: the
//! addresses (192.0.2.0/24) exist only inside the namespaces.

use e2e::hosts::{coordinator, finish, keyed_host, keys_for};
use e2e::netns::Net;
use std::process::Stdio;
use std::time::Instant;

fn arg(args: &[String], flag: &str, default: u32) -> u32 {
    args.windows(2)
        .find(|w| w[0] == flag)
        .map(|w| {
            w[1].parse().unwrap_or_else(|_| {
                eprintln!("hosts_bench: {flag} {} is not a count", w[1]);
                std::process::exit(2)
            })
        })
        .unwrap_or(default)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.iter().any(|a| a == "--help" || a == "-h") {
        println!("usage: hosts_bench [--trials T] [--loops L]   (root; see the source's header)");
        return;
    }
    let trials = arg(&args, "--trials", 3);
    let loops = arg(&args, "--loops", 3000);
    if std::env::var_os("SKETCHSWARM_BIN_DIR").is_none() {
        let exe = std::env::current_exe().expect("own path");
        let dir = exe.parent().expect("in target/<profile>").to_path_buf();
        // SAFETY: set before this program starts any thread.
        unsafe { std::env::set_var("SKETCHSWARM_BIN_DIR", dir) };
    }
    // The namespaces go when `net` drops: at the end of `bench`, or while
    // a panic unwinds.
    let code = bench(trials, loops);
    std::process::exit(code);
}

fn bench(trials: u32, loops: u32) -> i32 {
    let net = Net::new(3);
    net.wait_linked();
    let keys = keys_for("hosts_bench", &["b", "c"]);
    let sketch = e2e::sketch("big_house.png");
    println!("| hosts | trial | steps/s | step period p50 / p99 (ms) | formed | wall s |");
    println!("|---|---:|---:|---:|---|---:|");
    for hosts in 0..=2usize {
        for trial in 1..=trials {
            let swarm = format!("hbench{}h{hosts}t{trial}", std::process::id());
            let names = ["b", "c"][..hosts].join(",");
            let mut run_args = vec![
                "--sketch", &sketch, "--robots", "20", "--seed", "1", "--mode", "lockstep",
                "--swarm", &swarm,
            ];
            let started = Instant::now();
            let (report, _guards) = if hosts == 0 {
                let report = e2e::scratch(&swarm).join("report.json");
                let out = net
                    .hub()
                    .command(e2e::binary("coordinator"))
                    .arg("run")
                    .args(&run_args)
                    .arg("--report")
                    .arg(&report)
                    .stdout(Stdio::null())
                    .stderr(Stdio::null())
                    .status()
                    .expect("coordinator runs");
                assert!(out.success(), "the local run failed: {out}");
                (e2e::read_json(&report), Vec::new())
            } else {
                run_args.extend(["--hosts", &names]);
                let (run, report) = coordinator(&net, &keys, &swarm, &run_args);
                let guards: Vec<_> = ["b", "c"][..hosts]
                    .iter()
                    .enumerate()
                    .map(|(i, h)| {
                        keyed_host(&net, &net.spaces[i + 1], &keys.join(format!("host-{h}")), 7)
                    })
                    .collect();
                let (r, _) = finish(run, &report);
                (r, guards)
            };
            let f = |k: &str| report[k].as_f64().unwrap_or(f64::NAN);
            println!(
                "| {hosts} | {trial} | {:.0} | {:.1} / {:.1} | {} | {:.1} |",
                f("steps_per_s"),
                f("step_period_p50_us") / 1e3,
                f("step_period_p99_us") / 1e3,
                report["converged"],
                started.elapsed().as_secs_f64(),
            );
        }
    }
    let examples = e2e::bin_dir().join("examples").join("loop_latency");
    if !examples.is_file() {
        eprintln!(
            "hosts_bench: {} is missing: cargo build --release --workspace --bins --examples",
            examples.display()
        );
        return 2;
    }
    println!("\nloop_latency {loops}, side B and the remote agent in namespace B, mutual TLS:");
    let out = net
        .hub()
        .command(&examples)
        .arg(loops.to_string())
        .env("LOOP_LATENCY_NETNS_B", &net.spaces[1].name)
        .env("LOOP_LATENCY_ENDPOINT", e2e::hosts::endpoint(&net))
        .env("LOOP_LATENCY_KEYS", e2e::hosts::keys("hosts_bench_loop"))
        .stderr(Stdio::inherit())
        .output()
        .expect("loop_latency runs");
    print!("{}", String::from_utf8_lossy(&out.stdout));
    if !out.status.success() {
        eprintln!("hosts_bench: loop_latency failed: {}", out.status);
        return 1;
    }
    0
}
