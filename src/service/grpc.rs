//! The gRPC transport (tonic): `gaitplan.v1.Planner`, `grpc.health.v1` and
//! server reflection, served by axum on the gRPC listener.
//!
//! Serving tonic's routes with axum rather than tonic's own server keeps
//! one request-id, tracing and shutdown stack for both listeners, and leaves
//! deadlines to us: tonic's server answers an expired `grpc-timeout` with
//! CANCELLED, docs/api.md asks for DEADLINE_EXCEEDED with our error metadata.

use crate::api::call::Call;
use crate::api::design::DesignRequest;
use crate::api::failure::Failure;
use crate::api::proto::pb;
use crate::api::replan::ReplanRequest;
use crate::api::{ErrorBody, EvaluateRequest, OptimiseRequest, PlanRequest};
use crate::service::state::Shared;
pub use crate::service::status::grpc as status;
use crate::service::status::PLANNER_PATH;
use axum::extract::{Request, State};
use axum::middleware::Next;
use std::pin::Pin;
use std::sync::Arc;
use std::time::{Duration, Instant};
use tokio::sync::mpsc;
use tokio_stream::wrappers::ReceiverStream;
use tonic::metadata::MetadataMap;
use tonic::{Code, Status, Streaming};
use tracing::Instrument;

/// The generated server over our [`Planner`].
pub type PlannerServer = pb::planner_server::PlannerServer<Planner>;

/// The failure behind a status tonic's codec produced while decoding a
/// request (never one of ours): it reports an oversized message as
/// OUT_OF_RANGE and a malformed one as INTERNAL.
fn decode_failure(status: &Status, limit: usize) -> Option<Failure> {
    match status.code() {
        Code::OutOfRange => Some(Failure::TooLarge { limit }),
        Code::Internal => Some(Failure::InvalidProtobuf(status.message().to_string())),
        _ => None,
    }
}

/// Rewrites tonic's own decode errors on Planner calls (see
/// [`decode_failure`]) into docs/api.md's statuses. Our handlers' statuses carry
/// `gaitplan-error-code` and pass unchanged.
async fn decode_errors(
    State(shared): State<Arc<Shared>>,
    req: Request,
    next: Next,
) -> axum::response::Response {
    let planner = req.uri().path().starts_with(PLANNER_PATH);
    let endpoint = req.uri().path().to_string();
    let start = Instant::now();
    let response = next.run(req).await;
    if !planner || response.headers().contains_key("gaitplan-error-code") {
        return response;
    }
    let Some(failure) = Status::from_header_map(response.headers())
        .and_then(|s| decode_failure(&s, shared.body_limit))
    else {
        return response;
    };
    let status = status(&failure);
    finished(&shared, &endpoint, status.code(), start);
    status.into_http()
}

/// Counts and logs one answered call (HTTP's access log shows only 200s).
fn finished(shared: &Shared, endpoint: &str, code: Code, start: Instant) {
    let elapsed = start.elapsed();
    shared
        .metrics
        .observe("grpc", endpoint, code_name(code), elapsed);
    tracing::info!(code = code_name(code), latency = ?elapsed, "finished gRPC call");
}

/// `grpc-timeout` (gRPC over HTTP/2: up to 8 digits and a unit).
fn client_timeout(metadata: &MetadataMap) -> Option<Duration> {
    let v = metadata.get("grpc-timeout")?.to_str().ok()?;
    let (digits, unit) = v.split_at(v.len().checked_sub(1)?);
    if digits.is_empty() || digits.len() > 8 {
        return None;
    }
    let n: u64 = digits.parse().ok()?;
    Some(match unit {
        "H" => Duration::from_secs(n * 3600),
        "M" => Duration::from_secs(n * 60),
        "S" => Duration::from_secs(n),
        "m" => Duration::from_millis(n),
        "u" => Duration::from_micros(n),
        "n" => Duration::from_nanos(n),
        _ => return None,
    })
}

/// The status code as Prometheus labels it (`OK`, `INVALID_ARGUMENT`, …).
fn code_name(code: Code) -> &'static str {
    match code {
        Code::Ok => "OK",
        Code::Cancelled => "CANCELLED",
        Code::Unknown => "UNKNOWN",
        Code::InvalidArgument => "INVALID_ARGUMENT",
        Code::DeadlineExceeded => "DEADLINE_EXCEEDED",
        Code::NotFound => "NOT_FOUND",
        Code::AlreadyExists => "ALREADY_EXISTS",
        Code::PermissionDenied => "PERMISSION_DENIED",
        Code::ResourceExhausted => "RESOURCE_EXHAUSTED",
        Code::FailedPrecondition => "FAILED_PRECONDITION",
        Code::Aborted => "ABORTED",
        Code::OutOfRange => "OUT_OF_RANGE",
        Code::Unimplemented => "UNIMPLEMENTED",
        Code::Internal => "INTERNAL",
        Code::Unavailable => "UNAVAILABLE",
        Code::DataLoss => "DATA_LOSS",
        Code::Unauthenticated => "UNAUTHENTICATED",
    }
}

