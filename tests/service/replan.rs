//! `replan` on every transport (docs/api.md `replan`): the same answer over
//! HTTP JSON, gRPC and the CLI; `ReplanStream` answers in order and drops
//! the states that arrive while one is answered (held by the test-only
//! fault, so by construction, not by timing); bad states are errors that
//! name the field and do not end the stream; an idle stream is ended.

use crate::common::*;
use gaitplan::api::proto::pb;
use gaitplan::service::server::Config;
use serde_json::{json, Value};
use std::time::Duration;
use tokio_stream::wrappers::ReceiverStream;
use tokio_stream::StreamExt;

/// docs/api.md's footstep example, optimised with two knots per phase.
fn walk() -> Value {
    json!({"preset": "paper-fig8", "lateral": {}, "knots_per_phase": 2,
           "footsteps": [
             {"side": "left",  "x": 0.0,  "y":  0.1},
             {"side": "right", "x": 0.0,  "y": -0.1},
             {"side": "left",  "x": 0.3,  "y":  0.12, "yaw": 0.15},
             {"side": "right", "x": 0.55, "y": -0.05, "yaw": 0.3,
              "gait": {"step_period": 0.8, "apex_lift": 0.05}},
             {"side": "left",  "x": 0.7,  "y":  0.2,  "yaw": 0.3},
             {"side": "right", "x": 0.75, "y":  0.02, "yaw": 0.3}]})
}

/// The walk's `replan` request from its optimised plan's sample `k`,
/// rates and accelerations by central differences of the series.
fn on_plan(k: usize) -> Value {
    let mut body = walk();
    body["output"] = json!({"series": true});
    let plan = gaitplan::api::optimise_json(body.to_string().as_bytes()).unwrap();
    let s = plan.walk.unwrap().series.unwrap();
    let dt = s.t[k + 1] - s.t[k];
    let d = |v: &[f64]| (v[k + 1] - v[k - 1]) / (2.0 * dt);
    let dd = |v: &[f64]| (v[k + 1] - 2.0 * v[k] + v[k - 1]) / (dt * dt);
    let mut r = walk();
    r["from"] = json!({"t": s.t[k], "hip": {
        "x": s.hip_x[k], "y": s.hip_y[k], "z": s.hip_z[k], "yaw": s.hip_yaw[k],
        "velocity": {"x": d(&s.hip_x), "y": d(&s.hip_y), "yaw": d(&s.hip_yaw)},
        "acceleration": {"x": dd(&s.hip_x), "y": dd(&s.hip_y)}}});
    r
}

fn library(body: &Value) -> Value {
    use gaitplan::plan::Job;
    let req: gaitplan::api::replan::ReplanRequest =
        gaitplan::api::decode_json(body.to_string().as_bytes()).unwrap();
    let mut v = serde_json::to_value(req.call_job().unwrap().run().unwrap()).unwrap();
    v.as_object_mut().unwrap().remove("kept");
    v
}

fn without_kept(mut v: Value) -> Value {
    v.as_object_mut().unwrap().remove("kept");
    v
}

fn typed(body: &Value) -> pb::ReplanRequest {
    let mut from = body.clone();
    let from_part = from.as_object_mut().unwrap().remove("from").unwrap();
    let nested = json!({"walk": from, "from": from_part});
    to_typed(&nested.to_string(), "gaitplan.v1.ReplanRequest")
}

