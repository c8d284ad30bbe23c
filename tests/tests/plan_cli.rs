//! `coordinator plan` from the command line: the JSON a user gets, and the
//! plain-words errors for bad input (exit status 2, message on stderr).

use e2e::{assert_success, coordinator, letter_a, read_json, scratch};
use std::time::Duration;

fn plan_err(args: &[&str]) -> String {
    let mut all = vec!["plan"];
    all.extend_from_slice(args);
    let out = coordinator(&all, Duration::from_secs(60));
    assert_eq!(out.status.code(), Some(2), "expected an error for {args:?}");
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// The bundled letter "a" at the default settings, robots in a row at
/// y = -0.8 from x = -1.2 every 0.3 m: where its 7 targets are (metres,
/// arena centred, y up; corner order aside) and which robot holds each.
const GOLDEN_TARGETS: [(f64, f64); 7] = [
    (0.253, 0.031),
    (0.269, 0.399),
    (0.389, -0.635),
    (-0.373, -0.471),
    (-0.233, 0.393),
    (-0.023, -0.473),
    (-0.613, -0.009),
];
const GOLDEN_ROBOTS: [u64; 7] = [5, 4, 7, 3, 2, 6, 1];

/// How far a target may be from its golden place: the corner detector's
/// sub-pixel rounding may differ on a CPU without FMA (a few millimetres).
const TOLERANCE_M: f64 = 0.01;

fn points(v: &serde_json::Value) -> Vec<(f64, f64)> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|p| (p[0].as_f64().unwrap(), p[1].as_f64().unwrap()))
        .collect()
}

fn dist(a: (f64, f64), b: (f64, f64)) -> f64 {
    (a.0 - b.0).hypot(a.1 - b.1)
}

#[test]
fn the_letter_a_plan_has_its_golden_shape() {
    let dir = scratch("plan-json");
    let json = dir.join("plan.json");
    let csv = dir.join("robots.csv");
    let robots: String = (0..9)
        .map(|i| format!("{:.2},{:.2}\n", -1.2 + 0.3 * i as f64, -0.8))
        .collect();
    std::fs::write(&csv, format!("x,y\n{robots}")).unwrap();
    let out = coordinator(
        &[
            "plan",
            "--sketch",
            &letter_a(),
            "--robots",
            "9",
            "--initial",
            csv.to_str().unwrap(),
            "--json",
            json.to_str().unwrap(),
        ],
        Duration::from_secs(60),
    );
    assert_success(&out);
    let p = read_json(&json);
    assert_eq!(p["n"], 7, "the paper's letter a gives 7 targets");
    assert_eq!(p["rigidity_rank"], 2 * 7 - 3);
    // Each golden target is there (one target each), held by its robot.
    let targets = points(&p["targets"]);
    let assignment: Vec<u64> = p["assignment"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r.as_u64().unwrap())
        .collect();
    assert_eq!((targets.len(), assignment.len()), (7, 7), "{p:#}");
    let mut used = [false; 7];
    for (g, robot) in GOLDEN_TARGETS.iter().zip(GOLDEN_ROBOTS) {
        let (j, d) = targets
            .iter()
            .enumerate()
            .map(|(j, t)| (j, dist(*t, *g)))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap();
        assert!(
            d <= TOLERANCE_M && !used[j],
            "golden target {g:?}: nearest is {:?}, {d:.4} m away; targets {targets:?}",
            targets[j]
        );
        used[j] = true;
        assert_eq!(
            assignment[j], robot,
            "target {g:?} is held by robot {}, not {robot}; assignment {assignment:?}",
            assignment[j]
        );
    }
    assert_eq!(p["parked"], serde_json::json!([0, 8]), "{p:#}");
    // The placed shape is the drawn one turned and shifted, never mirrored:
    // every distance the same, every triangle the same way round.
    let placed = points(&p["placed_targets"]);
    assert_eq!(placed.len(), 7);
    let cross = |a: (f64, f64), b: (f64, f64), c: (f64, f64)| {
        (b.0 - a.0) * (c.1 - a.1) - (b.1 - a.1) * (c.0 - a.0)
    };
    for i in 0..7 {
        for j in 0..7 {
            let (dt, dp) = (dist(targets[i], targets[j]), dist(placed[i], placed[j]));
            assert!((dt - dp).abs() < 1e-6, "{i}-{j}: drawn {dt}, placed {dp}");
            for k in 0..7 {
                let (ct, cp) = (
                    cross(targets[i], targets[j], targets[k]),
                    cross(placed[i], placed[j], placed[k]),
                );
                assert!(
                    ct * cp >= -1e-9,
                    "{i},{j},{k}: the placed shape is mirrored"
                );
            }
        }
    }
    assert!(p["assignment_cost"].as_f64().unwrap() > 0.0);
}

#[test]
fn bad_input_gets_a_plain_error() {
    let dir = scratch("plan-bad");
    let not_image = dir.join("notes.png");
    std::fs::write(&not_image, "hello").unwrap();
    assert!(plan_err(&["--sketch", not_image.to_str().unwrap()]).contains("not an image"));
    let png = std::fs::read(letter_a()).unwrap();
    let truncated = dir.join("truncated.png");
    std::fs::write(&truncated, &png[..png.len() / 2]).unwrap();
    let e = plan_err(&["--sketch", truncated.to_str().unwrap()]);
    assert!(e.contains("truncated") || e.contains("corrupt"), "{e}");
    assert!(plan_err(&["--sketch", "/nonexistent.png"]).contains("nonexistent"));
    assert!(plan_err(&["--sketch", &letter_a(), "--robots", "0"]).contains("--robots"));
    assert!(plan_err(&["--sketch", &letter_a(), "--d-min", "0"]).contains("--d-min"));
    assert!(plan_err(&["--sketch", &letter_a(), "--d-min", "-1"]).contains("--d-min"));
    let nan = dir.join("nan.csv");
    std::fs::write(&nan, "0,0\nnan,1\n").unwrap();
    let e = plan_err(&["--sketch", &letter_a(), "--initial", nan.to_str().unwrap()]);
    assert!(e.contains("line 2"), "{e}");
}

/// The plan says how much of the drawing its targets show: the stroke mode
/// covers more of the letter "a" than its 7 corners and leaves no longer
/// bare stretch.
#[test]
fn the_plan_measures_how_much_of_the_drawing_its_targets_show() {
    let fidelity = |mode: &str| {
        let out = coordinator(
            &[
                "plan",
                "--sketch",
                &letter_a(),
                "--targets",
                mode,
                "--json",
                "-",
            ],
            Duration::from_secs(60),
        );
        assert_success(&out);
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let f = &v["fidelity"];
        (
            f["covered_share"].as_f64().unwrap(),
            f["largest_gap_m"].as_f64().unwrap(),
        )
    };
    let (corners, strokes) = (fidelity("corners"), fidelity("strokes"));
    for (share, gap) in [corners, strokes] {
        assert!(
            (0.0..=1.0).contains(&share) && gap >= 0.0,
            "{corners:?} {strokes:?}"
        );
    }
    assert!(strokes.0 > corners.0 + 0.1, "{corners:?} vs {strokes:?}");
    assert!(strokes.1 < corners.1, "{corners:?} vs {strokes:?}");
}
