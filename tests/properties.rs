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

/// Finite but huge inputs made the margin NaN or -inf, which JSON prints as
/// `null` (found by fuzzing the protobuf requests: `robot.gravity` 1.8e305
/// with a heavy thigh, a 2e221 m trunk under 6e252 m/s² gravity). Lengths,
/// masses, inertias and gravity now have bounds far beyond any robot, and
/// the step period a floor, so every answer is finite or names the field.
#[test]
fn huge_finite_inputs_are_refused_by_name() {
    let hip = r#""hip": {"x_sd": 0.15, "x_ed": 0.28}"#;
    for (inputs, field) in [
        (
            r#""robot": {"thigh": {"mass": 57344}, "gravity": 1.7976931347e305}"#,
            "robot.gravity",
        ),
        (
            r#""robot": {"trunk": {"length": 2e221}, "gravity": 6e252}"#,
            "robot.trunk.length",
        ),
        (r#""robot": {"gravity": 1.7976931347e308}"#, "robot.gravity"),
        (
            r#""robot": {"foot": {"inertia": 1e308}}"#,
            "robot.foot.inertia",
        ),
        (r#""robot": {"trunk": {"mass": 1e308}}"#, "robot.trunk.mass"),
        (
            r#""gait": {"step_period": 1e-160, "double_support": 2e-161, "step_length": 0.01}, "sampling": {"dt": 1e-161}"#,
            "gait.step_period",
        ),
    ] {
        let body = format!("{{{inputs}, {hip}}}");
        let e = gaitplan::api::evaluate_json(body.as_bytes()).expect_err(&body);
        assert_eq!(e.field_name(), Some(field), "{body}: {e}");
    }
    // At the bounds themselves the answers are finite (or typed errors).
    let body = format!(
        r#"{{"robot": {{"trunk": {{"mass": 1e6, "inertia": 1e6}}, "foot": {{"inertia": 1e6}}, "gravity": 1e3}}, {hip}}}"#
    );
    match gaitplan::api::evaluate_json(body.as_bytes()) {
        Ok(report) => {
            assert!(report.margin.min.is_finite() && report.margin.mean.is_finite());
            assert!(finite_json(&serde_json::to_value(&report).unwrap()));
        }
        Err(e) => assert!(e.field_name() == Some("hip"), "{e:?}"),
    }
}

/// A step period of 950 s with a long, steep foot took over a second just to
/// stage (contact switches and swing minima are bracketed on a fixed 0.1 ms
/// grid, MODEL.md §7), 10⁶ s about 18 s: found by fuzzing the planner as a
/// timeout. The period is now at most 60 s.
#[test]
fn a_step_period_beyond_a_minute_is_refused_at_once() {
    let slow = r#"{"robot": {"trunk": {"length": 10.440130858026185, "mass": 36.0, "inertia": 108.99633233271055, "com_ratio": 0.08703689721576797}, "thigh": {"length": 0.001226374313180533, "mass": 999999.9951749888, "inertia": 1.0000000193000455e-06, "com_ratio": 1.0}, "shin": {"length": 0.001, "mass": 0.001, "inertia": 0.0, "com_ratio": 0.003906249768078851}, "foot": {"mass": 1.3, "inertia": 0.01, "ankle_height": 0.001, "heel_length": 0.021657746772452413, "toe_length": 817.6780967005566, "com_along": 0.9993281562345401, "com_below": 0.9999084472656037}, "gravity": 0.1}, "gait": {"step_length": 0.5, "step_period": 9474.635347865149, "double_support": 9.47463534786515, "apex_time": 18.939796060382434, "apex_x": 2.5, "apex_lift": 0.0013096320023216464, "toe_off_angle": -1.5692255304681018, "heel_strike_angle": 0.2, "hip_height": 0.0028089291294591833, "trunk_angle": 1.5707963267948966, "heel_off_delay": 9.465160712517283, "stride_ends": "rest"}, "sampling": {"dt": 473.7317673932574, "contact_tolerance": 0.05}, "hip": {"x_sd": -0.14819282517959198, "x_ed": 0.9999999871943146}}"#;
    let started = std::time::Instant::now();
    let e = gaitplan::api::evaluate_json(slow.as_bytes()).expect_err("refused");
    assert_eq!(e.field_name(), Some("gait.step_period"), "{e}");
    assert!(started.elapsed() < std::time::Duration::from_secs(1));
}
