//! Every refusal the page can get: an HTTP status and a JSON body
//! `{"error": "...", "detail": "..."}` whose `error` is a plain sentence the
//! page shows as it is.

use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use serde::Serialize;

/// A refused request.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct ApiError {
    #[serde(skip)]
    pub status: StatusCode,
    /// What the person at the page should read.
    pub error: String,
    /// The full technical message (the same as `error` when there is none).
    pub detail: String,
}

impl ApiError {
    pub fn new(status: StatusCode, error: impl Into<String>) -> Self {
        let error = error.into();
        Self {
            status,
            detail: error.clone(),
            error,
        }
    }

    pub fn with_detail(mut self, detail: impl Into<String>) -> Self {
        self.detail = detail.into();
        self
    }

    /// 400: the request itself is malformed.
    pub fn bad_request(error: impl Into<String>) -> Self {
        Self::new(StatusCode::BAD_REQUEST, error)
    }

    /// 422: a well-formed drawing the planner cannot use.
    pub fn drawing(error: impl Into<String>) -> Self {
        Self::new(StatusCode::UNPROCESSABLE_ENTITY, error)
    }

    /// 503: the swarm cannot take a formation now.
    pub fn unavailable(error: impl Into<String>) -> Self {
        Self::new(StatusCode::SERVICE_UNAVAILABLE, error)
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        (self.status, axum::Json(&self)).into_response()
    }
}

impl From<axum::extract::rejection::BytesRejection> for ApiError {
    fn from(r: axum::extract::rejection::BytesRejection) -> Self {
        let status = r.status();
        if status == StatusCode::PAYLOAD_TOO_LARGE {
            Self::new(
                status,
                format!(
                    "The upload is larger than {} MiB: send a smaller drawing",
                    super::MAX_BODY_BYTES / (1024 * 1024)
                ),
            )
        } else {
            Self::new(status, format!("The upload could not be read: {r}"))
        }
        .with_detail(r.body_text())
    }
}
