//! The sketch page in a real browser: headless Chromium (Debian's
//! `chromium`) opens `coordinator serve`, draws with pointer events (mouse,
//! pen and finger), presses the page's buttons and waits for what the page
//! reports. The swarm behind it is real: one sim and one agent process per
//! robot, realtime. Two cores: one server and one browser at a time
//! (`serial`).

mod page;

use e2e::{Guard, binary, processes_matching, serial};
use page::{
    Pointer, Server, browser, click, draw_letter_a, eval, eval_async, ink_pixels, open, preview,
    status, stroke, stroke_count, wait_state,
};
use std::io::{Read, Write};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const STRAIGHT: &str =
    "This sketch is a straight line: add a bend so the robots can hold its shape";

#[test]
fn empty_canvas_straight_line_undo_and_clear_are_explained() {
    let _g = serial();
    let server = Server::start(&["--robots", "10", "--seed", "2"]);
    let chrome = browser();
    let tab = open(&chrome, &server.url);
    wait_state(&tab, "idle", 0, 20);
    let (_, _, text) = status(&tab);
    assert_eq!(text, "10 robots ready: draw a shape, then press Done");

    // Nothing to send on an empty canvas: Done is off (and the server
    // would refuse an empty drawing in plain words).
    assert_eq!(eval(&tab, "document.getElementById('done').disabled"), true);
    let empty = eval_async(
        &tab,
        "(async () => { const c = document.createElement('canvas'); c.width = 200; c.height = 100; const x = c.getContext('2d'); x.fillStyle = 'white'; x.fillRect(0, 0, 200, 100); const b = await new Promise(r => c.toBlob(r, 'image/png')); const r = await fetch('/api/form', {method: 'POST', headers: {'content-type': 'image/png'}, body: b}); return [r.status, (await r.json()).error]; })()",
    );
    assert_eq!(empty, serde_json::json!([422, "Draw something first"]));

    // Three dashes on one line (each pen-down a stroke of its own): the
    // preview already says why the robots cannot hold it.
    stroke(&tab, Pointer::Mouse, &[(0.15, 0.5), (0.27, 0.5)]);
    stroke(&tab, Pointer::Pen, &[(0.40, 0.5), (0.52, 0.5)]);
    stroke(&tab, Pointer::Finger, &[(0.65, 0.5), (0.77, 0.5)]);
    assert_eq!(
        eval(&tab, "window.__sketch.strokes.map(s => s.joined)"),
        serde_json::json!([false, false, false])
    );
    let (targets, hint) = preview(&tab);
    assert_eq!(targets, 0, "{hint}");
    assert_eq!(hint, STRAIGHT);
    let dashes = ink_pixels(&tab);
    assert!(dashes > 0);
    click(&tab, "#done");
    let text = wait_state(&tab, "error", 0, 10);
    assert_eq!(text, STRAIGHT);

    // New Line, then a stroke: it starts with a straight line from the
    // last dash's end; the stroke goes up from there: a bend.
    click(&tab, "#newline");
    assert_eq!(
        eval(
            &tab,
            "document.getElementById('newline').getAttribute('aria-pressed')"
        ),
        "true"
    );
    stroke(&tab, Pointer::Mouse, &[(0.85, 0.5), (0.85, 0.15)]);
    assert_eq!(eval(&tab, "window.__sketch.strokes[3].joined"), true);
    assert_eq!(
        eval(
            &tab,
            "document.getElementById('newline').getAttribute('aria-pressed')"
        ),
        "false",
        "New Line joins one stroke only"
    );
    let (targets, hint) = preview(&tab);
    assert!(targets >= 3, "{targets} targets: {hint}");
    assert!(
        hint.starts_with("The blue dots show where the robots will stand"),
        "{hint}"
    );
    let count = eval(&tab, "document.getElementById('count').textContent");
    assert!(
        count.as_str().unwrap().starts_with("Your drawing will use")
            && count.as_str().unwrap().contains("10 robots"),
        "{count}"
    );
    assert!(ink_pixels(&tab) > dashes);
    let (state, _, _) = status(&tab);
    assert_eq!(state, "idle", "drawing again clears the error");

    // Undo takes exactly the last stroke back.
    click(&tab, "#undo");
    assert_eq!(stroke_count(&tab), 3);
    assert_eq!(ink_pixels(&tab), dashes);
    let (targets, hint) = preview(&tab);
    assert_eq!(targets, 0);
    assert_eq!(hint, STRAIGHT);

    // Uploads that are not drawings, or too big, are refused with a reason.
    let bad = eval_async(
        &tab,
        "fetch('/api/preview', {method: 'POST', body: 'not an image'}).then(async r => [r.status, (await r.json()).error])",
    );
    assert_eq!(bad[0], 400, "{bad}");
    assert!(
        bad[1].as_str().unwrap().contains("not a PNG or JPEG"),
        "{bad}"
    );
    let big = eval_async(
        &tab,
        "fetch('/api/preview', {method: 'POST', body: new Uint8Array(9 * 1024 * 1024)}).then(async r => [r.status, (await r.json()).error])",
    );
    assert_eq!(big[0], 413, "{big}");
    assert!(
        big[1].as_str().unwrap().contains("larger than 8 MiB"),
        "{big}"
    );

    // Clear: nothing left, nothing previewed, the error gone.
    click(&tab, "#clear");
    assert_eq!(stroke_count(&tab), 0);
    assert_eq!(ink_pixels(&tab), 0);
    let (targets, _) = preview(&tab);
    assert_eq!(targets, 0);
    let (state, _, _) = status(&tab);
    assert_eq!(state, "idle");
    // Nothing was ever formed.
    assert_eq!(
        eval(&tab, "window.__sketch.formation"),
        serde_json::Value::Null
    );
}

