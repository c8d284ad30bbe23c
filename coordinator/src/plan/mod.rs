//! The formation planner: everything computed before a robot moves.
//!
//! sketch image -> [`sketch`] (decode) -> [`edges`] (Laplacian of Gaussian)
//! -> [`corners`] (Shi-Tomasi) -> [`workspace`] (scale to metres, `d_min`
//! filter) -> [`graph`] (rigid formation graph, checked by [`rigidity`]) ->
//! [`assign`] (robots to targets). [`align`] compares a realized shape with
//! the targets afterwards.

pub mod align;
pub mod assign;
pub mod corners;
pub mod edges;
pub mod formation;
pub mod graph;
pub mod obstacles;
pub mod placement;
pub mod rigidity;
pub mod route;
pub mod sketch;
pub mod targets;
pub mod workspace;

/// A point or vector in workspace metres.
pub type Vec2 = nalgebra::Vector2<f64>;
