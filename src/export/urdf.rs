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

fn joint(out: &mut String, name: &str, parent: &str, child: &str, xyz: [f64; 3], axis: &str) {
    let _ = writeln!(
        out,
        r#"  <joint name="{name}" type="continuous">
    <parent link="{parent}"/>
    <child link="{child}"/>
    <origin xyz="{} {} {}" rpy="0 0 0"/>
    <axis xyz="{axis}"/>
  </joint>"#,
        num(xyz[0]),
        num(xyz[1]),
        num(xyz[2])
    );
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
        joint(
            &mut out,
            &name("hip"),
            "trunk",
            &name("thigh"),
            [0.0, y, 0.0],
            "0 -1 0",
        );
        joint(
            &mut out,
            &name("knee"),
            &name("thigh"),
            &name("shin"),
            [0.0, 0.0, -th.length],
            "0 1 0",
        );
        joint(
            &mut out,
            &name("ankle"),
            &name("shin"),
            &name("foot"),
            [0.0, 0.0, -sh.length],
            "0 -1 0",
        );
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
        let chain: [(&str, String, String, [f64; 3], &str); 6] = [
            (
                "hip_yaw",
                "trunk".into(),
                name("hip_yaw_link"),
                [0.0, y, 0.0],
                "0 0 1",
            ),
            (
                "hip_roll",
                name("hip_yaw_link"),
                name("hip_roll_link"),
                [0.0; 3],
                "1 0 0",
            ),
            (
                "hip",
                name("hip_roll_link"),
                name("thigh"),
                [0.0; 3],
                "0 -1 0",
            ),
            (
                "knee",
                name("thigh"),
                name("shin"),
                [0.0, 0.0, -th.length],
                "0 1 0",
            ),
            (
                "ankle",
                name("shin"),
                name("ankle_link"),
                [0.0, 0.0, -sh.length],
                "0 -1 0",
            ),
            (
                "ankle_roll",
                name("ankle_link"),
                name("foot"),
                [0.0; 3],
                "1 0 0",
            ),
        ];
        for (j, parent, child, xyz, axis) in chain {
            joint(&mut out, &name(j), &parent, &child, xyz, axis);
        }
    }
    out.push_str("</robot>\n");
    out
}
