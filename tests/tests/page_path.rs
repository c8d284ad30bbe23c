//! The pen in the loop (issue 18), in headless Chromium against the real
//! swarm (`coordinator serve`: sim and agents as processes): a teacher
//! draws three frames, plays them, draws a path and the last shape
//! travels along it; the formed shape dragged with the mouse (moved, then
//! turned with Shift) and with two fingers on a phone follows and forms
//! again where it was put; bad paths and Go before formed are refused in
//! words; drawing again mid-travel re-forms from where the robots are; a
//! fast triple click on Done under a slowed CPU sends one drawing.

mod page;

use e2e::serial;
use page::{
    HOUSE, LETTER_F, Pointer, STAR, Server, arena_px, browser, click, draw, eval, eval_async,
    mouse_drag, open, preview, status, stroke, two_fingers, viewport, wait_for, wait_state,
    watch_requests,
};
use serde_json::Value;
use std::time::{Duration, Instant};

/// `strokes` shrunk to `k` of their size about the canvas's middle (a
/// shape small enough to travel in the arena).
fn small(strokes: &[&[(f64, f64)]], k: f64) -> Vec<Vec<(f64, f64)>> {
    strokes
        .iter()
        .map(|s| {
            s.iter()
                .map(|&(x, y)| (0.5 + k * (x - 0.5), 0.5 + k * (y - 0.5)))
                .collect()
        })
        .collect()
}

fn f64s(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap_or_else(|| panic!("not a list: {v}"))
        .iter()
        .map(|x| x.as_f64().expect("a number"))
        .collect()
}

/// The centroid of the formation's robots in the newest frame the page
/// got, and that frame's reference pose `[x, y, turn]` (zeros if none).
fn shape_now(tab: &headless_chrome::Tab) -> ([f64; 2], [f64; 3]) {
    let v = eval(
        tab,
        "(() => { const s = window.__sketch, f = s.formation, p = s.frame.poses; \
         const ids = f.robot_for_target; let x = 0, y = 0; \
         for (const k of ids) { x += p[k][0]; y += p[k][1]; } \
         return [x / ids.length, y / ids.length].concat(s.frame.reference || [0, 0, 0]); })()",
    );
    let v = f64s(&v);
    ([v[0], v[1]], [v[2], v[3], v[4]])
}

/// The report at /api/report once `ok` holds for it (within `secs`).
fn report_when(tab: &headless_chrome::Tab, secs: u64, ok: impl Fn(&Value) -> bool) -> Value {
    let start = Instant::now();
    loop {
        let r = eval_async(tab, "fetch('/api/report').then((r) => r.json())");
        if ok(&r) {
            return r;
        }
        assert!(
            start.elapsed() < Duration::from_secs(secs),
            "no such report within {secs} s; the newest: {r}"
        );
        std::thread::sleep(Duration::from_millis(200));
    }
}

/// The distance from `p` to the polyline `path`.
fn distance_to(path: &[[f64; 2]], p: [f64; 2]) -> f64 {
    path.windows(2)
        .map(|w| {
            let (a, b) = (w[0], w[1]);
            let d = [b[0] - a[0], b[1] - a[1]];
            let len2 = (d[0] * d[0] + d[1] * d[1]).max(1e-12);
            let t = (((p[0] - a[0]) * d[0] + (p[1] - a[1]) * d[1]) / len2).clamp(0.0, 1.0);
            (p[0] - a[0] - t * d[0]).hypot(p[1] - a[1] - t * d[1])
        })
        .fold(f64::INFINITY, f64::min)
}

fn points(v: &Value) -> Vec<[f64; 2]> {
    v.as_array()
        .expect("a list of points")
        .iter()
        .map(|p| {
            let p = f64s(p);
            [p[0], p[1]]
        })
        .collect()
}

