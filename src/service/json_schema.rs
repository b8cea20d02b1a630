//! The JSON Schema (draft 2020-12) of every request and response body,
//! served at `/schema/v1.json` for clients and validators that read JSON
//! Schema rather than OpenAPI.
//!
//! It is the OpenAPI document's own component schemas (OpenAPI 3.1 schemas
//! are JSON Schema 2020-12), moved under `$defs`, so the two never differ.
//! The root accepts any one of the top-level bodies; each is also
//! addressable alone, e.g. `/schema/v1.json#/$defs/EvaluateRequest`.

use serde_json::{json, Value};

/// The bodies the root schema accepts: the requests, the responses and
/// the error body of `docs/api.md`.
pub const BODIES: [&str; 11] = [
    "EvaluateRequest",
    "PlanRequest",
    "OptimiseRequest",
    "DesignRequest",
    "ReplanRequest",
    "Report",
    "Plan",
    "Optimised",
    "Design",
    "Replanned",
    "ErrorBody",
];

const OPENAPI_REFS: &str = "#/components/schemas/";

/// Rewrites OpenAPI component references into `$defs` ones, everywhere.
fn rewrite_refs(v: &mut Value) {
    match v {
        Value::Object(m) => {
            for (k, child) in m.iter_mut() {
                match (k.as_str(), child) {
                    ("$ref", Value::String(r)) => {
                        if let Some(name) = r.strip_prefix(OPENAPI_REFS) {
                            *r = format!("#/$defs/{name}");
                        }
                    }
                    (_, child) => rewrite_refs(child),
                }
            }
        }
        Value::Array(a) => a.iter_mut().for_each(rewrite_refs),
        _ => {}
    }
}

/// The schema document of the OpenAPI document `openapi`.
pub fn from_openapi(openapi: &Value) -> Value {
    let mut defs = openapi["components"]["schemas"].clone();
    rewrite_refs(&mut defs);
    json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$id": "/schema/v1.json",
        "title": "gaitplan v1 request and response bodies",
        "anyOf": BODIES.iter().map(|b| json!({"$ref": format!("#/$defs/{b}")})).collect::<Vec<_>>(),
        "$defs": defs,
    })
}
