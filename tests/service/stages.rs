//! Prepared stages are shared between calls and transports: the second
//! evaluate of a model finds its stage (a hit in `/metrics`) whether it
//! comes over HTTP or gRPC, and the answer is the library's either way.

use crate::common::*;
use gaitplan::api::proto::pb;

/// A sampling no other test uses, so that its first call is a miss.
const BODY: &str = r#"{"sampling": {"dt": 0.0045}, "hip": {"x_sd": 0.16, "x_ed": 0.31}}"#;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn evaluate_reuses_the_stage_across_transports() {
    let s = start_default().await;
    let c = http_client();
    let hits = r#"gaitplan_stage_cache_total{result="hit"}"#;
    let misses = r#"gaitplan_stage_cache_total{result="miss"}"#;
    let (h0, m0) = (s.metric(&c, hits).await, s.metric(&c, misses).await);
    let first = c
        .post(s.url("/v1/evaluate"))
        .body(BODY)
        .send()
        .await
        .unwrap();
    assert_eq!(first.status(), 200);
    let first: serde_json::Value = serde_json::from_slice(&first.bytes().await.unwrap()).unwrap();
    assert_same(&first, &library_evaluate(BODY), "first");
    assert!(s.metric(&c, misses).await >= m0 + 1.0);
    let h1 = s.metric(&c, hits).await;

    let mut planner = s.planner().await;
    let got = planner
        .evaluate(to_typed::<pb::EvaluateRequest>(
            BODY,
            "gaitplan.v1.EvaluateRequest",
        ))
        .await
        .unwrap()
        .into_inner();
    let mut bytes = Vec::new();
    prost::Message::encode(&got, &mut bytes).unwrap();
    assert_same(
        &protobuf_to_json(&bytes, "gaitplan.v1.EvaluateResponse"),
        &as_protobuf_json(&library_evaluate(BODY)),
        "grpc",
    );
    let again = c
        .post(s.url("/v1/evaluate"))
        .body(BODY)
        .send()
        .await
        .unwrap();
    let again: serde_json::Value = serde_json::from_slice(&again.bytes().await.unwrap()).unwrap();
    assert_eq!(again, first);
    // Both later calls found the stage the first one prepared.
    assert!(s.metric(&c, hits).await >= h1 + 2.0, "{h0} {h1}");
}
