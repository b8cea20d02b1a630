//! The HTTP transport (axum): the docs/api.md routes, content negotiation
//! between JSON and protobuf, NDJSON batches, probes, metrics and the
//! OpenAPI document.
//!
//! Handlers are three lines — decode, run the planner on the blocking pool
//! (`Shared::call`), encode — and every failure becomes a status in
//! [`status`], one arm per case.

use crate::api::call::Call;
use crate::api::design::DesignRequest;
use crate::api::failure::Failure;
use crate::api::{self, ErrorBody, EvaluateRequest, OptimiseRequest, PlanRequest};
use crate::model::error::Error;
use crate::plan::Job;
use crate::service::layers::with_request_ids;
use crate::service::metrics::Metrics;
use crate::service::state::{Cancelled, Shared};
use axum::body::Bytes;
use axum::extract::rejection::{BytesRejection, FailedToBufferBody};
use axum::extract::{DefaultBodyLimit, FromRequest, MatchedPath, Request, State};
use axum::http::{header, HeaderMap};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use axum::{Extension, Router};
use rayon::prelude::*;
use std::sync::Arc;
use std::time::Instant;
use utoipa::OpenApi;
use utoipa_axum::{router::OpenApiRouter, routes};

const JSON: &str = "application/json";
const PROTOBUF: &str = "application/x-protobuf";
const NDJSON: &str = "application/x-ndjson";

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Format {
    Json,
    Protobuf,
}

/// The media type without parameters, lower-cased.
fn essence(v: &str) -> String {
    v.split(';')
        .next()
        .unwrap_or("")
        .trim()
        .to_ascii_lowercase()
}

/// The request's encoding from `Content-Type` (none means JSON).
fn request_format(headers: &HeaderMap) -> Result<Format, Failure> {
    let Some(v) = headers.get(header::CONTENT_TYPE) else {
        return Ok(Format::Json);
    };
    match essence(v.to_str().unwrap_or("")).as_str() {
        JSON => Ok(Format::Json),
        PROTOBUF => Ok(Format::Protobuf),
        other => Err(Failure::UnsupportedMediaType(format!(
            "Content-Type {other:?} is not supported; use {JSON} or {PROTOBUF}"
        ))),
    }
}

/// The response's encoding from `Accept`: protobuf or JSON when named,
/// else (absent, `*/*`, `application/*`) the request's own encoding.
fn response_format(headers: &HeaderMap, request: Format) -> Result<Format, Failure> {
    let accept: Vec<String> = headers
        .get_all(header::ACCEPT)
        .iter()
        .flat_map(|v| v.to_str().unwrap_or("").split(','))
        .map(essence)
        .filter(|s| !s.is_empty())
        .collect();
    if accept.is_empty() || accept.iter().any(|a| a == "*/*" || a == "application/*") {
        return Ok(request);
    }
    if accept.iter().any(|a| a == PROTOBUF) {
        Ok(Format::Protobuf)
    } else if accept.iter().any(|a| a == JSON) {
        Ok(Format::Json)
    } else {
        Err(Failure::NotAcceptable(format!(
            "Accept {:?} names no supported type; use {JSON} or {PROTOBUF}",
            accept.join(", ")
        )))
    }
}

/// A declared length over the limit is refused before any byte is read,
/// so that a client sending `Expect: 100-continue` is not asked for the
/// body (the connection then lingers: `linger.rs`).
fn declared_too_large(headers: &HeaderMap, limit: usize) -> Result<(), Failure> {
    let declared = headers
        .get(header::CONTENT_LENGTH)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.trim().parse::<u64>().ok());
    match declared {
        Some(n) if n > limit as u64 => Err(Failure::TooLarge { limit }),
        _ => Ok(()),
    }
}

fn body_failure(e: BytesRejection, format: Format, limit: usize) -> Failure {
    if matches!(
        e,
        BytesRejection::FailedToBufferBody(FailedToBufferBody::LengthLimitError(_))
    ) {
        return Failure::TooLarge { limit };
    }
    let message = format!("cannot read the request body: {e}");
    match format {
        Format::Json => Failure::Planner(Error::InvalidJson { message }),
        Format::Protobuf => Failure::InvalidProtobuf(message),
    }
}

