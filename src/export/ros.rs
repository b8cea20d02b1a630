//! The ROS 2 messages of the recording ([`super::recording`], docs/ros.md):
//! their interface definitions, as the `.msg` files of the ROS 2 packages
//! state them (comments left out), and their CDR serialisation
//! (`src/export/cdr.rs`) field by field in the order of those definitions.
//!
//! A reader decodes a message from the schema the recording carries, so
//! the text here and the writers below must agree; the readers of
//! `sim/mcap_check.py` check that they do.

use super::cdr::Cdr;
use super::trajectory::Time;

/// One message type: its full name (`pkg/msg/Name`), its `.msg` text and
/// the message types its fields use.
#[derive(Debug)]
pub struct Definition {
    pub name: &'static str,
    text: &'static str,
    uses: &'static [&'static Definition],
}

impl Definition {
    /// The `ros2msg` schema: this text, then every message type it uses,
    /// directly or not, once each, as a line of 80 `=`, `MSG: pkg/Name` and
    /// its text.
    pub fn schema(&self) -> String {
        let mut seen: Vec<&'static str> = Vec::new();
        let mut out = self.text.to_string();
        fn visit(d: &Definition, seen: &mut Vec<&'static str>, out: &mut String) {
            for u in d.uses {
                if seen.contains(&u.name) {
                    continue;
                }
                seen.push(u.name);
                out.push_str(&"=".repeat(80));
                out.push_str("\nMSG: ");
                out.push_str(&u.name.replacen("/msg/", "/", 1));
                out.push('\n');
                out.push_str(u.text);
                visit(u, seen, out);
            }
        }
        visit(self, &mut seen, &mut out);
        out
    }
}

const TIME: Definition = Definition {
    name: "builtin_interfaces/msg/Time",
    text: "int32 sec\nuint32 nanosec\n",
    uses: &[],
};

const DURATION: Definition = Definition {
    name: "builtin_interfaces/msg/Duration",
    text: "int32 sec\nuint32 nanosec\n",
    uses: &[],
};

const HEADER: Definition = Definition {
    name: "std_msgs/msg/Header",
    text: "builtin_interfaces/Time stamp\nstring frame_id\n",
    uses: &[&TIME],
};

pub const STRING: Definition = Definition {
    name: "std_msgs/msg/String",
    text: "string data\n",
    uses: &[],
};

pub const FLOAT64: Definition = Definition {
    name: "std_msgs/msg/Float64",
    text: "float64 data\n",
    uses: &[],
};

pub const JOINT_STATE: Definition = Definition {
    name: "sensor_msgs/msg/JointState",
    text: "std_msgs/Header header\n\nstring[] name\nfloat64[] position\nfloat64[] velocity\n\
           float64[] effort\n",
    uses: &[&HEADER],
};

const VECTOR3: Definition = Definition {
    name: "geometry_msgs/msg/Vector3",
    text: "float64 x\nfloat64 y\nfloat64 z\n",
    uses: &[],
};

const QUATERNION: Definition = Definition {
    name: "geometry_msgs/msg/Quaternion",
    text: "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n",
    uses: &[],
};

const TRANSFORM: Definition = Definition {
    name: "geometry_msgs/msg/Transform",
    text: "Vector3 translation\nQuaternion rotation\n",
    uses: &[&VECTOR3, &QUATERNION],
};

const TRANSFORM_STAMPED: Definition = Definition {
    name: "geometry_msgs/msg/TransformStamped",
    text: "std_msgs/Header header\nstring child_frame_id\nTransform transform\n",
    uses: &[&HEADER, &TRANSFORM],
};

pub const TF_MESSAGE: Definition = Definition {
    name: "tf2_msgs/msg/TFMessage",
    text: "geometry_msgs/TransformStamped[] transforms\n",
    uses: &[&TRANSFORM_STAMPED],
};

