//! Helpers for the browser tests: start `coordinator serve` on a free
//! loopback port, drive Debian's headless Chromium over the DevTools
//! protocol (real Pointer Events from the browser's input pipeline), read
//! the page's state.

#![allow(dead_code)]

use e2e::{Guard, binary};
use headless_chrome::protocol::cdp::Input;
use headless_chrome::{Browser, LaunchOptions, Tab};
use serde_json::Value;
use std::ffi::OsStr;
use std::io::{Read, Write};
use std::net::TcpStream;
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Where `.ci/run` installs Chromium (Debian's `chromium` package).
pub const CHROMIUM: &str = "/usr/bin/chromium";

/// A running `coordinator serve`; the whole process group (coordinator,
/// sim, agents) is killed when dropped.
pub struct Server {
    pub guard: Guard,
    pub url: String,
}

impl Server {
    /// Starts `coordinator serve --bind 127.0.0.1:0 EXTRA` and waits for
    /// its "listening on http://ADDR/" line.
    pub fn start(extra: &[&str]) -> Self {
        Self::command("serve", &[&["--bind", "127.0.0.1:0"], extra].concat())
    }

    /// Starts `coordinator replay FILE --bind 127.0.0.1:0` and waits until
    /// it listens.
    pub fn replay(file: &std::path::Path) -> Self {
        Self::command("replay", &[file.to_str().unwrap(), "--bind", "127.0.0.1:0"])
    }

    /// `coordinator COMMAND ARGS`, once it printed its address.
    fn command(command: &str, args: &[&str]) -> Self {
        let guard = Guard::spawn(
            Command::new(binary("coordinator"))
                .arg(command)
                .args(args)
                .stdout(Stdio::piped())
                .stderr(Stdio::inherit()),
        );
        let lines = guard.stdout_lines();
        let deadline = Instant::now() + Duration::from_secs(60);
        let url = loop {
            let line = lines
                .recv_timeout(deadline.saturating_duration_since(Instant::now()))
                .unwrap_or_else(|_| {
                    panic!("`coordinator {command}` printed its address within 60 s")
                });
            if let Some(url) = line.strip_prefix("listening on ") {
                break url.to_string();
            }
        };
        Self { guard, url }
    }
}

/// Headless Chromium, as the machine notes say it runs here: one per
/// test binary, started by the first test that asks and shared by the
/// rest (each test holds `serial()` and opens tabs of its own, closed when
/// dropped), killed when the test binary exits. Started again if it died.
/// Fails (does not skip) when Chromium is missing.
pub fn browser() -> Browser {
    static SHARED: Mutex<Option<Browser>> = Mutex::new(None);
    let mut shared = SHARED.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(b) = shared.as_ref()
        && b.get_version().is_ok()
    {
        return b.clone();
    }
    let b = launch();
    *shared = Some(b.clone());
    b
}

/// The pids of the Chromiums this test binary started, and their profile
/// directories: SIGKILLed and removed when it exits.
static LAUNCHED: Mutex<Vec<(u32, PathBuf)>> = Mutex::new(Vec::new());

extern "C" fn kill_launched() {
    let Ok(launched) = LAUNCHED.try_lock() else {
        return;
    };
    for (pid, profile) in launched.iter() {
        e2e::signal(*pid, libc::SIGKILL);
        // SAFETY: waitpid(2) on a child of this process (headless_chrome
        // spawned it and never waits for it): it is reaped, not left a
        // zombie.
        unsafe { libc::waitpid(*pid as libc::pid_t, std::ptr::null_mut(), 0) };
        // Its renderers may still write into the profile for a moment
        // after it is gone.
        for _ in 0..40 {
            if std::fs::remove_dir_all(profile).is_ok() || !profile.exists() {
                break;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
    }
}

/// Starts headless Chromium with a profile in a scratch directory, to be
/// killed when the test binary exits.
fn launch() -> Browser {
    assert!(
        std::path::Path::new(CHROMIUM).is_file(),
        "{CHROMIUM} is missing: install Debian's chromium (`apt-get install -y chromium`; .ci/run does)"
    );
    let args: Vec<&OsStr> = [
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
    ]
    .iter()
    .map(OsStr::new)
    .collect();
    let profile = e2e::scratch("chromium-profile");
    let options = LaunchOptions::default_builder()
        .path(Some(CHROMIUM.into()))
        .headless(true)
        .sandbox(false)
        .window_size(Some((1280, 900)))
        .idle_browser_timeout(Duration::from_secs(600))
        .user_data_dir(Some(profile.clone()))
        .args(args)
        .build()
        .expect("valid launch options");
    let browser = Browser::new(options).expect("headless chromium starts");
    let mut launched = LAUNCHED.lock().unwrap_or_else(|e| e.into_inner());
    if launched.is_empty() {
        // SAFETY: registers a plain function, run once at exit.
        unsafe { libc::atexit(kill_launched) };
    }
    if let Some(pid) = browser.get_process_id() {
        launched.push((pid, profile));
    }
    browser
}

/// A tab of the shared browser, closed when dropped (a failed test leaves
/// no page running in the next one's browser).
pub struct Page(Arc<Tab>);

impl std::ops::Deref for Page {
    type Target = Tab;
    fn deref(&self) -> &Tab {
        &self.0
    }
}

impl Drop for Page {
    fn drop(&mut self) {
        let _ = self.0.close(false);
    }
}

/// A new blank tab of `browser`.
pub fn new_tab(browser: &Browser) -> Page {
    let tab = browser.new_tab().expect("a tab opens");
    tab.set_default_timeout(Duration::from_secs(20));
    Page(tab)
}

/// Opens `url` in a new tab and waits for the page's script to load.
pub fn open(browser: &Browser, url: &str) -> Page {
    let tab = new_tab(browser);
    tab.navigate_to(url).expect("the page loads");
    tab.wait_until_navigated().expect("navigation completes");
    wait_for(&tab, "window.__sketch && window.__sketch.cfg !== null", 20);
    tab
}

/// Evaluates `expr` in the page and returns it as JSON.
pub fn eval(tab: &Tab, expr: &str) -> Value {
    evaluate(tab, expr, &format!("JSON.stringify(({expr}))"), false)
}

/// Evaluates a promise-returning `expr` and returns its value as JSON.
pub fn eval_async(tab: &Tab, expr: &str) -> Value {
    let wrapped = format!("(async () => JSON.stringify(await ({expr})))()");
    evaluate(tab, expr, &wrapped, true)
}

/// Evaluates `wrapped` (`expr` turned into a JSON string) and parses it.
fn evaluate(tab: &Tab, expr: &str, wrapped: &str, await_promise: bool) -> Value {
    let r = tab
        .evaluate(wrapped, await_promise)
        .unwrap_or_else(|e| panic!("cannot evaluate {expr}: {e}"));
    match r.value {
        Some(Value::String(s)) => serde_json::from_str(&s).expect("JSON from the page"),
        other => panic!("{expr} gave {other:?}"),
    }
}

/// Waits until `expr` is true in the page, at most `secs` seconds; panics
/// with the page's status otherwise.
pub fn wait_for(tab: &Tab, expr: &str, secs: u64) {
    let start = Instant::now();
    while start.elapsed() < Duration::from_secs(secs) {
        if let Ok(r) = tab.evaluate(&format!("!!({expr})"), false)
            && r.value == Some(Value::Bool(true))
        {
            return;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let status = tab
        .evaluate(
            "(() => { const s = document.getElementById('status'); return s ? s.dataset.state + ': ' + s.textContent : 'no status'; })()",
            false,
        )
        .ok()
        .and_then(|r| r.value);
    panic!("waited {secs} s for `{expr}`; the page says {status:?}");
}

/// The status element: (data-state, data-epoch, text).
pub fn status(tab: &Tab) -> (String, u64, String) {
    let v = eval(
        tab,
        "(() => { const s = document.getElementById('status'); return [s.dataset.state, Number(s.dataset.epoch), s.textContent]; })()",
    );
    (
        v[0].as_str()
            .unwrap_or_else(|| panic!("the status has no data-state: {v}"))
            .to_string(),
        v[1].as_u64()
            .unwrap_or_else(|| panic!("the status has no numeric data-epoch: {v}")),
        v[2].as_str()
            .unwrap_or_else(|| panic!("the status has no text: {v}"))
            .to_string(),
    )
}

/// Waits until the status says `state` for a formation of at least `epoch`.
pub fn wait_state(tab: &Tab, state: &str, epoch: u64, secs: u64) -> String {
    wait_for(
        tab,
        &format!(
            "document.getElementById('status').dataset.state === '{state}' && Number(document.getElementById('status').dataset.epoch) >= {epoch}"
        ),
        secs,
    );
    status(tab).2
}

/// Clicks the element `selector` (a real mouse click at its middle).
pub fn click(tab: &Tab, selector: &str) {
    tab.find_element(selector)
        .unwrap_or_else(|e| panic!("no {selector}: {e}"))
        .click()
        .unwrap_or_else(|e| panic!("cannot click {selector}: {e}"));
}

/// How a stroke is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pointer {
    Mouse,
    Pen,
    Finger,
}

/// The drawing canvas's box in page pixels: (left, top, width, height).
pub fn ink_box(tab: &Tab) -> (f64, f64, f64, f64) {
    let v = eval(
        tab,
        "(() => { const r = document.getElementById('ink').getBoundingClientRect(); return [r.left, r.top, r.width, r.height]; })()",
    );
    let f = |k: usize| v[k].as_f64().expect("a number");
    (f(0), f(1), f(2), f(3))
}

fn mouse(tab: &Tab, kind: Input::DispatchMouseEventTypeOption, x: f64, y: f64, pen: bool) {
    let pressed = !matches!(kind, Input::DispatchMouseEventTypeOption::MouseReleased);
    tab.call_method(Input::DispatchMouseEvent {
        Type: kind,
        x,
        y,
        modifiers: None,
        timestamp: None,
        button: Some(Input::MouseButton::Left),
        buttons: Some(if pressed { 1 } else { 0 }),
        click_count: Some(1),
        force: pen.then_some(0.5),
        tangential_pressure: None,
        tilt_x: None,
        tilt_y: None,
        twist: None,
        delta_x: None,
        delta_y: None,
        pointer_Type: Some(if pen {
            Input::DispatchMouseEventPointer_TypeOption::Pen
        } else {
            Input::DispatchMouseEventPointer_TypeOption::Mouse
        }),
    })
    .expect("the browser takes the pointer event");
}

fn touch(tab: &Tab, kind: Input::DispatchTouchEventTypeOption, at: Option<(f64, f64)>) {
    let touch_points = at
        .map(|(x, y)| Input::TouchPoint {
            x,
            y,
            radius_x: Some(4.0),
            radius_y: Some(4.0),
            rotation_angle: None,
            force: Some(0.5),
            tangential_pressure: None,
            tilt_x: None,
            tilt_y: None,
            twist: None,
            id: Some(1.0),
        })
        .into_iter()
        .collect();
    tab.call_method(Input::DispatchTouchEvent {
        Type: kind,
        touch_points,
        modifiers: None,
        timestamp: None,
    })
    .expect("the browser takes the touch event");
}

/// Pixels between the pointer moves next to every point of a stroke: the
/// page smooths a stroke through the midpoints of its samples, so these
/// set how round its corners are drawn.
const FINE_STEP_PX: f64 = 6.0;

/// At most this many pixels between the moves along the rest of a straight
/// run (samples in line with their neighbours change nothing drawn; each
/// move costs the browser a frame).
const COARSE_STEP_PX: f64 = 40.0;

/// The pointer's positions from `a` to `b` (without `a`): one move
/// [`FINE_STEP_PX`] from each end, [`COARSE_STEP_PX`] or less apart in
/// between; a short segment in fine steps throughout.
fn moves(a: (f64, f64), b: (f64, f64)) -> Vec<(f64, f64)> {
    let len = (b.0 - a.0).hypot(b.1 - a.1);
    let at = |d: f64| {
        let t = d / len;
        (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1))
    };
    if len <= 4.0 * FINE_STEP_PX {
        let steps = (len / FINE_STEP_PX).ceil().max(1.0) as usize;
        return (1..=steps)
            .map(|k| at(len * k as f64 / steps as f64))
            .collect();
    }
    let inner = len - 2.0 * FINE_STEP_PX;
    let steps = (inner / COARSE_STEP_PX).ceil().max(1.0) as usize;
    let mut out = vec![at(FINE_STEP_PX)];
    out.extend((1..=steps).map(|k| at(FINE_STEP_PX + inner * k as f64 / steps as f64)));
    out.push(b);
    out
}

/// Draws one stroke through `points` (fractions of the canvas: 0,0 top
/// left, 1,1 bottom right), pressing at the first and lifting at the last,
/// moving along straight lines between them ([`moves`]).
pub fn stroke(tab: &Tab, pointer: Pointer, points: &[(f64, f64)]) {
    use Input::DispatchMouseEventTypeOption as M;
    use Input::DispatchTouchEventTypeOption as T;
    let (left, top, w, h) = ink_box(tab);
    let px = |p: (f64, f64)| (left + p.0 * w, top + p.1 * h);
    let mut path = vec![px(points[0])];
    for pair in points.windows(2) {
        path.extend(moves(px(pair[0]), px(pair[1])));
    }
    let (first, last) = (path[0], *path.last().expect("a path"));
    match pointer {
        Pointer::Mouse | Pointer::Pen => {
            let pen = pointer == Pointer::Pen;
            mouse(tab, M::MouseMoved, first.0, first.1, pen);
            mouse(tab, M::MousePressed, first.0, first.1, pen);
            for p in &path[1..] {
                mouse(tab, M::MouseMoved, p.0, p.1, pen);
            }
            mouse(tab, M::MouseReleased, last.0, last.1, pen);
        }
        Pointer::Finger => {
            touch(tab, T::TouchStart, Some(first));
            for p in &path[1..] {
                touch(tab, T::TouchMove, Some(*p));
            }
            touch(tab, T::TouchEnd, None);
        }
    }
}

/// Strokes in the page's model.
pub fn stroke_count(tab: &Tab) -> u64 {
    eval(tab, "window.__sketch.strokes.length")
        .as_u64()
        .expect("a count")
}

/// Dark pixels on the drawing canvas (what the person sees of the ink).
pub fn ink_pixels(tab: &Tab) -> u64 {
    eval(
        tab,
        "(() => { const c = document.getElementById('ink'); const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data; let n = 0; for (let i = 3; i < d.length; i += 4) if (d[i] > 40) n++; return n; })()",
    )
    .as_u64()
    .expect("a count")
}

/// Waits until the preview settled; returns (targets shown, hint text).
pub fn preview(tab: &Tab) -> (u64, String) {
    wait_for(tab, "!window.__sketch.previewPending", 10);
    let v = eval(
        tab,
        "[Number(document.getElementById('hint').dataset.targets), document.getElementById('hint').textContent]",
    );
    (
        v[0].as_u64()
            .unwrap_or_else(|| panic!("the hint has no numeric data-targets: {v}")),
        v[1].as_str()
            .unwrap_or_else(|| panic!("the hint has no text: {v}"))
            .to_string(),
    )
}

/// The letter "A" in three strokes: left leg, right leg (from the apex),
/// the crossbar; each pen-down its own stroke. Pointers: mouse, pen,
/// finger.
pub fn draw_letter_a(tab: &Tab) {
    stroke(
        tab,
        Pointer::Mouse,
        &[(0.30, 0.80), (0.40, 0.50), (0.50, 0.20)],
    );
    stroke(
        tab,
        Pointer::Pen,
        &[(0.50, 0.20), (0.60, 0.50), (0.70, 0.80)],
    );
    stroke(
        tab,
        Pointer::Finger,
        &[(0.38, 0.58), (0.50, 0.58), (0.62, 0.58)],
    );
}

/// Shows the page as a phone (`mobile`: the viewport meta tag applies,
/// touch is on) or a desktop window of `width x height` CSS pixels, and
/// waits until the page fitted its arena to it.
pub fn viewport(tab: &Tab, width: u32, height: u32, mobile: bool) {
    use headless_chrome::protocol::cdp::Emulation;
    tab.call_method(Emulation::SetDeviceMetricsOverride {
        width,
        height,
        device_scale_factor: if mobile { 3.0 } else { 1.0 },
        mobile,
        scale: None,
        screen_width: Some(width),
        screen_height: Some(height),
        position_x: None,
        position_y: None,
        dont_set_visible_size: None,
        screen_orientation: None,
        viewport: None,
        display_feature: None,
        device_posture: None,
    })
    .expect("the browser takes the viewport");
    tab.call_method(Emulation::SetTouchEmulationEnabled {
        enabled: mobile,
        max_touch_points: mobile.then_some(2),
    })
    .expect("the browser takes touch emulation");
    wait_for(
        tab,
        &format!("window.innerWidth === {width} && window.innerHeight === {height}"),
        10,
    );
    // The page fits its arena on the resize event.
    eval(tab, "(window.dispatchEvent(new Event('resize')), true)");
}

/// Taps the element `selector` with a finger (touch start and end at its
/// middle).
pub fn tap(tab: &Tab, selector: &str) {
    use Input::DispatchTouchEventTypeOption as T;
    let v = eval(
        tab,
        &format!(
            "(() => {{ const r = document.querySelector('{selector}').getBoundingClientRect(); return [r.left + r.width / 2, r.top + r.height / 2]; }})()"
        ),
    );
    let at = (v[0].as_f64().expect("x"), v[1].as_f64().expect("y"));
    touch(tab, T::TouchStart, Some(at));
    touch(tab, T::TouchEnd, None);
}

/// Draws `strokes` (each a list of points, fractions of the canvas) with
/// `pointer`, one pen-down each.
pub fn draw<S: AsRef<[(f64, f64)]>>(tab: &Tab, pointer: Pointer, strokes: &[S]) {
    for s in strokes {
        stroke(tab, pointer, s.as_ref());
    }
}

/// An "F" in three strokes: the stem, the top bar, the middle bar.
pub const LETTER_F: &[&[(f64, f64)]] = &[
    &[(0.38, 0.18), (0.38, 0.50), (0.38, 0.85)],
    &[(0.38, 0.18), (0.52, 0.18), (0.66, 0.18)],
    &[(0.38, 0.50), (0.49, 0.50), (0.60, 0.50)],
];

/// A five-pointed star in one stroke (tip, lower right, upper left, upper
/// right, lower left, tip).
pub const STAR: &[&[(f64, f64)]] = &[&[
    (0.50, 0.10),
    (0.66, 0.88),
    (0.25, 0.38),
    (0.75, 0.38),
    (0.34, 0.88),
    (0.50, 0.10),
]];

/// A house: the walls and floor in one stroke, the roof in another.
pub const HOUSE: &[&[(f64, f64)]] = &[
    &[
        (0.34, 0.45),
        (0.34, 0.88),
        (0.66, 0.88),
        (0.66, 0.45),
        (0.34, 0.45),
    ],
    &[(0.30, 0.47), (0.50, 0.12), (0.70, 0.47)],
];

/// Whether the page scrolls: (scroll height, inner height, scroll width,
/// inner width).
pub fn scroll_extent(tab: &Tab) -> (f64, f64, f64, f64) {
    let v = eval(
        tab,
        "[document.scrollingElement.scrollHeight, window.innerHeight, document.scrollingElement.scrollWidth, window.innerWidth]",
    );
    let f = |k: usize| v[k].as_f64().expect("a number");
    (f(0), f(1), f(2), f(3))
}

/// The box of the element `selector` in page pixels: (left, top, width,
/// height).
pub fn element_box(tab: &Tab, selector: &str) -> (f64, f64, f64, f64) {
    let v = eval(
        tab,
        &format!(
            "(() => {{ const r = document.querySelector('{selector}').getBoundingClientRect(); return [r.left, r.top, r.width, r.height]; }})()"
        ),
    );
    let f = |k: usize| v[k].as_f64().expect("a number");
    (f(0), f(1), f(2), f(3))
}

/// Writes a PNG of the page as shown to `path`.
pub fn screenshot(tab: &Tab, path: &std::path::Path) {
    let shot = tab
        .capture_screenshot(
            headless_chrome::protocol::cdp::Page::CaptureScreenshotFormatOption::Png,
            None,
            None,
            true,
        )
        .expect("a screenshot");
    assert!(shot.starts_with(b"\x89PNG"));
    std::fs::write(path, &shot).expect("the screenshot is written");
}

/// Makes the page count its requests to `path` (the query string aside)
/// and keep the last body sent there (`window.__sent`: {count, body,
/// stacks: when and from where each was sent}). Only that path: the
/// counter once took `/api/form` as a prefix and also counted the page's
/// `GET /api/formation`, which it sends when a frame of the new formation
/// arrives before the answer to Done does (more often under load): the
/// "double send" it reported was that.
pub fn watch_requests(tab: &Tab, path: &str) {
    eval(
        tab,
        &format!(
            "(() => {{ window.__sent = {{count: 0, body: null, stacks: []}}; const real = window.fetch; window.fetch = (path, init) => {{ if (String(path).split('?')[0] === '{path}') {{ window.__sent.count += 1; window.__sent.body = init && init.body; window.__sent.stacks.push(performance.now().toFixed(0) + ' ' + new Error().stack); }} return real(path, init); }}; return true; }})()"
        ),
    );
}

/// `METHOD path` with `headers` and `body` to the server at `url`: the
/// status and the body.
pub fn request(
    url: &str,
    method: &str,
    path: &str,
    headers: &[(&str, &str)],
    body: &[u8],
) -> (u16, String) {
    let addr = url.trim_start_matches("http://").trim_end_matches('/');
    let mut tcp = TcpStream::connect(addr).unwrap();
    tcp.set_read_timeout(Some(Duration::from_secs(40))).unwrap();
    tcp.set_write_timeout(Some(Duration::from_secs(10)))
        .unwrap();
    let mut head = format!(
        "{method} {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\nContent-Length: {}\r\n",
        body.len()
    );
    for (name, value) in headers {
        head += &format!("{name}: {value}\r\n");
    }
    head += "\r\n";
    tcp.write_all(head.as_bytes()).unwrap();
    tcp.write_all(body).unwrap();
    let mut out = Vec::new();
    tcp.read_to_end(&mut out)
        .expect("the server answered within 40 s");
    let text = String::from_utf8_lossy(&out).into_owned();
    let status = text
        .get(9..12)
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("not an HTTP answer: {text}"));
    let body = text.split_once("\r\n\r\n").map_or("", |(_, b)| b);
    (status, body.to_string())
}

/// Posts the PNG `png` to the page's `/api/form`, as Done does: the epoch
/// of the formation it started.
pub fn form_png(url: &str, png: &[u8]) -> u64 {
    let (status, body) = request(
        url,
        "POST",
        "/api/form",
        &[("Content-Type", "image/png")],
        png,
    );
    assert_eq!(status, 200, "{body}");
    serde_json::from_str::<Value>(&body).unwrap()["epoch"]
        .as_u64()
        .expect("the answer names its epoch")
}

/// Waits up to `limit` until `/api/report` says formation `epoch` formed;
/// that report (the test fails with the last one seen otherwise).
pub fn wait_formed(url: &str, epoch: u64, limit: Duration) -> Value {
    let report = || {
        let (status, body) = request(url, "GET", "/api/report", &[], b"");
        (status == 200)
            .then(|| serde_json::from_str::<Value>(&body).ok())
            .flatten()
    };
    let mut last = None;
    let formed = e2e::wait_until(limit, || {
        last = report();
        last.as_ref()
            .is_some_and(|r| r["epoch"].as_u64() == Some(epoch) && r["converged"] == true)
    });
    assert!(formed, "formation {epoch} never formed: {last:?}");
    last.unwrap()
}

/// Where the arena point `p` (metres) is on the page, in page pixels
/// (through the page's own view: turned on a phone held upright).
pub fn arena_px(tab: &Tab, p: [f64; 2]) -> (f64, f64) {
    let (left, top, _, _) = ink_box(tab);
    let v = eval(
        tab,
        &format!("Arena.toPx(window.__sketch, [{}, {}])", p[0], p[1]),
    );
    (
        left + v[0].as_f64().expect("x"),
        top + v[1].as_f64().expect("y"),
    )
}

/// A mouse drag through `points` (page pixels, pressed at the first,
/// released at the last), with Shift held when `shift`; `pause` between
/// moves, so the page sees a hand's pace.
pub fn mouse_drag(tab: &Tab, points: &[(f64, f64)], shift: bool, pause: Duration) {
    use Input::DispatchMouseEventTypeOption as M;
    let send = |kind: M, (x, y): (f64, f64)| {
        let pressed = !matches!(kind, M::MouseReleased);
        tab.call_method(Input::DispatchMouseEvent {
            Type: kind,
            x,
            y,
            modifiers: shift.then_some(8),
            timestamp: None,
            button: Some(Input::MouseButton::Left),
            buttons: Some(u32::from(pressed)),
            click_count: Some(1),
            force: None,
            tangential_pressure: None,
            tilt_x: None,
            tilt_y: None,
            twist: None,
            delta_x: None,
            delta_y: None,
            pointer_Type: Some(Input::DispatchMouseEventPointer_TypeOption::Mouse),
        })
        .expect("the browser takes the mouse event");
    };
    let (first, last) = (points[0], *points.last().expect("points"));
    send(M::MouseMoved, first);
    send(M::MousePressed, first);
    for p in &points[1..] {
        std::thread::sleep(pause);
        send(M::MouseMoved, *p);
    }
    send(M::MouseReleased, last);
}

/// A gesture of two fingers: `a[k]` and `b[k]` are where each finger is
/// at move k (page pixels); down at the first, up after the last, `pause`
/// between moves.
pub fn two_fingers(tab: &Tab, a: &[(f64, f64)], b: &[(f64, f64)], pause: Duration) {
    use Input::DispatchTouchEventTypeOption as T;
    let point = |(x, y): (f64, f64), id: f64| Input::TouchPoint {
        x,
        y,
        radius_x: Some(4.0),
        radius_y: Some(4.0),
        rotation_angle: None,
        force: Some(0.5),
        tangential_pressure: None,
        tilt_x: None,
        tilt_y: None,
        twist: None,
        id: Some(id),
    };
    let send = |kind: T, points: Vec<Input::TouchPoint>| {
        tab.call_method(Input::DispatchTouchEvent {
            Type: kind,
            touch_points: points,
            modifiers: None,
            timestamp: None,
        })
        .expect("the browser takes the touch event");
    };
    send(T::TouchStart, vec![point(a[0], 1.0), point(b[0], 2.0)]);
    for (pa, pb) in a.iter().zip(b).skip(1) {
        std::thread::sleep(pause);
        send(T::TouchMove, vec![point(*pa, 1.0), point(*pb, 2.0)]);
    }
    send(T::TouchEnd, Vec::new());
}