/// A request body with the encodings of the request and of its answer.
pub struct Negotiated {
    body: Bytes,
    request: Format,
    response: Format,
}

impl FromRequest<Arc<Shared>> for Negotiated {
    type Rejection = Failure;

    async fn from_request(req: Request, state: &Arc<Shared>) -> Result<Self, Failure> {
        let request = request_format(req.headers())?;
        let response = response_format(req.headers(), request)?;
        declared_too_large(req.headers(), state.body_limit)?;
        let body = Bytes::from_request(req, state)
            .await
            .map_err(|e| body_failure(e, request, state.body_limit))?;
        Ok(Negotiated {
            body,
            request,
            response,
        })
    }
}

impl Negotiated {
    fn decode<C: Call>(&self) -> Result<C, Failure> {
        match self.request {
            Format::Json => Ok(api::decode_json(&self.body)?),
            Format::Protobuf => {
                let msg = <C::Proto as prost::Message>::decode(&self.body[..])
                    .map_err(|e| Failure::InvalidProtobuf(e.to_string()))?;
                Ok(C::from_proto(msg)?)
            }
        }
    }

    fn encode<C: Call>(&self, out: &C::Output) -> Response {
        match self.response {
            Format::Json => axum::Json(out).into_response(),
            Format::Protobuf => (
                [(header::CONTENT_TYPE, PROTOBUF)],
                prost::Message::encode_to_vec(&C::ProtoOutput::from(out)),
            )
                .into_response(),
        }
    }
}

/// Evaluate one given hip trajectory (docs/api.md `evaluate`).
#[utoipa::path(
    post, path = "/v1/evaluate", tag = "planner",
    request_body(
        description = "JSON, or protobuf `gaitplan.v1.EvaluateRequest` with Content-Type application/x-protobuf",
        content((EvaluateRequest = "application/json"), ("application/x-protobuf"))
    ),
    responses(
        (status = 200, description = "The margin report (protobuf `gaitplan.v1.EvaluateResponse` with Accept: application/x-protobuf)",
         content((crate::plan::evaluate::Report = "application/json"), ("application/x-protobuf"))),
        (status = "4XX", description = "Bad input or a refused call (docs/api.md *Errors*)", body = ErrorBody),
        (status = "5XX", description = "Shutting down (503) or past the deadline (504)", body = ErrorBody),
    )
)]
async fn evaluate(State(s): State<Arc<Shared>>, body: Negotiated) -> Result<Response, Failure> {
    let req: EvaluateRequest = body.decode()?;
    let out = s.call(req, s.deadline).await?;
    Ok(body.encode::<EvaluateRequest>(&out))
}

/// The paper's grid search of the hip knots (docs/api.md `plan`).
#[utoipa::path(
    post, path = "/v1/plan", tag = "planner",
    request_body(
        description = "JSON, or protobuf `gaitplan.v1.PlanRequest` with Content-Type application/x-protobuf",
        content((PlanRequest = "application/json"), ("application/x-protobuf"))
    ),
    responses(
        (status = 200, description = "The best grid point and its report (protobuf `gaitplan.v1.PlanResponse` with Accept: application/x-protobuf)",
         content((crate::plan::search::Plan = "application/json"), ("application/x-protobuf"))),
        (status = "4XX", description = "Bad input or a refused call (docs/api.md *Errors*)", body = ErrorBody),
        (status = "5XX", description = "Shutting down (503) or past the deadline (504)", body = ErrorBody),
    )
)]
async fn plan(State(s): State<Arc<Shared>>, body: Negotiated) -> Result<Response, Failure> {
    let req: PlanRequest = body.decode()?;
    let out = s.call(req, s.deadline).await?;
    Ok(body.encode::<PlanRequest>(&out))
}