const JOINT_TRAJECTORY_POINT: Definition = Definition {
    name: "trajectory_msgs/msg/JointTrajectoryPoint",
    text: "float64[] positions\nfloat64[] velocities\nfloat64[] accelerations\nfloat64[] effort\n\
           builtin_interfaces/Duration time_from_start\n",
    uses: &[&DURATION],
};

pub const JOINT_TRAJECTORY: Definition = Definition {
    name: "trajectory_msgs/msg/JointTrajectory",
    text: "std_msgs/Header header\nstring[] joint_names\nJointTrajectoryPoint[] points\n",
    uses: &[&HEADER, &JOINT_TRAJECTORY_POINT],
};

const POINT: Definition = Definition {
    name: "geometry_msgs/msg/Point",
    text: "float64 x\nfloat64 y\nfloat64 z\n",
    uses: &[],
};

pub const POINT_STAMPED: Definition = Definition {
    name: "geometry_msgs/msg/PointStamped",
    text: "std_msgs/Header header\nPoint point\n",
    uses: &[&HEADER, &POINT],
};

const POINT32: Definition = Definition {
    name: "geometry_msgs/msg/Point32",
    text: "float32 x\nfloat32 y\nfloat32 z\n",
    uses: &[],
};

const POLYGON: Definition = Definition {
    name: "geometry_msgs/msg/Polygon",
    text: "Point32[] points\n",
    uses: &[&POINT32],
};

pub const POLYGON_STAMPED: Definition = Definition {
    name: "geometry_msgs/msg/PolygonStamped",
    text: "std_msgs/Header header\nPolygon polygon\n",
    uses: &[&HEADER, &POLYGON],
};

fn header(c: &mut Cdr, stamp: Time, frame_id: &str) {
    c.i32(stamp.sec);
    c.u32(stamp.nanosec);
    c.string(frame_id);
}

/// `std_msgs/msg/String`.
pub fn string(data: &str) -> Vec<u8> {
    let mut c = Cdr::default();
    c.string(data);
    c.into_bytes()
}

/// `std_msgs/msg/Float64`.
pub fn float64(data: f64) -> Vec<u8> {
    let mut c = Cdr::default();
    c.f64(data);
    c.into_bytes()
}

/// The joints of one instant, every list in `names` order.
#[derive(Debug, Clone, Copy)]
pub struct Joints<'a> {
    pub names: &'a [&'a str],
    pub positions: &'a [f64],
    pub velocities: &'a [f64],
    pub efforts: &'a [f64],
}

/// `sensor_msgs/msg/JointState`.
pub fn joint_state(stamp: Time, j: Joints<'_>) -> Vec<u8> {
    let mut c = Cdr::default();
    header(&mut c, stamp, "");
    c.strings(j.names);
    c.f64s(j.positions);
    c.f64s(j.velocities);
    c.f64s(j.efforts);
    c.into_bytes()
}

/// One frame relative to its parent: translation (m) and rotation as a
/// unit quaternion `(x, y, z, w)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Transform {
    pub parent: String,
    pub child: String,
    pub translation: [f64; 3],
    pub rotation: [f64; 4],
}

/// `tf2_msgs/msg/TFMessage`, every transform stamped `stamp`.
pub fn tf_message(stamp: Time, transforms: &[Transform]) -> Vec<u8> {
    let mut c = Cdr::default();
    c.sequence(transforms.len());
    for t in transforms {
        header(&mut c, stamp, &t.parent);
        c.string(&t.child);
        for v in t.translation.iter().chain(&t.rotation) {
            c.f64(*v);
        }
    }
    c.into_bytes()
}

/// One point of a trajectory: its joints (accelerations too) and its time
/// from the start.
#[derive(Debug, Clone)]
pub struct TrajectoryPoint {
    pub positions: Vec<f64>,
    pub velocities: Vec<f64>,
    pub accelerations: Vec<f64>,
    pub effort: Vec<f64>,
    pub time_from_start: Time,
}

