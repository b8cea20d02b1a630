//! The layers both routers share: request ids and their log spans.

use axum::body::Body;
use axum::Router;
use tower::ServiceBuilder;
use tower_http::request_id::{MakeRequestUuid, PropagateRequestIdLayer, SetRequestIdLayer};
use tower_http::trace::{DefaultOnResponse, TraceLayer};
use tracing::Level;

/// The span every log line of a request is written in: its request id
/// (the client's `x-request-id`, or a fresh UUID), method and path.
pub(crate) fn request_span(req: &axum::http::Request<Body>) -> tracing::Span {
    let id = req
        .headers()
        .get("x-request-id")
        .and_then(|v| v.to_str().ok())
        .unwrap_or("");
    tracing::info_span!("request", id, method = %req.method(), path = %req.uri().path())
}

/// Gives every request an `x-request-id` (echoed in the response) and a
/// span carrying it.
pub(crate) fn with_request_ids(router: Router, log_responses: bool) -> Router {
    let trace = TraceLayer::new_for_http()
        .make_span_with(request_span)
        .on_response(DefaultOnResponse::new().level(if log_responses {
            Level::INFO
        } else {
            Level::DEBUG
        }));
    router.layer(
        ServiceBuilder::new()
            .layer(SetRequestIdLayer::x_request_id(MakeRequestUuid))
            .layer(trace)
            .layer(PropagateRequestIdLayer::x_request_id()),
    )
}
