//! The browser viewer: one hand-written page (HTML, CSS and JavaScript
//! under `assets/viewer/`, no build step, no third-party code) compiled into
//! the binary and served at `/`, so it needs no network beyond the service
//! itself and shares its origin, TLS and auth.
//!
//! The page and its two files are public, like `/openapi.json`: they hold no
//! data, and the planner calls they make go to `/v1/*`, which carry the
//! page's token field as the bearer token when auth is on.

use axum::http::header;
use axum::response::IntoResponse;
use axum::routing::get;
use axum::Router;

const INDEX: &str = include_str!("../../assets/viewer/index.html");
const SCRIPT: &str = include_str!("../../assets/viewer/viewer.js");
const STYLE: &str = include_str!("../../assets/viewer/viewer.css");

/// Same-origin only: the page loads nothing from elsewhere and calls only
/// its own server (`data:` for the empty favicon, `blob:` for downloads).
const POLICY: &str = "default-src 'none'; script-src 'self'; style-src 'self'; \
     connect-src 'self'; img-src 'self' data:; base-uri 'none'; form-action 'none'; \
     frame-ancestors 'none'";

fn asset(content_type: &'static str, body: &'static str) -> impl IntoResponse {
    (
        [
            (header::CONTENT_TYPE, content_type),
            (header::CONTENT_SECURITY_POLICY, POLICY),
            (header::X_CONTENT_TYPE_OPTIONS, "nosniff"),
            (header::CACHE_CONTROL, "no-cache"),
        ],
        body,
    )
}

async fn index() -> impl IntoResponse {
    asset("text/html; charset=utf-8", INDEX)
}

async fn script() -> impl IntoResponse {
    asset("text/javascript; charset=utf-8", SCRIPT)
}

async fn style() -> impl IntoResponse {
    asset("text/css; charset=utf-8", STYLE)
}

/// `GET /` and the page's script and style sheet (not API routes, so not in
/// the OpenAPI document).
pub fn router<S: Clone + Send + Sync + 'static>() -> Router<S> {
    Router::new()
        .route("/", get(index))
        .route("/viewer.js", get(script))
        .route("/viewer.css", get(style))
}
