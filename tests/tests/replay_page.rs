//! The replay page in a real browser: a run with a scheduled fault is
//! recorded (`coordinator run --scenario ... --record run.mcap`, real sim
//! and agent processes, lockstep), `coordinator replay run.mcap --bind
//! 127.0.0.1:0` serves it, headless Chromium opens it, plays it, jumps to
//! the fault's mark on the scrubber, and the robots the page drew there
//! are the recording's at that moment (read here with the `mcap` crate).

mod page;

use e2e::serial;
use page::{browser, click, eval, screenshot, viewport, wait_for};
use serde_json::Value;
use std::collections::BTreeMap;
use std::time::Duration;

/// What the recording holds, read with the `mcap` crate: each step's
/// poses by log time, the fault times, each assignment's stopped robots.
struct Recorded {
    steps: BTreeMap<u64, BTreeMap<usize, (f64, f64)>>,
    faults: Vec<f64>,
    assignments: Vec<(u64, Vec<u64>)>,
}

fn read_recording(bytes: &[u8]) -> Recorded {
    let mut r = Recorded {
        steps: BTreeMap::new(),
        faults: Vec::new(),
        assignments: Vec::new(),
    };
    for m in mcap::MessageStream::new(bytes).expect("an MCAP file") {
        let m = m.expect("a finished recording reads to its end");
        let topic = m.channel.topic.as_str();
        let v: Value = serde_json::from_slice(&m.data).expect("JSON messages");
        if let Some(k) = topic
            .strip_prefix("/robot/")
            .and_then(|t| t.strip_suffix("/pose"))
        {
            let p = &v["pose"]["position"];
            r.steps.entry(m.log_time).or_default().insert(
                k.parse().unwrap(),
                (p["x"].as_f64().unwrap(), p["y"].as_f64().unwrap()),
            );
        } else if topic == "/events" && v["kind"] == "fault" {
            r.faults.push(v["time_s"].as_f64().unwrap());
        } else if topic == "/formation/assignment" {
            let stopped = v["stopped"]
                .as_array()
                .unwrap()
                .iter()
                .map(|k| k.as_u64().unwrap())
                .collect();
            r.assignments.push((m.log_time, stopped));
        }
    }
    r.faults.sort_by(f64::total_cmp);
    r
}

