//! `optimise` over both transports: the library's answer to the bit, in
//! JSON, protobuf and gRPC; a long optimisation stops when its client goes.

use crate::common::*;
use serde_json::Value;

const OPTIMISE: &str = r#"{"preset": "paper-fig8", "knots_per_phase": 1, "steps": 1}"#;

fn library_optimise(json: &str) -> Value {
    serde_json::to_value(gaitplan::api::optimise_json(json.as_bytes()).unwrap()).unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn optimise_is_the_library_answer_over_every_encoding() {
    let s = start_default().await;
    let c = http_client();
    let want = library_optimise(OPTIMISE);
    assert_eq!(want["status"], "converged");
    assert!(want["walk"]["margin"]["whole"]["min"].is_number());

    let r = c
        .post(s.url("/v1/optimise"))
        .header("content-type", "application/json")
        .body(OPTIMISE)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    let got: Value = serde_json::from_slice(&r.bytes().await.unwrap()).unwrap();
    assert_same(&got, &want, "json");

    let r = c
        .post(s.url("/v1/optimise"))
        .header("content-type", PROTOBUF)
        .header("accept", PROTOBUF)
        .body(json_to_protobuf(OPTIMISE, "gaitplan.v1.OptimiseRequest"))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    let body = r.bytes().await.unwrap();
    let got = protobuf_to_json(&body, "gaitplan.v1.OptimiseResponse");
    assert_same(&got, &as_protobuf_json(&want), "protobuf");

    let reply = s
        .planner()
        .await
        .optimise(to_typed::<gaitplan::api::proto::pb::OptimiseRequest>(
            OPTIMISE,
            "gaitplan.v1.OptimiseRequest",
        ))
        .await
        .unwrap()
        .into_inner();
    let got = protobuf_to_json(
        &prost::Message::encode_to_vec(&reply),
        "gaitplan.v1.OptimiseResponse",
    );
    assert_same(&got, &as_protobuf_json(&want), "grpc");

    // Bad options name their field over both transports.
    let r = c
        .post(s.url("/v1/optimise"))
        .header("content-type", "application/json")
        .body(r#"{"knots_per_phase": 99}"#)
        .send()
        .await
        .unwrap();
    let (status, e) = error_of(r).await;
    assert_eq!(
        (status, e["error"]["field"].as_str()),
        (422, Some("knots_per_phase"))
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_abandoned_optimisation_stops_and_frees_its_slot() {
    let mut config = gaitplan::service::server::Config::ephemeral();
    config.concurrency = std::num::NonZeroUsize::new(1);
    let s = start(config).await;
    let c = http_client();
    // Held before its third SQP iteration: the client always leaves first.
    let gone = s.spawn_post("/v1/optimise", &hold(3), r#"{"preset": "paper-fig8"}"#);
    s.wait_held(&c, 1).await;
    gone.abort();
    assert!(gone.await.unwrap_err().is_cancelled());
    // The slot frees once the SQP notices, before that iteration.
    let series = r#"gaitplan_planner_cancelled_total{op="optimise"}"#;
    s.wait_metric(&c, series, 1.0).await;
    assert_eq!(s.metric(&c, series).await, 1.0);
    s.wait_admitted(&c).await;
}
