//! A robot given as URDF (`robot.urdf`, docs/api.md *Inputs*), read into the
//! 7-link model of `docs/model.md §2`.
//!
//! The document is parsed with `urdf-rs`; the chain trunk → hip → thigh →
//! knee → shin → ankle → foot of each leg is then measured in the trunk's
//! frame at zero joint angles, which must be the model's zero pose (§6: legs
//! straight below the hip, feet flat). Link lengths are the joint-to-joint
//! distances, masses and pitch inertias the links' inertials, centre-of-mass
//! ratios where the inertial origins fall along the links; the foot's sole is
//! its collision box, the trunk's length the top of its box or cylinder.
//! Anything the planar model cannot represent is refused, naming the URDF
//! element: a pitch axis not parallel to `y`, a joint or centre of mass off
//! the chain, a missing joint, a foot without a sole, legs that differ, mass
//! outside the seven links.

use crate::model::error::{Error, Result};
use crate::model::{Foot, Link, Robot};
use serde::{Deserialize, Serialize};

/// `robot.urdf`.
#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct UrdfInput {
    /// The URDF document itself.
    pub document: String,
    /// The URDF joint playing each role; by default the role's name.
    pub joints: Option<JointMap>,
}

/// URDF joint names for the six joints of the model.
#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct JointMap {
    pub left_hip: Option<String>,
    pub left_knee: Option<String>,
    pub left_ankle: Option<String>,
    pub right_hip: Option<String>,
    pub right_knee: Option<String>,
    pub right_ankle: Option<String>,
}

/// Lengths closer than this count as equal (m) (URDF numbers are decimal).
const TOLERANCE: f64 = 1e-6;
const DOCUMENT: &str = "robot.urdf.document";

type V3 = [f64; 3];
type M3 = [[f64; 3]; 3];

fn mul(a: &M3, b: &M3) -> M3 {
    let mut c = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            c[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    c
}

fn apply(a: &M3, v: &V3) -> V3 {
    [0, 1, 2].map(|i| (0..3).map(|k| a[i][k] * v[k]).sum())
}

/// URDF's `rpy`: `R = Rz(yaw) Ry(pitch) Rx(roll)`.
fn rotation(rpy: &V3) -> M3 {
    let (sr, cr) = rpy[0].sin_cos();
    let (sp, cp) = rpy[1].sin_cos();
    let (sy, cy) = rpy[2].sin_cos();
    [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
}

/// A frame in the trunk's: rotation and origin.
#[derive(Clone, Copy)]
struct Frame {
    r: M3,
    p: V3,
}

impl Frame {
    const ROOT: Frame = Frame {
        r: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        p: [0.0; 3],
    };

    fn then(&self, pose: &urdf_rs::Pose) -> Frame {
        let p = apply(&self.r, &pose.xyz.0);
        Frame {
            r: mul(&self.r, &rotation(&pose.rpy.0)),
            p: [0, 1, 2].map(|i| self.p[i] + p[i]),
        }
    }

    fn level(&self) -> bool {
        (0..3).all(|i| (0..3).all(|j| (self.r[i][j] - f64::from(u8::from(i == j))).abs() < 1e-9))
    }
}

fn refuse(element: String, reason: &str) -> Error {
    Error::field(DOCUMENT, format!("{element}: {reason}"))
}

/// One leg as the model sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Leg {
    hip: V3,
    thigh: Link,
    shin: Link,
    foot: Foot,
}

struct Reader<'a> {
    urdf: &'a urdf_rs::Robot,
}

