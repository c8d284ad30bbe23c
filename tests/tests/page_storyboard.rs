//! The sketch page's storyboard and text box (issue 18), in headless
//! Chromium against the real swarm (`coordinator serve`: sim and agents as
//! processes): three drawings kept with Add frame and played in order, each
//! formed (epochs increasing) and none mirrored; typed text set as ink on
//! the paper and formed with Done; the storyboard by touch on a phone
//! held upright and on its side.

mod page;

use e2e::serial;
use page::{
    HOUSE, LETTER_F, Pointer, STAR, Server, browser, click, draw, element_box, eval, eval_async,
    ink_pixels, open, preview, scroll_extent, status, tap, viewport, wait_for, wait_state,
};
use serde_json::Value;
use std::time::{Duration, Instant};

/// The report at /api/report once it is the one of formation `epoch`
/// (within 10 s).
fn report_of(tab: &headless_chrome::Tab, epoch: u64) -> Value {
    let start = Instant::now();
    loop {
        let r = eval_async(tab, "fetch('/api/report').then((r) => r.json())");
        if r["epoch"].as_u64() == Some(epoch) {
            return r;
        }
        assert!(
            start.elapsed() < Duration::from_secs(10),
            "no report for epoch {epoch} within 10 s; the newest is {}",
            r["epoch"]
        );
        std::thread::sleep(Duration::from_millis(100));
    }
}

#[test]
fn three_frames_play_in_order_each_formed_and_none_mirrored() {
    let _g = serial();
    let server = Server::start(&["--robots", "5", "--seed", "7"]);
    let chrome = browser();
    let tab = open(&chrome, &server.url);
    wait_state(&tab, "idle", 0, 20);
    assert_eq!(
        eval(&tab, "document.getElementById('play').disabled"),
        true,
        "Play with no frames"
    );
    for (k, shape) in [LETTER_F, STAR, HOUSE].into_iter().enumerate() {
        draw(&tab, Pointer::Mouse, shape);
        let (targets, hint) = preview(&tab);
        assert!(targets >= 3, "frame {}: {targets} targets: {hint}", k + 1);
        click(&tab, "#addframe");
        wait_for(
            &tab,
            &format!(
                "window.__sketch.frames.length === {} && document.querySelectorAll('#filmstrip li').length === {}",
                k + 1,
                k + 1
            ),
            10,
        );
    }
    // Nothing moved yet: Add frame only keeps the drawing.
    assert_eq!(status(&tab).1, 0, "a formation before Play");
    click(&tab, "#play");
    assert_eq!(
        eval(&tab, "document.getElementById('play').textContent"),
        "Stop"
    );
    let mut last_epoch = 0;
    for k in 0..3u64 {
        wait_for(&tab, &format!("window.__sketch.playLog.length > {k}"), 150);
        let entry = eval(&tab, &format!("window.__sketch.playLog[{k}]"));
        assert_eq!(entry["frame"], k, "frames out of order: {entry}");
        let epoch = entry["epoch"].as_u64().expect("an epoch");
        assert!(epoch > last_epoch, "epoch {epoch} after {last_epoch}");
        last_epoch = epoch;
        // The status says so (the frame is held 2 s, far longer than a poll).
        let (state, shown, text) = status(&tab);
        assert_eq!((state.as_str(), shown), ("formed", epoch), "{text}");
        assert!(
            text.starts_with(&format!("Frame {} of 3: Formed", k + 1)),
            "{text}"
        );
        assert_eq!(
            eval(
                &tab,
                "[...document.querySelectorAll('#filmstrip li')].findIndex((li) => li.classList.contains('playing'))"
            ),
            k,
            "the filmstrip marks another frame"
        );
        let report = report_of(&tab, epoch);
        assert_eq!(report["converged"], true, "frame {}: {report}", k + 1);
        assert_eq!(
            report["reflected"],
            false,
            "frame {} mirrored: rotation {} deg",
            k + 1,
            report["rotation_deg"]
        );
        assert_eq!(report["contacts"], 0, "frame {} had contacts", k + 1);
    }
    // Without Loop the play ends after the last frame's hold.
    wait_for(&tab, "window.__sketch.play === null", 10);
    assert_eq!(
        eval(&tab, "document.getElementById('play').textContent"),
        "Play"
    );
    assert_eq!(
        eval(&tab, "window.__sketch.playLog.length"),
        3,
        "a frame formed twice"
    );
}

