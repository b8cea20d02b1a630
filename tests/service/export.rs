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
        ("mcap", vec!["gaitplan.mcap"]),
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
        // Only the binary recording carries an encoding; text stays as it was.
        for f in v["files"].as_array().unwrap() {
            let want = (format == "mcap").then_some("base64");
            assert_eq!(f.get("encoding").and_then(Value::as_str), want, "{format}");
        }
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
    // The lateral plane: the library's 3-D files, of the steady period and
    // of a whole walk.
    let lateral = r#"{"preset": "paper-fig8", "lateral": {},
        "hip": {"x_sd": 0.17, "x_ed": 0.325, "y_s": -0.025, "y_e": 0.03}}"#;
    let walk = lateral.replace("\"lateral\": {},", "\"lateral\": {}, \"steps\": 2,");
    // And on a slope and on stairs (docs/model.md §11, *On slopes and
    // stairs*).
    let slope = walk.replace(
        "\"steps\": 2,",
        "\"steps\": 2, \"gait\": {\"hip_height\": 0.7}, \"terrain\": {\"kind\": \"slope\", \"angle\": 0.1},",
    );
    let stairs = lateral.replace(
        "\"lateral\": {},",
        "\"lateral\": {}, \"gait\": {\"hip_height\": 0.595}, \"terrain\": {\"kind\": \"stairs\", \"rise\": 0.1},",
    );
    for body in [lateral, walk.as_str(), slope.as_str(), stairs.as_str()] {
        for format in ["mjcf", "urdf", "joint-trajectory", "csv", "mcap"] {
            let r = client
                .post(s.url(&format!("/v1/export?format={format}")))
                .body(body.to_string())
                .send()
                .await
                .unwrap();
            assert_eq!(r.status(), 200, "{format} {body}");
            let v: Value = serde_json::from_slice(&r.bytes().await.unwrap()).unwrap();
            let want = gaitplan::export::export_json(
                gaitplan::export::Op::Evaluate,
                gaitplan::export::Format::parse(format, "format").unwrap(),
                body.as_bytes(),
            )
            .unwrap();
            assert_eq!(v, serde_json::to_value(&want).unwrap(), "{format} {body}");
        }
    }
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

/// The robot as URDF over gRPC and HTTP protobuf (`RobotInput.urdf`): the
/// report is the library's for the same JSON request, and an unfit URDF is
/// the invalid argument naming its element, as in JSON.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_urdf_robot_over_grpc_gives_the_library_s_report() {
    use gaitplan::api::proto::pb;
    use prost::Message;
    let s = start_default().await;
    let mut planner = s.planner().await;
    let mut robot = gaitplan::model::Robot::default();
    robot.thigh.length = 0.43;
    let doc = serde_json::to_string(&gaitplan::export::urdf::document(&robot)).unwrap();
    let body = format!(
        r#"{{"preset": "paper-fig8", "hip": {{"x_sd": 0.17, "x_ed": 0.325}},
            "robot": {{"urdf": {{"document": {doc}, "joints": {{"left_knee": "left_knee"}}}}}}}}"#
    );
    let library = library_evaluate(&body);
    let got = planner
        .evaluate(to_typed::<pb::EvaluateRequest>(
            &body,
            "gaitplan.v1.EvaluateRequest",
        ))
        .await
        .unwrap()
        .into_inner();
    assert_same(
        &protobuf_to_json(&got.encode_to_vec(), "gaitplan.v1.EvaluateResponse"),
        &as_protobuf_json(&library),
        "gRPC urdf",
    );
    for (urdf, field) in [
        (
            r#"{"document": "<robot name=\"x\"><link"}"#.to_string(),
            "robot.urdf.document",
        ),
        (
            format!(r#"{{"document": {doc}, "joints": {{"left_knee": "l_knee"}}}}"#),
            "robot.urdf.joints.left_knee",
        ),
    ] {
        let body = format!(
            r#"{{"preset": "paper-fig8", "hip": {{"x_sd": 0.17, "x_ed": 0.325}}, "robot": {{"urdf": {urdf}}}}}"#
        );
        let status = planner
            .evaluate(to_typed::<pb::EvaluateRequest>(
                &body,
                "gaitplan.v1.EvaluateRequest",
            ))
            .await
            .unwrap_err();
        assert_eq!(status.code(), tonic::Code::InvalidArgument, "{urdf}");
        assert_eq!(error_code(&status), "invalid_field");
        let got = status
            .metadata()
            .get("gaitplan-error-field")
            .unwrap()
            .to_str()
            .unwrap();
        assert!(got.starts_with(field), "gRPC: {got} for {field}");
        assert_eq!(
            got,
            library_evaluate_error(&body)["error"]["field"],
            "gRPC and JSON name the same element"
        );
    }
}
