//! Coordinator -> every agent: a motion of the formed shape (a drawn path
//! to travel along, docs/path.md), published once per motion on the
//! swarm-wide `motion` service.
//!
//! The motion is a timed reference: a rigid motion of the placed shape,
//! as samples `(t_k, r_k, phi_k)` (seconds after `start_s`, an offset in
//! metres, a turn in radians about `pivot`), linear in between. Every agent
//! evaluates it itself at the simulated time of its own pose
//! ([`Motion::at`]), so nothing is sent per step: its place `q_i` becomes
//! `pivot + r(t) + R(phi(t)) (q_i - pivot)`, and the place's velocity is the
//! feed-forward term of its law. A motion applies to one assignment epoch
//! only (`epoch`): a re-plan (a fault, a new drawing) ends it.

use crate::limits::MAX_MOTION_SAMPLES;
#[cfg(feature = "ipc")]
use iceoryx2::prelude::ZeroCopySend;

/// One sample of a motion's reference.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[cfg_attr(
    feature = "ipc",
    derive(ZeroCopySend),
    type_name("sketchswarm::MotionSample")
)]
#[repr(C)]
pub struct MotionSample {
    /// Seconds after [`Motion::start_s`]; non-decreasing along the samples.
    pub t: f64,
    /// Offset `r` of the shape from where it was placed, metres (x, y).
    pub offset: [f64; 2],
    /// Turn `phi` of the shape about [`Motion::pivot`], radians,
    /// counter-clockwise.
    pub turn: f64,
}

/// A motion of the formed shape (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "ipc",
    derive(ZeroCopySend),
    type_name("sketchswarm::Motion")
)]
#[repr(C)]
pub struct Motion {
    /// The assignment epoch this motion moves; any other epoch ignores it.
    pub epoch: u64,
    /// Simulated time of `t = 0`, seconds.
    pub start_s: f64,
    /// The point the shape turns about (the placed shape's centroid),
    /// metres, arena frame.
    pub pivot: [f64; 2],
    /// Bit 0 ([`Motion::FLAG_TURN`]): the shape turns with the path
    /// (informational: the turn is in the samples either way).
    pub flags: u32,
    /// Valid entries of `samples` (1 to [`MAX_MOTION_SAMPLES`]).
    pub len: u32,
    pub samples: [MotionSample; MAX_MOTION_SAMPLES],
}

/// The reference at one moment: the shape's offset and turn, and their
/// rates (the feed-forward).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct MotionState {
    pub offset: [f64; 2],
    pub turn: f64,
    /// d offset / dt, m/s.
    pub velocity: [f64; 2],
    /// d turn / dt, rad/s.
    pub turn_rate: f64,
}

impl MotionState {
    /// Where a place `q` (metres) of the shape is now, turned about `pivot`
    /// and shifted: `pivot + r + R(phi) (q - pivot)`, and its velocity
    /// `dr/dt + dphi/dt * J R(phi) (q - pivot)` (J: a quarter turn).
    pub fn place(&self, pivot: [f64; 2], q: [f64; 2]) -> ([f64; 2], [f64; 2]) {
        let d = self.rotate([q[0] - pivot[0], q[1] - pivot[1]]);
        let at = [
            pivot[0] + self.offset[0] + d[0],
            pivot[1] + self.offset[1] + d[1],
        ];
        let v = [
            self.velocity[0] - self.turn_rate * d[1],
            self.velocity[1] + self.turn_rate * d[0],
        ];
        (at, v)
    }

    /// A displacement (an offset `q_i - q_j`) turned by the shape's turn.
    pub fn rotate(&self, d: [f64; 2]) -> [f64; 2] {
        let (s, c) = self.turn.sin_cos();
        [c * d[0] - s * d[1], s * d[0] + c * d[1]]
    }
}

impl Motion {
    pub const FLAG_TURN: u32 = 1;

    /// A motion of epoch `epoch` from `start_s`, turning about `pivot`,
    /// through `samples` (at most [`MAX_MOTION_SAMPLES`]; extra ones are
    /// dropped).
    pub fn new(
        epoch: u64,
        start_s: f64,
        pivot: [f64; 2],
        flags: u32,
        samples: &[MotionSample],
    ) -> Self {
        let mut m = Self {
            epoch,
            start_s,
            pivot,
            flags,
            len: samples.len().min(MAX_MOTION_SAMPLES) as u32,
            samples: [MotionSample::default(); MAX_MOTION_SAMPLES],
        };
        for (slot, s) in m.samples.iter_mut().zip(samples) {
            *slot = *s;
        }
        m
    }

    /// The valid samples.
    pub fn samples(&self) -> &[MotionSample] {
        &self.samples[..(self.len as usize).min(MAX_MOTION_SAMPLES)]
    }

    /// Simulated time the reference ends (its last sample), seconds.
    pub fn end_s(&self) -> f64 {
        self.start_s + self.samples().last().map_or(0.0, |s| s.t)
    }

