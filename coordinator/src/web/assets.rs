//! The page's files, compiled into the binary: `coordinator serve` needs
//! no internet and no files on disk.

use axum::http::header;
use axum::response::{IntoResponse, Response};

const INDEX_HTML: &str = include_str!("../../assets/web/index.html");
const APP_JS: &str = include_str!("../../assets/web/app.js");
const ARENA_JS: &str = include_str!("../../assets/web/arena.js");
const REPLAY_HTML: &str = include_str!("../../assets/web/replay.html");
const REPLAY_JS: &str = include_str!("../../assets/web/replay.js");
const REPLAY_CSS: &str = include_str!("../../assets/web/replay.css");
const STYLE_CSS: &str = include_str!("../../assets/web/style.css");
const FAVICON_PNG: &[u8] = include_bytes!("../../assets/web/favicon.png");

fn asset(body: &'static str, content_type: &'static str) -> Response {
    (
        [
            (header::CONTENT_TYPE, content_type),
            (header::CACHE_CONTROL, "no-cache"),
            (header::X_CONTENT_TYPE_OPTIONS, "nosniff"),
        ],
        body,
    )
        .into_response()
}

/// The page itself.
pub async fn index() -> Response {
    asset(INDEX_HTML, "text/html; charset=utf-8")
}

/// The page's script.
pub async fn app_js() -> Response {
    asset(APP_JS, "text/javascript; charset=utf-8")
}

/// The arena's drawing, shared by the live page and the replay page.
pub async fn arena_js() -> Response {
    asset(ARENA_JS, "text/javascript; charset=utf-8")
}

/// The replay page (`coordinator replay RUN.mcap`).
pub async fn replay_index() -> Response {
    asset(REPLAY_HTML, "text/html; charset=utf-8")
}

/// The replay page's script.
pub async fn replay_js() -> Response {
    asset(REPLAY_JS, "text/javascript; charset=utf-8")
}

/// The replay page's own style sheet (on top of the page's).
pub async fn replay_css() -> Response {
    asset(REPLAY_CSS, "text/css; charset=utf-8")
}

/// The page's style sheet.
pub async fn style_css() -> Response {
    asset(STYLE_CSS, "text/css; charset=utf-8")
}

/// The page's icon (32 x 32 PNG: three robots in a triangle), also at
/// `/favicon.ico`, where browsers look for one without being told.
pub async fn favicon() -> Response {
    (
        [
            (header::CONTENT_TYPE, "image/png"),
            (header::CACHE_CONTROL, "no-cache"),
            (header::X_CONTENT_TYPE_OPTIONS, "nosniff"),
        ],
        FAVICON_PNG,
    )
        .into_response()
}
