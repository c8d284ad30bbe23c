//! Storyboard trials (`coordinator trials --storyboard`): sequences of
//! frames formed one after the other by one in-process swarm, with the
//! runtime's own code: [`super::simulate::run_epoch`] for every frame (the
//! physics, the agents' controllers, kept from frame to frame as every
//! agent keeps its own, and the supervisor's criterion), each frame
//! planned from where the robots stand by the storyboard's planner
//! ([`plan_transition`], continuity with the frame before), as
//! `coordinator run --sketch a.png --sketch b.png ...` does.
//!
//! Sequence `t` starts from the runtime's initial poses of seed `seed + t`
//! (so sequence 0 with seed S is the run with `--seed S`); every frame is
//! classified as a single trial is ([`classify`]). A frame that does not
//! meet the criterion ends its sequence, as it ends a run; the frames
//! after it count as not reached.

use super::batch::{BatchConfig, SketchCase};
use super::classify::{Outcome, classify};
use super::simulate::{SimError, controllers_for, initial_poses, run_epoch};
use crate::runtime::session::PlanFn;
use crate::runtime::storyboard::continuity::plan_transition;
use crate::runtime::storyboard::kept_in_shape;
use crate::stats::percentile_f64;
use planner::formation::{Formation, FormationParams};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use sim::physics::World;
use std::fmt::Write as _;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use swarm_msgs::{RobotSpec, Vec2};

/// Which sketches each sequence forms.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Sequences {
    /// Every sequence the same frames (indices into the cases), in order.
    Fixed(Vec<usize>),
    /// Sequence `t` draws this many frames from the cases at random
    /// (seeded by `seed + t`), no frame the same sketch as the one before.
    Random { frames: usize },
}

impl Sequences {
    /// The cases sequence `t` of seed `seed` forms, in order.
    pub fn frames_of(&self, t: usize, seed: u64, cases: usize) -> Vec<usize> {
        match self {
            Self::Fixed(f) => f.clone(),
            Self::Random { frames } => {
                let mut rng = ChaCha8Rng::seed_from_u64(seed.wrapping_add(t as u64));
                let mut out: Vec<usize> = Vec::with_capacity(*frames);
                for _ in 0..*frames {
                    let k = match out.last() {
                        Some(&prev) if cases > 1 => {
                            let k = rng.random_range(0..cases - 1);
                            if k >= prev { k + 1 } else { k }
                        }
                        _ => rng.random_range(0..cases.max(1)),
                    };
                    out.push(k);
                }
                out
            }
        }
    }
}

/// One frame of one sequence.
#[derive(Debug, Clone, Serialize)]
pub struct FrameRecord {
    pub frame: usize,
    pub sketch: String,
    /// None when the frame could not be planned (see `error`).
    pub outcome: Option<Outcome>,
    pub error: Option<String>,
    pub targets: usize,
    /// Simulated seconds from the frame's start until the criterion was
    /// first met for good.
    pub time_to_form_s: Option<f64>,
    pub rotation_deg: f64,
    /// Contacts during the frame.
    pub contacts: u64,
    /// Robots of the previous frame's shape in this one's too.
    pub kept_in_shape: usize,
    /// Sum over the robots of the shape of the straight distance from where
    /// each stood at the frame's start to where it ended, metres.
    pub moved_m: f64,
}

/// One sequence.
#[derive(Debug, Clone, Serialize)]
pub struct SequenceRecord {
    pub trial: usize,
    pub seed: u64,
    /// The frames reached, in order (a frame that did not form is the last).
    pub frames: Vec<FrameRecord>,
    /// How many frames the sequence has (more than `frames` if it stopped).
    pub length: usize,
    pub error: Option<String>,
}

/// Forms the frames `order` (indices into `cases`) one after the other
/// from the initial poses of `seed`, as a storyboard run plans them.
pub fn run_sequence(
    trial: usize,
    seed: u64,
    order: &[usize],
    cases: &[SketchCase],
    cfg: &BatchConfig,
    params: &FormationParams,
) -> SequenceRecord {
    run_sequence_planned(trial, seed, order, cases, cfg, params, plan_transition)
}

