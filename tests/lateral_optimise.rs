//! `optimise` with the lateral plane (docs/model.md §11): the x and y knots
//! together on the 3-D margin, against the decoupled plan and the figures
//! measured independently under docs/model.md with the same robot, feet and
//! defaults (ZMP preview control planning x and y together: fig7 +17.7 mm,
//! fig8 +49.9 mm; in single support no hip does better than half the foot
//! width, 50 mm).

use gaitplan::api::{optimise_json, plan_answer_json};
use serde_json::Value;
use std::time::Instant;

fn optimise(body: &str) -> Value {
    serde_json::to_value(optimise_json(body.as_bytes()).unwrap()).unwrap()
}

fn mm(v: &Value) -> f64 {
    v.as_f64().unwrap() * 1e3
}

fn request(preset: &str, m: usize) -> String {
    format!(r#"{{"preset": "{preset}", "lateral": {{}}, "knots_per_phase": {m}}}"#)
}

#[test]
fn two_knots_per_axis_reach_the_independent_optimum() {
    // The best two-knot-per-axis hips measured independently: +0.3 mm and
    // +30.2 mm; the decoupled 10 mm plan this starts from is below both.
    for (preset, want) in [("paper-fig7", 0.3), ("paper-fig8", 30.2)] {
        let o = optimise(&request(preset, 0));
        assert_eq!(o["status"], "converged", "{preset}");
        let got = mm(&o["margin"]["min"]);
        assert!((got - want).abs() < 0.1, "{preset}: {got} mm");
        assert!(got > mm(&o["start_margin"]), "{preset}");
        let hip = &o["hip"];
        assert_eq!(hip["knots"].as_array().unwrap().len(), 2);
        let y = hip["y_knots"].as_array().unwrap();
        assert_eq!(y.len(), 2);
        // The even step's sway: minus the knot values, at 0 and T_d.
        assert_eq!(y[0]["y"].as_f64().unwrap(), -hip["y_s"].as_f64().unwrap());
        assert_eq!(y[1]["y"].as_f64().unwrap(), -hip["y_e"].as_f64().unwrap());
        assert_eq!(y[0]["t"], 0.0);
        assert!(o["margin"]["lateral_min"].is_number());
        let roll = o["actuators"]["peak_torque"]["right_hip_roll"]
            .as_f64()
            .unwrap();
        assert!(roll > 0.0, "{preset}: {roll}");
    }
}

#[test]
fn more_knots_beat_preview_control_on_fig7_and_reach_the_ceiling_on_fig8() {
    let fig7 = optimise(&request("paper-fig7", 2));
    assert!(mm(&fig7["margin"]["min"]) > 17.7, "{}", fig7["margin"]);
    let fig8 = optimise(&request("paper-fig8", 32));
    let margin = mm(&fig8["margin"]["min"]);
    assert!((49.9..=50.0).contains(&margin), "{margin} mm");
    assert_eq!(fig8["hip"]["y_knots"].as_array().unwrap().len(), 66);
}

#[test]
fn lateral_optimise_inputs_name_their_field() {
    for (body, field) in [
        (
            r#"{"start": {"x_sd": 0.17, "x_ed": 0.3, "y_s": 0.01}}"#,
            "start.y_s",
        ),
        (
            r#"{"start": {"x_sd": 0.17, "x_ed": 0.3, "y_e": 0.01}}"#,
            "start.y_e",
        ),
        (
            r#"{"lateral": {}, "terrain": {"kind": "slope", "angle": 0.5}}"#,
            "terrain.angle",
        ),
        (r#"{"lateral": {"step_width": 0.05}}"#, "lateral.step_width"),
        (r#"{"lateral": {}, "steps": 0}"#, "steps"),
        (
            r#"{"lateral": {}, "knots_per_phase": 33}"#,
            "knots_per_phase",
        ),
    ] {
        let e = optimise_json(body.as_bytes()).unwrap_err();
        assert_eq!(e.field_name(), Some(field), "{body}");
    }
}

#[test]
fn an_unreachable_start_restarts_from_the_nearest_feasible_point() {
    let o = optimise(
        r#"{"preset": "paper-fig8", "lateral": {},
            "start": {"x_sd": -0.3, "x_ed": 0.9, "y_s": 0.0, "y_e": 0.0}}"#,
    );
    assert_eq!(o["status"], "infeasible_start");
    assert!(o["margin"]["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .any(|w| w["code"] == "infeasible_start"));
}

#[test]
#[ignore = "prints the README's lateral-plane table; about ten seconds"]
fn lateral_results_table() {
    for preset in ["paper-fig7", "paper-fig8"] {
        let t = Instant::now();
        let p = serde_json::to_value(
            plan_answer_json(format!(r#"{{"preset": "{preset}", "lateral": {{}}}}"#).as_bytes())
                .unwrap(),
        )
        .unwrap();
        let m = &p["margin"];
        println!(
            "| {preset} | decoupled grid 5 mm | {:+.2} mm | {:+.2} / {:+.2} mm | | {:.0} ms |",
            mm(&m["min"]),
            mm(&m["sagittal_min"]),
            mm(&m["lateral_min"]),
            t.elapsed().as_secs_f64() * 1e3
        );
        for k in [0, 1, 2, 4, 8, 16, 32] {
            let t = Instant::now();
            let o = optimise(&request(preset, k));
            let m = &o["margin"];
            println!(
                "| {preset} | optimise m = {k} | {:+.2} mm | {:+.2} / {:+.2} mm | {:.2} / {:.2} | {:.0} ms |",
                mm(&m["min"]),
                mm(&m["sagittal_min"]),
                mm(&m["lateral_min"]),
                o["hip_rms_acceleration"].as_f64().unwrap(),
                o["lateral_rms_acceleration"].as_f64().unwrap(),
                t.elapsed().as_secs_f64() * 1e3
            );
        }
    }
}
