//! Exports of a planned motion (docs/simulation.md): every format carries
//! the planner's own numbers, and bad input names its field.

use gaitplan::export::{export_json, motion, Format, Op};
use gaitplan::plan::Job;
use serde_json::Value;

const FIG8: &str = r#"{"preset": "paper-fig8", "hip": {"x_sd": 0.17, "x_ed": 0.325}}"#;

fn file(format: Format, body: &str, name: &str) -> String {
    let out = export_json(Op::Evaluate, format, body.as_bytes()).unwrap();
    out.files
        .into_iter()
        .find(|f| f.name == name)
        .unwrap_or_else(|| panic!("{name} is exported"))
        .content
}

fn field_of(e: gaitplan::Error) -> String {
    e.field_name().unwrap_or("").to_string()
}

#[test]
fn the_csv_has_a_header_and_one_row_per_sample_with_the_report_s_numbers() {
    let csv = file(Format::Csv, FIG8, "joints.csv");
    let lines: Vec<&str> = csv.lines().collect();
    let header: Vec<&str> = lines[0].split(',').collect();
    assert_eq!(header.len(), 1 + 6 * 4);
    assert_eq!(header[0], "time");
    assert_eq!(
        header[1..5],
        [
            "left_hip_angle",
            "left_hip_velocity",
            "left_hip_acceleration",
            "left_hip_torque"
        ]
    );
    assert_eq!(lines.len(), 1 + 181);
    // The torques and velocities are those the evaluate report peaks over.
    let req: gaitplan::api::EvaluateRequest = serde_json::from_str(FIG8).unwrap();
    let report = req.job().and_then(|j| j.run()).unwrap();
    let rows: Vec<Vec<f64>> = lines[1..]
        .iter()
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let peak = |col: usize| rows.iter().map(|r| r[col].abs()).fold(0.0, f64::max);
    let a = report
        .actuators
        .as_ref()
        .expect("a feasible hip has actuators");
    assert_eq!(peak(4), a.peak_torque.left_hip);
    assert_eq!(peak(8), a.peak_torque.left_knee);
    assert_eq!(peak(2 + 4 * 5), a.peak_velocity.right_ankle);
}

