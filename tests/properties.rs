//! Property tests. Random hips, gaits and robots through `evaluate_json`,
//! `plan_json` and `optimise_json` get a report or a typed error naming a
//! request field, never a panic, and a report's JSON holds no NaN or
//! infinity (serde_json writes those as `null`, so every number printed
//! must parse back finite and the report's own floats are checked). Two
//! physical invariances pin the numbers down: Froude scaling and mass
//! scaling.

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
                    || matches!(e, gaitplan::model::error::Error::Unreachable { .. } | gaitplan::model::error::Error::Airborne { .. });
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

/// A robot dimension: mostly plausible, sometimes an edge a client might
/// send (zero, negative, tiny, huge); rarely enough that most robots drawn
/// have none and get through validation.
fn dimension(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    prop_oneof![
        100 => lo..hi,
        1 => Just(0.0),
        1 => prop_oneof![Just(-0.1), Just(1e-9), Just(1e6), Just(hi * 3.0)],
    ]
}

prop_compose! {
    fn link()(length in dimension(0.05, 1.0), mass in dimension(0.1, 80.0),
              inertia in dimension(0.0, 2.0), com_ratio in dimension(0.0, 1.0))
              -> serde_json::Value {
        serde_json::json!({"length": length, "mass": mass, "inertia": inertia, "com_ratio": com_ratio})
    }
}

prop_compose! {
    fn robot()(trunk in link(), thigh in link(), shin in link(),
               mass in dimension(0.1, 5.0), inertia in dimension(0.0, 0.1),
               ankle_height in dimension(0.02, 0.2), heel_length in dimension(0.02, 0.2),
               toe_length in dimension(0.02, 0.25), com_along in dimension(0.0, 1.0),
               com_below in dimension(0.0, 1.0), gravity in dimension(1.0, 30.0))
               -> serde_json::Value {
        serde_json::json!({
            "trunk": trunk, "thigh": thigh, "shin": shin, "gravity": gravity,
            "foot": {"mass": mass, "inertia": inertia, "ankle_height": ankle_height,
                     "heel_length": heel_length, "toe_length": toe_length,
                     "com_along": com_along, "com_below": com_below},
        })
    }
}

prop_compose! {
    /// A gait scaled to the robot's legs, so that many draws are walkable.
    fn gait(leg: f64)(samples in 40u32..160, support in 0.05..0.5f64, apex in 0.1..0.9f64,
                      step in dimension(0.1, 0.8), apex_x in 0.2..0.8f64, lift in 0.0..0.3f64,
                      toe_off in -0.7..0.1f64, heel_strike in -0.1..0.5f64,
                      height in 0.6..1.05f64, trunk in 1.2..1.9f64,
                      rolling in any::<bool>(), rest in any::<bool>())
                      -> serde_json::Value {
        let period = f64::from(samples) * 0.01;
        let double = support * period;
        serde_json::json!({
            "step_length": step * leg, "step_period": period, "double_support": double,
            "apex_time": double + apex * (period - double), "apex_x": apex_x * step * leg,
            "apex_lift": lift * leg, "toe_off_angle": toe_off, "heel_strike_angle": heel_strike,
            "hip_height": height * leg, "trunk_angle": trunk,
            "foot_model": if rolling { "rolling" } else { "spline" },
            "stride_ends": if rest { "rest" } else { "clamped" },
        })
    }
}

/// A random robot and gait: the robot, then a gait sized to its legs.
fn walker() -> impl Strategy<Value = (serde_json::Value, serde_json::Value)> {
    robot().prop_flat_map(|robot| {
        let leg = robot["thigh"]["length"].as_f64().unwrap().abs()
            + robot["shin"]["length"].as_f64().unwrap().abs()
            + robot["foot"]["ankle_height"].as_f64().unwrap().abs();
        (Just(robot), gait(leg.clamp(0.1, 3.0)))
    })
}

