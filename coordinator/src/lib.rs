//! The coordinator: plans a formation from a sketch (the [`plan`] module),
//! launches and supervises the swarm, and serves the sketch page.

pub mod plan;
