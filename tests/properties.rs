//! Property test: random gaits through `evaluate_json` and `plan_json` get
//! a report or a typed error, never a panic, and a report's JSON holds no
//! NaN or infinity (serde_json writes those as `null`, so every number
//! printed must parse back finite and the report's own floats are checked).

use proptest::prelude::*;

fn finite_json(v: &serde_json::Value) -> bool {
    match v {
        serde_json::Value::Number(n) => n.as_f64().is_some_and(f64::is_finite),
        serde_json::Value::Array(a) => a.iter().all(finite_json),
        serde_json::Value::Object(m) => m.values().all(finite_json),
        _ => true,
    }
}

fn param() -> impl Strategy<Value = f64> {
    prop_oneof![
        -2.0..2.0f64,
        0.0..0.6f64,
        Just(0.0),
        Just(1e300),
        Just(-1e-300),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn evaluate_answers_or_names_a_field(
        x_sd in param(), x_ed in param(),
        dt in prop_oneof![1e-4..0.05f64, Just(1e-12), Just(5.0)],
        steps in prop_oneof![Just(None), (-2i64..4).prop_map(Some), Just(Some(1_000_000_000))],
    ) {
        let mut body = serde_json::json!({
            "hip": {"x_sd": x_sd, "x_ed": x_ed},
            "sampling": {"dt": dt},
        });
        if let Some(n) = steps {
            body["steps"] = n.into();
        }
        let text = body.to_string();
        match gaitplan::api::evaluate_json(text.as_bytes()) {
            Ok(report) => {
                let v = serde_json::to_value(&report).unwrap();
                prop_assert!(finite_json(&v), "{text}: {v}");
                prop_assert!(report.margin.min.is_finite(), "{text}");
            }
            Err(e) => {
                let typed = e.field_name().is_some_and(|f| !f.is_empty())
                    || matches!(e, gaitplan::error::Error::Unreachable { .. } | gaitplan::error::Error::Airborne { .. });
                prop_assert!(typed, "{text}: {e:?}");
            }
        }
    }

    #[test]
    fn a_small_plan_answers_or_errs(resolution in prop_oneof![0.02..0.1f64, Just(0.0), Just(-1.0)], x in 0.002..0.02f64) {
        let text = serde_json::json!({"search": {"resolution": resolution}, "sampling": {"dt": x}}).to_string();
        match gaitplan::api::plan_json(text.as_bytes()) {
            Ok(plan) => prop_assert!(finite_json(&serde_json::to_value(&plan).unwrap()), "{text}"),
            Err(e) => prop_assert!(!e.to_string().is_empty(), "{text}"),
        }
    }
}

/// The generated shape is a valid request when its values are: the
/// properties above are not all refusals of a misspelt field.
#[test]
fn the_generated_shape_is_accepted() {
    let text = serde_json::json!({
        "hip": {"x_sd": 0.12, "x_ed": 0.33},
        "sampling": {"dt": 0.005},
        "steps": 2,
    })
    .to_string();
    let report = gaitplan::api::evaluate_json(text.as_bytes()).expect("a valid request");
    assert!(finite_json(&serde_json::to_value(&report).unwrap()));
    let text =
        serde_json::json!({"search": {"resolution": 0.05}, "sampling": {"dt": 0.005}}).to_string();
    gaitplan::api::plan_json(text.as_bytes()).expect("a valid plan");
}

/// A top-level key spelt "." is the field at fault, not the body's root
/// (found by fuzzing: `{".": 2}` was refused with no field, since
/// serde_path_to_error prints both the root and that key as ".").
#[test]
fn a_key_named_dot_is_named_as_the_field() {
    use gaitplan::api::{decode_json, ErrorBody, EvaluateRequest};
    let e = decode_json::<EvaluateRequest>(br#"{".": 2}"#).unwrap_err();
    assert_eq!(e.field_name(), Some("."), "{e:?}");
    assert_eq!(ErrorBody::from(&e).error.field.as_deref(), Some("."));
    // The root itself still names no field.
    let e = decode_json::<EvaluateRequest>(b"null").unwrap_err();
    assert_eq!(e.field_name(), Some(""), "{e:?}");
    assert_eq!(ErrorBody::from(&e).error.field, None);
}