#[test]
fn draw_press_done_and_watch_the_swarm_form_then_reform() {
    let _g = serial();
    let server = Server::start(&["--robots", "12", "--seed", "4"]);
    let chrome = browser();
    let tab = open(&chrome, &server.url);
    wait_state(&tab, "idle", 0, 20);

    draw_letter_a(&tab);
    assert_eq!(stroke_count(&tab), 3);
    assert_eq!(
        eval(&tab, "window.__sketch.strokes.map(s => s.joined)"),
        serde_json::json!([false, false, false]),
        "every pen-down is a stroke of its own"
    );
    let (targets, hint) = preview(&tab);
    assert!((3..=12).contains(&targets), "{targets}: {hint}");

    let t0 = std::time::Instant::now();
    click(&tab, "#done");
    let moving = wait_state(&tab, "moving", 1, 20);
    assert!(
        moving.contains("moving") || moving.contains("Sending"),
        "{moving}"
    );
    let formed = wait_state(&tab, "formed", 1, 90);
    let wall = t0.elapsed().as_secs_f64();
    assert!(formed.starts_with("Formed in "), "{formed}");
    let placed = eval(&tab, "window.__sketch.formation.placed.length")
        .as_u64()
        .unwrap();
    assert_eq!(placed, targets, "the formation holds the previewed targets");
    // The live view: every robot streamed, one frame per step.
    let st = eval(&tab, "window.__stream");
    let frames = st["frames"].as_f64().unwrap();
    let seconds = (st["lastMs"].as_f64().unwrap() - st["firstMs"].as_f64().unwrap()) / 1000.0;
    let steps = st["lastStep"].as_f64().unwrap() - st["firstStep"].as_f64().unwrap();
    assert!(frames > 30.0, "{st}");
    assert_eq!(
        eval(&tab, "window.__sketch.frame.poses.length").as_u64(),
        Some(12)
    );
    eprintln!(
        "stream: {frames} frames over {seconds:.1} s = {:.1} Hz ({:.2} frames per sim step); Done -> formed {wall:.1} s wall; page: {formed}",
        (frames - 1.0) / seconds,
        frames / steps.max(1.0)
    );
    let shot = tab
        .capture_screenshot(
            headless_chrome::protocol::cdp::Page::CaptureScreenshotFormatOption::Png,
            None,
            None,
            true,
        )
        .expect("a screenshot");
    // In the scratch directory: the tracked docs/page_desktop.png and
    // docs/page_phone.png come from tests/tests/page_shots.rs, run by
    // hand, never from a test run.
    let path = e2e::scratch("browser-shot").join("sketch_page.png");
    std::fs::write(&path, &shot).expect("the scratch directory is writable");
    assert!(shot.starts_with(b"\x89PNG"));
    eprintln!("screenshot: {}", path.display());

    // Draw again: the swarm re-forms from where it stands.
    let before = eval(&tab, "window.__sketch.frame.poses");
    click(&tab, "#clear");
    stroke(&tab, Pointer::Mouse, &[(0.25, 0.75), (0.75, 0.75)]);
    stroke(&tab, Pointer::Mouse, &[(0.75, 0.75), (0.5, 0.3)]);
    stroke(&tab, Pointer::Mouse, &[(0.5, 0.3), (0.25, 0.75)]);
    preview(&tab);
    click(&tab, "#done");
    let formed2 = wait_state(&tab, "formed", 2, 90);
    assert!(formed2.starts_with("Formed in "), "{formed2}");
    let epoch = eval(&tab, "window.__sketch.formationEpoch").as_u64();
    assert_eq!(epoch, Some(2));
    let after = eval(&tab, "window.__sketch.frame.poses");
    assert_ne!(before, after, "the robots moved to the new shape");
    eprintln!("re-formed: {formed2}");
}

