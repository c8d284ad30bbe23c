//! Fuzzes the planner's entry point as the web page and the CLI reach it:
//! arbitrary bytes -> decode (bomb-safe) -> targets -> rigid graph. Any
//! input must give a value or an error, never a panic or a huge allocation.
//!
//! RUSTC_BOOTSTRAP=1 cargo fuzz run decode_and_plan -- -max_total_time=60

#![no_main]

use coordinator::plan::graph::{GraphParams, build};
use coordinator::plan::sketch::{DecodeLimits, decode};
use coordinator::plan::targets::{TargetParams, extract_targets};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    // Small limits keep each run fast; the checks are the same.
    let limits = DecodeLimits {
        max_width: 2048,
        max_height: 2048,
        max_decoded_bytes: 8 << 20,
        max_file_bytes: 4 << 20,
    };
    let Ok(gray) = decode(data, &limits) else {
        return;
    };
    let Ok(extraction) = extract_targets(&gray, &TargetParams::default()) else {
        return;
    };
    let _ = build(&extraction.targets, &GraphParams::default());
});
