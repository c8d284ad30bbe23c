//! The README's measuring scripts, run short on this build: a chaos trial
//! (`scripts/chaos.sh`: a scenario that SIGKILLs a random agent at a
//! random simulated time in a lockstep run, the survivors must re-form) and a stress pass (`scripts/stress.sh`: a
//! lockstep and a realtime run with the wake-up chain bound, its table and
//! figure). Each is bounded; `SKETCHSWARM_BIN_DIR` points them at the
//! binaries under test instead of a release build.

use e2e::{Guard, bin_dir, repo_root, scratch, serial};
use std::process::{Command, Output, Stdio};
use std::time::Duration;

/// `scripts/NAME ARGS` on this build's binaries, within `limit`.
fn script(name: &str, args: &[&str], limit: Duration) -> Output {
    script_in(&mut Command::new("bash"), name, args, limit)
}

/// The same, started by `launcher` (which ends by running bash).
fn script_in(launcher: &mut Command, name: &str, args: &[&str], limit: Duration) -> Output {
    let out = Guard::spawn(
        launcher
            .arg(repo_root().join("scripts").join(name))
            .args(args)
            .env("SKETCHSWARM_BIN_DIR", bin_dir())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped()),
    )
    .wait_output(limit);
    let (stdout, stderr) = (
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr),
    );
    assert!(
        out.status.success(),
        "scripts/{name} failed ({}):\n{stdout}\n{stderr}",
        out.status
    );
    out
}

/// The number after `key=` or before ` key` in `line`.
fn number(line: &str, key: &str) -> f64 {
    let words: Vec<&str> = line.split([' ', ',']).filter(|w| !w.is_empty()).collect();
    let found = words.iter().enumerate().find_map(|(i, w)| {
        w.strip_prefix(&format!("{key}="))
            .map(str::to_string)
            .or_else(|| (i > 0 && *w == key).then(|| words[i - 1].to_string()))
    });
    found
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no number for {key} in {line:?}"))
}

#[test]
fn a_chaos_trial_kills_an_agent_and_the_survivors_reform() {
    let _g = serial();
    let out = script(
        "chaos.sh",
        &["--robots", "6", "--trials", "1", "--seed", "3"],
        Duration::from_secs(200),
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    let summary = stdout
        .lines()
        .find(|l| l.starts_with("chaos: ") && l.contains("trials"))
        .unwrap_or_else(|| panic!("no summary line:\n{stdout}"));
    // The kill must have happened (the script finds agents by their command
    // line) and been recovered from.
    assert_eq!(number(summary, "trials"), 1.0, "{summary}");
    assert!(
        number(summary, "kills") >= 1.0,
        "nobody was killed: {stdout}"
    );
    assert_eq!(number(summary, "converged"), 1.0, "{summary}");
    assert_eq!(number(summary, "failed"), 0.0, "{summary}");
    let trial = stdout
        .lines()
        .find(|l| l.starts_with("chaos trial 1:"))
        .expect("the trial's line");
    assert!(trial.contains("converged faults=1"), "{trial}");
}

/// The pass runs under a hard limit of 2,048 open files, in which a swarm of
/// 100 robots cannot have enough (it needs about 3,456): the script must say
/// so for that size and go on with the others.
#[test]
fn a_stress_pass_measures_lockstep_realtime_and_draws_its_figure() {
    let _g = serial();
    let dir = scratch("stress-script");
    let out = script_in(
        Command::new("prlimit").args(["--nofile=1536:1536", "bash"]),
        "stress.sh",
        &[
            "--robots",
            "20,100",
            "--realtime",
            "20,10",
            "--realtime-time",
            "5",
            "--out",
            dir.to_str().unwrap(),
        ],
        Duration::from_secs(300),
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    let lockstep = stdout
        .lines()
        .find(|l| l.starts_with("stress: N=20 "))
        .unwrap_or_else(|| panic!("no lockstep line:\n{stdout}"));
    assert!(lockstep.contains("converged=yes"), "{lockstep}");
    assert!(number(lockstep, "steps_per_s") > 0.0, "{lockstep}");
    assert!(number(lockstep, "startup_s") > 0.0, "{lockstep}");
    let realtime = stdout
        .lines()
        .find(|l| l.starts_with("stress: realtime N=20 "))
        .unwrap_or_else(|| panic!("no realtime line:\n{stdout}"));
    assert!(number(realtime, "period_p50_us") >= 33_000.0, "{realtime}");
    assert!(number(realtime, "steps") > 0.0, "{realtime}");
    let second = stdout
        .lines()
        .find(|l| l.starts_with("stress: realtime N=10 "))
        .unwrap_or_else(|| panic!("no line for the second realtime size:\n{stdout}"));
    assert!(
        number(second, "period_p99_us") >= number(second, "period_p50_us"),
        "{second}"
    );
    let refused = stdout
        .lines()
        .find(|l| l.starts_with("stress: N=100 not run: "))
        .unwrap_or_else(|| panic!("N = 100 does not fit in 1,536 files, yet:\n{stdout}"));
    assert!(
        refused.contains("1856") && refused.contains("1536"),
        "{refused}"
    );
    let table = std::fs::read_to_string(dir.join("table.md")).expect("table.md");
    assert!(
        table.lines().any(|l| l.starts_with("| 20 | 3.2 x 2 |")),
        "{table}"
    );
    for name in ["stress.png", "realtime.png"] {
        let figure = std::fs::read(dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(figure.starts_with(b"\x89PNG"), "{name} is not a PNG");
    }
    let periods = std::fs::read_to_string(dir.join("realtime.csv")).expect("realtime.csv");
    assert_eq!(
        periods.lines().count(),
        3,
        "a header and two rows:\n{periods}"
    );
}
