//! One robot's controller as a library: the same code runs in the `agent`
//! process ([`ports`], [`runner`]) and inside `coordinator trials`.

pub mod barrier;
pub mod controller;
pub mod deflect;
pub mod formation_law;
pub mod law;
pub mod laws;
pub mod params;
pub mod ports;
pub mod reference;
pub mod route;
pub mod runner;
pub mod unicycle;
