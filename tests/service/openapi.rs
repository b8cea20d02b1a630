//! `/openapi.json`: a valid OpenAPI 3 document naming every route, whose
//! response schemas describe every key the server really sends.

use crate::common::*;
use serde_json::Value;

/// docs/api.md's routes (`optimise` joins when the optimiser exists).
const ROUTES: &[(&str, &str)] = &[
    ("post", "/v1/evaluate"),
    ("post", "/v1/plan"),
    ("post", "/v1/optimise"),
    ("post", "/v1/design"),
    ("post", "/v1/replan"),
    ("post", "/v1/batch"),
    ("post", "/v1/export"),
    ("get", "/healthz"),
    ("get", "/readyz"),
    ("get", "/metrics"),
    ("get", "/openapi.json"),
    ("get", "/schema/v1.json"),
];

async fn document(s: &Running) -> Value {
    let r = http_client()
        .get(s.url("/openapi.json"))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    serde_json::from_slice(&r.bytes().await.unwrap()).unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_document_is_openapi_3_and_names_every_route() {
    let s = start_default().await;
    let doc = document(&s).await;
    let text = serde_json::to_string(&doc).unwrap();
    let spec = oas3::from_json(&text).expect("a valid OpenAPI 3.1 document");
    assert!(spec.openapi.starts_with("3."), "{}", spec.openapi);
    let paths = spec.paths.expect("paths");
    for (method, path) in ROUTES {
        let item = paths
            .get(*path)
            .unwrap_or_else(|| panic!("{path} is documented"));
        let op = match *method {
            "post" => item.post.as_ref(),
            _ => item.get.as_ref(),
        };
        assert!(op.is_some(), "{method} {path}");
    }
    assert_eq!(paths.len(), ROUTES.len(), "no route beyond docs/api.md's");
    // Every reference resolves.
    let mut refs = Vec::new();
    collect_refs(&doc, &mut refs);
    assert!(!refs.is_empty());
    for r in refs {
        let name = r
            .strip_prefix("#/components/schemas/")
            .expect("a schema reference");
        assert!(
            doc["components"]["schemas"][name].is_object(),
            "{r} resolves"
        );
    }
}

fn collect_refs(v: &Value, out: &mut Vec<String>) {
    match v {
        Value::Object(m) => {
            if let Some(Value::String(r)) = m.get("$ref") {
                out.push(r.clone());
            }
            m.values().for_each(|v| collect_refs(v, out));
        }
        Value::Array(a) => a.iter().for_each(|v| collect_refs(v, out)),
        _ => {}
    }
}

/// The schema at a `$ref`, or the schema itself.
fn resolve<'a>(doc: &'a Value, schema: &'a Value) -> &'a Value {
    match schema.get("$ref").and_then(Value::as_str) {
        Some(r) => &doc["components"]["schemas"][r.rsplit('/').next().unwrap()],
        None => schema,
    }
}

/// The non-null alternatives of a schema (`oneOf: [null, X]`, `type: [T, "null"]`).
fn alternatives<'a>(doc: &'a Value, schema: &'a Value) -> Vec<&'a Value> {
    let schema = resolve(doc, schema);
    match schema.get("oneOf").and_then(Value::as_array) {
        Some(all) => all
            .iter()
            .filter(|s| s.get("type") != Some(&Value::from("null")))
            .flat_map(|s| alternatives(doc, s))
            .collect(),
        None => vec![schema],
    }
}

/// Asserts that `value` has only keys its schema names, recursively, and
/// every required key.
fn check(doc: &Value, schema: &Value, value: &Value, path: &str) {
    let schemas = alternatives(doc, schema);
    match value {
        Value::Object(m) => {
            let s = schemas
                .iter()
                .find(|s| s.get("properties").is_some())
                .unwrap_or_else(|| panic!("{path}: an object schema"));
            for (k, v) in m {
                let prop = s["properties"]
                    .get(k)
                    .unwrap_or_else(|| panic!("{path}.{k} is in the schema"));
                check(doc, prop, v, &format!("{path}.{k}"));
            }
            for req in s
                .get("required")
                .and_then(Value::as_array)
                .into_iter()
                .flatten()
            {
                assert!(
                    m.contains_key(req.as_str().unwrap()),
                    "{path}.{req} is sent"
                );
            }
        }
        Value::Array(a) => {
            let s = schemas
                .iter()
                .find(|s| s.get("items").is_some())
                .unwrap_or_else(|| panic!("{path}: an array schema"));
            for (i, v) in a.iter().enumerate() {
                check(doc, &s["items"], v, &format!("{path}[{i}]"));
            }
        }
        _ => {}
    }
}

fn response_schema<'a>(doc: &'a Value, path: &str) -> &'a Value {
    &doc["paths"][path]["post"]["responses"]["200"]["content"]["application/json"]["schema"]
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn response_schemas_describe_real_responses() {
    let s = start_default().await;
    let doc = document(&s).await;
    let evaluate = library_evaluate(CHECK_A);
    assert!(evaluate["series"].is_object());
    check(
        &doc,
        response_schema(&doc, "/v1/evaluate"),
        &evaluate,
        "evaluate",
    );
    let plan = library_plan(
        r#"{"search": {"resolution": 0.05, "map": true}, "output": {"series": true}}"#,
    );
    check(&doc, response_schema(&doc, "/v1/plan"), &plan, "plan");
    // A replan that is not capturable (its deficit), with its series.
    let replan = {
        use gaitplan::plan::Job;
        let body = r#"{"preset": "paper-fig8", "lateral": {}, "steps": 1,
            "output": {"series": true},
            "from": {"t": 1.3, "hip": {"x": 0.47, "y": 0.2, "z": 0.75, "yaw": 0,
              "velocity": {"x": 0.54, "y": 0.5, "yaw": 0},
              "acceleration": {"x": -0.55, "y": -0.51}}}}"#;
        let req: gaitplan::api::replan::ReplanRequest =
            gaitplan::api::decode_json(body.as_bytes()).unwrap();
        serde_json::to_value(req.call_job().unwrap().run().unwrap()).unwrap()
    };
    assert!(replan["deficit"].is_object() && replan["walk"]["series"].is_object());
    check(&doc, response_schema(&doc, "/v1/replan"), &replan, "replan");
    let error = library_evaluate_error("{}");
    let schema = &doc["paths"]["/v1/evaluate"]["post"]["responses"]["4XX"]["content"]
        ["application/json"]["schema"];
    check(&doc, schema, &error, "error");
}
