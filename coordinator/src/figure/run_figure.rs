//! The run figure: the converged robots `P` over the target shape `Q`
//! aligned onto the realized one (rotation and translation, pipeline step 6),
//! with the graph edges, each robot's path and the arena, in metres; under
//! them, faintly, the drawing itself, turned and shifted as the formation
//! was, so a viewer sees the sketch in the swarm.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;
use swarm_msgs::{Arena, Edge, RobotSpec, Vec2};

use super::metric::{MetreChart, centred_text, metre_chart, text};
use legend::{cross_strokes, draw_legend, ring_radius};

mod legend;
use super::{
    Figure, FigureError, RasterMode, check_arena, check_edges, check_finite, draw_err, render,
};

/// Everything the run figure shows.
pub struct RunFigure<'a> {
    /// The arena.
    pub arena: Arena,
    /// The target shape mapped onto the realized one, metres.
    pub targets_aligned: &'a [Vec2],
    /// Formation graph edges, indices into the targets.
    pub edges: &'a [Edge],
    /// Final pose (x, y, theta) of the robot assigned to each target, in
    /// target order.
    pub final_poses: &'a [[f64; 3]],
    /// The robot id drawn on each of `final_poses`.
    pub robot_ids: &'a [usize],
    /// The path travelled by each assigned robot, in target order.
    pub paths: &'a [Vec<Vec2>],
    /// Final positions of the spare (unassigned) robots, drawn grey.
    pub parked: &'a [Vec2],
    /// Where the robots whose agent died stopped, drawn black with a cross.
    pub stopped: &'a [Vec2],
    /// The sketch's ink, metres, moved like the targets (the same rotation
    /// and translation): drawn faintly under everything. Empty: none.
    pub ink: &'a [Vec2],
    /// Figure title, e.g. "Formed in 14.2 s, turned 8.3°, max edge error 0.012 m".
    pub title: String,
}

const SIZE: (u32, u32) = (1400, 1020);
const TITLE_H: u32 = 56;
const LEGEND_H: u32 = 44;
const LABEL_SIZE: f64 = 16.0;

/// Robot colours: dark enough for a white id on top. Grey is kept for the
/// spare robots.
const PALETTE: [RGBColor; 9] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 140, 44),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(200, 82, 0),
    RGBColor(23, 130, 150),
    RGBColor(120, 120, 20),
    RGBColor(190, 60, 150),
];
const SPARE: RGBColor = RGBColor(165, 165, 165);
const STOPPED: RGBColor = RGBColor(40, 40, 40);
const EDGE: RGBColor = RGBColor(150, 150, 150);
/// The drawing under the formation: light enough that every mark on top
/// stays clear of it.
pub(super) const INK: RGBColor = RGBColor(196, 214, 236);
/// At most this many ink dots are drawn (a thinned drawing looks the same).
const MAX_INK_DOTS: usize = 20_000;

/// Draw `fig` into `path` (`.png` or `.svg`); the file appears only once
/// complete.
pub fn draw_run_figure(fig: &RunFigure, path: &Path) -> Result<(), FigureError> {
    validate(fig).map_err(|problem| FigureError::InvalidData {
        path: path.into(),
        problem,
    })?;
    render(fig, path)
}

/// Draw `fig` into memory (as its PNG would be); `path` is the file it
/// goes to, for messages.
pub fn run_figure_image(fig: &RunFigure, path: &Path) -> Result<image::RgbImage, FigureError> {
    let invalid = |problem| FigureError::InvalidData {
        path: path.into(),
        problem,
    };
    validate(fig).map_err(invalid)?;
    let (w, h) = fig.size();
    let rgb = super::rasterize(fig).map_err(|message| FigureError::Draw {
        path: path.into(),
        message,
    })?;
    image::RgbImage::from_raw(w, h, rgb).ok_or_else(|| FigureError::Draw {
        path: path.into(),
        message: "the canvas is smaller than its size".into(),
    })
}

