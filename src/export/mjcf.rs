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

use super::{num, Motion, JOINTS};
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

/// Lateral offset of each leg from the trunk's mid-plane (m). It moves
/// nothing in the sagittal plane (every axis is `±y`); it only keeps the legs
/// apart in the viewer.
const LEG_OFFSET: f64 = 0.1;
/// Radius of the heel and toe contact spheres (m); they touch the sole line.
const CONTACT_RADIUS: f64 = 0.005;
/// Simulation step (s).
const TIMESTEP: f64 = 0.0005;

fn inertial(out: &mut String, pad: &str, pos: [f64; 3], mass: f64, inertia: f64) {
    let i = num(inertia);
    let _ = writeln!(
        out,
        r#"{pad}<inertial pos="{} {} {}" mass="{}" diaginertia="{i} {i} {i}"/>"#,
        num(pos[0]),
        num(pos[1]),
        num(pos[2]),
        num(mass)
    );
}

fn leg(out: &mut String, r: &Robot, side: &str, y: f64) {
    let (th, sh, f) = (&r.thigh, &r.shin, &r.foot);
    let p = "      ";
    let _ = writeln!(out, r#"{p}<body name="{side}_thigh" pos="0 {} 0">"#, num(y));
    let _ = writeln!(
        out,
        r#"{p}  <joint name="{side}_hip" type="hinge" axis="0 -1 0"/>"#
    );
    inertial(
        out,
        &format!("{p}  "),
        [0.0, 0.0, -th.com_ratio * th.length],
        th.mass,
        th.inertia,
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
        sh.inertia,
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
    let along = -f.heel_length + f.com_along * (f.heel_length + f.toe_length);
    inertial(
        out,
        &format!("{p}      "),
        [along, 0.0, -f.com_below * f.ankle_height],
        f.mass,
        f.inertia,
    );
    let half = [
        0.5 * (f.heel_length + f.toe_length),
        0.05,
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
        let _ = writeln!(
            out,
            r#"{p}      <geom name="{side}_{name}" class="contact" pos="{} 0 {z}"/>"#,
            num(x)
        );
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
    let _ = writeln!(
        out,
        r#"<!-- gaitplan's 7-link biped (docs/simulation.md): joint angles as docs/model.md §6,
     replay {TRAJECTORY_FILE} (qpos, qvel, qacc, motor torques per sample). -->
<mujoco model="gaitplan">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option timestep="{}" gravity="0 0 {}" integrator="implicitfast"/>
  <default>
    <geom contype="0" conaffinity="0" rgba="0.7 0.7 0.8 1"/>
    <default class="contact">
      <geom type="sphere" size="{}" contype="1" conaffinity="0" condim="3" friction="1 0.005 0.0001" solref="0.002 1" solimp="0.99 0.999 0.0005" rgba="0.9 0.4 0.2 1"/>
    </default>
  </default>
  <worldbody>
    <light pos="0 -3 3" dir="0 1 -1" directional="true"/>
{}
    <body name="trunk">
      <joint name="root_x" type="slide" axis="1 0 0"/>
      <joint name="root_z" type="slide" axis="0 0 1"/>
      <joint name="root_pitch" type="hinge" axis="0 -1 0"/>"#,
        num(TIMESTEP),
        num(-r.gravity),
        num(CONTACT_RADIUS),
        ground(model, -2, last + 2)
    );
    inertial(
        &mut out,
        "      ",
        [0.0, 0.0, r.trunk.com_ratio * r.trunk.length],
        r.trunk.mass,
        r.trunk.inertia,
    );
    if r.trunk.length > 0.0 {
        let _ = writeln!(
            out,
            r#"      <geom type="capsule" fromto="0 0 0 0 0 {}" size="0.08"/>"#,
            num(r.trunk.length)
        );
    }
    leg(&mut out, r, "left", LEG_OFFSET);
    leg(&mut out, r, "right", -LEG_OFFSET);
    out.push_str("    </body>\n  </worldbody>\n  <actuator>\n");
    for j in JOINTS {
        let _ = writeln!(out, r#"    <motor name="{j}" joint="{j}"/>"#);
    }
    out.push_str("  </actuator>\n</mujoco>\n");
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
