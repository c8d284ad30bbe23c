//! The sketch page as a first-time user meets it (issue 21), in headless
//! Chromium against the real swarm: separate strokes, one request per
//! Done, the ink redrawn where the swarm formed it, upright by default, the
//! outline and the robot count, a new visitor's status, and the phone held
//! upright and on its side, drawn with a finger.

mod page;

use e2e::serial;
use page::{
    HOUSE, LETTER_F, Pointer, Server, browser, draw, element_box, eval, eval_async, open, preview,
    scroll_extent, status, stroke_count, tap, viewport, wait_for, wait_state, watch_requests,
};
use serde_json::Value;

fn f64s(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap_or_else(|| panic!("not a list: {v}"))
        .iter()
        .map(|x| x.as_f64().expect("a number"))
        .collect()
}

/// A real double click at the middle of `selector` (two presses, the
/// second with click count 2).
fn double_click(tab: &headless_chrome::Tab, selector: &str) {
    use headless_chrome::protocol::cdp::Input;
    let (l, t, w, h) = element_box(tab, selector);
    let (x, y) = (l + w / 2.0, t + h / 2.0);
    for count in [1, 2] {
        for kind in [
            Input::DispatchMouseEventTypeOption::MousePressed,
            Input::DispatchMouseEventTypeOption::MouseReleased,
        ] {
            let pressed = matches!(kind, Input::DispatchMouseEventTypeOption::MousePressed);
            tab.call_method(Input::DispatchMouseEvent {
                Type: kind,
                x,
                y,
                modifiers: None,
                timestamp: None,
                button: Some(Input::MouseButton::Left),
                buttons: Some(u32::from(pressed)),
                click_count: Some(count),
                force: None,
                tangential_pressure: None,
                tilt_x: None,
                tilt_y: None,
                twist: None,
                delta_x: None,
                delta_y: None,
                pointer_Type: None,
            })
            .expect("the browser takes the click");
        }
    }
}

/// Dark pixels of the last uploaded drawing (`window.__sent.body`) at
/// each of `points` (fractions of the ink canvas, mapped to metres by the
/// page and then to the upload's pixels), each counted in a 5 x 5 px
/// square.
fn upload_ink_at(tab: &headless_chrome::Tab, points: &[(f64, f64)]) -> Vec<u64> {
    let pts = serde_json::to_string(points).unwrap();
    let v = eval_async(
        tab,
        &format!(
            "(async () => {{
                const img = await createImageBitmap(window.__sent.body);
                const c = document.createElement('canvas'); c.width = img.width; c.height = img.height;
                const x = c.getContext('2d'); x.drawImage(img, 0, 0);
                const d = x.getImageData(0, 0, c.width, c.height).data;
                const ink = document.getElementById('ink').getBoundingClientRect();
                const S = window.__sketch, k = S.cfg.upload_px_per_m, m = S.cfg.margin;
                const [w, h] = S.cfg.arena;
                return {pts}.map(([fx, fy]) => {{
                    const [mx, my] = toMetres(fx * ink.width, fy * ink.height);
                    const px = Math.round((mx + w / 2 - m) * k), py = Math.round((h / 2 - m - my) * k);
                    let n = 0;
                    for (let dy = -2; dy <= 2; dy++) for (let dx = -2; dx <= 2; dx++) {{
                        const i = 4 * ((py + dy) * c.width + (px + dx));
                        if (d[i] < 128) n++;
                    }}
                    return n;
                }});
            }})()"
        ),
    );
    v.as_array()
        .unwrap()
        .iter()
        .map(|n| n.as_u64().unwrap())
        .collect()
}

