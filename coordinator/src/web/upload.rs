//! A drawing uploaded by the page (PNG or JPEG bytes) to targets `Q` and a
//! rigid graph: the planner's first entry point
//! ([`planner::targets::sketch_to_targets`]) and its graph stage
//! ([`planner::graph::build`], the preview the page draws before Done),
//! with every refusal turned into a sentence the person at the page can act
//! on.

use super::api_error::ApiError;
use planner::formation::FormationParams;
use planner::graph::{GraphError, build};
use planner::sketch::{DecodeError, DecodeLimits};
use planner::targets::{ExtractError, SketchError, TargetMode, TargetParams, sketch_to_targets};
use serde::{Deserialize, Serialize};
use swarm_msgs::{Edge, Vec2};

/// How uploads become targets.
#[derive(Debug, Clone, Copy)]
pub struct Planner {
    pub targets: TargetParams,
    pub formation: FormationParams,
    pub limits: DecodeLimits,
}

impl Planner {
    /// Decode limits for the page: its canvas is about 1100 x 650 pixels, so
    /// anything beyond 4096 pixels a side or the body limit is refused.
    pub fn web_limits() -> DecodeLimits {
        DecodeLimits {
            max_width: 4096,
            max_height: 4096,
            max_decoded_bytes: 64 * 1024 * 1024,
            max_file_bytes: super::MAX_BODY_BYTES as u64,
        }
    }
}

/// The page's choices for one drawing, from the query string
/// (`/api/preview?targets=strokes`, `/api/form?upright=true&targets=corners`).
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DrawOptions {
    /// Place the shape by shifting it only (rotation 0).
    #[serde(default)]
    pub upright: bool,
    /// `corners` or `strokes`; the server's own setting when absent.
    #[serde(default)]
    pub targets: Option<String>,
}

impl DrawOptions {
    /// `planner` with these options' target mode.
    pub fn apply(&self, planner: &Planner) -> Result<Planner, ApiError> {
        let mut p = *planner;
        if let Some(name) = &self.targets {
            p.targets.mode = name.parse::<TargetMode>().map_err(|e| {
                ApiError::bad_request("The drawing's options could not be read: reload the page")
                    .with_detail(e)
            })?;
        }
        Ok(p)
    }
}

/// What a drawing means: the targets and the graph the robots would hold.
#[derive(Debug, Clone, Serialize)]
pub struct Plan {
    /// The targets Q, metres.
    pub targets: Vec<Vec2>,
    /// `[i, j, d_ij]` over target indices.
    pub edges: Vec<Edge>,
    /// `[i, j]`: the pairs of targets the drawn strokes join
    /// ([`super::outline`]), what the page draws by default.
    pub outline: Vec<[usize; 2]>,
}

/// The sentence shown for an image that cannot be read (400).
fn decode_error(e: &DecodeError) -> ApiError {
    let text = match e {
        DecodeError::Empty => "The upload is empty: draw something and press Done again".into(),
        DecodeError::NotAnImage | DecodeError::UnsupportedFormat(_) => {
            "The upload is not a PNG or JPEG drawing: reload the page and draw again".into()
        }
        other => {
            let mut s = other.to_string();
            if let Some(first) = s.get(..1) {
                s = first.to_uppercase() + &s[1..];
            }
            s
        }
    };
    ApiError::bad_request(text).with_detail(e.to_string())
}

/// The sentence shown for a drawing the planner cannot use (422).
fn extract_error(e: &ExtractError) -> ApiError {
    let text = match e {
        ExtractError::EmptyCanvas => "Draw something first".to_string(),
        other => other.to_string(),
    };
    ApiError::drawing(text).with_detail(e.to_string())
}

/// The sentence shown for targets that admit no rigid graph (422).
pub fn graph_error(e: &GraphError) -> ApiError {
    let text = match e {
        GraphError::Collinear { .. } => {
            "This sketch is a straight line: add a bend so the robots can hold its shape"
                .to_string()
        }
        other => other.to_string(),
    };
    ApiError::drawing(text).with_detail(e.to_string())
}

