//! Fuzzes the planner's first entry point as the web page and the CLI reach
//! it: arbitrary bytes -> decode (bomb-safe) -> targets -> rigid graph. Any
//! input must give a value or an error, never a panic or a huge allocation.
//!
//! RUSTC_BOOTSTRAP=1 cargo fuzz run decode_and_plan -- -max_total_time=60

#![no_main]

#[path = "../checks/decode_and_plan.rs"]
mod checks;

libfuzzer_sys::fuzz_target!(|data: &[u8]| checks::check(data));