/// Refine the hip knots with the SQP (docs/api.md `optimise`).
#[utoipa::path(
    post, path = "/v1/optimise", tag = "planner",
    request_body(
        description = "JSON, or protobuf `gaitplan.v1.OptimiseRequest` with Content-Type application/x-protobuf",
        content((OptimiseRequest = "application/json"), ("application/x-protobuf"))
    ),
    responses(
        (status = 200, description = "The optimised hip, its report and every iteration (protobuf `gaitplan.v1.OptimiseResponse` with Accept: application/x-protobuf)",
         content((crate::plan::optimise::Optimised = "application/json"), ("application/x-protobuf"))),
        (status = "4XX", description = "Bad input or a refused call (docs/api.md *Errors*)", body = ErrorBody),
        (status = "5XX", description = "Shutting down (503) or past the deadline (504)", body = ErrorBody),
    )
)]
async fn optimise(State(s): State<Arc<Shared>>, body: Negotiated) -> Result<Response, Failure> {
    let req: OptimiseRequest = body.decode()?;
    let out = s.call(req, s.deadline).await?;
    Ok(body.encode::<OptimiseRequest>(&out))
}

/// A footstep walk's continuation from the robot's measured state
/// (docs/api.md `replan`).
#[utoipa::path(
    post, path = "/v1/replan", tag = "planner",
    request_body(
        description = "JSON (a walk request and `from`), or protobuf `gaitplan.v1.ReplanRequest` with Content-Type application/x-protobuf",
        content((crate::api::replan::ReplanRequest = "application/json"), ("application/x-protobuf"))
    ),
    responses(
        (status = 200, description = "The continuation's walk report, whether it is capturable, and its hip (protobuf `gaitplan.v1.ReplanResponse` with Accept: application/x-protobuf)",
         content((crate::plan::replan::Replanned = "application/json"), ("application/x-protobuf"))),
        (status = "4XX", description = "Bad input or a refused call (docs/api.md *Errors*)", body = ErrorBody),
        (status = "5XX", description = "Shutting down (503) or past the deadline (504)", body = ErrorBody),
    )
)]
async fn replan(State(s): State<Arc<Shared>>, body: Negotiated) -> Result<Response, Failure> {
    use crate::api::replan::ReplanRequest;
    let req: ReplanRequest = body.decode()?;
    let out = s.call(req, s.deadline).await?;
    Ok(body.encode::<ReplanRequest>(&out))
}

/// Choose the foot motion for the robot's actuators (docs/api.md `design`).
#[utoipa::path(
    post, path = "/v1/design", tag = "planner",
    request_body(
        description = "JSON, or protobuf `gaitplan.v1.DesignRequest` with Content-Type application/x-protobuf",
        content((DesignRequest = "application/json"), ("application/x-protobuf"))
    ),
    responses(
        (status = 200, description = "The Pareto front of the candidate foot motions, the recommended one and the counts (protobuf `gaitplan.v1.DesignResponse` with Accept: application/x-protobuf)",
         content((crate::plan::design::Design = "application/json"), ("application/x-protobuf"))),
        (status = "4XX", description = "Bad request, with the field at fault", body = ErrorBody),
    )
)]
async fn design(State(s): State<Arc<Shared>>, body: Negotiated) -> Result<Response, Failure> {
    let req: DesignRequest = body.decode()?;
    let out = s.call(req, s.deadline).await?;
    Ok(body.encode::<DesignRequest>(&out))
}

