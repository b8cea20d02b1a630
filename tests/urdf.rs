//! URDF import (`robot.urdf`): the exported URDF reads back as the same
//! model, and a URDF the planar model cannot represent is refused naming
//! its element.

use gaitplan::export::urdf::document;
use gaitplan::model::urdf::{robot, JointMap, UrdfInput};
use gaitplan::model::Robot;

fn input(doc: String) -> UrdfInput {
    UrdfInput {
        document: doc,
        joints: None,
    }
}

fn assert_same(a: &Robot, b: &Robot) {
    let pairs = [
        (a.trunk.length, b.trunk.length),
        (a.trunk.mass, b.trunk.mass),
        (a.trunk.inertia, b.trunk.inertia),
        (a.trunk.com_ratio, b.trunk.com_ratio),
        (a.thigh.length, b.thigh.length),
        (a.thigh.mass, b.thigh.mass),
        (a.thigh.inertia, b.thigh.inertia),
        (a.thigh.com_ratio, b.thigh.com_ratio),
        (a.shin.length, b.shin.length),
        (a.shin.com_ratio, b.shin.com_ratio),
        (a.foot.mass, b.foot.mass),
        (a.foot.inertia, b.foot.inertia),
        (a.foot.ankle_height, b.foot.ankle_height),
        (a.foot.heel_length, b.foot.heel_length),
        (a.foot.toe_length, b.foot.toe_length),
        (a.foot.com_along, b.foot.com_along),
        (a.foot.com_below, b.foot.com_below),
        (a.gravity, b.gravity),
    ];
    for (i, (x, y)) in pairs.iter().enumerate() {
        assert!((x - y).abs() <= 1e-12, "#{i}: {x} vs {y}");
    }
}

fn odd_robot() -> Robot {
    let mut r = Robot::default();
    r.trunk.length = 0.55;
    r.trunk.com_ratio = 0.3;
    r.thigh.length = 0.42;
    r.thigh.com_ratio = 0.41;
    r.shin.mass = 2.9;
    r.shin.inertia = 0.05;
    r.foot.heel_length = 0.07;
    r.foot.toe_length = 0.16;
    r.foot.com_along = 0.6;
    r.foot.com_below = 0.3;
    r
}

#[test]
fn export_then_import_gives_the_same_model() {
    for r in [Robot::default(), odd_robot()] {
        let back = robot(&input(document(&r))).unwrap();
        assert_same(&r, &back);
    }
}

#[test]
fn a_request_with_a_urdf_robot_plans_like_the_same_robot_given_in_fields() {
    let r = odd_robot();
    let doc = serde_json::to_string(&document(&r)).unwrap();
    let urdf = format!(
        r#"{{"preset": "paper-fig8", "hip": {{"x_sd": 0.17, "x_ed": 0.325}}, "robot": {{"urdf": {{"document": {doc}}}}}}}"#
    );
    let fields = r#"{"preset": "paper-fig8", "hip": {"x_sd": 0.17, "x_ed": 0.325}, "robot": {
        "trunk": {"length": 0.55, "com_ratio": 0.3}, "thigh": {"length": 0.42, "com_ratio": 0.41},
        "shin": {"mass": 2.9, "inertia": 0.05},
        "foot": {"heel_length": 0.07, "toe_length": 0.16, "com_along": 0.6, "com_below": 0.3}}}"#;
    let a = gaitplan::api::evaluate_json(urdf.as_bytes()).unwrap();
    let b = gaitplan::api::evaluate_json(fields.as_bytes()).unwrap();
    assert!((a.margin.min - b.margin.min).abs() < 1e-9);
}

fn refused(doc: String, joints: Option<JointMap>) -> (String, String) {
    match robot(&UrdfInput {
        document: doc,
        joints,
    }) {
        Err(gaitplan::Error::InvalidField { field, reason }) => (field, reason),
        other => panic!("expected a refusal, got {other:?}"),
    }
}

#[test]
fn unfit_urdfs_are_refused_naming_the_element() {
    let good = document(&Robot::default());
    let (field, reason) = refused("<robot name=\"x\"><link".into(), None);
    assert_eq!(field, "robot.urdf.document");
    assert!(reason.contains("not a URDF"), "{reason}");
    // A pitch axis turned towards x.
    let tilted = good.replacen(
        r#"<child link="left_shin"/>
    <origin xyz="0.0 0.0 -0.4" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>"#,
        r#"<child link="left_shin"/>
    <origin xyz="0.0 0.0 -0.4" rpy="0 0 0"/>
    <axis xyz="0.3 1 0"/>"#,
        1,
    );
    assert_ne!(tilted, good);
    let (_, reason) = refused(tilted, None);
    assert!(
        reason.contains(r#"<joint name="left_knee"> <axis>"#),
        "{reason}"
    );
    // A knee forward of the hip.
    let bent = good.replacen(
        r#"<origin xyz="0.0 0.0 -0.4" rpy="0 0 0"/>"#,
        r#"<origin xyz="0.05 0.0 -0.4" rpy="0 0 0"/>"#,
        1,
    );
    let (_, reason) = refused(bent, None);
    assert!(
        reason.contains(r#"<joint name="left_knee"> <origin>"#),
        "{reason}"
    );
    // A foot without a sole.
    let soleless = good
        .replace(
            "<collision>\n      <origin xyz=\"0.015",
            "<visual>\n      <origin xyz=\"0.015",
        )
        .replace(
            "<geometry><box size=\"0.23 0.1 0.1\"/></geometry>\n    </collision>",
            "<geometry><box size=\"0.23 0.1 0.1\"/></geometry>\n    </visual>",
        );
    assert_ne!(soleless, good);
    let (_, reason) = refused(soleless, None);
    assert!(
        reason.contains(r#"<link name="left_foot">"#) && reason.contains("sole"),
        "{reason}"
    );
    // A joint missing, by default name and through the map.
    let (field, reason) = refused(good.replace("right_ankle", "r_ankle"), None);
    assert_eq!(field, "robot.urdf.document");
    assert!(reason.contains("right_ankle"), "{reason}");
    let map = JointMap {
        left_hip: Some("l_hip_pitch".into()),
        ..JointMap::default()
    };
    let (field, _) = refused(good.clone(), Some(map));
    assert_eq!(field, "robot.urdf.joints.left_hip");
    // The map renames joints.
    let map = JointMap {
        right_ankle: Some("r_ankle".into()),
        ..JointMap::default()
    };
    let renamed = good.replace("\"right_ankle\"", "\"r_ankle\"");
    robot(&UrdfInput {
        document: renamed,
        joints: Some(map),
    })
    .unwrap();
}
