//! Typed text as a drawing: `plan --text` and `run --text` set the letters
//! in the bundled font and take them through the same pipeline as a sketch;
//! text that cannot be set is refused with the reason (exit status 2).

use e2e::{assert_formed_by, coordinator, run_report, scratch, serial};
use serde_json::Value;
use std::time::Duration;

#[test]
fn plan_text_gives_targets_across_both_letters_and_a_figure() {
    let dir = scratch("text-plan");
    let figure = dir.join("gt.png");
    let out = coordinator(
        &[
            "plan",
            "--text",
            "GT",
            "--targets",
            "strokes",
            "--json",
            "-",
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
    // With --json - and --figure FILE, standard output is the JSON.
    let plan: Value = serde_json::from_slice(&out.stdout).expect("plan --json - is JSON");
    let xs: Vec<f64> = plan["targets"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p[0].as_f64().unwrap())
        .collect();
    assert!(xs.len() >= 12, "only {} targets for \"GT\"", xs.len());
    // Both letters have robots: targets on either side of the middle.
    let left = xs.iter().filter(|&&x| x < -0.1).count();
    let right = xs.iter().filter(|&&x| x > 0.1).count();
    assert!(left >= 4 && right >= 4, "G {left}, T {right}: {xs:?}");
    let png = std::fs::read(&figure).expect("the figure is written");
    assert!(png.starts_with(b"\x89PNG\r\n\x1a\n") && png.len() > 10_000);
}

#[test]
fn run_text_forms_the_letters() {
    let _serial = serial();
    let (r, out) = run_report(
        "text-run",
        &[
            "--text",
            "L",
            "--robots",
            "8",
            "--targets",
            "strokes",
            "--upright",
        ],
        Duration::from_secs(180),
    );
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_formed_by(&r, 8);
    assert_eq!(r["reflected"], false);
}

#[test]
fn text_that_cannot_be_set_is_refused_with_the_reason() {
    for (args, says) in [
        (&["--text", "  "][..], "empty"),
        (&["--text", "\u{4E2D}"][..], "no glyph"),
        (
            &["--text", "GT", "--sketch", "x.png"][..],
            "cannot be used with",
        ),
        (&[][..], "--sketch FILE"),
    ] {
        let mut all = vec!["plan"];
        all.extend_from_slice(args);
        let out = coordinator(&all, Duration::from_secs(30));
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(says), "{args:?}: {err}");
    }
}