/// The planned motion as MJCF, URDF, a ROS 2 JointTrajectory, a CSV
/// (docs/simulation.md) or a ROS 2 recording in MCAP (docs/ros.md).
#[utoipa::path(
    post, path = "/v1/export", tag = "planner",
    params(
        ("format" = String, Query, description = "`mjcf`, `urdf`, `joint-trajectory`, `csv` or `mcap`"),
        ("op" = Option<String>, Query, description = "the request's call: `evaluate` (default), `plan` or `optimise`"),
    ),
    request_body(description = "An evaluate, plan or optimise request (JSON)", content(("application/json"))),
    responses(
        (status = 200, description = "The exported files", body = crate::export::Export),
        (status = "4XX", description = "Bad input or a refused call (docs/api.md *Errors*)", body = ErrorBody),
        (status = "5XX", description = "Shutting down (503) or past the deadline (504)", body = ErrorBody),
    )
)]
async fn export(
    State(s): State<Arc<Shared>>,
    uri: axum::http::Uri,
    body: Negotiated,
) -> Result<Response, Failure> {
    let (mut format, mut op) = (None, crate::export::Op::default());
    for pair in uri
        .query()
        .unwrap_or("")
        .split('&')
        .filter(|p| !p.is_empty())
    {
        match pair.split_once('=').unwrap_or((pair, "")) {
            ("format", v) => format = Some(crate::export::Format::parse(v, "format")?),
            ("op", v) => op = crate::export::Op::parse(v, "op")?,
            _ => {}
        }
    }
    let format = format.ok_or_else(|| {
        Error::field(
            "format",
            "is required: ?format=mjcf|urdf|joint-trajectory|csv|mcap",
        )
    })?;
    let out = s
        .run_blocking(s.deadline, move |_| {
            crate::export::export_json(op, format, &body.body)
        })
        .await??;
    Ok(axum::Json(out).into_response())
}

/// One NDJSON line answered: the response, or `{"error": …}`.
fn answer_line<C: Call>(line: &[u8]) -> (Vec<u8>, u64) {
    let result = api::decode_json::<C>(line).and_then(|req| req.job()?.run());
    let evaluations = C::Job::evaluations(&result);
    let text = match result {
        Ok(out) => serde_json::to_vec(&out),
        Err(e) => serde_json::to_vec(&ErrorBody::from(&e)),
    };
    (text.expect("responses serialise"), evaluations)
}

/// Answers every non-blank line, in order, in parallel; once cancelled,
/// the lines not yet started are skipped (nobody reads the answer).
fn answer_lines<C: Call>(body: &[u8], cancelled: &Cancelled) -> (Vec<u8>, u64) {
    let lines: Vec<&[u8]> = body
        .split(|&b| b == b'\n')
        .filter(|l| !l.trim_ascii().is_empty())
        .collect();
    let answers: Vec<(Vec<u8>, u64)> = lines
        .par_iter()
        .map(|l| {
            if cancelled.is_set() {
                (Vec::new(), 0)
            } else {
                answer_line::<C>(l)
            }
        })
        .collect();
    let mut out = Vec::new();
    let mut evaluations = 0;
    for (text, n) in answers {
        out.extend_from_slice(&text);
        out.push(b'\n');
        evaluations += n;
    }
    (out, evaluations)
}

/// What a `/v1/batch` line is a request for.
#[derive(Debug, Clone, Copy)]
enum BatchOp {
    Evaluate,
    Plan,
    Optimise,
    Design,
}

impl BatchOp {
    /// `?op=` (default `evaluate`).
    fn from_query(query: Option<&str>) -> Result<BatchOp, Failure> {
        let mut op = BatchOp::Evaluate;
        for pair in query.unwrap_or("").split('&').filter(|p| !p.is_empty()) {
            let (key, value) = pair.split_once('=').unwrap_or((pair, ""));
            if key == "op" {
                op = match value {
                    v if v == EvaluateRequest::OP => BatchOp::Evaluate,
                    v if v == PlanRequest::OP => BatchOp::Plan,
                    v if v == OptimiseRequest::OP => BatchOp::Optimise,
                    v if v == DesignRequest::OP => BatchOp::Design,
                    other => {
                        return Err(Error::field(
                            "op",
                            format!(
                                "unknown op {other:?}; use \"evaluate\", \"plan\", \"optimise\" \
                                 or \"design\""
                            ),
                        )
                        .into())
                    }
                };
            }
        }
        Ok(op)
    }
}

/// An NDJSON batch: its op and its lines.
pub struct Batch {
    op: BatchOp,
    body: Bytes,
}

impl FromRequest<Arc<Shared>> for Batch {
    type Rejection = Failure;

