//! `design` on every transport: HTTP JSON and protobuf, gRPC and the
//! NDJSON batch give the library's answer; bad input is 422 naming the
//! field; `/metrics` counts the design's hip trajectories.

use crate::common::*;
use gaitplan::api::design::DesignRequest;
use gaitplan::api::proto::pb;
use gaitplan::plan::design::Design;
use gaitplan::plan::Job;
use prost::Message;
use serde_json::Value;

const DESIGN: &str = r#"{"ranges": {"toe_off_angle": [-0.4, 0.0, 0.2], "apex_lift": [0.02, 0.16, 0.14]},
  "limits": {"knee": {"torque": 133.0}}, "hip_search": {"resolution": 0.05}}"#;

fn library() -> Design {
    gaitplan::api::decode_json::<DesignRequest>(DESIGN.as_bytes())
        .unwrap()
        .job()
        .and_then(|j| j.run())
        .unwrap()
}

/// DESIGN as a protobuf message, field by field.
fn proto_request() -> pb::DesignRequest {
    let range = |b: [f64; 3]| pb::Range { bounds: b.to_vec() };
    pb::DesignRequest {
        ranges: [
            ("toe_off_angle".to_string(), range([-0.4, 0.0, 0.2])),
            ("apex_lift".to_string(), range([0.02, 0.16, 0.14])),
        ]
        .into(),
        limits: [(
            "knee".to_string(),
            pb::JointLimit {
                torque: Some(133.0),
                velocity: None,
            },
        )]
        .into(),
        hip_search: Some(pb::HipSearch {
            resolution: Some(0.05),
            knots_per_phase: None,
        }),
        ..pb::DesignRequest::default()
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_transport_gives_the_librarys_design() {
    let s = start_default().await;
    let c = http_client();
    let want = library();
    let want_json = serde_json::to_value(&want).unwrap();
    assert!(!want.front.is_empty() && want.counts.rejected["knee_torque"] > 0);

    let r = c
        .post(s.url("/v1/design"))
        .body(DESIGN)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    let got: Value = serde_json::from_slice(&r.bytes().await.unwrap()).unwrap();
    assert_eq!(got, want_json);

    let want_pb = pb::DesignResponse::from(&want);
    let r = c
        .post(s.url("/v1/design"))
        .header("content-type", PROTOBUF)
        .body(proto_request().encode_to_vec())
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    let got = pb::DesignResponse::decode(&r.bytes().await.unwrap()[..]).unwrap();
    assert_eq!(got, want_pb);

    let got = s
        .planner()
        .await
        .design(proto_request())
        .await
        .unwrap()
        .into_inner();
    assert_eq!(got, want_pb);

    let body = format!(
        "{}\n{}\n",
        DESIGN.replace('\n', " "),
        r#"{"ranges": {"x": [0, 1, 1]}}"#
    );
    let r = c
        .post(s.url("/v1/batch?op=design"))
        .body(body)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    let text = r.text().await.unwrap();
    let lines: Vec<Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 2);
    assert_eq!(lines[0], want_json);
    assert_eq!(lines[1]["error"]["field"], "ranges.x");

    // Three designs answered: HTTP JSON, HTTP protobuf, gRPC (and one line).
    let series = r#"gaitplan_planner_evaluations_total{op="design"}"#;
    s.wait_metric(&c, series, 4.0 * want.counts.evaluated as f64)
        .await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_designs_are_422_naming_the_field_on_both_transports() {
    let s = start_default().await;
    let c = http_client();
    let r = c
        .post(s.url("/v1/design"))
        .body(r#"{"limits": {"knee": {"torque": -1}}}"#)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 422);
    let body: Value = serde_json::from_slice(&r.bytes().await.unwrap()).unwrap();
    assert_eq!(body["error"]["field"], "limits.knee.torque");

    let mut req = proto_request();
    req.ranges.insert(
        "apex_x".into(),
        pb::Range {
            bounds: vec![0.3, 0.2, 0.01],
        },
    );
    let status = s.planner().await.design(req).await.unwrap_err();
    assert_eq!(status.code(), tonic::Code::InvalidArgument);
    assert_eq!(
        status.metadata().get("gaitplan-error-field").unwrap(),
        "ranges.apex_x"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_abandoned_design_stops_before_its_other_candidates() {
    // 38 candidates on the 5 mm hip grid, held at its 100th check (the
    // first candidates' grid points): the client always leaves first.
    let body =
        r#"{"ranges": {"apex_x": [0.2, 0.385, 0.005]}, "hip_search": {"resolution": 0.005}}"#;
    let full = 38.0 * (2601.0 + 1.0);
    let s = start_default().await;
    let c = http_client();
    let gone = s.spawn_post("/v1/design", &hold(100), body);
    s.wait_held(&c, 1).await;
    gone.abort();
    assert!(gone.await.unwrap_err().is_cancelled());
    s.wait_metric(&c, r#"gaitplan_planner_cancelled_total{op="design"}"#, 1.0)
        .await;
    let done = s
        .metric(&c, r#"gaitplan_planner_evaluations_total{op="design"}"#)
        .await;
    assert!(done < 100.0, "{done} of {full} hip trajectories evaluated");
    s.stop().await.unwrap();
}

/// A 3-D design (`lateral`, a roll limit) answers alike on HTTP JSON and
/// protobuf, gRPC and the NDJSON batch, and a bad roll limit is the same 422.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_3d_design_is_the_librarys_on_every_transport() {
    let s = start_default().await;
    let c = http_client();
    let body = r#"{"preset": "paper-fig8", "lateral": {"step_width": 0.22},
        "ranges": {"toe_off_angle": [-0.4, 0.0, 0.2]},
        "limits": {"ankle_roll": {"torque": 60.0}}, "hip_search": {"resolution": 0.05}}"#;
    let want = gaitplan::api::decode_json::<DesignRequest>(body.as_bytes())
        .unwrap()
        .job()
        .and_then(|j| j.run())
        .unwrap();
    assert!(want.front.iter().all(|c| c.hip.y_s.is_some()));
    assert_eq!(want.objectives, ["margin", "ankle_roll_torque"]);
    let want_json = serde_json::to_value(&want).unwrap();

    let r = c.post(s.url("/v1/design")).body(body).send().await.unwrap();
    assert_eq!(r.status(), 200);
    let got: Value = serde_json::from_slice(&r.bytes().await.unwrap()).unwrap();
    assert_eq!(got, want_json);

    let want_pb = pb::DesignResponse::from(&want);
    assert!(want_pb.front.iter().all(|c| c.lateral_min.is_some()));
    // The same request field by field; `lateral` is a `LateralInput`.
    let mut request = proto_request();
    request.preset = Some("paper-fig8".into());
    request.ranges.remove("apex_lift");
    request.limits = [(
        "ankle_roll".to_string(),
        pb::JointLimit {
            torque: Some(60.0),
            velocity: None,
        },
    )]
    .into();
    request.lateral = Some(pb::LateralInput {
        step_width: Some(0.22),
        ..pb::LateralInput::default()
    });
    let r = c
        .post(s.url("/v1/design"))
        .header("content-type", PROTOBUF)
        .header("accept", PROTOBUF)
        .body(request.encode_to_vec())
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    let got = pb::DesignResponse::decode(&r.bytes().await.unwrap()[..]).unwrap();
    assert_eq!(got, want_pb);

    let got = s
        .planner()
        .await
        .design(request.clone())
        .await
        .unwrap()
        .into_inner();
    assert_eq!(got, want_pb);

    let lines = format!("{}\n", body.replace('\n', " "));
    let r = c
        .post(s.url("/v1/batch?op=design"))
        .body(lines)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    let line: Value = serde_json::from_str(r.text().await.unwrap().trim()).unwrap();
    assert_eq!(line, want_json);

    let bad = r#"{"lateral": {}, "limits": {"hip_roll": {"torque": -1}}}"#;
    let r = c.post(s.url("/v1/design")).body(bad).send().await.unwrap();
    assert_eq!(r.status(), 422);
    let e: Value = serde_json::from_slice(&r.bytes().await.unwrap()).unwrap();
    assert_eq!(e["error"]["field"], "limits.hip_roll.torque");
    request.limits.insert(
        "hip_roll".into(),
        pb::JointLimit {
            torque: Some(-1.0),
            velocity: None,
        },
    );
    let status = s.planner().await.design(request).await.unwrap_err();
    assert_eq!(status.code(), tonic::Code::InvalidArgument);
    assert_eq!(
        status.metadata().get("gaitplan-error-field").unwrap(),
        "limits.hip_roll.torque"
    );
}
