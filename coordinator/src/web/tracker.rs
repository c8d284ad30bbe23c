//! Following one formation on the page: every step's worst edge error, the
//! paper's convergence criterion (every edge within 0.025 m, held), the
//! rotation of the realized shape against the drawing, and the report
//! written when the formation ends.
//!
//! A shape with no edge (a single dot) has no edge to hold: it counts as
//! formed when its robot stands within the same 0.025 m of its placed
//! point, `max_i |p_sigma(i) - placed_i|` in place of the edge error (it
//! formed "in 0.0 s" before, wherever the robot stood).

use super::live::{LiveState, formed_text, moving_robots, moving_text, stuck_text};
use crate::runtime::convergence::{
    ConvergenceWatch, EDGE_TOLERANCE_M, max_edge_error, targets_within_tolerance,
};
use crate::runtime::ports::Snapshot;
use planner::align::align;
use planner::formation::Formation;
use serde::{Deserialize, Serialize};
use std::time::Instant;
use swarm_msgs::{Edge, Law, Pose, Vec2};

/// What became of one formation (a study's "run report").
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct FormationReport {
    /// Assignment epoch (1 for the first drawing of the server's life).
    pub epoch: u64,
    pub converged: bool,
    /// In plain words: "formed", "superseded by a new drawing", ...
    pub outcome: String,
    /// Robots in the swarm (N) and targets in the formation (n).
    pub robots: usize,
    pub targets: usize,
    /// Simulated seconds from Done to the criterion first met for good.
    pub convergence_time_s: Option<f64>,
    /// Simulated seconds the formation was followed.
    pub sim_time_s: f64,
    pub wall_time_s: f64,
    pub max_edge_error_m: f64,
    /// Rotation and translation of the realized shape against the drawn
    /// targets (`p_i ~= R(theta) q_i + tau`), and whether it is mirrored.
    pub rotation_deg: f64,
    pub translation_m: Vec2,
    pub reflected: bool,
    /// Robot pairs that touched while this formation was in force.
    pub contacts: u64,
    pub law: String,
    pub target_positions: Vec<Vec2>,
    /// Positions of the assigned robots, in target order, at the end.
    pub final_positions: Vec<Vec2>,
    pub edges: Vec<Edge>,
    /// The travel along a path drawn on the page (Go), once it ended: a
    /// [`crate::runtime::report::TravelReport`] (docs/path.md), absent
    /// otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub travel: Option<serde_json::Value>,
}

/// The live verdict on the formation at one step.
#[derive(Debug, Clone, PartialEq)]
pub struct Verdict {
    pub state: LiveState,
    pub text: String,
    pub worst_edge_m: f64,
}

/// Follows the formation of one epoch.
pub struct Tracker {
    pub epoch: u64,
    formation: Formation,
    robots: usize,
    start_t: f64,
    start_wall: Instant,
    start_contacts: u64,
    max_time_s: f64,
    watch: ConvergenceWatch,
    /// (seconds to form, rotation) once formed.
    formed: Option<(f64, f64)>,
    stuck: bool,
    last_t: f64,
    last_err: f64,
    last_contacts: u64,
    last_positions: Vec<Vec2>,
    reported: bool,
}

impl Tracker {
    /// Starts following `formation` (epoch `epoch`) from `start`, the
    /// snapshot at which it was sent; `hold_s` is how long the criterion
    /// must hold, `max_time_s` when to give up (simulated seconds).
    pub fn new(
        epoch: u64,
        formation: &Formation,
        start: &Snapshot,
        hold_s: f64,
        max_time_s: f64,
    ) -> Self {
        let mut t = Self {
            epoch,
            formation: formation.clone(),
            robots: start.poses.len(),
            start_t: start.status.time_s,
            start_wall: Instant::now(),
            start_contacts: start.status.contacts,
            max_time_s,
            watch: ConvergenceWatch::new(EDGE_TOLERANCE_M, hold_s),
            formed: None,
            stuck: false,
            last_t: start.status.time_s,
            last_err: f64::INFINITY,
            last_contacts: start.status.contacts,
            last_positions: Vec::new(),
            reported: false,
        };
        t.observe(start);
        t
    }