/// Decodes `bytes`, extracts the targets and builds their rigid graph.
pub fn plan_upload(bytes: &[u8], planner: &Planner) -> Result<Plan, ApiError> {
    let (gray, extraction) =
        sketch_to_targets(bytes, &planner.limits, &planner.targets).map_err(|e| match e {
            SketchError::Decode(e) => decode_error(&e),
            SketchError::Extract(e) => extract_error(&e),
        })?;
    let graph =
        build(&extraction.targets, &planner.formation.graph).map_err(|e| graph_error(&e))?;
    let outline = super::outline::outline(&gray, &extraction.transform, &extraction.targets);
    Ok(Plan {
        targets: extraction.targets,
        edges: graph.edges,
        outline,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::web::test_pen::line;
    use axum::http::StatusCode;
    use image::{GrayImage, Luma};

    fn planner() -> Planner {
        Planner {
            targets: TargetParams::default(),
            formation: FormationParams::default(),
            limits: Planner::web_limits(),
        }
    }

    fn png(img: &GrayImage) -> Vec<u8> {
        let mut out = std::io::Cursor::new(Vec::new());
        img.write_to(&mut out, image::ImageFormat::Png).unwrap();
        out.into_inner()
    }

    #[test]
    fn a_blank_canvas_says_draw_something_first() {
        let blank = GrayImage::from_pixel(700, 400, Luma([255]));
        let e = plan_upload(&png(&blank), &planner()).unwrap_err();
        assert_eq!(e.status, StatusCode::UNPROCESSABLE_ENTITY);
        assert_eq!(e.error, "Draw something first");
    }

    #[test]
    fn dashes_on_one_line_ask_for_a_bend() {
        // One straight stroke has two ends, two targets: a formable pair.
        // Three dashes on one line give six targets in a row.
        let mut img = GrayImage::from_pixel(700, 400, Luma([255]));
        for x in [50.0, 280.0, 510.0] {
            line(&mut img, (x, 200.0), (x + 140.0, 200.0));
        }
        let e = plan_upload(&png(&img), &planner()).unwrap_err();
        assert_eq!(
            e.error,
            "This sketch is a straight line: add a bend so the robots can hold its shape"
        );
        assert!(e.detail.contains("within"), "{}", e.detail);
    }

    #[test]
    fn garbage_is_refused_as_a_bad_request() {
        let e = plan_upload(b"hello, not an image", &planner()).unwrap_err();
        assert_eq!(e.status, StatusCode::BAD_REQUEST);
        assert!(e.error.contains("not a PNG or JPEG"), "{}", e.error);
        let e = plan_upload(b"", &planner()).unwrap_err();
        assert_eq!(e.status, StatusCode::BAD_REQUEST);
        // A PNG signature followed by junk: damaged.
        let mut bad = png(&GrayImage::from_pixel(10, 10, Luma([255])));
        bad.truncate(30);
        let e = plan_upload(&bad, &planner()).unwrap_err();
        assert_eq!(e.status, StatusCode::BAD_REQUEST);
        assert!(
            e.error.starts_with("The sketch image is damaged"),
            "{}",
            e.error
        );
    }

    #[test]
    fn the_stroke_mode_fills_the_lines_and_bad_modes_are_named() {
        let mut img = GrayImage::from_pixel(700, 400, Luma([255]));
        line(&mut img, (100.0, 350.0), (350.0, 50.0));
        line(&mut img, (350.0, 50.0), (600.0, 350.0));
        line(&mut img, (600.0, 350.0), (100.0, 350.0));
        let corners = plan_upload(&png(&img), &planner()).unwrap();
        let opts = DrawOptions {
            targets: Some("strokes".into()),
            ..DrawOptions::default()
        };
        let strokes = plan_upload(&png(&img), &opts.apply(&planner()).unwrap()).unwrap();
        assert!(
            strokes.targets.len() > corners.targets.len(),
            "{} vs {}",
            strokes.targets.len(),
            corners.targets.len()
        );
        let bad = DrawOptions {
            targets: Some("dots".into()),
            ..DrawOptions::default()
        };
        let e = bad.apply(&planner()).unwrap_err();
        assert_eq!(e.status, StatusCode::BAD_REQUEST);
        assert!(e.detail.contains("corners or strokes"), "{}", e.detail);
    }

    #[test]
    fn a_triangle_gives_targets_and_a_rigid_graph() {
        let mut img = GrayImage::from_pixel(700, 400, Luma([255]));
        line(&mut img, (100.0, 350.0), (350.0, 50.0));
        line(&mut img, (350.0, 50.0), (600.0, 350.0));
        line(&mut img, (600.0, 350.0), (100.0, 350.0));
        let plan = plan_upload(&png(&img), &planner()).unwrap();
        let n = plan.targets.len();
        assert!(n >= 3, "{n} targets");
        assert!(plan.edges.len() >= 2 * n - 3);
        let json = serde_json::to_value(&plan).unwrap();
        assert_eq!(json["targets"].as_array().unwrap().len(), n);
        assert_eq!(json["targets"][0].as_array().unwrap().len(), 2);
    }
}
