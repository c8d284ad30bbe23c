//! The coordinator: plans a formation from a sketch (through the `planner`
//! crate), launches and supervises the swarm ([`runtime`]), runs in-process
//! trials ([`trials`]), replays recordings ([`replay`]), serves the sketch page ([`web`]) and the study mode
//! ([`study`]), and draws figures ([`figure`]).

pub mod cli;
pub mod figure;
pub mod output;
pub mod replay;
pub mod runtime;
pub mod scenario;
pub mod stats;
pub mod study;
pub mod trials;
pub mod web;
