//! Fuzzes the robot-pose CSV reader (`--initial` of `plan`, `run` and
//! `sim`, and the poses a restarted sim starts from): arbitrary bytes ->
//! text -> poses -> the check every layout passes before a simulation
//! starts. Any input must give poses or an error, never a panic; what the
//! reader accepts is finite.
//!
//! RUSTC_BOOTSTRAP=1 cargo fuzz run poses_csv -- -max_total_time=60
//!
//! Shared by the fuzz target (`fuzz/fuzz_targets/poses_csv.rs`) and a
//! bounded run in the test suite over the bundled inputs and seeded
//! mutations of them, so the suite keeps the target compiling and its
//! checks true on the stable toolchain.

use sim::initial::{read_poses_csv, validate_poses};
use swarm_msgs::{Arena, RobotSpec};

/// The check every input must pass: a value or an error, never a panic.
pub fn check(data: &[u8]) {
    let text = String::from_utf8_lossy(data);
    let Ok(poses) = read_poses_csv(&text) else {
        return;
    };
    assert!(!poses.is_empty());
    assert!(poses.iter().flatten().all(|v| v.is_finite()));
    let _ = validate_poses(&poses, &Arena::default(), RobotSpec::default().diameter);
}
