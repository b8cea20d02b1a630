//! gRPC: the Planner's answers equal the library's to the bit, batch
//! streams, docs/api.md's errors with their metadata and google.rpc.Status
//! details, health and reflection.

use crate::common::*;
use gaitplan::api::proto::pb;
use serde_json::Value;
use tokio_stream::StreamExt;
use tonic::codec::{Codec, DecodeBuf, Decoder, EncodeBuf, Encoder};
use tonic::{Code, Status};
use tonic_types::StatusExt;

fn assert_status(s: &Status, code: Code, error: &str, field: Option<&str>) {
    assert_eq!(s.code(), code, "{s:?}");
    let md = s.metadata();
    assert_eq!(
        md.get("gaitplan-error-code").unwrap().to_str().unwrap(),
        error,
        "{s:?}"
    );
    assert_eq!(
        md.get("gaitplan-error-field").map(|v| v.to_str().unwrap()),
        field,
        "{s:?}"
    );
    assert!(!s.message().is_empty());
    // The same, as google.rpc.Status details.
    let details = s.get_error_details();
    let info = details.error_info().expect("an ErrorInfo detail");
    assert_eq!(
        (info.reason.as_str(), info.domain.as_str()),
        (error, "gaitplan"),
        "{s:?}"
    );
    let violations: Vec<(&str, &str)> = details
        .bad_request()
        .map(|b| {
            b.field_violations
                .iter()
                .map(|v| (v.field.as_str(), v.description.as_str()))
                .collect()
        })
        .unwrap_or_default();
    let expected: Vec<(&str, &str)> = field.into_iter().map(|f| (f, s.message())).collect();
    assert_eq!(violations, expected, "{s:?}");
}

