//! Fuzzes every `#[repr(C)]` message as a receiver meets it: the bytes a
//! rogue publisher put in shared memory, read as the message (every field
//! is an integer or a float, so any bytes are a value), and the postcard
//! record the bridge decodes from the other host (`swarm_msgs::wire`).
//! Every check (`Assignment::validate`, `Pose::is_finite`, the count-bounded
//! accessors) must answer without a panic, and what `validate` accepts must
//! hold what it promises.
//!
//! RUSTC_BOOTSTRAP=1 cargo fuzz run messages -- -max_total_time=60

#![no_main]

#[path = "../checks/messages.rs"]
mod checks;

libfuzzer_sys::fuzz_target!(|data: &[u8]| checks::check(data));