    async fn from_request(req: Request, state: &Arc<Shared>) -> Result<Self, Failure> {
        let op = BatchOp::from_query(req.uri().query())?;
        if let Some(v) = req.headers().get(header::CONTENT_TYPE) {
            let ct = essence(v.to_str().unwrap_or(""));
            if ![NDJSON, "application/jsonl", JSON, "text/plain"].contains(&ct.as_str()) {
                return Err(Failure::UnsupportedMediaType(format!(
                    "Content-Type {ct:?} is not supported by /v1/batch; send {NDJSON} \
                     (protobuf batches are gRPC streams)"
                )));
            }
        }
        declared_too_large(req.headers(), state.body_limit)?;
        let body = Bytes::from_request(req, state)
            .await
            .map_err(|e| body_failure(e, Format::Json, state.body_limit))?;
        Ok(Batch { op, body })
    }
}

impl Batch {
    /// Answers every line (CPU-bound), counting the evaluations.
    fn answer(&self, metrics: &Metrics, cancelled: &Cancelled) -> Vec<u8> {
        let (out, n, op) = match self.op {
            BatchOp::Evaluate => {
                let (out, n) = answer_lines::<EvaluateRequest>(&self.body, cancelled);
                (out, n, EvaluateRequest::OP)
            }
            BatchOp::Plan => {
                let (out, n) = answer_lines::<PlanRequest>(&self.body, cancelled);
                (out, n, PlanRequest::OP)
            }
            BatchOp::Optimise => {
                let (out, n) = answer_lines::<OptimiseRequest>(&self.body, cancelled);
                (out, n, OptimiseRequest::OP)
            }
            BatchOp::Design => {
                let (out, n) = answer_lines::<DesignRequest>(&self.body, cancelled);
                (out, n, DesignRequest::OP)
            }
        };
        metrics.evaluations(op, n);
        out
    }
}

/// NDJSON: one request per line, one response or `{"error": …}` line per
/// request, in order; a bad line does not fail the others.
#[utoipa::path(
    post, path = "/v1/batch", tag = "planner",
    params(("op" = Option<String>, Query, description = "`evaluate` (default), `plan` or `optimise`")),
    request_body(description = "One JSON request per line", content(("application/x-ndjson"))),
    responses(
        (status = 200, description = "One JSON response or `{\"error\": …}` per request line, in order", content(("application/x-ndjson"))),
        (status = "4XX", description = "Unknown op, unsupported Content-Type, too large or overloaded", body = ErrorBody),
        (status = "5XX", description = "Shutting down (503) or past the deadline (504)", body = ErrorBody),
    )
)]
async fn batch(State(s): State<Arc<Shared>>, batch: Batch) -> Result<Response, Failure> {
    let metrics = s.metrics.clone();
    let out = s
        .run_blocking(s.deadline, move |cancelled| {
            batch.answer(&metrics, cancelled)
        })
        .await?;
    Ok(([(header::CONTENT_TYPE, NDJSON)], out).into_response())
}

/// Liveness: the process answers.
#[utoipa::path(get, path = "/healthz", tag = "operations",
    responses((status = 200, description = "Alive", body = String, content_type = "text/plain")))]
async fn healthz() -> &'static str {
    "ok\n"
}

/// Readiness: 503 `unavailable` once the server is draining.
#[utoipa::path(get, path = "/readyz", tag = "operations",
    responses(
        (status = 200, description = "Ready to take calls", body = String, content_type = "text/plain"),
        (status = 503, description = "Shutting down", body = ErrorBody),
    ))]
async fn readyz(State(s): State<Arc<Shared>>) -> Result<&'static str, Failure> {
    if s.draining() {
        Err(Failure::Unavailable)
    } else {
        Ok("ready\n")
    }
}

/// Prometheus text exposition.
#[utoipa::path(get, path = "/metrics", tag = "operations",
    responses((status = 200, description = "Prometheus text format 0.0.4", body = String, content_type = "text/plain")))]
