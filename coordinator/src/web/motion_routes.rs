//! The page's routes that move the formed shape (`web/travel.rs`):
//!
//! | route | what |
//! |---|---|
//! | `POST /api/path` | `{"points": [[x, y], ...], "speed": 0.1}` (arena metres) -> the shape travels along it; answers the path it follows |
//! | `POST /api/drag` | `{"offset": [x, y], "turn": rad, "release": false}` -> the shape goes there (offset and turn about its placed centroid); answers the pose kept off the walls |
//!
//! Both are JSON (`application/json`), from the page itself (the router's
//! origin check), and refused with a sentence when the shape has not
//! formed or the path cannot be followed.

use super::api_error::ApiError;
use super::routes::{JSON_TYPES, require_content_type};
use super::state::AppState;
use super::swarm::SwarmCommand;
use super::travel::{DragRequest, PathRequest};
use axum::body::Bytes;
use axum::extract::State;
use axum::extract::rejection::BytesRejection;
use axum::http::HeaderMap;
use serde::de::DeserializeOwned;
use std::time::Duration;
use tokio::sync::oneshot;

/// The sentence for a body that is not the JSON the route takes.
const NOT_JSON: &str =
    "The request is not the JSON this route takes: reload the page and try again";

/// Reads a JSON body of type `T`, or says why not.
fn json_body<T: DeserializeOwned>(
    headers: &HeaderMap,
    body: Result<Bytes, BytesRejection>,
) -> Result<T, ApiError> {
    let bytes = body?;
    require_content_type(headers, JSON_TYPES, NOT_JSON)?;
    serde_json::from_slice(&bytes)
        .map_err(|e| ApiError::bad_request(NOT_JSON).with_detail(e.to_string()))
}

/// Hands `command` (built around its reply channel) to the swarm thread
/// and waits for the answer.
async fn ask(
    app: &AppState,
    command: impl FnOnce(oneshot::Sender<Result<serde_json::Value, ApiError>>) -> SwarmCommand,
) -> Result<axum::Json<serde_json::Value>, ApiError> {
    let (reply, answer) = oneshot::channel();
    app.commands
        .send(command(reply))
        .map_err(|_| ApiError::unavailable("The robots are shutting down: restart the server"))?;
    let answer = tokio::time::timeout(Duration::from_secs(10), answer)
        .await
        .map_err(|_| ApiError::unavailable("The robots did not answer within 10 s: try again"))?
        .map_err(|_| ApiError::unavailable("The robots are shutting down: restart the server"))??;
    Ok(axum::Json(answer))
}

/// `POST /api/path`: Go.
pub async fn path(
    State(app): State<AppState>,
    headers: HeaderMap,
    body: Result<Bytes, BytesRejection>,
) -> Result<axum::Json<serde_json::Value>, ApiError> {
    let request: PathRequest = json_body(&headers, body)?;
    ask(&app, |reply| SwarmCommand::Travel { request, reply }).await
}

/// `POST /api/drag`: the hand moved (or let go of) the shape.
pub async fn drag(
    State(app): State<AppState>,
    headers: HeaderMap,
    body: Result<Bytes, BytesRejection>,
) -> Result<axum::Json<serde_json::Value>, ApiError> {
    let request: DragRequest = json_body(&headers, body)?;
    ask(&app, |reply| SwarmCommand::Drag { request, reply }).await
}
