//! Panic safety: a panic while answering a request becomes an answer (500
//! `internal` with docs/api.md's error body over HTTP, INTERNAL over gRPC) and an
//! error log line in the request's span, never a dropped connection; the
//! server goes on serving. A panic in planner work on the blocking pool is
//! already an `internal` failure (`Shared::run_blocking`); this catches one
//! anywhere else in a handler or middleware.
//!
//! With the `fault-injection` feature (tests only, through the crate's own
//! dev-dependency) a request carrying `x-gaitplan-fault: panic` makes its
//! handler panic, and `x-gaitplan-fault: panic-in-planner` panics inside
//! the planner task, so that tests can prove both paths; release builds of
//! the binary do not contain the hook.

use crate::api::failure::Failure;
use axum::response::{IntoResponse, Response};
use std::any::Any;
use tower_http::catch_panic::CatchPanicLayer;

/// A panic's message, when it has one.
pub fn describe(panic: &(dyn Any + Send)) -> &str {
    panic
        .downcast_ref::<&str>()
        .copied()
        .or_else(|| panic.downcast_ref::<String>().map(String::as_str))
        .unwrap_or("(not a string)")
}

fn http_answer(panic: Box<dyn Any + Send + 'static>) -> Response {
    tracing::error!(panic = describe(&*panic), "handler panicked; answered 500");
    Failure::Internal.into_response()
}

fn grpc_answer(panic: Box<dyn Any + Send + 'static>) -> Response {
    tracing::error!(
        panic = describe(&*panic),
        "handler panicked; answered INTERNAL"
    );
    crate::service::status::grpc(&Failure::Internal)
        .into_http::<axum::body::Body>()
        .into_response()
}

type Handler = fn(Box<dyn Any + Send + 'static>) -> Response;

/// Catches panics on the HTTP listener.
pub fn http_layer() -> CatchPanicLayer<Handler> {
    CatchPanicLayer::custom(http_answer as Handler)
}

/// Catches panics on the gRPC listener.
pub fn grpc_layer() -> CatchPanicLayer<Handler> {
    CatchPanicLayer::custom(grpc_answer as Handler)
}

/// The test-only fault a request asks for (`x-gaitplan-fault`).
#[cfg(feature = "fault-injection")]
pub fn requested(headers: &axum::http::HeaderMap) -> Option<&str> {
    headers.get("x-gaitplan-fault")?.to_str().ok()
}

/// Test-only: panics in the handler, or in a planner task, when the
/// request asks to.
#[cfg(feature = "fault-injection")]
pub async fn inject(
    axum::extract::State(s): axum::extract::State<std::sync::Arc<crate::service::state::Shared>>,
    req: axum::extract::Request,
    next: axum::middleware::Next,
) -> Response {
    match requested(req.headers()) {
        Some("panic") => panic!("injected fault: panic in a handler"),
        Some("panic-in-planner") => {
            let grpc = req
                .headers()
                .get(axum::http::header::CONTENT_TYPE)
                .is_some_and(|v| v.as_bytes().starts_with(b"application/grpc"));
            let result = s
                .run_blocking(s.deadline, |_| -> () {
                    panic!("injected fault: panic in a planner task")
                })
                .await;
            let failure = result.err().unwrap_or(Failure::Internal);
            if grpc {
                crate::service::status::grpc(&failure)
                    .into_http::<axum::body::Body>()
                    .into_response()
            } else {
                failure.into_response()
            }
        }
        _ => next.run(req).await,
    }
}
