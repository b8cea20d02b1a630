//! HTTP: answers equal the library's to the bit in JSON and protobuf,
//! NDJSON batches, docs/api.md's errors, probes and request ids.

use crate::common::*;
use serde_json::{json, Value};

const EVALUATE_PB: &str = "gaitplan.v1.EvaluateRequest";
const PLAN_PB: &str = "gaitplan.v1.PlanRequest";

/// Flat feet by explicit zeros (not the preset): protobuf must keep their
/// presence, or the default −0.4/0.2 rad angles would be planned instead.
const PLAN_FLAT: &str = r#"{"gait": {"toe_off_angle": 0.0, "heel_strike_angle": 0.0, "apex_lift": 0.02},
  "search": {"resolution": 0.05, "x_sd": [0.05, 0.25], "map": true}, "output": {"series": true}}"#;

async fn post(
    c: &reqwest::Client,
    url: String,
    content_type: Option<&str>,
    accept: Option<&str>,
    body: Vec<u8>,
) -> (u16, String, Vec<u8>) {
    let mut req = c.post(url).body(body);
    if let Some(ct) = content_type {
        req = req.header("content-type", ct);
    }
    if let Some(a) = accept {
        req = req.header("accept", a);
    }
    let r = req.send().await.expect("the server answers");
    let status = r.status().as_u16();
    let ct = r
        .headers()
        .get("content-type")
        .map(|v| v.to_str().unwrap().to_string())
        .unwrap_or_default();
    (status, ct, r.bytes().await.unwrap().to_vec())
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn evaluate_json_is_the_library_answer_byte_for_byte() {
    let s = start_default().await;
    let c = http_client();
    let want = library_evaluate_bytes(CHECK_A);
    for ct in [
        Some("application/json"),
        Some("application/json; charset=utf-8"),
        None,
    ] {
        let (status, got_ct, body) =
            post(&c, s.url("/v1/evaluate"), ct, None, CHECK_A.into()).await;
        assert_eq!(status, 200, "{}", String::from_utf8_lossy(&body));
        assert_eq!(got_ct, "application/json");
        assert_bytes(&body, &want, &format!("content type {ct:?}"));
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn evaluate_protobuf_carries_the_same_bits() {
    let s = start_default().await;
    let c = http_client();
    let want_json = library_evaluate_bytes(CHECK_A);
    let want = as_protobuf_json(&library_evaluate(CHECK_A));
    let request = json_to_protobuf(CHECK_A, EVALUATE_PB);
    let url = s.url("/v1/evaluate");

    let (status, ct, body) = post(&c, url.clone(), Some(PROTOBUF), None, request.clone()).await;
    assert_eq!((status, ct.as_str()), (200, PROTOBUF));
    assert_same(
        &protobuf_to_json(&body, "gaitplan.v1.EvaluateResponse"),
        &want,
        "pb→pb",
    );

    let (status, ct, body) = post(
        &c,
        url.clone(),
        Some("application/json"),
        Some(PROTOBUF),
        CHECK_A.into(),
    )
    .await;
    assert_eq!((status, ct.as_str()), (200, PROTOBUF));
    assert_same(
        &protobuf_to_json(&body, "gaitplan.v1.EvaluateResponse"),
        &want,
        "json→pb",
    );

    let (status, ct, body) = post(&c, url, Some(PROTOBUF), Some("application/json"), request).await;
    assert_eq!((status, ct.as_str()), (200, "application/json"));
    assert_bytes(&body, &want_json, "pb→json");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn plan_in_both_encodings_is_the_library_answer() {
    let s = start_default().await;
    let c = http_client();
    let library = library_plan(PLAN_FLAT);
    let default_angles = PLAN_FLAT.replace(
        "0.0, \"heel_strike_angle\": 0.0",
        "-0.4, \"heel_strike_angle\": 0.2",
    );
    assert_ne!(
        library["margin"],
        library_plan(&default_angles)["margin"],
        "the zeros matter"
    );

    let (status, _, body) = post(
        &c,
        s.url("/v1/plan"),
        Some("application/json"),
        None,
        PLAN_FLAT.into(),
    )
    .await;
    assert_eq!(status, 200, "{}", String::from_utf8_lossy(&body));
    assert_bytes(&body, &library_plan_bytes(PLAN_FLAT), "plan");
    assert!(library["search"]["map"]["margin"].is_array() && library["series"].is_object());

    let request = json_to_protobuf(PLAN_FLAT, PLAN_PB);
    let (status, ct, body) = post(&c, s.url("/v1/plan"), Some(PROTOBUF), None, request).await;
    assert_eq!((status, ct.as_str()), (200, PROTOBUF));
    assert_same(
        &protobuf_to_json(&body, "gaitplan.v1.PlanResponse"),
        &as_protobuf_json(&library),
        "plan",
    );
}

fn one_line(json: &str) -> String {
    serde_json::to_string(&serde_json::from_str::<Value>(json).unwrap()).unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn ndjson_batch_answers_every_line_in_order() {
    let s = start_default().await;
    let c = http_client();
    let good = one_line(CHECK_A);
    let fig8 = r#"{"preset": "paper-fig8", "hip": {"x_sd": 0.2, "x_ed": 0.3}}"#;
    let missing = r#"{"hip": {"x_sd": 0.12}}"#;
    let body = format!("{good}\n{{not json\n{missing}\n\n{fig8}\n");
    let (status, ct, out) = post(
        &c,
        s.url("/v1/batch?op=evaluate"),
        Some("application/x-ndjson"),
        None,
        body.into(),
    )
    .await;
    assert_eq!((status, ct.as_str()), (200, "application/x-ndjson"));
    let out = String::from_utf8(out).unwrap();
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 4, "{out}");
    let lib = |j: &str| String::from_utf8(library_evaluate_bytes(j)).unwrap();
    assert_eq!(lines[0], lib(&good));
    let bad: Value = serde_json::from_str(lines[1]).unwrap();
    assert_eq!(bad["error"]["code"], "invalid_json");
    assert_eq!(
        serde_json::from_str::<Value>(lines[2]).unwrap(),
        library_evaluate_error(missing)
    );
    assert_eq!(lines[3], lib(fig8));

    // The default op is evaluate; plan lines are plans.
    let (_, _, out) = post(
        &c,
        s.url("/v1/batch"),
        None,
        None,
        format!("{fig8}\n").into(),
    )
    .await;
    assert_eq!(String::from_utf8(out).unwrap().trim_end(), lib(fig8));
    let small = r#"{"search": {"resolution": 0.05}}"#;
    let nowhere = r#"{"search": {"resolution": 0.05, "x_sd": [3, 3.1], "x_ed": [3, 3.1]}}"#;
    let (status, _, out) = post(
        &c,
        s.url("/v1/batch?op=plan"),
        None,
        None,
        format!("{small}\n{nowhere}").into(),
    )
    .await;
    assert_eq!(status, 200);
    let out = String::from_utf8(out).unwrap();
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines[0].as_bytes(), library_plan_bytes(small));
    assert_eq!(
        serde_json::from_str::<Value>(lines[1]).unwrap(),
        library_plan_error(nowhere)
    );

    let (status, _, out) = post(&c, s.url("/v1/batch?op=dance"), None, None, small.into()).await;
    assert_eq!(status, 422);
    let e: Value = serde_json::from_slice(&out).unwrap();
    assert_eq!(
        (e["error"]["code"].as_str(), e["error"]["field"].as_str()),
        (Some("invalid_field"), Some("op"))
    );
}

struct Case {
    path: &'static str,
    content_type: Option<&'static str>,
    accept: Option<&'static str>,
    body: Vec<u8>,
    status: u16,
    code: &'static str,
    field: Option<&'static str>,
}

fn case(
    path: &'static str,
    body: impl Into<Vec<u8>>,
    status: u16,
    code: &'static str,
    field: Option<&'static str>,
) -> Case {
    Case {
        path,
        content_type: None,
        accept: None,
        body: body.into(),
        status,
        code,
        field,
    }
}

impl Case {
    fn sent_as(self, content_type: &'static str) -> Case {
        Case {
            content_type: Some(content_type),
            ..self
        }
    }

    fn accepting(self, accept: &'static str) -> Case {
        Case {
            accept: Some(accept),
            ..self
        }
    }
}

/// Every docs/api.md error class a request body can cause, over HTTP; planner
/// errors are the library's own error bodies.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_input_gets_api_md_errors() {
    let s = start_default().await;
    let c = http_client();
    let unreachable = r#"{"hip": {"x_sd": 5, "x_ed": 0.33}}"#;
    let airborne = r#"{"robot": {"gravity": 0.001}, "hip": {"x_sd": 0.12, "x_ed": 0.33}}"#;
    let preset = r#"{"preset": "paper-fig9", "hip": {"x_sd": 0.12, "x_ed": 0.33}}"#;
    let nowhere = r#"{"search": {"resolution": 0.05, "x_sd": [3, 3.1], "x_ed": [3, 3.1]}}"#;
    let three = json_to_protobuf(r#"{"search": {"x_sd": [0, 0.1, 0.2]}}"#, PLAN_PB);
    let huge = r#"{"hip": {"x_sd": 1e400, "x_ed": 0.3}}"#;
    let e = "/v1/evaluate";
    let cases = [
        case(e, "{", 400, "invalid_json", None),
        case(e, huge, 400, "invalid_json", None),
        case(e, [0xff, 0xff, 0xff], 400, "invalid_protobuf", None).sent_as(PROTOBUF),
        case("/v1/plan", "{}", 415, "unsupported_media_type", None).sent_as("text/plain"),
        // curl's default for -d.
        case(e, "{}", 415, "unsupported_media_type", None)
            .sent_as("application/x-www-form-urlencoded"),
        case("/v1/plan", "{}", 406, "not_acceptable", None).accepting("text/html"),
        case("/v1/batch", "{}", 415, "unsupported_media_type", None).sent_as(PROTOBUF),
        case(e, preset, 422, "invalid_field", Some("preset")),
        case(e, "{}", 422, "invalid_field", Some("hip")),
        case(e, unreachable, 422, "unreachable", Some("hip")),
        case(e, airborne, 422, "airborne", Some("hip")),
        case("/v1/plan", nowhere, 422, "no_feasible_point", None),
        case("/v1/plan", three, 422, "invalid_field", Some("search.x_sd")).sent_as(PROTOBUF),
        case(
            e,
            json_to_protobuf(unreachable, EVALUATE_PB),
            422,
            "unreachable",
            Some("hip"),
        )
        .sent_as(PROTOBUF),
    ];
    for k in cases {
        let what = format!("{} {}", k.path, k.code);
        let (status, ct, out) =
            post(&c, s.url(k.path), k.content_type, k.accept, k.body.clone()).await;
        let e: Value =
            serde_json::from_slice(&out).unwrap_or_else(|_| panic!("{what}: a JSON body"));
        let got = (
            status,
            e["error"]["code"].as_str(),
            e["error"]["field"].as_str(),
        );
        assert_eq!(got, (k.status, Some(k.code), k.field), "{what}: {e}");
        assert_eq!(ct, "application/json", "{what}");
        assert!(
            !e["error"]["message"].as_str().unwrap().is_empty(),
            "{what}"
        );
        if k.status == 422 && k.content_type.is_none() {
            let body = std::str::from_utf8(&k.body).unwrap();
            let library = match k.path {
                "/v1/plan" => library_plan_error(body),
                _ => library_evaluate_error(body),
            };
            assert_eq!(e, library, "{what}: the library's own error");
        }
    }
}

/// Hostile bodies are answered 200, 400 or 422 — never a crash or a 500.
/// `curl -d` without `-H 'Content-Type: application/json'` sends a form:
/// 415, and the message says what was sent and what to send instead.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_form_body_is_415_with_what_to_send() {
    let s = start_default().await;
    let r = http_client()
        .post(s.url("/v1/evaluate"))
        .header("content-type", "application/x-www-form-urlencoded")
        .body(r#"{"hip": {"x_sd": 0.12, "x_ed": 0.33}}"#)
        .send()
        .await
        .unwrap();
    let (status, e) = error_of(r).await;
    assert_eq!(status, 415);
    assert_eq!(
        e["error"]["message"],
        "Content-Type \"application/x-www-form-urlencoded\" is not supported; use \
         application/json or application/x-protobuf"
    );
    s.stop().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn hostile_bodies_never_break_the_server() {
    let s = start_default().await;
    let c = http_client();
    let deep = format!("{}{}", "[".repeat(5000), "]".repeat(5000));
    let mut bodies: Vec<Vec<u8>> = [
        "",
        "[]",
        "null",
        "\"x\"",
        "{\"hip\": []}",
        &deep,
        r#"{"hip": {"x_sd": 1e308, "x_ed": -1e308}}"#,
        r#"{"hip": {"x_sd": 5e-324, "x_ed": -0.0}}"#,
        r#"{"sampling": {"dt": 1e-300}, "hip": {"x_sd": 0.1, "x_ed": 0.3}}"#,
        r#"{"sampling": {"dt": 0.9}, "hip": {"x_sd": 0.1, "x_ed": 0.3}}"#,
        r#"{"gait": {"step_period": 1e-300}, "hip": {"x_sd": 0.1, "x_ed": 0.3}}"#,
        r#"{"robot": {"trunk": {"mass": 1e308}}, "hip": {"x_sd": 0.1, "x_ed": 0.3}}"#,
        r#"{"search": {"resolution": 1e-300}}"#,
        r#"{"search": {"resolution": 1e299, "x_sd": [0, 1e300]}}"#,
        r#"{"search": {"x_sd": [1, 0]}}"#,
        "\u{feff}{}",
    ]
    .iter()
    .map(|b| b.as_bytes().to_vec())
    .collect();
    bodies.push(vec![0xc3, 0x28, 0xff]);
    for body in &bodies {
        for path in ["/v1/evaluate", "/v1/plan", "/v1/batch"] {
            let (status, _, out) = post(&c, s.url(path), None, None, body.clone()).await;
            assert!(
                [200, 400, 422].contains(&status),
                "{path} {:?}: {status} {}",
                String::from_utf8_lossy(body),
                String::from_utf8_lossy(&out)
            );
        }
    }
    // Every truncation of a real protobuf request.
    let request = json_to_protobuf(CHECK_A, EVALUATE_PB);
    for end in (0..request.len()).step_by(23) {
        let (status, _, _) = post(
            &c,
            s.url("/v1/evaluate"),
            Some(PROTOBUF),
            None,
            request[..end].to_vec(),
        )
        .await;
        assert!([200, 400, 422].contains(&status), "prefix {end}: {status}");
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn probes_routes_and_request_ids() {
    let s = start_default().await;
    let c = http_client();
    let r = c.get(s.url("/healthz")).send().await.unwrap();
    assert_eq!(r.status(), 200);
    let generated = r.headers()["x-request-id"].to_str().unwrap().to_string();
    assert_eq!(generated.len(), 36, "a UUID: {generated}");
    assert_eq!(c.get(s.url("/readyz")).send().await.unwrap().status(), 200);

    let r = c
        .post(s.url("/v1/evaluate"))
        .header("x-request-id", "robot-7-step-3")
        .body(r#"{"hip": {"x_sd": 0.12, "x_ed": 0.33}}"#)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    assert_eq!(r.headers()["x-request-id"], "robot-7-step-3");

    let r = c.get(s.url("/v2/evaluate")).send().await.unwrap();
    assert_eq!(r.status(), 404);
    let e: Value = serde_json::from_slice(&r.bytes().await.unwrap()).unwrap();
    assert_eq!(e["error"]["code"], "not_found");
    let r = c.get(s.url("/v1/evaluate")).send().await.unwrap();
    assert_eq!(r.status(), 405);
    let e: Value = serde_json::from_slice(&r.bytes().await.unwrap()).unwrap();
    assert_eq!(
        e,
        json!({"error": {"code": "method_not_allowed", "message": "method not allowed on this route", "field": null}})
    );
}
