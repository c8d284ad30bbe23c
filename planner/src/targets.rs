//! The image half of the planner in one call: sketch `I` -> LoG edges ->
//! Shi-Tomasi corners -> workspace metres -> `d_min` filter -> at most `N`
//! targets `Q` (docs/method.md#pipeline); or, in the stroke mode
//! ([`TargetMode::Strokes`], [`crate::strokes`]), the corners and then
//! points along the strokes.

use super::corners::{Corner, CornerError, CornerParams, DetectError, log_corners};
use super::d_min::{DEFAULT_D_MIN, SeparationError, min_separation};
use super::edges::{DEFAULT_SIGMA, EdgeError, Grid};
use super::scaling::{DEFAULT_MARGIN, PixelToWorkspace, ScalingError};
use super::sketch::{DecodeError, DecodeLimits, decode};
pub use super::strokes::TargetMode;
use super::strokes::{fill_along_strokes, ink_points, stroke_corners};
use image::GrayImage;
use swarm_msgs::Arena;
use swarm_msgs::Vec2;
use thiserror::Error;

/// Default `N`: the paper's largest swarm, 20 robots.
pub const DEFAULT_MAX_TARGETS: usize = 20;

/// A canvas whose darkest and lightest pixels differ by less than this many
/// grey levels (of 255) has no stroke that can be told from the background.
pub const MIN_STROKE_CONTRAST: u8 = 32;

/// Everything [`extract_targets`] needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TargetParams {
    /// Gaussian scale of the LoG, pixels (default [`DEFAULT_SIGMA`]).
    pub sigma: f32,
    /// Shi-Tomasi parameters (pixels).
    pub corners: CornerParams,
    /// Minimum spacing between targets, metres (default 0.35, the paper's).
    pub d_min: f64,
    /// `N`: at most this many targets (default 20).
    pub max_targets: usize,
    /// The arena the sketch is scaled into.
    pub arena: Arena,
    /// Clearance kept free of targets along every wall, metres.
    pub margin: f64,
    /// Corners only (the paper's), or corners and points along the strokes.
    pub mode: TargetMode,
}

impl Default for TargetParams {
    fn default() -> Self {
        TargetParams {
            sigma: DEFAULT_SIGMA,
            corners: CornerParams::default(),
            d_min: DEFAULT_D_MIN,
            max_targets: DEFAULT_MAX_TARGETS,
            arena: Arena::default(),
            margin: DEFAULT_MARGIN,
            mode: TargetMode::Corners,
        }
    }
}

/// The result of [`extract_targets`].
#[derive(Debug, Clone, PartialEq)]
pub struct Extraction {
    /// The LoG response (for figures).
    pub log: Grid,
    /// All Shi-Tomasi corners, pixels, strongest first.
    pub corners: Vec<Corner>,
    /// The targets `Q`, metres, strongest first; `1 <= n <= N`, pairwise at
    /// least `d_min` apart.
    pub targets: Vec<Vec2>,
    /// For each corner target (the first `target_corner.len()` targets),
    /// the index of its corner in [`Extraction::corners`]; the targets
    /// after them are points along the strokes ([`TargetMode::Strokes`]).
    pub target_corner: Vec<usize>,
    /// The pixel-to-metre scaling used.
    pub transform: PixelToWorkspace,
}

