//! `coordinator trials`: many formations in one process, classified, so the
//! shape guarantee is measured rather than assumed (docs/shape-guarantee.md).
//!
//! [`simulate`] runs one trial with the runtime's own physics, controllers
//! and assignments; [`classify`] tells correct, mirrored, wrong-shape and
//! timed-out trials apart; [`batch`] spreads trials over the cores;
//! [`table`] summarises and prints; [`sketches`] finds and reads the
//! sketches; [`storyboard`] forms sequences of frames with one swarm.

pub mod batch;
pub mod classify;
pub mod simulate;
pub mod sketches;
pub mod storyboard;
pub mod table;
