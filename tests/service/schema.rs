//! `/schema/v1.json`: the JSON Schema of the bodies is the OpenAPI
//! document's own schemas, self-contained (every reference resolves inside
//! it). The documentation's JSON examples are validated against it by
//! `ci/contracts.sh`.

use crate::common::*;
use serde_json::Value;

async fn get(s: &Running, path: &str) -> (String, Value) {
    let r = http_client().get(s.url(path)).send().await.unwrap();
    assert_eq!(r.status(), 200, "{path}");
    let ct = r.headers()["content-type"].to_str().unwrap().to_string();
    (
        ct,
        serde_json::from_slice(&r.bytes().await.unwrap()).unwrap(),
    )
}

fn refs(v: &Value, out: &mut Vec<String>) {
    match v {
        Value::Object(m) => {
            for (k, child) in m {
                match (k.as_str(), child) {
                    ("$ref", Value::String(r)) => out.push(r.clone()),
                    (_, child) => refs(child, out),
                }
            }
        }
        Value::Array(a) => a.iter().for_each(|c| refs(c, out)),
        _ => {}
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_schema_is_the_openapi_schemas_self_contained() {
    let s = start_default().await;
    let (ct, schema) = get(&s, "/schema/v1.json").await;
    assert_eq!(ct, "application/schema+json");
    let (_, doc) = get(&s, "/openapi.json").await;
    assert_eq!(
        schema["$schema"],
        "https://json-schema.org/draft/2020-12/schema"
    );
    let defs = schema["$defs"].as_object().unwrap();
    let components = doc["components"]["schemas"].as_object().unwrap();
    assert_eq!(
        defs.keys().collect::<Vec<_>>(),
        components.keys().collect::<Vec<_>>()
    );
    let mut found = Vec::new();
    refs(&schema, &mut found);
    let roots = schema["anyOf"].as_array().unwrap().len();
    assert!(found.len() > roots, "{found:?}");
    for r in found {
        let name = r.strip_prefix("#/$defs/").expect("a local reference");
        assert!(defs.contains_key(name), "{r} resolves");
    }
    for body in gaitplan::service::json_schema::BODIES {
        assert!(defs.contains_key(body), "{body}");
        // Unknown fields are refused by the schema as by the server.
        if body.ends_with("Request") {
            assert_eq!(defs[body]["additionalProperties"], false, "{body}");
        }
    }
}
