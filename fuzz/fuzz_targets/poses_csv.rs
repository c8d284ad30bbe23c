//! Fuzzes the robot-pose CSV reader (`--initial` of `plan`, `run` and
//! `sim`, and the poses a restarted sim starts from): arbitrary bytes ->
//! text -> poses -> the check every layout passes before a simulation
//! starts. Any input must give poses or an error, never a panic; what the
//! reader accepts is finite.
//!
//! RUSTC_BOOTSTRAP=1 cargo fuzz run poses_csv -- -max_total_time=60

#![no_main]

#[path = "../checks/poses_csv.rs"]
mod checks;

libfuzzer_sys::fuzz_target!(|data: &[u8]| checks::check(data));
