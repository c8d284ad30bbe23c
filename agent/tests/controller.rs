//! The whole `Controller` in closed loop on simulated unicycles (the
//! Robotarium's dynamics), its input checks, and that a step allocates
//! nothing.

mod common;

use agent::controller::{Controller, ControllerParams, InputError};
use common::{DT, TOL, dist, signed_area, worst_edge_error};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use swarm_msgs::RobotSpec;
use swarm_msgs::limits::MAX_NEIGHBOURS;
use swarm_msgs::{Assignment, Law, Neighbour, Pose, Proximity, ProximityReading, Role};

/// Counts this thread's heap allocations, to check that a step allocates
/// nothing.
struct CountingAllocator;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

// SAFETY: forwards to the system allocator; the counter is a const-initialised
// thread-local Cell, which never allocates.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|a| a.set(a.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

fn assignment(robot: u32, role: Role, law: Law, target: [f64; 2]) -> Assignment {
    let mut a = Assignment::idle(robot);
    a.epoch = 1;
    a.role = role as u32;
    a.law = law as u32;
    a.gain = 10.0;
    a.displacement_gain = 1.0;
    a.max_speed = 0.15;
    a.target = target;
    a
}

/// Assignments for a complete graph over `targets`.
fn formation(targets: &[[f64; 2]], law: Law) -> Vec<Assignment> {
    (0..targets.len())
        .map(|i| {
            let mut a = assignment(i as u32, Role::Formation, law, targets[i]);
            let mut count = 0;
            for (j, t) in targets.iter().enumerate() {
                if j != i {
                    a.neighbours[count] = Neighbour {
                        robot: j as u32,
                        _reserved: 0,
                        desired_distance: dist(targets[i], *t),
                        offset: [targets[i][0] - t[0], targets[i][1] - t[1]],
                    };
                    count += 1;
                }
            }
            assert!(count <= MAX_NEIGHBOURS);
            a.neighbour_count = count as u32;
            a
        })
        .collect()
}

fn pose(robot: u32, x: f64, y: f64, theta: f64) -> Pose {
    Pose {
        robot,
        x,
        y,
        theta,
        ..Pose::default()
    }
}

