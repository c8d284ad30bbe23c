//! The HTTP API of the sketch page.
//!
//! | route | what |
//! |---|---|
//! | `GET /`, `/app.js`, `/arena.js`, `/style.css`, `/favicon.png` (`.ico`) | the page (embedded) |
//! | `GET /api/config` | robots, arena, margin, study mode |
//! | `POST /api/preview?targets=corners\|strokes` | drawing (PNG) -> targets and graph, nothing moves |
//! | `POST /api/form?upright=true&targets=...` | drawing (PNG) -> the swarm re-forms from where it stands |
//! | `POST /api/text` | `{"text": "GT"}` -> the text set as `plan --text` sets it, a PNG (see `text_route`) |
//! | `POST /api/path`, `/api/drag` | the formed shape travels along a drawn path, or follows a drag (see `motion_routes`) |
//! | `GET /api/formation` | the formation in force, the drawing's placement (rotation, translation) and outline |
//! | `GET /api/report` | the report of the newest formation that formed or ended (rotation and translation of the realized shape) |
//! | `GET /api/stream` | server-sent events: a `frame` per simulation step that changes what the page shows |
//! | `POST /api/study/start`, `/api/study/answers`, `GET /api/study/participant` | study mode (see `study_routes`) |
//!
//! Every `POST` must come from the page itself and carry its content type
//! (`image/png` or `image/jpeg`, `application/json` for the study routes
//! and `/api/text`);
//! see [`router`]. At most [`MAX_CONCURRENT_PLANS`] drawings are planned at
//! once (see [`plan_blocking`]).

use super::api_error::ApiError;
use super::recordings::Drawing;
use super::state::AppState;
use super::swarm::SwarmCommand;
use super::upload::{DrawOptions, Plan, plan_upload};
use super::{
    MAX_BODY_BYTES, MAX_CONCURRENT_PLANS, assets, motion_routes, study_routes, text_route,
};
use axum::Router;
use axum::body::Bytes;
use axum::extract::rejection::{BytesRejection, QueryRejection};
use axum::extract::{DefaultBodyLimit, Query, Request, State};
use axum::http::{HeaderMap, HeaderName, StatusCode, header};
use axum::middleware::{self, Next};
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use std::convert::Infallible;
use std::sync::Arc;
use std::time::Duration;
use tokio::sync::oneshot;
use tokio_stream::StreamExt;
use tokio_stream::wrappers::WatchStream;

/// The router of the page and its API.
///
/// **Only the page itself may change anything** (cross-site request
/// forgery): any web page the user visits could otherwise POST to this
/// server and move the robots or add study participants. Every request
/// that is not `GET`/`HEAD`/`OPTIONS` (today `/api/preview`, which costs
/// CPU, `/api/form` and `/api/study/*`) is refused with 403 when
///
/// - its `Origin` is not the page's own, `http://<Host>` (the Host it was
///   sent to, which [`check_host`] has already accepted), or
/// - its `Sec-Fetch-Site` is not `same-origin` or `none`.
///
/// A request with neither header (curl, a script) is accepted, and each of
/// those routes then requires its content type: `image/png` or
/// `image/jpeg` for a drawing, `application/json` for the study routes
/// (400 otherwise). A browser sends a cross-origin request with one of
/// those types only after a CORS preflight, which this server never
/// grants, and an HTML form cannot send them at all. So from a shell:
///
/// ```text
/// curl -H 'content-type: image/png' --data-binary @drawing.png http://127.0.0.1:8080/api/preview
/// curl -X POST -H 'content-type: application/json' http://127.0.0.1:8080/api/study/start
/// ```
///
/// The page is served over plain HTTP: behind a TLS proxy its origin is
/// `https://...` and the page's own requests would be refused.
pub fn router(app: AppState) -> Router {
    Router::new()
        .route("/", get(assets::index))
        .route("/app.js", get(assets::app_js))
        .route("/arena.js", get(assets::arena_js))
        .route("/style.css", get(assets::style_css))
        .route("/favicon.png", get(assets::favicon))
        .route("/favicon.ico", get(assets::favicon))
        .route("/api/config", get(config))
        .route("/api/preview", post(preview))
        .route("/api/form", post(form))
        .route("/api/text", post(text_route::text))
        .route("/api/path", post(motion_routes::path))
        .route("/api/drag", post(motion_routes::drag))
        .route("/api/formation", get(formation))
        .route("/api/report", get(report))
        .route("/api/stream", get(stream))
        .route("/api/study/start", post(study_routes::start))
        .route("/api/study/answers", post(study_routes::answers))
        .route("/api/study/participant", get(study_routes::participant))
        .fallback(not_found)
        .layer(DefaultBodyLimit::max(MAX_BODY_BYTES))
        .layer(middleware::from_fn(check_origin))
        .layer(middleware::from_fn_with_state(app.clone(), check_host))
        .with_state(app)
}