#[test]
fn the_joint_trajectory_is_a_ros_message() {
    let text = file(Format::JointTrajectory, FIG8, "joint_trajectory.json");
    let msg: Value = serde_json::from_str(&text).unwrap();
    let names: Vec<&str> = msg["joint_names"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert_eq!(names, gaitplan::export::JOINTS);
    let points = msg["points"].as_array().unwrap();
    assert_eq!(points.len(), 181);
    for key in ["positions", "velocities", "accelerations", "effort"] {
        assert_eq!(points[7][key].as_array().unwrap().len(), 6, "{key}");
    }
    // 0.9 s period, 5 ms apart: the last point is at 0.9 s.
    assert_eq!(points[180]["time_from_start"]["sec"], 0);
    assert_eq!(points[180]["time_from_start"]["nanosec"], 900_000_000);
    assert_eq!(points[1]["time_from_start"]["nanosec"], 5_000_000);
}

#[test]
fn the_mjcf_carries_the_masses_and_a_trajectory_with_every_coordinate() {
    let xml = file(Format::Mjcf, FIG8, "gaitplan.xml");
    for needle in [
        r#"mass="36.0" diaginertia="0.69 0.69 0.69""#,
        r#"<joint name="left_knee" type="hinge" axis="0 1 0"/>"#,
        r#"<joint name="root_pitch" type="hinge" axis="0 -1 0"/>"#,
        r#"name="right_toe""#,
        r#"gravity="0 0 -9.81""#,
    ] {
        assert!(xml.contains(needle), "{needle}");
    }
    let traj = file(Format::Mjcf, FIG8, "gaitplan_trajectory.csv");
    let header = traj.lines().next().unwrap();
    assert_eq!(header.split(',').count(), 1 + 27 + 6 + 1);
    assert!(header.ends_with(",zmp_x"));
}

#[test]
fn a_walk_exports_from_rest_to_rest() {
    let body = r#"{"preset": "paper-fig8", "hip": {"x_sd": 0.17, "x_ed": 0.325}, "steps": 2}"#;
    let m = motion(Op::Evaluate, body.as_bytes()).unwrap();
    // t_e = (N + 3) T_c + T_d = 4.68 s at 5 ms.
    assert_eq!(m.samples.len(), 937);
    let (first, last) = (m.samples[0], m.samples[936]);
    assert_eq!(last.body.time, 4.68);
    for s in [first, last] {
        assert!(s.body.hip.x.d.abs() < 1e-12);
        for j in s.joints() {
            assert!(j[1].abs() < 1e-12, "at rest: {j:?}");
        }
    }
}

#[test]
fn plans_and_optimisations_export_their_best_hip() {
    let plan = r#"{"preset": "paper-fig8", "search": {"resolution": 0.01}}"#;
    let m = motion(Op::Plan, plan.as_bytes()).unwrap();
    let best: gaitplan::plan::search::Plan = gaitplan::api::plan_json(plan.as_bytes()).unwrap();
    assert_eq!(m.samples[0].body.hip.x.v, best.hip.x_sd);
    let opt = r#"{"preset": "paper-fig8", "max_iterations": 3}"#;
    let m = motion(Op::Optimise, opt.as_bytes()).unwrap();
    let best = gaitplan::api::optimise_json(opt.as_bytes()).unwrap();
    assert!((m.samples[0].body.hip.x.v - best.hip.x_sd).abs() < 1e-12);
}

#[test]
fn bad_input_names_its_field() {
    let e = Format::parse("sdf", "format").unwrap_err();
    assert_eq!(field_of(e), "format");
    let e = Op::parse("search", "op").unwrap_err();
    assert_eq!(field_of(e), "op");
    let e = export_json(Op::Evaluate, Format::Csv, br#"{"preset": "paper-fig8"}"#).unwrap_err();
    assert_eq!(field_of(e), "hip");
    let e = export_json(
        Op::Evaluate,
        Format::Csv,
        br#"{"hip": {"x_sd": 0.1, "x_ed": 0.3}, "steps": 0}"#,
    )
    .unwrap_err();
    assert_eq!(field_of(e), "steps");
}

#[test]
fn the_cli_writes_the_files_and_reads_a_urdf_robot() {
    let dir = std::env::temp_dir().join(format!("gaitplan-export-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let mut robot = gaitplan::model::Robot::default();
    robot.thigh.length = 0.43;
    robot.foot.toe_length = 0.15;
    let urdf = dir.join("in.urdf");
    std::fs::write(&urdf, gaitplan::export::urdf::document(&robot)).unwrap();
    let req = dir.join("req.json");
    std::fs::write(&req, FIG8).unwrap();
    let run = |format: &str, out: &str| {
        std::process::Command::new(env!("CARGO_BIN_EXE_gaitplan"))
            .args(["export", "--format", format, "--input"])
            .arg(&req)
            .arg("--robot-urdf")
            .arg(&urdf)
            .arg("--output")
            .arg(dir.join(out))
            .output()
            .unwrap()
    };
    let ok = run("urdf", "out");
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    // The robot read from the URDF is written back as the same robot (to
    // rounding: lengths are differences of joint positions).
    let back = std::fs::read_to_string(dir.join("out/gaitplan.urdf")).unwrap();
    let back = gaitplan::model::urdf::robot(&gaitplan::model::urdf::UrdfInput {
        document: back,
        joints: None,
    })
    .unwrap();
    assert!((back.thigh.length - 0.43).abs() < 1e-12);
    assert!((back.foot.toe_length - 0.15).abs() < 1e-12);
    assert!((back.shin.length - robot.shin.length).abs() < 1e-12);
    let bad = run("sdf", "bad");
    assert_eq!(bad.status.code(), Some(2));
    let body: Value = serde_json::from_slice(&bad.stdout).unwrap();
    assert_eq!(body["error"]["field"], "format");
    assert!(!dir.join("bad").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}
