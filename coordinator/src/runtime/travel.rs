//! `coordinator run --sketch shape.png --path path.png [--speed V]
//! [--turn-with-path]`: form the shape, then travel along the path
//! (docs/path.md).
//!
//! The travel is one [`Motion`] sent once to every agent
//! ([`Session::send_motion`]): the timed reference of
//! [`planner::travel_plan`], which each agent evaluates at the simulated
//! time of its own pose to move its place and add the place's velocity to
//! its law (`agent/src/reference.rs`). The coordinator sends nothing per
//! step; it only measures, as a supervisor: the distance of the shape's
//! centroid to the path and the worst edge error at every step of the
//! motion ([`TravelReport`]). Once the shape has arrived at the path's end
//! it is held as any formation is (`--hold`), and the run ends.

use super::report::{TRAVEL_GOAL_M, TravelReport};
use super::run::{Formed, RunConfig, RunOutcome, Watcher, start_recorded};
use super::session::Session;
use planner::targets::Extraction;
use planner::travel_path::{Path, PathError};
use planner::travel_plan::{TravelParams, TravelPlan, WALL_CLEARANCE_M, plan_travel};
use std::ops::ControlFlow;
use std::time::Instant;
use swarm_msgs::{Arena, Motion, Vec2};

/// The shape has arrived when the reference has ended and its centroid is
/// this close to the path's end, metres.
pub const ARRIVED_M: f64 = 0.02;

/// In realtime the motion starts this long after it is sent, simulated
/// seconds, so every agent holds it by then (in lockstep the sim is
/// paused while they take it, and it starts at once).
pub const REALTIME_LEAD_S: f64 = 0.5;

/// What to travel along and how.
#[derive(Debug, Clone)]
pub struct TravelRequest {
    pub path: Path,
    pub params: TravelParams,
    /// The path's file, for the report.
    pub source: String,
}

/// Refuses a path the shape of `targets` (as many as `robots` form)
/// cannot travel in `arena` without reaching a wall, before anything
/// starts.
pub fn check_fits(
    path: &Path,
    targets: &[Vec2],
    robots: usize,
    arena: &Arena,
) -> Result<(), PathError> {
    let shape = &targets[..targets.len().min(robots)];
    if shape.is_empty() {
        return Ok(());
    }
    let centre = shape.iter().sum::<Vec2>() / shape.len() as f64;
    let radius = shape
        .iter()
        .map(|p| (p - centre).norm())
        .fold(0.0, f64::max);
    path.inside(arena, radius, WALL_CLEARANCE_M).map(|_| ())
}

/// Measures one motion as a supervisor does, step by step (the run's
/// `--path` and the sketch page's Go alike): the distance of the shape's
/// centroid to the path once on it, how far it lags the reference, the
/// worst edge error, contacts, and when it arrived at the path's end.
#[derive(Debug, Clone)]
pub struct TravelMeter {
    /// The reference every agent follows.
    reference: Motion,
    /// The path the centroid should follow (the plan's, off the walls).
    path: Path,
    /// Simulated time the centroid leaves the path's start.
    on_path_s: f64,
    /// Where the reference ends (the shape's centroid there).
    end: Vec2,
    contacts_before: u64,
    last_contacts: u64,
    centroid_max: f64,
    centroid_sum: f64,
    centroid_steps: u64,
    lag_max: f64,
    edge_max: f64,
}

impl TravelMeter {
    /// Measures the motion `reference` of the plan `plan` (whose path and
    /// times it follows), from a moment with `contacts` contacts so far.
    pub fn new(plan: &TravelPlan, reference: Motion, contacts: u64) -> Self {
        let pivot = Vec2::from(reference.pivot);
        let end = pivot
            + reference
                .samples()
                .last()
                .map_or(Vec2::zeros(), |s| Vec2::from(s.offset));
        Self {
            on_path_s: reference.start_s + plan.on_path_s,
            path: plan.path.clone(),
            reference,
            end,
            contacts_before: contacts,
            last_contacts: contacts,
            centroid_max: 0.0,
            centroid_sum: 0.0,
            centroid_steps: 0,
            lag_max: 0.0,
            edge_max: 0.0,
        }
    }

