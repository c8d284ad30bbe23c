//! Screenshots of the sketch page as a user sees it: an "F", a star and a
//! house, each formed by the real swarm, at 1280 x 800 and on a 390 x 844
//! phone, each also kept as a storyboard frame (the filmstrip shows). Not
//! part of the suite (`#[ignore]`: a minute and a half of
//! formations that assert little); run it by hand to look at the page:
//!
//! ```text
//! cargo build --workspace --bins
//! cargo test --workspace --test page_shots -- --ignored --nocapture
//! ```
//!
//! and copy the PNGs it names into docs/ when the page changes.

mod page;

use e2e::{scratch, serial};
use page::{
    HOUSE, LETTER_F, Pointer, STAR, Server, browser, click, draw, open, preview, screenshot, tap,
    viewport, wait_state,
};

/// `strokes` (fractions of a 1.6 : 1 paper, as the desktop's) drawn
/// with the same proportions on the canvas shown, turned or not: a person
/// draws a star as a star whatever the screen.
fn fitted(tab: &headless_chrome::Tab, strokes: &[&[(f64, f64)]]) -> Vec<Vec<(f64, f64)>> {
    let (_, _, w, h) = page::ink_box(tab);
    let pw = w.min(h * 1.6) * 0.95;
    let ph = pw / 1.6;
    strokes
        .iter()
        .map(|s| {
            s.iter()
                .map(|&(x, y)| (((w - pw) / 2.0 + x * pw) / w, ((h - ph) / 2.0 + y * ph) / h))
                .collect()
        })
        .collect()
}

#[test]
#[ignore = "screenshots for a person to look at; run with --ignored"]
fn screenshots_of_an_f_a_star_and_a_house() {
    let _g = serial();
    let server = Server::start(&["--robots", "12", "--seed", "3"]);
    let chrome = browser();
    let tab = open(&chrome, &server.url);
    let dir = scratch("page-shots");
    let mut epoch = 0;
    for (name, w, h, mobile) in [("desktop", 1280, 800, false), ("phone", 390, 844, true)] {
        viewport(&tab, w, h, mobile);
        if epoch == 0 {
            wait_state(&tab, "idle", 0, 20);
        }
        for (shape, strokes) in [("f", LETTER_F), ("star", STAR), ("house", HOUSE)] {
            let pointer = if mobile {
                Pointer::Finger
            } else {
                Pointer::Mouse
            };
            if page::stroke_count(&tab) > 0 {
                if mobile {
                    tap(&tab, "#clear");
                } else {
                    click(&tab, "#clear");
                }
            }
            draw(&tab, pointer, &fitted(&tab, strokes));
            let (targets, _) = preview(&tab);
            // Kept as a storyboard frame too, so the filmstrip shows.
            if mobile {
                tap(&tab, "#addframe");
            } else {
                click(&tab, "#addframe");
            }
            screenshot(&tab, &dir.join(format!("{name}-{shape}-drawn.png")));
            if mobile {
                tap(&tab, "#done");
            } else {
                click(&tab, "#done");
            }
            epoch += 1;
            let text = wait_state(&tab, "formed", epoch, 120);
            std::thread::sleep(std::time::Duration::from_millis(500));
            let path = dir.join(format!("{name}-{shape}.png"));
            screenshot(&tab, &path);
            eprintln!("{}: {targets} targets, {text}", path.display());
        }
    }
}
