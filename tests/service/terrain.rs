//! Terrain (docs/api.md "Terrain") through every transport: both presets
//! on slopes and stairs of ±0.1 give the library's report, to the bit, from
//! the CLI, HTTP JSON, HTTP protobuf and gRPC; whole walks on a slope and
//! down stairs too.

use crate::common::*;
use gaitplan::api::proto::pb;

const TERRAINS: [&str; 4] = [
    r#"{"kind": "slope", "angle": 0.1}"#,
    r#"{"kind": "slope", "angle": -0.1}"#,
    r#"{"kind": "stairs", "rise": 0.1}"#,
    r#"{"kind": "stairs", "rise": -0.1, "riser_offset": 0.25}"#,
];

fn requests() -> Vec<String> {
    let mut out = Vec::new();
    for preset in ["paper-fig7", "paper-fig8"] {
        for t in TERRAINS {
            out.push(format!(
                r#"{{"preset": "{preset}", "gait": {{"hip_height": 0.6}}, "terrain": {t},
                    "hip": {{"x_sd": 0.15, "x_ed": 0.3}}, "output": {{"series": true}}}}"#
            ));
        }
    }
    // Whole walks on a terrain.
    for t in [TERRAINS[0], TERRAINS[3]] {
        out.push(format!(
            r#"{{"preset": "paper-fig7", "gait": {{"hip_height": 0.6}}, "terrain": {t},
                "steps": 1, "hip": {{"x_sd": 0.15, "x_ed": 0.3}}, "output": {{"series": true}}}}"#
        ));
    }
    out
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn terrain_reports_are_identical_on_every_transport() {
    let s = start_default().await;
    let mut planner = s.planner().await;
    for body in requests() {
        let library = library_evaluate(&body);
        // The new fields are there on every terrain.
        assert!(library["margin"]["friction_required"].is_number(), "{body}");
        assert!(library["series"]["hip_z"].is_array(), "{body}");
        assert_same(&cli_evaluate(&body), &library, &format!("CLI {body}"));

        let want_pb = as_protobuf_json(&library);
        assert_evaluate_on_the_network(&s, &mut planner, &body, &want_pb).await;
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_terrains_are_422_naming_the_field_on_every_transport() {
    let s = start_default().await;
    let c = http_client();
    let mut planner = s.planner().await;
    for (terrain, field) in [
        (r#"{"kind": "ramp"}"#, "terrain.kind"),
        (r#"{"kind": "slope"}"#, "terrain.angle"),
        (r#"{"kind": "stairs", "rise": 0.5}"#, "terrain.rise"),
        (
            r#"{"kind": "stairs", "rise": 0.1, "angle": 0.1}"#,
            "terrain.angle",
        ),
        (
            r#"{"kind": "stairs", "rise": 0.1, "riser_offset": 0.05}"#,
            "terrain.riser_offset",
        ),
    ] {
        let body = format!(r#"{{"terrain": {terrain}, "hip": {{"x_sd": 0.1, "x_ed": 0.3}}}}"#);
        for ct in ["application/json", PROTOBUF] {
            let payload = if ct == PROTOBUF {
                json_to_protobuf(&body, "gaitplan.v1.EvaluateRequest")
            } else {
                body.clone().into_bytes()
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
            let e: serde_json::Value = serde_json::from_slice(&r.bytes().await.unwrap()).unwrap();
            assert_eq!(e["error"]["field"], field, "{body} as {ct}");
            assert_eq!(e["error"]["code"], "invalid_field", "{body} as {ct}");
        }
        let status = planner
            .evaluate(to_typed::<pb::EvaluateRequest>(
                &body,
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
}