async fn metrics(State(s): State<Arc<Shared>>) -> Response {
    (
        [(
            header::CONTENT_TYPE,
            "text/plain; version=0.0.4; charset=utf-8",
        )],
        s.metrics.render(),
    )
        .into_response()
}

/// This document.
#[utoipa::path(get, path = "/openapi.json", tag = "operations",
    responses((status = 200, description = "OpenAPI 3 document of this service", content_type = "application/json")))]
async fn openapi(Extension(doc): Extension<Arc<str>>) -> Response {
    ([(header::CONTENT_TYPE, JSON)], doc.to_string()).into_response()
}

/// The JSON Schema of every request and response body (`json_schema.rs`).
#[utoipa::path(get, path = "/schema/v1.json", tag = "operations",
    responses((status = 200, description = "JSON Schema (draft 2020-12) of the request and response bodies", content_type = "application/schema+json")))]
async fn schema(Extension(schema): Extension<JsonSchema>) -> Response {
    (
        [(header::CONTENT_TYPE, "application/schema+json")],
        schema.0.to_string(),
    )
        .into_response()
}

/// The served JSON Schema document.
#[derive(Clone)]
struct JsonSchema(Arc<str>);

async fn not_found(req: Request) -> Failure {
    Failure::NotFound {
        path: req.uri().path().to_string(),
    }
}

async fn method_not_allowed() -> Failure {
    Failure::MethodNotAllowed
}

#[derive(OpenApi)]
#[openapi(
    info(
        title = "gaitplan",
        description = "Walking patterns for biped robots (Huang et al.): ZMP stability margins, grid search of the hip knots. The contract is docs/api.md; the gRPC service gaitplan.v1.Planner carries the same messages."
    ),
    components(schemas(ErrorBody))
)]
struct ApiDoc;

/// Counts every HTTP request by route and status (`/metrics`).
async fn track(State(s): State<Arc<Shared>>, req: Request, next: Next) -> Response {
    let endpoint = req
        .extensions()
        .get::<MatchedPath>()
        .map_or("unmatched", MatchedPath::as_str)
        .to_string();
    let _in_flight = s.metrics.in_flight("http");
    let start = Instant::now();
    let response = next.run(req).await;
    s.metrics.observe(
        "http",
        &endpoint,
        response.status().as_str(),
        start.elapsed(),
    );
    response
}

/// The HTTP listener's router, `/openapi.json` included.
pub fn router(shared: Arc<Shared>) -> Router {
    let (router, doc) = OpenApiRouter::with_openapi(ApiDoc::openapi())
        .routes(routes!(evaluate))
        .routes(routes!(plan))
        .routes(routes!(optimise))
        .routes(routes!(replan))
        .routes(routes!(design))
        .routes(routes!(batch))
        .routes(routes!(export))
        .routes(routes!(healthz))
        .routes(routes!(readyz))
        .routes(routes!(metrics))
        .routes(routes!(openapi))
        .routes(routes!(schema))
        .split_for_parts();
    let doc: Arc<str> = doc.to_json().expect("the document serialises").into();
    let schema = crate::service::json_schema::from_openapi(
        &serde_json::from_str(&doc).expect("the document is JSON"),
    );
    let schema = JsonSchema(schema.to_string().into());
    let router = router
        .merge(crate::service::viewer::router())
        .fallback(not_found)
        .method_not_allowed_fallback(method_not_allowed);
    #[cfg(feature = "fault-injection")]
    let router = router.layer(axum::middleware::from_fn_with_state(
        shared.clone(),
        crate::service::faults::inject,
    ));
    let router = router
        .layer(axum::middleware::from_fn_with_state(
            shared.clone(),
            crate::service::layers::auth_http,
        ))
        .layer(crate::service::panics::http_layer())
        .layer(axum::middleware::from_fn_with_state(shared.clone(), track))
        .layer(Extension(doc))
        .layer(Extension(schema))
        .layer(DefaultBodyLimit::max(shared.body_limit))
        .with_state(shared);
    with_request_ids(router, true)
}
