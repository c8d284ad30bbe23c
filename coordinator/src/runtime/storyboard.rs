//! Storyboards: a sequence of drawings, each a keyframe, formed one after
//! the other by one running swarm (`coordinator run --sketch a.png
//! --sketch b.png --sketch c.png [--hold S] [--loop]`, docs/storyboard.md).
//!
//! Built on the session as the sketch page uses it: [`Session::form`] with
//! a formation in force plans the next shape from where the robots stand
//! and hands it out while the sim runs, so a frame starts from the last
//! frame's shape, not from the start. Each frame is supervised by the
//! run's own [`Watcher`] (the same criterion: every edge within 0.025 m
//! for the hold time, which is how long a frame is held before the next
//! forms; the same fault recovery, recording and time limit). The session
//! plans with continuity between frames ([`continuity`]). The placement
//! searches proper rotations only, so no frame is ever a mirror image,
//! and the agents' barrier keeps every robot clear of the others, as in
//! any run.
//!
//! With a path (`--path`, docs/path.md) the last frame, once formed, travels
//! along it as a single drawing does ([`super::travel::travel_formed`]),
//! and the report has the travel besides the frames.

pub mod continuity;

use super::report::{FrameReport, RunReport};
use super::run::{RunConfig, RunOutcome, Watcher, realized_shape, start_recorded};
use super::session::Ended;
use super::travel::{TravelRequest, travel_formed};
use planner::formation::Formation;
use std::time::Instant;
use swarm_msgs::Vec2;

/// One keyframe: its targets `Q`, strongest first, and what it was drawn
/// from (for the report).
#[derive(Debug, Clone)]
pub struct Frame {
    pub drawing: String,
    pub targets: Vec<Vec2>,
}

/// The frames in order; `looping` plays them again and again until the
/// run's time limit or a signal; `travel`: the last frame then travels
/// along a path (not with `looping`).
#[derive(Debug, Clone)]
pub struct Storyboard {
    pub frames: Vec<Frame>,
    pub looping: bool,
    pub travel: Option<TravelRequest>,
}

/// The robots of `before`'s shape that are in `after`'s too.
pub fn kept_in_shape(before: &Formation, after: &Formation) -> usize {
    after
        .robot_for_target
        .iter()
        .filter(|r| before.robot_for_target.contains(r))
        .count()
}