    /// One step at simulated time `t`: the formation robots' `positions`
    /// (target order), the worst edge error `edge_err`, the sim's contact
    /// count. True once the reference ended and the centroid is within
    /// [`ARRIVED_M`] of the path's end (the shape arrived).
    pub fn step(&mut self, t: f64, positions: &[Vec2], edge_err: f64, contacts: u64) -> bool {
        self.last_contacts = contacts;
        let c = positions.iter().sum::<Vec2>() / positions.len().max(1) as f64;
        self.edge_max = self.edge_max.max(edge_err);
        let want = Vec2::from(self.reference.pivot) + Vec2::from(self.reference.at(t).offset);
        self.lag_max = self.lag_max.max((c - want).norm());
        if t >= self.on_path_s {
            let d = self.path.distance_to(c);
            self.centroid_max = self.centroid_max.max(d);
            self.centroid_sum += d;
            self.centroid_steps += 1;
        }
        t >= self.reference.end_s() && (c - self.end).norm() <= ARRIVED_M
    }

    /// The path the centroid follows.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The reference measured against.
    pub fn reference(&self) -> &Motion {
        &self.reference
    }

    /// The largest distance of the centroid to the path so far, metres.
    pub fn centroid_error_max(&self) -> f64 {
        self.centroid_max
    }

    /// The worst edge error so far, metres.
    pub fn edge_error_max(&self) -> f64 {
        self.edge_max
    }

    /// Contacts since the motion began.
    pub fn contacts(&self) -> u64 {
        self.last_contacts.saturating_sub(self.contacts_before)
    }

    /// The report of the motion so far: `plan` planned it, `travel` asked
    /// for it, under assignment epoch `epoch`; `arrived_s` when it arrived,
    /// `outcome` how it ended.
    pub fn report(
        &self,
        plan: &TravelPlan,
        travel: &TravelRequest,
        epoch: u64,
        arrived_s: Option<f64>,
        outcome: String,
    ) -> TravelReport {
        TravelReport {
            path: travel.source.clone(),
            speed_mps: travel.params.speed,
            turn_with_path: travel.params.turn,
            path_length_m: plan.path.length(),
            wall_shift_m: plan.wall_shift_m,
            approach_m: plan.approach_m,
            turn_deg: plan.samples.last().map_or(0.0, |s| s.turn.to_degrees()),
            epoch,
            started_s: self.reference.start_s,
            on_path_s: self.on_path_s,
            reference_end_s: self.reference.end_s(),
            arrived_s,
            centroid_error_max_m: self.centroid_max,
            centroid_error_mean_m: if self.centroid_steps > 0 {
                self.centroid_sum / self.centroid_steps as f64
            } else {
                0.0
            },
            lag_max_m: self.lag_max,
            edge_error_max_m: self.edge_max,
            contacts: self.contacts(),
            goals_met: arrived_s.is_some()
                && self.centroid_max <= TRAVEL_GOAL_M
                && self.edge_max <= TRAVEL_GOAL_M,
            outcome,
        }
    }
}

/// How the motion ended.
enum Stop {
    Arrived(f64),
    OutOfTime,
    /// A fault re-planned the formation: the motion ended where it stood.
    Replanned,
}

/// Starts the swarm, forms `extraction`'s shape, travels along the path,
/// holds the shape at its end, shuts the swarm down; the report has the
/// run's figures and the travel's ([`TravelReport`]).
pub fn run_travel(
    extraction: &Extraction,
    travel: &TravelRequest,
    cfg: &RunConfig,
) -> anyhow::Result<RunOutcome> {
    let wall = Instant::now();
    let (recorder, mut session) = start_recorded(cfg)?;
    session.form(&extraction.targets)?;
    let mut watcher = Watcher::new(&mut session, cfg, wall, recorder);
    let formed = watcher.until_formed(&mut session, true);
    let formed_at = match &formed {
        Ok(Formed {
            converged_at: Some(t),
            ..
        }) => *t,
        _ => {
            let mut outcome = watcher.finish(session, formed);
            outcome.report.outcome =
                format!("{}; the path was not travelled", outcome.report.outcome);
            outcome.close_recording();
            return Ok(outcome);
        }
    };
    let mut outcome = travel_formed(session, watcher, formed_at, travel, cfg)?;
    outcome.close_recording();
    Ok(outcome)
}

