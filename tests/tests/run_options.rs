//! The README's `run` options, each checked for its effect: `--initial`,
//! `--arena`, `--sigma`, `--hold`, `--record`, `--figure`; the report's
//! rotation and translation against the shape the planner placed; and the
//! exit status: 0 formed, 1 not formed, 2 on an error (outside `plan`
//! too), with a message that says what to do.

use e2e::{assert_formed, assert_success, coordinator, letter_a, read_json, run_report, serial};
use serde_json::Value;
use std::path::Path;
use std::time::Duration;

const ROBOTS: usize = 8;
/// Initial poses, one robot a line (x, y, theta): a row along the bottom
/// and one robot top right, some outside the default 3.2 x 2 m arena, so
/// the run fails unless `--arena 4 3` reaches the sim.
const INITIAL: &str = "x,y,theta
-1.5,-1.1,0.0
-1.0,-1.1,0.5
-0.5,-1.1,1.0
0.0,-1.1,1.5
0.5,-1.1,2.0
1.0,-1.1,2.5
1.5,-1.1,3.0
1.5,1.1,-1.0
";

fn points(v: &Value) -> Vec<(f64, f64)> {
    v.as_array()
        .unwrap_or_else(|| panic!("not a list of points: {v}"))
        .iter()
        .map(|p| (p[0].as_f64().unwrap(), p[1].as_f64().unwrap()))
        .collect()
}

fn dist(a: (f64, f64), b: (f64, f64)) -> f64 {
    (a.0 - b.0).hypot(a.1 - b.1)
}

/// `R(deg) q + t`.
fn moved(q: (f64, f64), deg: f64, t: (f64, f64)) -> (f64, f64) {
    let (s, c) = deg.to_radians().sin_cos();
    (c * q.0 - s * q.1 + t.0, s * q.0 + c * q.1 + t.1)
}

/// The proper rigid motion that best maps `q` onto `p` (2-D Kabsch):
/// (degrees, translation).
fn fit(q: &[(f64, f64)], p: &[(f64, f64)]) -> (f64, (f64, f64)) {
    let n = q.len() as f64;
    let mean = |v: &[(f64, f64)]| {
        let (x, y) = v.iter().fold((0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1));
        (x / n, y / n)
    };
    let (cq, cp) = (mean(q), mean(p));
    let (mut dot, mut cross) = (0.0, 0.0);
    for (a, b) in q.iter().zip(p) {
        let (ax, ay, bx, by) = (a.0 - cq.0, a.1 - cq.1, b.0 - cp.0, b.1 - cp.1);
        dot += ax * bx + ay * by;
        cross += ax * by - ay * bx;
    }
    let deg = cross.atan2(dot).to_degrees();
    let r = moved(cq, deg, (0.0, 0.0));
    (deg, (cp.0 - r.0, cp.1 - r.1))
}

/// The recording's rows: (step, robot, x, y, theta).
fn recording(path: &Path) -> Vec<(u64, usize, f64, f64, f64)> {
    let text = std::fs::read_to_string(path).expect("the recording was written");
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("step,time_s,robot,x,y,theta,v,w"));
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            assert_eq!(f.len(), 8, "{l}");
            let num = |i: usize| f[i].parse::<f64>().unwrap();
            (
                f[0].parse().unwrap(),
                f[2].parse().unwrap(),
                num(3),
                num(4),
                num(5),
            )
        })
        .collect()
}

/// Width and height from a PNG's header.
fn png_size(path: &Path) -> (u32, u32) {
    let bytes = std::fs::read(path).expect("the figure was written");
    assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n") && &bytes[12..16] == b"IHDR");
    let be = |at: usize| u32::from_be_bytes(bytes[at..at + 4].try_into().unwrap());
    (be(16), be(20))
}

