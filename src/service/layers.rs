//! The layers both routers share: request ids and their log spans, and
//! the bearer-token check in front of the planner.

use crate::api::failure::Failure;
use crate::service::state::Shared;
use axum::body::Body;
use axum::extract::{Request, State};
use axum::http::header;
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use axum::Router;
use std::sync::Arc;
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

/// HTTP: refuses protected routes without a valid token, 401 with
/// `WWW-Authenticate: Bearer`.
pub(crate) async fn auth_http(State(s): State<Arc<Shared>>, req: Request, next: Next) -> Response {
    if crate::service::auth::http_protected(req.uri().path(), s.auth_metrics)
        && !s.tokens.allows(req.headers())
    {
        let mut response = Failure::Unauthorized.into_response();
        response.headers_mut().insert(
            header::WWW_AUTHENTICATE,
            header::HeaderValue::from_static("Bearer"),
        );
        return response;
    }
    next.run(req).await
}

/// gRPC: refuses Planner calls without a valid token with UNAUTHENTICATED.
pub(crate) async fn auth_grpc(State(s): State<Arc<Shared>>, req: Request, next: Next) -> Response {
    let path = req.uri().path();
    if path.starts_with(crate::service::status::PLANNER_PATH) && !s.tokens.allows(req.headers()) {
        let endpoint = path.to_string();
        let status = crate::service::status::grpc(&Failure::Unauthorized);
        s.metrics.observe(
            "grpc",
            &endpoint,
            "UNAUTHENTICATED",
            std::time::Duration::ZERO,
        );
        tracing::info!(code = "UNAUTHENTICATED", "refused gRPC call");
        return status.into_http();
    }
    next.run(req).await
}
