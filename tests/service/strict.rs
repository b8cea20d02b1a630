//! Strict decoding over the wire: an object where one belongs (no array or
//! scalar in its place), unknown fields refused at every depth, every field
//! at fault named (an empty key as `""`), and no NaN or infinity printed
//! in any message.

use crate::common::*;
use gaitplan::api::proto::pb;
use serde_json::{json, Value};

async fn evaluate_error(c: &reqwest::Client, s: &Running, body: String) -> (u16, Value) {
    let r = c
        .post(s.url("/v1/evaluate"))
        .body(body)
        .send()
        .await
        .unwrap();
    error_of(r).await
}

/// Every object inside `v` (the root included), by its request path.
fn objects(v: &Value, path: &str, out: &mut Vec<String>) {
    if let Value::Object(m) = v {
        out.push(path.to_string());
        for (k, child) in m {
            let p = if path.is_empty() {
                k.clone()
            } else {
                format!("{path}.{k}")
            };
            objects(child, &p, out);
        }
    }
}

fn at<'a>(v: &'a mut Value, path: &str) -> &'a mut Value {
    if path.is_empty() {
        return v;
    }
    path.split('.').fold(v, |v, k| &mut v[k])
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn arrays_and_scalars_where_an_object_belongs_are_422_naming_the_field() {
    let s = start_default().await;
    let c = http_client();
    let full: Value = serde_json::from_str(CHECK_A).unwrap();
    let mut paths = Vec::new();
    objects(&full, "", &mut paths);
    assert!(paths.len() >= 10, "{paths:?}");
    for path in paths.iter().filter(|p| !p.is_empty()) {
        let fields = at(&mut full.clone(), path).as_object().unwrap().len();
        for wrong in [
            json!(vec![0.5; fields]),
            json!(1.5),
            json!("x"),
            json!(true),
        ] {
            let mut body = full.clone();
            *at(&mut body, path) = wrong.clone();
            let (status, e) = evaluate_error(&c, &s, body.to_string()).await;
            assert_eq!(
                (
                    status,
                    e["error"]["code"].as_str(),
                    e["error"]["field"].as_str()
                ),
                (422, Some("invalid_field"), Some(path.as_str())),
                "{path} = {wrong}: {e}"
            );
            let message = e["error"]["message"].as_str().unwrap();
            assert!(message.contains("expected an object"), "{message}");
        }
    }
    // The root itself: still 422, with the reason.
    let (status, e) = evaluate_error(&c, &s, "[1, 2]".into()).await;
    assert_eq!(status, 422, "{e}");
    assert!(e["error"]["message"]
        .as_str()
        .unwrap()
        .contains("expected an object"));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn unknown_fields_are_refused_at_every_depth_and_empty_keys_named() {
    let s = start_default().await;
    let c = http_client();
    let full: Value = serde_json::from_str(CHECK_A).unwrap();
    let mut paths = Vec::new();
    objects(&full, "", &mut paths);
    for path in &paths {
        for key in ["surplus", ""] {
            let mut body = full.clone();
            at(&mut body, path)[key] = json!(1);
            let (status, e) = evaluate_error(&c, &s, body.to_string()).await;
            let shown = if key.is_empty() { "\"\"" } else { key };
            let field = if path.is_empty() {
                shown.to_string()
            } else {
                format!("{path}.{shown}")
            };
            assert_eq!(
                (
                    status,
                    e["error"]["code"].as_str(),
                    e["error"]["field"].as_str()
                ),
                (422, Some("invalid_field"), Some(field.as_str())),
                "{path}.{key:?}: {e}"
            );
            assert!(
                e["error"]["message"]
                    .as_str()
                    .unwrap()
                    .contains("unknown field"),
                "{e}"
            );
        }
    }
    // NDJSON lines are decoded the same way.
    let r = c
        .post(s.url("/v1/batch"))
        .body("{\"hip\": [0.1, 0.3]}\n{\"\": 1}\n")
        .send()
        .await
        .unwrap();
    let lines: Vec<Value> = r
        .text()
        .await
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines[0]["error"]["field"], "hip");
    assert_eq!(lines[1]["error"]["field"], "\"\"");
}

fn assert_no_nan_or_inf(message: &str) {
    let words: Vec<String> = message
        .split(|c: char| !c.is_ascii_alphanumeric())
        .map(str::to_ascii_lowercase)
        .collect();
    assert!(
        !words
            .iter()
            .any(|w| ["nan", "inf", "infinity"].contains(&w.as_str())),
        "a message with NaN or inf: {message}"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn no_message_prints_nan_or_infinity() {
    let s = start_default().await;
    let c = http_client();
    // Huge finite hip knots: the hip-ankle distance overflows.
    for x in ["1e200", "-1e300", "1.7e308"] {
        let body = format!(r#"{{"hip": {{"x_sd": {x}, "x_ed": 0.33}}}}"#);
        let (status, e) = evaluate_error(&c, &s, body).await;
        assert_eq!(e["error"]["code"], "unreachable", "{e}");
        assert_eq!(status, 422);
        assert_no_nan_or_inf(e["error"]["message"].as_str().unwrap());
    }
    // Protobuf carries NaN and infinities where JSON cannot.
    let mut planner = s.planner().await;
    for v in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e300] {
        let hip = |x_sd| pb::EvaluateRequest {
            hip: Some(pb::HipInput {
                x_sd: Some(x_sd),
                x_ed: Some(0.33),
                ..Default::default()
            }),
            ..Default::default()
        };
        let mut requests = vec![hip(v)];
        let mut gait = hip(0.12);
        gait.gait = Some(pb::GaitInput {
            step_period: Some(v),
            apex_time: Some(v),
            ..Default::default()
        });
        requests.push(gait);
        let mut robot = hip(0.12);
        robot.robot = Some(pb::RobotInput {
            gravity: Some(v),
            ..Default::default()
        });
        requests.push(robot);
        for req in requests {
            let status = planner.evaluate(req).await.unwrap_err();
            assert_no_nan_or_inf(status.message());
        }
        if v.is_finite() {
            continue; // a valid resolution
        }
        let plan = pb::PlanRequest {
            search: Some(pb::SearchInput {
                resolution: Some(v),
                ..Default::default()
            }),
            ..Default::default()
        };
        assert_no_nan_or_inf(planner.plan(plan).await.unwrap_err().message());
    }
}
