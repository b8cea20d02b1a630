//! `POST /v1/export`: the files of a format, or a 4xx naming the field.

use crate::common::*;
use serde_json::Value;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn exports_every_format_and_names_bad_parameters() {
    let s = start_default().await;
    let client = http_client();
    let body = r#"{"preset": "paper-fig8", "hip": {"x_sd": 0.17, "x_ed": 0.325}}"#;
    for (format, names) in [
        ("mjcf", vec!["gaitplan.xml", "gaitplan_trajectory.csv"]),
        ("urdf", vec!["gaitplan.urdf"]),
        ("joint-trajectory", vec!["joint_trajectory.json"]),
        ("csv", vec!["joints.csv"]),
    ] {
        let r = client
            .post(s.url(&format!("/v1/export?format={format}")))
            .body(body)
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 200, "{format}");
        let v: Value = serde_json::from_slice(&r.bytes().await.unwrap()).unwrap();
        let got: Vec<&str> = v["files"]
            .as_array()
            .unwrap()
            .iter()
            .map(|f| f["name"].as_str().unwrap())
            .collect();
        assert_eq!(got, names);
    }
    for (query, field) in [
        ("?format=sdf", "format"),
        ("", "format"),
        ("?format=csv&op=search", "op"),
    ] {
        let r = client
            .post(s.url(&format!("/v1/export{query}")))
            .body(body)
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 422, "{query}");
        let v: Value = serde_json::from_slice(&r.bytes().await.unwrap()).unwrap();
        assert_eq!(v["error"]["field"], field, "{query}");
    }
    let r = client
        .post(s.url("/v1/export?format=csv&op=plan"))
        .body(r#"{"search": {"resolution": -1}}"#)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 422);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_unfit_urdf_is_a_422_naming_the_field() {
    let s = start_default().await;
    let client = http_client();
    let doc = serde_json::to_string(&gaitplan::export::urdf::document(
        &gaitplan::model::Robot::default(),
    ))
    .unwrap();
    for (urdf, field) in [
        (
            r#"{"document": "<robot name=\"x\"><link"}"#.to_string(),
            "robot.urdf.document",
        ),
        (
            format!(r#"{{"document": {doc}, "joints": {{"left_knee": "l_knee"}}}}"#),
            "robot.urdf.joints.left_knee",
        ),
        (r#"{"document": "", "extra": 1}"#.to_string(), "robot.urdf"),
    ] {
        let body = format!(
            r#"{{"preset": "paper-fig8", "hip": {{"x_sd": 0.17, "x_ed": 0.325}}, "robot": {{"urdf": {urdf}}}}}"#
        );
        for path in ["/v1/export?format=csv", "/v1/evaluate"] {
            let r = client
                .post(s.url(path))
                .body(body.clone())
                .send()
                .await
                .unwrap();
            assert_eq!(r.status(), 422, "{path} {urdf}");
            let v: Value = serde_json::from_slice(&r.bytes().await.unwrap()).unwrap();
            let got = v["error"]["field"].as_str().unwrap_or("");
            assert!(got.starts_with(field), "{path}: {got} for {field}");
        }
    }
}
