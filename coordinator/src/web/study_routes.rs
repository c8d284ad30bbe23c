//! Study mode's API: a participant is started by the server (which names
//! the directory and hands the page an opaque token), and ends with the ten
//! SUS answers.

use super::api_error::ApiError;
use super::routes::{JSON_TYPES, require_content_type};
use super::state::{AppState, STUDY_TOKEN};
use crate::study::store::{Participant, Study, StudyError};
use axum::body::Bytes;
use axum::extract::State;
use axum::extract::rejection::BytesRejection;
use axum::http::{HeaderMap, StatusCode};
use serde::Deserialize;
use std::sync::Arc;

fn study(app: &AppState) -> Result<&Study, ApiError> {
    app.study.as_ref().ok_or_else(|| {
        ApiError::new(
            StatusCode::NOT_FOUND,
            "Study mode is off: start the server with --study DIR",
        )
    })
}

fn internal(e: StudyError) -> ApiError {
    ApiError::new(StatusCode::INTERNAL_SERVER_ERROR, e.to_string())
}

/// The participant named by the request's token.
pub fn participant_of(
    study: &Study,
    headers: &HeaderMap,
) -> Result<Arc<tokio::sync::Mutex<Participant>>, ApiError> {
    let token = headers
        .get(STUDY_TOKEN)
        .and_then(|v| v.to_str().ok())
        .unwrap_or("");
    study.participant(token).ok_or_else(|| {
        ApiError::new(
            StatusCode::FORBIDDEN,
            "This study session is not known to the server (was it restarted?): reload the page to start again",
        )
    })
}

/// `POST /api/study/start` (content type `application/json`, the body is
/// ignored): a new participant.
pub async fn start(
    State(app): State<AppState>,
    headers: HeaderMap,
) -> Result<axum::Json<serde_json::Value>, ApiError> {
    let study = study(&app)?;
    require_content_type(
        &headers,
        JSON_TYPES,
        "A participant is started from the study page: reload it and press Start",
    )?;
    let (token, id) = study.start_participant().map_err(internal)?;
    Ok(axum::Json(
        serde_json::json!({ "token": token, "participant": id }),
    ))
}

/// `GET /api/study/participant` with the page's token: who the tab's
/// participant is, so a reload carries on where it was (the page keeps the
/// token in the tab's session storage). 403 for a token this server does
/// not know (it was restarted): the page then starts afresh.
pub async fn participant(
    State(app): State<AppState>,
    headers: HeaderMap,
) -> Result<axum::Json<serde_json::Value>, ApiError> {
    let participant = participant_of(study(&app)?, &headers)?;
    let p = participant.lock().await;
    Ok(axum::Json(serde_json::json!({
        "participant": p.id,
        "drawings": p.drawings,
        "answered": p.answered,
    })))
}

/// `s` with its first letter upper-case.
fn capitalized(s: &str) -> String {
    let mut c = s.chars();
    c.next()
        .map_or_else(String::new, |f| f.to_uppercase().chain(c).collect())
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Answers {
    answers: Vec<u8>,
}

/// `POST /api/study/answers` with `{"answers": [r1, ..., r10]}` (content
/// type `application/json`).
pub async fn answers(
    State(app): State<AppState>,
    headers: HeaderMap,
    body: Result<Bytes, BytesRejection>,
) -> Result<axum::Json<serde_json::Value>, ApiError> {
    let participant = participant_of(study(&app)?, &headers)?;
    let body = body?;
    require_content_type(
        &headers,
        JSON_TYPES,
        "The answers could not be read: send them as JSON (content type application/json)",
    )?;
    let parsed: Answers = serde_json::from_slice(&body).map_err(|e| {
        ApiError::bad_request(
            "The answers could not be read: send {\"answers\": [ten whole numbers from 1 to 5]}",
        )
        .with_detail(e.to_string())
    })?;
    let mut p = participant.lock().await;
    let score = p.save_answers(&parsed.answers).map_err(|e| match e {
        StudyError::Answers(_) => ApiError::bad_request(capitalized(&e.to_string())),
        StudyError::AlreadyAnswered => ApiError::new(StatusCode::CONFLICT, e.to_string()),
        other => internal(other),
    })?;
    Ok(axum::Json(serde_json::json!({
        "participant": p.id,
        "sus": score,
        "drawings": p.drawings,
    })))
}
