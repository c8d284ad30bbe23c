//! What the page is told about the live swarm, many times a second: one
//! frame per simulation step (every pose, the state of the formation in
//! force) and a status line in plain words.

use serde::Serialize;
use swarm_msgs::Pose;

/// The state of the swarm as the page shows it (the status element's
/// `data-state`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum LiveState {
    /// No formation yet: the robots wait for a drawing.
    Idle,
    /// A formation is in force and has not converged yet.
    Moving,
    /// Every edge held within 0.025 m for the hold time.
    Formed,
    /// Not formed within the time limit (or, travelling, not at the
    /// path's end in time).
    Stuck,
    /// The formed shape travels along a path drawn on the page (Go).
    Travelling,
    /// It reached the path's end and holds the shape there.
    Arrived,
    /// The swarm cannot go on (the sim stopped).
    Error,
}

/// A robot is moving if its applied wheel command is above these.
const MOVING_V: f64 = 1e-3;
const MOVING_W: f64 = 1e-2;

/// Robots whose applied command moves them.
pub fn moving_robots(poses: &[Pose]) -> usize {
    poses
        .iter()
        .filter(|p| p.v.abs() > MOVING_V || p.w.abs() > MOVING_W)
        .count()
}

fn robots(n: usize) -> String {
    if n == 1 {
        "1 robot".to_string()
    } else {
        format!("{n} robots")
    }
}

/// Before any drawing.
pub fn idle_text(robot_count: usize) -> String {
    format!(
        "{} ready: draw a shape, then press Done",
        robots(robot_count)
    )
}

/// While a formation forms: "5 robots moving, 3 of 7 in place", where
/// `moving` counts only the robots of the shape (not the spares parking).
pub fn moving_text(moving: usize, in_place: usize, targets: usize) -> String {
    let head = if moving == 0 {
        "Robots turning and starting".to_string()
    } else {
        format!("{} moving", robots(moving))
    };
    format!("{head}, {in_place} of {targets} in place")
}

/// A turn smaller than this is not mentioned, degrees.
pub const UNTURNED_DEG: f64 = 0.5;

/// Once formed: "Formed in 14.2 s" and, when the shape stands turned
/// against the drawing, ", turned 8.3 degrees".
pub fn formed_text(seconds: f64, rotation_deg: f64) -> String {
    if rotation_deg.abs() < UNTURNED_DEG {
        format!("Formed in {seconds:.1} s")
    } else {
        format!(
            "Formed in {seconds:.1} s, turned {:.1} degrees",
            rotation_deg.abs()
        )
    }
}

/// Out of time.
pub fn stuck_text(limit_s: f64, worst_edge_m: f64) -> String {
    format!(
        "Not formed after {limit_s:.0} s: the worst link is {:.0} cm off. Draw again to try another shape",
        worst_edge_m * 100.0
    )
}

/// Rounds to 0.1 mm (metres) or 1e-4 rad: enough for the page, and keeps
/// every frame short.
fn r4(v: f64) -> f64 {
    (v * 1e4).round() / 1e4
}

/// One frame of the stream.
#[derive(Debug, Clone, Serialize)]
pub struct Frame {
    /// Epoch of the formation in force (0 before the first).
    pub epoch: u64,
    pub step: u64,
    /// Simulated time, seconds.
    pub t: f64,
    pub state: LiveState,
    pub text: String,
    /// `[x, y, theta]` of every robot, in robot order.
    pub poses: Vec<[f64; 3]>,
    /// Worst edge error of the formation in force, metres.
    pub worst_edge_m: f64,
    /// Where the shared reference has the shape, once it was moved (Go
    /// or a drag): `[x, y, turn]`, its offset (metres) and turn (radians)
    /// about the placed shape's centroid; absent while it stands where it
    /// was placed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reference: Option<[f64; 3]>,
}

impl Frame {
    pub fn new(
        epoch: u64,
        poses: &[Pose],
        state: LiveState,
        text: String,
        worst_edge_m: f64,
    ) -> Self {
        let (step, t) = poses.first().map_or((0, 0.0), |p| (p.step, p.time_s));
        Self {
            epoch,
            step,
            t: r4(t),
            state,
            text,
            poses: poses
                .iter()
                .map(|p| [r4(p.x), r4(p.y), r4(p.theta)])
                .collect(),
            worst_edge_m: r4(worst_edge_m),
            reference: None,
        }
    }

    /// The frame with the shape's reference `[x, y, turn]` (see
    /// [`Frame::reference`]).
    pub fn with_reference(mut self, reference: Option<[f64; 3]>) -> Self {
        self.reference = reference.map(|r| r.map(r4));
        self
    }

    /// Whether `other` shows the page the same thing: the same formation,
    /// state, text and poses (only the step and the time differ).
    pub fn same_view(&self, other: &Frame) -> bool {
        self.epoch == other.epoch
            && self.state == other.state
            && self.text == other.text
            && self.poses == other.poses
            && self.worst_edge_m == other.worst_edge_m
            && self.reference == other.reference
    }

    /// The frame as one line of JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).expect("a frame always serializes")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn status_lines_are_plain_words() {
        assert_eq!(moving_text(12, 5, 7), "12 robots moving, 5 of 7 in place");
        assert_eq!(moving_text(1, 0, 3), "1 robot moving, 0 of 3 in place");
        assert_eq!(
            formed_text(14.24, -8.29),
            "Formed in 14.2 s, turned 8.3 degrees"
        );
        assert_eq!(formed_text(9.96, 0.2), "Formed in 10.0 s");
        assert_eq!(
            idle_text(12),
            "12 robots ready: draw a shape, then press Done"
        );
        assert!(stuck_text(120.0, 0.081).contains("8 cm off"));
    }

    #[test]
    fn frames_round_and_count_moving_robots() {
        let mut a = Pose {
            step: 7,
            time_s: 0.2333333,
            x: 0.123456,
            ..Pose::default()
        };
        let b = a;
        a.v = 0.1;
        assert_eq!(moving_robots(&[a, b]), 1);
        let f = Frame::new(2, &[a, b], LiveState::Moving, "x".into(), 0.5);
        assert_eq!(f.step, 7);
        assert_eq!(f.poses[0][0], 0.1235);
        assert_eq!(f.t, 0.2333);
        let mut later = f.clone();
        later.step = 8;
        later.t = 0.27;
        assert!(f.same_view(&later), "only the clock moved");
        later.poses[1][0] = 0.5;
        assert!(!f.same_view(&later));
        let json = f.to_json();
        assert!(json.contains("\"state\":\"moving\""), "{json}");
        assert!(json.contains("\"epoch\":2"), "{json}");
    }
}
