//! A recorded lockstep run is the same run as an unrecorded one, however
//! slow the disk: `run --record x.mcap` onto a FIFO whose reader stops
//! reading for several seconds (a disk that stalls) still evaluates every
//! step and records every step once, and the criterion is judged at the
//! same step as the same run without `--record`.
//!
//! Before the recording got a thread of its own and the lockstep sim
//! waited for its coordinator, a supervisor stuck behind a write let the
//! sim run hundreds of steps ahead: iceoryx2 dropped the snapshots past its
//! 256-step buffer unread ("supervisor fell behind"), they were missing
//! from the recording, and the criterion was judged late.

use e2e::{Run, Snapshots, serial};
use std::fs::File;
use std::io::Read;
use std::os::unix::ffi::OsStrExt;
use std::os::unix::fs::OpenOptionsExt;
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// How long the FIFO's reader stops reading once the robots move: a
/// lockstep sim makes far more than 256 steps meanwhile.
const STALL: Duration = Duration::from_secs(6);

/// The run, the same both times (default seed): a hold long enough that
/// the run goes on well past the stall's first seconds.
fn args(swarm: &str) -> Vec<String> {
    [
        "run",
        "--sketch",
        &e2e::sketch("big_house.png"),
        "--robots",
        "20",
        "--mode",
        "lockstep",
        "--hold",
        "15",
        "--max-sim-time",
        "60",
        "--swarm",
        swarm,
    ]
    .map(String::from)
    .to_vec()
}

fn strs(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

fn mkfifo(path: &Path) {
    let c = std::ffi::CString::new(path.as_os_str().as_bytes()).unwrap();
    // SAFETY: a NUL-terminated path; mkfifo(3) only reads it.
    let r = unsafe { libc::mkfifo(c.as_ptr(), 0o600) };
    assert_eq!(
        r,
        0,
        "mkfifo {}: {}",
        path.display(),
        std::io::Error::last_os_error()
    );
}

/// Opens the FIFO's read end at once (so the coordinator finds a reader),
/// then reads it on a thread to its end, stopping for [`STALL`] once
/// `stall` is set; everything read.
fn read_with_stall(path: &Path, stall: Arc<AtomicBool>) -> std::thread::JoinHandle<Vec<u8>> {
    let mut f = File::options()
        .read(true)
        .custom_flags(libc::O_NONBLOCK)
        .open(path)
        .expect("the FIFO opens for reading");
    // Blocking reads from here on: read(2) then waits for the writer.
    // SAFETY: fcntl(2) on a descriptor this function owns.
    unsafe {
        use std::os::fd::AsRawFd;
        let fd = f.as_raw_fd();
        let flags = libc::fcntl(fd, libc::F_GETFL);
        libc::fcntl(fd, libc::F_SETFL, flags & !libc::O_NONBLOCK);
    }
    std::thread::spawn(move || {
        let mut bytes = Vec::new();
        let mut buf = vec![0u8; 1 << 16];
        let mut stalled = false;
        let mut writer_seen = false;
        loop {
            match f.read(&mut buf) {
                Ok(0) if writer_seen => break,
                // No writer yet (the read end was opened first).
                Ok(0) => std::thread::sleep(Duration::from_millis(5)),
                Ok(n) => {
                    writer_seen = true;
                    bytes.extend_from_slice(&buf[..n]);
                }
                Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {
                    std::thread::sleep(Duration::from_millis(5))
                }
                Err(e) => panic!("reading the FIFO: {e}"),
            }
            if !stalled && stall.load(Ordering::SeqCst) {
                stalled = true;
                std::thread::sleep(STALL);
            }
        }
        bytes
    })
}

/// The steps the recording holds, in file order (robot 0's applied
/// command carries its step).
fn recorded_steps(mcap_bytes: &[u8]) -> Vec<u64> {
    let mut steps = Vec::new();
    for m in mcap::MessageStream::new(mcap_bytes).expect("an MCAP file") {
        let m = m.unwrap_or_else(|e| panic!("the recording is cut short: {e}"));
        if m.channel.topic == "/robot/0/cmd" {
            let v: serde_json::Value = serde_json::from_slice(&m.data).expect("a JSON command");
            steps.push(v["step"].as_u64().expect("a step number"));
        }
    }
    steps
}

#[test]
fn a_recording_onto_a_stalled_disk_holds_every_step_and_converges_at_the_same_step() {
    let _g = serial();
    let limit = Duration::from_secs(90);

    let a = args("reclsplain");
    let plain = Run::start("record-lockstep-plain", &strs(&a));
    let (plain, out) = plain.finish(limit);
    e2e::assert_success(&out);
    assert_eq!(plain["converged"], true, "{plain}");

    let dir = e2e::scratch("record-lockstep-fifo");
    let fifo = dir.join("run.mcap");
    mkfifo(&fifo);
    let stall = Arc::new(AtomicBool::new(false));
    let reader = read_with_stall(&fifo, Arc::clone(&stall));
    let mut a = args("reclsrec");
    a.extend(["--record".to_string(), fifo.to_str().unwrap().to_string()]);
    let run = Run::start("record-lockstep-rec", &strs(&a));
    let mut watch = Snapshots::open("reclsrec", Duration::from_secs(30));
    let moving = watch.wait_for(Duration::from_secs(30), |s| {
        s.status.paused == 0 && s.status.time_s > 0.1
    });
    if moving.is_none() {
        stall.store(true, Ordering::SeqCst);
        let out = run.guard.wait_output(Duration::from_secs(5));
        panic!(
            "the recorded run did not start moving within 30 s:\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    stall.store(true, Ordering::SeqCst);
    let (rec, out) = run.finish(limit);
    e2e::assert_success(&out);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("fell behind"), "{stderr}");
    let bytes = reader.join().expect("the reader thread");

    // The criterion judged at the same step, at the same simulated time.
    assert_eq!(rec["converged"], true, "{rec}");
    assert_eq!(
        rec["steps"], plain["steps"],
        "recorded {rec}\nplain {plain}"
    );
    assert_eq!(rec["convergence_time_s"], plain["convergence_time_s"]);
    assert_eq!(rec["recording_error"], serde_json::Value::Null);

    // Every step from the first supervised one to the one judged, once each.
    let steps = recorded_steps(&bytes);
    let last = rec["steps"].as_u64().unwrap();
    let first = *steps.first().expect("the recording holds steps");
    eprintln!(
        "recorded steps {first}..={:?} ({} of them), judged at step {last}; wall {} s recorded, {} s plain",
        steps.last(),
        steps.len(),
        rec["wall_time_s"],
        plain["wall_time_s"]
    );
    assert_eq!(first, 0, "the recording starts at step {first}");
    assert_eq!(steps.last(), Some(&last), "the recording ends elsewhere");
    let gaps: Vec<(u64, u64)> = steps
        .windows(2)
        .filter(|w| w[1] != w[0] + 1)
        .map(|w| (w[0], w[1]))
        .take(10)
        .collect();
    assert!(
        gaps.is_empty(),
        "{} steps recorded of {first}..={last}; jumps (from, to): {gaps:?}",
        steps.len()
    );
}
