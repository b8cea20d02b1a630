//! The command line answers the docs/api.md contract: the response JSON on
//! stdout with exit 0, or the error JSON on stdout with exit 2.

use serde_json::Value;
use std::io::Write;
use std::process::{Command, Stdio};

/// Runs `gaitplan <verb> --input -` on `body`; with `hang_up`, the reader
/// of its stdout is gone before it writes.
fn spawn(verb: &str, body: &str, hang_up: bool) -> std::process::Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_gaitplan"))
        .args([verb, "--input", "-"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    if hang_up {
        drop(child.stdout.take());
    }
    child
        .stdin
        .take()
        .unwrap()
        .write_all(body.as_bytes())
        .unwrap();
    child.wait_with_output().unwrap()
}

fn run(verb: &str, body: &str) -> (i32, Value) {
    let out = spawn(verb, body, false);
    let json = serde_json::from_slice(&out.stdout).unwrap_or(Value::Null);
    (out.status.code().unwrap(), json)
}

fn error_of(verb: &str, body: &str) -> (String, Value) {
    let (code, v) = run(verb, body);
    assert_eq!(code, 2, "{body} -> {v}");
    let e = &v["error"];
    assert!(e["message"].as_str().is_some_and(|m| !m.is_empty()));
    (e["code"].as_str().unwrap().to_string(), e["field"].clone())
}

#[test]
fn evaluate_prints_the_report() {
    let body = std::fs::read_to_string("tests/data/check_b.json").unwrap();
    let (code, v) = run("evaluate", &body);
    assert_eq!(code, 0);
    assert!((v["margin"]["min"].as_f64().unwrap() - -0.126759261).abs() < 1e-6);
    assert_eq!(v["margin"]["min_kind"], "phase_boundary_left");
    assert_eq!(
        v["series"]["joints"]["left_knee"].as_array().unwrap().len(),
        181
    );
}

#[test]
fn evaluate_from_a_file_without_series() {
    let path = std::env::temp_dir().join(format!("gaitplan-cli-{}.json", std::process::id()));
    std::fs::write(
        &path,
        r#"{"preset": "paper-fig8", "hip": {"x_sd": 0.17, "x_ed": 0.325}}"#,
    )
    .unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_gaitplan"))
        .args(["evaluate", "--input", path.to_str().unwrap()])
        .output()
        .unwrap();
    std::fs::remove_file(&path).unwrap();
    assert!(out.status.success());
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v["margin"]["min"].as_f64().unwrap() > 0.05);
    assert!(v.get("series").is_none());
}

#[test]
fn plan_prints_the_best_point() {
    let (code, v) = run(
        "plan",
        r#"{"preset": "paper-fig8", "search": {"resolution": 0.01, "map": true}}"#,
    );
    assert_eq!(code, 0, "{v}");
    assert_eq!(v["search"]["evaluated"], 26 * 26);
    assert!(v["margin"]["min"].as_f64().unwrap() > 0.05);
    assert_eq!(v["search"]["map"]["margin"].as_array().unwrap().len(), 26);
}