    fn observe(&mut self, snap: &Snapshot) -> f64 {
        self.last_positions = self
            .formation
            .robot_for_target
            .iter()
            .map(|&r| (snap.poses.get(r)).map_or(Vec2::repeat(f64::NAN), |p| Vec2::new(p.x, p.y)))
            .collect();
        self.last_err = if self.formation.edges.is_empty() {
            self.last_positions
                .iter()
                .zip(&self.formation.placed)
                .map(|(p, q)| (p - q).norm())
                .fold(0.0, f64::max)
        } else {
            max_edge_error(&self.last_positions, &self.formation.edges)
        };
        self.last_t = snap.status.time_s;
        self.last_contacts = snap.status.contacts;
        self.last_err
    }

    /// Feeds one step. Returns the verdict, and the report the first time
    /// the formation forms or runs out of time.
    pub fn step(&mut self, snap: &Snapshot) -> (Verdict, Option<FormationReport>) {
        let err = self.observe(snap);
        let t = snap.status.time_s;
        let mut report = None;
        if let Some(since) = self.watch.update(t, err)
            && self.formed.is_none()
        {
            // The turn the status names: the placement's, under the guarded
            // law (the shape is placed there; the realized shape sits within
            // the tolerance of it, a fraction of a degree either way, which
            // is not news); the realized one under the paper's law, which
            // forms the shape in whatever orientation the robots reach.
            let rotation = match self.formation.law {
                Law::Guarded => self.formation.rotation_deg,
                Law::Paper => self.alignment().map_or(0.0, |a| a.theta_deg()),
            };
            self.formed = Some(((since - self.start_t).max(0.0), rotation));
        }
        let elapsed = t - self.start_t;
        if self.formed.is_none() && !self.stuck && elapsed >= self.max_time_s {
            self.stuck = true;
        }
        if (self.formed.is_some() || self.stuck) && !self.reported {
            let outcome = if self.formed.is_some() {
                "formed".to_string()
            } else {
                format!("not formed within {:.0} s", self.max_time_s)
            };
            report = Some(self.report(outcome));
        }
        let n = self.formation.targets.len();
        let verdict = match (self.formed, self.stuck) {
            (Some((secs, rot)), _) => Verdict {
                state: LiveState::Formed,
                text: formed_text(secs, rot),
                worst_edge_m: err,
            },
            (None, true) => Verdict {
                state: LiveState::Stuck,
                text: stuck_text(self.max_time_s, err),
                worst_edge_m: err,
            },
            (None, false) => {
                let in_place = if self.formation.edges.is_empty() {
                    usize::from(err <= EDGE_TOLERANCE_M)
                } else {
                    targets_within_tolerance(
                        &self.last_positions,
                        &self.formation.edges,
                        EDGE_TOLERANCE_M,
                    )
                };
                // Only the shape's robots: the spares parking are not news.
                let members: Vec<Pose> = (self.formation.robot_for_target.iter())
                    .filter_map(|&r| snap.poses.get(r).copied())
                    .collect();
                Verdict {
                    state: LiveState::Moving,
                    text: moving_text(moving_robots(&members), in_place, n),
                    worst_edge_m: err,
                }
            }
        };
        (verdict, report)
    }

    /// Whether `f` is the formation this tracker follows (the session
    /// re-plans by itself when a robot fails).
    pub fn follows(&self, f: &Formation) -> bool {
        f.robot_for_target == self.formation.robot_for_target && f.placed == self.formation.placed
    }

    /// Whether the formation has formed (met the criterion for the hold).
    pub fn formed(&self) -> bool {
        self.formed.is_some()
    }

    /// The positions of the formation's robots at the newest step, in
    /// target order.
    pub fn positions(&self) -> &[Vec2] {
        &self.last_positions
    }

