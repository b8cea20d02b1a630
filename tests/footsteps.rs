//! Footstep walks through the API (docs/api.md `footsteps`, docs/model.md
//! §12): the `steps` list and its footsteps answer alike, a turning walk
//! with its own timing evaluates and optimises to a positive margin, and
//! every bad footstep is a 422 that names it, on the JSON transports.

use gaitplan::api::{evaluate_json, optimise_json};
use gaitplan::model::error::Error;
use gaitplan::model::footsteps::Footsteps;
use gaitplan::model::lateral::{Lateral, LateralKnots, LateralSpec, LinkOverrides};
use gaitplan::model::{FootModel, Gait};
use gaitplan::motion::hip::HipTrajectory;
use gaitplan::motion::sway::Sway;
use gaitplan::plan::footsteps::FootstepWalk;
use gaitplan::{HipKnots, Model, Preset, Robot, Sampling};
use serde_json::{json, Value};
use std::io::Write;
use std::process::{Command, Stdio};

/// The footstep list of `steps: n` at step length `d`, width `w`.
fn steps_list(n: usize, d: f64, w: f64) -> Vec<Value> {
    let last = n + 4;
    (0..=last)
        .map(|i| {
            let k = match i {
                0 => 0,
                i if i == last => i - 2,
                i => i - 1,
            };
            let (side, y) = if i.is_multiple_of(2) {
                ("left", 0.5 * w)
            } else {
                ("right", -0.5 * w)
            };
            json!({"side": side, "x": k as f64 * d, "y": y})
        })
        .collect()
}

/// The example of docs/api.md `footsteps`: a turn with one slower, lower
/// step.
fn example() -> Value {
    json!([
        {"side": "left",  "x": 0.0,  "y":  0.1},
        {"side": "right", "x": 0.0,  "y": -0.1},
        {"side": "left",  "x": 0.3,  "y":  0.12, "yaw": 0.15},
        {"side": "right", "x": 0.55, "y": -0.05, "yaw": 0.3,
         "gait": {"step_period": 0.8, "apex_lift": 0.05}},
        {"side": "left",  "x": 0.7,  "y":  0.2,  "yaw": 0.3},
        {"side": "right", "x": 0.75, "y":  0.02, "yaw": 0.3}
    ])
}

/// Up three 0.08 m treads onto a landing (docs/model.md §12, *Raised
/// patches*).
fn stairs() -> Value {
    json!([
        {"side": "left",  "x": 0.0, "y":  0.1},
        {"side": "right", "x": 0.0, "y": -0.1},
        {"side": "left",  "x": 0.3, "y":  0.1, "z": 0.08},
        {"side": "right", "x": 0.6, "y": -0.1, "z": 0.16},
        {"side": "left",  "x": 0.9, "y":  0.1, "z": 0.24},
        {"side": "right", "x": 1.2, "y": -0.1, "z": 0.24},
        {"side": "left",  "x": 1.2, "y":  0.1, "z": 0.24}
    ])
}

fn request(footsteps: Value) -> Value {
    json!({"preset": "paper-fig8", "lateral": {}, "gait": {"foot_model": "rolling"},
           "hip": {"x_sd": 0.17, "x_ed": 0.325, "y_s": -0.025, "y_e": 0.03},
           "footsteps": footsteps})
}

fn evaluate(body: &Value) -> Value {
    serde_json::to_value(evaluate_json(body.to_string().as_bytes()).unwrap()).unwrap()
}

fn field_of(body: &Value) -> String {
    match evaluate_json(body.to_string().as_bytes()) {
        Err(Error::InvalidField { field, .. }) => field,
        other => panic!("{body} -> {other:?}"),
    }
}

#[test]
fn the_steps_walk_and_its_footsteps_answer_alike() {
    let mut with_steps = request(Value::Null);
    with_steps.as_object_mut().unwrap().remove("footsteps");
    with_steps["steps"] = json!(2);
    let a = evaluate(&with_steps);
    let b = evaluate(&request(json!(steps_list(2, 0.5, 0.2))));
    assert_eq!(a["margin"], b["margin"], "the steady answer is the same");
    for phase in ["start", "steady", "end", "whole"] {
        for key in ["min", "min_time", "mean", "sagittal_min", "lateral_min"] {
            let (x, y) = (
                a["walk"]["margin"][phase][key].as_f64().unwrap(),
                b["walk"]["margin"][phase][key].as_f64().unwrap(),
            );
            assert!((x - y).abs() < 1e-9, "{phase}.{key}: {x} vs {y}");
        }
    }
    assert!(a["walk"].get("footsteps").is_none());
    assert_eq!(b["walk"]["footsteps"].as_array().unwrap().len(), 5);
}

