//! What every handler of both transports shares: the limits, the metrics,
//! the tokens, the drain flag and the blocking pool the planner runs on.

use crate::api::call::Call;
use crate::api::failure::Failure;
use crate::plan::Job;
use crate::service::auth::Tokens;
use crate::service::metrics::Metrics;
use crate::service::status::PLANNER_SERVICE;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;
use tokio::sync::{watch, OwnedSemaphorePermit, Semaphore};
use tonic_health::server::HealthReporter;
use tonic_health::ServingStatus;

/// Set once nobody waits for a computation any more (its deadline passed
/// or its client went away), so that work made of many items, such as a
/// batch, can stop between items.
#[derive(Clone, Default)]
pub struct Cancelled {
    flag: Arc<AtomicBool>,
    /// The request's test-only `hold=N` fault (`faults.rs`): every check
    /// of the flag counts towards it.
    #[cfg(feature = "fault-injection")]
    hold: Option<Arc<crate::service::hold::Hold>>,
}

impl Cancelled {
    /// Test builds: one check towards a `hold=N`. The work's start is the
    /// first (so `hold=1` waits there, off the planner's thread pool), then
    /// every [`Self::is_set`].
    #[cfg(feature = "fault-injection")]
    fn count_check(&self) {
        if let Some(hold) = &self.hold {
            hold.check(&self.flag);
        }
    }

    pub fn is_set(&self) -> bool {
        #[cfg(feature = "fault-injection")]
        self.count_check();
        self.flag.load(Ordering::Relaxed)
    }
}

/// Sets the flag when the waiting future is dropped, however it ends.
struct CancelOnDrop(Arc<AtomicBool>);

impl Drop for CancelOnDrop {
    fn drop(&mut self) {
        self.0.store(true, Ordering::Relaxed);
    }
}

/// What every handler of both transports shares.
pub struct Shared {
    pub metrics: Metrics,
    pub(crate) slots: Arc<Semaphore>,
    pub(crate) concurrency: usize,
    pub body_limit: usize,
    pub deadline: Duration,
    /// How long a `ReplanStream` may be silent before it is ended.
    pub stream_idle: Duration,
    pub(crate) draining: watch::Sender<bool>,
    /// Set when the drain's time is up: calls still running are answered
    /// 503 / UNAVAILABLE (retry elsewhere) rather than cut off unanswered.
    pub(crate) abandoned: watch::Sender<bool>,
    pub(crate) health: HealthReporter,
    /// Bearer tokens; empty means authentication is off (`auth.rs`).
    pub(crate) tokens: Tokens,
    /// Whether `/metrics` needs a token too.
    pub(crate) auth_metrics: bool,
    /// Where calls asked to hold wait (test builds only, `faults.rs`).
    #[cfg(feature = "fault-injection")]
    pub(crate) gate: Arc<crate::service::hold::Gate>,
    /// How many states the `ReplanStream`s have received (test builds
    /// only: `faults.rs`'s `replan-received=N` waits on it).
    #[cfg(feature = "fault-injection")]
    pub(crate) replan_received: watch::Sender<u64>,
}

impl Shared {
    pub fn draining(&self) -> bool {
        *self.draining.borrow()
    }

    /// Changes to `true` when the server starts draining.
    pub fn drain_signal(&self) -> watch::Receiver<bool> {
        self.draining.subscribe()
    }

    /// The handle that sets what `grpc.health.v1` answers.
    pub(crate) fn health(&self) -> &HealthReporter {
        &self.health
    }

    pub(crate) async fn begin_drain(&self) {
        self.draining.send_replace(true);
        #[cfg(feature = "fault-injection")]
        self.gate.drain();
        self.health
            .set_service_status("", ServingStatus::NotServing)
            .await;
        self.health
            .set_service_status(PLANNER_SERVICE, ServingStatus::NotServing)
            .await;
    }

    /// Answers every call still running 503 / UNAVAILABLE; their work stops
    /// at its next check.
    pub(crate) fn abandon(&self) {
        self.abandoned.send_replace(true);
    }

    /// Runs `work` on the blocking pool in a free slot, within `deadline`;
    /// `work` may watch [`Cancelled`] to stop early once nobody waits.
    pub async fn run_blocking<T: Send + 'static>(
        &self,
        deadline: Duration,
        work: impl FnOnce(&Cancelled) -> T + Send + 'static,
    ) -> Result<T, Failure> {
        let slot = self.slot()?;
        self.run_in(slot, deadline, work).await
    }

    /// A free slot, unless the server drains or every slot is taken.
    fn slot(&self) -> Result<OwnedSemaphorePermit, Failure> {
        if self.draining() {
            return Err(Failure::Unavailable);
        }
        self.slots
            .clone()
            .try_acquire_owned()
            .map_err(|_| Failure::Overloaded {
                limit: self.concurrency,
            })
    }

    /// [`Self::run_blocking`] in the slot `slot`.
    async fn run_in<T: Send + 'static>(
        &self,
        slot: OwnedSemaphorePermit,
        deadline: Duration,
        work: impl FnOnce(&Cancelled) -> T + Send + 'static,
    ) -> Result<T, Failure> {
        let cancelled = Cancelled {
            #[cfg(feature = "fault-injection")]
            hold: crate::service::hold::Hold::current(),
            ..Cancelled::default()
        };
        let _cancel = CancelOnDrop(cancelled.flag.clone());
        // The request's span goes along, so that whatever the planner logs
        // (a panic, say) carries the request id.
        let span = tracing::Span::current();
        let task = tokio::task::spawn_blocking(move || {
            let _span = span.enter();
            let _slot = slot;
            #[cfg(feature = "fault-injection")]
            cancelled.count_check();
            work(&cancelled)
        });
        let mut abandoned = self.abandoned.subscribe();
        tokio::select! {
            done = tokio::time::timeout(deadline, task) => match done {
                Err(_) => Err(Failure::DeadlineExceeded { deadline }),
                Ok(Err(join)) => {
                    tracing::error!(error = %join, "planner task failed");
                    Err(Failure::Internal)
                }
                Ok(Ok(v)) => Ok(v),
            },
            _ = abandoned.wait_for(|&a| a) => Err(Failure::Unavailable),
        }
    }

    /// Runs one call, counting its evaluations.
    ///
    /// A quick call ([`Job::run_quick`]: an `evaluate` on a kept stage)
    /// runs on this async worker, in its slot like any other: handing it
    /// to the blocking pool and waking this task again would cost about
    /// as much as the call itself.
    pub async fn call<C: Call>(&self, req: C, deadline: Duration) -> Result<C::Output, Failure> {
        let slot = self.slot()?;
        let metrics = self.metrics.clone();
        let quick = req.quick_job();
        if let Some(result) = quick.as_ref().and_then(Job::run_quick) {
            drop(slot);
            metrics.evaluations(C::OP, C::Job::evaluations(&result));
            return result.map_err(Failure::Planner);
        }
        let result = self
            .run_in(slot, deadline, move |cancelled| {
                let stop = || cancelled.is_set();
                let result = match quick {
                    Some(job) => job.run_until(&stop),
                    None => req.job().and_then(|job| job.run_until(&stop)),
                };
                if cancelled.is_set() {
                    metrics.cancelled(C::OP);
                }
                metrics.evaluations(C::OP, C::Job::evaluations(&result));
                result
            })
            .await?;
        result.map_err(Failure::Planner)
    }
}