    /// Checks a motion before an agent follows it: 1 to
    /// [`MAX_MOTION_SAMPLES`] samples, every number finite, times
    /// non-negative and non-decreasing.
    pub fn validate(&self) -> Result<(), &'static str> {
        let samples = self.samples();
        if self.len == 0 || self.len as usize > MAX_MOTION_SAMPLES {
            return Err("no samples, or more than a motion carries");
        }
        let finite = [self.start_s, self.pivot[0], self.pivot[1]]
            .into_iter()
            .chain(
                samples
                    .iter()
                    .flat_map(|s| [s.t, s.offset[0], s.offset[1], s.turn]),
            )
            .all(|v| v.is_finite());
        if !finite {
            return Err("non-finite number");
        }
        if samples[0].t < 0.0 || samples.windows(2).any(|w| w[1].t < w[0].t) {
            return Err("sample times go backwards");
        }
        Ok(())
    }

    /// The reference at simulated time `time_s`: before the first sample
    /// the first sample, after the last the last (at rest), linear in
    /// between (the rates are the segment's slopes).
    pub fn at(&self, time_s: f64) -> MotionState {
        let samples = self.samples();
        let Some(first) = samples.first() else {
            return MotionState::default();
        };
        let t = time_s - self.start_s;
        let still = |s: &MotionSample| MotionState {
            offset: s.offset,
            turn: s.turn,
            ..MotionState::default()
        };
        if t < first.t {
            return still(first);
        }
        // The first sample after t.
        let k = samples.partition_point(|s| s.t <= t);
        if k >= samples.len() {
            return still(samples.last().expect("one sample or more"));
        }
        let (a, b) = (samples[k - 1], samples[k]);
        let span = b.t - a.t;
        if span <= 0.0 {
            return still(&b);
        }
        let f = (t - a.t) / span;
        MotionState {
            offset: [
                a.offset[0] + f * (b.offset[0] - a.offset[0]),
                a.offset[1] + f * (b.offset[1] - a.offset[1]),
            ],
            turn: a.turn + f * (b.turn - a.turn),
            velocity: [
                (b.offset[0] - a.offset[0]) / span,
                (b.offset[1] - a.offset[1]) / span,
            ],
            turn_rate: (b.turn - a.turn) / span,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(t: f64, x: f64, y: f64, turn: f64) -> MotionSample {
        MotionSample {
            t,
            offset: [x, y],
            turn,
        }
    }

    #[test]
    fn a_motion_is_linear_between_samples_and_at_rest_outside() {
        let m = Motion::new(
            3,
            10.0,
            [0.0, 0.0],
            0,
            &[sample(0.0, 0.0, 0.0, 0.0), sample(2.0, 0.2, 0.0, 1.0)],
        );
        assert_eq!(m.validate(), Ok(()));
        assert_eq!(m.end_s(), 12.0);
        assert_eq!(m.at(9.0), MotionState::default());
        let mid = m.at(11.0);
        assert!((mid.offset[0] - 0.1).abs() < 1e-12 && (mid.turn - 0.5).abs() < 1e-12);
        assert!((mid.velocity[0] - 0.1).abs() < 1e-12 && (mid.turn_rate - 0.5).abs() < 1e-12);
        let end = m.at(20.0);
        assert_eq!(end.velocity, [0.0, 0.0]);
        assert!((end.offset[0] - 0.2).abs() < 1e-12);
    }

    #[test]
    fn a_place_turns_about_the_pivot_and_moves_with_its_rate() {
        let s = MotionState {
            offset: [1.0, 0.0],
            turn: std::f64::consts::FRAC_PI_2,
            velocity: [0.1, 0.0],
            turn_rate: 0.5,
        };
        let (at, v) = s.place([1.0, 1.0], [2.0, 1.0]);
        assert!(
            (at[0] - 2.0).abs() < 1e-12 && (at[1] - 2.0).abs() < 1e-12,
            "{at:?}"
        );
        // (q - pivot) turned is (0, 1): the turn moves it along -x.
        assert!(
            (v[0] - (0.1 - 0.5)).abs() < 1e-12 && v[1].abs() < 1e-12,
            "{v:?}"
        );
    }

    #[test]
    fn a_bad_motion_is_refused() {
        let ok = [sample(0.0, 0.0, 0.0, 0.0), sample(1.0, 0.1, 0.0, 0.0)];
        let mut m = Motion::new(1, 0.0, [0.0; 2], 0, &ok);
        m.samples[1].t = -1.0;
        assert!(m.validate().is_err());
        let mut m = Motion::new(1, 0.0, [0.0; 2], 0, &ok);
        m.pivot[0] = f64::NAN;
        assert!(m.validate().is_err());
        assert!(Motion::new(1, 0.0, [0.0; 2], 0, &[]).validate().is_err());
    }
}
