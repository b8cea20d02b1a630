//! The lateral plane (docs/api.md "The lateral plane") through every
//! transport: 3-D reports are the library's, to the bit, from the CLI, HTTP
//! JSON, HTTP protobuf and gRPC, and bad lateral input is the same 422.

use crate::common::*;
use gaitplan::api::proto::pb;
use prost::Message;
use serde_json::Value;

fn requests() -> Vec<String> {
    let mut out = Vec::new();
    for preset in ["paper-fig7", "paper-fig8"] {
        for (lateral, hip) in [
            (r#"{}"#, r#""x_sd": 0.17, "x_ed": 0.325"#),
            (
                r#"{"hip_width": 0.2, "foot_width": 0.1, "step_width": 0.2}"#,
                r#""x_sd": 0.17, "x_ed": 0.325, "y_s": -0.025, "y_e": 0.03"#,
            ),
            (
                r#"{"hip_width": 0.18, "foot_width": 0.12, "step_width": 0.24}"#,
                r#""x_sd": 0.15, "x_ed": 0.3, "y_s": 0.0, "y_e": 0.0"#,
            ),
        ] {
            out.push(format!(
                r#"{{"preset": "{preset}", "lateral": {lateral}, "hip": {{{hip}}},
                    "robot": {{"thigh": {{"inertia_roll": 0.2, "inertia_yaw": 0.02}},
                               "foot": {{"inertia_yaw": 0.015}}}},
                    "output": {{"series": true}}}}"#
            ));
        }
        // A whole walk in 3-D.
        out.push(format!(
            r#"{{"preset": "{preset}", "lateral": {{"step_width": 0.22}},
                "hip": {{"x_sd": 0.17, "x_ed": 0.325, "y_s": -0.02, "y_e": 0.02}},
                "steps": 2, "output": {{"series": true}}}}"#
        ));
    }
    out
}

