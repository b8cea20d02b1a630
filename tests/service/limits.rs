//! Limits: load shedding, deadlines and body caps over both transports,
//! and `/metrics` counting what was just asked.

use crate::common::*;
use gaitplan::api::proto::pb;
use gaitplan::service::server::Config;
use std::num::NonZeroUsize;
use std::time::Duration;
use tonic::Code;

/// With one slot, a second call while a plan holds it is shed at once
/// (429 / RESOURCE_EXHAUSTED: answered while the plan is still held, so not
/// queued behind it), and the plan still succeeds once released.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_full_server_sheds_instead_of_queueing() {
    let mut config = Config::ephemeral();
    config.concurrency = NonZeroUsize::new(1);
    let s = start(config).await;
    let c = http_client();
    let held = s.spawn_post("/v1/plan", &hold(1), PLAN);
    s.wait_held(&c, 1).await;

    let r = s.post_evaluate(&c).await;
    assert_eq!(r.headers()["retry-after"], "1");
    let (status, e) = error_of(r).await;
    assert_eq!(
        (status, e["error"]["code"].as_str()),
        (429, Some("overloaded")),
        "{e}"
    );
    let status = s
        .planner()
        .await
        .evaluate(pb::EvaluateRequest::default())
        .await
        .unwrap_err();
    assert_eq!(status.code(), Code::ResourceExhausted);
    assert_eq!(error_code(&status), "overloaded");
    assert!(!held.is_finished(), "shed while the plan holds the slot");

    s.release(&c).await;
    let done = held.await.unwrap().unwrap();
    assert_eq!(done.status(), 200);
    assert_bytes(
        &done.bytes().await.unwrap(),
        &library_plan_bytes(PLAN),
        "the held plan",
    );
    let r = s.post_evaluate(&c).await;
    assert_eq!(r.status(), 200, "the slot is free again");
}

/// A plan held past its deadline is answered 504 (it can end no other way).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn calls_past_their_deadline_are_answered_504() {
    let mut config = Config::ephemeral();
    config.request_deadline = Duration::from_millis(100);
    let s = start(config).await;
    let c = http_client();
    let (status, e) = error_of(
        c.post(s.url("/v1/plan"))
            .header(FAULT, hold(1))
            .body(PLAN)
            .send()
            .await
            .unwrap(),
    )
    .await;
    assert_eq!(
        (status, e["error"]["code"].as_str()),
        (504, Some("deadline_exceeded")),
        "{e}"
    );
    s.wait_metric(&c, r#"gaitplan_planner_cancelled_total{op="plan"}"#, 1.0)
        .await;
}

/// A batch past its deadline stops computing between lines instead of
/// finishing work nobody will read: held in its fourth line until the
/// deadline, it has done three lines' work and no more.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_expired_batch_stops_between_lines() {
    let mut config = Config::ephemeral();
    config.request_deadline = Duration::from_millis(100);
    let s = start(config).await;
    let c = http_client();
    let line = r#"{"search": {"resolution": 0.01}}"#;
    let per_line = library_plan(line)["search"]["evaluated"].as_f64().unwrap() + 1.0;
    let lines = 200;
    let body = format!("{line}\n").repeat(lines);
    // The start, then one check before each line: held before the fourth
    // line starts.
    let r = c
        .post(s.url("/v1/batch?op=plan"))
        .header(FAULT, hold(5))
        .body(body)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 504);
    // The batch counts its evaluations when it stops.
    let series = r#"gaitplan_planner_evaluations_total{op="plan"}"#;
    s.wait_metric(&c, series, 1.0).await;
    let evaluated = s.metric(&c, series).await;
    assert_eq!(evaluated, 3.0 * per_line, "three lines of {lines}");
}