/// The request paths an error may name.
fn known_field(field: &str) -> bool {
    [
        "robot.",
        "gait.",
        "sampling.",
        "hip",
        "search",
        "optimise",
        "steps",
    ]
    .iter()
    .any(|p| field.starts_with(p))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    /// Random robots and gaits through `evaluate_json`: a report with only
    /// finite numbers, or an error naming a request field (the hip, for an
    /// unreachable ankle or a foot off the ground).
    #[test]
    fn random_robots_get_a_report_or_a_named_field(
        (robot, gait) in walker(), x_sd in 0.0..0.5f64, x_ed in 0.5..1.0f64,
    ) {
        let step = gait["step_length"].as_f64().unwrap();
        let text = serde_json::json!({
            "robot": robot, "gait": gait, "sampling": {"dt": 0.01},
            "hip": {"x_sd": x_sd * step, "x_ed": x_ed * step},
            "output": {"series": true},
        })
        .to_string();
        match gaitplan::api::evaluate_json(text.as_bytes()) {
            Ok(report) => {
                let v = serde_json::to_value(&report).unwrap();
                prop_assert!(finite_json(&v), "{text}: {v}");
                let series = report.series.as_ref().unwrap();
                prop_assert!(series.zmp_x.iter().chain(&series.margin).all(|x| x.is_finite()), "{text}");
            }
            Err(e) => {
                let field = e.field_name().unwrap_or_default();
                prop_assert!(known_field(field), "{text}: {e:?}");
                prop_assert!(!e.to_string().is_empty());
            }
        }
    }

    /// The same robots through a small `plan` and a short `optimise`.
    #[test]
    fn random_robots_plan_and_optimise_or_name_a_field((robot, gait) in walker()) {
        for (call, extra) in [
            ("plan", serde_json::json!({"search": {"resolution": 0.1}})),
            ("optimise", serde_json::json!({"max_iterations": 3})),
        ] {
            let mut body = serde_json::json!({"robot": robot, "gait": gait, "sampling": {"dt": 0.02}});
            body.as_object_mut().unwrap().extend(extra.as_object().unwrap().clone());
            let text = body.to_string();
            let answer = match call {
                "plan" => gaitplan::api::plan_json(text.as_bytes()).map(|p| serde_json::to_value(p).unwrap()),
                _ => gaitplan::api::optimise_json(text.as_bytes()).map(|o| serde_json::to_value(o).unwrap()),
            };
            match answer {
                Ok(v) => prop_assert!(finite_json(&v), "{call} {text}: {v}"),
                Err(e) => prop_assert!(
                    known_field(e.field_name().unwrap_or_default())
                        || matches!(e, gaitplan::Error::NoFeasiblePoint { .. }),
                    "{call} {text}: {e:?}"
                ),
            }
        }
    }
}

/// Fig. 7 or Fig. 8 with either foot model and stride ends.
fn paper_model(fig8: bool, rolling: bool, rest: bool) -> gaitplan::Model {
    use gaitplan::model::{FootModel, StrideEnds};
    let preset = if fig8 {
        gaitplan::Preset::PaperFig8
    } else {
        gaitplan::Preset::PaperFig7
    };
    let gait = gaitplan::Gait {
        foot_model: if rolling {
            FootModel::Rolling
        } else {
            FootModel::Spline
        },
        stride_ends: if rest {
            StrideEnds::Rest
        } else {
            StrideEnds::Clamped
        },
        ..preset.gait()
    };
    gaitplan::Model::new(Default::default(), gait, Default::default()).unwrap()
}

/// The model with every length times `s`, every duration times `√s` and
/// every inertia times `s²` (masses, angles and gravity kept): dynamically
/// similar, so every acceleration is unchanged and the ZMP scales by `s`.
fn froude(m: &gaitplan::Model, s: f64) -> gaitplan::Model {
    let (mut r, mut g, mut x) = (m.robot, m.gait, m.sampling);
    let time = s.sqrt();
    for l in [&mut r.trunk, &mut r.thigh, &mut r.shin] {
        l.length *= s;
        l.inertia *= s * s;
    }
    r.foot.inertia *= s * s;
    for len in [
        &mut r.foot.ankle_height,
        &mut r.foot.heel_length,
        &mut r.foot.toe_length,
    ] {
        *len *= s;
    }
    for len in [
        &mut g.step_length,
        &mut g.apex_x,
        &mut g.apex_lift,
        &mut g.hip_height,
    ] {
        *len *= s;
    }
    for t in [
        &mut g.step_period,
        &mut g.double_support,
        &mut g.apex_time,
        &mut g.heel_off_delay,
    ] {
        *t *= time;
    }
    x.dt *= time;
    x.contact_tolerance *= s;
    gaitplan::Model::new(r, g, x).unwrap()
}

/// Every mass and inertia times `k`: the ZMP is a ratio of moments to
/// forces, so nothing in the margin changes.
fn heavier(m: &gaitplan::Model, k: f64) -> gaitplan::Model {
    let mut r = m.robot;
    for l in [&mut r.trunk, &mut r.thigh, &mut r.shin] {
        l.mass *= k;
        l.inertia *= k;
    }
    r.foot.mass *= k;
    r.foot.inertia *= k;
    gaitplan::Model::new(r, m.gait, m.sampling).unwrap()
}

