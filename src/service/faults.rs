//! Test-only fault injection, compiled with the `fault-injection` feature
//! (the crate's own dev-dependency turns it on). Release builds of the
//! binary do not contain this module. A request's `x-gaitplan-fault`
//! header (gRPC metadata alike) asks for:
//!
//! - `panic`: its handler panics; `panic-in-planner`: its planner task
//!   panics, so that tests can prove both paths of `panics.rs`;
//! - `hold=N`: its planner work stops at its `N`-th check and waits there,
//!   in its slot, until the test releases it, the server begins to drain,
//!   or nobody waits for the call any more (then it gives up as usual).
//!   The first check is the work's start (`hold=1` waits before any work,
//!   off the planner's thread pool); then every cancellation check (before
//!   each grid point of a plan, candidate of a design, SQP iteration or
//!   batch line) counts, and a hold there keeps the pool's threads too.
//!   Work slow by construction, so that cancellation, shedding, deadlines
//!   and drains are tested without guessing how long some workload takes
//!   on this machine;
//! - `stall=N`: as `hold=N`, but a drain does not release it (the drain's
//!   timeout is what ends it);
//! - `held`: answered at once with the number of calls held now;
//! - `replan-received=N`: answered (204) once the server's `ReplanStream`s
//!   have received `N` states in all, so that a test knows which states a
//!   held stream has seen without timing it;
//! - `release`: answered at once (204), releasing every call held now.

use crate::api::failure::Failure;
use crate::service::hold::{Hold, HOLD};
use axum::response::{IntoResponse, Response};
use std::sync::Arc;

/// The fault a request asks for (`x-gaitplan-fault`).
pub fn requested(headers: &axum::http::HeaderMap) -> Option<&str> {
    headers.get("x-gaitplan-fault")?.to_str().ok()
}

/// Test-only: panics in the handler or in a planner task, holds the
/// request's planner work, or answers `held` / `release`, when the request
/// asks to.
pub async fn inject(
    axum::extract::State(s): axum::extract::State<std::sync::Arc<crate::service::state::Shared>>,
    req: axum::extract::Request,
    next: axum::middleware::Next,
) -> Response {
    let fault = requested(req.headers()).map(str::to_owned);
    match fault.as_deref() {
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
        Some("held") => s.gate.held().to_string().into_response(),
        Some(f) if f.starts_with("replan-received=") => {
            let Ok(n) = f["replan-received=".len()..].parse::<u64>() else {
                return (
                    axum::http::StatusCode::BAD_REQUEST,
                    "replan-received=N: N a count",
                )
                    .into_response();
            };
            let mut received = s.replan_received.subscribe();
            let _ = received.wait_for(|&r| r >= n).await;
            axum::http::StatusCode::NO_CONTENT.into_response()
        }
        Some("release") => {
            s.gate.release();
            axum::http::StatusCode::NO_CONTENT.into_response()
        }
        Some(f) if f.starts_with("hold=") || f.starts_with("stall=") => {
            let (kind, n) = f.split_once('=').expect("matched above");
            let Ok(at) = n.parse::<u64>() else {
                return (axum::http::StatusCode::BAD_REQUEST, "hold=N: N a count").into_response();
            };
            let hold = Arc::new(Hold::new(s.gate.clone(), at, kind == "stall"));
            HOLD.scope(hold, next.run(req)).await
        }
        _ => next.run(req).await,
    }
}
