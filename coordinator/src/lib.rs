//! The coordinator: plans a formation from a sketch (the [`plan`] module),
//! launches and supervises the swarm ([`runtime`]), and serves the sketch
//! page.

pub mod cli;
pub mod figure;
pub mod plan;
pub mod runtime;
pub mod trials;
pub mod web;