/// A call a batch stream answers item by item.
pub trait Batched: Call {
    type Item: Send + 'static;
    fn item(index: u32, result: Result<Self::ProtoOutput, pb::Error>) -> Self::Item;
}

impl Batched for EvaluateRequest {
    type Item = pb::EvaluateBatchItem;
    fn item(index: u32, result: Result<pb::EvaluateResponse, pb::Error>) -> pb::EvaluateBatchItem {
        use pb::evaluate_batch_item::Result as R;
        pb::EvaluateBatchItem {
            index: Some(index),
            result: Some(result.map_or_else(R::Error, R::Response)),
        }
    }
}

impl Batched for PlanRequest {
    type Item = pb::PlanBatchItem;
    fn item(index: u32, result: Result<pb::PlanResponse, pb::Error>) -> pb::PlanBatchItem {
        use pb::plan_batch_item::Result as R;
        pb::PlanBatchItem {
            index: Some(index),
            result: Some(result.map_or_else(R::Error, R::Response)),
        }
    }
}

type BatchStream<T> = Pin<Box<dyn tokio_stream::Stream<Item = Result<T, Status>> + Send>>;

/// The Planner service.
pub struct Planner {
    shared: Arc<Shared>,
}

impl Planner {
    fn deadline(&self, metadata: &MetadataMap) -> Duration {
        client_timeout(metadata).map_or(self.shared.deadline, |t| t.min(self.shared.deadline))
    }

    /// Decode → run on the blocking pool → encode, with metrics.
    async fn unary<C: Call>(
        &self,
        method: &str,
        request: tonic::Request<C::Proto>,
    ) -> Result<tonic::Response<C::ProtoOutput>, Status> {
        let _in_flight = self.shared.metrics.in_flight("grpc");
        let start = Instant::now();
        let deadline = self.deadline(request.metadata());
        let result = async {
            let req = C::from_proto(request.into_inner())?;
            let out = self.shared.call(req, deadline).await?;
            Ok(C::ProtoOutput::from(&out))
        }
        .await
        .map_err(|f: Failure| status(&f));
        let code = result.as_ref().map_or_else(Status::code, |_| Code::Ok);
        finished(
            &self.shared,
            &format!("{PLANNER_PATH}{method}"),
            code,
            start,
        );
        result.map(tonic::Response::new)
    }

    /// Answers each request of the stream in order, one item each; a bad
    /// request is an error item. The stream ends with the client's, with a
    /// status when its `grpc-timeout` passes or the server drains.
    async fn batch<C: Batched>(
        &self,
        method: &str,
        request: tonic::Request<Streaming<C::Proto>>,
    ) -> Result<tonic::Response<BatchStream<C::Item>>, Status> {
        let start = Instant::now();
        let shared = self.shared.clone();
        let endpoint = format!("{PLANNER_PATH}{method}");
        let client = client_timeout(request.metadata());
        let ends = client.map(|t| tokio::time::Instant::now() + t);
        let mut input = request.into_inner();
        let (tx, rx) = mpsc::channel(2);
        let mut drain = shared.drain_signal();
        let task = async move {
            let _in_flight = shared.metrics.in_flight("grpc");
            let expired = async {
                match ends {
                    Some(t) => tokio::time::sleep_until(t).await,
                    None => std::future::pending().await,
                }
            };
            tokio::pin!(expired);
            let mut code = Code::Ok;
            // Indices past u32::MAX (days of streaming) repeat the last one.
            let mut index = 0u32;
            loop {
                let next = tokio::select! {
                    m = input.message() => m,
                    () = &mut expired => Err(status(&Failure::DeadlineExceeded {
                        deadline: client.unwrap_or_default(),
                    })),
                    _ = drain.wait_for(|&d| d) => Err(status(&Failure::Unavailable)),
                };
                let msg = match next {
                    Ok(Some(msg)) => msg,
                    Ok(None) => break,
                    Err(s) => {
                        let s = decode_failure(&s, shared.body_limit).map_or(s, |f| status(&f));
                        code = s.code();
                        let _ = tx.send(Err(s)).await;
                        break;
                    }
                };
                let deadline = ends.map_or(shared.deadline, |t| {
                    t.saturating_duration_since(tokio::time::Instant::now())
                        .min(shared.deadline)
                });
                let result = async {
                    let req = C::from_proto(msg)?;
                    let out = shared.call(req, deadline).await?;
                    Ok(C::ProtoOutput::from(&out))
                }
                .await
                .map_err(|f: Failure| pb::Error::from(&ErrorBody::from(&f)));
                if tx.send(Ok(C::item(index, result))).await.is_err() {
                    code = Code::Cancelled; // the client went away
                    break;
                }
                index = index.saturating_add(1);
            }
            finished(&shared, &endpoint, code, start);
        };
        tokio::spawn(task.instrument(tracing::Span::current()));
        Ok(tonic::Response::new(Box::pin(ReceiverStream::new(rx))))
    }
}