#[test]
fn a_turning_walk_lands_on_its_own_timing_and_reports_each_step() {
    let v = evaluate(&request(example()));
    let steps = v["walk"]["footsteps"].as_array().unwrap();
    let landings: Vec<f64> = steps
        .iter()
        .map(|s| s["landing"].as_f64().unwrap())
        .collect();
    for (got, want) in landings.iter().zip([0.9, 1.7, 2.6, 3.5]) {
        assert!((got - want).abs() < 1e-12, "{landings:?}");
    }
    assert!((v["walk"]["duration"].as_f64().unwrap() - 3.68).abs() < 1e-12);
    let whole = v["walk"]["margin"]["whole"]["min"].as_f64().unwrap();
    let least = steps
        .iter()
        .map(|s| s["min"].as_f64().unwrap())
        .fold(f64::INFINITY, f64::min);
    assert_eq!(whole, least, "the whole walk's minimum is a step's");
}

#[test]
fn optimise_makes_the_turning_walk_stable_at_every_instant() {
    let mut body = request(example());
    let o = body.as_object_mut().unwrap();
    o.remove("hip");
    o.insert("knots_per_phase".into(), json!(2));
    o.insert("output".into(), json!({"series": true}));
    let v = serde_json::to_value(optimise_json(body.to_string().as_bytes()).unwrap()).unwrap();
    let walk = &v["walk"];
    let whole = walk["margin"]["whole"]["min"].as_f64().unwrap();
    assert!(whole > 0.03, "whole walk margin {whole}");
    let s = &walk["series"];
    // The series carries the footstep walk's keys; the feet stand on
    // their footsteps at the start and at the end.
    let n = s["t"].as_array().unwrap().len();
    for key in ["hip_yaw", "hip_y", "zmp_y"] {
        assert_eq!(s[key].as_array().unwrap().len(), n, "{key}");
    }
    let at = |foot: &str, key: &str, i: usize| s[foot][key][i].as_f64().unwrap();
    let steps = example();
    for (foot, first, last) in [("left", 0, 4), ("right", 1, 5)] {
        for (i, k) in [(0, first), (n - 1, last)] {
            assert!((at(foot, "x", i) - steps[k]["x"].as_f64().unwrap()).abs() < 1e-12);
            assert!((at(foot, "y", i) - steps[k]["y"].as_f64().unwrap()).abs() < 1e-12);
            let yaw = steps[k]["yaw"].as_f64().unwrap_or(0.0);
            assert!((at(foot, "yaw", i) - yaw).abs() < 1e-12);
        }
    }
    let margins: Vec<f64> = s["margin"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m.as_f64().unwrap())
        .collect();
    assert!(margins.iter().all(|&m| m >= whole - 1e-12));
}

