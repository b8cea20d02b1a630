//! Exports with the lateral plane (docs/simulation.md, docs/model.md §11):
//! the twelve joints with the 3-D torques in every format, and MJCF and
//! URDF chains whose forward kinematics at the exported joint angles are
//! gaitplan's own link frames.

use gaitplan::export::{efforts_3d, export_json, motion, Format, Motion, Op, JOINTS_3D};
use gaitplan::motion::spatial::Frame;
use gaitplan::plan::Job;
use serde_json::Value;
use std::collections::HashMap;

type V = [f64; 3];
type M = [[f64; 3]; 3];

const FIG8: &str = r#"{"preset": "paper-fig8",
    "lateral": {"hip_width": 0.18, "foot_width": 0.12, "step_width": 0.24},
    "robot": {"thigh": {"inertia_roll": 0.2, "inertia_yaw": 0.02}, "foot": {"inertia_yaw": 0.015}},
    "hip": {"x_sd": 0.17, "x_ed": 0.325, "y_s": -0.04, "y_e": 0.05}}"#;

fn file(format: Format, body: &str, name: &str) -> String {
    let out = export_json(Op::Evaluate, format, body.as_bytes()).unwrap();
    out.files
        .into_iter()
        .find(|f| f.name == name)
        .unwrap_or_else(|| panic!("{name} is exported"))
        .content
}

