//! The robot as a MuJoCo model (MJCF) and its trajectory as a CSV beside it.
//!
//! Planar root (slide x, slide z, hinge pitch at the hip), then the seven
//! links of `docs/model.md §2` with the joint conventions of §6: at zero
//! angles the trunk stands up, the legs hang straight and the feet are flat;
//! hip and ankle turn about `−y` (counter-clockwise from `+x` towards `+z`,
//! the model's angle sense), the knee about `+y` (flexion positive). The
//! pitch coordinate is `θ_h − π/2`. Masses, centres of mass and the pitch
//! inertias are the model's; heel and toe carry the contact geoms, made
//! stiff (2 ms, barely penetrating): the plan's feet skim 20 mm above the
//! ground, and a soft floor sinks the stance foot by millimetres.
//!
//! With the lateral plane ([`model_3d`], `docs/model.md §11`) the root floats
//! (slide x, y, z, then hinges yaw about `z`, roll about `x` and pitch about
//! `−y`, all at the hip point: the plan's trunk neither rolls nor yaws, so
//! those two stay 0, and `mj_inverse` gives the whole ground wrench), the hip
//! joints sit at `y = ±w_h/2` and each leg has six joints whose compositions
//! are §11's: hip yaw (`z`), roll (`x`), pitch (`−y`) in one body, so that
//! the thigh's frame is `R_trunk R_z(yaw) R_x(roll) R_y(−hip)`, the knee about
//! `+y` (`R_y(knee)`), ankle pitch (`−y`) then roll (`x`) in the foot
//! (`R_y(−ankle) R_x(ankle_roll)`). Every body frame is then the link frame of
//! §11 (thigh and shin `e_y = k`), and the inertias are the links'
//! `diag(I_roll, I_pitch, I_yaw)` in those frames (the compiler's
//! `boundinertia` lets MuJoCo load the slender links' zero `I_yaw`, see
//! `INERTIA_BOUND`); the soles are `w_f` wide with a contact sphere at each
//! corner.

use super::{generalised_3d, num, Motion, JOINTS, JOINTS_3D};
use crate::model::footsteps::Footstep;
use crate::model::lateral::Lateral;
use crate::model::{Model, Robot};
use std::fmt::Write;

pub const MODEL_FILE: &str = "gaitplan.xml";
pub const TRAJECTORY_FILE: &str = "gaitplan_trajectory.csv";

/// The generalised coordinates, in `qpos` order.
pub const COORDINATES: [&str; 9] = [
    "root_x",
    "root_z",
    "root_pitch",
    "left_hip",
    "left_knee",
    "left_ankle",
    "right_hip",
    "right_knee",
    "right_ankle",
];

/// The generalised coordinates of the 3-D model ([`model_3d`]), in `qpos`
/// order.
pub const COORDINATES_3D: [&str; 18] = [
    "root_x",
    "root_y",
    "root_z",
    "root_yaw",
    "root_roll",
    "root_pitch",
    "left_hip_yaw",
    "left_hip_roll",
    "left_hip",
    "left_knee",
    "left_ankle",
    "left_ankle_roll",
    "right_hip_yaw",
    "right_hip_roll",
    "right_hip",
    "right_knee",
    "right_ankle",
    "right_ankle_roll",
];

/// Lateral offset of each leg from the trunk's mid-plane (m). It moves
/// nothing in the sagittal plane (every axis is `±y`); it only keeps the legs
/// apart in the viewer.
const LEG_OFFSET: f64 = 0.1;
/// Radius of the heel and toe contact spheres (m); they touch the sole line.
const CONTACT_RADIUS: f64 = 0.005;
/// MuJoCo refuses a moving body with a zero principal inertia, and §11's
/// slender thighs and shins have `I_yaw = 0` by default: the 3-D model's
/// compiler raises any principal inertia below this (kg·m²) to it, in the
/// compiled model only (the file states the exact values). Its share of a
/// joint torque is below 1e-11 N·m at the plans' angular accelerations.
const INERTIA_BOUND: f64 = 1e-12;
/// Simulation step (s).
const TIMESTEP: f64 = 0.0005;

fn inertial(out: &mut String, pad: &str, pos: [f64; 3], mass: f64, inertia: [f64; 3]) {
    let _ = writeln!(
        out,
        r#"{pad}<inertial pos="{} {} {}" mass="{}" diaginertia="{} {} {}"/>"#,
        num(pos[0]),
        num(pos[1]),
        num(pos[2]),
        num(mass),
        num(inertia[0]),
        num(inertia[1]),
        num(inertia[2])
    );
}