#[tonic::async_trait]
impl pb::planner_server::Planner for Planner {
    async fn evaluate(
        &self,
        request: tonic::Request<pb::EvaluateRequest>,
    ) -> Result<tonic::Response<pb::EvaluateResponse>, Status> {
        self.unary::<EvaluateRequest>("Evaluate", request).await
    }

    async fn plan(
        &self,
        request: tonic::Request<pb::PlanRequest>,
    ) -> Result<tonic::Response<pb::PlanResponse>, Status> {
        self.unary::<PlanRequest>("Plan", request).await
    }

    async fn optimise(
        &self,
        request: tonic::Request<pb::OptimiseRequest>,
    ) -> Result<tonic::Response<pb::OptimiseResponse>, Status> {
        self.unary::<OptimiseRequest>("Optimise", request).await
    }

    async fn design(
        &self,
        request: tonic::Request<pb::DesignRequest>,
    ) -> Result<tonic::Response<pb::DesignResponse>, Status> {
        self.unary::<DesignRequest>("Design", request).await
    }

    type EvaluateBatchStream = BatchStream<pb::EvaluateBatchItem>;

    async fn evaluate_batch(
        &self,
        request: tonic::Request<Streaming<pb::EvaluateRequest>>,
    ) -> Result<tonic::Response<Self::EvaluateBatchStream>, Status> {
        self.batch::<EvaluateRequest>("EvaluateBatch", request)
            .await
    }

    type PlanBatchStream = BatchStream<pb::PlanBatchItem>;

    async fn plan_batch(
        &self,
        request: tonic::Request<Streaming<pb::PlanRequest>>,
    ) -> Result<tonic::Response<Self::PlanBatchStream>, Status> {
        self.batch::<PlanRequest>("PlanBatch", request).await
    }

    async fn replan(
        &self,
        request: tonic::Request<pb::ReplanRequest>,
    ) -> Result<tonic::Response<pb::ReplanResponse>, Status> {
        self.unary::<ReplanRequest>("Replan", request).await
    }

    type ReplanStreamStream = BatchStream<pb::ReplanStreamItem>;

    async fn replan_stream(
        &self,
        request: tonic::Request<Streaming<pb::ReplanRequest>>,
    ) -> Result<tonic::Response<Self::ReplanStreamStream>, Status> {
        Ok(self.replan_states(request))
    }
}

/// A `ReplanStream`'s newest state not yet answered, and how its input
/// ended (with the status to end the answers with, if any).
#[derive(Default)]
struct Newest {
    state: Option<(u64, pb::ReplanRequest)>,
    ended: Option<Option<Status>>,
}

