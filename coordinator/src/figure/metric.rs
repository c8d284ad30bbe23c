//! Workspace panels: a Cartesian chart in metres with equal scale on both
//! axes (a metre is as long across as up), the arena rectangle, and the
//! shared text and colour styles of the figures.

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::draw_err;
use swarm_msgs::Arena;

/// A chart whose coordinates are workspace metres.
pub(super) type MetreChart<'a, DB> =
    ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Font family of all figure text (the bundled DejaVu Sans).
pub(super) const FONT: &str = "sans-serif";

/// Empty space around the data beyond the arena and the drawn points, metres.
const PAD_M: f64 = 0.12;

/// Text style of `size` pixels.
pub(crate) fn text(size: f64) -> TextStyle<'static> {
    (FONT, size).into_font().color(&BLACK)
}

/// Draw `label` centred in `area`, shrinking the font (down to 10 px) until
/// it fits the width, so a long title is never clipped.
pub(crate) fn centred_text<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    label: &str,
    max_size: f64,
) -> Result<(), String> {
    let (w, h) = area.dim_in_pixel();
    let mut size = max_size;
    while size > 10.0 {
        let (tw, _) = area
            .estimate_text_size(label, &text(size))
            .map_err(draw_err)?;
        if f64::from(tw) <= f64::from(w) * 0.96 {
            break;
        }
        size -= 1.0;
    }
    let style = text(size).pos(Pos::new(HPos::Center, VPos::Center));
    area.draw(&Text::new(label, (w as i32 / 2, h as i32 / 2), style))
        .map_err(draw_err)
}

/// The key of a chart's labelled series, top left, on a light box.
pub(crate) fn draw_key<'a, DB, CT>(chart: &mut ChartContext<'a, DB, CT>) -> Result<(), String>
where
    DB: DrawingBackend + 'a,
    CT: plotters::coord::CoordTranslate,
{
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .label_font(text(15.0))
        .background_style(WHITE.mix(0.9))
        .border_style(RGBColor(180, 180, 180))
        .draw()
        .map_err(draw_err)
}

/// One labelled line through `points` in `colour`, with a dot at each
/// point (the stress and realtime figures' series).
pub(crate) fn draw_dotted_line<'a, DB, CT>(
    chart: &mut ChartContext<'a, DB, CT>,
    points: &[(f64, f64)],
    label: &str,
    colour: RGBColor,
) -> Result<(), String>
where
    DB: DrawingBackend + 'a,
    CT: plotters::coord::CoordTranslate<From = (f64, f64)>,
{
    chart
        .draw_series(LineSeries::new(points.to_vec(), colour.stroke_width(2)))
        .map_err(draw_err)?
        .label(label)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], colour.stroke_width(2)));
    chart
        .draw_series(points.iter().map(|&p| Circle::new(p, 5, colour.filled())))
        .map_err(draw_err)?;
    Ok(())
}

/// Whether every value is a finite number above zero (a row a log-scale
/// figure can draw).
pub(crate) fn all_positive(values: &[f64]) -> bool {
    values.iter().all(|v| v.is_finite() && *v > 0.0)
}

