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
//! - `release`: answered at once (204), releasing every call held now.

use crate::api::failure::Failure;
use axum::response::{IntoResponse, Response};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex, OnceLock};
use std::time::Duration;

tokio::task_local! {
    /// The hold asked for by the request being handled in this task.
    static HOLD: Arc<Hold>;
}

/// The fault a request asks for (`x-gaitplan-fault`).
pub fn requested(headers: &axum::http::HeaderMap) -> Option<&str> {
    headers.get("x-gaitplan-fault")?.to_str().ok()
}

/// Where a server's held calls wait; one per server.
#[derive(Default)]
pub struct Gate {
    state: Mutex<GateState>,
    changed: Condvar,
}

#[derive(Default)]
struct GateState {
    /// Calls waiting at their hold point.
    held: usize,
    /// How many times `release` was asked for.
    releases: u64,
    draining: bool,
}

impl Gate {
    fn held(&self) -> usize {
        self.state.lock().unwrap().held
    }

    fn release(&self) {
        self.state.lock().unwrap().releases += 1;
        self.changed.notify_all();
    }

    /// Releases every hold, now and later: a draining server finishes
    /// what it accepted.
    pub fn drain(&self) {
        self.state.lock().unwrap().draining = true;
        self.changed.notify_all();
    }
}

/// One call's `hold=N`.
pub struct Hold {
    gate: Arc<Gate>,
    at: u64,
    checks: AtomicU64,
    /// Whether a drain releases it (`hold`) or not (`stall`).
    past_drain: bool,
    /// The gate's release count when the call reached its hold point.
    since: OnceLock<u64>,
    done: AtomicBool,
}

impl Hold {
    /// The hold of the request handled in this task, if it asked for one.
    pub fn current() -> Option<Arc<Hold>> {
        HOLD.try_with(Arc::clone).ok()
    }

    /// Called at every cancellation check of the call's work (from any of
    /// its threads, and once more when it ends): from the `N`-th on, waits
    /// until released, draining or `cancelled`.
    pub fn check(&self, cancelled: &AtomicBool) {
        if self.done.load(Ordering::Acquire)
            || self.checks.fetch_add(1, Ordering::Relaxed) + 1 < self.at
        {
            return;
        }
        let mut state = self.gate.state.lock().unwrap();
        let since = *self.since.get_or_init(|| {
            state.held += 1;
            state.releases
        });
        while !self.done.load(Ordering::Acquire) {
            if (state.draining && !self.past_drain)
                || state.releases > since
                || cancelled.load(Ordering::Relaxed)
            {
                self.done.store(true, Ordering::Release);
                state.held -= 1;
                break;
            }
            // Cancellation is a flag, not a notification: look again soon.
            state = self
                .gate
                .changed
                .wait_timeout(state, Duration::from_millis(5))
                .unwrap()
                .0;
        }
    }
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
        Some("release") => {
            s.gate.release();
            axum::http::StatusCode::NO_CONTENT.into_response()
        }
        Some(f) if f.starts_with("hold=") || f.starts_with("stall=") => {
            let (kind, n) = f.split_once('=').expect("matched above");
            let Ok(at) = n.parse::<u64>() else {
                return (axum::http::StatusCode::BAD_REQUEST, "hold=N: N a count").into_response();
            };
            let hold = Arc::new(Hold {
                gate: s.gate.clone(),
                at: at.max(1),
                checks: AtomicU64::new(0),
                past_drain: kind == "stall",
                since: OnceLock::new(),
                done: AtomicBool::new(false),
            });
            HOLD.scope(hold, next.run(req)).await
        }
        _ => next.run(req).await,
    }
}