#[test]
fn typed_text_becomes_ink_and_forms_with_done() {
    let _g = serial();
    let server = Server::start(&["--robots", "5", "--seed", "3"]);
    let chrome = browser();
    let tab = open(&chrome, &server.url);
    wait_state(&tab, "idle", 0, 20);
    assert_eq!(ink_pixels(&tab), 0, "ink before writing");
    // An empty text box is refused with the reason.
    click(&tab, "#write");
    let refused = wait_state(&tab, "error", 0, 10);
    assert!(refused.contains("Type some letters"), "{refused}");
    tab.find_element("#text")
        .expect("the text box")
        .type_into("GT")
        .expect("typing");
    click(&tab, "#write");
    wait_for(&tab, "window.__sketch.base !== null", 10);
    let ink = ink_pixels(&tab);
    assert!(ink > 2000, "only {ink} ink pixels for GT");
    let (targets, hint) = preview(&tab);
    assert!(targets >= 3, "{targets} targets for GT: {hint}");
    // Strokes may be added to the text.
    draw(&tab, Pointer::Mouse, &[&[(0.2, 0.9), (0.8, 0.9)]]);
    assert!(ink_pixels(&tab) > ink, "the stroke added no ink");
    click(&tab, "#done");
    let formed = wait_state(&tab, "formed", 1, 150);
    assert!(formed.starts_with("Formed in "), "{formed}");
    let report = report_of(&tab, status(&tab).1);
    assert_eq!(report["reflected"], false, "GT mirrored");
}

#[test]
fn a_phone_keeps_and_plays_frames_by_touch_without_the_page_scrolling() {
    let _g = serial();
    let server = Server::start(&["--robots", "4", "--seed", "5"]);
    let chrome = browser();
    let tab = open(&chrome, &server.url);
    viewport(&tab, 390, 844, true);
    wait_state(&tab, "idle", 0, 20);
    for (k, shape) in [HOUSE, LETTER_F].into_iter().enumerate() {
        draw(&tab, Pointer::Finger, shape);
        let (targets, hint) = preview(&tab);
        assert!(targets >= 3, "frame {}: {targets} targets: {hint}", k + 1);
        tap(&tab, "#addframe");
        wait_for(
            &tab,
            &format!("window.__sketch.frames.length === {}", k + 1),
            10,
        );
    }
    let (sh, ih, sw, iw) = scroll_extent(&tab);
    assert!(
        sh <= ih && sw <= iw,
        "portrait scrolls with two frames: {sh} > {ih} or {sw} > {iw}"
    );
    for id in ["#done", "#play", "#filmstrip"] {
        let (l, t, bw, bh) = element_box(&tab, id);
        assert!(
            t + bh <= 844.0 && l + bw <= 390.0,
            "{id} off the screen: {l}, {t}, {bw} x {bh}"
        );
    }
    let (_, _, w, h) = element_box(&tab, "#stage");
    assert!(
        h > w && w * h > 0.4 * 390.0 * 844.0,
        "arena {w} x {h} with the filmstrip"
    );
    tap(&tab, "#play");
    wait_for(&tab, "window.__sketch.playLog.length >= 2", 150);
    let log = eval(&tab, "window.__sketch.playLog.map((e) => e.frame)");
    assert_eq!(log, serde_json::json!([0, 1]), "frames out of order");
    // On its side the column beside the arena may scroll, the page not.
    viewport(&tab, 844, 390, true);
    wait_for(
        &tab,
        "document.getElementById('stage').dataset.turned === 'false'",
        10,
    );
    let (sh, ih, sw, iw) = scroll_extent(&tab);
    assert!(
        sh <= ih && sw <= iw,
        "landscape scrolls: {sh} > {ih} or {sw} > {iw}"
    );
    for id in ["#done", "#hint", "#upright"] {
        let (l, t, bw, bh) = element_box(&tab, id);
        assert!(
            t + bh <= 390.0 && l + bw <= 844.0,
            "{id} off the screen: {l}, {t}, {bw} x {bh}"
        );
    }
    eval(
        &tab,
        "document.getElementById('play').scrollIntoView({block: 'nearest'}) || true",
    );
    let (l, t, bw, bh) = element_box(&tab, "#play");
    assert!(
        t >= 0.0 && t + bh <= 390.0 && l + bw <= 844.0,
        "#play cannot be brought on the screen: {l}, {t}, {bw} x {bh}"
    );
}