#[test]
fn initial_arena_sigma_hold_record_and_figure_take_effect() {
    let _g = serial();
    let dir = e2e::scratch("run-options");
    let (initial, record, figure) = (
        dir.join("initial.csv"),
        dir.join("trajectory.csv"),
        dir.join("run.png"),
    );
    std::fs::write(&initial, INITIAL).unwrap();
    let n = ROBOTS.to_string();
    let sketch = letter_a();
    let shape = [
        "--sketch",
        &sketch,
        "--robots",
        &n,
        "--arena",
        "4",
        "3",
        "--initial",
        initial.to_str().unwrap(),
    ];
    let mut args = shape.to_vec();
    args.extend(["--sigma", "3", "--hold", "2", "--swarm", "runopts"]);
    args.extend(["--record", record.to_str().unwrap()]);
    args.extend(["--figure", figure.to_str().unwrap()]);
    let (r, out) = run_report("run-options-run", &args, Duration::from_secs(120));
    assert_success(&out);
    assert_formed(&r);
    assert_eq!(r["robots"], ROBOTS as u64);

    // What `plan` makes of the same sketch, arena, initial poses and sigma
    // is what the run formed; sigma 3 is not the default's plan.
    let plan = |extra: &[&str], name: &str| {
        let json = dir.join(name);
        let mut all = vec!["plan"];
        all.extend_from_slice(&shape);
        all.extend_from_slice(extra);
        all.extend(["--json", json.to_str().unwrap()]);
        assert_success(&coordinator(&all, Duration::from_secs(60)));
        read_json(&json)
    };
    let planned = plan(&["--sigma", "3"], "plan-sigma3.json");
    let default_sigma = plan(&[], "plan-sigma2.json");
    let targets = points(&r["target_positions"]);
    assert_eq!(
        targets,
        points(&planned["targets"]),
        "the run's targets are not the plan's for --sigma 3 --arena 4 3"
    );
    assert_ne!(
        targets,
        points(&default_sigma["targets"]),
        "--sigma had no effect"
    );
    assert_eq!(r["assignment"], planned["assignment"]);
    // --arena 4 3: targets spread beyond the default arena's inner box
    // (|y| <= 0.8), inside the larger one's (|x| <= 1.8, |y| <= 1.3).
    assert!(
        targets.iter().any(|t| t.1.abs() > 0.8),
        "targets as in a 3.2 x 2 arena: {targets:?}"
    );
    assert!(
        targets.iter().all(|t| t.0.abs() <= 1.8 && t.1.abs() <= 1.3),
        "{targets:?}"
    );

    // --hold 2: the run ends once every edge held for 2 simulated seconds
    // (the default is 1), within a step or two.
    let held = r["sim_time_s"].as_f64().unwrap() - r["convergence_time_s"].as_f64().unwrap();
    assert!((1.96..=2.1).contains(&held), "held {held} s: {r:#}");

    // --record: every robot every step, from the initial poses to the
    // final ones, inside the 4 x 3 arena (and outside the default one).
    let rows = recording(&record);
    let steps = r["steps"].as_u64().unwrap();
    assert_eq!(rows.len() as u64, ROBOTS as u64 * (steps + 1), "rows");
    let first: Vec<(f64, f64, f64)> = rows
        .iter()
        .filter(|row| row.0 == 0)
        .map(|row| (row.2, row.3, row.4))
        .collect();
    let given: Vec<(f64, f64, f64)> = INITIAL
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<f64> = l.split(',').map(|v| v.parse().unwrap()).collect();
            (f[0], f[1], f[2])
        })
        .collect();
    assert_eq!(first, given, "step 0 is not the --initial poses");
    let last = rows.iter().map(|row| row.0).max().unwrap();
    assert_eq!(last, steps);
    let final_positions = points(&r["final_positions"]);
    for (i, robot) in r["assignment"].as_array().unwrap().iter().enumerate() {
        let robot = robot.as_u64().unwrap() as usize;
        let row = rows
            .iter()
            .find(|row| row.0 == last && row.1 == robot)
            .unwrap();
        assert!(
            dist((row.2, row.3), final_positions[i]) < 1e-4,
            "robot {robot}'s last recorded pose is not its final position"
        );
    }
    assert!(
        rows.iter()
            .all(|row| row.2.abs() <= 2.0 && row.3.abs() <= 1.5),
        "a robot left the 4 x 3 arena"
    );
    assert!(rows.iter().any(|row| row.3.abs() > 1.0));

    // --figure: a picture of the run.
    let (w, h) = png_size(&figure);
    assert!(w >= 400 && h >= 300, "{w} x {h}");

    // rotation_deg and translation_m: they carry the drawn targets onto
    // where the robots ended (within the alignment's residual) ...
    let (deg, t) = (
        r["rotation_deg"].as_f64().unwrap(),
        points(&serde_json::json!([r["translation_m"]]))[0],
    );
    for (q, f) in targets.iter().zip(&final_positions) {
        let d = dist(moved(*q, deg, t), *f);
        assert!(d < 0.02, "{q:?} lands {d:.3} m from where its robot ended");
    }
    // ... and agree with the motion the planner placed the shape by (the
    // formation settles a few centimetres from it, not turned).
    let (placed_deg, placed_t) = fit(&targets, &points(&planned["placed_targets"]));
    assert!(
        (deg - placed_deg).abs() < 3.0 && dist(t, placed_t) < 0.1,
        "reported {deg:.2} deg {t:?}, placed {placed_deg:.2} deg {placed_t:?}"
    );
    assert!(deg.abs() > 5.0, "the check needs a turned placement: {deg}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The exit status and message of `coordinator ARGS`.
fn status(args: &[&str]) -> (Option<i32>, String) {
    let out = coordinator(args, Duration::from_secs(60));
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn a_run_that_does_not_form_exits_1_and_errors_exit_2() {
    let _g = serial();
    // Not formed within 2 simulated seconds: 1, and the report says why.
    let sketch = letter_a();
    let args = [
        "--sketch",
        &sketch,
        "--robots",
        "7",
        "--max-sim-time",
        "2",
        "--swarm",
        "exit1",
    ];
    let (r, out) = run_report("exit1", &args, Duration::from_secs(60));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert_eq!(r["converged"], false, "{r:#}");
    assert!(
        r["outcome"]
            .as_str()
            .unwrap()
            .contains("not formed within 2 s"),
        "{r:#}"
    );
    assert!(stderr.contains("not formed within 2 s"), "{stderr}");
    // Errors outside `plan`: 2, with what to do.
    let (code, e) = status(&["run", "--sketch", "/nonexistent-sketch.png"]);
    assert_eq!(code, Some(2), "{e}");
    assert!(
        e.contains("/nonexistent-sketch.png") && e.contains("check the path"),
        "{e}"
    );
    let (code, e) = status(&["inspect", "--swarm", "bad name!"]);
    assert_eq!(code, Some(2), "{e}");
    assert!(e.contains("may only hold letters, digits"), "{e}");
    let (code, e) = status(&["study", "report", "/nonexistent-study-dir"]);
    assert_eq!(code, Some(2), "{e}");
    assert!(e.contains("is not a directory"), "{e}");
    let (code, e) = status(&["run", "--sketch", &sketch, "--robots", "0"]);
    assert_eq!(code, Some(2), "{e}");
    assert!(e.contains("--robots"), "{e}");
}

/// `--record run.mcap` writes an MCAP file that the `mcap` crate's reader
/// opens: one pose message per robot per recorded step, each robot's last
/// pose where the report says it ended, the formation of epoch 1, the
/// sketch, a "converged" log line, and the report attached.
#[test]
fn a_run_recorded_as_mcap_reads_back_with_the_mcap_crate() {
    let _serial = serial();
    let dir = e2e::scratch("run-options-mcap");
    let mcap_path = dir.join("run.mcap");
    let args = [
        "--sketch",
        &letter_a(),
        "--robots",
        "7",
        "--seed",
        "3",
        "--record",
        mcap_path.to_str().unwrap(),
    ];
    let (r, out) = run_report("run-options-mcap-run", &args, Duration::from_secs(120));
    assert_formed(&r);
    assert_success(&out);
    let bytes = std::fs::read(&mcap_path).expect("the recording was written");
    let mut count = std::collections::BTreeMap::<String, usize>::new();
    let mut last = std::collections::BTreeMap::<usize, (f64, f64)>::new();
    let mut logs = Vec::new();
    for m in mcap::MessageStream::new(&bytes).expect("an MCAP file") {
        let m = m.expect("every record reads");
        let topic = m.channel.topic.clone();
        *count.entry(topic.clone()).or_default() += 1;
        let v: Value = serde_json::from_slice(&m.data).expect("JSON messages");
        if let Some(k) = topic
            .strip_prefix("/robot/")
            .and_then(|t| t.strip_suffix("/pose"))
        {
            let p = &v["pose"]["position"];
            last.insert(
                k.parse().unwrap(),
                (p["x"].as_f64().unwrap(), p["y"].as_f64().unwrap()),
            );
        }
        if topic == "/log" {
            logs.push(v["message"].as_str().unwrap_or_default().to_string());
        }
    }
    let steps = count["/robot/0/pose"];
    assert!(steps > 10, "{count:?}");
    for k in 0..7 {
        assert_eq!(count[&format!("/robot/{k}/pose")], steps, "{count:?}");
    }
    assert_eq!(count["/formation/assignment"], 1, "one epoch: {count:?}");
    assert_eq!(count["/sketch"], 1, "{count:?}");
    assert!(
        logs.iter().any(|l| l.contains("every edge within")),
        "no convergence line in {logs:?}"
    );
    let finals = points(&r["final_positions"]);
    for (i, robot) in r["assignment"].as_array().unwrap().iter().enumerate() {
        let at = last[&(robot.as_u64().unwrap() as usize)];
        assert!(
            dist(at, finals[i]) < 0.01,
            "robot {robot}: recorded {at:?}, report {:?}",
            finals[i]
        );
    }
    let summary = mcap::Summary::read(&bytes)
        .expect("a summary section")
        .expect("the run ended cleanly, so the file has its summary");
    let attached: Vec<&str> = summary
        .attachment_indexes
        .iter()
        .map(|a| a.name.as_str())
        .collect();
    assert!(attached.contains(&"report.json"), "{attached:?}");
    // The report names what made the run: the program and the sketch.
    let sha = r["sketch_sha256"].as_str().unwrap();
    assert!(
        sha.len() == 64 && sha.chars().all(|c| c.is_ascii_hexdigit()),
        "{sha}"
    );
    assert!(
        r["version"]
            .as_str()
            .unwrap()
            .starts_with(env!("CARGO_PKG_VERSION")),
        "{r:#}"
    );
}
