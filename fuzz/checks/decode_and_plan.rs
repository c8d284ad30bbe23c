//! Fuzzes the planner's first entry point as the web page and the CLI reach
//! it: arbitrary bytes -> decode (bomb-safe) -> targets -> rigid graph. Any
//! input must give a value or an error, never a panic or a huge allocation.
//!
//! RUSTC_BOOTSTRAP=1 cargo fuzz run decode_and_plan -- -max_total_time=60
//!
//! Shared by the fuzz target (`fuzz/fuzz_targets/decode_and_plan.rs`) and a
//! bounded run in the test suite over the bundled inputs and seeded
//! mutations of them, so the suite keeps the target compiling and its
//! checks true on the stable toolchain.

use planner::graph::{GraphParams, build};
use planner::sketch::DecodeLimits;
use planner::targets::{TargetParams, sketch_to_targets};

/// The check every input must pass: a value or an error, never a panic.
pub fn check(data: &[u8]) {
    // Small limits keep each run fast; the checks are the same.
    let limits = DecodeLimits {
        max_width: 2048,
        max_height: 2048,
        max_decoded_bytes: 8 << 20,
        max_file_bytes: 4 << 20,
    };
    let Ok((_, extraction)) = sketch_to_targets(data, &limits, &TargetParams::default()) else {
        return;
    };
    let _ = build(&extraction.targets, &GraphParams::default());
}