impl Planner {
    /// `ReplanStream`: a reader keeps only the newest state; one worker
    /// answers it, in order, with how many states were dropped before it.
    /// Input silent for `stream_idle` ends the stream DEADLINE_EXCEEDED.
    fn replan_states(
        &self,
        request: tonic::Request<Streaming<pb::ReplanRequest>>,
    ) -> tonic::Response<BatchStream<pb::ReplanStreamItem>> {
        let start = Instant::now();
        let shared = self.shared.clone();
        let deadline = self.deadline(request.metadata());
        let mut input = request.into_inner();
        let (tx, rx) = mpsc::channel(2);
        let newest = Arc::new(std::sync::Mutex::new(Newest::default()));
        let wake = Arc::new(tokio::sync::Notify::new());
        let (slot, bell) = (newest.clone(), wake.clone());
        let reader_shared = shared.clone();
        let reader = async move {
            let mut drain = reader_shared.drain_signal();
            let idle = reader_shared.stream_idle;
            let mut index = 0u64;
            let ended = loop {
                let next = tokio::select! {
                    m = tokio::time::timeout(idle, input.message()) => m,
                    _ = drain.wait_for(|&d| d) => break Some(status(&Failure::Unavailable)),
                };
                match next {
                    Err(_) => {
                        break Some(Status::deadline_exceeded(format!(
                            "no state for {idle:?}: the stream's idle timeout"
                        )))
                    }
                    Ok(Ok(Some(msg))) => {
                        reader_shared.metrics.replan_state("received");
                        let mut n = slot.lock().unwrap_or_else(|e| e.into_inner());
                        if n.state.replace((index, msg)).is_some() {
                            reader_shared.metrics.replan_state("dropped");
                        }
                        drop(n);
                        bell.notify_one();
                        index += 1;
                        // Counted once the state is where the worker takes it.
                        #[cfg(feature = "fault-injection")]
                        reader_shared.replan_received.send_modify(|n| *n += 1);
                    }
                    Ok(Ok(None)) => break None,
                    Ok(Err(s)) => {
                        break Some(
                            decode_failure(&s, reader_shared.body_limit).map_or(s, |f| status(&f)),
                        )
                    }
                }
            };
            slot.lock().unwrap_or_else(|e| e.into_inner()).ended = Some(ended);
            bell.notify_one();
        };
        let endpoint = format!("{PLANNER_PATH}ReplanStream");
        let worker = with_hold(async move {
            let _in_flight = shared.metrics.in_flight("grpc");
            let mut code = Code::Ok;
            let mut answered: Option<u64> = None;
            loop {
                let (state, ended) = {
                    let mut n = newest.lock().unwrap_or_else(|e| e.into_inner());
                    (n.state.take(), n.ended.clone())
                };
                let Some((index, msg)) = state else {
                    match ended {
                        Some(end) => {
                            if let Some(s) = end {
                                code = s.code();
                                let _ = tx.send(Err(s)).await;
                            }
                            break;
                        }
                        None => {
                            wake.notified().await;
                            continue;
                        }
                    }
                };
                let result = async {
                    let req = ReplanRequest::from_proto(msg)?;
                    let out = shared.call(req, deadline).await?;
                    Ok(pb::ReplanResponse::from(&out))
                }
                .await
                .map_err(|f: Failure| pb::Error::from(&ErrorBody::from(&f)));
                use pb::replan_stream_item::Result as R;
                let item = pb::ReplanStreamItem {
                    index: Some(index),
                    dropped: Some(index - answered.map_or(0, |a| a + 1)),
                    result: Some(result.map_or_else(R::Error, R::Response)),
                };
                shared.metrics.replan_state("answered");
                answered = Some(index);
                if tx.send(Ok(item)).await.is_err() {
                    code = Code::Cancelled; // the client went away
                    break;
                }
            }
            finished(&shared, &endpoint, code, start);
        });
        let span = tracing::Span::current();
        tokio::spawn(reader.instrument(span.clone()));
        tokio::spawn(worker.instrument(span));
        tonic::Response::new(Box::pin(ReceiverStream::new(rx)))
    }
}

/// `fut` with the request's test-only hold (`faults.rs`) in scope: a
/// spawned task does not inherit it.
#[cfg(feature = "fault-injection")]
fn with_hold<F: std::future::Future>(fut: F) -> impl std::future::Future<Output = F::Output> {
    let hold = crate::service::hold::Hold::current();
    async move {
        match hold {
            Some(h) => crate::service::hold::HOLD.scope(h, fut).await,
            None => fut.await,
        }
    }
}

#[cfg(not(feature = "fault-injection"))]
fn with_hold<F: std::future::Future>(fut: F) -> F {
    fut
}

/// The gRPC listener's router: Planner, health and reflection.
pub async fn router(shared: Arc<Shared>) -> axum::Router {
    let planner = PlannerServer::new(Planner {
        shared: shared.clone(),
    })
    .max_decoding_message_size(shared.body_limit);
    shared.health().set_serving::<PlannerServer>().await;
    let health = tonic_health::pb::health_server::HealthServer::new(
        tonic_health::server::HealthService::from_health_reporter(shared.health().clone()),
    );
    let reflection = || {
        tonic_reflection::server::Builder::configure()
            .register_encoded_file_descriptor_set(pb::FILE_DESCRIPTOR_SET)
            .register_encoded_file_descriptor_set(tonic_health::pb::FILE_DESCRIPTOR_SET)
    };
    let v1 = reflection().build_v1().expect("descriptor sets decode");
    let v1alpha = reflection()
        .build_v1alpha()
        .expect("descriptor sets decode");
    let routes = tonic::service::Routes::new(planner)
        .add_service(health)
        .add_service(v1)
        .add_service(v1alpha)
        .into_axum_router()
        .layer(axum::middleware::from_fn_with_state(
            shared.clone(),
            decode_errors,
        ));
    #[cfg(feature = "fault-injection")]
    let routes = routes.layer(axum::middleware::from_fn_with_state(
        shared.clone(),
        crate::service::faults::inject,
    ));
    let routes = routes
        .layer(axum::middleware::from_fn_with_state(
            shared,
            crate::service::layers::auth_grpc,
        ))
        .layer(crate::service::panics::grpc_layer());
    crate::service::layers::with_request_ids(routes, false)
}