/// The simulator's side, as the Robotarium: each wheel clipped on its own,
/// then Euler unicycle. Returns whether a wheel had to be clipped.
fn drive(p: &mut Pose, v: f64, w: f64, robot: &RobotSpec) -> bool {
    let (right, left) = robot.wheel_speeds(v, w);
    let (cr, cl) = (
        right.clamp(-robot.max_wheel_speed, robot.max_wheel_speed),
        left.clamp(-robot.max_wheel_speed, robot.max_wheel_speed),
    );
    let v = robot.wheel_radius * (cr + cl) / 2.0;
    let w = robot.wheel_radius * (cr - cl) / robot.base_length;
    p.x += DT * v * p.theta.cos();
    p.y += DT * v * p.theta.sin();
    p.theta = (p.theta + DT * w + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
        - std::f64::consts::PI;
    p.v = v;
    p.w = w;
    cr != right || cl != left
}

fn proximity_of(i: usize, poses: &[Pose]) -> Proximity {
    let mut prox = Proximity {
        robot: i as u32,
        ..Proximity::default()
    };
    for (j, q) in poses.iter().enumerate() {
        if j != i && (prox.count as usize) < prox.readings.len() {
            prox.readings[prox.count as usize] = ProximityReading {
                dx: q.x - poses[i].x,
                dy: q.y - poses[i].y,
            };
            prox.count += 1;
        }
    }
    prox
}

/// Runs every robot's controller and the simulator for `steps` steps.
/// Returns (final poses, closest centre distance seen, wheel clips).
fn simulate_unicycles(
    assignments: &[Assignment],
    start: &[Pose],
    steps: usize,
) -> (Vec<Pose>, f64, usize, Vec<Controller>) {
    let params = ControllerParams::default();
    let mut controllers: Vec<Controller> =
        (0..start.len()).map(|_| Controller::new(params)).collect();
    let mut poses = start.to_vec();
    let (mut closest, mut clips) = (f64::INFINITY, 0);
    for _ in 0..steps {
        let commands: Vec<(f64, f64)> = (0..poses.len())
            .map(|i| {
                let a = &assignments[i];
                let nb: Vec<Option<Pose>> = a
                    .neighbours()
                    .iter()
                    .map(|n| Some(poses[n.robot as usize]))
                    .collect();
                controllers[i].command(a, &poses[i], &nb, &proximity_of(i, &poses))
            })
            .collect();
        for (p, &(v, w)) in poses.iter_mut().zip(&commands) {
            assert!(v.is_finite() && w.is_finite());
            clips += drive(p, v, w, &params.robot) as usize;
        }
        for i in 0..poses.len() {
            for j in i + 1..poses.len() {
                closest = closest.min(dist([poses[i].x, poses[i].y], [poses[j].x, poses[j].y]));
            }
        }
    }
    (poses, closest, clips, controllers)
}

fn centres(p: &[Pose]) -> Vec<[f64; 2]> {
    p.iter().map(|q| [q.x, q.y]).collect()
}

#[test]
fn controller_brings_three_unicycles_to_the_triangle_without_clipping() {
    let targets = [[0.0, 0.0], [0.7, 0.0], [0.6, 0.489_897_949]];
    let start = [
        pose(0, -0.6, -0.5, 0.0),
        pose(1, 0.9, 0.3, 2.5),
        pose(2, 0.0, 0.6, -1.2),
    ];
    for law in [Law::Paper, Law::Guarded] {
        let (end, closest, clips, ctrls) =
            simulate_unicycles(&formation(&targets, law), &start, 3600);
        let err = worst_edge_error(&centres(&end), &targets);
        assert!(err <= TOL, "{law:?}: worst edge error {err} m after 120 s");
        assert_eq!(clips, 0, "{law:?}: the sim had to clip a wheel");
        assert!(closest > 0.17, "{law:?}: robots came within {closest} m");
        assert!(ctrls.iter().all(|c| c.rejected_inputs() == 0));
    }
}

#[test]
fn guarded_controller_corrects_the_mirror_start_on_unicycles() {
    let start = [
        pose(0, 0.0, 0.0, 0.0),
        pose(1, 1.0, 0.0, 0.0),
        pose(2, 0.5, 0.1, 0.0),
    ];
    let targets = [[0.0, 0.0], [1.0, 0.0], [0.5, -0.1]];
    let (end, _, _, _) = simulate_unicycles(&formation(&targets, Law::Guarded), &start, 3600);
    let c = centres(&end);
    assert!(signed_area(&c) < 0.0, "{c:?}");
    assert!(worst_edge_error(&c, &targets) <= TOL);
}

#[test]
fn parking_robot_reaches_its_spot_and_idle_robot_holds_still() {
    let a = [
        assignment(0, Role::Park, Law::Paper, [1.2, -0.7]),
        assignment(1, Role::Idle, Law::Paper, [0.0, 0.0]),
    ];
    // The idle robot stands 0.12 m beside the straight path, so the barrier
    // bends the path around it. (Dead ahead, a barrier certificate leaves
    // almost no sideways velocity and the robot creeps round it for ~30 s:
    // the known deadlock of these filters.)
    let start = [pose(0, -0.5, 0.3, 1.0), pose(1, 0.41, -0.1, 0.3)];
    let (end, closest, clips, _) = simulate_unicycles(&a, &start, 1200);
    assert!(
        dist([end[0].x, end[0].y], [1.2, -0.7]) < 0.01,
        "{:?}",
        end[0]
    );
    assert_eq!(
        (end[1].x, end[1].y, end[1].v, end[1].w),
        (0.41, -0.1, 0.0, 0.0)
    );
    assert!(closest > 0.17 && closest < 0.3, "{closest}");
    assert_eq!(clips, 0);
}

#[test]
fn bad_inputs_give_zero_and_are_counted() {
    let targets = [[0.0, 0.0], [0.5, 0.0]];
    let a = formation(&targets, Law::Paper)[0];
    let own = pose(0, -0.3, 0.0, 0.0);
    let nb = [Some(pose(1, 0.6, 0.0, 0.0))];
    let prox = Proximity::default();
    let mut c = Controller::new(ControllerParams::default());
    assert_ne!(c.command(&a, &own, &nb, &prox), (0.0, 0.0));
    assert_eq!(c.rejected_inputs(), 0);

    let nan = f64::NAN;
    let cases: Vec<(Assignment, Pose, [Option<Pose>; 1], Proximity)> = vec![
        (a, pose(0, nan, 0.0, 0.0), nb, prox),
        (a, pose(0, 0.0, 0.0, f64::INFINITY), nb, prox),
        (a, own, [Some(pose(1, 0.6, nan, 0.0))], prox),
        (a, own, [Some(pose(7, 0.6, 0.0, 0.0))], prox),
        (a, pose(3, -0.3, 0.0, 0.0), nb, prox),
        (Assignment { gain: nan, ..a }, own, nb, prox),
        (Assignment { role: 9, ..a }, own, nb, prox),
        (
            a,
            own,
            nb,
            Proximity {
                count: 1,
                readings: [ProximityReading { dx: nan, dy: 0.0 }; 8],
                ..prox
            },
        ),
    ];
    for (i, (a, own, nb, prox)) in cases.iter().enumerate() {
        assert_eq!(c.command(a, own, nb, prox), (0.0, 0.0), "case {i}");
        assert_eq!(c.rejected_inputs(), i as u64 + 1, "case {i}");
    }
    assert!(matches!(c.last_rejection(), Some(InputError::Proximity)));

    let bad = Controller::new(ControllerParams::for_arena(swarm_msgs::Arena {
        x_min: nan,
        ..swarm_msgs::Arena::default()
    }));
    assert!(bad.params_error().is_some());
    let mut bad = bad;
    assert_eq!(bad.command(&a, &own, &nb, &prox), (0.0, 0.0));
    assert_eq!(bad.rejected_inputs(), 1);
}

#[test]
fn missing_neighbours_are_skipped_and_output_is_deterministic() {
    let targets = [[0.0, 0.0], [0.5, 0.0], [0.25, 0.4]];
    let a = formation(&targets, Law::Guarded)[0];
    let own = pose(0, -0.3, 0.1, 0.4);
    let mut c = Controller::new(ControllerParams::default());
    // No neighbour pose at all: nothing to act on.
    assert_eq!(
        c.command(&a, &own, &[None, None], &Proximity::default()),
        (0.0, 0.0)
    );
    assert_eq!(c.command(&a, &own, &[], &Proximity::default()), (0.0, 0.0));
    // One of two: acts on it alone, the same way every time.
    let one = [None, Some(pose(2, 0.5, 0.6, 0.0))];
    let first = c.command(&a, &own, &one, &Proximity::default());
    assert_ne!(first, (0.0, 0.0));
    let again = c.command(&a, &own, &one, &Proximity::default());
    assert_eq!(first.0.to_bits(), again.0.to_bits());
    assert_eq!(first.1.to_bits(), again.1.to_bits());
    assert_eq!(c.rejected_inputs(), 0);
}

#[test]
fn commands_never_exceed_the_wheel_limits() {
    let robot = RobotSpec::default();
    let targets = [[0.0, 0.0], [0.5, 0.0]];
    let mut a = formation(&targets, Law::Paper)[0];
    a.gain = 1000.0;
    a.max_speed = 5.0;
    let mut c = Controller::new(ControllerParams::default());
    for k in 0..200 {
        let th = -3.1 + 0.031 * k as f64;
        let own = pose(0, -0.5 + 0.004 * k as f64, 0.2, th);
        let nb = [Some(pose(1, 0.8, -0.3, 0.0))];
        let (v, w) = c.command(&a, &own, &nb, &Proximity::default());
        let (r, l) = robot.wheel_speeds(v, w);
        assert!(r.abs() <= robot.max_wheel_speed + 1e-9, "{k}: {r}");
        assert!(l.abs() <= robot.max_wheel_speed + 1e-9, "{k}: {l}");
        assert!(v.abs() > 0.0 || w.abs() > 0.0);
    }
}

/// A robot with 8 neighbours and 8 robots in sensing range, the barrier
/// active: the busiest step there is.
fn busy_step() -> (Assignment, Pose, Vec<Option<Pose>>, Proximity) {
    let mut targets = vec![[0.0, 0.0]];
    let mut prox = Proximity::default();
    for k in 0..8 {
        let a = k as f64 * std::f64::consts::TAU / 8.0;
        targets.push([0.4 * a.cos(), 0.4 * a.sin()]);
        prox.readings[k] = ProximityReading {
            dx: (0.22 + 0.02 * k as f64) * a.cos(),
            dy: (0.22 + 0.02 * k as f64) * a.sin(),
        };
    }
    prox.count = 8;
    let a = formation(&targets, Law::Guarded)[0];
    let nb = (0..8)
        .map(|k| {
            let r = prox.readings[k];
            Some(pose(k as u32 + 1, 0.1 + r.dx, 0.05 + r.dy, 0.0))
        })
        .collect();
    (a, pose(0, 0.1, 0.05, 0.7), nb, prox)
}

#[test]
fn a_step_allocates_nothing() {
    let (a, own, nb, prox) = busy_step();
    let mut c = Controller::new(ControllerParams::default());
    let before = ALLOCATIONS.with(|n| n.get());
    let mut sum = 0.0;
    for _ in 0..100 {
        let (v, w) = c.command(&a, &own, &nb, &prox);
        sum += v + w;
    }
    let after = ALLOCATIONS.with(|n| n.get());
    assert_eq!(after - before, 0, "a step allocated");
    assert!(sum.is_finite() && sum != 0.0);
    let step = c.try_command(&a, &own, &nb, &prox).unwrap();
    assert_eq!(step.barrier, Some(agent::barrier::Status::Modified));
}

/// The answer the agent sends asks for its assignment's neighbours' poses,
/// in the assignment's order, and no others (the sim serves whatever a
/// command names: this is what keeps an agent to its neighbours); an idle
/// robot asks for none. Answering allocates nothing either.
#[test]
fn an_answer_asks_for_exactly_the_assignments_neighbours() {
    let (a, own, nb, prox) = busy_step();
    let mut c = Controller::new(ControllerParams::default());
    let before = ALLOCATIONS.with(|n| n.get());
    let cmd = c.answer(&a, &own, &nb, &prox);
    assert_eq!(
        ALLOCATIONS.with(|n| n.get()) - before,
        0,
        "answering allocated"
    );
    let want: Vec<u32> = a.neighbours().iter().map(|n| n.robot).collect();
    assert_eq!(want, (1..=8).collect::<Vec<u32>>());
    assert_eq!(cmd.neighbours(), want.as_slice());
    assert_eq!(cmd.neighbour_count, 8);
    assert!(cmd.neighbours[8..].iter().all(|&r| r == 0));
    assert_eq!((cmd.robot, cmd.step, cmd.epoch), (0, own.step, a.epoch));
    let idle = Assignment::idle(0);
    let cmd = c.answer(&idle, &own, &[], &prox);
    assert!(cmd.neighbours().is_empty(), "{cmd:?}");
    assert_eq!((cmd.v, cmd.w), (0.0, 0.0));
}

/// Not a test: prints the cost of the busiest step. Run with
/// `cargo test -p agent --test controller -- --ignored --nocapture step_cost`.
#[test]
#[ignore]
fn step_cost() {
    let (a, own, nb, prox) = busy_step();
    let mut c = Controller::new(ControllerParams::default());
    let n = 200_000;
    let t = std::time::Instant::now();
    let mut sum = 0.0;
    for k in 0..n {
        let mut own = own;
        own.theta += 1e-9 * k as f64;
        let (v, w) = c.command(std::hint::black_box(&a), &own, &nb, &prox);
        sum += v + w;
    }
    let per = t.elapsed().as_nanos() as f64 / n as f64;
    println!("busiest step: {per:.0} ns per command ({sum:.3})");
}