#[test]
fn a_teacher_plays_three_frames_then_the_last_shape_travels_along_a_drawn_path() {
    let _g = serial();
    let server = Server::start(&["--robots", "5", "--seed", "7"]);
    let chrome = browser();
    let tab = open(&chrome, &server.url);
    wait_state(&tab, "idle", 0, 20);
    assert_eq!(
        eval(&tab, "document.getElementById('drawpath').disabled"),
        true,
        "Draw path before any shape"
    );
    eval(
        &tab,
        "(document.getElementById('hold').value = '0.5', true)",
    );
    for (k, shape) in [LETTER_F, STAR, HOUSE].into_iter().enumerate() {
        draw(&tab, Pointer::Mouse, &small(shape, 0.55));
        let (targets, hint) = preview(&tab);
        assert!(targets >= 3, "frame {}: {targets} targets: {hint}", k + 1);
        click(&tab, "#addframe");
        wait_for(
            &tab,
            &format!("window.__sketch.frames.length === {}", k + 1),
            10,
        );
    }
    click(&tab, "#play");
    let mut last_epoch = 0;
    for k in 0..3u64 {
        wait_for(&tab, &format!("window.__sketch.playLog.length > {k}"), 150);
        let entry = eval(&tab, &format!("window.__sketch.playLog[{k}]"));
        assert_eq!(entry["frame"], k, "frames out of order: {entry}");
        let epoch = entry["epoch"].as_u64().expect("an epoch");
        assert!(epoch > last_epoch, "epoch {epoch} after {last_epoch}");
        last_epoch = epoch;
        let r = report_when(&tab, 10, |r| r["epoch"].as_u64() == Some(epoch));
        assert_eq!(r["converged"], true, "frame {}: {r}", k + 1);
        assert_eq!(r["reflected"], false, "frame {} mirrored", k + 1);
        assert_eq!(r["contacts"], 0, "frame {} had contacts", k + 1);
    }
    wait_for(&tab, "window.__sketch.play === null", 10);
    let epoch = last_epoch;
    assert_eq!(status(&tab).0, "formed");

    // Draw path, one stroke across the arena below the house, then Go.
    click(&tab, "#drawpath");
    assert_eq!(
        eval(
            &tab,
            "document.getElementById('drawpath').getAttribute('aria-pressed')"
        ),
        "true"
    );
    stroke(
        &tab,
        Pointer::Mouse,
        &[(0.22, 0.62), (0.40, 0.52), (0.60, 0.60), (0.78, 0.52)],
    );
    let drawn = eval(&tab, "window.__sketch.path.points.length")
        .as_u64()
        .unwrap();
    assert!(drawn >= 10, "the path has {drawn} points");
    assert_eq!(
        eval(&tab, "window.__sketch.pathMode"),
        false,
        "one stroke ends Draw path"
    );
    let (start_centroid, _) = shape_now(&tab);
    let stream = |tab: &headless_chrome::Tab| {
        let v = eval(
            tab,
            "[window.__stream.frames, window.__stream.lastStep, performance.now()]",
        );
        f64s(&v)
    };
    click(&tab, "#go");
    wait_for(&tab, "window.__sketch.pathSent !== null", 10);
    let sent = eval(&tab, "window.__sketch.pathSent");
    let path = points(&sent["path"]);
    let length = sent["length_m"].as_f64().unwrap();
    assert!(length > 0.8, "the path followed is {length} m long");
    let text = wait_state(&tab, "travelling", epoch, 10);
    assert!(text.starts_with("Travelling"), "{text}");
    // The live view's rate while the shape travels: frames the page got
    // against the sim's steps over the same wall time.
    let a = stream(&tab);
    // Half way: the shape is on its way along the path, its reference moved.
    std::thread::sleep(Duration::from_secs(6));
    let b = stream(&tab);
    let (mid_centroid, mid_ref) = shape_now(&tab);
    assert!(
        mid_ref[0].hypot(mid_ref[1]) > 0.1,
        "the reference has not moved: {mid_ref:?}"
    );
    let secs = (b[2] - a[2]) / 1000.0;
    eprintln!(
        "live view while travelling: {:.1} frames/s received, the sim {:.1} steps/s ({} frames, {} steps in {secs:.1} s)",
        (b[0] - a[0]) / secs,
        (b[1] - a[1]) / secs,
        b[0] - a[0],
        b[1] - a[1]
    );
    assert!(b[0] > a[0], "no frame while travelling");
    let text = wait_state(&tab, "arrived", epoch, 120);
    assert!(text.starts_with("Arrived in "), "{text}");
    let (end_centroid, end_ref) = shape_now(&tab);
    let end = *path.last().unwrap();
    let off_end = (end_centroid[0] - end[0]).hypot(end_centroid[1] - end[1]);
    assert!(
        off_end < 0.05,
        "the shape's centre is {off_end:.3} m from the path's end"
    );
    let moved = (end_centroid[0] - start_centroid[0]).hypot(end_centroid[1] - start_centroid[1]);
    assert!(moved > 0.5, "the shape moved only {moved:.2} m");
    let off = distance_to(&path, mid_centroid);
    eprintln!("six seconds after Go the shape's centre was {off:.3} m from the path");
    assert!(end_ref[2].abs() < 1e-3, "the shape turned: {end_ref:?}");
    // The report: the travel's tracking errors, no contact, not mirrored.
    let r = report_when(&tab, 10, |r| !r["travel"].is_null());
    let t = &r["travel"];
    eprintln!(
        "travel: {} m, centroid max {} m (mean {}), worst edge {} m, lag {} m, contacts {}",
        t["path_length_m"],
        t["centroid_error_max_m"],
        t["centroid_error_mean_m"],
        t["edge_error_max_m"],
        t["lag_max_m"],
        t["contacts"]
    );
    assert!(!t["arrived_s"].is_null(), "{t}");
    assert_eq!(t["contacts"], 0, "{t}");
    assert_eq!(r["reflected"], false, "mirrored after the travel: {r}");
    for key in ["centroid_error_max_m", "edge_error_max_m"] {
        let e = t[key].as_f64().unwrap();
        assert!(e < 0.05, "{key} {e} m: {t}");
    }
    // The status shows the errors the report has.
    let cm = t["centroid_error_max_m"].as_f64().unwrap() * 100.0;
    assert!(
        text.contains(&format!("within {cm:.1} cm of your path")),
        "{text}"
    );
}

