//! The simulator's physics, usable in-process (for `coordinator trials`) and
//! behind the `sim` binary's iceoryx2 services ([`ports`], [`runner`]).

pub mod initial;
pub mod liveness;
pub mod orphan_watch;
pub mod physics;
pub mod ports;
pub mod runner;
pub mod step;
