//! `design` (docs/api.md): the front against a brute force over every
//! candidate, a single candidate against `plan` and `optimise`, the limits,
//! the bad inputs, and the shards merged against one run (library and CLI).

use gaitplan::api::design::DesignRequest;
use gaitplan::api::{decode_json, OptimiseRequest, PlanRequest};
use gaitplan::plan::design::{self, dominates, Candidate, Design, Objective};
use gaitplan::plan::Job;
use gaitplan::Error;
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::num::NonZeroUsize;
use std::sync::atomic::AtomicUsize;

fn request(v: Value) -> DesignRequest {
    decode_json(v.to_string().as_bytes()).expect("a valid request")
}

fn run(v: Value) -> Design {
    request(v).job().and_then(|j| j.run()).expect("a design")
}

fn field_of(v: Value) -> String {
    match decode_json::<DesignRequest>(v.to_string().as_bytes()).and_then(|r| r.job()?.run()) {
        Err(Error::InvalidField { field, .. }) => field,
        other => panic!("expected invalid_field, got {other:?}"),
    }
}

/// A small grid: 3 × 3 × 2 foot motions on a 50 mm hip grid.
fn small() -> Value {
    json!({
        "ranges": {
            "toe_off_angle": [-0.4, 0.0, 0.2],
            "heel_strike_angle": [0.0, 0.2, 0.1],
            "apex_lift": [0.02, 0.16, 0.14]
        },
        "hip_search": {"resolution": 0.05}
    })
}

/// What `plan` finds for one gait at `resolution`, as a design candidate
/// would carry it; `None` when no hip is feasible.
fn planned(gait: &BTreeMap<String, f64>, resolution: f64) -> Option<(f64, BTreeMap<String, f64>)> {
    let mut g = serde_json::Map::new();
    for (k, v) in gait {
        g.insert(k.clone(), json!(v));
    }
    let req: PlanRequest = decode_json(
        json!({"gait": g, "search": {"resolution": resolution}})
            .to_string()
            .as_bytes(),
    )
    .unwrap();
    match req.job().and_then(|j| j.run()) {
        Ok(p) => Some((p.margin.min, design::peaks(&p.actuators))),
        Err(Error::NoFeasiblePoint { .. }) => None,
        Err(e) => panic!("{e}"),
    }
}

#[test]
fn the_front_is_exactly_the_non_dominated_candidates_within_the_limits() {
    // A knee limit that some candidates break.
    let free = run(small());
    let torques: Vec<f64> = free.front.iter().map(|c| c.peaks["knee_torque"]).collect();
    let limit = 0.5
        * (torques.iter().copied().fold(f64::INFINITY, f64::min)
            + torques.iter().copied().fold(f64::NEG_INFINITY, f64::max));
    let mut v = small();
    v["limits"] = json!({"knee": {"torque": limit}});
    v["objectives"] = json!(["margin", "knee_torque", "ankle_velocity"]);
    let d = run(v.clone());
    let problem = request(v).resolve().unwrap();
    assert_eq!(d.counts.candidates, 18);
    // Brute force: every candidate planned on its own.
    let objectives: Vec<Objective> = d.objectives.iter().map(|o| Objective(o.clone())).collect();
    let (mut infeasible, mut rejected, mut pool) = (0, 0, Vec::new());
    for k in 0..18 {
        let gait = design::gait_values(&problem.gait(k));
        let Some((margin, peaks)) = planned(&gait, 0.05) else {
            infeasible += 1;
            continue;
        };
        if peaks["knee_torque"] > limit {
            rejected += 1;
            continue;
        }
        let on_front = d.front.iter().find(|c| c.index == k);
        if let Some(c) = on_front {
            assert_eq!(c.margin, margin, "candidate {k}");
            assert_eq!(c.peaks, peaks, "candidate {k}");
            assert_eq!(c.gait, gait, "candidate {k}");
        }
        pool.push((k, margin, peaks, on_front.is_some()));
    }
    assert_eq!(d.counts.infeasible, infeasible);
    assert_eq!(d.counts.rejected["knee_torque"], rejected);
    assert!(rejected > 0 && !pool.is_empty(), "the limit binds");
    let as_candidate = |(k, margin, peaks, _): &(usize, f64, BTreeMap<String, f64>, bool)| {
        let mut c = d.front[0].clone();
        c.index = *k;
        c.margin = *margin;
        c.peaks = peaks.clone();
        c
    };
    let all: Vec<Candidate> = pool.iter().map(as_candidate).collect();
    for (p, c) in pool.iter().zip(&all) {
        let dominated = all.iter().any(|o| dominates(&objectives, o, c));
        assert_eq!(
            p.3, !dominated,
            "candidate {}: on the front iff non-dominated",
            p.0
        );
    }
    // Sorted by margin, descending; the recommendation is the first.
    assert!(d.front.windows(2).all(|w| w[0].margin >= w[1].margin));
    assert_eq!(d.recommended.as_ref(), d.front.first());
}

