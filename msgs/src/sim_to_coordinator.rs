//! Sim -> coordinator traffic: the whole swarm once per step. Only the
//! coordinator (the supervisor) subscribes to it.

#[cfg(feature = "ipc")]
use iceoryx2::prelude::ZeroCopySend;

/// The user header of a `sim/snapshot` sample, whose payload is a slice of
/// [`crate::Pose`], one per robot in id order.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[cfg_attr(
    feature = "ipc",
    derive(ZeroCopySend),
    type_name("sketchswarm::SimStatus")
)]
#[repr(C)]
pub struct SimStatus {
    pub step: u64,
    pub time_s: f64,
    /// Robot pairs that touched since the start (each new touch counts once).
    pub contacts: u64,
    /// Commands refused (non-finite) since the start.
    pub rejected_commands: u64,
    /// Commands clamped to the wheel limits since the start.
    pub clamped_commands: u64,
    /// Robots whose commands stopped, so they halted, at this step.
    pub halted: u32,
    /// Robots in the simulation.
    pub robots: u32,
    /// Wall-clock microseconds from publishing poses to the last command in.
    pub step_latency_us: u64,
    /// Robots whose agent answered the last step in time.
    pub responsive: u32,
    /// 1 while the coordinator holds the sim paused.
    pub paused: u32,
    /// The lowest assignment epoch echoed by a responsive robot (how far the
    /// newest assignment has reached).
    pub min_epoch: u64,
    /// Robots whose last command echoed an epoch other than `min_epoch`.
    pub epoch_lagging: u32,
    /// Mode: 0 lockstep, 1 realtime.
    pub mode: u32,
    /// Wall-clock microseconds since the previous step was published (the
    /// step period; 0 for the first).
    pub step_period_us: u64,
}
