//! Panic safety: a panic while answering a request becomes an answer (500
//! `internal` with docs/api.md's error body over HTTP, INTERNAL over gRPC) and an
//! error log line in the request's span, never a dropped connection; the
//! server goes on serving. A panic in planner work on the blocking pool is
//! already an `internal` failure (`Shared::run_blocking`); this catches one
//! anywhere else in a handler or middleware.
//!
//! The hooks that prove it are in `faults.rs`, compiled in test builds
//! only.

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