/// One leg: the planar one of docs/model.md §6, or with `lateral` the
/// 6-DoF leg of §11.
fn leg(out: &mut String, r: &Robot, side: &str, y: f64, lateral: Option<&Lateral>) {
    let (th, sh, f) = (&r.thigh, &r.shin, &r.foot);
    let iso = |i: f64| [i, i, i];
    let (i_th, i_sh, i_f) = match lateral {
        Some(l) => (
            l.inertias.thigh.diagonal(),
            l.inertias.shin.diagonal(),
            l.inertias.foot.diagonal(),
        ),
        None => (iso(th.inertia), iso(sh.inertia), iso(f.inertia)),
    };
    let p = "      ";
    let _ = writeln!(out, r#"{p}<body name="{side}_thigh" pos="0 {} 0">"#, num(y));
    if lateral.is_some() {
        for (name, axis) in [("hip_yaw", "0 0 1"), ("hip_roll", "1 0 0")] {
            let _ = writeln!(
                out,
                r#"{p}  <joint name="{side}_{name}" type="hinge" axis="{axis}"/>"#
            );
        }
    }
    let _ = writeln!(
        out,
        r#"{p}  <joint name="{side}_hip" type="hinge" axis="0 -1 0"/>"#
    );
    inertial(
        out,
        &format!("{p}  "),
        [0.0, 0.0, -th.com_ratio * th.length],
        th.mass,
        i_th,
    );
    let _ = writeln!(
        out,
        r#"{p}  <geom type="capsule" fromto="0 0 0 0 0 {}" size="0.04"/>"#,
        num(-th.length)
    );
    let _ = writeln!(
        out,
        r#"{p}  <body name="{side}_shin" pos="0 0 {}">"#,
        num(-th.length)
    );
    let _ = writeln!(
        out,
        r#"{p}    <joint name="{side}_knee" type="hinge" axis="0 1 0"/>"#
    );
    inertial(
        out,
        &format!("{p}    "),
        [0.0, 0.0, -sh.com_ratio * sh.length],
        sh.mass,
        i_sh,
    );
    let _ = writeln!(
        out,
        r#"{p}    <geom type="capsule" fromto="0 0 0 0 0 {}" size="0.035"/>"#,
        num(-sh.length)
    );
    let _ = writeln!(
        out,
        r#"{p}    <body name="{side}_foot" pos="0 0 {}">"#,
        num(-sh.length)
    );
    let _ = writeln!(
        out,
        r#"{p}      <joint name="{side}_ankle" type="hinge" axis="0 -1 0"/>"#
    );
    if lateral.is_some() {
        let _ = writeln!(
            out,
            r#"{p}      <joint name="{side}_ankle_roll" type="hinge" axis="1 0 0"/>"#
        );
    }
    let along = -f.heel_length + f.com_along * (f.heel_length + f.toe_length);
    inertial(
        out,
        &format!("{p}      "),
        [along, 0.0, -f.com_below * f.ankle_height],
        f.mass,
        i_f,
    );
    let half = [
        0.5 * (f.heel_length + f.toe_length),
        lateral.map_or(0.05, |l| 0.5 * l.foot_width),
        0.5 * f.ankle_height,
    ];
    let _ = writeln!(
        out,
        r#"{p}      <geom type="box" pos="{} 0 {}" size="{} {} {}"/>"#,
        num(0.5 * (f.toe_length - f.heel_length)),
        num(-0.5 * f.ankle_height),
        num(half[0]),
        num(half[1]),
        num(half[2])
    );
    let z = num(-f.ankle_height + CONTACT_RADIUS);
    for (name, x) in [("heel", -f.heel_length), ("toe", f.toe_length)] {
        match lateral {
            None => {
                let _ = writeln!(
                    out,
                    r#"{p}      <geom name="{side}_{name}" class="contact" pos="{} 0 {z}"/>"#,
                    num(x)
                );
            }
            // The sole's corners, inner and outer edge (docs/model.md §11).
            Some(l) => {
                let outward = y.signum() * 0.5 * l.foot_width;
                for (edge, dy) in [("outer", outward), ("inner", -outward)] {
                    let _ = writeln!(
                        out,
                        r#"{p}      <geom name="{side}_{name}_{edge}" class="contact" pos="{} {} {z}"/>"#,
                        num(x),
                        num(dy)
                    );
                }
            }
        }
    }
    let _ = writeln!(out, "{p}    </body>\n{p}  </body>\n{p}</body>");
}

/// The ground of docs/model.md §10: a plane (tilted by the slope's angle
/// about `y`), or on stairs one box per tread, its top at the tread's height,
/// for the footholds `first ..= last`.
fn ground(model: &Model, first: i64, last: i64) -> String {
    let g = &model.ground;
    let look = r#"contype="1" conaffinity="1" rgba="0.8 0.85 0.8 1""#;
    let Some(d_r) = g.risers else {
        // A plane's normal is its local z; turning it by −α about y gives
        // n(α) = (−sin α, 0, cos α).
        let tilt = if g.is_tilted() {
            format!(r#" euler="0 {} 0""#, num(-g.angle))
        } else {
            String::new()
        };
        return format!(r#"    <geom name="floor" type="plane" size="0 0 0.05"{tilt} {look}/>"#);
    };
    // Tread j: x from x_r(j − 1) to x_r(j), top at jH, down to below the
    // lowest tread.
    let bottom = (first as f64 * g.rise).min(last as f64 * g.rise) - 1.0;
    let mut out = String::new();
    for j in first..=last {
        let j = j as f64;
        let (a, b) = ((j - 1.0) * g.step + d_r, j * g.step + d_r);
        let top = j * g.rise;
        let _ = writeln!(
            out,
            r#"    <geom name="tread_{}" type="box" pos="{} 0 {}" size="{} 0.5 {}" {look}/>"#,
            j as i64,
            num(0.5 * (a + b)),
            num(0.5 * (top + bottom)),
            num(0.5 * (b - a)),
            num(0.5 * (top - bottom))
        );
    }
    out.trim_end().to_string()
}

/// The MJCF document of the model's robot, on its terrain for a motion over
/// the footholds `0 ..= last` (2 for one steady period, `N + 2` for a walk).
pub fn model(model: &Model, last: i64) -> String {
    let r = &model.robot;
    let mut out = String::new();
    header(
        &mut out,
        model,
        &format!(
            "gaitplan's 7-link biped (docs/simulation.md): joint angles as docs/model.md §6,\n     \
             replay {TRAJECTORY_FILE} (qpos, qvel, qacc, motor torques per sample)."
        ),
        "",
        &ground(model, -2, last + 2),
    );
    out.push_str(
        r#"    <body name="trunk">
      <joint name="root_x" type="slide" axis="1 0 0"/>
      <joint name="root_z" type="slide" axis="0 0 1"/>
      <joint name="root_pitch" type="hinge" axis="0 -1 0"/>
"#,
    );
    let i = r.trunk.inertia;
    trunk(&mut out, r, [i, i, i]);
    leg(&mut out, r, "left", LEG_OFFSET, None);
    leg(&mut out, r, "right", -LEG_OFFSET, None);
    motors(&mut out, &JOINTS);
    out
}

/// The trunk's inertial and geom, inside its body.
fn trunk(out: &mut String, r: &Robot, inertia: [f64; 3]) {
    inertial(
        out,
        "      ",
        [0.0, 0.0, r.trunk.com_ratio * r.trunk.length],
        r.trunk.mass,
        inertia,
    );
    if r.trunk.length > 0.0 {
        let _ = writeln!(
            out,
            r#"      <geom type="capsule" fromto="0 0 0 0 0 {}" size="0.08"/>"#,
            num(r.trunk.length)
        );
    }
}

/// Closes the trunk and the world and adds a torque motor per joint.
fn motors(out: &mut String, joints: &[&str]) {
    out.push_str("    </body>\n  </worldbody>\n  <actuator>\n");
    for j in joints {
        let _ = writeln!(out, r#"    <motor name="{j}" joint="{j}"/>"#);
    }
    out.push_str("  </actuator>\n</mujoco>\n");
}

/// The header shared by both models, up to the ground; `compiler` adds to
/// the compiler's attributes.
fn header(out: &mut String, model: &Model, comment: &str, compiler: &str, ground: &str) {
    let r = &model.robot;
    let _ = writeln!(
        out,
        r#"<!-- {comment} -->
<mujoco model="gaitplan">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"{compiler}/>
  <option timestep="{}" gravity="0 0 {}" integrator="implicitfast"/>
  <default>
    <geom contype="0" conaffinity="0" rgba="0.7 0.7 0.8 1"/>
    <default class="contact">
      <geom type="sphere" size="{}" contype="1" conaffinity="0" condim="3" friction="1 0.005 0.0001" solref="0.002 1" solimp="0.99 0.999 0.0005" rgba="0.9 0.4 0.2 1"/>
    </default>
  </default>
  <worldbody>
    <light pos="0 -3 3" dir="0 1 -1" directional="true"/>
{ground}"#,
        num(TIMESTEP),
        num(-r.gravity),
        num(CONTACT_RADIUS),
    );
}

/// The MJCF document of the 3-D robot (docs/model.md §11) on level ground:
/// floating root, 6-DoF legs, the links' 3-D inertias (module docs).
pub fn model_3d(model: &Model, lateral: &Lateral, patches: &[Footstep], last: i64) -> String {
    let r = &model.robot;
    let f = &r.foot;
    let mut floor = ground(model, -2, last + 2);
    // One box per raised patch: the footstep's sole rectangle, from the
    // floor up to its height (docs/model.md §12).
    for (k, p) in patches.iter().enumerate() {
        let (s, c) = p.yaw.sin_cos();
        let off = 0.5 * (f.toe_length - f.heel_length);
        let _ = write!(
            floor,
            "\n    <geom name=\"patch_{k}\" type=\"box\" pos=\"{} {} {}\" euler=\"0 0 {}\" \
             size=\"{} {} {}\" contype=\"1\" conaffinity=\"1\" rgba=\"0.75 0.8 0.85 1\"/>",
            num(p.x + off * c),
            num(p.y + off * s),
            num(0.5 * p.z),
            num(p.yaw),
            num(0.5 * (f.toe_length + f.heel_length)),
            num(0.5 * lateral.foot_width),
            num(0.5 * p.z),
        );
    }
    let mut out = String::new();
    header(
        &mut out,
        model,
        &format!(
            "gaitplan's 3-D biped (docs/simulation.md): joint angles as docs/model.md §11,\n     \
             replay {TRAJECTORY_FILE} (qpos, qvel, qacc, motor torques, ground contacts per sample);\n     \
             feet: {} (docs/feet.md).",
            match model.gait.foot_model {
                crate::model::FootModel::Spline => "spline",
                crate::model::FootModel::Rolling => "rolling, a touching toe or heel edge does not slide",
            }
        ),
        &format!(r#" boundinertia="{}""#, num(INERTIA_BOUND)),
        &floor,
    );
    out.push_str("    <body name=\"trunk\">\n");
    for (name, kind, axis) in [
        ("root_x", "slide", "1 0 0"),
        ("root_y", "slide", "0 1 0"),
        ("root_z", "slide", "0 0 1"),
        ("root_yaw", "hinge", "0 0 1"),
        ("root_roll", "hinge", "1 0 0"),
        ("root_pitch", "hinge", "0 -1 0"),
    ] {
        let _ = writeln!(
            out,
            r#"      <joint name="{name}" type="{kind}" axis="{axis}"/>"#
        );
    }
    trunk(&mut out, r, lateral.inertias.trunk.diagonal());
    let half = 0.5 * lateral.hip_width;
    leg(&mut out, r, "left", half, Some(lateral));
    leg(&mut out, r, "right", -half, Some(lateral));
    motors(&mut out, &JOINTS_3D);
    out
}

/// The CSV beside the 3-D model: time, `qpos`, `qvel`, `qacc` of every
/// coordinate ([`COORDINATES_3D`]), the motor torques (the 3-D inverse
/// dynamics), gaitplan's `zmp_x` and `zmp_y` (on a slope `x` along it) and
/// the height of their plane `zmp_z`, and each foot's ground contact (force,
/// its point, the free moment about `z`, on a slope about its normal) that
/// the torques assume.
pub fn trajectory_3d(motion: &Motion) -> String {
    let mut out = String::from("time");
    for prefix in ["qpos", "qvel", "qacc"] {
        for c in COORDINATES_3D {
            let _ = write!(out, ",{prefix}_{c}");
        }
    }
    for j in JOINTS_3D {
        let _ = write!(out, ",ctrl_{j}");
    }
    out.push_str(",zmp_x,zmp_y,zmp_z");
    for side in ["left", "right"] {
        for c in [
            "force_x",
            "force_y",
            "force_z",
            "at_x",
            "at_y",
            "at_z",
            "yaw_moment",
        ] {
            let _ = write!(out, ",{side}_{c}");
        }
    }
    out.push('\n');
    let Some(m) = &motion.spatial else {
        return out;
    };
    for s in &m.samples {
        out.push_str(&num(s.body.time));
        let mut values: Vec<f64> = generalised_3d(&motion.model, s).concat();
        values.extend(super::efforts_3d(s));
        values.extend(s.zmp);
        values.push(s.body.reference());
        for c in &s.contacts {
            values.extend(c.force);
            values.extend(c.at);
            values.push(c.yaw_moment);
        }
        for v in values {
            out.push(',');
            out.push_str(&num(v));
        }
        out.push('\n');
    }
    out
}

/// The CSV beside the model: time, `qpos`, `qvel`, `qacc` of every
/// coordinate, the motor torques (inverse dynamics) and gaitplan's ZMP.
pub fn trajectory(motion: &Motion) -> String {
    let mut out = String::from("time");
    for prefix in ["qpos", "qvel", "qacc"] {
        for c in COORDINATES {
            let _ = write!(out, ",{prefix}_{c}");
        }
    }
    for j in JOINTS {
        let _ = write!(out, ",ctrl_{j}");
    }
    out.push_str(",zmp_x\n");
    for s in &motion.samples {
        out.push_str(&num(s.body.time));
        for row in s.generalised(&motion.model) {
            for v in row {
                out.push(',');
                out.push_str(&num(v));
            }
        }
        for v in s.efforts() {
            out.push(',');
            out.push_str(&num(v));
        }
        out.push(',');
        out.push_str(&num(s.zmp));
        out.push('\n');
    }
    out
}
