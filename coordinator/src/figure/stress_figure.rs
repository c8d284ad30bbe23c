//! The scale figure of `scripts/stress.sh`: cost of one lockstep step
//! against the number of agent processes N (log-log): wall-clock time per
//! step, CPU time per step (all processes), and the first-principles lower
//! bound, N times the bare wake-up chain of one agent.

use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

use super::metric::{all_positive, centred_text, draw_dotted_line, draw_key, text};
use super::{Figure, FigureError, RasterMode, draw_err, render};

const SIZE: (u32, u32) = (1000, 640);
const TITLE_H: u32 = 54;
const WALL: RGBColor = RGBColor(31, 119, 180);
const CPU: RGBColor = RGBColor(200, 82, 0);
const BOUND: RGBColor = RGBColor(90, 90, 90);

/// One line of the figure: its legend, colour and value per point.
type Series = (&'static str, RGBColor, fn(&StressPoint) -> f64);

/// One row of the stress table.
#[derive(Debug, Clone, Copy)]
pub struct StressPoint {
    /// Agent processes.
    pub n: f64,
    /// Wall-clock milliseconds per lockstep step.
    pub wall_ms: f64,
    /// CPU milliseconds per step, every process together.
    pub cpu_ms: f64,
    /// N times the bare wake-up chain, milliseconds.
    pub bound_ms: f64,
}

/// What the stress figure shows.
pub struct StressFigure<'a> {
    pub points: &'a [StressPoint],
    pub title: String,
}

/// Draws `fig` into `path` (`.png` or `.svg`).
pub fn draw_stress_figure(fig: &StressFigure, path: &Path) -> Result<(), FigureError> {
    let invalid = |problem: String| FigureError::InvalidData {
        path: path.into(),
        problem,
    };
    if fig.points.is_empty() {
        return Err(invalid("there are no stress rows to draw".into()));
    }
    for p in fig.points {
        if !all_positive(&[p.n, p.wall_ms, p.cpu_ms, p.bound_ms]) {
            return Err(invalid(format!(
                "the row for N = {} has a value that is not a positive number",
                p.n
            )));
        }
    }
    render(fig, path)
}

impl Figure for StressFigure<'_> {
    fn size(&self) -> (u32, u32) {
        SIZE
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        _raster: RasterMode,
    ) -> Result<(), String> {
        let (title, body) = root.split_vertically(TITLE_H);
        centred_text(&title, &self.title, 24.0)?;
        let mut pts = self.points.to_vec();
        pts.sort_by(|a, b| a.n.total_cmp(&b.n));
        let n_lo = pts[0].n * 0.8;
        let n_hi = pts[pts.len() - 1].n * 1.25;
        let values = pts.iter().flat_map(|p| [p.wall_ms, p.cpu_ms, p.bound_ms]);
        let (lo, hi) = values.fold((f64::MAX, 0.0f64), |(lo, hi), v| (lo.min(v), hi.max(v)));
        let mut chart = ChartBuilder::on(&body)
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(70)
            .build_cartesian_2d(
                (n_lo..n_hi)
                    .log_scale()
                    // A label at each measured N (a log axis labels only
                    // its own round values: 500 went unlabelled).
                    .with_key_points(pts.iter().map(|p| p.n).collect::<Vec<f64>>()),
                (lo * 0.7..hi * 2.5).log_scale(),
            )
            .map_err(draw_err)?;
        chart
            .configure_mesh()
            .x_desc("agent processes N (log scale)")
            .y_desc("milliseconds per lockstep step (log scale)")
            .label_style(text(15.0))
            .axis_desc_style(text(16.0))
            .x_label_formatter(&|v| format!("{v:.0}"))
            .y_label_formatter(&|v| format!("{v}"))
            .bold_line_style(RGBColor(225, 225, 225))
            .light_line_style(RGBColor(245, 245, 245))
            .draw()
            .map_err(draw_err)?;
        let series: [Series; 3] = [
            ("wall-clock time per step", WALL, |p| p.wall_ms),
            ("CPU time per step (all processes)", CPU, |p| p.cpu_ms),
            ("N x bare wake-up chain (lower bound)", BOUND, |p| {
                p.bound_ms
            }),
        ];
        for (label, colour, value) in series {
            let line: Vec<(f64, f64)> = pts.iter().map(|p| (p.n, value(p))).collect();
            draw_dotted_line(&mut chart, &line, label, colour)?;
        }
        draw_key(&mut chart)
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_util::temp_dir;
    use super::*;

    #[test]
    fn the_figure_is_written_and_bad_rows_refused() {
        let dir = temp_dir("stress");
        let row = |n: f64| StressPoint {
            n,
            wall_ms: n * 0.02,
            cpu_ms: n * 0.03,
            bound_ms: n * 0.01,
        };
        let points = [row(20.0), row(100.0), row(500.0)];
        let path = dir.join("stress.png");
        let fig = StressFigure {
            points: &points,
            title: "stress".into(),
        };
        draw_stress_figure(&fig, &path).unwrap();
        let img = image::open(&path).unwrap();
        assert_eq!((img.width(), img.height()), SIZE);
        let bad = [StressPoint {
            wall_ms: f64::NAN,
            ..row(20.0)
        }];
        let fig = StressFigure {
            points: &bad,
            title: String::new(),
        };
        assert!(matches!(
            draw_stress_figure(&fig, &dir.join("bad.png")),
            Err(FigureError::InvalidData { .. })
        ));
    }
}
