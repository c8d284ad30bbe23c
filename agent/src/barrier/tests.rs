use super::*;
use crate::law::go_to;
use proptest::prelude::*;

const DT: f64 = 0.033;

fn rows_hold(c: &Constraints, u: [f64; 2], s: f64) -> bool {
    c.violation(u) <= 1e-9 && u[0].hypot(u[1]) <= s + 1e-9
}

#[test]
fn a_safe_nominal_is_returned_unchanged() {
    let p = BarrierParams::default();
    let arena = Arena::default();
    // Another robot 0.6 m to the right; moving left, away from it.
    let f = filter([-0.1, 0.05], &p, &arena, [0.0, 0.0], [[0.6, 0.0]], 0.2);
    assert_eq!(f.status, Status::Nominal);
    assert_eq!(f.u, [-0.1, 0.05]);
    // Far from everything, even towards the other robot.
    let f = filter([0.1, 0.0], &p, &arena, [0.0, 0.0], [[1.0, 0.0]], 0.2);
    assert_eq!((f.status, f.u), (Status::Nominal, [0.1, 0.0]));
}

#[test]
fn too_fast_a_nominal_is_scaled_onto_the_speed_limit() {
    let f = filter(
        [0.3, 0.4],
        &BarrierParams::default(),
        &Arena::default(),
        [0.0, 0.0],
        [],
        0.2,
    );
    assert_eq!(f.status, Status::Modified);
    assert!((f.u[0] - 0.12).abs() < 1e-12 && (f.u[1] - 0.16).abs() < 1e-12);
}

#[test]
fn head_on_approach_is_slowed_and_sideways_motion_is_kept() {
    let p = BarrierParams::default();
    let c = Constraints::for_robot(&p, &Arena::default(), [0.0, 0.0], [[0.25, 0.0]]);
    let bound = c.rows()[4].bound;
    let h: f64 = 0.25 * 0.25 - 0.17 * 0.17;
    assert!((bound - 100.0 * h.powi(3) / (4.0 * 0.25)).abs() < 1e-15);
    let f = solve([0.1, 0.05], &c, 0.2);
    assert_eq!(f.status, Status::Modified);
    assert!((f.u[0] - bound).abs() < 1e-12, "{:?}", f.u);
    assert!((f.u[1] - 0.05).abs() < 1e-12, "{:?}", f.u);
}

#[test]
fn a_robot_inside_the_disc_is_sent_away() {
    let p = BarrierParams::default();
    let f = filter(
        [0.0, 0.0],
        &p,
        &Arena::default(),
        [0.0, 0.0],
        [[0.1, 0.0]],
        0.2,
    );
    assert_eq!(f.status, Status::Modified);
    assert!(f.u[0] < 0.0, "{:?}", f.u);
}

#[test]
fn boxed_in_gives_a_finite_best_effort() {
    let p = BarrierParams::default();
    let f = filter(
        [0.1, 0.0],
        &p,
        &Arena::default(),
        [0.0, 0.0],
        [[0.1, 0.0], [-0.1, 0.0]],
        0.2,
    );
    assert_eq!(f.status, Status::Infeasible);
    assert!(f.u[0].abs() < 1e-12, "{:?}", f.u);
    assert!(f.u[1].is_finite());
}

#[test]
fn nan_in_gives_a_finite_velocity_out() {
    let p = BarrierParams::default();
    let arena = Arena::default();
    let f = filter([f64::NAN, 0.0], &p, &arena, [0.0, 0.0], [[0.3, 0.0]], 0.2);
    assert_eq!(f.u, [0.0, 0.0]);
    let f = filter([0.1, 0.0], &p, &arena, [0.0, 0.0], [[f64::NAN, 0.0]], 0.2);
    assert!(f.u.iter().all(|v| v.is_finite()));
    let f = filter([0.1, 0.0], &p, &arena, [0.0, 0.0], [], f64::NAN);
    assert_eq!(f.u, [0.0, 0.0]);
}

#[test]
fn a_full_set_keeps_the_tightest_rows() {
    let mut c = Constraints::default();
    for k in 0..MAX_ROWS {
        c.push(HalfPlane {
            normal: [1.0, 0.0],
            bound: 1.0 + k as f64,
        });
    }
    c.push(HalfPlane {
        normal: [0.0, 1.0],
        bound: 0.5,
    });
    c.push(HalfPlane {
        normal: [0.0, 1.0],
        bound: 99.0,
    });
    assert_eq!(c.rows().len(), MAX_ROWS);
    assert!(c.rows().iter().any(|r| r.bound == 0.5));
    assert!(
        !c.rows()
            .iter()
            .any(|r| r.bound == MAX_ROWS as f64 || r.bound == 99.0)
    );
}

#[test]
fn clamp_along_certifies_a_heading() {
    let p = BarrierParams::default();
    let c = Constraints::for_robot(&p, &Arena::default(), [0.0, 0.0], [[0.25, 0.0]]);
    let bound = c.rows()[4].bound;
    assert!((c.clamp_along([1.0, 0.0], 0.2) - bound).abs() < 1e-15);
    assert_eq!(c.clamp_along([-1.0, 0.0], 0.2), 0.2);
    assert_eq!(c.clamp_along([0.0, 1.0], 0.2), 0.2);
    // Backwards towards it is limited too.
    assert!((c.clamp_along([-1.0, 0.0], -0.2) + bound).abs() < 1e-15);
}