/// The travel of a shape formed at simulated time `formed_at` (a single
/// drawing's, or a storyboard's last frame): plans the motion, sends it,
/// measures it, holds the shape at the path's end, shuts the swarm down.
/// The report has the travel's figures; the recording is left open for
/// the caller to add to and close.
pub fn travel_formed(
    mut session: Session,
    mut watcher: Watcher,
    formed_at: f64,
    travel: &TravelRequest,
    cfg: &RunConfig,
) -> anyhow::Result<RunOutcome> {
    session.mark_reconverged(formed_at);
    let placed = session
        .formation()
        .map(|f| f.placed.clone())
        .unwrap_or_default();
    let plan = plan_travel(&travel.path, &placed, &cfg.formation.arena, travel.params)?;
    let lockstep = cfg.launch.mode == "lockstep";
    if lockstep {
        // On a step fixed in advance: the motion starts there, so a
        // lockstep travel is the same on every run.
        watcher.pause_ahead(&mut session);
    }
    let start_s = session.last().status.time_s + if lockstep { 0.0 } else { REALTIME_LEAD_S };
    let flags = if travel.params.turn {
        Motion::FLAG_TURN
    } else {
        0
    };
    let make = |epoch| Motion::new(epoch, start_s, plan.pivot.into(), flags, &plan.samples);
    let reference = make(0);
    watcher.event(
        "travel",
        start_s,
        format!(
            "travelling {:.2} m along {} at {} m/s",
            plan.path.length(),
            travel.source,
            travel.params.speed
        ),
    );
    let contacts_before = session.last().status.contacts;
    let Some(epoch) = session.send_motion(make)? else {
        // An agent died as the motion went out: the survivors re-formed.
        let ended = watcher.until_formed(&mut session, true);
        let mut outcome = watcher.finish(session, ended);
        outcome.report.converged = false;
        outcome.report.outcome = "an agent died as the motion went out; the rest re-formed \
                                  where they stood and the path was not travelled"
            .to_string();
        return Ok(outcome);
    };
    watcher.begin(&session);
    let mut meter = TravelMeter::new(&plan, reference, contacts_before);
    let stop = watcher.follow(&mut session, |snap, f, positions, err| {
        if f.epoch != epoch {
            return ControlFlow::Break(Stop::Replanned);
        }
        let t = snap.status.time_s;
        if meter.step(t, positions, err, snap.status.contacts) {
            return ControlFlow::Break(Stop::Arrived(t));
        }
        if t >= cfg.max_sim_time_s {
            return ControlFlow::Break(Stop::OutOfTime);
        }
        ControlFlow::Continue(())
    });
    let (arrived_s, text) = match &stop {
        Ok(Stop::Arrived(t)) => (
            Some(*t),
            format!("arrived at its end in {:.1} s", t - start_s),
        ),
        Ok(Stop::OutOfTime) => (
            None,
            format!(
                "not at its end within --max-sim-time {:.0} s",
                cfg.max_sim_time_s
            ),
        ),
        Ok(Stop::Replanned) => (
            None,
            "a fault re-formed the swarm where it stood; the motion ended there".to_string(),
        ),
        Err(_) => (None, "the run ended during the motion".to_string()),
    };
    let report = meter.report(&plan, travel, epoch, arrived_s, text);
    let ended = match stop {
        Ok(Stop::Arrived(_)) => watcher.until_formed(&mut session, true),
        Ok(_) => Ok(Formed {
            text: report.outcome.clone(),
            converged_at: None,
        }),
        Err(e) => Err(e),
    };
    let held = matches!(
        &ended,
        Ok(Formed {
            converged_at: Some(_),
            ..
        })
    );
    let mut outcome = watcher.finish(session, ended);
    let r = &mut outcome.report;
    r.converged = held && report.arrived_s.is_some() && !r.interrupted;
    r.outcome = if r.converged {
        format!(
            "formed in {formed_at:.1} s, then travelled {:.2} m along {} and held it at the end, at {:.1} s of simulated time",
            report.path_length_m, report.path, r.sim_time_s
        )
    } else {
        format!("formed in {formed_at:.1} s; the travel: {}", report.outcome)
    };
    r.travel = Some(report);
    Ok(outcome)
}