/// Starts the swarm, forms every frame in order (again and again with
/// `looping`), travels along the path with the last (with `travel`),
/// shuts the swarm down; the report has one entry per frame formed, the
/// travel, and the whole run's figures, its shape those of the last
/// frame.
pub fn run_storyboard(board: &Storyboard, cfg: &RunConfig) -> anyhow::Result<RunOutcome> {
    anyhow::ensure!(
        !board.frames.is_empty(),
        "the storyboard has no frames: give --sketch FILE once per frame"
    );
    anyhow::ensure!(
        board.travel.is_none() || !board.looping,
        "a looping storyboard has no last frame to travel along the path: leave out --loop or --path"
    );
    let wall = Instant::now();
    let (recorder, mut session) = start_recorded(cfg)?;
    session.set_planner(continuity::plan_transition);
    session.form(&board.frames[0].targets)?;
    let mut watcher = Watcher::new(&mut session, cfg, wall, recorder);
    let n = board.frames.len();
    let mut entries: Vec<FrameReport> = Vec::new();
    let mut shots: Vec<RunOutcome> = Vec::new();
    let mut previous: Option<Formation> = None;
    let mut last_formed_at = None;
    // Why a frame could not even be handed out (the report says so).
    let mut not_formed: Option<String> = None;
    let mut k = 0usize;
    let ended = loop {
        let (pass, frame) = (k / n, k % n);
        let drawn = &board.frames[frame];
        if k > 0 {
            // In lockstep the clock is held while the agents take the
            // next frame (opening their new neighbours' services takes
            // them a moment), so the frame starts where the last ended,
            // and a repeated run hands it out at nearly the same step.
            if cfg.launch.mode == "lockstep" {
                watcher.pause(&mut session);
            }
            let t = session.last().status.time_s;
            watcher.event(
                "frame",
                t,
                format!(
                    "frame {} ({}): forming it from here",
                    frame + 1,
                    drawn.drawing
                ),
            );
            if let Err(e) = session.form(&drawn.targets) {
                let why = format!(
                    "frame {} ({}) could not be formed: {e}",
                    frame + 1,
                    drawn.drawing
                );
                not_formed = Some(why.clone());
                break Err(Ended::Replan(why));
            }
            watcher.begin(&session);
        }
        let start = session.last().status;
        let kept = match (&previous, session.formation()) {
            (Some(p), Some(f)) => kept_in_shape(p, f),
            _ => 0,
        };
        let last_frame = !board.looping && frame + 1 == n;
        let r = watcher.until_formed(&mut session, last_frame);
        let formed_at = r.as_ref().ok().and_then(|f| f.converged_at);
        if let Some(t) = formed_at {
            session.mark_reconverged(t);
            last_formed_at = Some(t);
        }
        if let Some(f) = session.formation() {
            let last = watcher.last();
            let (positions, alignment) = realized_shape(f, last);
            let cut_short = formed_at.is_none()
                && board.looping
                && (matches!(r, Err(Ended::Signal)) || last.status.time_s >= cfg.max_sim_time_s);
            let entry = FrameReport {
                frame,
                pass,
                drawing: drawn.drawing.clone(),
                converged: formed_at.is_some(),
                cut_short,
                targets: f.targets.len(),
                started_s: start.time_s,
                time_to_form_s: formed_at.map(|t| (t - start.time_s).max(0.0)),
                ended_s: last.status.time_s,
                max_edge_error_m: super::convergence::max_edge_error(&positions, &f.edges),
                rotation_deg: alignment.as_ref().map_or(0.0, |a| a.theta_deg()),
                translation_m: alignment.as_ref().map_or(Vec2::zeros(), |a| a.tau),
                reflected: alignment.as_ref().is_some_and(|a| a.reflected),
                contacts: last.status.contacts.saturating_sub(start.contacts),
                kept_in_shape: kept,
                epoch: f.epoch,
            };
            if pass == 0 {
                shots.push(RunOutcome::frame(
                    RunReport {
                        converged: entry.converged,
                        convergence_time_s: entry.time_to_form_s,
                        sim_time_s: entry.ended_s - entry.started_s,
                        rotation_deg: entry.rotation_deg,
                        max_edge_error_m: entry.max_edge_error_m,
                        ..RunReport::default()
                    },
                    f.clone(),
                    watcher.paths().to_vec(),
                    last.poses.clone(),
                ));
            }
            entries.push(entry);
            previous = Some(f.clone());
        }
        if formed_at.is_none() || last_frame {
            break r;
        }
        k += 1;
    };
    let all_formed = entries.iter().all(|e| e.converged || e.cut_short);
    let played = entries.len() / n;
    // The last frame formed: with a path it travels now.
    let travel = board.travel.as_ref().filter(|_| all_formed && played >= 1);
    let travelling = travel.is_some() && last_formed_at.is_some();
    let mut outcome = match (travel, last_formed_at) {
        (Some(travel), Some(t)) => travel_formed(session, watcher, t, travel, cfg)?,
        _ => watcher.finish(session, ended),
    };
    let report = &mut outcome.report;
    let travel_text = travelling.then(|| report.outcome.clone());
    let travel_ok = report.converged;
    report.converged = !report.interrupted && all_formed && played >= 1;
    if travelling {
        report.converged &= travel_ok;
    }
    report.convergence_time_s = last_formed_at;
    report.outcome = if let Some(text) = travel_text {
        format!("formed the {n} frames in order; the last {text}")
    } else if report.converged && !board.looping {
        format!(
            "formed the {n} frames in order, the last at {:.1} s of simulated time",
            last_formed_at.unwrap_or(report.sim_time_s)
        )
    } else if report.converged {
        format!(
            "formed the {n} frames in order {played} times; the time limit ended the run {}",
            match entries.last() {
                Some(e) if e.cut_short =>
                    format!("in frame {} of pass {}", e.frame + 1, e.pass + 1),
                _ => "between frames".to_string(),
            }
        )
    } else if let Some(why) = not_formed {
        why
    } else {
        match entries.iter().find(|e| !e.converged && !e.cut_short) {
            Some(e) => format!(
                "frame {} ({}) of pass {}: {}",
                e.frame + 1,
                e.drawing,
                e.pass + 1,
                report.outcome
            ),
            None => report.outcome.clone(),
        }
    };
    report.frames = entries;
    outcome.frames = shots;
    outcome.close_recording();
    Ok(outcome)
}