#[test]
fn ctrl_c_stops_the_server_and_every_robot_process() {
    let _g = serial();
    let swarm = format!("servestop{}", std::process::id());
    let mut server = Server::start(&["--robots", "3", "--swarm", &swarm]);
    // A request naming another host is refused (no DNS rebinding).
    let addr = server
        .url
        .trim_start_matches("http://")
        .trim_end_matches('/');
    let mut tcp = std::net::TcpStream::connect(addr).unwrap();
    write!(
        tcp,
        "GET /api/config HTTP/1.1\r\nHost: robots.example:80\r\nConnection: close\r\n\r\n"
    )
    .unwrap();
    let mut answer = String::new();
    tcp.read_to_string(&mut answer).unwrap();
    assert!(answer.starts_with("HTTP/1.1 421"), "{answer}");
    assert!(answer.contains("This server answers only at"), "{answer}");
    // Exactly the swarm's sim and its 3 agents run (the server's own
    // command line names the swarm too, and is not counted).
    let robots = || {
        let mut sims = 0;
        let mut agents = Vec::new();
        for p in e2e::procs::processes() {
            if !p.has("--swarm", &swarm) {
                continue;
            }
            if p.is("sim") {
                sims += 1;
            } else if p.is("agent") {
                agents.push(p.args.clone());
            }
        }
        agents.sort();
        (sims, agents)
    };
    let has_ids = |agents: &[Vec<String>]| {
        let mut ids: Vec<String> = agents
            .iter()
            .filter_map(|a| a.windows(2).find(|w| w[0] == "--id").map(|w| w[1].clone()))
            .collect();
        ids.sort();
        ids == ["0", "1", "2"]
    };
    assert!(
        e2e::wait_until(Duration::from_secs(30), || {
            let (sims, agents) = robots();
            sims == 1 && agents.len() == 3 && has_ids(&agents)
        }),
        "not exactly one sim and agents 0, 1, 2: {:?}",
        robots()
    );

    // SAFETY: kill(2) on the child this test started.
    unsafe { libc::kill(server.guard.pid() as libc::pid_t, libc::SIGINT) };
    let start = Instant::now();
    let status = loop {
        if let Some(s) = server.guard.try_wait() {
            break s;
        }
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "still running 20 s after Ctrl-C"
        );
        std::thread::sleep(Duration::from_millis(50));
    };
    assert!(status.success(), "{status:?}");
    let left = processes_matching(&swarm);
    assert!(left.is_empty(), "left running: {left:?}");
}