#[test]
fn the_recommendation_respects_the_limits_and_has_the_largest_margin() {
    let mut v = small();
    v["limits"] = json!({"knee": {"torque": 135.0, "velocity": 5.0}, "hip": {"torque": 40.0}});
    v["min_margin"] = json!(0.01);
    let d = run(v.clone());
    let r = d.recommended.as_ref().expect("some candidate fits");
    assert!(r.peaks["knee_torque"] <= 135.0);
    assert!(r.peaks["knee_velocity"] <= 5.0);
    assert!(r.peaks["hip_torque"] <= 40.0);
    assert!(r.margin >= 0.01);
    for c in &d.front {
        assert!(c.margin <= r.margin);
        assert!(c.peaks["knee_torque"] <= 135.0 && c.peaks["knee_velocity"] <= 5.0);
    }
    // Without the limits the best margin is no smaller.
    let free = run(small());
    assert!(free.recommended.unwrap().margin >= r.margin);
    let keys: Vec<&str> = d.counts.rejected.keys().map(String::as_str).collect();
    assert_eq!(
        keys,
        ["hip_torque", "knee_torque", "knee_velocity", "min_margin"]
    );
}

#[test]
fn a_single_candidate_is_what_plan_and_optimise_give() {
    let d = run(json!({"preset": "paper-fig8", "hip_search": {"resolution": 0.005}}));
    assert_eq!(d.counts.candidates, 1);
    let c = &d.front[0];
    let plan: PlanRequest = decode_json(br#"{"preset": "paper-fig8"}"#).unwrap();
    let plan = plan.job().and_then(|j| j.run()).unwrap();
    assert_eq!((c.hip.x_sd, c.hip.x_ed), (plan.hip.x_sd, plan.hip.x_ed));
    assert_eq!(c.margin, plan.margin.min);
    assert_eq!(c.peaks, design::peaks(&plan.actuators));
    assert_eq!(c.swing_clearance, plan.margin.swing_clearance);
    assert_eq!(d.counts.evaluated, plan.search.evaluated + 1);

    let d = run(json!({"hip_search": {"knots_per_phase": 1}}));
    let c = &d.front[0];
    let o: OptimiseRequest = decode_json(br#"{"knots_per_phase": 1}"#).unwrap();
    let o = o.call_job().and_then(|j| j.run()).unwrap();
    assert_eq!(c.margin, o.margin.min);
    assert_eq!((c.hip.x_sd, c.hip.x_ed), (o.hip.x_sd, o.hip.x_ed));
    let knots: Vec<[f64; 2]> = o.hip.knots.iter().map(|k| [k.t, k.x]).collect();
    assert_eq!(c.hip.knots.as_deref(), Some(&knots[..]));
    assert_eq!(c.peaks, design::peaks(o.actuators.as_ref().unwrap()));
}

/// A design on a terrain plans every candidate on that terrain: a single
/// candidate is `plan` on the same slope or stairs, with its friction and
/// terrain clearance, and `min_clearance` reads the terrain clearance there.
#[test]
fn a_design_on_a_terrain_is_plan_on_that_terrain() {
    for terrain in [
        json!({"kind": "slope", "angle": 0.1}),
        json!({"kind": "stairs", "rise": 0.1}),
    ] {
        let gait = json!({"hip_height": 0.6, "apex_lift": 0.16});
        let d = run(
            json!({"preset": "paper-fig7", "gait": gait, "terrain": terrain,
                           "hip_search": {"resolution": 0.01}}),
        );
        assert_eq!(d.counts.candidates, 1, "{terrain}");
        let c = &d.front[0];
        let body = json!({"preset": "paper-fig7", "gait": gait, "terrain": terrain,
                          "search": {"resolution": 0.01}});
        let plan: PlanRequest = decode_json(body.to_string().as_bytes()).unwrap();
        let plan = plan.job().and_then(|j| j.run()).unwrap();
        assert_eq!((c.hip.x_sd, c.hip.x_ed), (plan.hip.x_sd, plan.hip.x_ed));
        assert_eq!(c.margin, plan.margin.min);
        assert_eq!(c.friction_required, plan.margin.friction_required);
        assert_eq!(c.terrain_clearance, plan.margin.terrain_clearance);
        assert_eq!(
            c.swing_clearance, None,
            "no swing clearance off level ground"
        );
        assert_eq!(c.peaks, design::peaks(&plan.actuators));
        if terrain["kind"] == "slope" {
            continue; // no dip of the swing above a uniform slope here
        }
        let h = c.terrain_clearance.expect("the swing dips over the stairs");
        let d = run(
            json!({"preset": "paper-fig7", "gait": gait, "terrain": terrain,
                           "min_clearance": h + 1e-3, "hip_search": {"resolution": 0.01}}),
        );
        assert_eq!(d.counts.rejected["min_clearance"], 1, "{terrain}");
        assert!(d.front.is_empty() && d.recommended.is_none());
    }
    assert_eq!(
        field_of(json!({"terrain": {"kind": "slope"}})),
        "terrain.angle"
    );
}

#[test]
fn invalid_gaits_and_apex_time_follow_the_inputs_rules() {
    // heel_off_delay must stay below double_support (0.18 s).
    let d = run(json!({"ranges": {"heel_off_delay": [0.0, 0.3, 0.1]},
                       "hip_search": {"resolution": 0.05}}));
    assert_eq!(d.counts.candidates, 4);
    assert_eq!(d.counts.invalid, 2);
    // apex_time follows (T_c + T_d)/2 unless given.
    let d = run(json!({"ranges": {"step_period": [0.8, 1.0, 0.2]},
                       "hip_search": {"resolution": 0.05}}));
    for c in d.front {
        let g = &c.gait;
        assert_eq!(
            g["apex_time"],
            0.5 * (g["step_period"] + g["double_support"])
        );
    }
}

#[test]
fn bad_input_names_the_field() {
    let cases = [
        (
            json!({"ranges": {"apex_x": [0.3, 0.2, 0.01]}}),
            "ranges.apex_x",
        ),
        (
            json!({"ranges": {"apex_x": [0.2, 0.3, 0.0]}}),
            "ranges.apex_x",
        ),
        (
            json!({"ranges": {"apex_x": [0.2, 0.3, -1.0]}}),
            "ranges.apex_x",
        ),
        (
            json!({"ranges": {"hip_height": [0.7, 0.8, 0.1]}}),
            "ranges.hip_height",
        ),
        (json!({"ranges": {"apex_x": [0.2, 0.3]}}), "ranges.apex_x"),
        (
            json!({"limits": {"elbow": {"torque": 1.0}}}),
            "limits.elbow",
        ),
        (
            json!({"limits": {"knee": {"torque": -1.0}}}),
            "limits.knee.torque",
        ),
        (
            json!({"limits": {"knee": {"velocity": -0.1}}}),
            "limits.knee.velocity",
        ),
        (
            json!({"limits": {"knee": {"power": 1.0}}}),
            "limits.knee.power",
        ),
        (
            json!({"objectives": ["margin", "elbow_torque"]}),
            "objectives[1]",
        ),
        (json!({"objectives": ["margin", "margin"]}), "objectives[1]"),
        (json!({"objectives": []}), "objectives"),
        (
            json!({"hip_search": {"resolution": 0.0}}),
            "hip_search.resolution",
        ),
        (
            json!({"hip_search": {"resolution": 0.01, "knots_per_phase": 1}}),
            "hip_search",
        ),
        (
            json!({"hip_search": {"knots_per_phase": 99}}),
            "hip_search.knots_per_phase",
        ),
        (json!({"min_margin": "x"}), "min_margin"),
        (
            json!({"ranges": {"apex_x": [0.0, 1.0, 1e-4], "apex_lift": [0.0, 1.0, 0.1]}}),
            "ranges",
        ),
        (
            json!({"ranges": {"apex_x": [0.2, 0.3, 0.001]}, "hip_search": {"resolution": 0.005}}),
            "hip_search.resolution",
        ),
        (
            json!({"ranges": {"apex_x": [0.1, 0.4, 0.001]}, "hip_search": {"knots_per_phase": 0}}),
            "ranges",
        ),
    ];
    for (v, want) in cases {
        assert_eq!(field_of(v.clone()), want, "{v}");
    }
}

#[test]
fn shards_merge_into_the_single_run() {
    let v = json!({
        "ranges": {"toe_off_angle": [-0.4, 0.0, 0.1], "apex_lift": [0.02, 0.16, 0.07]},
        "limits": {"knee": {"torque": 133.0}},
        "hip_search": {"resolution": 0.05}
    });
    let problem = request(v.clone()).resolve().unwrap();
    let whole = design::design(&problem).unwrap();
    for n in [1, 2, 4, 15, 16] {
        let shards = NonZeroUsize::new(n).unwrap();
        let parts: Vec<Design> = (0..n)
            .map(|i| {
                let range = gaitplan::cli::batch::shard_range(problem.candidates(), i, shards);
                let mut d =
                    design::design_range(&problem, range, &|| false, &AtomicUsize::new(0)).unwrap();
                d.shard = (n > 1).then_some(design::Shard { index: i, count: n });
                d
            })
            .collect();
        assert_eq!(design::merge(parts.clone()).unwrap(), whole, "{n} shards");
        if n > 1 {
            assert!(design::merge(parts[1..].to_vec())
                .unwrap_err()
                .contains("missing"));
        }
    }
}

#[test]
fn a_stopped_design_is_cancelled() {
    let problem = request(small()).resolve().unwrap();
    let r = design::design_range(&problem, 0..18, &|| true, &AtomicUsize::new(0));
    assert!(matches!(r, Err(Error::Cancelled { .. })), "{r:?}");
}

fn cli(args: &[&str]) -> (i32, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_gaitplan"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8(out.stdout).unwrap(),
    )
}

#[test]
fn the_cli_answers_as_the_library_and_its_shards_merge_into_one_run() {
    let dir = std::env::temp_dir().join(format!("gaitplan-design-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let input = dir.join("design.json");
    let mut v = small();
    v["limits"] = json!({"knee": {"torque": 133.0}});
    std::fs::write(&input, v.to_string()).unwrap();
    let input = input.to_str().unwrap();
    let (code, text) = cli(&["design", "--input", input]);
    assert_eq!(code, 0, "{text}");
    let got: Value = serde_json::from_str(&text).unwrap();
    assert_eq!(got, serde_json::to_value(run(v)).unwrap());

    let mut files = Vec::new();
    for i in 0..3 {
        let out = dir.join(format!("shard-{i}.json"));
        let out = out.to_str().unwrap().to_string();
        let (code, text) = cli(&[
            "design",
            "--input",
            input,
            "--shard",
            &i.to_string(),
            "--shards",
            "3",
            "--output",
            &out,
        ]);
        assert_eq!(code, 0, "{text}");
        files.push(out);
    }
    let svg = dir.join("front.svg");
    let mut args = vec!["design", "--plot", svg.to_str().unwrap(), "--merge"];
    args.extend(files.iter().map(String::as_str));
    let (code, merged) = cli(&args);
    assert_eq!(code, 0, "{merged}");
    assert_eq!(serde_json::from_str::<Value>(&merged).unwrap(), got);
    assert!(std::fs::read_to_string(&svg).unwrap().contains("<svg"));

    let (code, text) = cli(&["design", "--merge", &files[0], &files[2]]);
    assert_eq!(code, 2, "{text}");
    std::fs::write(
        dir.join("bad.json"),
        r#"{"ranges": {"apex_x": [1, 0, 0.1]}}"#,
    )
    .unwrap();
    let (code, text) = cli(&["design", "--input", dir.join("bad.json").to_str().unwrap()]);
    assert_eq!(code, 2);
    let body: Value = serde_json::from_str(&text).unwrap();
    assert_eq!(body["error"]["field"], "ranges.apex_x");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// 3 × 3 foot motions of fig8 in 3-D on the default 25 mm hip grid.
fn small_3d() -> Value {
    json!({
        "preset": "paper-fig8",
        "lateral": {},
        "ranges": {"toe_off_angle": [-0.4, 0.0, 0.2], "apex_lift": [0.02, 0.16, 0.07]}
    })
}

/// The gait of a candidate as request JSON.
fn gait_json(c: &Candidate) -> Value {
    json!(c.gait)
}

/// A 3-D design's candidate is what `evaluate` with `lateral` gives at its
/// gait and four knots, and a single candidate is the decoupled 3-D `plan`.
#[test]
fn a_3d_design_is_scored_as_evaluate_and_plan_in_3d() {
    let d = run(small_3d());
    assert_eq!(d.counts.candidates, 9);
    let best = d.recommended.as_ref().expect("a 3-D candidate");
    let (y_s, y_e) = (best.hip.y_s.unwrap(), best.hip.y_e.unwrap());
    let body = json!({"preset": "paper-fig8", "lateral": {}, "gait": gait_json(best),
                      "hip": {"x_sd": best.hip.x_sd, "x_ed": best.hip.x_ed, "y_s": y_s, "y_e": y_e}});
    let report = gaitplan::api::evaluate_json(body.to_string().as_bytes()).unwrap();
    assert_eq!(best.margin, report.margin.min);
    assert_eq!(best.sagittal_min, report.margin.sagittal_min);
    assert_eq!(best.lateral_min, report.margin.lateral_min);
    assert_eq!(best.friction_required, report.margin.friction_required);
    assert_eq!(
        best.peaks,
        design::peaks(report.actuators.as_ref().unwrap())
    );
    // All twelve joints: six per quantity, each the larger of both legs.
    let joints = ["hip", "knee", "ankle", "hip_yaw", "hip_roll", "ankle_roll"];
    assert_eq!(best.peaks.len(), 12);
    let a = report.actuators.as_ref().unwrap();
    assert_eq!(
        best.peaks["hip_roll_torque"],
        a.peak_torque
            .left_hip_roll
            .unwrap()
            .max(a.peak_torque.right_hip_roll.unwrap())
    );
    for j in joints {
        assert!(best.peaks.contains_key(&format!("{j}_velocity")), "{j}");
    }

    let one = json!({"preset": "paper-fig8", "lateral": {}, "gait": gait_json(best)});
    let single = run(one.clone());
    let plan = json!({"preset": "paper-fig8", "lateral": {}, "gait": gait_json(best),
                      "search": {"resolution": design::DEFAULT_RESOLUTION}});
    let plan = gaitplan::api::plan_answer_json(plan.to_string().as_bytes()).unwrap();
    let plan = serde_json::to_value(plan).unwrap();
    let c = &single.front[0];
    assert_eq!(json!(c.margin), plan["margin"]["min"]);
    for k in ["x_sd", "x_ed", "y_s", "y_e"] {
        assert_eq!(
            serde_json::to_value(&c.hip).unwrap()[k],
            plan["hip"][k],
            "{k}"
        );
    }
    let evaluated = plan["search"]["evaluated"].as_u64().unwrap()
        + plan["search"]["lateral"]["evaluated"].as_u64().unwrap();
    assert_eq!(single.counts.evaluated as u64, evaluated + 1);
    // The sagittal design of the same gait is another answer, without the
    // lateral fields.
    let mut flat = one;
    flat.as_object_mut().unwrap().remove("lateral");
    let flat = run(flat);
    let f = &flat.front[0];
    assert_ne!(f.margin, c.margin);
    assert_eq!((f.hip.y_s, f.sagittal_min), (None, None));
    assert!(!f.peaks.contains_key("hip_roll_torque"));
}

/// With the 3-D optimiser, a candidate is `optimise` with `lateral`.
#[test]
fn a_3d_design_with_the_optimiser_is_optimise_in_3d() {
    let d =
        run(json!({"preset": "paper-fig8", "lateral": {}, "hip_search": {"knots_per_phase": 1}}));
    let c = &d.front[0];
    let o: OptimiseRequest =
        decode_json(br#"{"preset": "paper-fig8", "lateral": {}, "knots_per_phase": 1}"#).unwrap();
    let o = o.call_job().and_then(|j| j.run()).unwrap();
    let o = serde_json::to_value(o).unwrap();
    assert_eq!(json!(c.margin), o["margin"]["min"]);
    assert_eq!(json!(c.hip.y_s), o["hip"]["y_s"]);
    let y_knots: Vec<[f64; 2]> = o["hip"]["y_knots"]
        .as_array()
        .unwrap()
        .iter()
        .map(|k| [k["t"].as_f64().unwrap(), k["y"].as_f64().unwrap()])
        .collect();
    assert_eq!(c.hip.y_knots.as_deref(), Some(&y_knots[..]));
    assert_eq!(
        json!(c.peaks["ankle_roll_torque"]),
        json!(o["actuators"]["peak_torque"]["left_ankle_roll"]
            .as_f64()
            .unwrap()
            .max(
                o["actuators"]["peak_torque"]["right_ankle_roll"]
                    .as_f64()
                    .unwrap()
            ))
    );
}

/// A hip-roll torque limit below the free recommendation's peak rejects it;
/// the front is then exactly the non-dominated candidates within the limit
/// over the margin and the hip-roll torque, each candidate planned alone.
#[test]
fn a_roll_limit_moves_the_choice_and_the_front() {
    let free = run(small_3d());
    let chosen = free.recommended.as_ref().unwrap();
    let limit = chosen.peaks["hip_roll_torque"] - 0.5;
    let mut v = small_3d();
    v["limits"] = json!({"hip_roll": {"torque": limit}});
    let d = run(v.clone());
    assert_eq!(d.objectives, ["margin", "hip_roll_torque"]);
    let problem = request(v).resolve().unwrap();
    let mut alone = problem.clone();
    alone.limits.clear();
    let mut within = Vec::new();
    let mut rejected = 0;
    for k in 0..problem.candidates() {
        let one = design::design_range(&alone, k..k + 1, &|| false, &AtomicUsize::new(0)).unwrap();
        let c = one
            .front
            .into_iter()
            .next()
            .expect("every candidate feasible");
        if c.peaks["hip_roll_torque"] > limit {
            rejected += 1;
        } else {
            within.push(c);
        }
    }
    assert!(rejected > 0 && !within.is_empty());
    assert_eq!(d.counts.rejected["hip_roll_torque"], rejected);
    let objectives: Vec<Objective> = d.objectives.iter().map(|o| Objective(o.clone())).collect();
    let mut want: Vec<usize> = within
        .iter()
        .filter(|c| !within.iter().any(|e| dominates(&objectives, e, c)))
        .map(|c| c.index)
        .collect();
    let mut got: Vec<usize> = d.front.iter().map(|c| c.index).collect();
    want.sort();
    got.sort();
    assert_eq!(got, want);
    let r = d.recommended.as_ref().unwrap();
    assert_ne!(r.index, chosen.index);
    assert!(r.peaks["hip_roll_torque"] <= limit && r.margin <= chosen.margin);
    let best_within = within.iter().map(|c| c.margin).fold(f64::MIN, f64::max);
    assert_eq!(r.margin, best_within);
}

#[test]
fn bad_3d_input_names_the_field() {
    let cases = [
        (
            json!({"lateral": {}, "limits": {"hip_roll": {"torque": -1.0}}}),
            "limits.hip_roll.torque",
        ),
        (
            json!({"lateral": {}, "limits": {"ankle_roll": {"velocity": "fast"}}}),
            "limits.ankle_roll.velocity",
        ),
        (
            json!({"limits": {"hip_roll": {"torque": 50.0}}}),
            "limits.hip_roll",
        ),
        (
            json!({"lateral": {}, "limits": {"left_hip_roll": {"torque": 50.0}}}),
            "limits.left_hip_roll",
        ),
        (
            json!({"lateral": {}, "limits": {"hip_pitch": {"torque": 50.0}}}),
            "limits.hip_pitch",
        ),
        (
            json!({"objectives": ["margin", "ankle_roll_torque"]}),
            "objectives[1]",
        ),
        (
            json!({"lateral": {}, "objectives": ["margin", "hip_roll_force"]}),
            "objectives[1]",
        ),
        (
            json!({"lateral": {"step_width": 0.05}}),
            "lateral.step_width",
        ),
        (json!({"lateral": {"hip_width": 0}}), "lateral.hip_width"),
        (json!({"lateral": {"width": 0.2}}), "lateral.width"),
    ];
    for (v, want) in cases {
        assert_eq!(field_of(v.clone()), want, "{v}");
    }
    // The 3-D work bound counts the lateral stage's grid too.
    // 26 candidates × 51² sagittal points fit; with 41² lateral ones more do not.
    let mut v = json!({"ranges": {"apex_x": [0.2, 0.45, 0.01]},
                       "hip_search": {"resolution": 0.005}});
    assert_eq!(request(v.clone()).resolve().unwrap().candidates(), 26);
    v["lateral"] = json!({});
    assert_eq!(field_of(v), "hip_search.resolution");
}

/// The shards of a 3-D design with a roll objective merge into one run.
#[test]
fn shards_of_a_3d_design_merge_into_the_single_run() {
    let mut v = small_3d();
    v["objectives"] = json!(["margin", "ankle_roll_torque"]);
    let problem = request(v).resolve().unwrap();
    let whole = design::design(&problem).unwrap();
    let shards = NonZeroUsize::new(3).unwrap();
    let parts: Vec<Design> = (0..3)
        .map(|i| {
            let range = gaitplan::cli::batch::shard_range(problem.candidates(), i, shards);
            let mut d =
                design::design_range(&problem, range, &|| false, &AtomicUsize::new(0)).unwrap();
            d.shard = Some(design::Shard { index: i, count: 3 });
            d
        })
        .collect();
    assert_eq!(design::merge(parts).unwrap(), whole);
}

#[test]
fn the_cli_answers_a_3d_design_as_the_library() {
    let dir = std::env::temp_dir().join(format!("gaitplan-design-3d-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let input = dir.join("design.json");
    std::fs::write(&input, small_3d().to_string()).unwrap();
    let (code, text) = cli(&["design", "--input", input.to_str().unwrap()]);
    assert_eq!(code, 0, "{text}");
    let got: Value = serde_json::from_str(&text).unwrap();
    assert_eq!(got, serde_json::to_value(run(small_3d())).unwrap());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// On a slope and up stairs (docs/model.md §11, *On slopes and stairs*) a
/// 3-D design's single candidate is the decoupled 3-D `plan` on that
/// terrain, with its terrain clearance.
#[test]
fn a_3d_design_on_a_terrain_is_plan_in_3d_on_that_terrain() {
    for (terrain, gait) in [
        (json!({"kind": "slope", "angle": 0.1}), json!({})),
        (
            json!({"kind": "stairs", "rise": 0.1}),
            json!({"hip_height": 0.595}),
        ),
    ] {
        let one = json!({"preset": "paper-fig7", "lateral": {}, "gait": gait, "terrain": terrain});
        let single = run(one.clone());
        let mut plan = one.clone();
        plan["search"] = json!({"resolution": design::DEFAULT_RESOLUTION});
        let plan = gaitplan::api::plan_answer_json(plan.to_string().as_bytes()).unwrap();
        let plan = serde_json::to_value(plan).unwrap();
        let c = &single.front[0];
        assert_eq!(json!(c.margin), plan["margin"]["min"], "{terrain}");
        assert_eq!(
            json!(c.lateral_min),
            plan["margin"]["lateral_min"],
            "{terrain}"
        );
        for k in ["x_sd", "x_ed", "y_s", "y_e"] {
            assert_eq!(
                serde_json::to_value(&c.hip).unwrap()[k],
                plan["hip"][k],
                "{k}"
            );
        }
        assert!(c.peaks.contains_key("ankle_roll_torque"));
        assert_eq!(
            json!(c.terrain_clearance),
            plan["margin"]["terrain_clearance"],
            "{terrain}"
        );
    }
}