/// Refuses requests whose Host is not the loopback address the server was
/// bound to: a web page elsewhere cannot reach the robots through a DNS
/// name that resolves to 127.0.0.1 (DNS rebinding).
async fn check_host(State(app): State<AppState>, request: Request, next: Next) -> Response {
    check_host_in(app.hosts.as_deref(), request, next).await
}

/// [`check_host`] for any server: `hosts` are the Host headers accepted
/// (`None`: any, when bound beyond loopback).
pub(super) async fn check_host_in(
    hosts: Option<&[String]>,
    request: Request,
    next: Next,
) -> Response {
    if let Some(hosts) = hosts {
        let host = request
            .headers()
            .get(header::HOST)
            .and_then(|h| h.to_str().ok())
            .unwrap_or("");
        if !hosts.iter().any(|h| h == host) {
            return ApiError::new(
                StatusCode::MISDIRECTED_REQUEST,
                format!("This server answers only at {}", hosts[0]),
            )
            .into_response();
        }
    }
    next.run(request).await
}

/// Refuses a request that changes something unless it comes from the page
/// itself (see [`router`]).
pub(super) async fn check_origin(request: Request, next: Next) -> Response {
    if !request.method().is_safe()
        && let Err(e) = same_origin(request.headers())
    {
        return e.into_response();
    }
    next.run(request).await
}

/// `Ok` unless `Origin` or `Sec-Fetch-Site` says the request was made by
/// another site's page.
fn same_origin(headers: &HeaderMap) -> Result<(), ApiError> {
    let text = |name| {
        headers
            .get(name)
            .map(|v| String::from_utf8_lossy(v.as_bytes()).into_owned())
    };
    let host = text(header::HOST).unwrap_or_default();
    let refused = |why: String| {
        ApiError::new(
            StatusCode::FORBIDDEN,
            format!(
                "This server takes drawings and answers only from its own page: open http://{host}/ and use it there"
            ),
        )
        .with_detail(why)
    };
    if let Some(origin) = text(header::ORIGIN) {
        let own = format!("http://{host}");
        if host.is_empty() || !same_authority(&origin, &own) {
            return Err(refused(format!(
                "the request's Origin `{origin}` is not the page's own, `{own}`"
            )));
        }
    }
    if let Some(site) = text(HeaderName::from_static("sec-fetch-site"))
        && !matches!(site.trim(), "same-origin" | "none")
    {
        return Err(refused(format!(
            "the browser says the request came from another page (Sec-Fetch-Site: {site})"
        )));
    }
    Ok(())
}

/// Two `http://host[:port]` origins are the same, ignoring case and the
/// default port 80.
fn same_authority(a: &str, b: &str) -> bool {
    let norm = |s: &str| {
        let s = s.trim().to_ascii_lowercase();
        match s.strip_suffix(":80") {
            Some(base) => base.to_string(),
            None => s,
        }
    };
    norm(a) == norm(b)
}

/// The content types of a drawing.
pub const DRAWING_TYPES: &[&str] = &["image/png", "image/jpeg"];

/// The content type of the study routes.
pub const JSON_TYPES: &[&str] = &["application/json"];

/// Refuses a request (400, `error` as the sentence) whose `Content-Type`
/// is not one of `accepted` (parameters such as `; charset=utf-8` aside).
pub fn require_content_type(
    headers: &HeaderMap,
    accepted: &[&str],
    error: &str,
) -> Result<(), ApiError> {
    let sent = headers
        .get(header::CONTENT_TYPE)
        .map(|v| String::from_utf8_lossy(v.as_bytes()).into_owned());
    let essence = sent
        .as_deref()
        .and_then(|t| t.split(';').next())
        .map(|t| t.trim().to_ascii_lowercase());
    if essence.is_some_and(|t| accepted.contains(&t.as_str())) {
        return Ok(());
    }
    Err(ApiError::bad_request(error).with_detail(format!(
        "the request's content type is {}, not {}",
        sent.map_or("missing".into(), |t| format!("`{t}`")),
        accepted.join(" or ")
    )))
}

/// The sentence for an upload that is not sent as a drawing.
const NOT_A_DRAWING: &str =
    "The upload is not a PNG or JPEG drawing: reload the page and draw again";

/// The sentence when every planning permit is taken.
pub const BUSY: &str = "The server is busy planning other drawings: try again in a moment";

pub(super) async fn not_found() -> ApiError {
    ApiError::new(
        StatusCode::NOT_FOUND,
        "There is nothing here: open the page at /",
    )
}

async fn config(State(app): State<AppState>) -> axum::Json<serde_json::Value> {
    axum::Json(app.config.clone())
}