#[test]
fn an_f_in_three_strokes_forms_upright_with_its_ink_where_the_robots_stand() {
    let _g = serial();
    let server = Server::start(&["--robots", "12", "--seed", "3"]);
    let chrome = browser();
    let tab = open(&chrome, &server.url);
    viewport(&tab, 1280, 800, false);
    wait_state(&tab, "idle", 0, 20);

    // What a screen reader finds: both canvases are named images, the
    // status is announced.
    let a11y = eval(
        &tab,
        "['arena', 'ink'].map(id => [document.getElementById(id).getAttribute('role'), document.getElementById(id).getAttribute('aria-label') || ''])",
    );
    for (k, id) in ["arena", "ink"].iter().enumerate() {
        assert_eq!(a11y[k][0], "img", "#{id}: {a11y}");
        assert!(a11y[k][1].as_str().unwrap().len() > 10, "#{id}: {a11y}");
    }
    assert_eq!(
        eval(
            &tab,
            "document.getElementById('status').getAttribute('aria-live')"
        ),
        "polite"
    );
    // Empty canvas: Done is off. Upright is on, the connections off.
    assert_eq!(eval(&tab, "document.getElementById('done').disabled"), true);
    assert_eq!(
        eval(&tab, "document.getElementById('upright').checked"),
        true
    );
    assert_eq!(
        eval(&tab, "document.getElementById('connections').checked"),
        false
    );

    // Three strokes, no New Line: three strokes, none joined.
    draw(&tab, Pointer::Mouse, LETTER_F);
    assert_eq!(stroke_count(&tab), 3);
    assert_eq!(
        eval(&tab, "window.__sketch.strokes.map(s => s.joined)"),
        serde_json::json!([false, false, false])
    );
    let (targets, hint) = preview(&tab);
    assert!((5..=12).contains(&targets), "{targets}: {hint}");
    let count = eval(&tab, "document.getElementById('count').textContent");
    let count = count.as_str().unwrap();
    assert!(
        count == "Your drawing will use all 12 robots"
            || count == format!("Your drawing will use {targets} of 12 robots"),
        "{count}"
    );

    // A double click on Done sends one drawing.
    watch_requests(&tab, "/api/form");
    double_click(&tab, "#done");
    wait_for(&tab, "window.__sketch.ownEpoch >= 1", 30);
    std::thread::sleep(std::time::Duration::from_millis(300));
    assert_eq!(eval(&tab, "window.__sent.count"), 1, "one request per Done");
    // The drawing as uploaded: ink on the three bars, none on the diagonal
    // from the top bar's end to the middle bar's start (where a join would
    // put it).
    let on_bars = upload_ink_at(&tab, &[(0.38, 0.34), (0.52, 0.18), (0.49, 0.50)]);
    assert!(on_bars.iter().all(|&n| n > 10), "{on_bars:?}");
    let diagonal: Vec<(f64, f64)> = (1..10)
        .map(|k| {
            let t = f64::from(k) / 10.0;
            (0.66 + t * (0.38 - 0.66), 0.18 + t * (0.50 - 0.18))
        })
        .filter(|&(x, _)| x > 0.42)
        .collect();
    let between = upload_ink_at(&tab, &diagonal);
    assert!(
        between.iter().all(|&n| n == 0),
        "ink between the strokes: {between:?}"
    );

    let formed = wait_state(&tab, "formed", 1, 90);
    assert!(formed.starts_with("Formed in "), "{formed}");
    assert!(
        !formed.contains("turned"),
        "upright: the shape is not turned: {formed}"
    );
    // The hint speaks of what happened.
    let hint = eval(&tab, "document.getElementById('hint').textContent");
    let hint = hint.as_str().unwrap();
    assert!(hint.starts_with("Formed"), "{hint}");
    assert!(
        !hint.contains(" is moved") && !hint.contains("are forming") && !hint.contains("will"),
        "{hint}"
    );
    let count = eval(&tab, "document.getElementById('count').textContent");
    assert!(
        count.as_str().unwrap().contains("form your drawing"),
        "{count}"
    );

    // The ink overlay: the placement the page drew the ink with maps the
    // drawn targets onto the placed ones, with rotation 0 (upright) ...
    let overlay = eval(&tab, "window.__sketch.overlay");
    assert_eq!(overlay["rotation_deg"].as_f64(), Some(0.0), "{overlay}");
    let fit = eval(
        &tab,
        "(() => { const S = window.__sketch, f = S.formation, m = placementMap(S.overlay); return Math.max(...f.targets.map((q, i) => { const p = m(q); return Math.hypot(p[0] - f.placed[i][0], p[1] - f.placed[i][1]); })); })()",
    );
    assert!(fit.as_f64().unwrap() < 1e-6, "overlay off by {fit} m");
    // ... and agrees with where the robots formed the shape (the report's
    // rotation and translation of the realized shape). The criterion holds
    // edge lengths, not positions: the realized shape may sit a few
    // centimetres off the placed one (the displacement term keeps it near).
    let report = eval_async(&tab, "fetch('/api/report').then(r => r.json())");
    assert_eq!(report["converged"], true, "{report}");
    let rot = report["rotation_deg"].as_f64().unwrap();
    assert!(rot.abs() < 1.5, "realized rotation {rot} degrees");
    let tau = f64s(&report["translation_m"]);
    let t = f64s(&overlay["translation"]);
    let off = (tau[0] - t[0]).hypot(tau[1] - t[1]);
    assert!(off < 0.08, "overlay {t:?} vs realized {tau:?}");
    assert!(
        t[0].hypot(t[1]) > 0.1,
        "seed 3 places the F away from where it was drawn: {t:?}"
    );
    // The ink is drawn on the arena, not at the drawn place.
    assert_eq!(page::ink_pixels(&tab), 0);

    // The outline follows the F: no link from the top bar's end to the
    // middle bar's end.
    let outline = eval(&tab, "window.__sketch.outline");
    let links = outline.as_array().unwrap().len() as u64;
    assert!(links + 2 >= targets && links <= targets, "{outline}");

    // A new visitor sees robots ready, not this visitor's result.
    let other = open(&chrome, &server.url);
    wait_for(&other, "window.__sketch.frame !== null", 20);
    let (state, _, text) = status(&other);
    assert_eq!(state, "idle", "{text}");
    assert_eq!(text, "12 robots ready: draw a shape, then press Done");
    other.close(true).expect("the second tab closes");
    // Back to the first tab (a hidden tab draws nothing).
    tab.activate().expect("the first tab comes to the front");

    // The next stroke starts a new drawing.
    page::stroke(&tab, Pointer::Mouse, &[(0.2, 0.3), (0.3, 0.6)]);
    assert_eq!(stroke_count(&tab), 1);
    assert_eq!(eval(&tab, "window.__sketch.formedInk"), Value::Null);
    preview(&tab);
    assert!(page::ink_pixels(&tab) > 0);
}