#[test]
fn a_robot_driven_at_a_stationary_one_keeps_out_of_the_safety_disc() {
    let p = BarrierParams::default();
    let arena = Arena::default();
    let obstacle = [0.0, 0.0];
    for start in [[-0.8, 0.0], [-0.8, 0.02], [0.3, 0.7], [0.18, 0.0]] {
        let mut x = start;
        let mut closest = f64::INFINITY;
        for _ in 0..1500 {
            let u = go_to(x, obstacle, 10.0, 0.2);
            let d = [obstacle[0] - x[0], obstacle[1] - x[1]];
            let f = filter(u, &p, &arena, x, [d], 0.2);
            x = [x[0] + DT * f.u[0], x[1] + DT * f.u[1]];
            closest = closest.min(x[0].hypot(x[1]));
        }
        assert!(closest > p.safety_radius, "start {start:?}: {closest}");
        // It did get close: the barrier, not the law, stopped it.
        assert!(
            closest < p.safety_radius + 0.05,
            "start {start:?}: {closest}"
        );
    }
}

#[test]
fn two_robots_driven_at_each_other_both_filtering_keep_apart() {
    let p = BarrierParams::default();
    let arena = Arena::default();
    let mut a = [-0.6, 0.01];
    let mut b = [0.6, -0.01];
    let mut closest = f64::INFINITY;
    for _ in 0..1500 {
        let ua = filter(
            go_to(a, b, 10.0, 0.2),
            &p,
            &arena,
            a,
            [[b[0] - a[0], b[1] - a[1]]],
            0.2,
        );
        let ub = filter(
            go_to(b, a, 10.0, 0.2),
            &p,
            &arena,
            b,
            [[a[0] - b[0], a[1] - b[1]]],
            0.2,
        );
        a = [a[0] + DT * ua.u[0], a[1] + DT * ua.u[1]];
        b = [b[0] + DT * ub.u[0], b[1] + DT * ub.u[1]];
        closest = closest.min((a[0] - b[0]).hypot(a[1] - b[1]));
    }
    assert!(closest > p.safety_radius, "{closest}");
}

#[test]
fn a_robot_driven_at_a_wall_stays_inside_the_margin() {
    let p = BarrierParams::default();
    let arena = Arena::default();
    let mut x = [1.0, 0.5];
    for _ in 0..1500 {
        let f = filter(go_to(x, [3.0, 2.0], 10.0, 0.2), &p, &arena, x, [], 0.2);
        x = [x[0] + DT * f.u[0], x[1] + DT * f.u[1]];
        assert!(x[0] < arena.x_max - p.wall_margin, "{x:?}");
        assert!(x[1] < arena.y_max - p.wall_margin, "{x:?}");
    }
    assert!(x[0] > arena.x_max - p.wall_margin - 0.1, "{x:?}");
}

fn reading() -> impl Strategy<Value = [f64; 2]> {
    (0.18f64..1.2, -std::f64::consts::PI..std::f64::consts::PI)
        .prop_map(|(r, a)| [r * a.cos(), r * a.sin()])
}

proptest! {
    /// Outside every safety disc and wall margin the problem is feasible
    /// (zero is safe), and the result satisfies every row and the speed
    /// limit, and no random safe velocity is nearer the nominal.
    #[test]
    fn result_is_safe_and_optimal(
        x in -1.5f64..1.5,
        y in -0.9f64..0.9,
        readings in prop::collection::vec(reading(), 0..=MAX_PROXIMITY),
        nominal in (-0.5f64..0.5, -0.5f64..0.5),
        s in 0.01f64..0.3,
        samples in prop::collection::vec((-1.0f64..1.0, -1.0f64..1.0), 200),
    ) {
        let p = BarrierParams::default();
        let arena = Arena::default();
        let c = Constraints::for_robot(&p, &arena, [x, y], readings.iter().copied());
        prop_assume!(c.rows().iter().all(|r| r.bound >= 0.0));
        let nom = [nominal.0, nominal.1];
        let f = solve(nom, &c, s);
        prop_assert_ne!(f.status, Status::Infeasible);
        prop_assert!(rows_hold(&c, f.u, s), "{:?} violates by {}", f.u, c.violation(f.u));
        let best = (f.u[0] - nom[0]).hypot(f.u[1] - nom[1]);
        for (sx, sy) in samples {
            let v = [sx * s, sy * s];
            if rows_hold(&c, v, s) && c.violation(v) <= 0.0 {
                let d = (v[0] - nom[0]).hypot(v[1] - nom[1]);
                prop_assert!(d >= best - 1e-9, "{v:?} at {d} beats {:?} at {best}", f.u);
            }
        }
        // Local optimality (which is global: convex set, strictly convex
        // objective): no feasible point a hair away in any of 360 directions
        // is nearer.
        for k in 0..360 {
            let a = (k as f64).to_radians();
            let v = [f.u[0] + 1e-7 * a.cos(), f.u[1] + 1e-7 * a.sin()];
            if c.violation(v) <= 0.0 && v[0].hypot(v[1]) <= s {
                let d = (v[0] - nom[0]).hypot(v[1] - nom[1]);
                prop_assert!(d >= best - 1e-12, "{v:?} at {d} beats {:?} at {best}", f.u);
            }
        }
        if f.status == Status::Nominal {
            prop_assert_eq!(f.u, nom);
        }
    }

    /// Any reading, even inside the disc: the output is finite and within
    /// the speed limit.
    #[test]
    fn result_is_always_finite_and_capped(
        readings in prop::collection::vec((-0.5f64..0.5, -0.5f64..0.5), 0..=MAX_PROXIMITY),
        nominal in (-1.0f64..1.0, -1.0f64..1.0),
    ) {
        let p = BarrierParams::default();
        let f = filter(
            [nominal.0, nominal.1],
            &p,
            &Arena::default(),
            [0.0, 0.0],
            readings.iter().map(|&(a, b)| [a, b]),
            0.2,
        );
        prop_assert!(f.u.iter().all(|v| v.is_finite()));
        prop_assert!(f.u[0].hypot(f.u[1]) <= 0.2 + 1e-9);
    }
}