#[test]
fn the_replay_page_plays_and_shows_the_recorded_robots_at_the_fault_mark() {
    let _g = serial();
    let dir = e2e::scratch("replay-page");
    let mcap_path = dir.join("run.mcap");
    let scenario = e2e::repo_root().join("examples/scenarios/letter_a_faults.toml");
    let (_, out) = e2e::run_report(
        "replay-page-run",
        &[
            "--scenario",
            scenario.to_str().unwrap(),
            "--swarm",
            "replaypage",
            "--record",
            mcap_path.to_str().unwrap(),
        ],
        Duration::from_secs(120),
    );
    e2e::assert_success(&out);
    let rec = read_recording(&std::fs::read(&mcap_path).expect("the recording"));
    assert!(!rec.faults.is_empty(), "the scheduled kill is recorded");

    let server = page::Server::replay(&mcap_path);
    let url = server.url.clone();
    // A loopback server answers only to its own names (DNS rebinding).
    let get = |host: &str| {
        use std::io::{Read, Write};
        let addr = url.trim_start_matches("http://").trim_end_matches('/');
        let mut tcp = std::net::TcpStream::connect(addr).unwrap();
        tcp.set_read_timeout(Some(Duration::from_secs(20))).unwrap();
        write!(
            tcp,
            "GET /api/replay HTTP/1.1\r\nHost: {host}\r\nConnection: close\r\n\r\n"
        )
        .unwrap();
        let mut out = String::new();
        tcp.read_to_string(&mut out).unwrap();
        out
    };
    let own = get(url.trim_start_matches("http://").trim_end_matches('/'));
    assert!(
        own.starts_with("HTTP/1.1 200"),
        "{}",
        &own[..80.min(own.len())]
    );
    assert!(own.contains("\"times\":["), "the recording as JSON");
    let other = get("replay.example.com");
    assert!(other.starts_with("HTTP/1.1 421"), "{other}");
    let chrome = browser();
    let tab = page::new_tab(&chrome);
    viewport(&tab, 1280, 800, false);
    tab.navigate_to(&url).expect("the page loads");
    tab.wait_until_navigated().expect("navigation completes");
    wait_for(
        &tab,
        "window.__replay && window.__replay.drawn !== null",
        30,
    );
    let status = |tab: &headless_chrome::Tab| {
        eval(
            tab,
            "(() => { const s = document.getElementById('status'); return [s.dataset.state, Number(s.dataset.t), s.textContent]; })()",
        )
    };
    let first = status(&tab);
    assert_eq!(first[0], "paused", "{first}");
    // Speeds from 0.25x to 8x.
    assert_eq!(
        eval(
            &tab,
            "[...document.querySelectorAll('#speed option')].map(o => Number(o.value))"
        ),
        serde_json::json!([0.25, 0.5, 1, 2, 4, 8])
    );
    // The report is beside the arena.
    let report = eval(&tab, "document.getElementById('report').textContent");
    assert!(report.as_str().unwrap().contains("Formedyes"), "{report}");

    // Play: the clock runs.
    click(&tab, "#play");
    let t0 = first[1].as_f64().unwrap();
    wait_for(
        &tab,
        &format!(
            "document.getElementById('status').dataset.state === 'playing' && Number(document.getElementById('status').dataset.t) > {t0} + 0.3"
        ),
        20,
    );

    // The fault's mark on the scrubber, clicked: the page stops there.
    let marks = eval(
        &tab,
        "[...document.querySelectorAll('#marks .mark.fault')].map(b => Number(b.dataset.t))",
    );
    let marks: Vec<f64> = marks
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert_eq!(marks.len(), rec.faults.len(), "one mark per fault");
    for (m, f) in marks.iter().zip(&rec.faults) {
        assert!(
            (m - f).abs() < 1e-9,
            "marks {marks:?}, faults {:?}",
            rec.faults
        );
    }
    let epochs = eval(
        &tab,
        "document.querySelectorAll('#marks .mark.epoch').length",
    );
    assert_eq!(
        epochs.as_u64().unwrap() as usize,
        rec.assignments.len() - 1,
        "a mark for every formation after the first"
    );
    // (Robots killed together may be detected a step apart: two marks
    // almost on one spot; the click lands on one of them.)
    click(&tab, "#marks .mark.fault");
    wait_for(
        &tab,
        "document.getElementById('status').dataset.state === 'paused' && [...document.querySelectorAll('#marks .mark.fault')].some(b => Math.abs(window.__replay.t - Number(b.dataset.t)) < 1e-9)",
        10,
    );
    let fault_t = eval(&tab, "window.__replay.t").as_f64().unwrap();
    assert!(
        rec.faults.iter().any(|f| (f - fault_t).abs() < 1e-9),
        "the page stopped at {fault_t} s, not at a recorded fault {:?}",
        rec.faults
    );
    let drawn = eval(&tab, "window.__replay.drawn");

    // The step drawn is the recording's last at or before the fault.
    let limit = (fault_t * 1e9).round() as u64;
    let (&log_time, poses) = rec
        .steps
        .range(..=limit)
        .next_back()
        .expect("steps before the fault");
    let t = drawn["t"].as_f64().unwrap();
    assert!(
        (t - log_time as f64 * 1e-9).abs() < 1e-6,
        "drawn at {t} s, the recording's step is at {} s",
        log_time as f64 * 1e-9
    );
    let drawn_poses = drawn["poses"].as_array().unwrap();
    assert_eq!(drawn_poses.len(), poses.len(), "every robot drawn");
    for (&k, &(x, y)) in poses {
        let p = &drawn_poses[k];
        let (dx, dy) = (p[0].as_f64().unwrap() - x, p[1].as_f64().unwrap() - y);
        assert!(
            dx.hypot(dy) < 1e-3,
            "robot {k} drawn at {p}, recorded at ({x:.4}, {y:.4})"
        );
    }
    // Stopped robots as the formation in force then says.
    let stopped = &rec
        .assignments
        .iter()
        .rev()
        .find(|(at, _)| *at <= log_time)
        .expect("a formation in force at the fault")
        .1;
    assert_eq!(drawn["stopped"], serde_json::json!(stopped));
    // And the canvas shows a robot at every recorded position: inside each
    // disc (off its centre, where a stopped robot's white cross is) is
    // neither the paper's white nor the band's grey.
    let pixels = eval(
        &tab,
        "(() => { const R = window.__replay, c = document.getElementById('arena'), ctx = c.getContext('2d'), dpr = c.width / c.getBoundingClientRect().width; const off = 0.6 * R.cfg.robot_diameter_m / 2 * R.scale; return R.drawn.poses.map(p => { const [x, y] = Arena.toPx(R, p); return [...ctx.getImageData(Math.round((x + off) * dpr), Math.round(y * dpr), 1, 1).data]; }); })()",
    );
    for (k, px) in pixels.as_array().unwrap().iter().enumerate() {
        let rgb: Vec<u64> = px.as_array().unwrap()[..3]
            .iter()
            .map(|v| v.as_u64().unwrap())
            .collect();
        assert!(
            rgb != [255, 255, 255] && rgb != [0xe9, 0xec, 0xf1],
            "no robot drawn at robot {k}'s position: {rgb:?}"
        );
    }
    // The events list shows the fault as past.
    let past_faults = eval(
        &tab,
        "document.querySelectorAll('#events li.fault:not(.future)').length",
    );
    assert!(past_faults.as_u64().unwrap() >= 1, "{past_faults}");
    // A click on the middle of the scrubber goes to the middle of the run.
    click(&tab, "#scrub");
    wait_for(
        &tab,
        &format!("Math.abs(window.__replay.t - {fault_t}) > 0.5"),
        10,
    );
    let middle = eval(
        &tab,
        "(() => { const R = window.__replay, ts = R.data.times; return [R.t, (ts[0] + ts[ts.length - 1]) / 2, document.getElementById('status').dataset.state]; })()",
    );
    let (t, mid) = (middle[0].as_f64().unwrap(), middle[1].as_f64().unwrap());
    assert!((t - mid).abs() < 0.05 * mid, "{middle}");
    assert_eq!(middle[2], "paused");
    let shot = dir.join("replay_page.png");
    screenshot(&tab, &shot);
    eprintln!("screenshot: {}", shot.display());
}
