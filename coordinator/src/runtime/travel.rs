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
use planner::travel_plan::{TravelParams, WALL_CLEARANCE_M, plan_travel};
use std::ops::ControlFlow;
use std::time::Instant;
use swarm_msgs::{Arena, Motion, Vec2};

/// The shape has arrived when the reference has ended and its centroid is
/// this close to the path's end, metres.
const ARRIVED_M: f64 = 0.02;

/// In realtime the motion starts this long after it is sent, simulated
/// seconds, so every agent holds it by then (in lockstep the sim is
/// paused while they take it, and it starts at once).
const REALTIME_LEAD_S: f64 = 0.5;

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

/// What the measuring of one motion saw.
#[derive(Debug, Default)]
struct Measure {
    centroid_max: f64,
    centroid_sum: f64,
    centroid_steps: u64,
    lag_max: f64,
    edge_max: f64,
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
        watcher.pause(&mut session);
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
    let end = plan.pivot + Vec2::from(plan.samples.last().expect("samples").offset);
    let on_path_at = start_s + plan.on_path_s;
    let end_s = reference.end_s();
    let mut m = Measure::default();
    let mut last_contacts = contacts_before;
    let stop = watcher.follow(&mut session, |snap, f, positions, err| {
        if f.epoch != epoch {
            return ControlFlow::Break(Stop::Replanned);
        }
        let t = snap.status.time_s;
        last_contacts = snap.status.contacts;
        let c = positions.iter().sum::<Vec2>() / positions.len().max(1) as f64;
        m.edge_max = m.edge_max.max(err);
        let want = plan.pivot + Vec2::from(reference.at(t).offset);
        m.lag_max = m.lag_max.max((c - want).norm());
        if t >= on_path_at {
            let d = plan.path.distance_to(c);
            m.centroid_max = m.centroid_max.max(d);
            m.centroid_sum += d;
            m.centroid_steps += 1;
        }
        if t >= end_s && (c - end).norm() <= ARRIVED_M {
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
    let report = TravelReport {
        path: travel.source.clone(),
        speed_mps: travel.params.speed,
        turn_with_path: travel.params.turn,
        path_length_m: plan.path.length(),
        wall_shift_m: plan.wall_shift_m,
        approach_m: plan.approach_m,
        turn_deg: plan.samples.last().map_or(0.0, |s| s.turn.to_degrees()),
        epoch,
        started_s: start_s,
        on_path_s: on_path_at,
        reference_end_s: end_s,
        arrived_s,
        centroid_error_max_m: m.centroid_max,
        centroid_error_mean_m: if m.centroid_steps > 0 {
            m.centroid_sum / m.centroid_steps as f64
        } else {
            0.0
        },
        lag_max_m: m.lag_max,
        edge_error_max_m: m.edge_max,
        contacts: last_contacts.saturating_sub(contacts_before),
        goals_met: arrived_s.is_some()
            && m.centroid_max <= TRAVEL_GOAL_M
            && m.edge_max <= TRAVEL_GOAL_M,
        outcome: text,
    };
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