/// [`run_sequence`] with every frame planned by `plan` (to compare
/// planners).
pub fn run_sequence_planned(
    trial: usize,
    seed: u64,
    order: &[usize],
    cases: &[SketchCase],
    cfg: &BatchConfig,
    params: &FormationParams,
    plan: PlanFn,
) -> SequenceRecord {
    let mut record = SequenceRecord {
        trial,
        seed,
        frames: Vec::new(),
        length: order.len(),
        error: None,
    };
    let start = || -> Result<World, SimError> {
        let poses = initial_poses(cfg.robots, &params.arena, seed)?;
        Ok(World::new(params.arena, RobotSpec::default(), &poses)?)
    };
    let mut world = match start() {
        Ok(w) => w,
        Err(e) => {
            record.error = Some(e.to_string());
            return record;
        }
    };
    let mut controllers = None;
    let mut previous: Option<Formation> = None;
    for (k, &c) in order.iter().enumerate() {
        let case = &cases[c];
        let positions: Vec<Vec2> = world.robots().iter().map(|r| Vec2::new(r.x, r.y)).collect();
        let mut frame = FrameRecord {
            frame: k,
            sketch: case.name.clone(),
            outcome: None,
            error: None,
            targets: 0,
            time_to_form_s: None,
            rotation_deg: 0.0,
            contacts: 0,
            kept_in_shape: 0,
            moved_m: 0.0,
        };
        let formation = match plan(&case.targets, &positions, &[], params, previous.as_ref()) {
            Ok(f) => f,
            Err(e) => {
                frame.error = Some(e.to_string());
                record.frames.push(frame);
                break;
            }
        };
        frame.targets = formation.targets.len();
        frame.kept_in_shape = previous
            .as_ref()
            .map_or(0, |p| kept_in_shape(p, &formation));
        let controllers = controllers.get_or_insert_with(|| controllers_for(&world, &formation));
        let (t0, contacts0) = (world.time_s(), world.counters().contacts);
        let members = formation.robot_for_target.clone();
        let run = match run_epoch(
            &mut world,
            controllers,
            formation,
            k as u64 + 1,
            &cfg.sim,
            &mut |_| {},
        ) {
            Ok(r) => r,
            Err(e) => {
                frame.error = Some(e.to_string());
                record.frames.push(frame);
                break;
            }
        };
        let f = &run.formation;
        let verdict = classify(
            &f.targets,
            &run.final_positions,
            &f.edges,
            run.converged_at.is_some(),
            run.stuck,
        );
        frame.outcome = Some(verdict.outcome);
        frame.time_to_form_s = run.converged_at.map(|t| t - t0);
        frame.rotation_deg = verdict.alignment.map_or(0.0, |a| a.theta_deg());
        frame.contacts = run.contacts - contacts0;
        frame.moved_m = members
            .iter()
            .zip(&run.final_positions)
            .map(|(&r, p)| (p - positions[r]).norm())
            .sum();
        record.frames.push(frame);
        if run.converged_at.is_none() {
            break;
        }
        previous = Some(run.formation);
    }
    record
}

/// Runs `cfg.trials` sequences on `cfg.threads` threads with the runtime's
/// default law and graph (`cfg.base`); returns them in trial order.
/// `progress` is called after each finished sequence with the number done.
pub fn run_sequences(
    cases: &[SketchCase],
    sequences: &Sequences,
    cfg: &BatchConfig,
    progress: &(dyn Fn(usize) + Sync),
) -> Vec<SequenceRecord> {
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let results: Mutex<Vec<SequenceRecord>> = Mutex::new(Vec::with_capacity(cfg.trials));
    if !cases.is_empty() {
        std::thread::scope(|scope| {
            for _ in 0..cfg.threads.max(1) {
                scope.spawn(|| {
                    loop {
                        let t = next.fetch_add(1, Ordering::Relaxed);
                        if t >= cfg.trials {
                            break;
                        }
                        let seed = cfg.seed.wrapping_add(t as u64);
                        let order = sequences.frames_of(t, cfg.seed, cases.len());
                        let r = run_sequence(t, seed, &order, cases, cfg, &cfg.base);
                        results.lock().unwrap_or_else(|e| e.into_inner()).push(r);
                        progress(done.fetch_add(1, Ordering::Relaxed) + 1);
                    }
                });
            }
        });
    }
    let mut results = results.into_inner().unwrap_or_else(|e| e.into_inner());
    results.sort_by_key(|r| r.trial);
    results
}

/// The counts of one frame position over every sequence.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct FrameSummary {
    /// The frame's place in the sequence, from 0.
    pub frame: usize,
    pub correct: usize,
    pub mirrored: usize,
    pub wrong_shape: usize,
    pub timeout: usize,
    /// Could not be planned.
    pub errors: usize,
    /// An earlier frame did not form.
    pub not_reached: usize,
    /// Time to form over the correct ones, seconds.
    pub median_s: Option<f64>,
    pub p95_s: Option<f64>,
    pub contacts: u64,
    /// Mean over the frames reached of the robots kept in the shape.
    pub mean_kept_in_shape: f64,
}