/// Reject mismatched lengths, non-finite values and bad edges.
fn validate(fig: &RunFigure) -> Result<(), String> {
    let n = fig.targets_aligned.len();
    let lengths = [
        ("final poses", fig.final_poses.len()),
        ("robot ids", fig.robot_ids.len()),
        ("paths", fig.paths.len()),
    ];
    for (what, len) in lengths {
        if len != n {
            return Err(format!("there are {n} targets but {len} {what}"));
        }
    }
    check_finite("target", fig.targets_aligned.iter().map(|q| q.as_slice()))?;
    check_finite("final pose", fig.final_poses.iter().map(|p| &p[..]))?;
    check_finite("spare robot", fig.parked.iter().map(|p| p.as_slice()))?;
    check_finite("stopped robot", fig.stopped.iter().map(|p| p.as_slice()))?;
    check_finite("ink point", fig.ink.iter().map(|p| p.as_slice()))?;
    for (i, path) in fig.paths.iter().enumerate() {
        check_finite(
            &format!("path {i}, point"),
            path.iter().map(|p| p.as_slice()),
        )?;
    }
    check_edges(fig.edges, n)?;
    check_arena(fig.arena)
}

impl Figure for RunFigure<'_> {
    fn size(&self) -> (u32, u32) {
        SIZE
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        _raster: RasterMode,
    ) -> Result<(), String> {
        let (title, rest) = root.split_vertically(TITLE_H);
        let (body, legend) = rest.split_vertically(SIZE.1 - TITLE_H - LEGEND_H);
        centred_text(&title, &self.title, 26.0)?;
        let r = RobotSpec::default().radius();
        let reach = 2.0 * r; // heading ticks stick out of the discs
        let points = self
            .targets_aligned
            .iter()
            .copied()
            .chain(self.paths.iter().flatten().copied())
            .chain(self.parked.iter().copied())
            .chain(self.stopped.iter().copied())
            .chain(self.final_poses.iter().map(|p| Vec2::new(p[0], p[1])))
            .flat_map(|p| [[p.x - reach, p.y - reach], [p.x + reach, p.y + reach]]);
        let (mut chart, scale) = metre_chart(&body, &self.arena, points, LABEL_SIZE)?;
        let r_px = ((r * scale).round() as i32).max(3);
        self.draw_ink(&mut chart, scale)?;
        self.draw_shape(&mut chart, r_px)?;
        self.draw_robots(&mut chart, r_px)?;
        draw_legend(
            &legend,
            r_px,
            !self.parked.is_empty(),
            !self.ink.is_empty(),
            !self.stopped.is_empty(),
        )
    }
}

