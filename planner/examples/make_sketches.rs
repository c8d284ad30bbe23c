//! Draws the bundled example sketches into `examples/sketches/` (1280x800,
//! white canvas, black ink, strokes 6-10 px thick with a slight hand-drawn
//! wobble from a seeded RNG, so the files are reproducible) and prints a
//! Markdown table of how many targets each gives.
//!
//! ```text
//! cargo run -p planner --example make_sketches [-- OUTPUT_DIR]
//! ```

use image::{GrayImage, Luma};
use imageproc::drawing::draw_filled_circle_mut;
use planner::targets::{TargetParams, extract_targets};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::{PI, TAU};
use std::path::PathBuf;

const W: u32 = 1280;
const H: u32 = 800;

type P = (f64, f64);

/// A pen that draws wobbly, round-capped strokes.
struct Pen {
    img: GrayImage,
    rng: ChaCha8Rng,
}

impl Pen {
    fn new(seed: u64) -> Pen {
        Pen {
            img: GrayImage::from_pixel(W, H, Luma([255])),
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }

    /// One stroke through `points` (pen down to pen up): the vertices move
    /// by up to 3 px, the line wobbles sideways by ~1.5 px over ~100 px
    /// waves, and the width drifts around 6-10 px.
    fn stroke(&mut self, points: &[P]) {
        self.stroke_with(points, 3.0);
    }

    /// A stroke whose vertices move by up to `jitter` px (0 for dense,
    /// already smooth polylines such as arcs, which jitter would crumple).
    fn stroke_with(&mut self, points: &[P], jitter: f64) {
        let pts: Vec<P> = points
            .iter()
            .map(|&(x, y)| {
                if jitter > 0.0 {
                    (
                        x + self.rng.random_range(-jitter..jitter),
                        y + self.rng.random_range(-jitter..jitter),
                    )
                } else {
                    (x, y)
                }
            })
            .collect();
        let radius = self.rng.random_range(3.0..5.0);
        let waves: Vec<(f64, f64, f64)> = (0..3)
            .map(|_| {
                (
                    self.rng.random_range(0.4..0.9),
                    self.rng.random_range(60.0..180.0),
                    self.rng.random_range(0.0..TAU),
                )
            })
            .collect();
        let mut s = 0.0;
        for seg in pts.windows(2) {
            let (a, b) = (seg[0], seg[1]);
            let len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
            let steps = (len / 1.0).ceil().max(1.0) as usize;
            let (nx, ny) = if len > 0.0 {
                (-(b.1 - a.1) / len, (b.0 - a.0) / len)
            } else {
                (0.0, 0.0)
            };
            for i in 0..=steps {
                let t = i as f64 / steps as f64;
                let arc = s + t * len;
                let wobble: f64 = waves
                    .iter()
                    .map(|&(amp, period, phase)| amp * (TAU * arc / period + phase).sin())
                    .sum();
                let r = radius + 0.5 * (TAU * arc / 250.0).sin();
                let x = a.0 + t * (b.0 - a.0) + wobble * nx;
                let y = a.1 + t * (b.1 - a.1) + wobble * ny;
                draw_filled_circle_mut(
                    &mut self.img,
                    (x.round() as i32, y.round() as i32),
                    r.round() as i32,
                    Luma([0]),
                );
            }
            s += len;
        }
    }

    /// An elliptic arc from angle `a0` to `a1` (radians, y down), as a stroke.
    fn arc(&mut self, c: P, rx: f64, ry: f64, a0: f64, a1: f64) {
        let n = 120;
        let pts: Vec<P> = (0..=n)
            .map(|i| {
                let a = a0 + (a1 - a0) * i as f64 / n as f64;
                (c.0 + rx * a.cos(), c.1 + ry * a.sin())
            })
            .collect();
        self.stroke_with(&pts, 0.0);
    }
}

fn letter_a(pen: &mut Pen) {
    // Bowl: an open loop on the left, then the stem down the right side
    // with a small tail, as a lowercase "a" written in two strokes.
    pen.arc((550.0, 430.0), 215.0, 225.0, -0.3 * PI, 1.7 * PI);
    pen.stroke(&[
        (775.0, 200.0),
        (772.0, 430.0),
        (777.0, 650.0),
        (830.0, 715.0),
    ]);
}

/// The demo's drawing: a house like [`house`], with a window, drawn to fill
/// the canvas, so
/// that 20 robots spaced by `d_min` 0.26 m all find a place on its
/// strokes (`--targets strokes`).
fn big_house(pen: &mut Pen) {
    pen.stroke(&[
        (250.0, 330.0),
        (250.0, 750.0),
        (1030.0, 750.0),
        (1030.0, 330.0),
    ]);
    pen.stroke(&[(170.0, 390.0), (640.0, 40.0), (1110.0, 390.0)]);
    pen.stroke(&[
        (390.0, 750.0),
        (390.0, 480.0),
        (560.0, 480.0),
        (560.0, 750.0),
    ]);
    pen.stroke(&[
        (740.0, 450.0),
        (900.0, 450.0),
        (900.0, 600.0),
        (740.0, 600.0),
        (740.0, 450.0),
    ]);
}

fn square(pen: &mut Pen) {
    pen.stroke(&[
        (340.0, 120.0),
        (940.0, 120.0),
        (940.0, 680.0),
        (340.0, 680.0),
        (340.0, 120.0),
    ]);
}

fn triangle(pen: &mut Pen) {
    pen.stroke(&[
        (640.0, 90.0),
        (1030.0, 700.0),
        (250.0, 700.0),
        (640.0, 90.0),
    ]);
}

fn star(pen: &mut Pen) {
    let c = (640.0, 420.0);
    let pts: Vec<P> = (0..=5)
        .map(|i| {
            let a = -PI / 2.0 + i as f64 * 4.0 * PI / 5.0;
            (c.0 + 340.0 * a.cos(), c.1 + 340.0 * a.sin())
        })
        .collect();
    pen.stroke(&pts);
}

fn heart(pen: &mut Pen) {
    let pts: Vec<P> = (0..=160)
        .map(|i| {
            let t = TAU * i as f64 / 160.0;
            let x = 16.0 * t.sin().powi(3);
            let y =
                13.0 * t.cos() - 5.0 * (2.0 * t).cos() - 2.0 * (3.0 * t).cos() - (4.0 * t).cos();
            (640.0 + 20.0 * x, 380.0 - 20.0 * y)
        })
        .collect();
    pen.stroke_with(&pts, 0.0);
}

fn arrow(pen: &mut Pen) {
    pen.stroke(&[(160.0, 400.0), (1060.0, 400.0)]);
    pen.stroke(&[(820.0, 180.0), (1100.0, 400.0), (820.0, 620.0)]);
}

fn house(pen: &mut Pen) {
    pen.stroke(&[
        (330.0, 360.0),
        (330.0, 720.0),
        (950.0, 720.0),
        (950.0, 360.0),
    ]);
    pen.stroke(&[(260.0, 400.0), (640.0, 80.0), (1020.0, 400.0)]);
    pen.stroke(&[
        (560.0, 720.0),
        (560.0, 520.0),
        (720.0, 520.0),
        (720.0, 720.0),
    ]);
}

fn zigzag(pen: &mut Pen) {
    let pts: Vec<P> = (0..=6)
        .map(|i| {
            (
                180.0 + i as f64 * 155.0,
                if i % 2 == 0 { 620.0 } else { 180.0 },
            )
        })
        .collect();
    pen.stroke(&pts);
}

/// A dense lattice: 31 x 19 lines 40 px apart (hundreds of crossings).
fn grid_dense(pen: &mut Pen) {
    for i in 0..31 {
        let x = 40.0 + 40.0 * i as f64;
        pen.stroke(&[(x, 40.0), (x, 760.0)]);
    }
    for j in 0..19 {
        let y = 40.0 + 40.0 * j as f64;
        pen.stroke(&[(40.0, y), (1240.0, y)]);
    }
}

/// A 43 x 27 lattice at a 29 px pitch (1,161 crossings): the thousand-robot
/// case, in a 16 x 10 m arena at `d_min` 0.3 m.
fn grid_huge(pen: &mut Pen) {
    for i in 0..43 {
        let x = 31.0 + 29.0 * i as f64;
        pen.stroke(&[(x, 23.0), (x, 777.0)]);
    }
    for j in 0..27 {
        let y = 23.0 + 29.0 * j as f64;
        pen.stroke(&[(31.0, y), (1249.0, y)]);
    }
}

/// Draws one sketch with the given pen.
type Draw = fn(&mut Pen);

fn main() -> anyhow::Result<()> {
    let out: PathBuf = std::env::args_os()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../examples/sketches"));
    std::fs::create_dir_all(&out)?;
    let sketches: [(&str, Draw); 11] = [
        ("letter_a", letter_a),
        ("square", square),
        ("triangle", triangle),
        ("star", star),
        ("heart", heart),
        ("arrow", arrow),
        ("house", house),
        ("zigzag", zigzag),
        ("grid_dense", grid_dense),
        ("big_house", big_house),
        ("grid_huge", grid_huge),
    ];
    let big = TargetParams {
        d_min: 0.3,
        max_targets: 2000,
        arena: swarm_msgs::Arena::centered(12.0, 8.0)?,
        margin: 0.2,
        ..TargetParams::default()
    };
    let huge = TargetParams {
        arena: swarm_msgs::Arena::centered(16.0, 10.0)?,
        ..big
    };
    println!(
        "| sketch | targets (default: 3.2 x 2.0 m, d_min 0.35, N 20) | targets (N unlimited) | targets (12 x 8 m, d_min 0.3, N 2000) | targets (16 x 10 m, d_min 0.3, N 2000) |"
    );
    println!("|---|---|---|---|---|");
    for (seed, (name, draw)) in sketches.iter().enumerate() {
        let mut pen = Pen::new(seed as u64 + 1);
        draw(&mut pen);
        let path = out.join(format!("{name}.png"));
        pen.img.save(&path)?;
        let default = extract_targets(&pen.img, &TargetParams::default())?;
        let unlimited = extract_targets(
            &pen.img,
            &TargetParams {
                max_targets: usize::MAX,
                ..TargetParams::default()
            },
        )?;
        let dense = extract_targets(&pen.img, &big)?;
        let huge = extract_targets(&pen.img, &huge)?;
        println!(
            "| {name}.png | {} | {} | {} | {} |",
            default.targets.len(),
            unlimited.targets.len(),
            dense.targets.len(),
            huge.targets.len()
        );
    }
    Ok(())
}
