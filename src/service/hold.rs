//! Test builds only (the `fault-injection` feature): calls held at a
//! check of their work until the test releases them, the server drains or
//! nobody waits any more. `faults.rs` says how a request asks for it;
//! `Cancelled` (`state.rs`) counts the checks.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex, OnceLock};
use std::time::Duration;

tokio::task_local! {
    /// The hold asked for by the request being handled in this task.
    pub(crate) static HOLD: Arc<Hold>;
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
    pub(crate) fn held(&self) -> usize {
        self.state.lock().unwrap().held
    }

    pub(crate) fn release(&self) {
        self.state.lock().unwrap().releases += 1;
        self.changed.notify_all();
    }

    /// Releases every `hold` (not `stall`), now and later: a draining
    /// server finishes what it accepted.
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
    /// A hold at the `at`-th check (at least the first), released by a
    /// drain unless `past_drain`.
    pub fn new(gate: Arc<Gate>, at: u64, past_drain: bool) -> Hold {
        Hold {
            gate,
            at: at.max(1),
            checks: AtomicU64::new(0),
            past_drain,
            since: OnceLock::new(),
            done: AtomicBool::new(false),
        }
    }

    /// The hold of the request handled in this task, if it asked for one.
    pub fn current() -> Option<Arc<Hold>> {
        HOLD.try_with(Arc::clone).ok()
    }

    /// Called at the work's start, at each of its cancellation checks
    /// (from any of its threads) and once after it: from the `N`-th call
    /// on, waits until released, draining (unless `past_drain`) or
    /// `cancelled`.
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