impl RunFigure<'_> {
    /// The drawing as faint discs, one per ink point, wide enough that
    /// neighbouring points (2 px apart on the canvas) merge into strokes.
    fn draw_ink<DB: DrawingBackend>(
        &self,
        chart: &mut MetreChart<'_, DB>,
        scale: f64,
    ) -> Result<(), String> {
        if self.ink.is_empty() {
            return Ok(());
        }
        let step = self.ink.len().div_ceil(MAX_INK_DOTS);
        // A sketch pen is about 8 px of a 1280 px canvas: 0.016 m here.
        let radius = ((0.008 * scale).round() as i32).max(1);
        chart
            .draw_series(
                self.ink
                    .iter()
                    .step_by(step)
                    .map(|p| Circle::new((p.x, p.y), radius, INK.filled())),
            )
            .map_err(draw_err)?;
        Ok(())
    }

    /// The aligned targets as hollow rings joined by the graph edges, then
    /// the robots' paths with a small ring at each start.
    fn draw_shape<DB: DrawingBackend>(
        &self,
        chart: &mut MetreChart<'_, DB>,
        r_px: i32,
    ) -> Result<(), String> {
        let q = |i: usize| (self.targets_aligned[i].x, self.targets_aligned[i].y);
        chart
            .draw_series(
                self.edges
                    .iter()
                    .map(|e| PathElement::new(vec![q(e.i), q(e.j)], EDGE.stroke_width(1))),
            )
            .map_err(draw_err)?;
        let ring = ring_radius(r_px);
        chart
            .draw_series(
                (0..self.targets_aligned.len())
                    .map(|i| Circle::new(q(i), ring, BLACK.stroke_width(2))),
            )
            .map_err(draw_err)?;
        for (k, path) in self.paths.iter().enumerate() {
            let colour = PALETTE[k % PALETTE.len()];
            let points: Vec<(f64, f64)> = path.iter().map(|p| (p.x, p.y)).collect();
            if let Some(&start) = points.first() {
                chart
                    .draw_series(std::iter::once(Circle::new(
                        start,
                        4,
                        colour.stroke_width(2),
                    )))
                    .map_err(draw_err)?;
            }
            chart
                .draw_series(std::iter::once(PathElement::new(
                    points,
                    colour.mix(0.75).stroke_width(2),
                )))
                .map_err(draw_err)?;
        }
        Ok(())
    }

    /// Spare robots as grey discs, stopped ones as black discs with a white
    /// cross; assigned robots as coloured discs of the real diameter with
    /// their id and a heading tick outside the disc.
    fn draw_robots<DB: DrawingBackend>(
        &self,
        chart: &mut MetreChart<'_, DB>,
        r_px: i32,
    ) -> Result<(), String> {
        chart
            .draw_series(
                self.parked
                    .iter()
                    .map(|p| Circle::new((p.x, p.y), r_px, SPARE.filled())),
            )
            .map_err(draw_err)?;
        chart
            .draw_series(self.stopped.iter().map(|p| {
                let [a, b] = cross_strokes(r_px);
                EmptyElement::at((p.x, p.y))
                    + Circle::new((0, 0), r_px, STOPPED.filled())
                    + PathElement::new(a, WHITE.stroke_width(2))
                    + PathElement::new(b, WHITE.stroke_width(2))
            }))
            .map_err(draw_err)?;
        let r = RobotSpec::default().radius();
        chart
            .draw_series(self.final_poses.iter().map(|p| {
                let (c, s) = (p[2].cos(), p[2].sin());
                PathElement::new(
                    vec![
                        (p[0] + r * c, p[1] + r * s),
                        (p[0] + 1.9 * r * c, p[1] + 1.9 * r * s),
                    ],
                    BLACK.stroke_width(3),
                )
            }))
            .map_err(draw_err)?;
        let id_size = (f64::from(r_px) * 0.95).clamp(9.0, 18.0);
        let centre = Pos::new(HPos::Center, VPos::Center);
        chart
            .draw_series(self.final_poses.iter().enumerate().map(|(k, p)| {
                let colour = PALETTE[k % PALETTE.len()];
                EmptyElement::at((p[0], p[1]))
                    + Circle::new((0, 0), r_px, colour.filled())
                    + Text::new(
                        self.robot_ids[k].to_string(),
                        (0, 0),
                        text(id_size).color(&WHITE).pos(centre),
                    )
            }))
            .map_err(draw_err)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_util::temp_dir;
    use super::*;

    struct Data {
        targets: Vec<Vec2>,
        edges: Vec<Edge>,
        poses: Vec<[f64; 3]>,
        ids: Vec<usize>,
        paths: Vec<Vec<Vec2>>,
        parked: Vec<Vec2>,
        stopped: Vec<Vec2>,
        ink: Vec<Vec2>,
    }

    fn data() -> Data {
        let targets = vec![
            Vec2::new(-0.5, 0.3),
            Vec2::new(0.5, 0.3),
            Vec2::new(0.0, -0.5),
        ];
        let edge = |i, j, desired_distance| Edge {
            i,
            j,
            desired_distance,
        };
        let edges = vec![edge(0, 1, 1.0), edge(1, 2, 0.94), edge(2, 0, 0.94)];
        let poses = vec![[-0.49, 0.31, 0.3], [0.51, 0.29, 2.0], [0.0, -0.49, -1.2]];
        let starts = [[-1.4, -0.8], [1.3, 0.8], [0.2, 0.9]];
        let paths = poses
            .iter()
            .zip(starts)
            .map(|(p, s)| {
                (0..=20)
                    .map(|k| {
                        let t = f64::from(k) / 20.0;
                        Vec2::new(s[0] + t * (p[0] - s[0]), s[1] + t * (p[1] - s[1]))
                    })
                    .collect()
            })
            .collect();
        Data {
            targets,
            edges,
            poses,
            ids: vec![4, 0, 17],
            paths,
            parked: vec![Vec2::new(1.4, -0.85)],
            stopped: vec![Vec2::new(0.3, 0.0)],
            // The triangle's first side, as drawn.
            ink: (0..=100)
                .map(|k| Vec2::new(-0.5 + f64::from(k) / 100.0, 0.3))
                .collect(),
        }
    }

    fn figure(d: &Data) -> RunFigure<'_> {
        RunFigure {
            arena: Arena::default(),
            targets_aligned: &d.targets,
            edges: &d.edges,
            final_poses: &d.poses,
            robot_ids: &d.ids,
            paths: &d.paths,
            parked: &d.parked,
            stopped: &d.stopped,
            ink: &d.ink,
            title: "Formed in 14.2 s, turned 8.3°, max edge error 0.012 m".into(),
        }
    }

    #[test]
    fn writes_decodable_png_of_canvas_size() {
        let d = data();
        let dir = temp_dir("run-png");
        let path = dir.join("run.png");
        draw_run_figure(&figure(&d), &path).unwrap();
        let img = image::open(&path).expect("decodable PNG").to_rgb8();
        assert_eq!(img.dimensions(), SIZE);
        // The first robot's colour is on the canvas.
        let c = PALETTE[0];
        let hits = img.pixels().filter(|p| p.0 == [c.0, c.1, c.2]).count();
        assert!(hits > 300, "only {hits} pixels of robot colour");
        // The drawing is under the formation, along the first side.
        let ink = img
            .pixels()
            .filter(|p| p.0 == [INK.0, INK.1, INK.2])
            .count();
        assert!(ink > 200, "only {ink} pixels of ink");
    }

    #[test]
    fn writes_svg_with_robot_ids() {
        let d = data();
        let dir = temp_dir("run-svg");
        let path = dir.join("run.svg");
        draw_run_figure(&figure(&d), &path).unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        assert!(svg.contains("<svg"));
        assert!(svg.contains("\n17\n</text>"), "robot id 17 missing");
    }

    #[test]
    fn rejects_other_extensions_and_missing_dirs() {
        let d = data();
        let dir = temp_dir("run-errors");
        let err = draw_run_figure(&figure(&d), &dir.join("run.bmp")).unwrap_err();
        assert!(
            matches!(err, FigureError::UnsupportedExtension { .. }),
            "{err}"
        );
        let err = draw_run_figure(&figure(&d), &dir.join("absent/run.svg")).unwrap_err();
        assert!(matches!(err, FigureError::Write { .. }), "{err}");
        assert!(err.to_string().contains("check the directory exists"));
    }

    #[test]
    fn rejects_mismatched_or_non_finite_data() {
        let d = data();
        let dir = temp_dir("run-bad");
        let path = dir.join("run.png");
        let mut fig = figure(&d);
        fig.robot_ids = &d.ids[..2];
        let err = draw_run_figure(&fig, &path).unwrap_err();
        assert!(
            err.to_string().contains("3 targets but 2 robot ids"),
            "{err}"
        );
        let poses = [[0.0, 0.0, f64::NAN], [0.0; 3], [0.0; 3]];
        let mut fig = figure(&d);
        fig.final_poses = &poses;
        assert!(matches!(
            draw_run_figure(&fig, &path),
            Err(FigureError::InvalidData { .. })
        ));
        assert!(!path.exists());
    }
}