/// `trajectory_msgs/msg/JointTrajectory`, stamped 0 (start now) with no
/// frame, as the `joint-trajectory` export.
pub fn joint_trajectory(names: &[&str], points: &[TrajectoryPoint]) -> Vec<u8> {
    let mut c = Cdr::default();
    header(&mut c, Time { sec: 0, nanosec: 0 }, "");
    c.strings(names);
    c.sequence(points.len());
    for p in points {
        c.f64s(&p.positions);
        c.f64s(&p.velocities);
        c.f64s(&p.accelerations);
        c.f64s(&p.effort);
        c.i32(p.time_from_start.sec);
        c.u32(p.time_from_start.nanosec);
    }
    c.into_bytes()
}

/// `geometry_msgs/msg/PointStamped`.
pub fn point_stamped(stamp: Time, frame_id: &str, p: [f64; 3]) -> Vec<u8> {
    let mut c = Cdr::default();
    header(&mut c, stamp, frame_id);
    for v in p {
        c.f64(v);
    }
    c.into_bytes()
}

/// `geometry_msgs/msg/PolygonStamped`: its vertices are `float32`, so
/// rounded to the nearest `f32`.
pub fn polygon_stamped(stamp: Time, frame_id: &str, vertices: &[[f64; 3]]) -> Vec<u8> {
    let mut c = Cdr::default();
    header(&mut c, stamp, frame_id);
    c.sequence(vertices.len());
    for p in vertices {
        for v in p {
            c.f32(*v as f32);
        }
    }
    c.into_bytes()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_schema_lists_every_dependency_once_after_its_text() {
        let s = TF_MESSAGE.schema();
        let bar = "=".repeat(80);
        let want = format!(
            "geometry_msgs/TransformStamped[] transforms\n\
             {bar}\nMSG: geometry_msgs/TransformStamped\n{}\
             {bar}\nMSG: std_msgs/Header\n{}\
             {bar}\nMSG: builtin_interfaces/Time\n{}\
             {bar}\nMSG: geometry_msgs/Transform\n{}\
             {bar}\nMSG: geometry_msgs/Vector3\n{}\
             {bar}\nMSG: geometry_msgs/Quaternion\n{}",
            TRANSFORM_STAMPED.text,
            HEADER.text,
            TIME.text,
            TRANSFORM.text,
            VECTOR3.text,
            QUATERNION.text
        );
        assert_eq!(s, want);
        // Header's Time appears once although two types use Header.
        assert_eq!(JOINT_TRAJECTORY.schema().matches("MSG: ").count(), 4);
    }

    #[test]
    fn a_joint_state_is_its_header_then_four_sequences() {
        let got = joint_state(
            Time { sec: 1, nanosec: 5 },
            Joints {
                names: &["k"],
                positions: &[1.0],
                velocities: &[],
                efforts: &[-2.0],
            },
        );
        let want = [
            0, 1, 0, 0, // encapsulation
            1, 0, 0, 0, 5, 0, 0, 0, // stamp
            1, 0, 0, 0, 0, // frame_id ""
            0, 0, 0, // padding to 16
            1, 0, 0, 0, 2, 0, 0, 0, b'k', 0, // name
            0, 0, // padding to 28
            1, 0, 0, 0, // one position
            0, 0, 0, 0, 0, 0, 0xf0, 0x3f, // 1.0 at 32
            0, 0, 0, 0, // no velocity
            1, 0, 0, 0, // one effort
            0, 0, 0, 0, 0, 0, 0, 0xc0, // -2.0 at 48
        ];
        assert_eq!(got, want);
    }

    #[test]
    fn a_polygon_s_vertices_are_float32() {
        let got = polygon_stamped(Time { sec: 0, nanosec: 0 }, "w", &[[0.5, -1.0, 0.1]]);
        let mut want = vec![0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 2, 0, 0, 0, b'w', 0];
        want.extend([0, 0, 1, 0, 0, 0]); // padding to 16, one vertex
        for v in [0.5f32, -1.0, 0.1] {
            want.extend(v.to_le_bytes());
        }
        assert_eq!(got, want);
    }
}
