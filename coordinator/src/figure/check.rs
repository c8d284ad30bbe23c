//! A look-test: renders one plan figure and one run figure from synthetic
//! data (a letter-"a"-like sketch, 1280 x 800) into `/tmp/figure-check/`, as
//! PNG and SVG, and prints how long each took. Not run by default:
//!
//! `cargo test -p coordinator --lib figure::check -- --ignored --nocapture`

use image::{GrayImage, Luma};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::Path;
use std::time::Instant;

use super::{PlanFigure, RunFigure, draw_plan_figure, draw_run_figure};
use swarm_msgs::{Arena, Edge, Vec2};

/// Ring plus right-hand bar, dark on white, like a hand-drawn "a".
fn letter_a() -> GrayImage {
    let (w, h) = (1280u32, 800u32);
    GrayImage::from_fn(w, h, |x, y| {
        let (fx, fy) = (x as f32, y as f32);
        let ring = ((fx - 560.0).hypot(fy - 450.0) - 170.0).abs() < 7.0;
        let bar = (fx - 737.0).abs() < 7.0 && (230.0..640.0).contains(&fy);
        let hook = ((fx - 600.0).hypot(fy - 330.0) - 140.0).abs() < 7.0 && fy < 270.0 && fx > 500.0;
        Luma([if ring || bar || hook { 25 } else { 255 }])
    })
}

/// Blur then 3x3 Laplacian: a stand-in for the planner's LoG.
fn log_of(img: &GrayImage) -> Vec<f32> {
    let blurred = imageproc::filter::gaussian_blur_f32(img, 2.0);
    imageproc::filter::laplacian_filter(&blurred)
        .pixels()
        .map(|p| f32::from(p.0[0]))
        .collect()
}

type Targets = (Vec<(f32, f32)>, Vec<Vec2>, Vec<Edge>);

/// Corners on the strokes, the matching targets (metres, y up) and edges to
/// each target's three nearest neighbours.
fn corners_and_targets() -> Targets {
    let mut corners = Vec::new();
    for k in 0..6 {
        let a = std::f32::consts::TAU * k as f32 / 6.0 + 0.4;
        corners.push((560.0 + 170.0 * a.cos(), 450.0 + 170.0 * a.sin()));
    }
    corners.extend([(737.0, 232.0), (737.0, 638.0), (505.0, 250.0)]);
    let s = 2.6 / 1280.0;
    let targets: Vec<Vec2> = corners
        .iter()
        .map(|&(x, y)| Vec2::new((f64::from(x) - 640.0) * s, (400.0 - f64::from(y)) * s))
        .collect();
    let d = |i: usize, j: usize| (targets[i] - targets[j]).norm();
    let mut edges = Vec::new();
    for i in 0..targets.len() {
        let mut others: Vec<usize> = (0..targets.len()).filter(|&j| j != i).collect();
        others.sort_by(|&a, &b| d(i, a).total_cmp(&d(i, b)));
        for &j in &others[..3] {
            let e = Edge::between(&targets, i, j);
            if !edges.contains(&e) {
                edges.push(e);
            }
        }
    }
    (corners, targets, edges)
}

#[test]
#[ignore = "writes pictures to /tmp/figure-check for a person to look at"]
fn render_check_figures() {
    let dir = Path::new("/tmp/figure-check");
    std::fs::create_dir_all(dir).unwrap();
    let sketch = letter_a();
    let log = log_of(&sketch);
    let (corners, targets, edges) = corners_and_targets();
    let plan = PlanFigure {
        sketch: &sketch,
        log: (&log, sketch.width(), sketch.height()),
        corners: &corners,
        targets: &targets,
        edges: &edges,
        arena: Arena::default(),
        title: format!(
            "Plan of letter_a.png: {} targets, d_min = 0.35 m",
            targets.len()
        ),
    };
    for name in ["plan.png", "plan.svg"] {
        let t = Instant::now();
        draw_plan_figure(&plan, &dir.join(name)).unwrap();
        println!("{name}: {:.0} ms", t.elapsed().as_secs_f64() * 1e3);
    }

    // The realized shape: Q turned 8.29 deg and moved (-0.089, -0.105) m.
    let (th, tau) = (8.29f64.to_radians(), [-0.089, -0.105]);
    let aligned: Vec<Vec2> = targets
        .iter()
        .map(|q| {
            Vec2::new(
                th.cos() * q[0] - th.sin() * q[1] + tau[0],
                th.sin() * q[0] + th.cos() * q[1] + tau[1],
            )
        })
        .collect();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut poses = Vec::new();
    let mut paths = Vec::new();
    for q in &aligned {
        let end = [
            q[0] + rng.random_range(-0.01..0.01),
            q[1] + rng.random_range(-0.01..0.01),
        ];
        let start = [rng.random_range(-1.5..1.5), rng.random_range(-0.9..0.9)];
        let bend = [rng.random_range(-0.4..0.4), rng.random_range(-0.4..0.4)];
        let path: Vec<Vec2> = (0..=60)
            .map(|k| {
                let t = f64::from(k) / 60.0;
                let b = 4.0 * t * (1.0 - t);
                Vec2::new(
                    start[0] + t * (end[0] - start[0]) + b * bend[0],
                    start[1] + t * (end[1] - start[1]) + b * bend[1],
                )
            })
            .collect();
        poses.push([end[0], end[1], rng.random_range(-3.1..3.1)]);
        paths.push(path);
    }
    let ids: Vec<usize> = (0..aligned.len()).map(|k| (k * 7 + 3) % 20).collect();
    let parked: Vec<Vec2> = (0..11)
        .map(|k| Vec2::new(-1.4 + 0.28 * f64::from(k), -0.88))
        .collect();
    let run = RunFigure {
        arena: Arena::default(),
        targets_aligned: &aligned,
        edges: &edges,
        final_poses: &poses,
        robot_ids: &ids,
        paths: &paths,
        parked: &parked,
        stopped: &[Vec2::new(0.35, -0.2), Vec2::new(0.62, -0.1)],
        ink: &[],
        title: "Formed in 14.2 s, turned 8.3°, max edge error 0.012 m".into(),
    };
    for name in ["run.png", "run.svg"] {
        let t = Instant::now();
        draw_run_figure(&run, &dir.join(name)).unwrap();
        println!("{name}: {:.0} ms", t.elapsed().as_secs_f64() * 1e3);
    }
    assert!(dir.join("plan.png").exists() && dir.join("run.svg").exists());
}