#[test]
fn binding_beyond_loopback_warns_loudly() {
    let _g = serial();
    let guard = Guard::spawn(
        Command::new(binary("coordinator"))
            .args(["serve", "--robots", "1", "--bind", "0.0.0.0:0"])
            .stdout(Stdio::null())
            .stderr(Stdio::piped()),
    );
    let rx = guard.stderr_lines();
    let start = Instant::now();
    let mut seen = Vec::new();
    while start.elapsed() < Duration::from_secs(30) {
        if let Ok(line) = rx.recv_timeout(Duration::from_millis(200)) {
            seen.push(line);
            if seen.iter().any(|l| l.contains("--bind 127.0.0.1:")) {
                break;
            }
        }
    }
    let text = seen.join("\n");
    assert!(text.contains("WARNING"), "{text}");
    assert!(text.contains("reachable from other computers"), "{text}");
    assert!(text.contains("--bind 127.0.0.1:"), "{text}");
}

/// GET `path` from `addr` over plain HTTP/1.1: (status code, body).
fn http_get(addr: &str, path: &str) -> (u16, String) {
    let mut tcp = std::net::TcpStream::connect(addr).unwrap();
    tcp.set_read_timeout(Some(Duration::from_secs(20))).unwrap();
    write!(
        tcp,
        "GET {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\r\n"
    )
    .unwrap();
    let mut answer = String::new();
    tcp.read_to_string(&mut answer).unwrap();
    let (head, body) = answer
        .split_once("\r\n\r\n")
        .unwrap_or_else(|| panic!("no HTTP answer for {path}: {answer}"));
    assert!(
        !head
            .to_ascii_lowercase()
            .contains("transfer-encoding: chunked"),
        "{path}: chunked answer, not read here: {head}"
    );
    let code = head
        .split_whitespace()
        .nth(1)
        .and_then(|c| c.parse().ok())
        .unwrap_or_else(|| panic!("{path}: bad status line: {head}"));
    (code, body.to_string())
}

/// The values of `attr="..."` in `html`.
fn attribute_values(html: &str, attr: &str) -> Vec<String> {
    let key = format!("{attr}=\"");
    html.match_indices(&key)
        .map(|(at, _)| {
            let rest = &html[at + key.len()..];
            rest[..rest.find('"').expect("a closing quote")].to_string()
        })
        .collect()
}

/// "Every asset is served by the binary (no internet)": the page and
/// everything it loads come from the server itself, and nothing in them
/// names another host (no absolute or protocol-relative URL, every request
/// the script makes is to a path of its own origin). No browser needed.
#[test]
fn the_page_and_its_assets_name_no_other_host() {
    let _g = serial();
    let server = Server::start(&["--robots", "2", "--seed", "1"]);
    let addr = server
        .url
        .trim_start_matches("http://")
        .trim_end_matches('/')
        .to_string();
    let (code, index) = http_get(&addr, "/");
    assert_eq!(code, 200, "{index}");
    let linked: Vec<String> = ["src", "href"]
        .iter()
        .flat_map(|a| attribute_values(&index, a))
        .collect();
    assert!(
        linked.contains(&"/app.js".to_string()) && linked.contains(&"/style.css".to_string()),
        "the page does not load its script and style: {linked:?}"
    );
    let mut bodies = vec![("/".to_string(), index)];
    for url in &linked {
        assert!(
            url.starts_with('/') && !url.starts_with("//"),
            "the page loads {url:?}, not a path of its own server"
        );
        let (code, body) = http_get(&addr, url);
        assert_eq!(code, 200, "{url}: {body}");
        bodies.push((url.clone(), body));
    }
    for (url, body) in &bodies {
        for bad in ["://", "\"//", "'//", "(//", "`//", "@import"] {
            let line = body.lines().find(|l| l.contains(bad));
            assert!(line.is_none(), "{url} holds {bad:?}: {line:?}");
        }
    }
    // Every request the script makes names a path of this origin.
    let script = &bodies.iter().find(|(u, _)| u == "/app.js").unwrap().1;
    let mut calls = 0;
    for call in ["api(\"", "fetch(\"", "EventSource(\"", "WebSocket(\""] {
        for (at, _) in script.match_indices(call) {
            calls += 1;
            let target = &script[at + call.len()..];
            assert!(
                target.starts_with('/') && !target.starts_with("//"),
                "app.js requests {}",
                &target[..target.find('"').unwrap_or(target.len())]
            );
        }
    }
    assert!(calls >= 3, "the script's requests were not found ({calls})");
}