#[test]
fn bad_footsteps_name_the_field() {
    let base = example();
    let with = |f: &dyn Fn(&mut Value)| {
        let mut s = base.clone();
        f(&mut s);
        request(s)
    };
    let cases: Vec<(Value, &str)> = vec![
        (request(json!(base.as_array().unwrap()[..2])), "footsteps"),
        (
            {
                let mut r = request(base.clone());
                r["terrain"] = json!({"kind": "slope", "angle": 0.1});
                r
            },
            "terrain",
        ),
        (with(&|s| s[3]["side"] = json!("left")), "footsteps[3].side"),
        (with(&|s| s[2]["side"] = json!("up")), "footsteps[2].side"),
        (with(&|s| s[4]["z"] = json!(-0.06)), "footsteps[4].z"),
        (with(&|s| s[4]["z"] = json!(0.35)), "footsteps[4].z"),
        (
            with(&|s| {
                s[4].as_object_mut()
                    .unwrap()
                    .remove("x")
                    .map(|_| ())
                    .unwrap()
            }),
            "footsteps[4].x",
        ),
        (
            with(&|s| s[3]["gait"]["step_length"] = json!(0.3)),
            "footsteps[3].gait.step_length",
        ),
        (
            with(&|s| s[3]["gait"]["double_support"] = json!(0.9)),
            "footsteps[3].gait.double_support",
        ),
        (
            with(&|s| s[0]["gait"] = json!({"apex_lift": 0.1})),
            "footsteps[0].gait",
        ),
        (
            with(&|s| {
                s[4]["x"] = json!(0.3);
                s[4]["y"] = json!(0.12);
            }),
            "footsteps[4]",
        ),
    ];
    for (body, field) in cases {
        assert_eq!(field_of(&body), field, "{body}");
    }
    let mut both = request(base.clone());
    both["steps"] = json!(3);
    assert_eq!(field_of(&both), "footsteps");
    let mut flat = request(base.clone());
    flat.as_object_mut().unwrap().remove("lateral");
    flat["hip"] = json!({"x_sd": 0.17, "x_ed": 0.325});
    assert_eq!(field_of(&flat), "footsteps");
    let mut unknown = base.clone();
    unknown[2]["pitch"] = json!(0.1);
    assert!(matches!(
        evaluate_json(request(unknown).to_string().as_bytes()),
        Err(Error::InvalidJson { .. } | Error::InvalidField { .. })
    ));
    // A stride of 1.5 m: the step would need the feet to leave the ground.
    let mut far = base.clone();
    far[4]["x"] = json!(1.8);
    far[5]["x"] = json!(1.8);
    assert_eq!(field_of(&request(far)), "footsteps[4]");
    let mut many = steps_list(1, 0.5, 0.2);
    many.resize(1001, many[5].clone());
    assert_eq!(field_of(&request(json!(many))), "footsteps");
}

/// `gaitplan <args>` on `body` as its standard input: exit code and
/// stdout.
fn cli(args: &[&str], body: &str) -> (i32, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_gaitplan"))
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(body.as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    (
        out.status.code().unwrap(),
        String::from_utf8(out.stdout).unwrap(),
    )
}

#[test]
fn the_cli_and_the_batch_walk_footsteps_and_refuse_bad_ones() {
    let good = request(example());
    let (code, out) = cli(&["evaluate", "--input", "-"], &good.to_string());
    assert_eq!(code, 0);
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["walk"], evaluate(&good)["walk"]);
    let mut bad = example();
    bad[3]["side"] = json!("left");
    let lines = format!("{good}\n{}\n", request(bad));
    let (_, out) = cli(&["batch", "--input", "-", "--output", "-"], &lines);
    let out: Vec<Value> = out
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(out.len(), 2);
    assert_eq!(out[0]["walk"], evaluate(&good)["walk"]);
    assert_eq!(out[1]["error"]["field"], "footsteps[3].side");
}

/// fig8 with rolling feet in 3-D at the 5 mm plans' knots.
fn fig8() -> (Model, Lateral, HipTrajectory, Sway) {
    let gait = Gait {
        foot_model: FootModel::Rolling,
        ..Preset::PaperFig8.gait()
    };
    let model = Model::new(Robot::default(), gait, Sampling::default()).unwrap();
    let lateral = Lateral::new(
        &model.robot,
        LateralSpec::default(),
        LinkOverrides::default(),
    )
    .unwrap();
    let hip = HipKnots {
        x_sd: 0.17,
        x_ed: 0.325,
    };
    let sway = LateralKnots {
        y_s: -0.025,
        y_e: 0.03,
    };
    (
        model,
        lateral,
        HipTrajectory::two_knot(&model.gait, hip),
        Sway::two_knot(&model.gait, sway),
    )
}

