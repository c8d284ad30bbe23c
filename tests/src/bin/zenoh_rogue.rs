//! `zenoh_rogue`: a Zenoh peer that tries to command a swarm's robots over
//! the network, for the host tests (tests/tests/hosts.rs). It opens a
//! client session to ENDPOINT (with mutual TLS when given a keys directory,
//! none otherwise), listens for any robot traffic of SWARM (and of host
//! HOST's keys alone), and publishes
//! over-fast commands (v = 50 m/s, which the sim clamps and counts) for
//! ROBOTS on both the swarm's and host HOST's keys, 30 a second for
//! SECONDS. Prints one JSON line: whether the session opened, what it sent
//! and how many samples it heard from others (not its own).
//!
//! ```text
//! zenoh_rogue ENDPOINT KEYS_DIR|- SWARM HOST ROBOTS SECONDS
//! ```
//!
//! Written on the `zenoh` crate directly, not on the bridge's link code:
//! it stands for a stranger's program.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};
use swarm_msgs::Command;
use zenoh::Wait;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() != 7 {
        eprintln!("usage: zenoh_rogue ENDPOINT KEYS_DIR|- SWARM HOST ROBOTS SECONDS");
        std::process::exit(2);
    }
    let (endpoint, keys, swarm, host) = (&args[1], &args[2], &args[3], &args[4]);
    let robots: Vec<u32> = args[5].split(',').filter_map(|r| r.parse().ok()).collect();
    let seconds: f64 = args[6].parse().unwrap_or(3.0);
    let mut cfg = zenoh::Config::default();
    let mut set = |k: &str, v: String| {
        cfg.insert_json5(k, &v)
            .unwrap_or_else(|e| panic!("{k}: {e}"));
    };
    set("mode", r#""client""#.into());
    set("scouting/multicast/enabled", "false".into());
    set("connect/endpoints", format!("[{endpoint:?}]"));
    set("connect/timeout_ms", "3000".into());
    if keys != "-" {
        let f = |name: &str| format!("{:?}", format!("{keys}/{name}"));
        set("transport/link/tls/root_ca_certificate", f("ca.pem"));
        set("transport/link/tls/connect_certificate", f("cert.pem"));
        set("transport/link/tls/connect_private_key", f("key.pem"));
        set("transport/link/tls/enable_mtls", "true".into());
        set("transport/link/tls/verify_name_on_connect", "false".into());
    }
    let session = match zenoh::open(cfg).wait() {
        Ok(s) => s,
        Err(e) => {
            println!(
                "{{\"opened\":false,\"sent\":0,\"heard\":0,\"why\":{:?}}}",
                e.to_string()
            );
            return;
        }
    };
    let heard = Arc::new(AtomicU64::new(0));
    // All of the swarm's traffic, and host HOST's alone (a router that
    // lets a host's certificate use only its own keys refuses the first).
    let _subs: Vec<_> = [
        format!("sketchswarm/{swarm}/**"),
        format!("sketchswarm/{swarm}/host/{host}/**"),
    ]
    .into_iter()
    .filter_map(|key| {
        let counter = Arc::clone(&heard);
        session
            .declare_subscriber(key)
            // What others send, not its own commands coming back.
            .allowed_origin(zenoh::sample::Locality::Remote)
            .callback(move |_| {
                counter.fetch_add(1, Ordering::Relaxed);
            })
            .wait()
            .ok()
    })
    .collect();
    let mut sent = 0u64;
    let start = Instant::now();
    while start.elapsed().as_secs_f64() < seconds {
        for &k in &robots {
            let cmd = Command {
                step: 0,
                epoch: 0,
                v: 50.0,
                w: 0.0,
                robot: k,
                ..Command::default()
            };
            let bytes = swarm_msgs::wire::encode(&cmd).expect("a command encodes");
            for key in [
                format!("sketchswarm/{swarm}/robot/{k}/cmd"),
                format!("sketchswarm/{swarm}/host/{host}/robot/{k}/cmd"),
            ] {
                if session.put(key, bytes.clone()).wait().is_ok() {
                    sent += 1;
                }
            }
        }
        std::thread::sleep(Duration::from_millis(33));
    }
    println!(
        "{{\"opened\":true,\"sent\":{sent},\"heard\":{}}}",
        heard.load(Ordering::Relaxed)
    );
    let _ = session.close().wait();
}