/// `body` posted to `/v1/replan`: the status and the JSON answered.
async fn post_replan(s: &Running, body: &Value) -> (u16, Value) {
    let r = http_client()
        .post(s.url("/v1/replan"))
        .header("content-type", "application/json")
        .body(body.to_string())
        .send()
        .await
        .unwrap();
    error_of(r).await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn replan_is_the_library_answer_on_every_transport() {
    let s = start_default().await;
    let body = on_plan(260);
    let want = library(&body);
    assert_eq!(want["capturable"], json!(true));
    let m = want["walk"]["margin"]["whole"]["min"].as_f64().unwrap();
    assert!(m > 0.03, "{m}");
    let (status, got) = post_replan(&s, &body).await;
    assert_eq!(status, 200);
    assert_eq!(got["kept"], json!(true), "the library's call kept the walk");
    assert_same(&without_kept(got), &want, "HTTP replan");
    // The answer's hip, with the rows its last QP had active, warm-starts
    // the next call.
    assert!(want["hip"]["active"]
        .as_array()
        .is_some_and(|a| !a.is_empty()));
    let mut warm = body.clone();
    warm["from"]["warm_start"] = want["hip"].clone();
    let (status, got) = post_replan(&s, &warm).await;
    assert_eq!(status, 200);
    assert_same(&without_kept(got), &library(&warm), "HTTP warm replan");
    let mut planner = s.planner().await;
    let answer = planner.replan(typed(&body)).await.unwrap().into_inner();
    let got = protobuf_to_json(
        &prost::Message::encode_to_vec(&answer),
        "gaitplan.v1.ReplanResponse",
    );
    assert_same(&without_kept(got), &as_protobuf_json(&want), "gRPC replan");
    let cli = cli_answer("replan", &body.to_string());
    assert_eq!(cli["kept"], json!(false));
    assert_same(&without_kept(cli), &want, "CLI replan");
    // A time outside the walk names the field.
    let mut late = body.clone();
    late["from"]["t"] = json!(9.0);
    let (status, e) = post_replan(&s, &late).await;
    assert_eq!(status, 422);
    assert_eq!(e["error"]["field"], "from.t");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_replan_stream_answers_in_order_and_drops_what_came_while_it_worked() {
    let s = start_default().await;
    let c = http_client();
    let base = format!("http://{}", s.http);
    let mut planner = s.planner().await;
    let states: Vec<Value> = [200, 210, 220, 230].iter().map(|&k| on_plan(k)).collect();
    let (tx, rx) = tokio::sync::mpsc::channel(8);
    let mut request = tonic::Request::new(ReceiverStream::new(rx));
    request
        .metadata_mut()
        .insert(FAULT, hold(1).parse().unwrap());
    tx.send(typed(&states[0])).await.unwrap();
    let mut answers = planner.replan_stream(request).await.unwrap().into_inner();
    // The first state is held before any work; three more arrive.
    wait_held_at(&c, &base, 1).await;
    for state in &states[1..] {
        tx.send(typed(state)).await.unwrap();
    }
    // Answered once the server holds all four (no timing involved).
    let r = c
        .get(format!("{base}/healthz"))
        .header(FAULT, "replan-received=4")
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 204);
    let received = r#"gaitplan_replan_stream_states_total{outcome="received"}"#;
    assert_eq!(s.metric(&c, received).await, 4.0);
    drop(tx);
    release_at(&c, &base).await;
    let mut items = Vec::new();
    while let Some(item) = answers.next().await {
        items.push(item.unwrap());
    }
    let picked: Vec<(u64, u64)> = items
        .iter()
        .map(|i| (i.index.unwrap(), i.dropped.unwrap()))
        .collect();
    assert_eq!(picked, [(0, 0), (3, 2)]);
    for (item, state) in items.iter().zip([&states[0], &states[3]]) {
        let Some(pb::replan_stream_item::Result::Response(r)) = &item.result else {
            panic!("{item:?}");
        };
        let whole = r
            .walk
            .as_ref()
            .unwrap()
            .margin
            .as_ref()
            .unwrap()
            .whole
            .as_ref()
            .unwrap();
        assert_eq!(whole.from, state["from"]["t"].as_f64());
    }
    let dropped = r#"gaitplan_replan_stream_states_total{outcome="dropped"}"#;
    assert_eq!(s.metric(&c, dropped).await, 2.0);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_states_are_error_items_and_the_stream_goes_on() {
    let s = start_default().await;
    let mut planner = s.planner().await;
    let good = on_plan(200);
    let mut no_from = good.clone();
    no_from["from"] = json!({"t": 1.0});
    let (tx, rx) = tokio::sync::mpsc::channel(8);
    let mut answers = planner
        .replan_stream(ReceiverStream::new(rx))
        .await
        .unwrap()
        .into_inner();
    tx.send(typed(&no_from)).await.unwrap();
    let first = answers.next().await.unwrap().unwrap();
    let Some(pb::replan_stream_item::Result::Error(e)) = &first.result else {
        panic!("{first:?}");
    };
    assert_eq!(e.field.as_deref(), Some("from.hip"));
    tx.send(typed(&good)).await.unwrap();
    let second = answers.next().await.unwrap().unwrap();
    assert!(matches!(
        second.result,
        Some(pb::replan_stream_item::Result::Response(_))
    ));
    assert_eq!(second.index, Some(1));
    drop(tx);
    assert!(answers.next().await.is_none());
}

/// A stream that sends nothing is ended after the idle timeout. The test
/// only waits for that end, which comes later on a busier machine, never
/// sooner; and whether it arrives before the response's headers (a slow
/// client) or after them, it is the same status: no timing can fail it.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_idle_replan_stream_is_ended() {
    let mut config = Config::ephemeral();
    config.stream_idle = Duration::from_millis(300);
    let s = start(config).await;
    let mut planner = s.planner().await;
    let (tx, rx) = tokio::sync::mpsc::channel::<pb::ReplanRequest>(1);
    let end = match planner.replan_stream(ReceiverStream::new(rx)).await {
        Err(status) => status,
        Ok(response) => {
            let mut answers = response.into_inner();
            let end = answers.next().await.unwrap().unwrap_err();
            assert!(answers.next().await.is_none());
            end
        }
    };
    assert_eq!(end.code(), tonic::Code::DeadlineExceeded, "{end:?}");
    drop(tx);
    // The server is unaffected.
    let r = http_client().get(s.url("/healthz")).send().await.unwrap();
    assert_eq!(r.status(), 200);
}