/// Contact switches are found to within 1e-9 s on a bracketing grid of
/// absolute width (docs/model.md §7), so a scaled model agrees to about that
/// times the ZMP's speed: 1e-8 (m or s) per unit of `scale`.
fn close(a: f64, b: f64, scale: f64) -> bool {
    (a - b).abs() <= 1e-8 * scale.max(1.0)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// Dynamic similarity pins the physics down: a robot `s` times larger
    /// walking `√s` times slower has margins exactly `s` times larger,
    /// attained `√s` times later.
    #[test]
    fn a_froude_scaled_robot_has_a_scaled_margin(
        s in 0.25..4.0f64, fig8 in any::<bool>(), rolling in any::<bool>(), rest in any::<bool>(),
        x_sd in 0.1..0.2f64, x_ed in 0.28..0.36f64,
    ) {
        let base = paper_model(fig8, rolling, rest);
        let hip = gaitplan::HipKnots { x_sd, x_ed };
        let scaled_hip = gaitplan::HipKnots { x_sd: x_sd * s, x_ed: x_ed * s };
        let a = gaitplan::evaluate(&base, hip, false);
        let b = gaitplan::evaluate(&froude(&base, s), scaled_hip, false);
        match (a, b) {
            (Ok(a), Ok(b)) => {
                let (a, b) = (a.margin, b.margin);
                prop_assert!(close(b.min, a.min * s, s), "min {} vs {} × {s}", b.min, a.min);
                prop_assert!(close(b.mean, a.mean * s, s), "mean {} vs {} × {s}", b.mean, a.mean);
                // Times compare modulo the period (0 and T_c are one instant);
                // the two one-sided limits at a phase boundary may tie, so
                // which side is reported is not compared.
                let period = base.gait.step_period * s.sqrt();
                let d = (b.min_time - a.min_time * s.sqrt()).rem_euclid(period);
                prop_assert!(close(d.min(period - d), 0.0, 1.0), "t {} vs {}", b.min_time, a.min_time);
            }
            (Err(a), Err(b)) => prop_assert_eq!(a.code(), b.code()),
            (a, b) => prop_assert!(false, "{a:?} vs {b:?}"),
        }
    }

    #[test]
    fn masses_times_k_leave_the_margin_unchanged(
        k in 0.01..100.0f64, fig8 in any::<bool>(), rolling in any::<bool>(),
        x_sd in 0.1..0.2f64, x_ed in 0.28..0.36f64,
    ) {
        let base = paper_model(fig8, rolling, false);
        let hip = gaitplan::HipKnots { x_sd, x_ed };
        let a = gaitplan::evaluate(&base, hip, false).unwrap().margin;
        let b = gaitplan::evaluate(&heavier(&base, k), hip, false).unwrap().margin;
        // The contact instants do not depend on mass: only rounding differs
        // (which of two equal minima comes first may, so times are not compared).
        prop_assert!((b.min - a.min).abs() < 1e-12, "{} vs {}", b.min, a.min);
        prop_assert!((b.mean - a.mean).abs() < 1e-12, "{} vs {}", b.mean, a.mean);
    }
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
/// grid, docs/model.md §7), 10⁶ s about 18 s: found by fuzzing the planner as a
/// timeout. The period is now at most 60 s.
#[test]
fn a_step_period_beyond_a_minute_is_refused_at_once() {
    let slow = r#"{"robot": {"trunk": {"length": 10.440130858026185, "mass": 36.0, "inertia": 108.99633233271055, "com_ratio": 0.08703689721576797}, "thigh": {"length": 0.001226374313180533, "mass": 999999.9951749888, "inertia": 1.0000000193000455e-06, "com_ratio": 1.0}, "shin": {"length": 0.001, "mass": 0.001, "inertia": 0.0, "com_ratio": 0.003906249768078851}, "foot": {"mass": 1.3, "inertia": 0.01, "ankle_height": 0.001, "heel_length": 0.021657746772452413, "toe_length": 817.6780967005566, "com_along": 0.9993281562345401, "com_below": 0.9999084472656037}, "gravity": 0.1}, "gait": {"step_length": 0.5, "step_period": 9474.635347865149, "double_support": 9.47463534786515, "apex_time": 18.939796060382434, "apex_x": 2.5, "apex_lift": 0.0013096320023216464, "toe_off_angle": -1.5692255304681018, "heel_strike_angle": 0.2, "hip_height": 0.0028089291294591833, "trunk_angle": 1.5707963267948966, "heel_off_delay": 9.465160712517283, "stride_ends": "rest"}, "sampling": {"dt": 473.7317673932574, "contact_tolerance": 0.05}, "hip": {"x_sd": -0.14819282517959198, "x_ed": 0.9999999871943146}}"#;
    let e = gaitplan::api::evaluate_json(slow.as_bytes()).expect_err("refused");
    assert_eq!(e.field_name(), Some("gait.step_period"), "{e}");
}