/// JSON's `[[x, y], …]` polygons as protobuf's `{"x": […], "y": […]}`.
/// (in the steady series and the walk's).
fn polygons_as_protobuf(mut v: Value) -> Value {
    for at in ["/series/region", "/walk/series/region"] {
        if let Some(region) = v.pointer_mut(at).and_then(Value::as_array_mut) {
            for p in region.iter_mut() {
                let vertices = p.as_array().unwrap();
                let axis = |k: usize| Value::Array(vertices.iter().map(|q| q[k].clone()).collect());
                *p = serde_json::json!({"x": axis(0), "y": axis(1)});
            }
        }
    }
    v
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn lateral_reports_are_identical_on_every_transport() {
    let s = start_default().await;
    let mut planner = s.planner().await;
    for body in requests() {
        let library = library_evaluate(&body);
        assert!(library["margin"]["lateral_min"].is_number(), "{body}");
        if body.contains("steps") {
            let walk = &library["walk"];
            assert!(walk["margin"]["whole"]["lateral_min"].is_number(), "{body}");
            assert_eq!(
                walk["series"]["region"].as_array().unwrap().len(),
                walk["series"]["t"].as_array().unwrap().len()
            );
            // The walk's twelve joints' peaks and series, compared below
            // with every transport's.
            let a = &walk["actuators"];
            assert!(a["peak_torque"]["left_hip_roll"].as_f64().unwrap() > 10.0);
            assert_eq!(
                a["series"]["torque"]["right_ankle_roll"]
                    .as_array()
                    .unwrap()
                    .len(),
                walk["series"]["t"].as_array().unwrap().len()
            );
        }
        assert_eq!(library["series"]["region"].as_array().unwrap().len(), 181);
        assert_same(&cli_evaluate(&body), &library, &format!("CLI {body}"));

        let want_pb = as_protobuf_json(&polygons_as_protobuf(library.clone()));
        assert_evaluate_on_the_network(&s, &mut planner, &body, &want_pb).await;
    }
}

/// `body` answers 422 naming `field` over HTTP JSON, HTTP protobuf and gRPC.
async fn evaluate_is_422_naming(
    s: &Running,
    c: &reqwest::Client,
    planner: &mut pb::planner_client::PlannerClient<tonic::transport::Channel>,
    body: &str,
    field: &str,
) {
    for ct in ["application/json", PROTOBUF] {
        let payload = if ct == PROTOBUF {
            json_to_protobuf(body, "gaitplan.v1.EvaluateRequest")
        } else {
            body.as_bytes().to_vec()
        };
        let r = c
            .post(s.url("/v1/evaluate"))
            .header("content-type", ct)
            .header("accept", "application/json")
            .body(payload)
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 422, "{body} as {ct}");
        let e: Value = serde_json::from_slice(&r.bytes().await.unwrap()).unwrap();
        assert_eq!(e["error"]["field"], field, "{body} as {ct}");
    }
    let status = planner
        .evaluate(to_typed::<pb::EvaluateRequest>(
            body,
            "gaitplan.v1.EvaluateRequest",
        ))
        .await
        .unwrap_err();
    assert_eq!(status.code(), tonic::Code::InvalidArgument, "{body}");
    assert_eq!(
        status.metadata().get("gaitplan-error-field").unwrap(),
        field,
        "{body}"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_lateral_input_is_422_naming_the_field_on_every_transport() {
    let s = start_default().await;
    let c = http_client();
    let mut planner = s.planner().await;
    let hip = r#""x_sd": 0.15, "x_ed": 0.3"#;
    for (body, field) in [
        (
            format!(r#"{{"lateral": {{"foot_width": 0}}, "hip": {{{hip}}}}}"#),
            "lateral.foot_width",
        ),
        (
            format!(r#"{{"lateral": {{"step_width": 0.05}}, "hip": {{{hip}}}}}"#),
            "lateral.step_width",
        ),
        (format!(r#"{{"hip": {{{hip}, "y_s": 0.01}}}}"#), "hip.y_s"),
        (
            format!(r#"{{"lateral": {{}}, "steps": 0, "hip": {{{hip}}}}}"#),
            "steps",
        ),
        (
            format!(
                r#"{{"lateral": {{}}, "terrain": {{"kind": "slope", "angle": 0.5}},
                     "hip": {{{hip}}}}}"#
            ),
            "terrain.angle",
        ),
    ] {
        evaluate_is_422_naming(&s, &c, &mut planner, &body, field).await;
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn lateral_plans_are_identical_on_every_transport() {
    let s = start_default().await;
    let c = http_client();
    let mut planner = s.planner().await;
    let level = r#"{"preset": "paper-fig8", "lateral": {"step_width": 0.22},
        "hip": {"y_s": -0.02, "y_e": 0.02},
        "search": {"resolution": 0.02, "map": true, "y_s": [-0.06, 0.0], "y_e": [0.0, 0.06]},
        "steps": 2, "output": {"series": true}}"#;
    // Up stairs (docs/model.md §11, *On slopes and stairs*): the series
    // carries the rear tread's height, `zmp_z`.
    let stairs = level.replace(
        "\"steps\": 2,",
        "\"steps\": 2, \"gait\": {\"hip_height\": 0.595}, \"terrain\": {\"kind\": \"stairs\", \"rise\": 0.1},",
    );
    for body in [level, stairs.as_str()] {
        plan_is_identical_on_every_transport(&s, &c, &mut planner, body).await;
    }
}

async fn plan_is_identical_on_every_transport(
    s: &Running,
    c: &reqwest::Client,
    planner: &mut pb::planner_client::PlannerClient<tonic::transport::Channel>,
    body: &str,
) {
    let library = gaitplan::api::plan_answer_json(body.as_bytes()).unwrap();
    let bytes = serde_json::to_vec(&library).unwrap();
    let library: Value = serde_json::from_slice(&bytes).unwrap();
    assert!(library["search"]["lateral"]["map"]["margin"].is_array());
    assert!(library["walk"]["margin"]["steady"]["sagittal_min"].is_number());
    assert!(library["walk"]["actuators"]["series"]["velocity"]["left_hip_yaw"].is_array());

    let r = c
        .post(s.url("/v1/plan"))
        .header("content-type", "application/json")
        .body(body.to_string())
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    assert_bytes(&r.bytes().await.unwrap(), &bytes, "HTTP JSON plan");

    let want_pb = as_protobuf_json(&polygons_as_protobuf(library));
    let r = c
        .post(s.url("/v1/plan"))
        .header("content-type", PROTOBUF)
        .header("accept", PROTOBUF)
        .body(json_to_protobuf(body, "gaitplan.v1.PlanRequest"))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    assert_same(
        &protobuf_to_json(&r.bytes().await.unwrap(), "gaitplan.v1.PlanResponse"),
        &want_pb,
        "HTTP protobuf plan",
    );
    let got = planner
        .plan(to_typed::<pb::PlanRequest>(body, "gaitplan.v1.PlanRequest"))
        .await
        .unwrap()
        .into_inner();
    assert_same(
        &protobuf_to_json(&got.encode_to_vec(), "gaitplan.v1.PlanResponse"),
        &want_pb,
        "gRPC plan",
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn lateral_optimisations_are_identical_on_every_transport() {
    let s = start_default().await;
    let c = http_client();
    let mut planner = s.planner().await;
    let level = r#"{"preset": "paper-fig7", "lateral": {"step_width": 0.22},
        "start": {"x_sd": 0.16, "x_ed": 0.31, "y_s": -0.02, "y_e": 0.02},
        "knots_per_phase": 1, "steps": 2, "output": {"series": true}}"#;
    // On a slope (docs/model.md §11, *On slopes and stairs*).
    let slope = level.replace(
        "\"steps\": 2,",
        "\"steps\": 2, \"terrain\": {\"kind\": \"slope\", \"angle\": 0.1},",
    );
    for body in [level, slope.as_str()] {
        optimise_is_identical_on_every_transport(&s, &c, &mut planner, body).await;
    }
}

async fn optimise_is_identical_on_every_transport(
    s: &Running,
    c: &reqwest::Client,
    planner: &mut pb::planner_client::PlannerClient<tonic::transport::Channel>,
    body: &str,
) {
    let library = gaitplan::api::optimise_json(body.as_bytes()).unwrap();
    let bytes = serde_json::to_vec(&library).unwrap();
    let library: Value = serde_json::from_slice(&bytes).unwrap();
    assert!(library["walk"]["margin"]["end"]["lateral_min"].is_number());
    assert!(library["walk"]["actuators"]["peak_torque"]["right_hip_roll"].is_number());
    assert_eq!(library["hip"]["y_knots"].as_array().unwrap().len(), 4);
    assert!(library["lateral_rms_acceleration"].is_number());

    let r = c
        .post(s.url("/v1/optimise"))
        .header("content-type", "application/json")
        .body(body.to_string())
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    assert_bytes(&r.bytes().await.unwrap(), &bytes, "HTTP JSON optimise");

    let want_pb = as_protobuf_json(&polygons_as_protobuf(library));
    let r = c
        .post(s.url("/v1/optimise"))
        .header("content-type", PROTOBUF)
        .header("accept", PROTOBUF)
        .body(json_to_protobuf(body, "gaitplan.v1.OptimiseRequest"))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    assert_same(
        &protobuf_to_json(&r.bytes().await.unwrap(), "gaitplan.v1.OptimiseResponse"),
        &want_pb,
        "HTTP protobuf optimise",
    );
    let got = planner
        .optimise(to_typed::<pb::OptimiseRequest>(
            body,
            "gaitplan.v1.OptimiseRequest",
        ))
        .await
        .unwrap()
        .into_inner();
    assert_same(
        &protobuf_to_json(&got.encode_to_vec(), "gaitplan.v1.OptimiseResponse"),
        &want_pb,
        "gRPC optimise",
    );
}

/// docs/api.md's footstep example: a turn with one slower, lower step.
const FOOTSTEPS: &str = r#"[
    {"side": "left",  "x": 0.0,  "y":  0.1},
    {"side": "right", "x": 0.0,  "y": -0.1},
    {"side": "left",  "x": 0.3,  "y":  0.12, "yaw": 0.15},
    {"side": "right", "x": 0.55, "y": -0.05, "yaw": 0.3,
     "gait": {"step_period": 0.8, "apex_lift": 0.05}},
    {"side": "left",  "x": 0.7,  "y":  0.2,  "yaw": 0.3},
    {"side": "right", "x": 0.75, "y":  0.02, "yaw": 0.3}]"#;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn footstep_walks_are_identical_on_every_transport() {
    let s = start_default().await;
    let mut planner = s.planner().await;
    // The turning example, then the same walk with its last two footsteps
    // on a raised patch (zmp_z, terrain_clearance).
    let raised = FOOTSTEPS
        .replacen(
            r#""x": 0.7,  "y":  0.2"#,
            r#""x": 0.7, "z": 0.05, "y":  0.2"#,
            1,
        )
        .replacen(
            r#""x": 0.75, "y":  0.02"#,
            r#""x": 0.75, "z": 0.05, "y":  0.02"#,
            1,
        );
    for steps in [FOOTSTEPS, raised.as_str()] {
        let body = format!(
            r#"{{"preset": "paper-fig8", "lateral": {{}}, "output": {{"series": true}},
                 "hip": {{"x_sd": 0.17, "x_ed": 0.325}}, "footsteps": {steps}}}"#
        );
        let library = library_evaluate(&body);
        let walk = &library["walk"];
        assert_eq!(walk["footsteps"].as_array().unwrap().len(), 4);
        let n = walk["series"]["t"].as_array().unwrap().len();
        for key in ["hip_yaw", "zmp_z"] {
            assert_eq!(walk["series"][key].as_array().unwrap().len(), n, "{key}");
        }
        assert_same(&cli_evaluate(&body), &library, "CLI footsteps");
        let want_pb = as_protobuf_json(&polygons_as_protobuf(library.clone()));
        assert_evaluate_on_the_network(&s, &mut planner, &body, &want_pb).await;
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_footsteps_are_422_naming_the_footstep_on_every_transport() {
    let s = start_default().await;
    let c = http_client();
    let mut planner = s.planner().await;
    let hip = r#""x_sd": 0.17, "x_ed": 0.325"#;
    let swapped = FOOTSTEPS.replacen(
        r#""side": "right", "x": 0.55"#,
        r#""side": "left", "x": 0.55"#,
        1,
    );
    let raised = FOOTSTEPS.replacen(
        r#""x": 0.7,  "y":  0.2"#,
        r#""x": 0.7, "z": -0.06, "y":  0.2"#,
        1,
    );
    for (body, field) in [
        (
            format!(r#"{{"lateral": {{}}, "hip": {{{hip}}}, "footsteps": {swapped}}}"#),
            "footsteps[3].side",
        ),
        (
            format!(r#"{{"lateral": {{}}, "hip": {{{hip}}}, "footsteps": {raised}}}"#),
            "footsteps[4].z",
        ),
        (
            format!(r#"{{"hip": {{{hip}}}, "footsteps": {FOOTSTEPS}}}"#),
            "footsteps",
        ),
    ] {
        evaluate_is_422_naming(&s, &c, &mut planner, &body, field).await;
    }
}