impl<'a> Reader<'a> {
    fn link(&self, name: &str) -> Result<&'a urdf_rs::Link> {
        self.urdf
            .links
            .iter()
            .find(|l| l.name == name)
            .ok_or_else(|| refuse(format!("<link name=\"{name}\">"), "is missing"))
    }

    /// The link's centre of mass, mass and inertia about `y`, in the trunk
    /// frame, with `frame` the link's.
    fn inertial(&self, link: &urdf_rs::Link, frame: &Frame) -> (V3, f64, f64) {
        let i = &link.inertial;
        let f = frame.then(&i.origin);
        let t = &i.inertia;
        let tensor = [
            [t.ixx, t.ixy, t.ixz],
            [t.ixy, t.iyy, t.iyz],
            [t.ixz, t.iyz, t.izz],
        ];
        // (R I Rᵀ)_yy
        let row = f.r[1];
        let iyy = (0..3)
            .map(|a| (0..3).map(|b| row[a] * tensor[a][b] * row[b]).sum::<f64>())
            .sum();
        (f.p, i.mass.value, iyy)
    }

    /// The joint of `role`, which must turn about the trunk's `y` axis.
    fn joint(
        &self,
        role: &str,
        name: &str,
        mapped: bool,
        parent: &Frame,
    ) -> Result<(&'a urdf_rs::Joint, Frame)> {
        let joint = self
            .urdf
            .joints
            .iter()
            .find(|j| j.name == name)
            .ok_or_else(|| {
                let field = if mapped {
                    format!("robot.urdf.joints.{role}")
                } else {
                    DOCUMENT.to_string()
                };
                Error::field(
                    field,
                    format!("no <joint name=\"{name}\"> in the URDF for the {role} joint"),
                )
            })?;
        let element = format!("<joint name=\"{name}\">");
        if !matches!(
            joint.joint_type,
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous
        ) {
            return Err(refuse(
                element,
                "must be revolute or continuous (a pitch joint)",
            ));
        }
        let frame = parent.then(&joint.origin);
        let a = apply(&frame.r, &joint.axis.xyz.0);
        let norm = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
        if norm.is_nan() || norm <= 0.0 || (a[0].hypot(a[2]) / norm) > 1e-6 {
            return Err(refuse(
                format!("{element} <axis>"),
                "is not parallel to the trunk's y axis: the model's pitch axes are parallel",
            ));
        }
        Ok((joint, frame))
    }

    fn leg(&self, side: &str, names: [(String, bool); 3]) -> Result<(Leg, String)> {
        let [(hip_name, hm), (knee_name, km), (ankle_name, am)] = names;
        let (hip, at_hip) = self.joint(&format!("{side}_hip"), &hip_name, hm, &Frame::ROOT)?;
        let (knee, at_knee) = self.joint(&format!("{side}_knee"), &knee_name, km, &at_hip)?;
        let (ankle, at_ankle) = self.joint(&format!("{side}_ankle"), &ankle_name, am, &at_knee)?;
        for (j, parent) in [(knee, &hip.child.link), (ankle, &knee.child.link)] {
            if &j.parent.link != parent {
                return Err(refuse(
                    format!("<joint name=\"{}\"> <parent>", j.name),
                    &format!("must be {parent:?}, the child of the joint above it"),
                ));
            }
        }
        let segment = |name: &str, joint: &urdf_rs::Joint, from: &Frame, to: &Frame| {
            let (dx, dz) = (to.p[0] - from.p[0], to.p[2] - from.p[2]);
            if dx.abs() > TOLERANCE || dz >= 0.0 {
                return Err(refuse(
                    format!("<joint name=\"{}\"> <origin>", joint.name),
                    &format!(
                        "is off the chain: at zero angles the {name} must hang straight \
                         down (docs/model.md §6), got x {dx} m, z {dz} m from the joint above"
                    ),
                ));
            }
            Ok(-dz)
        };
        let thigh_length = segment("thigh", knee, &at_hip, &at_knee)?;
        let shin_length = segment("shin", ankle, &at_knee, &at_ankle)?;
        let link = |name: &str, from: &Frame, length: f64| -> Result<Link> {
            let l = self.link(name)?;
            let (c, mass, inertia) = self.inertial(l, from);
            if (c[0] - from.p[0]).abs() > TOLERANCE {
                return Err(refuse(
                    format!("<link name=\"{name}\"> <inertial>"),
                    "has its centre of mass off the link's axis",
                ));
            }
            Ok(Link {
                length,
                mass,
                inertia,
                com_ratio: (from.p[2] - c[2]) / length,
            })
        };
        let thigh = link(&hip.child.link, &at_hip, thigh_length)?;
        let shin = link(&knee.child.link, &at_knee, shin_length)?;
        let foot_link = self.link(&ankle.child.link)?;
        let element = format!("<link name=\"{}\">", foot_link.name);
        let sole = foot_link
            .collision
            .iter()
            .find_map(|c| match &c.geometry {
                urdf_rs::Geometry::Box { size } => Some((at_ankle.then(&c.origin), size.0)),
                _ => None,
            })
            .ok_or_else(|| {
                refuse(
                    element.clone(),
                    "has no sole: the foot needs a <collision> box from heel to toe",
                )
            })?;
        let (box_frame, size) = sole;
        if !box_frame.level() {
            return Err(refuse(
                format!("{element} <collision>"),
                "the sole box must be level at zero angles (a flat foot)",
            ));
        }
        let a = at_ankle.p;
        let ankle_height = a[2] - (box_frame.p[2] - 0.5 * size[2]);
        let heel_length = a[0] - (box_frame.p[0] - 0.5 * size[0]);
        let toe_length = box_frame.p[0] + 0.5 * size[0] - a[0];
        let (c, mass, inertia) = self.inertial(foot_link, &at_ankle);
        let foot = Foot {
            mass,
            inertia,
            ankle_height,
            heel_length,
            toe_length,
            com_along: (c[0] - (a[0] - heel_length)) / (heel_length + toe_length),
            com_below: (a[2] - c[2]) / ankle_height,
        };
        if !(ankle_height > 0.0 && heel_length > 0.0 && toe_length > 0.0) {
            return Err(refuse(
                format!("{element} <collision>"),
                "the sole box must lie below the ankle and reach behind and ahead of it",
            ));
        }
        Ok((
            Leg {
                hip: at_hip.p,
                thigh,
                shin,
                foot,
            },
            hip.parent.link.clone(),
        ))
    }
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * (1.0 + a.abs().max(b.abs()))
}

