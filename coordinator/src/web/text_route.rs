//! `POST /api/text`: typed text set as a drawing for the sketch page's
//! text box. The text is rendered by [`planner::text::render_text`], the
//! very function behind `coordinator plan --text` (the bundled DejaVu Sans,
//! black on a white [`planner::text::CANVAS`] of 1280 x 800 px, as large as
//! fits), and answered as that PNG. The page lays it into its drawable
//! rectangle the way the planner scales any sketch (uniformly, centred) and
//! keeps it as the ink of the drawing, so Done forms it like a drawing and
//! the user may draw more strokes on it.
//!
//! Body: `{"text": "GT"}` (`application/json`); `\n` breaks lines.

use super::api_error::ApiError;
use super::routes::{BUSY, JSON_TYPES, require_content_type};
use super::state::AppState;
use axum::body::Bytes;
use axum::extract::State;
use axum::extract::rejection::BytesRejection;
use axum::http::{HeaderMap, StatusCode, header};
use axum::response::{IntoResponse, Response};
use planner::text::{MAX_CHARS, MAX_LINES, TextError, render_text};
use std::sync::Arc;

/// The sentence for a body that is not `{"text": "..."}`.
const NOT_TEXT: &str =
    "The text box sent something that is not {\"text\": \"...\"}: reload the page and type again";

/// The request's body.
#[derive(Debug, serde::Deserialize)]
struct TextRequest {
    text: String,
}

/// The handler: the text of the JSON body set as a PNG (see the module).
pub async fn text(
    State(app): State<AppState>,
    headers: HeaderMap,
    body: Result<Bytes, BytesRejection>,
) -> Result<Response, ApiError> {
    let bytes = body?;
    require_content_type(&headers, JSON_TYPES, NOT_TEXT)?;
    let request: TextRequest = serde_json::from_slice(&bytes)
        .map_err(|e| ApiError::bad_request(NOT_TEXT).with_detail(e.to_string()))?;
    // Setting the glyphs takes a few milliseconds of CPU: a planning
    // permit keeps a flood of texts from taking every core.
    let permit = Arc::clone(&app.planning)
        .try_acquire_owned()
        .map_err(|_| ApiError::unavailable(BUSY))?;
    let png = tokio::task::spawn_blocking(move || {
        let png = text_png(&request.text);
        drop(permit);
        png
    })
    .await
    .map_err(|e| {
        ApiError::new(
            StatusCode::INTERNAL_SERVER_ERROR,
            format!("Setting the text failed ({e}): this is a bug, please report it"),
        )
    })??;
    Ok(([(header::CONTENT_TYPE, "image/png")], png).into_response())
}

/// `text` set as `coordinator plan --text` sets it, encoded as PNG; a text
/// that cannot be set is refused (422) with a sentence for the text box.
pub fn text_png(text: &str) -> Result<Vec<u8>, ApiError> {
    let img =
        render_text(text).map_err(|e| ApiError::drawing(refusal(&e)).with_detail(e.to_string()))?;
    let mut png = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .map_err(|e| {
            ApiError::new(
                StatusCode::INTERNAL_SERVER_ERROR,
                format!(
                    "The text could not be encoded as PNG ({e}): this is a bug, please report it"
                ),
            )
        })?;
    Ok(png)
}

/// Why a text cannot be set, in the text box's words (the planner's
/// messages name the command-line option).
fn refusal(e: &TextError) -> String {
    match e {
        TextError::Empty => {
            "Type some letters in the text box first (for example GT), then press Write".into()
        }
        TextError::TooLong { chars, lines } => format!(
            "That text has {chars} characters on {lines} lines: at most {MAX_CHARS} characters on {MAX_LINES} lines, or the letters get too small for the robots to spell"
        ),
        TextError::NoGlyph(c) => format!(
            "The robots' font has no letter {c:?}: use letters, digits and punctuation of the Latin, Greek or Cyrillic alphabets"
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_text_is_the_png_plan_text_reads() {
        let png = text_png("GT").unwrap();
        let img = image::load_from_memory(&png).unwrap().to_luma8();
        assert_eq!(img.dimensions(), planner::text::CANVAS);
        let same = render_text("GT").unwrap();
        let differ = img
            .pixels()
            .zip(same.pixels())
            .filter(|(a, b)| a != b)
            .count();
        assert_eq!(differ, 0, "pixels differing from render_text");
        let ink = img.pixels().filter(|p| p.0[0] < 128).count();
        assert!(ink > 10_000, "only {ink} dark pixels for GT");
    }

    #[test]
    fn bad_texts_are_refused_with_the_reason() {
        let cases = [
            ("   ", "Type some letters"),
            (&"W".repeat(MAX_CHARS + 1) as &str, "characters on 1 lines"),
            ("a\nb\nc\nd\ne", "on 5 lines"),
            ("\u{4E2D}", "has no letter"),
        ];
        for (text, says) in cases {
            let Err(e) = text_png(text) else {
                panic!("{text:?} was set as a PNG");
            };
            assert_eq!(e.status, StatusCode::UNPROCESSABLE_ENTITY, "{text:?}");
            assert!(e.error.contains(says), "{text:?}: {}", e.error);
        }
    }
}