/// The smallest box (min, max corners) holding the arena and every point
/// of `points`, grown by the padding.
pub(super) fn bounds(arena: &Arena, points: impl IntoIterator<Item = [f64; 2]>) -> [[f64; 2]; 2] {
    let mut lo = [arena.x_min, arena.y_min];
    let mut hi = [arena.x_max, arena.y_max];
    for p in points {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    [
        [lo[0] - PAD_M, lo[1] - PAD_M],
        [hi[0] + PAD_M, hi[1] + PAD_M],
    ]
}

/// Grow `box_` about its centre so that `px` pixels (width, height) show the
/// same number of metres per pixel on both axes; returns the x and y ranges
/// and the scale in pixels per metre.
pub(super) fn equal_aspect(box_: [[f64; 2]; 2], px: (u32, u32)) -> ([f64; 2], [f64; 2], f64) {
    let span = [box_[1][0] - box_[0][0], box_[1][1] - box_[0][1]];
    let centre = [
        (box_[1][0] + box_[0][0]) / 2.0,
        (box_[1][1] + box_[0][1]) / 2.0,
    ];
    // plotters maps a range onto (pixels - 1) pixel steps.
    let steps = [f64::from(px.0.max(2) - 1), f64::from(px.1.max(2) - 1)];
    let scale = (steps[0] / span[0]).min(steps[1] / span[1]);
    let half = [steps[0] / scale / 2.0, steps[1] / scale / 2.0];
    (
        [centre[0] - half[0], centre[0] + half[0]],
        [centre[1] - half[1], centre[1] + half[1]],
        scale,
    )
}

/// Build a metre chart on `area` covering the arena and `points` with equal
/// scale on both axes, draw its grid, axes ("x (m)", "y (m)") and the arena
/// rectangle; returns the chart and its scale in pixels per metre.
pub(super) fn metre_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    arena: &Arena,
    points: impl IntoIterator<Item = [f64; 2]>,
    label_size: f64,
) -> Result<(MetreChart<'a, DB>, f64), String> {
    let box_ = bounds(arena, points);
    let builder = |x: [f64; 2], y: [f64; 2]| {
        ChartBuilder::on(area)
            .margin(12)
            .x_label_area_size((label_size * 2.8) as u32)
            .y_label_area_size((label_size * 3.6) as u32)
            .build_cartesian_2d(x[0]..x[1], y[0]..y[1])
            .map_err(draw_err)
    };
    // First pass only measures the plotting area (nothing is drawn without a
    // caption); the second uses ranges with equal metres per pixel.
    let px = builder([box_[0][0], box_[1][0]], [box_[0][1], box_[1][1]])?
        .plotting_area()
        .dim_in_pixel();
    let (x, y, scale) = equal_aspect(box_, px);
    let mut chart = builder(x, y)?;
    let fmt = |v: &f64| tick_label(*v);
    chart
        .configure_mesh()
        .x_desc("x (m)")
        .y_desc("y (m)")
        .label_style(text(label_size))
        .axis_desc_style(text(label_size))
        .x_label_formatter(&fmt)
        .y_label_formatter(&fmt)
        .bold_line_style(RGBColor(220, 220, 220))
        .light_line_style(RGBColor(243, 243, 243))
        .draw()
        .map_err(draw_err)?;
    chart
        .draw_series(std::iter::once(Rectangle::new(
            [(arena.x_min, arena.y_min), (arena.x_max, arena.y_max)],
            BLACK.stroke_width(2),
        )))
        .map_err(draw_err)?;
    Ok((chart, scale))
}

/// An axis label with one decimal, never "-0.0".
fn tick_label(v: f64) -> String {
    let rounded = (v * 10.0).round() / 10.0;
    format!("{:.1}", if rounded == 0.0 { 0.0 } else { rounded })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_labels_have_no_negative_zero() {
        assert_eq!(tick_label(-0.0), "0.0");
        assert_eq!(tick_label(-0.000_01), "0.0");
        assert_eq!(tick_label(-0.4), "-0.4");
        assert_eq!(tick_label(1.25), "1.3");
    }

    #[test]
    fn bounds_cover_arena_and_points() {
        let b = bounds(&Arena::default(), [[2.0, 0.0], [0.0, -1.5]]);
        assert!(b[0][0] < -1.6 && b[1][0] > 2.0);
        assert!(b[0][1] < -1.5 && b[1][1] > 1.0);
    }

    #[test]
    fn equal_aspect_grows_the_short_side() {
        let (x, y, s) = equal_aspect([[-1.0, -1.0], [1.0, 1.0]], (401, 201));
        // Height limits: 200 steps over 2 m.
        assert!((s - 100.0).abs() < 1e-9);
        assert!((x[1] - x[0] - 4.0).abs() < 1e-9);
        assert!((y[1] - y[0] - 2.0).abs() < 1e-9);
    }

    #[test]
    fn chart_has_equal_metres_on_both_axes() {
        super::super::ensure_font();
        let (w, h) = (900u32, 500u32);
        let mut buf = vec![255u8; (w * h * 3) as usize];
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        let (chart, scale) = metre_chart(&root, &Arena::default(), [], 16.0).expect("chart");
        let o = chart.backend_coord(&(0.0, 0.0));
        let p = chart.backend_coord(&(1.0, 1.0));
        let (dx, dy) = ((p.0 - o.0).abs(), (p.1 - o.1).abs());
        assert!((dx - dy).abs() <= 1, "1 m is {dx} px across but {dy} px up");
        assert!((f64::from(dx) - scale).abs() <= 1.0);
        // y grows upwards.
        assert!(p.1 < o.1);
    }
}