#[test]
fn the_steps_list_walks_as_the_3d_steps_walk_sample_for_sample() {
    let (model, lateral, hip, sway) = fig8();
    let n = 3;
    let (stage, walk, walk_sway) =
        gaitplan::plan::job::spatial_walk(&model, &lateral, &hip, &sway, n, None).unwrap();
    let old = stage.evaluate_walk(&walk, &walk_sway, true).unwrap();
    let specs = Footsteps::of_steps(n, model.gait.step_length, lateral.step_width);
    let plan = Footsteps::new(&model, &specs).unwrap();
    let fw = FootstepWalk::new(&model, &lateral, plan, &hip, &sway).unwrap();
    let new = fw.evaluate(&stage, true).unwrap();
    assert!((new.duration - old.duration).abs() < 1e-12);
    for (a, b) in [
        (&new.margin.start, &old.margin.start),
        (&new.margin.steady, &old.margin.steady),
        (&new.margin.end, &old.margin.end),
        (&new.margin.whole, &old.margin.whole),
    ] {
        assert!((a.min - b.min).abs() < 1e-9, "{} {}", a.min, b.min);
        assert!((a.min_time - b.min_time).abs() < 1e-9);
        assert!((a.mean - b.mean).abs() < 1e-9);
        assert!((a.sagittal_min.unwrap() - b.sagittal_min.unwrap()).abs() < 1e-9);
        assert!((a.lateral_min.unwrap() - b.lateral_min.unwrap()).abs() < 1e-9);
    }
    let (a, b) = (new.series.unwrap(), old.series.unwrap());
    assert_eq!(a.t.len(), b.t.len());
    for (x, y) in [
        (&a.hip_x, &b.hip_x),
        (&a.hip_y, &b.hip_y),
        (&a.zmp_x, &b.zmp_x),
        (&a.zmp_y, &b.zmp_y),
        (&a.left.x, &b.left.x),
        (&a.right.z, &b.right.z),
    ] {
        for (u, v) in x.iter().zip(y) {
            assert!((u - v).abs() < 1e-9, "{u} {v}");
        }
    }
}

#[test]
fn one_and_two_step_walks_come_to_rest_with_a_positive_margin() {
    let one = json!([
        {"side": "left",  "x": 0.0, "y":  0.1},
        {"side": "right", "x": 0.0, "y": -0.1},
        {"side": "left",  "x": 0.3, "y":  0.1}
    ]);
    let mut two = one.clone();
    two.as_array_mut()
        .unwrap()
        .push(json!({"side": "right", "x": 0.3, "y": -0.1}));
    for (steps, list) in [(1, one), (2, two)] {
        let mut body = request(list.clone());
        let e = evaluate(&body);
        assert_eq!(e["walk"]["steps"], json!(steps));
        let o = body.as_object_mut().unwrap();
        o.remove("hip");
        let v = serde_json::to_value(optimise_json(body.to_string().as_bytes()).unwrap()).unwrap();
        let m = &v["walk"]["margin"];
        let whole = m["whole"]["min"].as_f64().unwrap();
        assert!(whole > 0.03, "{steps} steps: {whole}");
        // The steady part is the one instant t_a.
        assert_eq!(m["steady"]["from"], m["steady"]["to"]);
        assert_eq!(v["walk"]["footsteps"].as_array().unwrap().len(), steps);
    }
}

#[test]
fn a_climb_onto_patches_optimises_to_a_positive_margin_clear_of_every_patch() {
    let mut body = request(stairs());
    let o = body.as_object_mut().unwrap();
    o.remove("hip");
    o.insert("knots_per_phase".into(), json!(2));
    o.insert("output".into(), json!({"series": true}));
    let v = serde_json::to_value(optimise_json(body.to_string().as_bytes()).unwrap()).unwrap();
    let m = &v["walk"]["margin"];
    let whole = m["whole"]["min"].as_f64().unwrap();
    assert!(whole > 0.03, "whole walk margin {whole}");
    let clear = m["whole"]["terrain_clearance"].as_f64().unwrap();
    assert!(clear > 0.01, "terrain clearance {clear}");
    assert_eq!(m["whole"]["warnings"], json!([]));
    assert_eq!(m["whole"]["swing_clearance"], Value::Null);
    // The feet end on the landing, the hip above it.
    let s = &v["walk"]["series"];
    let last = |k: &str| s[k].as_array().unwrap().last().unwrap().as_f64().unwrap();
    assert!(
        (s["left"]["z"]
            .as_array()
            .unwrap()
            .last()
            .unwrap()
            .as_f64()
            .unwrap()
            - 0.24
            - 0.1)
            .abs()
            < 1e-12
    );
    assert!((last("zmp_z") - 0.24).abs() < 1e-15);
    assert!((last("hip_z") - 0.24 - 0.75).abs() < 1e-12);
    // Onto a patch as high as a stride may climb, with no lift: refused.
    let mut high = stairs();
    for (i, z) in [0.3, 0.3, 0.3, 0.3, 0.3].into_iter().enumerate() {
        high[i + 2]["z"] = json!(z);
    }
    high[2]["gait"] = json!({"apex_lift": 0.0});
    assert_eq!(field_of(&request(high)), "footsteps[2]");
}