#[test]
fn a_dragged_shape_follows_the_mouse_and_two_fingers_and_forms_again() {
    let _g = serial();
    let server = Server::start(&["--robots", "5", "--seed", "3"]);
    let chrome = browser();
    let tab = open(&chrome, &server.url);
    wait_state(&tab, "idle", 0, 20);
    draw(&tab, Pointer::Mouse, &small(STAR, 0.5));
    preview(&tab);
    click(&tab, "#done");
    wait_state(&tab, "formed", 1, 90);
    let before = report_when(&tab, 10, |r| r["converged"] == true);
    click(&tab, "#move");
    let (c0, _) = shape_now(&tab);

    // A mouse drag 0.4 m to the right, at a hand's pace.
    let from = arena_px(&tab, c0);
    let to = arena_px(&tab, [c0[0] + 0.4, c0[1]]);
    let steps: Vec<(f64, f64)> = (0..=20)
        .map(|k| {
            let t = f64::from(k) / 20.0;
            (from.0 + t * (to.0 - from.0), from.1 + t * (to.1 - from.1))
        })
        .collect();
    mouse_drag(&tab, &steps, false, Duration::from_millis(60));
    let sent = eval(&tab, "window.__sketch.dragSent").as_u64().unwrap();
    assert!(sent >= 3, "the page sent {sent} drag poses for 20 moves");
    let text = wait_for_text(&tab, "Moved, and formed again", 60);
    let (c1, r1) = shape_now(&tab);
    eprintln!("after the drag: {text}; centre {c1:?}, reference {r1:?}");
    assert!((r1[0] - 0.4).abs() < 0.02 && r1[1].abs() < 0.02, "{r1:?}");
    // The robots stand where the hand put the shape: the placed centre
    // moved by the reference (they may not have stood exactly on the
    // placed shape when the drag began: its edges held first).
    let pivot = f64s(&eval(
        &tab,
        "Arena.centroid(window.__sketch.formation.placed)",
    ));
    let off = |c: [f64; 2], r: [f64; 3]| (c[0] - pivot[0] - r[0]).hypot(c[1] - pivot[1] - r[1]);
    assert!(
        off(c1, r1) < 0.03,
        "the robots' centre {c1:?} is {:.3} m from where the hand put it",
        off(c1, r1)
    );
    let moved = (c1[0] - c0[0]).hypot(c1[1] - c0[1]);
    assert!(
        moved > 0.3,
        "the shape moved {moved:.2} m, from {c0:?} to {c1:?}"
    );
    let moved_report = report_when(&tab, 10, |r| {
        r["converged"] == true && r["final_positions"] != before["final_positions"]
    });
    assert_eq!(moved_report["reflected"], false);
    assert_eq!(
        moved_report["contacts"], 0,
        "contacts while dragged: {moved_report}"
    );
    let rot0 = moved_report["rotation_deg"].as_f64().unwrap();

    // Shift-drag turns it about its centre: a quarter circle's third. The
    // page turns about the placed shape's centre as moved (not the robots'
    // centre, up to 3 cm away, which would change the angle swept).
    let r = 0.35;
    let centre = [pivot[0] + r1[0], pivot[1] + r1[1]];
    let arc: Vec<(f64, f64)> = (0..=15)
        .map(|k| {
            let a = (30.0 * f64::from(k) / 15.0_f64).to_radians();
            arena_px(&tab, [centre[0] + r * a.cos(), centre[1] + r * a.sin()])
        })
        .collect();
    mouse_drag(&tab, &arc, true, Duration::from_millis(60));
    wait_for(
        &tab,
        "Math.abs((window.__sketch.frame.reference || [0, 0, 0])[2] - Math.PI / 6) < 0.02",
        20,
    );
    wait_for_text(&tab, "Moved, and formed again", 60);
    let turned = report_when(&tab, 10, |r| {
        r["converged"] == true && (r["rotation_deg"].as_f64().unwrap() - rot0).abs() > 10.0
    });
    let turn = turned["rotation_deg"].as_f64().unwrap() - rot0;
    assert!((turn - 30.0).abs() < 4.0, "turned {turn} degrees, not 30");
    assert_eq!(turned["reflected"], false, "mirrored after the turn");
    assert_eq!(turned["contacts"], 0);

    // Two fingers on a phone held upright: move 0.3 m left and turn back
    // 30 degrees in one gesture.
    viewport(&tab, 390, 844, true);
    let (c2, r2) = shape_now(&tab);
    let half = 0.25;
    let (mut fa, mut fb) = (Vec::new(), Vec::new());
    for k in 0..=15 {
        let t = f64::from(k) / 15.0;
        let a = (-30.0 * t).to_radians();
        let c = [c2[0] - 0.3 * t, c2[1]];
        fa.push(arena_px(
            &tab,
            [c[0] - half * a.cos(), c[1] - half * a.sin()],
        ));
        fb.push(arena_px(
            &tab,
            [c[0] + half * a.cos(), c[1] + half * a.sin()],
        ));
    }
    two_fingers(&tab, &fa, &fb, Duration::from_millis(60));
    wait_for(
        &tab,
        &format!(
            "Math.abs((window.__sketch.frame.reference || [0, 0, 0])[0] - ({})) < 0.02",
            r2[0] - 0.3
        ),
        20,
    );
    wait_for_text(&tab, "Moved, and formed again", 60);
    let (c3, r3) = shape_now(&tab);
    // The fingers land on whole pixels (about 0.7 cm on the phone), so the
    // turn they give is a degree or two from the one asked for.
    assert!(r3[2].abs() < 0.05, "not turned back: {r3:?}");
    assert!(
        (r3[0] - r2[0] + 0.3).abs() < 0.03 && (r3[1] - r2[1]).abs() < 0.03,
        "two fingers moved the shape from {r2:?} to {r3:?}"
    );
    assert!(
        off(c3, r3) < 0.03,
        "the robots' centre {c3:?} is {:.3} m from where the fingers put it",
        off(c3, r3)
    );
    assert!(
        (c3[0] - c2[0]).hypot(c3[1] - c2[1]) > 0.2,
        "{c2:?} -> {c3:?}"
    );
    let back = report_when(&tab, 10, |r| {
        r["converged"] == true && (r["rotation_deg"].as_f64().unwrap() - rot0).abs() < 4.0
    });
    assert_eq!(back["reflected"], false);
    assert_eq!(back["contacts"], 0);
}

