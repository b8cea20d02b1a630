//! Faults: a panic in a handler or in a planner task is answered 500
//! `internal` / INTERNAL with an error body, and the server keeps serving.
//! The trigger (`x-gaitplan-fault`) exists only with the `fault-injection`
//! feature, which the crate's dev-dependency on itself turns on for tests.

use crate::common::*;
use gaitplan::api::proto::pb;
use tonic::Code;

const EVALUATE: &str = r#"{"hip": {"x_sd": 0.12, "x_ed": 0.33}}"#;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_panic_is_a_500_and_the_server_goes_on() {
    let s = start_default().await;
    let c = http_client();
    for fault in ["panic", "panic-in-planner"] {
        for _ in 0..3 {
            let r = c
                .post(s.url("/v1/evaluate"))
                .header("x-gaitplan-fault", fault)
                .header("x-request-id", "fault-test")
                .body(EVALUATE)
                .send()
                .await
                .expect("an answer, not a dropped connection");
            assert_eq!(r.headers()["x-request-id"], "fault-test");
            assert_eq!(r.headers()["content-type"], "application/json");
            let (status, e) = error_of(r).await;
            assert_eq!(status, 500, "{fault}: {e}");
            assert_eq!(e["error"]["code"], "internal");
            assert_eq!(e["error"]["message"], "internal error", "no detail leaks");
        }
        let r = c.post(s.url("/v1/evaluate")).body(EVALUATE).send().await;
        assert_eq!(r.unwrap().status(), 200, "served after a {fault}");
    }
    let panics = s
        .metric(
            &c,
            r#"gaitplan_requests_total{endpoint="/v1/evaluate",status="500",transport="http"}"#,
        )
        .await;
    assert_eq!(panics, 6.0, "each panic is counted as a 500");

    let mut planner = s.planner().await;
    let request: pb::EvaluateRequest = to_typed(EVALUATE, "gaitplan.v1.EvaluateRequest");
    for fault in ["panic", "panic-in-planner"] {
        let mut r = tonic::Request::new(request.clone());
        r.metadata_mut()
            .insert("x-gaitplan-fault", fault.parse().unwrap());
        let status = planner.evaluate(r).await.unwrap_err();
        assert_eq!(status.code(), Code::Internal, "{fault}: {status:?}");
        assert_eq!(error_code(&status), "internal");
        planner
            .evaluate(request.clone())
            .await
            .expect("the same connection serves the next call");
    }
    assert_eq!(c.get(s.url("/healthz")).send().await.unwrap().status(), 200);
    drop(planner);
    s.stop().await.unwrap();
}

/// The built binary (with this test build's fault hook) logs each panic as
/// JSON, in the request's span: where it happened, and what was answered.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_panic_leaves_an_error_line_in_its_request_span() {
    let server = Binary::start(&[]);
    let c = http_client();
    for fault in ["panic", "panic-in-planner"] {
        let r = c
            .post(format!("http://{}/v1/evaluate", server.http))
            .header("x-gaitplan-fault", fault)
            .header("x-request-id", format!("log-{fault}"))
            .body(EVALUATE)
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 500);
    }
    server.sigterm();
    let (exit, logs) = server.exit().await;
    assert!(exit.success());
    let messages = |id: &str| {
        logs.iter()
            .filter(|l| l["span"]["id"] == id && l["level"] == "ERROR")
            .map(|l| l["fields"]["message"].as_str().unwrap_or_default())
            .collect::<Vec<_>>()
    };
    // The panic itself, where it happened, then the answer given (then
    // tower-http's own "response failed" for the 500).
    assert_eq!(
        messages("log-panic")[..2],
        ["panicked", "handler panicked; answered 500"],
        "{logs:?}"
    );
    assert_eq!(
        messages("log-panic-in-planner")[..2],
        ["panicked", "planner task failed"],
        "{logs:?}"
    );
    let located = logs
        .iter()
        .filter(|l| l["fields"]["message"] == "panicked")
        .all(|l| {
            l["fields"]["location"]
                .as_str()
                .is_some_and(|p| p.starts_with("src/"))
        });
    assert!(located, "{logs:?}");
}