    /// The worst edge error at the newest step, metres.
    pub fn worst_edge(&self) -> f64 {
        self.last_err
    }

    /// The formation in force.
    pub fn formation(&self) -> &Formation {
        &self.formation
    }

    /// A report of the formation as it stands now (after a travel, say),
    /// whether or not one was given before; `formed` as the formation's
    /// own report says.
    pub fn report_now(&mut self, outcome: &str) -> FormationReport {
        let reported = self.reported;
        let r = self.report(outcome.to_string());
        self.reported = reported;
        r
    }

    /// The report when the formation ends for `outcome` (a new drawing,
    /// the server stopping), unless one was already given.
    pub fn finish(&mut self, outcome: &str) -> Option<FormationReport> {
        (!self.reported).then(|| self.report(outcome.to_string()))
    }

    fn alignment(&self) -> Option<planner::align::Alignment> {
        align(&self.formation.targets, &self.last_positions).ok()
    }

    fn report(&mut self, outcome: String) -> FormationReport {
        self.reported = true;
        let alignment = self.alignment();
        FormationReport {
            epoch: self.epoch,
            converged: self.formed.is_some(),
            outcome,
            robots: self.robots,
            targets: self.formation.targets.len(),
            convergence_time_s: self.formed.map(|f| f.0),
            sim_time_s: self.last_t - self.start_t,
            wall_time_s: self.start_wall.elapsed().as_secs_f64(),
            max_edge_error_m: self.last_err,
            rotation_deg: alignment.as_ref().map_or(0.0, |a| a.theta_deg()),
            translation_m: alignment.as_ref().map_or(Vec2::zeros(), |a| a.tau),
            reflected: alignment.as_ref().is_some_and(|a| a.reflected),
            contacts: self.last_contacts.saturating_sub(self.start_contacts),
            law: self.formation.law.name().to_string(),
            target_positions: self.formation.targets.clone(),
            final_positions: self.last_positions.clone(),
            edges: self.formation.edges.clone(),
            travel: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use planner::formation::{FormationParams, plan_formation};
    use swarm_msgs::SimStatus;

    fn snapshot(step: u64, t: f64, positions: &[Vec2]) -> Snapshot {
        Snapshot {
            status: SimStatus {
                step,
                time_s: t,
                ..SimStatus::default()
            },
            poses: positions
                .iter()
                .enumerate()
                .map(|(k, p)| Pose {
                    step,
                    time_s: t,
                    x: p[0],
                    y: p[1],
                    robot: k as u32,
                    v: 0.05,
                    ..Pose::default()
                })
                .collect(),
        }
    }

    fn triangle() -> (Formation, Vec<Vec2>) {
        let q = [
            Vec2::new(-0.5, -0.3),
            Vec2::new(0.5, -0.3),
            Vec2::new(0.0, 0.5),
        ];
        let robots = [
            Vec2::new(-1.2, -0.8),
            Vec2::new(1.2, -0.8),
            Vec2::new(0.0, 0.8),
        ];
        let f = plan_formation(&q, &robots, &[], &FormationParams::default()).unwrap();
        (f, robots.to_vec())
    }

    /// Robot positions that realize the formation exactly.
    fn formed_positions(f: &Formation) -> Vec<Vec2> {
        let mut p = vec![Vec2::zeros(); f.robot_for_target.len()];
        for (i, &r) in f.robot_for_target.iter().enumerate() {
            p[r] = f.placed[i];
        }
        p
    }

    #[test]
    fn moving_then_formed_after_the_hold_time_with_one_report() {
        let (f, start) = triangle();
        let mut tr = Tracker::new(1, &f, &snapshot(0, 10.0, &start), 1.0, 120.0);
        let (v, r) = tr.step(&snapshot(1, 10.1, &start));
        assert_eq!(v.state, LiveState::Moving);
        assert!(v.text.starts_with("3 robots moving"), "{}", v.text);
        assert!(r.is_none());
        let done = formed_positions(&f);
        assert!(tr.step(&snapshot(2, 14.0, &done)).1.is_none());
        let (v, r) = tr.step(&snapshot(3, 15.0, &done));
        assert_eq!(v.state, LiveState::Formed);
        // Formed at 14.0, four seconds after Done at 10.0.
        assert!(v.text.starts_with("Formed in 4.0 s"), "{}", v.text);
        let r = r.expect("the first formed step reports");
        assert!(r.converged);
        assert_eq!(r.outcome, "formed");
        assert_eq!(r.convergence_time_s, Some(4.0));
        assert!(r.max_edge_error_m < 1e-9);
        assert!(!r.reflected);
        assert!((r.rotation_deg - f.rotation_deg).abs() < 1e-6);
        // Only one report per formation.
        assert!(tr.step(&snapshot(4, 15.1, &done)).1.is_none());
        assert!(tr.finish("superseded by a new drawing").is_none());
    }

    #[test]
    fn out_of_time_is_stuck_and_a_superseded_formation_is_not_converged() {
        let (f, start) = triangle();
        let mut tr = Tracker::new(2, &f, &snapshot(0, 0.0, &start), 1.0, 5.0);
        let (v, r) = tr.step(&snapshot(1, 5.0, &start));
        assert_eq!(v.state, LiveState::Stuck);
        assert!(!r.unwrap().converged);

        let mut tr = Tracker::new(3, &f, &snapshot(0, 0.0, &start), 1.0, 5.0);
        tr.step(&snapshot(1, 1.0, &start));
        let r = tr.finish("superseded by a new drawing").unwrap();
        assert!(!r.converged);
        assert_eq!(r.outcome, "superseded by a new drawing");
        assert_eq!(r.targets, 3);
        assert!((r.sim_time_s - 1.0).abs() < 1e-12);
    }

    #[test]
    fn spares_are_not_counted_as_moving_and_a_dot_forms_when_its_robot_arrives() {
        // Three targets for five robots: two spares, all five moving.
        let (f, _) = triangle();
        let robots = [
            Vec2::new(-1.2, -0.8),
            Vec2::new(1.2, -0.8),
            Vec2::new(0.0, 0.8),
            Vec2::new(1.3, 0.8),
            Vec2::new(-1.3, 0.8),
        ];
        let f5 = plan_formation(&f.targets, &robots, &[], &FormationParams::default()).unwrap();
        let mut tr = Tracker::new(1, &f5, &snapshot(0, 0.0, &robots), 1.0, 120.0);
        let (v, _) = tr.step(&snapshot(1, 0.1, &robots));
        assert!(v.text.starts_with("3 robots moving"), "{}", v.text);

        // One dot: not formed where the robot stands, formed once it is on
        // its placed point.
        let start = [Vec2::new(-1.0, -0.5), Vec2::new(1.0, 0.5)];
        let dot = plan_formation(
            &[Vec2::new(0.5, 0.3)],
            &start,
            &[],
            &FormationParams::default(),
        )
        .unwrap();
        assert!(dot.edges.is_empty());
        // Its robot 0.6 m off the placed point (pushed there, say).
        let mut away = start;
        away[dot.robot_for_target[0]] = dot.placed[0] + Vec2::new(0.6, 0.0);
        let mut tr = Tracker::new(2, &dot, &snapshot(0, 0.0, &away), 1.0, 120.0);
        for k in 1..30 {
            let (v, _) = tr.step(&snapshot(k, k as f64 * 0.1, &away));
            assert_eq!(v.state, LiveState::Moving, "{}", v.text);
        }
        let mut there = away;
        there[dot.robot_for_target[0]] = dot.placed[0];
        tr.step(&snapshot(30, 3.0, &there));
        let (v, r) = tr.step(&snapshot(31, 4.1, &there));
        assert_eq!(v.state, LiveState::Formed, "{}", v.text);
        assert_eq!(r.unwrap().convergence_time_s, Some(3.0));
    }
}