/// Plans an upload on a blocking thread (image processing takes tens of
/// milliseconds of CPU, a large image much more), at most
/// [`MAX_CONCURRENT_PLANS`] at once: when every permit is taken the answer
/// is 503 ([`BUSY`]) at once, not a place in an unbounded queue. The
/// permit goes with the blocking work, so a client that hangs up does not
/// free it before the decode ends.
pub async fn plan_blocking(
    app: &AppState,
    bytes: Bytes,
    options: &DrawOptions,
) -> Result<Plan, ApiError> {
    let permit = Arc::clone(&app.planning).try_acquire_owned().map_err(|_| {
        ApiError::unavailable(BUSY).with_detail(format!(
            "all {MAX_CONCURRENT_PLANS} planning slots are in use"
        ))
    })?;
    let planner = options.apply(&app.planner)?;
    tokio::task::spawn_blocking(move || {
        let plan = plan_upload(&bytes, &planner);
        drop(permit);
        plan
    })
    .await
    .map_err(|e| {
        ApiError::new(
            StatusCode::INTERNAL_SERVER_ERROR,
            format!("The planner failed ({e}): this is a bug, please report it"),
        )
    })?
}

/// The drawing's options from the query string, or why they cannot be read.
fn draw_options(
    query: Result<Query<DrawOptions>, QueryRejection>,
) -> Result<DrawOptions, ApiError> {
    query.map(|Query(q)| q).map_err(|e| {
        ApiError::bad_request("The drawing's options could not be read: reload the page")
            .with_detail(e.body_text())
    })
}

async fn preview(
    State(app): State<AppState>,
    query: Result<Query<DrawOptions>, QueryRejection>,
    headers: HeaderMap,
    body: Result<Bytes, BytesRejection>,
) -> Result<axum::Json<Plan>, ApiError> {
    let options = draw_options(query)?;
    let bytes = body?;
    require_content_type(&headers, DRAWING_TYPES, NOT_A_DRAWING)?;
    Ok(axum::Json(plan_blocking(&app, bytes, &options).await?))
}

async fn form(
    State(app): State<AppState>,
    query: Result<Query<DrawOptions>, QueryRejection>,
    headers: HeaderMap,
    body: Result<Bytes, BytesRejection>,
) -> Result<axum::Json<serde_json::Value>, ApiError> {
    let options = draw_options(query)?;
    let bytes = body?;
    // In study mode every drawing belongs to a participant; the lock keeps
    // one participant's drawings in order.
    let participant = match &app.study {
        Some(study) => Some(study_routes::participant_of(study, &headers)?),
        None => None,
    };
    require_content_type(&headers, DRAWING_TYPES, NOT_A_DRAWING)?;
    let mut guard = match &participant {
        Some(p) => Some(p.lock().await),
        None => None,
    };
    if guard.as_ref().is_some_and(|p| p.answered) {
        return Err(ApiError::new(
            StatusCode::CONFLICT,
            "This participant already answered the questionnaire: press Next participant",
        ));
    }
    let plan = plan_blocking(&app, bytes.clone(), &options).await?;
    let files = guard.as_ref().map(|p| p.next_files());
    let (reply, answer) = oneshot::channel();
    app.commands
        .send(SwarmCommand::Form {
            targets: plan.targets.clone(),
            outline: plan.outline.clone(),
            upright: options.upright,
            drawing: Box::new(Drawing {
                image: bytes.to_vec(),
                planner: options.apply(&app.planner)?,
                upright: options.upright,
            }),
            report: files.as_ref().map(|f| f.run.clone()),
            reply,
        })
        .map_err(|_| ApiError::unavailable("The robots are shutting down: restart the server"))?;
    let formed = tokio::time::timeout(Duration::from_secs(30), answer)
        .await
        .map_err(|_| {
            ApiError::unavailable("The robots did not answer within 30 s: press Done again")
        })?
        .map_err(|_| ApiError::unavailable("The robots are shutting down: restart the server"))??;
    let mut out = serde_json::json!({
        "epoch": formed.epoch,
        "upright": options.upright,
        "plan": plan,
        "formation": formed.formation,
        "placement": formed.view["placement"],
        "outline": formed.view["outline"],
    });
    if let Some(p) = guard.as_mut() {
        let files = p
            .save_drawing(&bytes, &out)
            .map_err(|e| ApiError::new(StatusCode::INTERNAL_SERVER_ERROR, e.to_string()))?;
        out["drawing"] = files.number.into();
    }
    Ok(axum::Json(out))
}

/// The report of the newest formation that formed or ended (null before).
async fn report(State(app): State<AppState>) -> Response {
    let json = app.live.borrow().report.to_string();
    ([(header::CONTENT_TYPE, "application/json")], json).into_response()
}

async fn formation(State(app): State<AppState>) -> Response {
    let json = app.live.borrow().formation.to_string();
    ([(header::CONTENT_TYPE, "application/json")], json).into_response()
}

/// One `frame` event per simulation step; a page that falls behind gets
/// the newest frame, not a queue. The stream ends when the server stops.
async fn stream(
    State(app): State<AppState>,
) -> Sse<impl tokio_stream::Stream<Item = Result<Event, Infallible>>> {
    let frames = WatchStream::new(app.live.clone())
        .map(|live| Ok(Event::default().event("frame").data(live.frame.as_str())));
    Sse::new(frames).keep_alive(KeepAlive::new().interval(Duration::from_secs(5)))
}

#[cfg(test)]
mod tests;
