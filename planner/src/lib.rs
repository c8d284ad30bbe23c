//! The formation planner: everything computed before a robot moves, as pure
//! computation (no files, no processes, no iceoryx2), so that the command
//! line, the sketch page, the running session, the in-process trials and
//! the fuzz targets all call the same two entry points:
//!
//! 1. [`targets::extract_targets`]: sketch image -> targets `Q`.
//!    [`sketch`] (decode PNG/JPEG bytes) -> [`edges`] (Laplacian of
//!    Gaussian) -> [`corners`] (Shi-Tomasi) -> [`scaling`] (pixels to arena
//!    metres) -> [`d_min`] (the paper's spacing filter, at most `N`); or
//!    [`strokes`], the corners and then points along the strokes.
//! 2. [`formation::plan_formation`]: targets + where the robots stand +
//!    which robots stopped -> [`formation::Formation`]. [`graph`] (rigid
//!    formation graph, checked by [`rigidity`]) -> [`placement`] and
//!    [`assign`] (robots to targets) -> parking for spare robots ->
//!    [`obstacles`] (clear of stopped robots) -> [`routes`] (round them).
//!
//! [`align`] compares a realized shape with the targets afterwards.
//! docs/architecture.md draws the whole path; docs/method.md gives the
//! equations.

pub mod align;
pub mod assign;
pub mod corners;
pub mod d_min;
pub mod edges;
pub mod fidelity;
pub mod formation;
pub mod graph;
pub mod ink_graph;
pub mod obstacles;
pub mod paths;
pub mod placement;
pub mod rigidity;
pub mod routes;
pub mod scaling;
pub mod sketch;
pub mod strokes;
pub mod targets;
pub mod text;
pub mod travel_path;
pub mod travel_plan;