#[test]
fn a_phone_upright_and_on_its_side_fits_without_scrolling_and_draws_by_touch() {
    let _g = serial();
    let server = Server::start(&["--robots", "8", "--seed", "5"]);
    let chrome = browser();
    let tab = open(&chrome, &server.url);

    viewport(&tab, 390, 844, true);
    wait_state(&tab, "idle", 0, 20);
    let (sh, ih, sw, iw) = scroll_extent(&tab);
    assert!(
        sh <= ih && sw <= iw,
        "portrait scrolls: {sh} > {ih} or {sw} > {iw}"
    );
    // The arena is turned to stand tall and takes most of the screen; the
    // buttons are on it.
    assert_eq!(
        eval(&tab, "document.getElementById('stage').dataset.turned"),
        "true"
    );
    let (_, _, w, h) = element_box(&tab, "#stage");
    assert!(h > w && w * h > 0.5 * 390.0 * 844.0, "arena {w} x {h}");
    let (_, top, _, bh) = element_box(&tab, "#done");
    assert!(top + bh <= 844.0, "Done below the screen: {top} + {bh}");
    draw(&tab, Pointer::Finger, HOUSE);
    assert_eq!(stroke_count(&tab), 2);
    let (targets, hint) = preview(&tab);
    assert!((3..=8).contains(&targets), "{targets}: {hint}");
    tap(&tab, "#done");
    let formed = wait_state(&tab, "formed", 1, 90);
    assert!(formed.starts_with("Formed in "), "{formed}");
    let (sh, ih, _, _) = scroll_extent(&tab);
    assert!(sh <= ih, "portrait scrolls once formed: {sh} > {ih}");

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
    let (_, _, w, h) = element_box(&tab, "#stage");
    assert!(h >= 0.75 * 390.0 && w > h, "arena {w} x {h}");
    for id in ["#done", "#hint", "#upright"] {
        let (l, t, bw, bh) = element_box(&tab, id);
        assert!(
            t + bh <= 390.0 && l + bw <= 844.0,
            "{id} off the screen: {l}, {t}, {bw} x {bh}"
        );
    }
    // A new drawing by touch on the side-held phone.
    draw(
        &tab,
        Pointer::Finger,
        &[&[(0.3, 0.7), (0.5, 0.2), (0.7, 0.7)]],
    );
    assert_eq!(stroke_count(&tab), 1);
    let (targets, hint) = preview(&tab);
    assert!(targets >= 3, "{targets}: {hint}");
}
