//! The sketch page in replay mode (`coordinator replay RUN.mcap`): a
//! recording played back in the browser with the live view's own drawing
//! (`arena.js`), play and pause, speeds from 0.25x to 8x, a time scrubber
//! with the faults and re-plans marked, and the run's report beside it.
//!
//! | route | what |
//! |---|---|
//! | `GET /`, `/replay.js`, `/arena.js`, `/style.css`, `/replay.css`, `/favicon.png` (`.ico`) | the page (embedded) |
//! | `GET /api/config` | `"mode": "replay"`, the arena, the recording's name |
//! | `GET /api/replay` | the recording ([`super::replay_view::replay_json`]) |
//!
//! Nothing here changes anything; the server binds to loopback unless
//! `--bind` says otherwise (and then warns, as `serve` does), and a
//! loopback server answers only to its own Host names (DNS rebinding).

use super::routes::{check_host_in, check_origin, not_found};
use super::{Listening, ServeError, assets, listen, replay_view, serve_router, stop_on_signals};
use crate::replay::Timeline;
use axum::Router;
use axum::extract::{Request, State};
use axum::http::header;
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use std::net::SocketAddr;
use std::sync::Arc;
use std::time::Duration;

/// What the replay server holds: the answers, made once.
struct ReplayApp {
    config: String,
    replay: String,
    hosts: Option<Vec<String>>,
}

type ReplayState = Arc<ReplayApp>;

fn json(body: &str) -> Response {
    (
        [
            (header::CONTENT_TYPE, "application/json"),
            (header::CACHE_CONTROL, "no-cache"),
        ],
        body.to_string(),
    )
        .into_response()
}

async fn config(State(app): State<ReplayState>) -> Response {
    json(&app.config)
}

async fn replay(State(app): State<ReplayState>) -> Response {
    json(&app.replay)
}

async fn check_host(State(app): State<ReplayState>, request: Request, next: Next) -> Response {
    check_host_in(app.hosts.as_deref(), request, next).await
}

fn router(app: ReplayState) -> Router {
    Router::new()
        .route("/", get(assets::replay_index))
        .route("/replay.js", get(assets::replay_js))
        .route("/arena.js", get(assets::arena_js))
        .route("/style.css", get(assets::style_css))
        .route("/replay.css", get(assets::replay_css))
        .route("/favicon.png", get(assets::favicon))
        .route("/favicon.ico", get(assets::favicon))
        .route("/api/config", get(config))
        .route("/api/replay", get(replay))
        .fallback(not_found)
        .layer(middleware::from_fn(check_origin))
        .layer(middleware::from_fn_with_state(app.clone(), check_host))
        .with_state(app)
}

/// What the page reads from `GET /api/config` in replay mode.
fn page_config(tl: &Timeline, name: &str) -> serde_json::Value {
    let arena = tl.arena();
    serde_json::json!({
        "mode": "replay",
        "recording": name,
        "robots": tl.robots,
        "arena": [arena.width(), arena.height()],
        "margin": planner::scaling::DEFAULT_MARGIN,
        "robot_diameter_m": swarm_msgs::RobotSpec::default().diameter,
    })
}

/// Serves `tl` (named `name` on the page) on `bind` until SIGINT/SIGTERM.
/// `on_ready` gets the bound address once the page can be opened.
pub fn serve_replay(
    tl: &Timeline,
    name: &str,
    bind: SocketAddr,
    on_ready: impl FnOnce(SocketAddr),
) -> Result<(), ServeError> {
    let Listening {
        listener,
        addr,
        hosts,
    } = listen(
        bind,
        "replay page",
        "see this recording (every robot's path, the sketch, the report)",
    )?;
    let app = Arc::new(ReplayApp {
        config: page_config(tl, name).to_string(),
        replay: replay_view::replay_json(tl).to_string(),
        hosts,
    });
    let stop = stop_on_signals()?;
    // Open pages keep their connections: give them a moment.
    serve_router(listener, router(app), &stop, Duration::from_secs(2), || {
        on_ready(addr)
    })
}
