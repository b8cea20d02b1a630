//! Test-only fault injection, compiled with the `fault-injection` feature
//! (the crate's own dev-dependency turns it on): a request carrying
//! `x-gaitplan-fault: panic` makes its handler panic, and
//! `x-gaitplan-fault: panic-in-planner` panics inside the planner task, so
//! that tests can prove both paths of `panics.rs`. Release builds of the
//! binary do not contain this module.

use crate::api::failure::Failure;
use axum::response::{IntoResponse, Response};

/// The test-only fault a request asks for (`x-gaitplan-fault`).
pub fn requested(headers: &axum::http::HeaderMap) -> Option<&str> {
    headers.get("x-gaitplan-fault")?.to_str().ok()
}

/// Test-only: panics in the handler, or in a planner task, when the
/// request asks to.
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