/// Waits until the status text starts with `head` (within `secs`).
fn wait_for_text(tab: &headless_chrome::Tab, head: &str, secs: u64) -> String {
    wait_for(
        tab,
        &format!("document.getElementById('status').textContent.startsWith('{head}')"),
        secs,
    );
    status(tab).2
}

#[test]
fn bad_paths_and_go_before_formed_are_refused_and_drawing_mid_travel_reforms_where_the_robots_are()
{
    let _g = serial();
    let server = Server::start(&["--robots", "5", "--seed", "5"]);
    let chrome = browser();
    let tab = open(&chrome, &server.url);
    wait_state(&tab, "idle", 0, 20);
    // Under a slowed CPU, three clicks on Done in one go send one drawing.
    draw(&tab, Pointer::Mouse, &small(STAR, 0.5));
    preview(&tab);
    use headless_chrome::protocol::cdp::Emulation;
    tab.call_method(Emulation::SetCPUThrottlingRate { rate: 8.0 })
        .expect("the browser slows its CPU");
    watch_requests(&tab, "/api/form");
    eval(
        &tab,
        "(() => { const b = document.getElementById('done'); b.click(); b.click(); b.click(); return true; })()",
    );
    page::click(&tab, "#done");
    wait_for(&tab, "window.__sketch.ownEpoch >= 1", 30);
    std::thread::sleep(Duration::from_millis(500));
    tab.call_method(Emulation::SetCPUThrottlingRate { rate: 1.0 })
        .expect("the browser's CPU at its pace again");
    assert_eq!(
        eval(&tab, "window.__sketch.ownEpoch"),
        1,
        "more than one formation"
    );
    assert_eq!(
        eval(&tab, "window.__sent.count"),
        1,
        "one request per Done: {}",
        eval(&tab, "window.__sent.stacks")
    );

    // Go before the shape formed (five robots take seconds to form a
    // star): refused in words.
    click(&tab, "#drawpath");
    stroke(&tab, Pointer::Mouse, &[(0.3, 0.5), (0.7, 0.5)]);
    let (state, _, text) = status(&tab);
    assert_eq!(state, "moving", "the star already formed: {text}");
    click(&tab, "#go");
    let refused = wait_state(&tab, "error", 0, 10);
    assert!(refused.contains("has not formed yet"), "{refused}");
    // The refusal stays until the next action; the swarm forms meanwhile.
    wait_for(&tab, "window.__sketch.frame.state === 'formed'", 90);
    // A path of one point.
    click(&tab, "#drawpath");
    stroke(&tab, Pointer::Mouse, &[(0.5, 0.5)]);
    click(&tab, "#go");
    let refused = wait_state(&tab, "error", 0, 10);
    assert!(refused.contains("single point"), "{refused}");
    // A path outside the arena (the page cannot draw one: the API says so).
    let (code, body) = page::request(
        &server.url,
        "POST",
        "/api/path",
        &[("Content-Type", "application/json")],
        br#"{"points": [[0.0, 0.0], [2.5, 0.3]]}"#,
    );
    assert_eq!(code, 422, "{body}");
    assert!(body.contains("leaves the arena"), "{body}");
    assert_eq!(status(&tab).0, "error", "the refusal is still shown");

    // Go along a path; mid-travel a new drawing re-forms from where the
    // robots are, not where the shape was first placed.
    let placed0 = eval(&tab, "Arena.centroid(window.__sketch.formation.placed)");
    let placed0 = f64s(&placed0);
    click(&tab, "#drawpath");
    stroke(
        &tab,
        Pointer::Mouse,
        &[(0.25, 0.5), (0.5, 0.45), (0.75, 0.5)],
    );
    click(&tab, "#go");
    wait_state(&tab, "travelling", 1, 10);
    wait_for(
        &tab,
        "(() => { const r = window.__sketch.frame.reference; return r && Math.hypot(r[0], r[1]) > 0.35; })()",
        60,
    );
    draw(&tab, Pointer::Mouse, &small(STAR, 0.5));
    preview(&tab);
    let (here, _) = shape_now(&tab);
    click(&tab, "#done");
    wait_for(&tab, "window.__sketch.ownEpoch >= 2", 30);
    let placed1 = f64s(&eval(
        &tab,
        "Arena.centroid(window.__sketch.formation.placed)",
    ));
    let near = (placed1[0] - here[0]).hypot(placed1[1] - here[1]);
    let from_first = (placed1[0] - placed0[0]).hypot(placed1[1] - placed0[1]);
    assert!(
        near < 0.12 && from_first > 0.25,
        "the new shape is placed {near:.2} m from the robots and {from_first:.2} m from the first placement"
    );
    wait_state(&tab, "formed", 2, 90);
    let r = report_when(&tab, 10, |r| {
        r["epoch"].as_u64() == Some(2) && r["converged"] == true
    });
    assert_eq!(r["reflected"], false);
    assert!(
        eval(&tab, "window.__sketch.frame.reference === undefined") == true,
        "the new formation stands where it was placed"
    );
}

