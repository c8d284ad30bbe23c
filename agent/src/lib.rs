//! One robot's controller as a library: the same code runs in the `agent`
//! process and inside `coordinator trials`.

pub mod barrier;
pub mod law;
pub mod unicycle;