/// Why no targets could be extracted, phrased for the person who drew.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ExtractError {
    /// All (or nearly all) light pixels.
    #[error("Draw something first: the canvas is empty")]
    EmptyCanvas,
    /// Uniformly dark (or uniformly grey) canvas.
    #[error(
        "No strokes can be told apart: the canvas is uniformly dark; draw dark strokes on a light background"
    )]
    NoStrokes,
    /// The drawing produced no corner at all.
    #[error("No corners found in the drawing: draw lines with clear ends or corners")]
    NoCorners,
    /// `d_min` not finite and positive.
    #[error(
        "minimum target spacing d_min = {0} m is not usable: give a finite distance > 0 m (the paper uses 0.35)"
    )]
    InvalidDMin(f64),
    /// `max_targets == 0`.
    #[error("the number of targets N must be at least 1: give the number of robots available")]
    ZeroMaxTargets,
    /// Bad sigma.
    #[error(transparent)]
    Edges(#[from] EdgeError),
    /// Bad corner parameters.
    #[error(transparent)]
    Corners(#[from] CornerError),
    /// Bad arena or margin.
    #[error(transparent)]
    Scaling(#[from] ScalingError),
}

/// Why a sketch gave no targets: its bytes are not a usable image, or the
/// image holds nothing the planner can form.
#[derive(Debug, Error)]
pub enum SketchError {
    #[error(transparent)]
    Decode(#[from] DecodeError),
    #[error(transparent)]
    Extract(#[from] ExtractError),
}

/// The planner's first entry point: a sketch as PNG or JPEG bytes (from a
/// file, an upload or the bundled demo) -> the grey canvas ([`decode`],
/// within `limits`) -> its targets `Q` ([`extract_targets`]).
pub fn sketch_to_targets(
    bytes: &[u8],
    limits: &DecodeLimits,
    params: &TargetParams,
) -> Result<(GrayImage, Extraction), SketchError> {
    let gray = decode(bytes, limits)?;
    let extraction = extract_targets(&gray, params)?;
    Ok((gray, extraction))
}

/// Extracts the formation targets `Q` from a grey sketch (dark strokes on
/// light paper, as [`decode`] returns).
///
/// Steps: check parameters; refuse blank canvases; LoG with `sigma` and
/// Shi-Tomasi corners in one pass ([`log_corners`]; capped at
/// `corners.max_corners`, so a dense scribble is fine); scale to metres ([`PixelToWorkspace::fit`]); greedy `d_min` filter
/// in corner-strength order; at most `max_targets`.
///
/// In the stroke mode ([`TargetMode::Strokes`]) the corners are kept
/// closer ([`crate::strokes::corner_spacing`]) and the ink is then
/// filled by farthest-point sampling, `d_min` apart, up to `max_targets`.
///
/// A single dot gives one target (a point's blob has one strongest corner
/// and everything else lies within `d_min` of it at normal scales); deciding
/// what to do with `n = 1` is the graph stage's job.
pub fn extract_targets(
    gray: &GrayImage,
    params: &TargetParams,
) -> Result<Extraction, ExtractError> {
    if !(params.d_min.is_finite() && params.d_min > 0.0) {
        return Err(ExtractError::InvalidDMin(params.d_min));
    }
    if params.max_targets == 0 {
        return Err(ExtractError::ZeroMaxTargets);
    }
    params.corners.validate()?;
    let transform =
        PixelToWorkspace::fit(gray.width(), gray.height(), &params.arena, params.margin)?;
    check_contrast(gray)?;
    let (log, corners) = log_corners(gray, params.sigma, &params.corners).map_err(|e| match e {
        DetectError::Edges(e) => ExtractError::Edges(e),
        DetectError::Corners(e) => ExtractError::Corners(e),
    })?;
    if corners.is_empty() {
        return Err(ExtractError::NoCorners);
    }
    let points: Vec<Vec2> = corners
        .iter()
        .map(|c| transform.apply(c.x as f64, c.y as f64))
        .collect();
    let separation_error = |e| match e {
        SeparationError::InvalidDMin(d) => ExtractError::InvalidDMin(d),
        SeparationError::ZeroMaxPoints => ExtractError::ZeroMaxTargets,
        // Pixel positions scaled by a finite factor are finite.
        SeparationError::NonFinitePoint { .. } => ExtractError::NoCorners,
    };
    let (target_corner, targets) = match params.mode {
        TargetMode::Corners => {
            let kept = min_separation(&points, params.d_min, params.max_targets)
                .map_err(separation_error)?;
            let targets = kept.iter().map(|&i| points[i]).collect();
            (kept, targets)
        }
        TargetMode::Strokes => {
            let kept = stroke_corners(&points, params.d_min, params.max_targets)
                .map_err(separation_error)?;
            let mut targets: Vec<Vec2> = kept.iter().map(|&i| points[i]).collect();
            let ink = ink_points(gray, &transform);
            let fill = fill_along_strokes(&ink, &targets, params.d_min, params.max_targets);
            targets.extend(fill);
            (kept, targets)
        }
    };
    Ok(Extraction {
        log,
        corners,
        targets,
        target_corner,
        transform,
    })
}

/// Refuses canvases without distinguishable strokes.
fn check_contrast(gray: &GrayImage) -> Result<(), ExtractError> {
    let (lo, hi) = gray
        .as_raw()
        .iter()
        .fold((u8::MAX, u8::MIN), |(lo, hi), &v| (lo.min(v), hi.max(v)));
    if hi.saturating_sub(lo) >= MIN_STROKE_CONTRAST {
        return Ok(());
    }
    if lo >= 128 {
        Err(ExtractError::EmptyCanvas)
    } else {
        Err(ExtractError::NoStrokes)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Luma;

    fn canvas() -> GrayImage {
        GrayImage::from_pixel(320, 200, Luma([255]))
    }

    #[test]
    fn blank_and_dark_canvases_are_explained() {
        let p = TargetParams::default();
        let err = extract_targets(&canvas(), &p).unwrap_err();
        assert_eq!(err, ExtractError::EmptyCanvas);
        assert_eq!(err.to_string(), "Draw something first: the canvas is empty");
        let black = GrayImage::from_pixel(320, 200, Luma([0]));
        assert_eq!(extract_targets(&black, &p), Err(ExtractError::NoStrokes));
        // Faint JPEG-like noise on white is still empty.
        let mut noisy = canvas();
        noisy.put_pixel(10, 10, Luma([240]));
        assert_eq!(extract_targets(&noisy, &p), Err(ExtractError::EmptyCanvas));
    }

    #[test]
    fn single_dot_gives_one_target() {
        let mut img = canvas();
        imageproc::drawing::draw_filled_circle_mut(&mut img, (100, 60), 5, Luma([0]));
        let ex = extract_targets(&img, &TargetParams::default()).unwrap();
        assert_eq!(ex.targets.len(), 1);
        let (px, py) = ex.transform.invert(ex.targets[0]);
        assert!(
            (px - 100.0).abs() < 12.0 && (py - 60.0).abs() < 12.0,
            "{px} {py}"
        );
    }

    #[test]
    fn parameters_are_checked() {
        let mut img = canvas();
        imageproc::drawing::draw_filled_circle_mut(&mut img, (100, 60), 5, Luma([0]));
        let d = TargetParams::default();
        for bad in [0.0, -0.35, f64::NAN, f64::INFINITY] {
            let p = TargetParams { d_min: bad, ..d };
            assert!(matches!(
                extract_targets(&img, &p),
                Err(ExtractError::InvalidDMin(_))
            ));
        }
        let p = TargetParams {
            max_targets: 0,
            ..d
        };
        assert_eq!(extract_targets(&img, &p), Err(ExtractError::ZeroMaxTargets));
        let p = TargetParams { sigma: -1.0, ..d };
        assert!(matches!(
            extract_targets(&img, &p),
            Err(ExtractError::Edges(_))
        ));
        let p = TargetParams { margin: 5.0, ..d };
        assert!(matches!(
            extract_targets(&img, &p),
            Err(ExtractError::Scaling(_))
        ));
    }

    #[test]
    fn targets_are_spaced_capped_and_indexed() {
        let mut img = canvas();
        for i in 0..12 {
            let x = 20.0 + i as f32 * 25.0;
            imageproc::drawing::draw_line_segment_mut(
                &mut img,
                (x, 20.0),
                (x + 10.0, 180.0),
                Luma([0]),
            );
        }
        let p = TargetParams {
            d_min: 0.1,
            max_targets: 7,
            ..TargetParams::default()
        };
        let ex = extract_targets(&img, &p).unwrap();
        assert_eq!(ex.targets.len(), 7);
        assert_eq!(ex.target_corner.len(), 7);
        for (i, a) in ex.targets.iter().enumerate() {
            let c = ex.corners[ex.target_corner[i]];
            assert_eq!(*a, ex.transform.apply(c.x as f64, c.y as f64));
            for b in &ex.targets[i + 1..] {
                assert!((a - b).norm() >= 0.1);
            }
        }
        assert!(ex.target_corner.windows(2).all(|w| w[0] < w[1]));
    }

    #[test]
    fn the_stroke_mode_keeps_the_corners_and_fills_the_lines() {
        // An "L" with 1.2 m and 0.8 m arms (200 px per metre at this size).
        let mut img = GrayImage::from_pixel(640, 400, Luma([255]));
        for d in -3i32..=3 {
            for x in 150..=390 {
                img.put_pixel(x, (330 + d) as u32, Luma([0]));
            }
            for y in 170..=330 {
                img.put_pixel((150 + d) as u32, y, Luma([0]));
            }
        }
        let corners = extract_targets(&img, &TargetParams::default()).unwrap();
        let p = TargetParams {
            mode: TargetMode::Strokes,
            ..TargetParams::default()
        };
        let strokes = extract_targets(&img, &p).unwrap();
        let k = strokes.target_corner.len();
        assert!(k >= corners.targets.len(), "{k} corners");
        assert!(
            strokes.targets.len() > k,
            "nothing filled: {:?}",
            strokes.targets
        );
        // Every target on the ink (the pen is 7 px, 0.035 m at this scale).
        let ink = crate::strokes::ink_points(&img, &strokes.transform);
        for t in &strokes.targets {
            let near = ink
                .iter()
                .map(|c| (c - t).norm())
                .fold(f64::INFINITY, f64::min);
            assert!(near < 0.03, "{t:?} is {near} m from the ink");
        }
        // Filled points keep d_min from every other target.
        for (i, a) in strokes.targets.iter().enumerate().skip(k) {
            for (j, b) in strokes.targets.iter().enumerate() {
                if i != j {
                    assert!((a - b).norm() >= p.d_min - 1e-9, "{a:?} {b:?}");
                }
            }
        }
    }
}
