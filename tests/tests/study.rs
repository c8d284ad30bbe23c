//! Study mode end to end: `coordinator serve --study DIR` in headless
//! Chromium (instructions, two drawings formed one after the other by the
//! real swarm, the ten SUS items), then `coordinator study report DIR` on
//! what it stored.

mod page;

use e2e::{coordinator, read_json, scratch, serial};
use page::{
    Pointer, Server, browser, click, draw_letter_a, eval, eval_async, open, preview, stroke,
    wait_for, wait_state,
};
use std::time::Duration;

/// One participant's answers to the ten items, and their SUS score:
/// 2.5 * ((4-1)+(4-1)+(5-1)+(4-1)+(4-1) + (5-2)+(5-1)+(5-2)+(5-2)+(5-1)) = 82.5.
const ANSWERS: [u8; 10] = [4, 2, 4, 1, 5, 2, 4, 2, 4, 1];
const SUS: f64 = 82.5;

fn visible(tab: &headless_chrome::Tab, id: &str) -> bool {
    eval(tab, &format!("!document.getElementById('{id}').hidden")) == true
}

#[test]
fn a_participant_draws_answers_and_the_report_adds_it_up() {
    let _g = serial();
    let dir = scratch("study");
    let study_dir = dir.join("study");
    let server = Server::start(&[
        "--robots",
        "8",
        "--seed",
        "6",
        "--study",
        study_dir.to_str().unwrap(),
    ]);
    let chrome = browser();
    let tab = open(&chrome, &server.url);

    // The instructions come first and explain the paper's three buttons.
    assert!(visible(&tab, "intro") && !visible(&tab, "draw"));
    let intro = eval(&tab, "document.getElementById('intro').innerText");
    let intro = intro.as_str().unwrap();
    for button in ["New Line", "Clear", "Done"] {
        assert!(intro.contains(button), "{intro}");
    }
    assert!(
        !intro.contains("Undo"),
        "only the three buttons are explained"
    );

    // Without a participant token the server stores nothing and says why.
    let refused = eval_async(
        &tab,
        "fetch('/api/form', {method: 'POST', body: 'x'}).then(async r => [r.status, (await r.json()).error])",
    );
    assert_eq!(refused[0], 403, "{refused}");
    assert!(refused[1].as_str().unwrap().contains("reload the page"));

    click(&tab, "#start");
    wait_for(&tab, "!document.getElementById('draw').hidden", 10);
    assert_eq!(
        eval(&tab, "document.getElementById('finish').disabled"),
        true
    );
    draw_letter_a(&tab);
    preview(&tab);
    click(&tab, "#done");
    let formed = wait_state(&tab, "formed", 1, 90);
    assert!(formed.starts_with("Formed in "), "{formed}");
    assert_eq!(
        eval(&tab, "document.getElementById('finish').disabled"),
        false
    );

    // A second drawing by the same participant: a triangle, formed from
    // where the letter's robots stand (epoch 2).
    click(&tab, "#clear");
    stroke(&tab, Pointer::Mouse, &[(0.25, 0.75), (0.75, 0.75)]);
    stroke(&tab, Pointer::Mouse, &[(0.75, 0.75), (0.5, 0.3)]);
    stroke(&tab, Pointer::Mouse, &[(0.5, 0.3), (0.25, 0.75)]);
    let (triangle_targets, _) = preview(&tab);
    click(&tab, "#done");
    let formed = wait_state(&tab, "formed", 2, 90);
    assert!(formed.starts_with("Formed in "), "{formed}");

    click(&tab, "#finish");
    wait_for(&tab, "!document.getElementById('survey').hidden", 10);
    assert_eq!(
        eval(&tab, "document.querySelectorAll('#sus-items tr').length"),
        10
    );
    for (k, a) in ANSWERS.iter().enumerate() {
        assert_eq!(
            eval(&tab, "document.getElementById('submit-sus').disabled"),
            true,
            "Send is enabled only once all ten are answered"
        );
        click(&tab, &format!("#sus-{}-{a}", k + 1));
    }
    click(&tab, "#submit-sus");
    wait_for(&tab, "!document.getElementById('thanks').hidden", 10);
    assert_eq!(
        eval(
            &tab,
            "Number(document.getElementById('thanks').dataset.sus)"
        ),
        SUS
    );
    drop(tab);
    drop(chrome);
    drop(server);

    // What was stored: one participant named by the server, nothing else.
    let entries: Vec<String> = std::fs::read_dir(&study_dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(entries, vec!["P01".to_string()]);
    let p = study_dir.join("P01");
    let mut files: Vec<String> = std::fs::read_dir(&p)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    files.sort();
    assert_eq!(
        files,
        [
            "drawing-01-plan.json",
            "drawing-01-run.json",
            "drawing-01.png",
            "drawing-02-plan.json",
            "drawing-02-run.json",
            "drawing-02.png",
            "sus.json",
        ],
        "one image, plan and run report per drawing"
    );
    let second = read_json(&p.join("drawing-02-run.json"));
    assert_eq!(second["converged"], true, "{second:#}");
    assert_eq!(
        second["targets"].as_u64().unwrap(),
        triangle_targets,
        "the second report is the triangle's"
    );
    assert_ne!(
        std::fs::read(p.join("drawing-01.png")).unwrap(),
        std::fs::read(p.join("drawing-02.png")).unwrap()
    );
    let png = std::fs::read(p.join("drawing-01.png")).unwrap();
    assert!(png.starts_with(b"\x89PNG"));
    let run = read_json(&p.join("drawing-01-run.json"));
    assert_eq!(run["converged"], true, "{run:#}");
    assert_eq!(run["reflected"], false);
    let plan = read_json(&p.join("drawing-01-plan.json"));
    assert_eq!(
        plan["plan"]["formation"]["placed"]
            .as_array()
            .unwrap()
            .len() as u64,
        run["targets"].as_u64().unwrap()
    );

    // The report.
    let json = dir.join("report.json");
    let figure = dir.join("sus.png");
    let out = coordinator(
        &[
            "study",
            "report",
            study_dir.to_str().unwrap(),
            "--json",
            json.to_str().unwrap(),
            "--figure",
            figure.to_str().unwrap(),
        ],
        Duration::from_secs(60),
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        text.contains(
            "SUS (n = 1): mean 82.50, SD 0.00, median 82.50, range 82.5-82.5; 1 of 1 above 68"
        ),
        "{text}"
    );
    assert!(text.contains("every formation converged"), "{text}");
    assert!(
        text.lines()
            .any(|l| l.starts_with("P01") && l.contains("82.5") && l.ends_with("2 of 2")),
        "{text}"
    );
    let r = read_json(&json);
    assert_eq!(r["participants"][0]["id"], "P01");
    assert_eq!(r["participants"][0]["sus"], SUS);
    assert_eq!(r["participants"][0]["formations"], 2);
    assert_eq!(r["formations"], 2);
    assert_eq!(r["all_converged"], true);
    for (k, a) in ANSWERS.iter().enumerate() {
        assert_eq!(r["items"][k]["mean"], f64::from(*a), "item {}", k + 1);
        assert_eq!(r["items"][k]["sd"], 0.0);
    }
    let fig = std::fs::read(&figure).expect("the figure is written");
    assert!(fig.starts_with(b"\x89PNG"));
}

/// Reloads the tab and waits for the page's script to start again.
fn reload(tab: &headless_chrome::Tab) {
    eval(tab, "(window.__before_reload = true, true)");
    tab.reload(false, None).expect("the page reloads");
    tab.wait_until_navigated().expect("navigation completes");
    wait_for(
        tab,
        "!window.__before_reload && window.__sketch && window.__sketch.cfg !== null",
        20,
    );
}

#[test]
fn a_reload_keeps_the_participant_and_the_missing_answer_is_named() {
    let _g = serial();
    let dir = scratch("study-reload");
    let study_dir = dir.join("study");
    let server = Server::start(&[
        "--robots",
        "6",
        "--seed",
        "2",
        "--study",
        study_dir.to_str().unwrap(),
    ]);
    let chrome = browser();
    let tab = open(&chrome, &server.url);
    click(&tab, "#start");
    wait_for(&tab, "!document.getElementById('draw').hidden", 10);
    assert_eq!(eval(&tab, "window.__sketch.study.participant"), "P01");
    stroke(&tab, Pointer::Mouse, &[(0.25, 0.75), (0.75, 0.75)]);
    stroke(&tab, Pointer::Mouse, &[(0.75, 0.75), (0.5, 0.3)]);
    stroke(&tab, Pointer::Mouse, &[(0.5, 0.3), (0.25, 0.75)]);
    preview(&tab);
    click(&tab, "#done");
    wait_for(&tab, "window.__sketch.ownEpoch >= 1", 30);

    // A reload while drawing: the same participant, still drawing, with
    // their drawing counted (Finish is on).
    reload(&tab);
    wait_for(&tab, "!document.getElementById('draw').hidden", 10);
    assert!(!visible(&tab, "intro"), "back at the instructions");
    assert_eq!(eval(&tab, "window.__sketch.study.participant"), "P01");
    assert_eq!(eval(&tab, "window.__sketch.study.drawings"), 1);
    assert_eq!(
        eval(&tab, "document.getElementById('finish').disabled"),
        false
    );

    // Nine answers: Send stays off and says which statement is missing.
    click(&tab, "#finish");
    wait_for(&tab, "!document.getElementById('survey').hidden", 10);
    for (k, a) in ANSWERS.iter().enumerate().take(9) {
        click(&tab, &format!("#sus-{}-{a}", k + 1));
    }
    assert_eq!(
        eval(&tab, "document.getElementById('submit-sus').disabled"),
        true
    );
    assert_eq!(
        eval(&tab, "document.getElementById('sus-missing').textContent"),
        "No answer yet: statement 10"
    );
    // Sent anyway (the form submitted by hand): the server names the item.
    eval(
        &tab,
        "(document.getElementById('sus').requestSubmit(), true)",
    );
    wait_for(
        &tab,
        "document.getElementById('sus-error').textContent.length > 0",
        10,
    );
    let error = eval(&tab, "document.getElementById('sus-error').textContent");
    let error = error.as_str().unwrap();
    assert!(
        error.starts_with("Statement 10 (") && error.contains("has no answer yet"),
        "{error}"
    );

    // A reload in the questionnaire keeps it and the answers given.
    reload(&tab);
    wait_for(&tab, "!document.getElementById('survey').hidden", 10);
    let kept = eval(&tab, "answers()");
    let mut expected: Vec<u8> = ANSWERS[..9].to_vec();
    expected.push(0);
    assert_eq!(kept, serde_json::json!(expected));
    click(&tab, &format!("#sus-10-{}", ANSWERS[9]));
    assert_eq!(
        eval(
            &tab,
            "document.getElementById('sus-missing').textContent.trim()"
        ),
        ""
    );
    click(&tab, "#submit-sus");
    wait_for(&tab, "!document.getElementById('thanks').hidden", 10);
    reload(&tab);
    wait_for(&tab, "!document.getElementById('thanks').hidden", 10);

    // The next participant starts and leaves without drawing: nothing of
    // theirs is stored or counted.
    click(&tab, "#next");
    wait_for(&tab, "!document.getElementById('intro').hidden", 10);
    click(&tab, "#start");
    wait_for(&tab, "!document.getElementById('draw').hidden", 10);
    assert_eq!(eval(&tab, "window.__sketch.study.participant"), "P02");
    drop(tab);
    drop(chrome);
    drop(server);
    let entries: Vec<String> = std::fs::read_dir(&study_dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(entries, vec!["P01".to_string()]);
    let out = coordinator(
        &["study", "report", study_dir.to_str().unwrap()],
        Duration::from_secs(60),
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}");
    assert!(
        text.contains("1 participant, 1 answered the questionnaire"),
        "{text}"
    );
}