/// The server answers an expired `grpc-timeout` itself with
/// DEADLINE_EXCEEDED. Sent by hand over HTTP/2: tonic's client would give
/// up first, at the same instant, with a local CANCELLED.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn grpc_timeout_is_honoured() {
    let s = start_default().await;
    let h2 = reqwest::Client::builder()
        .http2_prior_knowledge()
        .build()
        .unwrap();
    let message = json_to_protobuf(PLAN, "gaitplan.v1.PlanRequest");
    let mut frame = vec![0u8];
    frame.extend_from_slice(&(message.len() as u32).to_be_bytes());
    frame.extend_from_slice(&message);
    let r = h2
        .post(format!("http://{}/gaitplan.v1.Planner/Plan", s.grpc))
        .header("content-type", "application/grpc")
        .header("te", "trailers")
        .header("grpc-timeout", "100m")
        .header(FAULT, hold(1))
        .body(frame)
        .send()
        .await
        .unwrap();
    let header = |name: &str| {
        r.headers()
            .get(name)
            .map(|v| v.to_str().unwrap().to_string())
    };
    assert_eq!(
        header("grpc-status").as_deref(),
        Some("4"),
        "DEADLINE_EXCEEDED"
    );
    assert_eq!(
        header("gaitplan-error-code").as_deref(),
        Some("deadline_exceeded")
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bodies_over_the_limit_are_413() {
    let mut config = Config::ephemeral();
    config.body_limit = 1000;
    let s = start(config).await;
    let c = http_client();
    let big = format!(r#"{{"preset": "{}"}}"#, "x".repeat(2000));
    for path in ["/v1/evaluate", "/v1/plan", "/v1/batch"] {
        let (status, e) =
            error_of(c.post(s.url(path)).body(big.clone()).send().await.unwrap()).await;
        assert_eq!(
            (status, e["error"]["code"].as_str()),
            (413, Some("too_large")),
            "{path}: {e}"
        );
    }
    let r = c
        .post(s.url("/v1/evaluate"))
        .header("content-type", PROTOBUF)
        .body(vec![0u8; 1001])
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 413);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn metrics_count_the_requests_just_made() {
    let s = start_default().await;
    let c = http_client();
    let good = r#"{"hip": {"x_sd": 0.12, "x_ed": 0.33}}"#;
    for _ in 0..2 {
        assert_eq!(
            c.post(s.url("/v1/evaluate"))
                .body(good)
                .send()
                .await
                .unwrap()
                .status(),
            200
        );
    }
    assert_eq!(
        c.post(s.url("/v1/evaluate"))
            .body("{}")
            .send()
            .await
            .unwrap()
            .status(),
        422
    );
    let plan = r#"{"search": {"resolution": 0.05}}"#;
    assert_eq!(
        c.post(s.url("/v1/plan"))
            .body(plan)
            .send()
            .await
            .unwrap()
            .status(),
        200
    );
    s.planner()
        .await
        .evaluate(to_typed::<pb::EvaluateRequest>(
            good,
            "gaitplan.v1.EvaluateRequest",
        ))
        .await
        .unwrap();

    let count = |endpoint: &str, status: &str, transport: &str| {
        format!(
            r#"gaitplan_requests_total{{endpoint="{endpoint}",status="{status}",transport="{transport}"}}"#
        )
    };
    assert_eq!(
        s.metric(&c, &count("/v1/evaluate", "200", "http")).await,
        2.0
    );
    assert_eq!(
        s.metric(&c, &count("/v1/evaluate", "422", "http")).await,
        1.0
    );
    assert_eq!(s.metric(&c, &count("/v1/plan", "200", "http")).await, 1.0);
    assert_eq!(
        s.metric(&c, &count("/gaitplan.v1.Planner/Evaluate", "OK", "grpc"))
            .await,
        1.0
    );
    let latency = r#"gaitplan_request_duration_seconds_count{endpoint="/v1/evaluate",status="200",transport="http"}"#;
    assert_eq!(s.metric(&c, latency).await, 2.0);
    let bucket = r#"gaitplan_request_duration_seconds_bucket{endpoint="/v1/plan",status="200",transport="http",le="+Inf"}"#;
    assert_eq!(s.metric(&c, bucket).await, 1.0);
    // 2 over HTTP and 1 over gRPC; the 422 never reached the planner.
    assert_eq!(
        s.metric(&c, r#"gaitplan_planner_evaluations_total{op="evaluate"}"#)
            .await,
        3.0
    );
    let evaluated = library_plan(plan)["search"]["evaluated"].as_f64().unwrap();
    assert_eq!(
        s.metric(&c, r#"gaitplan_planner_evaluations_total{op="plan"}"#)
            .await,
        evaluated + 1.0
    );
    // This very request is in flight.
    assert_eq!(
        s.metric(&c, r#"gaitplan_requests_in_flight{transport="http"}"#)
            .await,
        1.0
    );
}