/// The whole batch: per frame, and how many sequences formed every frame
/// correctly.
#[derive(Debug, Clone, Serialize)]
pub struct StoryboardSummary {
    pub sequences: usize,
    pub all_correct: usize,
    /// Frames mirrored, over every sequence and frame.
    pub mirrored: usize,
    pub contacts: u64,
    pub frames: Vec<FrameSummary>,
}

/// Counts the records frame by frame.
pub fn summarize(records: &[SequenceRecord]) -> StoryboardSummary {
    let length = records.iter().map(|r| r.length).max().unwrap_or(0);
    let frames: Vec<FrameSummary> = (0..length)
        .map(|k| {
            let reached: Vec<&FrameRecord> =
                records.iter().filter_map(|r| r.frames.get(k)).collect();
            let count = |o: Outcome| reached.iter().filter(|f| f.outcome == Some(o)).count();
            let mut times: Vec<f64> = reached
                .iter()
                .filter(|f| f.outcome == Some(Outcome::Correct))
                .filter_map(|f| f.time_to_form_s)
                .collect();
            let kept: usize = reached.iter().map(|f| f.kept_in_shape).sum();
            FrameSummary {
                frame: k,
                correct: count(Outcome::Correct),
                mirrored: count(Outcome::Mirrored),
                wrong_shape: count(Outcome::WrongShape),
                timeout: count(Outcome::Timeout),
                errors: reached.iter().filter(|f| f.outcome.is_none()).count(),
                not_reached: records
                    .iter()
                    .filter(|r| k < r.length && r.frames.len() <= k)
                    .count(),
                median_s: percentile_f64(&mut times, 50.0),
                p95_s: percentile_f64(&mut times, 95.0),
                contacts: reached.iter().map(|f| f.contacts).sum(),
                mean_kept_in_shape: kept as f64 / reached.len().max(1) as f64,
            }
        })
        .collect();
    StoryboardSummary {
        sequences: records.len(),
        all_correct: records
            .iter()
            .filter(|r| {
                r.frames.len() == r.length
                    && r.frames.iter().all(|f| f.outcome == Some(Outcome::Correct))
            })
            .count(),
        mirrored: frames.iter().map(|f| f.mirrored).sum(),
        contacts: frames.iter().map(|f| f.contacts).sum(),
        frames,
    }
}

