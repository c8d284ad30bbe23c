//! `coordinator serve --record DIR`, real processes: every drawing the page
//! forms becomes one MCAP file (`formation-0001.mcap`, `-0002`, ...),
//! finished with its report when the next drawing replaces it or the server
//! stops, and `coordinator replay` draws it. A directory that cannot be
//! written is refused at start-up.

mod page;

use e2e::{coordinator, serial, signal};
use page::{Server, form_png, wait_formed};
use serde_json::Value;
use std::collections::BTreeSet;
use std::path::Path;
use std::time::Duration;

const ROBOTS: usize = 6;

/// Posts a bundled drawing to the page and waits until its formation
/// reports formed; its epoch.
fn form(url: &str, sketch: &str) -> u64 {
    let png = std::fs::read(e2e::sketch(sketch)).unwrap();
    let epoch = form_png(url, &png);
    wait_formed(url, epoch, Duration::from_secs(120));
    epoch
}

/// What one recording holds: its topics, the robots with poses, and its
/// report attachment (None without a summary section or a report).
fn read(path: &Path) -> (BTreeSet<String>, BTreeSet<usize>, Option<Value>) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut topics = BTreeSet::new();
    let mut robots = BTreeSet::new();
    for m in mcap::MessageStream::new(&bytes).expect("an MCAP file") {
        let m = m.unwrap_or_else(|e| panic!("{} is cut short: {e}", path.display()));
        let topic = m.channel.topic.clone();
        if let Some(k) = topic
            .strip_prefix("/robot/")
            .and_then(|t| t.strip_suffix("/pose"))
            .and_then(|k| k.parse().ok())
        {
            robots.insert(k);
        }
        topics.insert(topic);
    }
    let summary = mcap::Summary::read(&bytes)
        .expect("a readable summary")
        .expect("a finished file has a summary");
    let report = summary
        .attachment_indexes
        .iter()
        .find(|a| a.name == "report.json")
        .map(|a| {
            let att = mcap::read::attachment(&bytes, a).expect("the report attachment");
            serde_json::from_slice(&att.data).expect("a JSON report")
        });
    (topics, robots, report)
}

#[test]
fn every_formation_of_the_page_is_recorded_in_a_file_of_its_own() {
    let _serial = serial();
    let dir = e2e::scratch("serve-record");
    let rec = dir.join("runs");
    let swarm = format!("srvrec{}", std::process::id());
    let robots = ROBOTS.to_string();
    let server = Server::start(&[
        "--robots",
        &robots,
        "--swarm",
        &swarm,
        "--record",
        rec.to_str().unwrap(),
    ]);
    let url = server.url.clone();
    let first = form(&url, "triangle.png");
    let second = form(&url, "square.png");
    assert!(second > first);
    // SIGINT: the server ends the formation in force and its recording.
    signal(server.guard.pid(), libc::SIGINT);
    let out = server.guard.wait_output(Duration::from_secs(60));
    assert!(out.status.success(), "{:?}", out.status);

    let mut files: Vec<_> = std::fs::read_dir(&rec)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    files.sort();
    assert_eq!(files, ["formation-0001.mcap", "formation-0002.mcap"]);
    for (name, epoch) in [
        ("formation-0001.mcap", first),
        ("formation-0002.mcap", second),
    ] {
        let (topics, robots, report) = read(&rec.join(name));
        for t in ["/sketch", "/formation/assignment", "/events", "/robots"] {
            assert!(topics.contains(t), "{name} has no {t}: {topics:?}");
        }
        assert_eq!(robots, (0..ROBOTS).collect(), "{name}");
        let report = report.unwrap_or_else(|| panic!("{name} has no report attached"));
        assert_eq!(report["epoch"].as_u64(), Some(epoch), "{name}: {report}");
        assert_eq!(report["converged"], true, "{name}: {report}");
        assert_eq!(report["reflected"], false, "{name}: {report}");
    }

    // A recording of the page replays like one of `coordinator run`.
    let figure = dir.join("second.png");
    let out = coordinator(
        &[
            "replay",
            rec.join("formation-0002.mcap").to_str().unwrap(),
            "--figure",
            figure.to_str().unwrap(),
        ],
        Duration::from_secs(60),
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(std::fs::metadata(&figure).unwrap().len() > 1000);

    // A server started again numbers on: nothing is overwritten.
    let server = Server::start(&[
        "--robots",
        "3",
        "--swarm",
        &format!("{swarm}b"),
        "--record",
        rec.to_str().unwrap(),
    ]);
    let url = server.url.clone();
    form(&url, "triangle.png");
    signal(server.guard.pid(), libc::SIGINT);
    let out = server.guard.wait_output(Duration::from_secs(60));
    assert!(out.status.success(), "{:?}", out.status);
    assert!(rec.join("formation-0003.mcap").is_file());
}

#[test]
fn a_record_directory_that_cannot_be_written_is_refused_at_start_up() {
    let _serial = serial();
    let dir = e2e::scratch("serve-record-bad");
    let file = dir.join("a-file");
    std::fs::write(&file, b"not a directory").unwrap();
    let out = coordinator(
        &[
            "serve",
            "--bind",
            "127.0.0.1:0",
            "--record",
            file.join("runs").to_str().unwrap(),
        ],
        Duration::from_secs(30),
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("cannot record into"), "{stderr}");
    assert!(stderr.contains("a directory you can write to"), "{stderr}");
}
