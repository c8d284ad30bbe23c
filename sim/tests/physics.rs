//! The physics library's behaviour: motion, limits, timeout, contacts, walls,
//! determinism and allocation-free stepping. Proximity and initial poses
//! are tested in `proximity.rs` and `initial_poses.rs`.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sim::initial::random_poses;
use sim::physics::{CommandOutcome, RejectReason, World, WorldError};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::f64::consts::PI;
use swarm_msgs::{Arena, RobotSpec};

// ---- allocation counting (per thread, so parallel tests do not interfere)

struct CountingAlloc;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

fn count_allocation() {
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

unsafe impl GlobalAlloc for CountingAlloc {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count_allocation();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count_allocation();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc;

fn allocations() -> u64 {
    ALLOCATIONS.with(|c| c.get())
}

// ---- helpers

fn world(poses: &[[f64; 3]]) -> World {
    World::new(Arena::default(), RobotSpec::default(), poses).unwrap()
}

fn dist2(w: &World, i: usize, j: usize) -> f64 {
    let (a, b) = (w.robots()[i], w.robots()[j]);
    (a.x - b.x).powi(2) + (a.y - b.y).powi(2)
}

/// Asserts the physical invariants: finite, inside the walls, no overlap.
fn assert_valid(w: &World) {
    let p = w.params();
    let d2 = p.diameter * p.diameter;
    for (i, r) in w.robots().iter().enumerate() {
        assert!(r.x.is_finite() && r.y.is_finite() && r.theta.is_finite());
        assert!(
            r.theta > -PI && r.theta <= PI,
            "theta {} not wrapped",
            r.theta
        );
        assert!(
            w.arena().contains_disc(r.x, r.y, p.radius()),
            "robot {i} at ({}, {}) left the arena",
            r.x,
            r.y
        );
    }
    for i in 0..w.len() {
        for j in i + 1..w.len() {
            assert!(
                dist2(w, i, j) >= d2,
                "robots {i} and {j} overlap at step {}",
                w.step_count()
            );
        }
    }
}

/// Sends a per-robot random command: mostly drive, sometimes turn hard.
fn random_commands(w: &mut World, rng: &mut ChaCha8Rng) {
    for k in 0..w.len() {
        let v = rng.random_range(-0.1..0.3);
        let om = rng.random_range(-5.0..5.0);
        w.set_command(k, v, om);
    }
}

// ---- motion and limits

#[test]
fn straight_at_full_speed_for_one_second_moves_point_two_metres() {
    let mut w = world(&[[-1.0, 0.0, 0.0]]);
    let steps = (1.0 / w.params().dt).round() as usize; // 30 steps = 0.99 s
    for _ in 0..steps {
        assert_eq!(w.set_command(0, 0.2, 0.0), CommandOutcome::Accepted);
        w.step();
    }
    let r = w.robots()[0];
    let travelled = r.x + 1.0;
    assert!((travelled - 0.2 * w.time_s()).abs() < 1e-12);
    assert!((travelled - 0.2).abs() <= 0.2 * w.params().dt + 1e-12);
    assert_eq!((r.y, r.theta, r.v), (0.0, 0.0, 0.2));
    assert!((w.time_s() - 0.99).abs() < 1e-12);
}

#[test]
fn a_world_started_at_a_later_step_keeps_the_clock_and_the_command_timeout() {
    let mut w = world(&[[-1.0, 0.0, 0.0]]);
    w.start_at_step(300);
    assert_eq!(w.step_count(), 300);
    assert!((w.time_s() - 300.0 * w.params().dt).abs() < 1e-12);
    // A command given now drives the next steps as at a start.
    assert_eq!(w.set_command(0, 0.2, 0.0), CommandOutcome::Accepted);
    w.step();
    assert_eq!(w.step_count(), 301);
    assert!(w.robots()[0].x > -1.0, "the command drove step 300");
}

#[test]
fn turning_follows_the_arc_within_euler_error() {
    let mut w = world(&[[0.0, 0.0, 0.0]]);
    for _ in 0..30 {
        w.set_command(0, 0.1, 0.5);
        w.step();
    }
    let t = w.time_s();
    let (v, om) = (0.1, 0.5);
    let (x, y) = ((v / om) * (om * t).sin(), (v / om) * (1.0 - (om * t).cos()));
    let r = w.robots()[0];
    assert!(
        (r.x - x).abs() < 2e-3 && (r.y - y).abs() < 2e-3,
        "{r:?} vs ({x}, {y})"
    );
    assert!((r.theta - om * t).abs() < 1e-12);
}

#[test]
fn commands_are_clamped_like_the_robotarium() {
    let p = RobotSpec::default();
    let mut w = world(&[[0.0, 0.0, 0.0]]);
    match w.set_command(0, 1.0, 0.0) {
        CommandOutcome::Clamped { v, w } => {
            assert!((v - 0.2).abs() < 1e-12 && w == 0.0)
        }
        other => panic!("expected clamped, got {other:?}"),
    }
    match w.set_command(0, 0.0, 100.0) {
        CommandOutcome::Clamped { v, w } => {
            assert!(v.abs() < 1e-12);
            assert!((w - 3.6364).abs() < 1e-3, "w = {w}");
        }
        other => panic!("expected clamped, got {other:?}"),
    }
    // Forward and turning: the outer wheel saturates (formula by hand).
    let (v0, w0) = (0.15, 3.0);
    let (r, l, max) = (p.wheel_radius, p.base_length, p.max_wheel_speed);
    let wl = ((v0 - l * w0 / 2.0) / r).clamp(-max, max);
    let wr = ((v0 + l * w0 / 2.0) / r).clamp(-max, max);
    let expected = (r * (wl + wr) / 2.0, r * (wr - wl) / l);
    match w.set_command(0, v0, w0) {
        CommandOutcome::Clamped { v, w } => {
            assert!((v - expected.0).abs() < 1e-12 && (w - expected.1).abs() < 1e-12)
        }
        other => panic!("expected clamped, got {other:?}"),
    }
    assert_eq!(w.counters().clamped_commands, 3);
    w.step();
    let applied = w.robots()[0];
    assert!((applied.v - expected.0).abs() < 1e-12 && (applied.w - expected.1).abs() < 1e-12);
}

#[test]
fn non_finite_commands_are_rejected_counted_and_never_integrated() {
    let mut w = world(&[[0.0, 0.0, 0.0]]);
    assert_eq!(w.set_command(0, 0.1, 0.0), CommandOutcome::Accepted);
    for (v, om) in [
        (f64::NAN, 0.0),
        (0.0, f64::INFINITY),
        (f64::NEG_INFINITY, f64::NAN),
    ] {
        assert!(matches!(
            w.set_command(0, v, om),
            CommandOutcome::Rejected {
                reason: RejectReason::NonFinite { .. }
            }
        ));
        w.step();
        let r = w.robots()[0];
        assert!(r.x.is_finite() && r.y.is_finite() && r.theta.is_finite());
        assert_eq!((r.v, r.w), (0.1, 0.0), "the last good command stays");
    }
    assert!(matches!(
        w.set_command(7, 0.1, 0.0),
        CommandOutcome::Rejected {
            reason: RejectReason::UnknownRobot {
                robot: 7,
                robots: 1
            }
        }
    ));
    assert_eq!(w.counters().rejected_commands, 4);
    assert_eq!(w.counters().clamped_commands, 0);
}

#[test]
fn a_robot_halts_when_its_commands_stop() {
    let mut w = world(&[[0.0, 0.0, 0.0]]);
    assert_eq!(w.command_timeout_steps(), 15);
    w.set_command(0, 0.1, 0.2);
    for _ in 0..15 {
        w.step();
        assert!(!w.robots()[0].halted);
        assert_eq!(w.robots()[0].v, 0.1);
    }
    let before = w.robots()[0];
    w.step();
    let after = w.robots()[0];
    assert!(after.halted && after.v == 0.0 && after.w == 0.0);
    assert_eq!(
        (after.x, after.y, after.theta),
        (before.x, before.y, before.theta)
    );
    assert_eq!(w.counters().halted, 1);
    assert_eq!(w.pose(0).unwrap().flags, swarm_msgs::Pose::FLAG_HALTED);
    w.set_command(0, 0.1, 0.0);
    w.step();
    assert!(!w.robots()[0].halted);
    assert_eq!(w.counters().halted, 0);
    assert!(matches!(
        w.set_command_timeout_steps(0),
        Err(WorldError::ZeroTimeout)
    ));
}

// ---- contacts and walls

#[test]
fn head_on_robots_never_overlap_and_each_touch_counts_once() {
    let mut w = world(&[[-0.5, 0.0, 0.0], [0.5, 0.0, PI]]);
    let d2 = w.params().diameter.powi(2);
    let mut min_d2 = f64::INFINITY;
    for _ in 0..200 {
        w.set_command(0, 0.2, 0.0);
        w.set_command(1, 0.2, 0.0);
        w.step();
        min_d2 = min_d2.min(dist2(&w, 0, 1));
        assert!(dist2(&w, 0, 1) >= d2);
    }
    // Pressed together: within 1 mm of touching.
    let d = w.params().diameter;
    assert!(min_d2.sqrt() < d + 1e-3, "they should be pressed together");
    assert_eq!(w.counters().contacts, 1);
    assert_eq!(w.touching_pairs(), &[(0, 1)]);
    // Back off until apart, then meet again: a second contact.
    for _ in 0..60 {
        w.set_command(0, -0.2, 0.0);
        w.set_command(1, -0.2, 0.0);
        w.step();
    }
    assert!(w.touching_pairs().is_empty());
    assert_eq!(w.counters().contacts, 1);
    for _ in 0..100 {
        w.set_command(0, 0.2, 0.0);
        w.set_command(1, 0.2, 0.0);
        w.step();
        assert!(dist2(&w, 0, 1) >= d2);
    }
    assert_eq!(w.counters().contacts, 2);
}

#[test]
fn walls_keep_every_robot_inside() {
    // One robot heading at each wall and each corner.
    let poses: Vec<[f64; 3]> = (0..8)
        .map(|k| {
            let a = k as f64 * PI / 4.0;
            [0.6 * a.cos(), 0.6 * a.sin(), a]
        })
        .collect();
    let mut w = world(&poses);
    for _ in 0..400 {
        for k in 0..w.len() {
            w.set_command(k, 0.2, 0.0);
        }
        w.step();
        assert_valid(&w);
    }
    let p = *w.params();
    let a = *w.arena();
    // The one driving east ends pressed against the east wall.
    assert!((w.robots()[0].x - (a.x_max - p.radius())).abs() < 1e-12);
}

#[test]
fn a_crowd_pushed_into_a_corner_stays_valid() {
    let arena = Arena::default();
    let poses = random_poses(60, &arena, 0.2, 3).unwrap();
    let mut w = World::new(arena, RobotSpec::default(), &poses).unwrap();
    for _ in 0..900 {
        for k in 0..w.len() {
            // Point at the south-west corner and drive.
            let r = w.robots()[k];
            let heading = (-1.0 - r.y).atan2(-1.6 - r.x);
            let err = (heading - r.theta).sin();
            w.set_command(k, 0.2, 4.0 * err);
        }
        w.step();
        assert_valid(&w);
    }
    assert!(w.counters().contacts > 0);
}

#[test]
fn random_swarm_keeps_the_invariants() {
    let arena = Arena::centered(4.0, 3.0).unwrap();
    let poses = random_poses(150, &arena, 0.2, 11).unwrap();
    let mut w = World::new(arena, RobotSpec::default(), &poses).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for _ in 0..400 {
        random_commands(&mut w, &mut rng);
        w.step();
        assert_valid(&w);
    }
    assert!(w.counters().contacts > 0);
    // Every touching pair really is within the contact distance.
    let c2 = w.params().contact_distance.powi(2);
    for &(i, j) in w.touching_pairs() {
        assert!(i < j && dist2(&w, i as usize, j as usize) <= c2);
    }
}

// ---- determinism and allocation

#[test]
fn identical_runs_are_bit_identical() {
    let run = || {
        let arena = Arena::centered(5.0, 4.0).unwrap();
        let poses = random_poses(300, &arena, 0.2, 99).unwrap();
        let mut w = World::new(arena, RobotSpec::default(), &poses).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(1234);
        for _ in 0..300 {
            random_commands(&mut w, &mut rng);
            w.step();
        }
        let bits: Vec<[u64; 5]> = w
            .robots()
            .iter()
            .map(|r| {
                [
                    r.x.to_bits(),
                    r.y.to_bits(),
                    r.theta.to_bits(),
                    r.v.to_bits(),
                    r.w.to_bits(),
                ]
            })
            .collect();
        (bits, w.counters(), w.touching_pairs().to_vec())
    };
    let a = run();
    assert!(a.1.contacts > 0);
    assert_eq!(a, run());
}

#[test]
fn stepping_allocates_nothing_after_warm_up() {
    let arena = Arena::centered(6.0, 4.0).unwrap();
    let poses = random_poses(400, &arena, 0.2, 4).unwrap();
    let mut w = World::new(arena, RobotSpec::default(), &poses).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let mut prox = Vec::new();
    let mut commands: Vec<(f64, f64)> = vec![(0.0, 0.0); w.len()];
    for _ in 0..50 {
        random_commands(&mut w, &mut rng);
        w.step();
        w.proximity_all(0.5, &mut prox).unwrap();
    }
    let probe = allocations();
    let v = std::hint::black_box(vec![1u8; 64]);
    assert!(allocations() > probe, "the allocation counter counts");
    drop(v);
    let before = allocations();
    for _ in 0..200 {
        for c in commands.iter_mut() {
            *c = (rng.random_range(-0.1..0.3), rng.random_range(-5.0..5.0));
        }
        for (k, &(v, om)) in commands.iter().enumerate() {
            w.set_command(k, v, om);
        }
        w.step();
        w.proximity_all(0.5, &mut prox).unwrap();
    }
    assert_eq!(allocations() - before, 0, "a step allocated");
}