/// The table and the lines `coordinator trials --storyboard` prints.
pub fn text(s: &StoryboardSummary) -> String {
    let opt = |v: Option<f64>| v.map_or_else(|| "-".to_string(), |x| format!("{x:.2}"));
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{:>5} {:>8} {:>8} {:>11} {:>8} {:>7} {:>11} {:>9} {:>7} {:>8} {:>6}",
        "frame",
        "correct",
        "mirrored",
        "wrong_shape",
        "timeout",
        "errors",
        "not_reached",
        "median_s",
        "p95_s",
        "contacts",
        "kept"
    );
    for f in &s.frames {
        let _ = writeln!(
            out,
            "{:>5} {:>8} {:>8} {:>11} {:>8} {:>7} {:>11} {:>9} {:>7} {:>8} {:>6.1}",
            f.frame + 1,
            f.correct,
            f.mirrored,
            f.wrong_shape,
            f.timeout,
            f.errors,
            f.not_reached,
            opt(f.median_s),
            opt(f.p95_s),
            f.contacts,
            f.mean_kept_in_shape
        );
    }
    for f in &s.frames {
        let _ = writeln!(
            out,
            "storyboard: frame={} T={} correct={} mirrored={} wrong_shape={} timeout={} not_reached={} median_s={} p95_s={} contacts={}",
            f.frame + 1,
            s.sequences,
            f.correct,
            f.mirrored,
            f.wrong_shape,
            f.timeout,
            f.not_reached + f.errors,
            opt(f.median_s),
            opt(f.p95_s),
            f.contacts
        );
    }
    let _ = writeln!(
        out,
        "storyboard: sequences={} every_frame_correct={} mirrored_frames={} contacts={}",
        s.sequences, s.all_correct, s.mirrored, s.contacts
    );
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The bundled sketches' targets for 20 robots, as `trials` loads them.
    fn bundled() -> Vec<SketchCase> {
        let files = super::super::sketches::sketch_files(None).unwrap();
        let params = planner::targets::TargetParams {
            max_targets: 20,
            ..planner::targets::TargetParams::default()
        };
        super::super::sketches::load_cases(&files, &params).unwrap()
    }

    #[test]
    fn continuity_keeps_more_of_the_shape_than_travel_alone_and_forms_as_well() {
        // 40 random three-frame storyboards of the bundled sketches, 20
        // robots, planned with continuity and with the planner's roles
        // alone from the same starts.
        let cases = bundled();
        let cfg = BatchConfig {
            trials: 40,
            robots: 20,
            seed: 1,
            base: FormationParams::default(),
            sim: super::super::simulate::SimConfig::default(),
            threads: 1,
            keep_positions: false,
        };
        let fresh: PlanFn =
            |t, p, s, params, _| planner::formation::plan_formation(t, p, s, params);
        let board = Sequences::Random { frames: 3 };
        let (mut kept, mut kept_fresh, mut moved, mut moved_fresh) = (0, 0, 0.0, 0.0);
        for t in 0..cfg.trials {
            let order = board.frames_of(t, cfg.seed, cases.len());
            let seed = cfg.seed + t as u64;
            let a = run_sequence(t, seed, &order, &cases, &cfg, &cfg.base);
            let b = run_sequence_planned(t, seed, &order, &cases, &cfg, &cfg.base, fresh);
            for r in [&a, &b] {
                assert_eq!(r.frames.len(), 3, "{r:?}");
                assert!(
                    r.frames.iter().all(|f| f.outcome == Some(Outcome::Correct)),
                    "{r:?}"
                );
            }
            kept += a.frames.iter().map(|f| f.kept_in_shape).sum::<usize>();
            kept_fresh += b.frames.iter().map(|f| f.kept_in_shape).sum::<usize>();
            moved += a.frames[1..].iter().map(|f| f.moved_m).sum::<f64>();
            moved_fresh += b.frames[1..].iter().map(|f| f.moved_m).sum::<f64>();
        }
        eprintln!(
            "kept in the shape: {kept} with continuity, {kept_fresh} by travel alone; \
             distance moved in frames 2-3: {moved:.1} m and {moved_fresh:.1} m"
        );
        assert!(kept > kept_fresh, "{kept} vs {kept_fresh}");
        // Where it costs little: at most 10 % more travel.
        assert!(moved <= 1.1 * moved_fresh, "{moved} vs {moved_fresh}");
    }

    #[test]
    fn random_sequences_never_repeat_a_frame_back_to_back_and_are_seeded() {
        let s = Sequences::Random { frames: 3 };
        for t in 0..200 {
            let f = s.frames_of(t, 1, 8);
            assert_eq!(f.len(), 3);
            assert!(f.iter().all(|&k| k < 8));
            assert!(f.windows(2).all(|w| w[0] != w[1]), "{f:?}");
            assert_eq!(f, s.frames_of(t, 1, 8), "the same seed, the same frames");
        }
        assert_ne!(
            (0..20).map(|t| s.frames_of(t, 1, 8)).collect::<Vec<_>>(),
            (0..20).map(|t| s.frames_of(t, 2, 8)).collect::<Vec<_>>()
        );
        assert_eq!(Sequences::Fixed(vec![2, 0]).frames_of(5, 1, 8), vec![2, 0]);
    }

    fn square(side: f64) -> SketchCase {
        let h = side / 2.0;
        SketchCase {
            name: format!("square{side}"),
            targets: vec![
                Vec2::new(-h, -h),
                Vec2::new(h, -h),
                Vec2::new(h, h),
                Vec2::new(-h, h),
            ],
        }
    }

    fn triangle() -> SketchCase {
        SketchCase {
            name: "triangle".into(),
            targets: vec![
                Vec2::new(-0.5, -0.35),
                Vec2::new(0.5, -0.35),
                Vec2::new(0.0, 0.5),
            ],
        }
    }

    #[test]
    fn a_sequence_forms_every_frame_in_order_from_where_the_last_left_off() {
        let cases = [square(0.8), triangle(), square(1.0)];
        let cfg = BatchConfig {
            trials: 1,
            robots: 6,
            seed: 3,
            base: FormationParams::default(),
            sim: super::super::simulate::SimConfig::default(),
            threads: 1,
            keep_positions: false,
        };
        let r = run_sequence(0, 3, &[0, 1, 2], &cases, &cfg, &cfg.base);
        assert_eq!(r.frames.len(), 3, "{r:?}");
        for (k, f) in r.frames.iter().enumerate() {
            assert_eq!(f.frame, k);
            assert_eq!(f.outcome, Some(Outcome::Correct), "frame {k}: {f:?}");
            assert_eq!(f.contacts, 0, "frame {k}");
        }
        assert_eq!(r.frames[1].sketch, "triangle");
        // Three of the square's four robots hold the triangle, and the
        // triangle's three all stay in the bigger square.
        assert_eq!(r.frames[1].kept_in_shape, 3);
        assert_eq!(r.frames[2].kept_in_shape, 3);
        let s = summarize(std::slice::from_ref(&r));
        assert_eq!(s.all_correct, 1);
        assert_eq!(s.frames.len(), 3);
        assert!(text(&s).contains("storyboard: frame=2 T=1 correct=1 mirrored=0"));
    }
}