fn same_leg(a: &Leg, b: &Leg) -> Option<&'static str> {
    let links = |x: &Link, y: &Link| {
        close(x.length, y.length)
            && close(x.mass, y.mass)
            && close(x.inertia, y.inertia)
            && close(x.com_ratio, y.com_ratio)
    };
    let (f, g) = (&a.foot, &b.foot);
    if !links(&a.thigh, &b.thigh) {
        Some("thigh")
    } else if !links(&a.shin, &b.shin) {
        Some("shin")
    } else if ![
        (f.mass, g.mass),
        (f.inertia, g.inertia),
        (f.ankle_height, g.ankle_height),
        (f.heel_length, g.heel_length),
        (f.toe_length, g.toe_length),
        (f.com_along, g.com_along),
        (f.com_below, g.com_below),
    ]
    .iter()
    .all(|&(x, y)| close(x, y))
    {
        Some("foot")
    } else {
        None
    }
}

/// The robot of `input` (gravity at its default: URDF does not carry it).
pub fn robot(input: &UrdfInput) -> Result<Robot> {
    let urdf = urdf_rs::read_from_string(&input.document)
        .map_err(|e| Error::field(DOCUMENT, format!("is not a URDF document: {e}")))?;
    let reader = Reader { urdf: &urdf };
    let map = input.joints.clone().unwrap_or_default();
    let name = |role: &str, given: &Option<String>| {
        (
            given.clone().unwrap_or_else(|| role.to_string()),
            given.is_some(),
        )
    };
    let (left, trunk_name) = reader.leg(
        "left",
        [
            name("left_hip", &map.left_hip),
            name("left_knee", &map.left_knee),
            name("left_ankle", &map.left_ankle),
        ],
    )?;
    let (right, right_parent) = reader.leg(
        "right",
        [
            name("right_hip", &map.right_hip),
            name("right_knee", &map.right_knee),
            name("right_ankle", &map.right_ankle),
        ],
    )?;
    let right_hip = name("right_hip", &map.right_hip).0;
    if right_parent != trunk_name {
        return Err(refuse(
            format!("<joint name=\"{right_hip}\"> <parent>"),
            &format!("both hips must hang from one trunk link, {trunk_name:?}"),
        ));
    }
    if (left.hip[0] - right.hip[0]).abs() > TOLERANCE
        || (left.hip[2] - right.hip[2]).abs() > TOLERANCE
    {
        return Err(refuse(
            format!("<joint name=\"{right_hip}\"> <origin>"),
            "is off the chain: both hips share one pitch axis in the model",
        ));
    }
    if let Some(part) = same_leg(&left, &right) {
        return Err(refuse(
            format!("the right {part}"),
            "differs from the left one: the model's legs are alike",
        ));
    }
    let trunk = reader.link(&trunk_name)?;
    let (c, mass, inertia) = reader.inertial(trunk, &Frame::ROOT);
    let hip = left.hip;
    let element = format!("<link name=\"{trunk_name}\"> <inertial>");
    if (c[0] - hip[0]).abs() > TOLERANCE || c[2] < hip[2] - TOLERANCE {
        return Err(refuse(
            element,
            "the trunk's centre of mass must lie straight above the hips at zero angles",
        ));
    }
    let up = (c[2] - hip[2]).max(0.0);
    // The trunk's length: the top of its first box or cylinder above the hips.
    let top = trunk
        .collision
        .iter()
        .map(|g| (&g.origin, &g.geometry))
        .chain(trunk.visual.iter().map(|g| (&g.origin, &g.geometry)))
        .find_map(|(origin, geometry)| {
            let half = match geometry {
                urdf_rs::Geometry::Box { size } => 0.5 * size.0[2],
                urdf_rs::Geometry::Cylinder { length, .. } => 0.5 * length,
                _ => return None,
            };
            Some(Frame::ROOT.then(origin).p[2] + half - hip[2])
        });
    let length = match top {
        Some(l) if l + TOLERANCE >= up => l.max(up),
        Some(_) => {
            return Err(refuse(
                format!("<link name=\"{trunk_name}\">"),
                "the trunk's centre of mass lies above the top of its geometry",
            ))
        }
        None => 2.0 * up,
    };
    let mut on_chain = vec![trunk_name.clone()];
    for j in &urdf.joints {
        let roles = [
            name("left_hip", &map.left_hip).0,
            name("left_knee", &map.left_knee).0,
            name("left_ankle", &map.left_ankle).0,
            right_hip.clone(),
            name("right_knee", &map.right_knee).0,
            name("right_ankle", &map.right_ankle).0,
        ];
        if roles.contains(&j.name) {
            on_chain.push(j.child.link.clone());
        }
    }
    if let Some(extra) = urdf
        .links
        .iter()
        .find(|l| !on_chain.contains(&l.name) && l.inertial.mass.value > 0.0)
    {
        return Err(refuse(
            format!("<link name=\"{}\">", extra.name),
            "carries mass outside the model's seven links",
        ));
    }
    Ok(Robot {
        trunk: Link {
            length,
            mass,
            inertia,
            com_ratio: if length > 0.0 { up / length } else { 0.5 },
        },
        thigh: left.thigh,
        shin: left.shin,
        foot: left.foot,
        gravity: Robot::default().gravity,
    })
}
