//! The robot as URDF: the same links, frames and joints as the MJCF model
//! ([`super::mjcf`]), with a floating base left to the user.
//!
//! Each link's frame sits at its proximal joint; at zero joint angles the
//! trunk stands up, the legs hang straight and the feet are flat
//! (`docs/model.md §6`). Hip and ankle turn about `−y`, the knee about `+y`.
//! The trunk's collision box spans its length above the hip and each foot's
//! collision box is the sole (heel to toe, `l_an` below the ankle): the
//! import ([`crate::model::urdf`]) reads both back.
//!
//! With the lateral plane ([`document_3d`], `docs/model.md §11`) each leg
//! has the six joints of the MJCF model's 3-D legs, in the same order and
//! with the same axes (hip yaw `z`, roll `x`, pitch `−y` at `y = ±w_h/2`;
//! knee `+y`; ankle pitch `−y`, roll `x`), the three joints at one point
//! joined by massless links (`*_hip_yaw_link`, `*_hip_roll_link`,
//! `*_ankle_link`); inertias are the links' `diag(I_roll, I_pitch, I_yaw)`
//! and the soles `w_f` wide. The base is left floating to the user, as in
//! the planar document.
//!
//! The joints are data ([`joints`]): the document is written from them and
//! the ROS 2 recording's TF ([`super::recording`]) turns them, one chain.

use super::num;
use crate::model::lateral::Lateral;
use crate::model::Robot;
use std::fmt::Write;

/// Lateral offset of the legs (m), as in the MJCF model.
const LEG_OFFSET: f64 = 0.1;

fn link(out: &mut String, name: &str, com: [f64; 3], mass: f64, inertia: f64, extra: &str) {
    link_3d(out, name, com, mass, [inertia; 3], extra);
}

/// A link with the principal inertias `[ixx, iyy, izz]` in its frame.
fn link_3d(out: &mut String, name: &str, com: [f64; 3], mass: f64, i: [f64; 3], extra: &str) {
    let _ = writeln!(
        out,
        r#"  <link name="{name}">
    <inertial>
      <origin xyz="{} {} {}" rpy="0 0 0"/>
      <mass value="{}"/>
      <inertia ixx="{}" ixy="0" ixz="0" iyy="{}" iyz="0" izz="{}"/>
    </inertial>
{extra}  </link>"#,
        num(com[0]),
        num(com[1]),
        num(com[2]),
        num(mass),
        num(i[0]),
        num(i[1]),
        num(i[2])
    );
}

/// One joint of the document: the text writes it and the ROS 2 recording's
/// TF turns it ([`super::recording`]), so both describe one chain.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    pub name: String,
    pub parent: String,
    pub child: String,
    /// The child frame's origin in the parent's frame (m).
    pub origin: [f64; 3],
    /// The unit axis the joint angle turns the child about (parent and
    /// child axes agree at zero angle).
    pub axis: [f64; 3],
}

impl Joint {
    fn new(name: String, parent: String, child: String, origin: [f64; 3], axis: [f64; 3]) -> Joint {
        Joint {
            name,
            parent,
            child,
            origin,
            axis,
        }
    }
}

fn joint(out: &mut String, j: &Joint) {
    let [x, y, z] = j.axis;
    let _ = writeln!(
        out,
        r#"  <joint name="{}" type="continuous">
    <parent link="{}"/>
    <child link="{}"/>
    <origin xyz="{} {} {}" rpy="0 0 0"/>
    <axis xyz="{x} {y} {z}"/>
  </joint>"#,
        j.name,
        j.parent,
        j.child,
        num(j.origin[0]),
        num(j.origin[1]),
        num(j.origin[2])
    );
}

/// The three joints of one planar leg (hip, knee, ankle), its hip at `y`.
fn leg_joints(r: &Robot, side: &str, y: f64) -> [Joint; 3] {
    let name = |l: &str| format!("{side}_{l}");
    [
        Joint::new(
            name("hip"),
            "trunk".into(),
            name("thigh"),
            [0.0, y, 0.0],
            MINUS_Y,
        ),
        Joint::new(
            name("knee"),
            name("thigh"),
            name("shin"),
            [0.0, 0.0, -r.thigh.length],
            PLUS_Y,
        ),
        Joint::new(
            name("ankle"),
            name("shin"),
            name("foot"),
            [0.0, 0.0, -r.shin.length],
            MINUS_Y,
        ),
    ]
}

