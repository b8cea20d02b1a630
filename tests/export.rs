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
    assert!(e.to_string().contains("\"mcap\""), "{e}");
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
    // A binary file is written as its bytes, not its base64.
    let ok = run("mcap", "out");
    assert!(ok.status.success());
    let written = std::fs::read(dir.join("out/gaitplan.mcap")).unwrap();
    assert_eq!(written[..8], *b"\x89MCAP0\r\n");
    let body = gaitplan::cli::export::with_urdf(
        FIG8.as_bytes().to_vec(),
        std::fs::read_to_string(&urdf).unwrap(),
    );
    let want = export_json(Op::Evaluate, Format::Mcap, &body).unwrap();
    assert!(written == want.files[0].bytes());
    let bad = run("sdf", "bad");
    assert_eq!(bad.status.code(), Some(2));
    let body: Value = serde_json::from_slice(&bad.stdout).unwrap();
    assert_eq!(body["error"]["field"], "format");
    assert!(!dir.join("bad").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `--robot-urdf FILE` on evaluate, plan and optimise gives the answer of
/// the same request with the document in `robot.urdf`; a URDF that does not
/// fit is the 422 naming its element.
#[test]
fn evaluate_plan_and_optimise_read_a_urdf_robot_from_the_cli() {
    let dir = std::env::temp_dir().join(format!("gaitplan-urdf-cli-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let mut robot = gaitplan::model::Robot::default();
    robot.thigh.length = 0.43;
    let document = gaitplan::export::urdf::document(&robot);
    let urdf = dir.join("in.urdf");
    std::fs::write(&urdf, &document).unwrap();
    let cli = |args: &[&str], req: &str, file: &std::path::Path| {
        let path = dir.join("req.json");
        std::fs::write(&path, req).unwrap();
        let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_gaitplan"));
        c.args(args);
        if !req.is_empty() {
            c.arg("--input").arg(&path);
        }
        let out = c.arg("--robot-urdf").arg(file).output().unwrap();
        (
            out.status.code(),
            serde_json::from_slice::<Value>(&out.stdout).unwrap(),
        )
    };
    let with_doc = |req: &str| {
        let mut v: Value = serde_json::from_str(req).unwrap();
        v["robot"] = serde_json::json!({"urdf": {"document": document}});
        v.to_string()
    };
    let evaluate = r#"{"preset": "paper-fig8", "hip": {"x_sd": 0.17, "x_ed": 0.32}}"#;
    let plan = r#"{"preset": "paper-fig8", "search": {"resolution": 0.05}}"#;
    let optimise = r#"{"preset": "paper-fig8", "max_iterations": 3}"#;
    let want = |cmd: &str, req: &str| {
        let body = with_doc(req);
        match cmd {
            "evaluate" => serde_json::to_value(
                gaitplan::api::decode_json::<gaitplan::api::EvaluateRequest>(body.as_bytes())
                    .unwrap()
                    .job()
                    .unwrap()
                    .run()
                    .unwrap(),
            ),
            "plan" => serde_json::to_value(
                gaitplan::api::decode_json::<gaitplan::api::PlanRequest>(body.as_bytes())
                    .unwrap()
                    .job()
                    .unwrap()
                    .run()
                    .unwrap(),
            ),
            _ => serde_json::to_value(
                gaitplan::api::decode_json::<gaitplan::api::OptimiseRequest>(body.as_bytes())
                    .unwrap()
                    .call_job()
                    .unwrap()
                    .run()
                    .unwrap(),
            ),
        }
        .unwrap()
    };
    for (cmd, req) in [
        ("evaluate", evaluate),
        ("plan", plan),
        ("optimise", optimise),
    ] {
        let (code, got) = cli(&[cmd], req, &urdf);
        assert_eq!(code, Some(0), "{cmd}: {got}");
        assert_eq!(got, want(cmd, req), "{cmd}");
    }
    // plan --preset with a URDF robot.
    let (code, got) = cli(&["plan", "--preset", "paper-fig8"], "", &urdf);
    assert_eq!(code, Some(0), "{got}");
    assert_eq!(
        got["hip"],
        want("plan", r#"{"preset": "paper-fig8"}"#)["hip"]
    );
    // The thigh of the file, not the default one, is planned with.
    let default = serde_json::to_value(
        gaitplan::api::decode_json::<gaitplan::api::EvaluateRequest>(evaluate.as_bytes())
            .unwrap()
            .job()
            .unwrap()
            .run()
            .unwrap(),
    )
    .unwrap();
    assert_ne!(want("evaluate", evaluate)["margin"], default["margin"]);
    // A file that cannot be read: exit 1.
    let missing = std::process::Command::new(env!("CARGO_BIN_EXE_gaitplan"))
        .args(["plan", "--preset", "paper-fig8", "--robot-urdf"])
        .arg(dir.join("missing.urdf"))
        .output()
        .unwrap();
    assert_eq!(missing.status.code(), Some(1));
    // A URDF that does not fit: 422 naming the element.
    let bad = dir.join("bad.urdf");
    std::fs::write(&bad, document.replace("left_knee", "left_kneecap")).unwrap();
    let (code, body) = cli(&["evaluate"], evaluate, &bad);
    assert_eq!(code, Some(2));
    assert_eq!(body["error"]["code"], "invalid_field");
    assert!(
        body["error"]["field"]
            .as_str()
            .unwrap()
            .starts_with("robot.urdf"),
        "{body}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The MJCF stands on the request's ground: the floor tilted by the slope's
/// angle, or one box per tread with its top at the tread's height and its
/// ends at the risers.
#[test]
fn the_mjcf_stands_on_the_terrain() {
    let files = |body: &str| export_json(Op::Evaluate, Format::Mjcf, body.as_bytes()).unwrap();
    let xml = |e: gaitplan::export::Export| e.files[0].content.clone();
    let level = xml(files(FIG8));
    assert!(level.contains(r#"<geom name="floor" type="plane" size="0 0 0.05" contype"#));
    let slope = xml(files(
        r#"{"preset": "paper-fig8", "terrain": {"kind": "slope", "angle": 0.1},
            "hip": {"x_sd": 0.17, "x_ed": 0.325}}"#,
    ));
    assert!(slope.contains(r#"euler="0 -0.1 0""#), "{slope}");
    let stairs = xml(files(
        r#"{"preset": "paper-fig8", "terrain": {"kind": "stairs", "rise": 0.1},
            "gait": {"hip_height": 0.6}, "steps": 1, "hip": {"x_sd": 0.17, "x_ed": 0.3}}"#,
    ));
    assert!(!stairs.contains("floor"));
    let doc = roxmltree::Document::parse(&stairs).unwrap();
    let treads: Vec<_> = doc
        .descendants()
        .filter(|n| n.attribute("name").is_some_and(|n| n.starts_with("tread_")))
        .collect();
    // Footholds 0 ..= N + 2 and two more on either side.
    assert_eq!(treads.len(), 3 + 1 + 4);
    for t in treads {
        let j: f64 = t.attribute("name").unwrap()[6..].parse().unwrap();
        let v = |a: &str| -> Vec<f64> {
            t.attribute(a)
                .unwrap()
                .split(' ')
                .map(|x| x.parse().unwrap())
                .collect()
        };
        let (pos, size) = (v("pos"), v("size"));
        assert!(
            (pos[2] + size[2] - 0.1 * j).abs() < 1e-12,
            "top of tread {j}"
        );
        let riser = 0.5 * j + 0.265;
        assert!(
            (pos[0] + size[0] - riser).abs() < 1e-12,
            "riser after tread {j}"
        );
        assert!(
            (pos[0] - size[0] - (riser - 0.5)).abs() < 1e-12,
            "riser before {j}"
        );
    }
}
