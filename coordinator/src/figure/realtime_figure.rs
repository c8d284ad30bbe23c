//! The realtime figure of `scripts/stress.sh`: the sim's step period at
//! 30 Hz against the number of agent processes N, its median and its 99th
//! percentile, beside the period asked for (33.3 ms) and the goal of at most
//! 1.1 times it at the 99th percentile (36.7 ms).

use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

use super::metric::{all_positive, centred_text, draw_dotted_line, draw_key, text};
use super::{Figure, FigureError, RasterMode, draw_err, render};

const SIZE: (u32, u32) = (1000, 640);
const TITLE_H: u32 = 54;
const P50: RGBColor = RGBColor(31, 119, 180);
const P99: RGBColor = RGBColor(200, 82, 0);
const TARGET: RGBColor = RGBColor(90, 90, 90);
/// The period a realtime run asks for, milliseconds (30 Hz).
const PERIOD_MS: f64 = 1000.0 / 30.0;
/// The goal for the period's 99th percentile: 1.1 times the period.
const GOAL_MS: f64 = 1.1 * PERIOD_MS;

/// One line of the figure: its legend, colour and value per point.
type Series = (&'static str, RGBColor, fn(&RealtimePoint) -> f64);

/// One realtime run of the stress script.
#[derive(Debug, Clone, Copy)]
pub struct RealtimePoint {
    /// Agent processes.
    pub n: f64,
    /// Median step period, milliseconds.
    pub p50_ms: f64,
    /// 99th-percentile step period, milliseconds.
    pub p99_ms: f64,
}

/// What the realtime figure shows.
pub struct RealtimeFigure<'a> {
    pub points: &'a [RealtimePoint],
    pub title: String,
}

/// Draws `fig` into `path` (`.png` or `.svg`).
pub fn draw_realtime_figure(fig: &RealtimeFigure, path: &Path) -> Result<(), FigureError> {
    let invalid = |problem: String| FigureError::InvalidData {
        path: path.into(),
        problem,
    };
    if fig.points.is_empty() {
        return Err(invalid("there are no realtime rows to draw".into()));
    }
    for p in fig.points {
        if !all_positive(&[p.n, p.p50_ms, p.p99_ms]) {
            return Err(invalid(format!(
                "the row for N = {} has a value that is not a positive number",
                p.n
            )));
        }
    }
    render(fig, path)
}

impl Figure for RealtimeFigure<'_> {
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
        // One run gives one N: widen the axis so the point sits inside it.
        let n_lo = pts[0].n * 0.7;
        let n_hi = pts[pts.len() - 1].n * 1.4;
        let top = pts
            .iter()
            .map(|p| p.p99_ms)
            .fold(GOAL_MS, f64::max)
            .max(PERIOD_MS)
            * 1.25;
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
                0.0..top,
            )
            .map_err(draw_err)?;
        chart
            .configure_mesh()
            .x_desc("agent processes N (log scale)")
            .y_desc("step period, milliseconds")
            .label_style(text(15.0))
            .axis_desc_style(text(16.0))
            .x_label_formatter(&|v| format!("{v:.0}"))
            .y_label_formatter(&|v| format!("{v:.0}"))
            .bold_line_style(RGBColor(225, 225, 225))
            .light_line_style(RGBColor(245, 245, 245))
            .draw()
            .map_err(draw_err)?;
        let levels: [(&'static str, f64, ShapeStyle); 2] = [
            (
                "period asked for (33.3 ms)",
                PERIOD_MS,
                TARGET.stroke_width(1),
            ),
            (
                "goal for p99 (1.1 x, 36.7 ms)",
                GOAL_MS,
                TARGET.stroke_width(3),
            ),
        ];
        for (label, level, style) in levels {
            chart
                .draw_series(LineSeries::new([(n_lo, level), (n_hi, level)], style))
                .map_err(draw_err)?
                .label(label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], style));
        }
        let series: [Series; 2] = [
            ("median period", P50, |p| p.p50_ms),
            ("99th-percentile period", P99, |p| p.p99_ms),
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
        let dir = temp_dir("realtime");
        let points = [
            RealtimePoint {
                n: 200.0,
                p50_ms: 33.3,
                p99_ms: 36.0,
            },
            RealtimePoint {
                n: 500.0,
                p50_ms: 33.4,
                p99_ms: 80.0,
            },
        ];
        let path = dir.join("realtime.png");
        let fig = RealtimeFigure {
            points: &points,
            title: "realtime".into(),
        };
        draw_realtime_figure(&fig, &path).unwrap();
        let img = image::open(&path).unwrap();
        assert_eq!((img.width(), img.height()), SIZE);
        let bad = [RealtimePoint {
            n: 500.0,
            p50_ms: 0.0,
            p99_ms: 40.0,
        }];
        let fig = RealtimeFigure {
            points: &bad,
            title: String::new(),
        };
        assert!(matches!(
            draw_realtime_figure(&fig, &dir.join("bad.png")),
            Err(FigureError::InvalidData { .. })
        ));
    }
}