/// The six joints of one 3-D leg in [`super::JOINTS_3D`] order, its hip at `y`.
fn leg_joints_3d(r: &Robot, side: &str, y: f64) -> [Joint; 6] {
    let name = |l: &str| format!("{side}_{l}");
    let j = |n: &str, parent: String, child: String, origin, axis| {
        Joint::new(name(n), parent, child, origin, axis)
    };
    [
        j(
            "hip_yaw",
            "trunk".into(),
            name("hip_yaw_link"),
            [0.0, y, 0.0],
            PLUS_Z,
        ),
        j(
            "hip_roll",
            name("hip_yaw_link"),
            name("hip_roll_link"),
            [0.0; 3],
            PLUS_X,
        ),
        j(
            "hip",
            name("hip_roll_link"),
            name("thigh"),
            [0.0; 3],
            MINUS_Y,
        ),
        j(
            "knee",
            name("thigh"),
            name("shin"),
            [0.0, 0.0, -r.thigh.length],
            PLUS_Y,
        ),
        j(
            "ankle",
            name("shin"),
            name("ankle_link"),
            [0.0, 0.0, -r.shin.length],
            MINUS_Y,
        ),
        j(
            "ankle_roll",
            name("ankle_link"),
            name("foot"),
            [0.0; 3],
            PLUS_X,
        ),
    ]
}

const PLUS_X: [f64; 3] = [1.0, 0.0, 0.0];
const PLUS_Y: [f64; 3] = [0.0, 1.0, 0.0];
const MINUS_Y: [f64; 3] = [0.0, -1.0, 0.0];
const PLUS_Z: [f64; 3] = [0.0, 0.0, 1.0];

/// Every joint of the document of `robot` (with `lateral`, of the 3-D
/// document), in the order of the exports' joints ([`super::JOINTS`],
/// [`super::JOINTS_3D`]).
pub fn joints(robot: &Robot, lateral: Option<&Lateral>) -> Vec<Joint> {
    match lateral {
        None => [("left", LEG_OFFSET), ("right", -LEG_OFFSET)]
            .into_iter()
            .flat_map(|(side, y)| leg_joints(robot, side, y))
            .collect(),
        Some(l) => {
            let half = 0.5 * l.hip_width;
            [("left", half), ("right", -half)]
                .into_iter()
                .flat_map(|(side, y)| leg_joints_3d(robot, side, y))
                .collect()
        }
    }
}

/// A box of `size` centred at `at`, as a collision or visual element.
fn boxed(kind: &str, at: [f64; 3], size: [f64; 3]) -> String {
    format!(
        "    <{kind}>\n      <origin xyz=\"{} {} {}\" rpy=\"0 0 0\"/>\n      \
         <geometry><box size=\"{} {} {}\"/></geometry>\n    </{kind}>\n",
        num(at[0]),
        num(at[1]),
        num(at[2]),
        num(size[0]),
        num(size[1]),
        num(size[2])
    )
}

/// A rod hanging `length` below the frame, for the viewer.
fn rod(length: f64) -> String {
    format!(
        "    <visual>\n      <origin xyz=\"0 0 {}\" rpy=\"0 0 0\"/>\n      \
         <geometry><cylinder radius=\"0.04\" length=\"{}\"/></geometry>\n    </visual>\n",
        num(-0.5 * length),
        num(length)
    )
}