#[test]
fn the_exports_of_a_footstep_walk_are_its_report() {
    for steps in [example(), stairs()] {
        exports_are_the_report(steps);
    }
}

fn exports_are_the_report(steps: Value) {
    use gaitplan::export::{motion, recording, Format, Op};
    let raised = steps
        .as_array()
        .unwrap()
        .iter()
        .filter(|s| s["z"].as_f64().unwrap_or(0.0) > 0.0)
        .count();
    let mut body = request(steps);
    body["output"] = json!({"series": true});
    let walk = &evaluate(&body)["walk"];
    let s = &walk["series"];
    let m = motion(Op::Evaluate, body.to_string().as_bytes()).unwrap();
    // One box per raised patch in the MJCF's floor.
    let mjcf = &m.export(Format::Mjcf).unwrap().files[0];
    assert_eq!(mjcf.content.matches("name=\"patch_").count(), raised);
    // The ROS 2 recording's ZMP, support polygon and margin at each sample
    // are the report's, polygon vertex for vertex.
    let support = recording::support(&m).unwrap();
    assert_eq!(support.len(), s["t"].as_array().unwrap().len());
    for (k, p) in support.iter().enumerate() {
        assert!((p.zmp[0] - s["zmp_x"][k].as_f64().unwrap()).abs() < 1e-12);
        assert!((p.zmp[1] - s["zmp_y"][k].as_f64().unwrap()).abs() < 1e-12);
        assert_eq!(p.zmp[2], s["zmp_z"][k].as_f64().unwrap());
        assert!(
            (p.margin - s["margin"][k].as_f64().unwrap()).abs() < 1e-12,
            "sample {k}"
        );
        let region = s["region"][k].as_array().unwrap();
        assert_eq!(p.region.len(), region.len(), "sample {k}");
        for (v, w) in p.region.iter().zip(region) {
            assert!((v[0] - w[0].as_f64().unwrap()).abs() < 1e-12);
            assert!((v[1] - w[1].as_f64().unwrap()).abs() < 1e-12);
        }
    }
    // The samples' torques are the walk's actuators' peaks.
    let peak = |name: &str| walk["actuators"]["peak_torque"][name].as_f64().unwrap();
    let spatial = m.spatial.as_ref().unwrap();
    let left_knee = spatial
        .samples
        .iter()
        .map(|s| s.torques[0].knee.abs())
        .fold(0.0, f64::max);
    assert!((left_knee - peak("left_knee")).abs() < 1e-9, "{left_knee}");
    assert_eq!(m.model.gait.foot_model, gaitplan::model::FootModel::Rolling);
}

/// docs/api.md's example optimised (two knots per phase, with its series)
/// as a replan request from its plan's sample at 1.3 s, moved by `dx` m and
/// `dv` m/s in x and y; also that sample's time and the plan's hip x there
/// with its rate.
fn replanned(dx: f64, dv: f64) -> (Value, f64, [f64; 2]) {
    let mut body = request(example());
    let o = body.as_object_mut().unwrap();
    o.remove("hip");
    o.insert("knots_per_phase".into(), json!(2));
    o.insert("output".into(), json!({"series": true}));
    let plan = optimise_json(body.to_string().as_bytes()).unwrap();
    let s = plan.walk.unwrap().series.unwrap();
    let k = s.t.iter().position(|&t| t >= 1.3 - 1e-9).unwrap();
    let dt = s.t[k + 1] - s.t[k];
    let d = |v: &[f64]| (v[k + 1] - v[k - 1]) / (2.0 * dt);
    let dd = |v: &[f64]| (v[k + 1] - 2.0 * v[k] + v[k - 1]) / (dt * dt);
    body["from"] = json!({"t": s.t[k], "hip": {
        "x": s.hip_x[k] + dx, "y": s.hip_y[k] + dx, "z": s.hip_z[k], "yaw": s.hip_yaw[k],
        "velocity": {"x": d(&s.hip_x) + dv, "y": d(&s.hip_y) + dv, "yaw": d(&s.hip_yaw)},
        "acceleration": {"x": dd(&s.hip_x), "y": dd(&s.hip_y)}}});
    (body, s.t[k], [s.hip_x[k], d(&s.hip_x)])
}