fn table(csv: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut lines = csv.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

fn mul(a: &M, b: &M) -> M {
    [0, 1, 2].map(|i| [0, 1, 2].map(|j| (0..3).map(|k| a[i][k] * b[k][j]).sum()))
}

fn apply(a: &M, v: V) -> V {
    [0, 1, 2].map(|i| (0..3).map(|k| a[i][k] * v[k]).sum())
}

/// Rotation by `q` about the unit `axis` (Rodrigues).
fn rot(axis: V, q: f64) -> M {
    let (s, c) = q.sin_cos();
    let [x, y, z] = axis;
    let t = 1.0 - c;
    [
        [c + x * x * t, x * y * t - z * s, x * z * t + y * s],
        [y * x * t + z * s, c + y * y * t, y * z * t - x * s],
        [z * x * t - y * s, z * y * t + x * s, c + z * z * t],
    ]
}

fn vec3(s: &str) -> V {
    let v: Vec<f64> = s.split(' ').map(|x| x.parse().unwrap()).collect();
    [v[0], v[1], v[2]]
}

#[derive(Debug, Clone, Copy)]
struct Pose {
    r: M,
    p: V,
}

const IDENTITY: M = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// MuJoCo's kinematics of the MJCF tree at `qpos` (by joint name): each
/// body at its `pos` in the parent's frame, then its joints in order (a
/// slide moves along its axis, a hinge turns about it, both in the current
/// frame). Returns every body's pose and its inertial's world position.
fn mjcf_poses(xml: &str, qpos: &HashMap<String, f64>) -> HashMap<String, (Pose, V)> {
    fn walk(
        node: roxmltree::Node,
        parent: Pose,
        qpos: &HashMap<String, f64>,
        out: &mut HashMap<String, (Pose, V)>,
    ) {
        let pos = node.attribute("pos").map_or([0.0; 3], vec3);
        let at = parent.p;
        let d = apply(&parent.r, pos);
        let mut pose = Pose {
            r: parent.r,
            p: [at[0] + d[0], at[1] + d[1], at[2] + d[2]],
        };
        let mut com = [0.0; 3];
        for child in node.children().filter(|n| n.is_element()) {
            match child.tag_name().name() {
                "joint" => {
                    let q = qpos[child.attribute("name").unwrap()];
                    let axis = vec3(child.attribute("axis").unwrap());
                    if child.attribute("type") == Some("slide") {
                        let d = apply(&pose.r, axis);
                        pose.p = [0, 1, 2].map(|k| pose.p[k] + d[k] * q);
                    } else {
                        pose.r = mul(&pose.r, &rot(axis, q));
                    }
                }
                "inertial" => com = vec3(child.attribute("pos").unwrap()),
                _ => {}
            }
        }
        let c = apply(&pose.r, com);
        out.insert(
            node.attribute("name").unwrap().to_string(),
            (pose, [0, 1, 2].map(|k| pose.p[k] + c[k])),
        );
        for child in node.children().filter(|n| n.has_tag_name("body")) {
            walk(child, pose, qpos, out);
        }
    }
    let doc = roxmltree::Document::parse(xml).unwrap();
    let world = doc
        .descendants()
        .find(|n| n.has_tag_name("worldbody"))
        .unwrap();
    let mut out = HashMap::new();
    for body in world.children().filter(|n| n.has_tag_name("body")) {
        let origin = Pose {
            r: IDENTITY,
            p: [0.0; 3],
        };
        walk(body, origin, qpos, &mut out);
    }
    out
}

/// The URDF tree at the joint angles `q` from the base pose `base`: each
/// child link at its joint's origin in the parent's frame, turned about the
/// joint's axis.
fn urdf_poses(xml: &str, base: Pose, q: &HashMap<String, f64>) -> HashMap<String, (Pose, V)> {
    let doc = roxmltree::Document::parse(xml).unwrap();
    let mut com: HashMap<String, V> = HashMap::new();
    for link in doc.descendants().filter(|n| n.has_tag_name("link")) {
        let at = link
            .descendants()
            .find(|n| n.has_tag_name("inertial"))
            .and_then(|i| i.children().find(|n| n.has_tag_name("origin")))
            .map_or([0.0; 3], |o| vec3(o.attribute("xyz").unwrap()));
        com.insert(link.attribute("name").unwrap().into(), at);
    }
    let joints: Vec<_> = doc
        .descendants()
        .filter(|n| n.has_tag_name("joint"))
        .collect();
    let mut poses = HashMap::from([("trunk".to_string(), base)]);
    while poses.len() < joints.len() + 1 {
        let before = poses.len();
        for j in &joints {
            let get = |tag: &str| {
                j.children()
                    .find(|n| n.has_tag_name(tag))
                    .unwrap()
                    .attribute(if tag == "axis" { "xyz" } else { "link" })
                    .unwrap()
                    .to_string()
            };
            let (parent, child) = (get("parent"), get("child"));
            let Some(p) = poses.get(&parent).copied() else {
                continue;
            };
            let origin = j.children().find(|n| n.has_tag_name("origin")).unwrap();
            assert_eq!(origin.attribute("rpy"), Some("0 0 0"));
            let d = apply(&p.r, vec3(origin.attribute("xyz").unwrap()));
            let r = mul(
                &p.r,
                &rot(vec3(&get("axis")), q[j.attribute("name").unwrap()]),
            );
            poses.insert(
                child,
                Pose {
                    r,
                    p: [0, 1, 2].map(|k| p.p[k] + d[k]),
                },
            );
        }
        assert!(poses.len() > before, "the URDF tree is connected");
    }
    poses
        .into_iter()
        .map(|(name, pose)| {
            let c = apply(&pose.r, com[&name]);
            let at = [0, 1, 2].map(|k| pose.p[k] + c[k]);
            (name, (pose, at))
        })
        .collect()
}

fn close_m(a: &M, b: &M, what: &str) {
    for i in 0..3 {
        for j in 0..3 {
            assert!((a[i][j] - b[i][j]).abs() < 1e-12, "{what}: {a:?} vs {b:?}");
        }
    }
}

fn close_v(a: V, b: V, what: &str) {
    for k in 0..3 {
        assert!((a[k] - b[k]).abs() < 1e-12, "{what}: {a:?} vs {b:?}");
    }
}

/// gaitplan's own frames, origins and centres of mass at every sample,
/// against `poses` of the exported chain at the exported angles.
fn same_frames(
    m: &Motion,
    poses_at: impl Fn(usize) -> HashMap<String, (Pose, V)>,
    links: [&str; 3],
) {
    let spatial = m.spatial.as_ref().unwrap();
    let (model, lateral) = (&m.model, &spatial.lateral);
    for (i, s) in spatial.samples.iter().enumerate() {
        let poses = poses_at(i);
        let b = &s.body;
        let centres = b.links(model, lateral);
        let (trunk, trunk_com) = poses["trunk"];
        close_m(&trunk.r, &b.trunk.matrix(), "trunk");
        close_v(trunk.p, b.hip.value(), "hip point");
        close_v(trunk_com, centres[0].com.value(), "trunk com");
        for (k, side) in ["left", "right"].into_iter().enumerate() {
            let leg = &b.legs[k];
            let name = |l: &str| format!("{side}_{l}");
            let frames: [(&str, Frame, V); 3] = [
                (links[0], leg.thigh, leg.hip.value()),
                (links[1], leg.shin, leg.knee.value()),
                (links[2], b.foot_frame(k), leg.ankle.value()),
            ];
            for (j, (link, frame, origin)) in frames.into_iter().enumerate() {
                let (pose, com) = poses[&name(link)];
                let what = format!("{} {}", s.body.time, name(link));
                close_m(&pose.r, &frame.matrix(), &what);
                close_v(pose.p, origin, &what);
                close_v(com, centres[1 + 3 * k + j].com.value(), &what);
            }
            // The feet stand where the margin puts them.
            assert!((leg.ankle.value()[1] - b.foot_y[k]).abs() < 1e-15);
        }
    }
}

#[test]
fn the_mjcf_chain_at_the_exported_angles_is_gaitplan_s_link_frames() {
    let m = motion(Op::Evaluate, FIG8.as_bytes()).unwrap();
    let xml = file(Format::Mjcf, FIG8, "gaitplan.xml");
    let (header, rows) = table(&file(Format::Mjcf, FIG8, "gaitplan_trajectory.csv"));
    assert_eq!(rows.len(), 181);
    let qpos_at = |i: usize| -> HashMap<String, f64> {
        header
            .iter()
            .zip(&rows[i])
            .filter_map(|(h, v)| h.strip_prefix("qpos_").map(|n| (n.to_string(), *v)))
            .collect()
    };
    // Every joint of the model has its column, in qpos order.
    let doc = roxmltree::Document::parse(&xml).unwrap();
    let joints: Vec<&str> = doc
        .descendants()
        .filter(|n| n.has_tag_name("joint"))
        .map(|n| n.attribute("name").unwrap())
        .collect();
    let columns: Vec<&str> = header
        .iter()
        .filter_map(|h| h.strip_prefix("qpos_"))
        .collect();
    assert_eq!(joints, columns);
    assert_eq!(joints.len(), 18);
    same_frames(
        &m,
        |i| mjcf_poses(&xml, &qpos_at(i)),
        ["thigh", "shin", "foot"],
    );
    // The hip joints at ±w_h/2, the soles w_f wide, 3-D inertias exact.
    for needle in [
        r#"<body name="left_thigh" pos="0 0.09 0">"#,
        r#"<joint name="left_hip_roll" type="hinge" axis="1 0 0"/>"#,
        r#"<joint name="right_ankle_roll" type="hinge" axis="1 0 0"/>"#,
        r#"<joint name="root_y" type="slide" axis="0 1 0"/>"#,
        r#"autolimits="true" boundinertia="1e-12"/>"#,
        r#"diaginertia="0.2 0.16 0.02""#,
        r#"diaginertia="0.69 0.69 0.69""#,
        r#"diaginertia="0.01 0.01 0.015""#,
        r#"name="left_toe_outer" class="contact" pos="0.13 0.06"#,
        r#"<motor name="right_ankle_roll" joint="right_ankle_roll"/>"#,
    ] {
        assert!(xml.contains(needle), "{needle}\n{xml}");
    }
    // The motors' torques, the ZMP and the contacts per sample.
    for name in [
        "ctrl_left_hip_roll",
        "zmp_x",
        "zmp_y",
        "right_force_z",
        "left_yaw_moment",
    ] {
        assert!(header.iter().any(|h| h == name), "{name}");
    }
    let spatial = m.spatial.as_ref().unwrap();
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    for (row, s) in rows.iter().zip(&spatial.samples) {
        assert_eq!(row[col("zmp_y")], s.zmp[1]);
        assert_eq!(row[col("ctrl_right_ankle_roll")], s.torques[1].ankle_roll);
        assert_eq!(row[col("qvel_left_hip_yaw")], s.joints[0].hip_yaw.d);
        assert_eq!(row[col("qacc_root_y")], s.body.hip.y.dd);
    }
}

#[test]
fn the_urdf_chain_at_the_exported_angles_is_gaitplan_s_link_frames() {
    let m = motion(Op::Evaluate, FIG8.as_bytes()).unwrap();
    let urdf = file(Format::Urdf, FIG8, "gaitplan.urdf");
    let (header, rows) = table(&file(Format::Csv, FIG8, "joints.csv"));
    let spatial = m.spatial.as_ref().unwrap();
    let at = |i: usize| {
        let q: HashMap<String, f64> = JOINTS_3D
            .iter()
            .map(|j| {
                let c = header
                    .iter()
                    .position(|h| *h == format!("{j}_angle"))
                    .unwrap();
                (j.to_string(), rows[i][c])
            })
            .collect();
        let b = &spatial.samples[i].body;
        let base = Pose {
            r: b.trunk.matrix(),
            p: b.hip.value(),
        };
        urdf_poses(&urdf, base, &q)
    };
    same_frames(&m, at, ["thigh", "shin", "foot"]);
    // The import reads planar robots: the 3-D document is refused by name,
    // not misread.
    let back = gaitplan::model::urdf::robot(&gaitplan::model::urdf::UrdfInput {
        document: urdf.clone(),
        joints: None,
    });
    let e = back.expect_err("a 6-DoF leg is not the planar model");
    assert!(
        e.field_name().is_some_and(|f| f.starts_with("robot.urdf")),
        "{e}"
    );
    assert!(urdf.contains(r#"<inertia ixx="0.2" ixy="0" ixz="0" iyy="0.16" iyz="0" izz="0.02"/>"#));
    assert!(
        urdf.contains(r#"<geometry><box size="0.23 0.12 0.1"/></geometry>"#),
        "{urdf}"
    );
}

#[test]
fn the_csv_and_the_joint_trajectory_carry_twelve_joints_and_the_3d_torques() {
    let csv = file(Format::Csv, FIG8, "joints.csv");
    let (header, rows) = table(&csv);
    assert_eq!(header.len(), 1 + 12 * 4);
    assert_eq!(header[1], "left_hip_yaw_angle");
    assert_eq!(header[48], "right_ankle_roll_torque");
    assert_eq!(rows.len(), 181);
    let req: gaitplan::api::EvaluateRequest = serde_json::from_str(FIG8).unwrap();
    let report = gaitplan::plan::Job::run(&req.job().unwrap()).unwrap();
    let a = report.actuators.unwrap();
    let peak = |name: &str| {
        let c = header.iter().position(|h| h == name).unwrap();
        rows.iter().map(|r| r[c].abs()).fold(0.0, f64::max)
    };
    assert_eq!(
        peak("left_hip_roll_torque"),
        a.peak_torque.left_hip_roll.unwrap()
    );
    assert_eq!(
        peak("right_ankle_roll_torque"),
        a.peak_torque.right_ankle_roll.unwrap()
    );
    assert_eq!(peak("right_knee_torque"), a.peak_torque.right_knee);
    assert_eq!(
        peak("left_hip_yaw_velocity"),
        a.peak_velocity.left_hip_yaw.unwrap()
    );

    let msg: Value = serde_json::from_str(&file(
        Format::JointTrajectory,
        FIG8,
        "joint_trajectory.json",
    ))
    .unwrap();
    let names: Vec<&str> = msg["joint_names"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert_eq!(names, JOINTS_3D);
    let points = msg["points"].as_array().unwrap();
    assert_eq!(points.len(), 181);
    for key in ["positions", "velocities", "accelerations", "effort"] {
        assert_eq!(points[40][key].as_array().unwrap().len(), 12, "{key}");
    }
    let c = header
        .iter()
        .position(|h| h == "right_hip_roll_torque")
        .unwrap();
    assert_eq!(points[40]["effort"][8].as_f64().unwrap(), rows[40][c + 4]);
    assert_eq!(points[40]["effort"][7].as_f64().unwrap(), rows[40][c]);
}

/// A 3-D optimise exports its optimum: the hip and sway through the
/// optimised x and y knots, whose twelve joints' peak torques are the
/// answer's, and with `steps` the 3-D walk around them, as the answer's
/// walk reports it.
#[test]
fn a_lateral_optimise_exports_its_optimum() {
    let body = r#"{"preset": "paper-fig8", "lateral": {}}"#;
    let m = motion(Op::Optimise, body.as_bytes()).unwrap();
    let answer = gaitplan::api::decode_json::<gaitplan::api::OptimiseRequest>(body.as_bytes())
        .unwrap()
        .call_job()
        .unwrap()
        .run()
        .unwrap();
    let v = serde_json::to_value(&answer).unwrap();
    let s = &m.spatial.as_ref().unwrap().samples;
    assert_eq!(s.len(), m.model.samples + 1);
    let knots = v["hip"]["knots"].as_array().unwrap();
    assert!((s[0].body.hip.x.v - knots[0]["x"].as_f64().unwrap()).abs() < 1e-15);
    let y = v["hip"]["y_knots"].as_array().unwrap();
    // The even step's y_h at its first knot (t = 0).
    assert_eq!(y[0]["t"].as_f64().unwrap(), 0.0);
    assert!((s[0].body.hip.y.v - y[0]["y"].as_f64().unwrap()).abs() < 1e-15);
    for (k, joint) in JOINTS_3D.iter().enumerate() {
        let peak = s.iter().map(|x| efforts_3d(x)[k].abs()).fold(0.0, f64::max);
        assert_eq!(
            peak,
            v["actuators"]["peak_torque"][joint].as_f64().unwrap(),
            "{joint}"
        );
    }
    let walk = r#"{"preset": "paper-fig8", "lateral": {}, "steps": 2}"#;
    let w = motion(Op::Optimise, walk.as_bytes()).unwrap();
    let ws = &w.spatial.as_ref().unwrap().samples;
    let answer = gaitplan::api::decode_json::<gaitplan::api::OptimiseRequest>(walk.as_bytes())
        .unwrap()
        .call_job()
        .unwrap()
        .run()
        .unwrap();
    let report = serde_json::to_value(&answer).unwrap();
    assert_eq!(ws[0].body.time, 0.0);
    assert_eq!(
        ws.last().unwrap().body.time,
        report["walk"]["duration"].as_f64().unwrap()
    );
    for (k, joint) in JOINTS_3D.iter().enumerate() {
        let peak = ws
            .iter()
            .map(|x| efforts_3d(x)[k].abs())
            .fold(0.0, f64::max);
        assert_eq!(
            peak,
            report["walk"]["actuators"]["peak_torque"][joint]
                .as_f64()
                .unwrap(),
            "walk {joint}"
        );
    }
    // Every export format writes it.
    for format in [
        Format::Csv,
        Format::Mjcf,
        Format::Urdf,
        Format::JointTrajectory,
    ] {
        assert!(!export_json(Op::Optimise, format, walk.as_bytes())
            .unwrap()
            .files
            .is_empty());
    }
}

#[test]
fn a_lateral_plan_exports_its_best_point() {
    let plan = r#"{"preset": "paper-fig8", "lateral": {}, "search": {"resolution": 0.02}}"#;
    let m = motion(Op::Plan, plan.as_bytes()).unwrap();
    let best = gaitplan::api::plan_answer_json(plan.as_bytes()).unwrap();
    let v = serde_json::to_value(&best).unwrap();
    let s = &m.spatial.as_ref().unwrap().samples;
    assert_eq!(s[0].body.hip.x.v, v["hip"]["x_sd"].as_f64().unwrap());
    // y_h(0) = −y_s: the right foot is the stance foot of the even step.
    assert!((s[0].body.hip.y.v + v["hip"]["y_s"].as_f64().unwrap()).abs() < 1e-15);
    let peak = s
        .iter()
        .map(|x| x.torques[0].hip_roll.abs())
        .fold(0.0, f64::max);
    assert_eq!(
        peak,
        v["actuators"]["peak_torque"]["left_hip_roll"]
            .as_f64()
            .unwrap()
    );
    // With steps, the walk at the best point: walk step 2 starts where
    // the period's step 1 does, with y_h = −y_s again.
    let walk = r#"{"preset": "paper-fig8", "lateral": {}, "search": {"resolution": 0.02},
        "steps": 2}"#;
    let w = motion(Op::Plan, walk.as_bytes()).unwrap();
    let ws = &w.spatial.as_ref().unwrap().samples;
    let (n, d) = (w.model.samples, w.model.gait.step_length);
    let at = &ws[2 * n].body.hip;
    assert!((at.x.v - v["hip"]["x_sd"].as_f64().unwrap() - d).abs() < 1e-12);
    assert!((at.y.v + v["hip"]["y_s"].as_f64().unwrap()).abs() < 1e-12);

    let field = |op: Op, body: &str| {
        export_json(op, Format::Csv, body.as_bytes())
            .unwrap_err()
            .field_name()
            .unwrap_or("")
            .to_string()
    };
    let wide = r#"{"preset": "paper-fig8", "lateral": {"step_width": 0.01},
        "hip": {"x_sd": 0.17, "x_ed": 0.325}}"#;
    assert_eq!(field(Op::Evaluate, wide), "lateral.step_width");
    let steps = r#"{"preset": "paper-fig8", "lateral": {}, "steps": 0,
        "hip": {"x_sd": 0.17, "x_ed": 0.325}}"#;
    assert_eq!(field(Op::Evaluate, steps), "steps");
}

/// [`FIG8`] as a walk of `steps` steady steps.
fn walk_of(steps: usize) -> String {
    FIG8.replacen('{', &format!(r#"{{"steps": {steps}, "#), 1)
}

/// A coordinate or joint of step `i + 2` of the walk from the period's:
/// on odd steps mirrored in `y` with the legs' roles swapped (yaw and roll
/// turn about `z` and `x`, so they change sign; `root_y` too).
fn mirrored(name: &str, odd: bool) -> (String, f64) {
    if !odd {
        return (name.to_string(), 1.0);
    }
    let swapped = if name.contains("left_") {
        name.replacen("left_", "right_", 1)
    } else {
        name.replacen("right_", "left_", 1)
    };
    let lateral = ["yaw", "roll"].iter().any(|a| name.contains(a))
        || name.ends_with("root_y")
        || name == "zmp_y";
    (swapped, if lateral { -1.0 } else { 1.0 })
}

#[test]
fn a_3d_walk_exports_from_rest_to_rest_in_every_format() {
    let steps = 2;
    let body = walk_of(steps);
    let m = motion(Op::Evaluate, body.as_bytes()).unwrap();
    assert_eq!(m.steps, Some(steps));
    let (tc, td) = (m.model.gait.step_period, m.model.gait.double_support);
    let n = m.model.samples;
    let te = (steps as f64 + 3.0) * tc + td;
    // Every dt from 0, and t_e itself: 937 samples for fig8's 4.68 s.
    let dt = tc / n as f64;
    let on_grid = (te / dt - (te / dt).round()).abs() < 1e-6;
    let count = (te / dt + 1e-6).floor() as usize + 1 + usize::from(!on_grid);
    assert_eq!(count, 937);

    // MJCF: the steady export's model (a level floor whatever the walk's
    // length), and a trajectory row per sample.
    let xml = file(Format::Mjcf, &body, "gaitplan.xml");
    roxmltree::Document::parse(&xml).unwrap();
    assert_eq!(xml, file(Format::Mjcf, FIG8, "gaitplan.xml"));
    let (header, rows) = table(&file(Format::Mjcf, &body, "gaitplan_trajectory.csv"));
    let (steady_header, steady) = table(&file(Format::Mjcf, FIG8, "gaitplan_trajectory.csv"));
    assert_eq!(header, steady_header);
    assert_eq!(rows.len(), count);
    assert_eq!(rows[0][0], 0.0);
    assert!((rows[count - 1][0] - te).abs() < 1e-12);
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    // At rest at both ends, above the middle of the feet.
    for row in [&rows[0], &rows[count - 1]] {
        assert!(row[col("qvel_root_x")].abs() < 1e-12);
        assert!(row[col("qpos_root_y")].abs() < 1e-15);
        assert!(row[col("qvel_root_y")].abs() < 1e-12);
    }
    // The steady steps are the steady export, moved on by (i + 1)·D_s and
    // mirrored on odd steps.
    let d = m.model.gait.step_length;
    for i in 0..steps {
        for s in 0..n {
            let (w, c) = (&rows[(i + 2) * n + s], &steady[s]);
            assert!((w[0] - c[0] - (i as f64 + 2.0) * tc).abs() < 1e-9);
            for name in header.iter().filter(|h| {
                ["qpos_", "qvel_", "qacc_", "ctrl_"]
                    .iter()
                    .any(|p| h.starts_with(p))
                    || *h == "zmp_y"
            }) {
                let (from, sign) = mirrored(name, i % 2 == 1);
                let shift = if name == "qpos_root_x" {
                    (i as f64 + 1.0) * d
                } else {
                    0.0
                };
                let (got, want) = (w[col(name)], sign * c[col(&from)] + shift);
                assert!(
                    (got - want).abs() < 1e-9,
                    "step {} sample {s} {name}: {got} vs {want}",
                    i + 2
                );
            }
        }
    }
    // The ZMP and the torques are the walk's own 3-D evaluation's, at the
    // same samples.
    let report = gaitplan::api::evaluate_json(
        body.replacen('{', r#"{"output": {"series": true}, "#, 1)
            .as_bytes(),
    )
    .unwrap();
    let v = serde_json::to_value(&report).unwrap();
    let series = &v["walk"]["series"];
    let torque = &v["walk"]["actuators"]["series"]["torque"];
    assert_eq!(series["t"].as_array().unwrap().len(), count);
    for (k, row) in rows.iter().enumerate() {
        for (a, b) in [("zmp_x", &series["zmp_x"]), ("zmp_y", &series["zmp_y"])] {
            assert!(
                (row[col(a)] - b[k].as_f64().unwrap()).abs() < 1e-12,
                "{a} {k}"
            );
        }
        for j in JOINTS_3D {
            let t = torque[j][k].as_f64().unwrap();
            assert!((row[col(&format!("ctrl_{j}"))] - t).abs() < 1e-9, "{j} {k}");
        }
    }

    // URDF: the robot, as for the steady period.
    let urdf = file(Format::Urdf, &body, "gaitplan.urdf");
    roxmltree::Document::parse(&urdf).unwrap();
    assert_eq!(urdf, file(Format::Urdf, FIG8, "gaitplan.urdf"));

    // CSV and JointTrajectory: twelve joints per sample, peaks the report's.
    let (csv_header, csv) = table(&file(Format::Csv, &body, "joints.csv"));
    assert_eq!(csv_header.len(), 1 + 12 * 4);
    assert_eq!(csv.len(), count);
    let peaks = &v["walk"]["actuators"]["peak_torque"];
    for j in JOINTS_3D {
        let c = csv_header
            .iter()
            .position(|h| *h == format!("{j}_torque"))
            .unwrap();
        let peak = csv.iter().map(|r| r[c].abs()).fold(0.0, f64::max);
        assert!((peak - peaks[j].as_f64().unwrap()).abs() < 1e-9, "{j}");
    }
    let msg: Value = serde_json::from_str(&file(
        Format::JointTrajectory,
        &body,
        "joint_trajectory.json",
    ))
    .unwrap();
    let points = msg["points"].as_array().unwrap();
    assert_eq!(points.len(), count);
    assert_eq!(msg["joint_names"].as_array().unwrap().len(), 12);
    let last = &points[count - 1]["time_from_start"];
    let t = last["sec"].as_f64().unwrap() + 1e-9 * last["nanosec"].as_f64().unwrap();
    assert!((t - te).abs() < 1e-9);
    assert_eq!(
        points[2 * n]["positions"][1].as_f64().unwrap(),
        csv[2 * n][1 + 4]
    );

    // The CLI writes the same files.
    let dir = std::env::temp_dir().join(format!("gaitplan-walk-3d-{}", std::process::id()));
    let input = dir.with_extension("json");
    std::fs::write(&input, &body).unwrap();
    for (format, name) in [("mjcf", "gaitplan_trajectory.csv"), ("csv", "joints.csv")] {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_gaitplan"))
            .args(["export", "--format", format, "--input"])
            .arg(&input)
            .arg("--output")
            .arg(&dir)
            .output()
            .unwrap();
        assert!(out.status.success(), "{format}");
        let written = std::fs::read_to_string(dir.join(name)).unwrap();
        assert_eq!(
            written,
            file(Format::parse(format, "format").unwrap(), &body, name)
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_file(&input);
}

/// On a slope and on stairs (docs/model.md §11, *On slopes and stairs*)
/// the MJCF stands the 3-D robot on the terrain, and every loaded contact
/// of the CSV is on the ground under its foot: on the slope's plane with
/// the free moment about its normal, on its own tread; `zmp_z` is the
/// plane the ZMP is taken on (the rear tread on stairs).
#[test]
fn a_3d_motion_on_a_slope_or_stairs_touches_the_terrain() {
    let slope = r#"{"preset": "paper-fig7", "lateral": {}, "steps": 2,
        "terrain": {"kind": "slope", "angle": 0.1}, "hip": {"x_sd": 0.17, "x_ed": 0.30}}"#;
    let stairs = r#"{"preset": "paper-fig7", "lateral": {}, "steps": 2,
        "gait": {"hip_height": 0.595}, "terrain": {"kind": "stairs", "rise": 0.1},
        "hip": {"x_sd": 0.145, "x_ed": 0.28}}"#;
    for (body, is_slope) in [(slope, true), (stairs, false)] {
        let xml = file(Format::Mjcf, body, "gaitplan.xml");
        if is_slope {
            assert!(xml.contains(r#"name="floor" type="plane" size="0 0 0.05" euler="0 -0.1 0""#));
        } else {
            assert!(xml.contains(r#"name="tread_4""#), "the walk's last tread");
        }
        let (header, rows) = table(&file(Format::Mjcf, body, "gaitplan_trajectory.csv"));
        let col = |name: &str| header.iter().position(|h| h == name).unwrap();
        let (tan, step, rise) = (0.1f64.tan(), 0.5, 0.1);
        let mut loaded = 0;
        for row in &rows {
            let zmp_z = row[col("zmp_z")];
            if is_slope {
                assert_eq!(zmp_z, 0.0);
            } else {
                assert!((zmp_z / rise - (zmp_z / rise).round()).abs() < 1e-12);
            }
            for side in ["left", "right"] {
                let fz = row[col(&format!("{side}_force_z"))];
                if fz == 0.0 {
                    continue;
                }
                loaded += 1;
                let (x, z) = (
                    row[col(&format!("{side}_at_x"))],
                    row[col(&format!("{side}_at_z"))],
                );
                if is_slope {
                    assert!((z - x * tan).abs() < 1e-12, "{side} at ({x}, {z})");
                } else {
                    // Its own tread: a multiple of the rise, under the foot.
                    let tread = (z / rise).round();
                    assert!((z - tread * rise).abs() < 1e-12, "{side} at ({x}, {z})");
                    assert!((x - tread * step).abs() < 0.3, "{side} at ({x}, {z})");
                }
            }
        }
        assert!(loaded > rows.len());
    }
}