/// The URDF document of `robot`.
pub fn document(robot: &Robot) -> String {
    let r = robot;
    let mut out = String::from(
        "<?xml version=\"1.0\"?>\n<!-- gaitplan's 7-link biped (docs/simulation.md), \
         joint angles as docs/model.md §6 -->\n<robot name=\"gaitplan\">\n",
    );
    let t = &r.trunk;
    let trunk_box = if t.length > 0.0 {
        let (at, size) = ([0.0, 0.0, 0.5 * t.length], [0.2, 0.3, t.length]);
        boxed("visual", at, size) + &boxed("collision", at, size)
    } else {
        String::new()
    };
    link(
        &mut out,
        "trunk",
        [0.0, 0.0, t.com_ratio * t.length],
        t.mass,
        t.inertia,
        &trunk_box,
    );
    let f = &r.foot;
    let along = -f.heel_length + f.com_along * (f.heel_length + f.toe_length);
    let sole = boxed(
        "collision",
        [
            0.5 * (f.toe_length - f.heel_length),
            0.0,
            -0.5 * f.ankle_height,
        ],
        [f.heel_length + f.toe_length, 0.1, f.ankle_height],
    );
    for (side, y) in [("left", LEG_OFFSET), ("right", -LEG_OFFSET)] {
        let (th, sh) = (&r.thigh, &r.shin);
        let name = |l: &str| format!("{side}_{l}");
        link(
            &mut out,
            &name("thigh"),
            [0.0, 0.0, -th.com_ratio * th.length],
            th.mass,
            th.inertia,
            &rod(th.length),
        );
        link(
            &mut out,
            &name("shin"),
            [0.0, 0.0, -sh.com_ratio * sh.length],
            sh.mass,
            sh.inertia,
            &rod(sh.length),
        );
        link(
            &mut out,
            &name("foot"),
            [along, 0.0, -f.com_below * f.ankle_height],
            f.mass,
            f.inertia,
            &sole,
        );
        for j in leg_joints(r, side, y) {
            joint(&mut out, &j);
        }
    }
    out.push_str("</robot>\n");
    out
}

/// The URDF document of the 3-D robot (docs/model.md §11, module docs).
pub fn document_3d(robot: &Robot, lateral: &Lateral) -> String {
    let r = robot;
    let i = &lateral.inertias;
    let mut out = String::from(
        "<?xml version=\"1.0\"?>\n<!-- gaitplan's 3-D biped with 6-DoF legs (docs/simulation.md), \
         joint angles as docs/model.md §11 -->\n<robot name=\"gaitplan\">\n",
    );
    let t = &r.trunk;
    let trunk_box = if t.length > 0.0 {
        let (at, size) = ([0.0, 0.0, 0.5 * t.length], [0.2, 0.3, t.length]);
        boxed("visual", at, size) + &boxed("collision", at, size)
    } else {
        String::new()
    };
    link_3d(
        &mut out,
        "trunk",
        [0.0, 0.0, t.com_ratio * t.length],
        t.mass,
        i.trunk.diagonal(),
        &trunk_box,
    );
    let f = &r.foot;
    let along = -f.heel_length + f.com_along * (f.heel_length + f.toe_length);
    let sole = boxed(
        "collision",
        [
            0.5 * (f.toe_length - f.heel_length),
            0.0,
            -0.5 * f.ankle_height,
        ],
        [
            f.heel_length + f.toe_length,
            lateral.foot_width,
            f.ankle_height,
        ],
    );
    let half = 0.5 * lateral.hip_width;
    for (side, y) in [("left", half), ("right", -half)] {
        let (th, sh) = (&r.thigh, &r.shin);
        let name = |l: &str| format!("{side}_{l}");
        for l in ["hip_yaw_link", "hip_roll_link", "ankle_link"] {
            let _ = writeln!(out, r#"  <link name="{}"/>"#, name(l));
        }
        link_3d(
            &mut out,
            &name("thigh"),
            [0.0, 0.0, -th.com_ratio * th.length],
            th.mass,
            i.thigh.diagonal(),
            &rod(th.length),
        );
        link_3d(
            &mut out,
            &name("shin"),
            [0.0, 0.0, -sh.com_ratio * sh.length],
            sh.mass,
            i.shin.diagonal(),
            &rod(sh.length),
        );
        link_3d(
            &mut out,
            &name("foot"),
            [along, 0.0, -f.com_below * f.ankle_height],
            f.mass,
            i.foot.diagonal(),
            &sole,
        );
        for j in leg_joints_3d(r, side, y) {
            joint(&mut out, &j);
        }
    }
    out.push_str("</robot>\n");
    out
}
