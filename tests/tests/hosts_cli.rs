//! `coordinator host` on its own, before any coordinator listens: no
//! network namespace needed (it connects to a free port on the loopback,
//! where nothing answers).

use e2e::{Guard, binary};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// A port on 127.0.0.1 nothing listens on (bound, then let go).
fn free_port() -> u16 {
    let l = std::net::TcpListener::bind("127.0.0.1:0").expect("a port on the loopback");
    l.local_addr().expect("its address").port()
}

/// A host started before its coordinator waits for one (Zenoh's open of a
/// client retries until the router answers) and says so; SIGTERM then
/// stops it at once, with 130, as SIGINT would. Before, it sat in Zenoh's
/// open and a SIGTERM was lost on it.
#[test]
fn a_host_waiting_for_its_coordinator_stops_on_sigterm() {
    let endpoint = format!("tcp/127.0.0.1:{}", free_port());
    for signal in [libc::SIGTERM, libc::SIGINT] {
        let host = Guard::spawn(
            Command::new(binary("coordinator"))
                .args(["host", "--connect", &endpoint, "--name", "waiting"])
                .stdout(Stdio::null())
                .stderr(Stdio::piped()),
        );
        let lines = host.stderr_lines();
        let start = Instant::now();
        let mut seen = Vec::new();
        while !seen
            .iter()
            .any(|l: &String| l.contains("no coordinator answers"))
        {
            assert!(
                start.elapsed() < Duration::from_secs(30),
                "the host did not say it waits; it said:\n{}",
                seen.join("\n")
            );
            if let Ok(l) = lines.recv_timeout(Duration::from_millis(100)) {
                seen.push(l);
            }
        }
        let signalled = Instant::now();
        e2e::signal(host.pid(), signal);
        let out = host.wait_output(Duration::from_secs(10));
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(130), "signal {signal}: {stderr}");
        assert!(stderr.contains("host waiting: stopping"), "{stderr}");
        eprintln!(
            "signal {signal}: stopped {:.0} ms after it",
            signalled.elapsed().as_secs_f64() * 1e3
        );
    }
}