#[test]
fn every_validation_class_names_its_field() {
    let hip = r#""hip": {"x_sd": 0.17, "x_ed": 0.3}"#;
    let cases = [
        (
            r#"{"robot": {"thigh": {"mass": 0}}, HIP}"#,
            "invalid_field",
            "robot.thigh.mass",
        ),
        (
            r#"{"robot": {"trunk": {"length": -1}}, HIP}"#,
            "invalid_field",
            "robot.trunk.length",
        ),
        (
            r#"{"robot": {"shin": {"com_ratio": 2}}, HIP}"#,
            "invalid_field",
            "robot.shin.com_ratio",
        ),
        (
            r#"{"robot": {"foot": {"inertia": -0.1}}, HIP}"#,
            "invalid_field",
            "robot.foot.inertia",
        ),
        (
            r#"{"robot": {"gravity": 0}, HIP}"#,
            "invalid_field",
            "robot.gravity",
        ),
        (
            r#"{"gait": {"double_support": 0.9}, HIP}"#,
            "invalid_field",
            "gait.double_support",
        ),
        (
            r#"{"gait": {"apex_time": 0.95}, HIP}"#,
            "invalid_field",
            "gait.apex_time",
        ),
        (
            r#"{"gait": {"apex_lift": -0.1}, HIP}"#,
            "invalid_field",
            "gait.apex_lift",
        ),
        (
            r#"{"gait": {"toe_off_angle": 0.3}, HIP}"#,
            "invalid_field",
            "gait.toe_off_angle",
        ),
        (
            r#"{"gait": {"heel_strike_angle": 2}, HIP}"#,
            "invalid_field",
            "gait.heel_strike_angle",
        ),
        (
            r#"{"gait": {"trunk_angle": 4}, HIP}"#,
            "invalid_field",
            "gait.trunk_angle",
        ),
        (
            r#"{"gait": {"heel_off_delay": 0.2}, HIP}"#,
            "invalid_field",
            "gait.heel_off_delay",
        ),
        (
            r#"{"gait": {"hip_height": 2.0}, HIP}"#,
            "invalid_field",
            "gait.hip_height",
        ),
        (
            r#"{"gait": {"step_length": 0}, HIP}"#,
            "invalid_field",
            "gait.step_length",
        ),
        (
            r#"{"sampling": {"dt": 0.007}, HIP}"#,
            "invalid_field",
            "sampling.dt",
        ),
        (
            r#"{"sampling": {"dt": 1e-12}, HIP}"#,
            "invalid_field",
            "sampling.dt",
        ),
        (
            r#"{"sampling": {"contact_tolerance": 0}, HIP}"#,
            "invalid_field",
            "sampling.contact_tolerance",
        ),
        (
            r#"{"preset": "paper-fig9", HIP}"#,
            "invalid_field",
            "preset",
        ),
        (
            r#"{"gait": {"step_lenght": 0.5}, HIP}"#,
            "invalid_field",
            "gait.step_lenght",
        ),
        (
            r#"{"gait": {"step_period": "slow"}, HIP}"#,
            "invalid_field",
            "gait.step_period",
        ),
        (r#"{"preset": "paper-fig7"}"#, "invalid_field", "hip"),
        (r#"{"hip": {"x_sd": 0.1}}"#, "invalid_field", "hip.x_ed"),
        (
            r#"{"hip": {"x_sd": 0.7, "x_ed": 0.3}}"#,
            "unreachable",
            "hip",
        ),
    ];
    for (body, code, field) in cases {
        let body = body.replace("HIP", hip);
        let (c, f) = error_of("evaluate", &body);
        assert_eq!((c.as_str(), f.as_str()), (code, Some(field)), "{body}");
    }
    for body in [r#"{"hip": {"x_sd": 1e400, "x_ed": 0.3}}"#, "{not json", ""] {
        let (c, f) = error_of("evaluate", body);
        assert_eq!((c.as_str(), f), ("invalid_json", Value::Null), "{body}");
    }
    let (c, f) = error_of("plan", r#"{"search": {"resolution": 0}}"#);
    assert_eq!(
        (c.as_str(), f.as_str()),
        ("invalid_field", Some("search.resolution"))
    );
    let (c, f) = error_of("plan", r#"{"search": {"resolution": 1e-6}}"#);
    assert_eq!(
        (c.as_str(), f.as_str()),
        ("invalid_field", Some("search.resolution"))
    );
    let (c, f) = error_of("plan", r#"{"search": {"x_sd": [0.3, 0.1]}}"#);
    assert_eq!(
        (c.as_str(), f.as_str()),
        ("invalid_field", Some("search.x_sd"))
    );
    let (c, _) = error_of(
        "plan",
        r#"{"search": {"x_sd": [0.9, 1.0], "x_ed": [0.9, 1.0]}}"#,
    );
    assert_eq!(c, "no_feasible_point");
}

/// A reader that stops early (`gaitplan evaluate … | head`) cuts the
/// output short; the planner's exit code stays, and nothing panics.
#[test]
fn a_reader_that_stops_early_is_no_error() {
    // Closed before anything is read: every write fails with EPIPE.
    let body = r#"{"hip": {"x_sd": 0.12, "x_ed": 0.33}, "output": {"series": true}}"#;
    let out = spawn("evaluate", body, true);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}

/// The lateral plane on a slope and up stairs (docs/model.md §11, *On
/// slopes and stairs*): the command line's answers are the library's, and
/// `batch` answers the same lines in order.
#[test]
fn the_lateral_plane_on_terrains_answers_as_the_library() {
    let slope = r#"{"preset": "paper-fig7", "lateral": {}, "terrain": {"kind": "slope", "angle": 0.1}, "hip": {"x_sd": 0.17, "x_ed": 0.3}, "output": {"series": true}}"#;
    let stairs = r#"{"preset": "paper-fig7", "lateral": {}, "gait": {"hip_height": 0.595}, "terrain": {"kind": "stairs", "rise": 0.1}, "hip": {"x_sd": 0.145, "x_ed": 0.28}, "steps": 2}"#;
    let mut lines = Vec::new();
    for body in [slope, stairs] {
        let (code, v) = run("evaluate", body);
        assert_eq!(code, 0, "{v}");
        let library = gaitplan::api::evaluate_json(body.as_bytes()).unwrap();
        assert_eq!(v, serde_json::to_value(&library).unwrap());
        assert!(v["margin"]["lateral_min"].is_number());
        lines.push(serde_json::to_string(&library).unwrap());
    }
    let mut child = Command::new(env!("CARGO_BIN_EXE_gaitplan"))
        .args(["batch", "--op", "evaluate", "--input", "-", "--output", "-"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let input = format!("{slope}\n{stairs}\n");
    child
        .stdin
        .take()
        .unwrap()
        .write_all(input.as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success());
    let got: Vec<Value> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let want: Vec<Value> = lines
        .iter()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(got, want);
}