#[test]
fn a_replanned_continuations_export_starts_at_its_time_and_is_its_report() {
    use gaitplan::export::{motion, recording, Op};
    use gaitplan::plan::Job;
    let (body, t, [x, dx]) = replanned(0.02, 0.1);
    let req: gaitplan::api::replan::ReplanRequest =
        gaitplan::api::decode_json(body.to_string().as_bytes()).unwrap();
    let answer = req.call_job().unwrap().run().unwrap();
    let series = answer.walk.series.unwrap();
    assert_eq!(series.t[0], t);
    let m = motion(Op::Replan, body.to_string().as_bytes()).unwrap();
    let support = recording::support(&m).unwrap();
    assert_eq!(support.len(), series.t.len());
    for (i, p) in support.iter().enumerate() {
        assert!((p.margin - series.margin[i]).abs() < 1e-12, "sample {i}");
        assert!((p.zmp[0] - series.zmp_x[i]).abs() < 1e-12);
    }
    let first = &m.spatial.as_ref().unwrap().samples[0].body.hip;
    assert!((first.x.v - x - 0.02).abs() < 1e-12);
    assert!((first.x.d - dx - 0.1).abs() < 1e-9);
}

#[test]
fn a_replan_may_move_the_footsteps_ahead_but_not_the_swing_foots_target() {
    use gaitplan::plan::Job;
    // Mid single support of the step landing on footstep 3 (t_2 = 0.9 s).
    let (mut body, _, _) = replanned(0.0, 0.0);
    body.as_object_mut().unwrap().remove("output");
    body["from"]["planned_footsteps"] = example();
    let run = |b: &Value| {
        let req: gaitplan::api::replan::ReplanRequest =
            gaitplan::api::decode_json(b.to_string().as_bytes())?;
        req.call_job()?.run()
    };
    let field = |b: &Value| match run(b) {
        Err(Error::InvalidField { field, .. }) => field,
        other => panic!("{:?}", other.map(|o| o.capturable)),
    };
    // The last footstep moves 2 cm: replanned on the new list.
    let mut ahead = body.clone();
    ahead["footsteps"][5]["x"] = json!(0.77);
    assert!(run(&ahead).is_ok());
    // The foot in the air (bound for footsteps[3]) keeps its target.
    let mut swing = body.clone();
    swing["footsteps"][3]["x"] = json!(0.57);
    assert_eq!(field(&swing), "footsteps[3]");
    // Nor can a footstep already stood on change.
    let mut behind = body.clone();
    behind["footsteps"][2]["y"] = json!(0.14);
    assert_eq!(field(&behind), "footsteps[2]");
    // The planned list is checked as footsteps are, under its own name.
    let mut bad = body.clone();
    bad["from"]["planned_footsteps"][3]["side"] = json!("left");
    assert_eq!(field(&bad), "from.planned_footsteps[3].side");
    let mut no_rate = body.clone();
    no_rate["from"]["hip"]["velocity"]
        .as_object_mut()
        .unwrap()
        .remove("yaw");
    assert_eq!(field(&no_rate), "from.hip.velocity.yaw");
    let mut nan = body.clone();
    nan["from"].as_object_mut().unwrap().remove("t");
    assert_eq!(field(&nan), "from.t");
}

#[test]
fn optimise_and_replan_take_at_most_64_footsteps_evaluate_more() {
    let long = steps_list(60, 0.3, 0.2);
    assert_eq!(long.len(), 65);
    let mut body = request(json!(long));
    body.as_object_mut().unwrap().remove("hip");
    match optimise_json(body.to_string().as_bytes()) {
        Err(Error::InvalidField { field, .. }) => assert_eq!(field, "footsteps"),
        other => panic!("{:?}", other.map(|o| o.margin.min)),
    }
    // The 65-footstep walk evaluates (its hip is the request's knots).
    assert!(evaluate(&request(json!(steps_list(60, 0.3, 0.2))))["walk"].is_object());
}