/// Screenshots of the page while a path is drawn and while the shape
/// travels along it, at 1280 x 800 and on a 390 x 844 phone (not part of
/// the suite: run by hand with `-- --ignored --nocapture`, then copy the
/// PNGs it names into docs/ when the page changes).
#[test]
#[ignore = "screenshots for a person to look at; run with --ignored"]
fn screenshots_of_a_path_drawn_and_travelled() {
    let _g = serial();
    let server = Server::start(&["--robots", "8", "--seed", "3"]);
    let chrome = browser();
    let tab = open(&chrome, &server.url);
    let dir = e2e::scratch("page-path-shots");
    let mut epoch = 0;
    for (name, w, h, mobile) in [("desktop", 1280, 800, false), ("phone", 390, 844, true)] {
        viewport(&tab, w, h, mobile);
        if epoch == 0 {
            wait_state(&tab, "idle", 0, 20);
        }
        let pointer = if mobile {
            Pointer::Finger
        } else {
            Pointer::Mouse
        };
        let press = |selector: &str| {
            if mobile {
                page::tap(&tab, selector);
            } else {
                click(&tab, selector);
            }
        };
        // The star drawn small, to the left, in the view's own proportions.
        let star: Vec<Vec<(f64, f64)>> = small(STAR, 0.45)
            .iter()
            .map(|s| {
                s.iter()
                    .map(|&(x, y)| if mobile { (x, y + 0.22) } else { (x - 0.22, y) })
                    .collect()
            })
            .collect();
        draw(&tab, pointer, &star);
        preview(&tab);
        press("#done");
        epoch += 1;
        wait_state(&tab, "formed", epoch, 120);
        press("#drawpath");
        let path: &[(f64, f64)] = if mobile {
            &[(0.5, 0.72), (0.42, 0.55), (0.58, 0.42), (0.5, 0.25)]
        } else {
            &[(0.28, 0.5), (0.45, 0.4), (0.6, 0.58), (0.75, 0.48)]
        };
        stroke(&tab, pointer, path);
        std::thread::sleep(Duration::from_millis(300));
        let drawn = dir.join(format!("{name}-path-drawn.png"));
        page::screenshot(&tab, &drawn);
        press("#go");
        wait_state(&tab, "travelling", epoch, 10);
        std::thread::sleep(Duration::from_secs(12));
        let travelling = dir.join(format!("{name}-path-travelling.png"));
        page::screenshot(&tab, &travelling);
        let arrived = wait_state(&tab, "arrived", epoch, 120);
        let done = dir.join(format!("{name}-path-arrived.png"));
        page::screenshot(&tab, &done);
        eprintln!(
            "{}, {}, {}: {arrived}",
            drawn.display(),
            travelling.display(),
            done.display()
        );
    }
}