fn encode<M: prost::Message>(m: &M) -> Value {
    let name = std::any::type_name::<M>()
        .rsplit("::")
        .next()
        .unwrap()
        .to_string();
    protobuf_to_json(&m.encode_to_vec(), &format!("gaitplan.v1.{name}"))
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn unary_calls_are_the_library_answer() {
    let s = start_default().await;
    let mut planner = s.planner().await;
    let got = planner
        .evaluate(to_typed::<pb::EvaluateRequest>(
            CHECK_A,
            "gaitplan.v1.EvaluateRequest",
        ))
        .await
        .unwrap()
        .into_inner();
    assert_same(
        &encode(&got),
        &as_protobuf_json(&library_evaluate(CHECK_A)),
        "evaluate",
    );

    let plan = r#"{"preset": "paper-fig8", "search": {"resolution": 0.05, "map": true}}"#;
    let got = planner
        .plan(to_typed::<pb::PlanRequest>(plan, "gaitplan.v1.PlanRequest"))
        .await
        .unwrap()
        .into_inner();
    assert_same(
        &encode(&got),
        &as_protobuf_json(&library_plan(plan)),
        "plan",
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn batch_streams_answer_each_item_in_order() {
    let s = start_default().await;
    let mut planner = s.planner().await;
    let good = r#"{"hip": {"x_sd": 0.12, "x_ed": 0.33}}"#;
    let missing = r#"{"hip": {"x_sd": 0.12}}"#;
    let fig8 = r#"{"preset": "paper-fig8", "hip": {"x_sd": 0.2, "x_ed": 0.3}, "output": {"series": true}}"#;
    let requests: Vec<pb::EvaluateRequest> = [good, missing, fig8]
        .iter()
        .map(|j| to_typed(j, "gaitplan.v1.EvaluateRequest"))
        .collect();
    let items: Vec<pb::EvaluateBatchItem> = planner
        .evaluate_batch(tokio_stream::iter(requests))
        .await
        .unwrap()
        .into_inner()
        .collect::<Result<_, _>>()
        .await
        .unwrap();
    assert_eq!(items.len(), 3);
    for (i, (item, json)) in items.iter().zip([good, missing, fig8]).enumerate() {
        assert_eq!(item.index, Some(i as u32));
        match item.result.as_ref().unwrap() {
            pb::evaluate_batch_item::Result::Response(r) => {
                assert_same(&encode(r), &as_protobuf_json(&library_evaluate(json)), json)
            }
            pb::evaluate_batch_item::Result::Error(e) => assert_same(
                &encode(e),
                &as_protobuf_json(&library_evaluate_error(json)["error"]),
                json,
            ),
        }
    }
    assert!(matches!(
        items[1].result,
        Some(pb::evaluate_batch_item::Result::Error(_))
    ));

    let nowhere = r#"{"search": {"resolution": 0.05, "x_sd": [3, 3.1], "x_ed": [3, 3.1]}}"#;
    let small = r#"{"search": {"resolution": 0.05}}"#;
    let requests: Vec<pb::PlanRequest> = [nowhere, small]
        .iter()
        .map(|j| to_typed(j, "gaitplan.v1.PlanRequest"))
        .collect();
    let items: Vec<pb::PlanBatchItem> = planner
        .plan_batch(tokio_stream::iter(requests))
        .await
        .unwrap()
        .into_inner()
        .collect::<Result<_, _>>()
        .await
        .unwrap();
    use pb::plan_batch_item::Result as R;
    match (&items[0].result, &items[1].result) {
        (Some(R::Error(e)), Some(R::Response(r))) => {
            assert_eq!(e.code.as_deref(), Some("no_feasible_point"));
            assert_same(
                &encode(r),
                &as_protobuf_json(&library_plan(small)),
                "plan item",
            );
        }
        other => panic!("{other:?}"),
    }
}

/// Sends raw bytes as a Planner request, to test what tonic's client
/// would never send.
#[derive(Default, Clone)]
struct Raw;

impl Codec for Raw {
    type Encode = Vec<u8>;
    type Decode = Vec<u8>;
    type Encoder = Raw;
    type Decoder = Raw;
    fn encoder(&mut self) -> Raw {
        Raw
    }
    fn decoder(&mut self) -> Raw {
        Raw
    }
}

impl Encoder for Raw {
    type Item = Vec<u8>;
    type Error = Status;
    fn encode(&mut self, item: Vec<u8>, dst: &mut EncodeBuf<'_>) -> Result<(), Status> {
        bytes::BufMut::put_slice(dst, &item);
        Ok(())
    }
}

impl Decoder for Raw {
    type Item = Vec<u8>;
    type Error = Status;
    fn decode(&mut self, src: &mut DecodeBuf<'_>) -> Result<Option<Vec<u8>>, Status> {
        let mut v = vec![0; bytes::Buf::remaining(src)];
        bytes::Buf::copy_to_slice(src, &mut v);
        Ok(Some(v))
    }
}

async fn raw_call(s: &Running, method: &str, body: Vec<u8>) -> Result<Vec<u8>, Status> {
    let mut grpc = tonic::client::Grpc::new(s.channel().await);
    grpc.ready().await.unwrap();
    let path = format!("/gaitplan.v1.Planner/{method}").parse().unwrap();
    grpc.unary(tonic::Request::new(body), path, Raw)
        .await
        .map(tonic::Response::into_inner)
}

/// Every docs/api.md error class a request can cause, over gRPC.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_input_gets_api_md_statuses() {
    let mut config = gaitplan::service::server::Config::ephemeral();
    config.body_limit = 4096;
    let s = start(config).await;
    let mut planner = s.planner().await;
    let evaluate = |j: &str| to_typed::<pb::EvaluateRequest>(j, "gaitplan.v1.EvaluateRequest");
    let cases = [
        (
            r#"{"preset": "x", "hip": {"x_sd": 0.1, "x_ed": 0.3}}"#,
            Code::InvalidArgument,
            "invalid_field",
            Some("preset"),
        ),
        (
            r#"{"gait": {"double_support": 2.0}, "hip": {"x_sd": 0.1, "x_ed": 0.3}}"#,
            Code::InvalidArgument,
            "invalid_field",
            Some("gait.double_support"),
        ),
        ("{}", Code::InvalidArgument, "invalid_field", Some("hip")),
        (
            r#"{"hip": {"x_sd": 5, "x_ed": 0.33}}"#,
            Code::FailedPrecondition,
            "unreachable",
            Some("hip"),
        ),
        (
            r#"{"robot": {"gravity": 0.001}, "hip": {"x_sd": 0.12, "x_ed": 0.33}}"#,
            Code::FailedPrecondition,
            "airborne",
            Some("hip"),
        ),
    ];
    for (json, code, error, field) in cases {
        let status = planner.evaluate(evaluate(json)).await.unwrap_err();
        assert_status(&status, code, error, field);
        let library = library_evaluate_error(json);
        assert_eq!(
            status.message(),
            library["error"]["message"].as_str().unwrap()
        );
    }
    let nowhere = r#"{"search": {"resolution": 0.05, "x_sd": [3, 3.1], "x_ed": [3, 3.1]}}"#;
    let status = planner
        .plan(to_typed::<pb::PlanRequest>(
            nowhere,
            "gaitplan.v1.PlanRequest",
        ))
        .await
        .unwrap_err();
    assert_status(&status, Code::FailedPrecondition, "no_feasible_point", None);
    let three = pb::PlanRequest {
        search: Some(pb::SearchInput {
            x_ed: vec![0.3, 0.4, 0.5],
            ..Default::default()
        }),
        ..Default::default()
    };
    assert_status(
        &planner.plan(three).await.unwrap_err(),
        Code::InvalidArgument,
        "invalid_field",
        Some("search.x_ed"),
    );

    let status = raw_call(&s, "Evaluate", vec![0xff, 0xff, 0xff])
        .await
        .unwrap_err();
    assert_status(&status, Code::InvalidArgument, "invalid_protobuf", None);
    let big = pb::EvaluateRequest {
        preset: Some("x".repeat(5000)),
        ..Default::default()
    };
    let status = planner.evaluate(big.clone()).await.unwrap_err();
    assert_status(&status, Code::ResourceExhausted, "too_large", None);
    let mut stream = planner
        .evaluate_batch(tokio_stream::iter([
            evaluate(r#"{"hip": {"x_sd": 0.12, "x_ed": 0.33}}"#),
            big,
        ]))
        .await
        .unwrap()
        .into_inner();
    assert!(
        stream.next().await.unwrap().is_ok(),
        "the first item is answered"
    );
    let status = stream.next().await.unwrap().unwrap_err();
    assert_status(&status, Code::ResourceExhausted, "too_large", None);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn health_and_reflection_answer() {
    use tonic_health::pb::{
        health_check_response::ServingStatus, health_client::HealthClient, HealthCheckRequest,
    };
    use tonic_reflection::pb::v1::{
        server_reflection_client::ServerReflectionClient,
        server_reflection_request::MessageRequest, server_reflection_response::MessageResponse,
        ServerReflectionRequest,
    };
    let s = start_default().await;
    let mut health = HealthClient::new(s.channel().await);
    for service in ["", "gaitplan.v1.Planner"] {
        let r = health
            .check(HealthCheckRequest {
                service: service.into(),
            })
            .await
            .unwrap()
            .into_inner();
        assert_eq!(r.status(), ServingStatus::Serving, "{service:?}");
    }

    let mut reflection = ServerReflectionClient::new(s.channel().await);
    let ask = |m| ServerReflectionRequest {
        host: String::new(),
        message_request: Some(m),
    };
    let mut answers = reflection
        .server_reflection_info(tokio_stream::iter([
            ask(MessageRequest::ListServices(String::new())),
            ask(MessageRequest::FileContainingSymbol(
                "gaitplan.v1.Planner".into(),
            )),
        ]))
        .await
        .unwrap()
        .into_inner();
    let Some(MessageResponse::ListServicesResponse(list)) =
        answers.next().await.unwrap().unwrap().message_response
    else {
        panic!("a service list");
    };
    let names: Vec<String> = list.service.into_iter().map(|s| s.name).collect();
    for want in ["gaitplan.v1.Planner", "grpc.health.v1.Health"] {
        assert!(names.iter().any(|n| n == want), "{names:?}");
    }
    let Some(MessageResponse::FileDescriptorResponse(files)) =
        answers.next().await.unwrap().unwrap().message_response
    else {
        panic!("a file descriptor");
    };
    let file = <prost_types::FileDescriptorProto as prost::Message>::decode(
        &files.file_descriptor_proto[0][..],
    )
    .unwrap();
    assert_eq!(file.name.as_deref(), Some("gaitplan/v1/planner.proto"));
    // Evaluate, Plan, Optimise, Design, EvaluateBatch, PlanBatch, Replan,
    // ReplanStream.
    assert_eq!(file.service[0].method.len(), 8);
}
