//! Prometheus metrics of one server: requests and their latency per
//! transport, endpoint and status, requests in flight, and how many hip
//! trajectories the planner evaluated. Each server owns its registry, so
//! servers in one process (the tests) do not count each other's requests.

use prometheus::{
    Encoder, HistogramOpts, HistogramVec, IntCounterVec, IntGaugeVec, Opts, Registry, TextEncoder,
};
use std::time::Duration;

/// Latency buckets (s): an evaluation takes milliseconds, a fine plan minutes.
const BUCKETS: &[f64] = &[
    0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5, 5.0, 10.0, 30.0,
    60.0, 300.0,
];

#[derive(Clone)]
pub struct Metrics {
    registry: Registry,
    requests: IntCounterVec,
    duration: HistogramVec,
    in_flight: IntGaugeVec,
    evaluations: IntCounterVec,
    cancelled: IntCounterVec,
    stage_cache: IntCounterVec,
    replan_states: IntCounterVec,
}

/// Decrements the in-flight gauge when the request ends, however it ends.
pub struct InFlight(prometheus::IntGauge);

impl Drop for InFlight {
    fn drop(&mut self) {
        self.0.dec();
    }
}

impl Metrics {
    pub fn new() -> Metrics {
        let labels = &["transport", "endpoint", "status"];
        let requests = IntCounterVec::new(
            Opts::new("gaitplan_requests_total", "Requests answered"),
            labels,
        )
        .expect("valid metric");
        let duration = HistogramVec::new(
            HistogramOpts::new(
                "gaitplan_request_duration_seconds",
                "Time from request to response",
            )
            .buckets(BUCKETS.to_vec()),
            labels,
        )
        .expect("valid metric");
        let in_flight = IntGaugeVec::new(
            Opts::new("gaitplan_requests_in_flight", "Requests being answered"),
            &["transport"],
        )
        .expect("valid metric");
        let evaluations = IntCounterVec::new(
            Opts::new(
                "gaitplan_planner_evaluations_total",
                "Hip trajectories evaluated by the planner (a plan counts every grid point)",
            ),
            &["op"],
        )
        .expect("valid metric");
        let cancelled = IntCounterVec::new(
            Opts::new(
                "gaitplan_planner_cancelled_total",
                "Computations that saw their client leave or their deadline pass",
            ),
            &["op"],
        )
        .expect("valid metric");
        let stage_cache = IntCounterVec::new(
            Opts::new(
                "gaitplan_stage_cache_total",
                "Prepared stages looked up by evaluate: found (hit) or prepared (miss)",
            ),
            &["result"],
        )
        .expect("valid metric");
        let replan_states = IntCounterVec::new(
            Opts::new(
                "gaitplan_replan_stream_states_total",
                "Measured states a ReplanStream received, answered, or dropped for a newer one",
            ),
            &["outcome"],
        )
        .expect("valid metric");
        let registry = Registry::new();
        for m in [
            Box::new(requests.clone()) as Box<dyn prometheus::core::Collector>,
            Box::new(duration.clone()),
            Box::new(in_flight.clone()),
            Box::new(evaluations.clone()),
            Box::new(cancelled.clone()),
            Box::new(stage_cache.clone()),
            Box::new(replan_states.clone()),
        ] {
            registry.register(m).expect("metric names are unique");
        }
        Metrics {
            registry,
            requests,
            duration,
            in_flight,
            evaluations,
            cancelled,
            stage_cache,
            replan_states,
        }
    }

    /// One measured state of a `ReplanStream`: `received`, `answered` or
    /// `dropped`.
    pub fn replan_state(&self, outcome: &str) {
        self.replan_states.with_label_values(&[outcome]).inc();
    }

    /// Counts one answered request.
    pub fn observe(&self, transport: &str, endpoint: &str, status: &str, elapsed: Duration) {
        let labels = &[transport, endpoint, status];
        self.requests.with_label_values(labels).inc();
        self.duration
            .with_label_values(labels)
            .observe(elapsed.as_secs_f64());
    }

    /// Marks a request in flight until the guard drops.
    pub fn in_flight(&self, transport: &str) -> InFlight {
        let gauge = self.in_flight.with_label_values(&[transport]);
        gauge.inc();
        InFlight(gauge)
    }

    /// Requests in flight over every transport.
    pub fn in_flight_total(&self) -> i64 {
        ["http", "grpc"]
            .iter()
            .map(|t| self.in_flight.with_label_values(&[*t]).get())
            .sum()
    }

    pub fn evaluations(&self, op: &str, n: u64) {
        self.evaluations.with_label_values(&[op]).inc_by(n);
    }

    /// Counts one computation abandoned by its client (or its deadline).
    pub fn cancelled(&self, op: &str) {
        self.cancelled.with_label_values(&[op]).inc();
    }

    /// The Prometheus text exposition format.
    pub fn render(&self) -> String {
        // The cache counts for itself; the counters catch up here.
        let (hits, misses) = crate::plan::stages::shared().counts();
        for (label, n) in [("hit", hits), ("miss", misses)] {
            let c = self.stage_cache.with_label_values(&[label]);
            c.inc_by(n.saturating_sub(c.get()));
        }
        let mut out = Vec::new();
        TextEncoder::new()
            .encode(&self.registry.gather(), &mut out)
            .expect("text encoding does not fail");
        String::from_utf8(out).expect("text format is UTF-8")
    }
}

impl Default for Metrics {
    fn default() -> Self {
        Metrics::new()
    }
}
