//! The motion as a ROS 2 recording (docs/ros.md): an MCAP file of ROS 2
//! messages (`ros2msg` schemas, `cdr` messages), so that Foxglove or RViz
//! draw the robot walking from its URDF with the ZMP and the support
//! region beside it, and `ros2 bag play` replays it.
//!
//! Every message is stamped, and logged, at the plan's own time from 0:
//! `/robot_description` (the `urdf` export) and `/joint_trajectory` (the
//! `joint-trajectory` export) once at 0, then at every sample the joint
//! states (the `csv` export's numbers), the TF tree (`world` → `trunk` at
//! the MJCF export's root coordinates, then every joint of the URDF turned
//! by its angle), the ZMP, the hip point, the support region and the
//! stability margin, as the evaluation reports them.

use super::ros::{self, Definition, Joints, TrajectoryPoint, Transform};
use super::trajectory::{nanoseconds, Time};
use super::urdf::Joint;
use super::{generalised_3d, Motion};
use crate::model::error::Result;
use crate::model::terrain::Ground;
use crate::motion::zmp::Region;
use crate::plan::evaluate::Stage;
use crate::plan::spatial::placed_support_polygon;
use crate::plan::walk::Walk;
use mcap::records::MessageHeader;
use mcap::{WriteOptions, Writer};
use std::collections::BTreeMap;
use std::io::Cursor;

pub const FILE: &str = "gaitplan.mcap";

/// The fixed frame every point and the trunk are given in.
pub const WORLD: &str = "world";

/// The topics, each with its message type.
pub const TOPICS: [(&str, &Definition); 8] = [
    ("/robot_description", &ros::STRING),
    ("/joint_trajectory", &ros::JOINT_TRAJECTORY),
    ("/joint_states", &ros::JOINT_STATE),
    ("/tf", &ros::TF_MESSAGE),
    ("/zmp", &ros::POINT_STAMPED),
    ("/com", &ros::POINT_STAMPED),
    ("/support_polygon", &ros::POLYGON_STAMPED),
    ("/margin", &ros::FLOAT64),
];

/// `/robot_description` is latched, as robot_state_publisher offers it:
/// reliable and transient-local, so that a viewer subscribing after the
/// start of `ros2 bag play` still gets the robot (rosbag2's QoS metadata).
const LATCHED: &str = "- history: 1
  depth: 1
  reliability: 1
  durability: 1
  deadline:
    sec: 0
    nsec: 0
  lifespan:
    sec: 0
    nsec: 0
  liveliness: 1
  liveliness_lease_duration:
    sec: 0
    nsec: 0
  avoid_ros_namespace_conventions: false
";

/// The ZMP, the support region and the stability margin at one sample, in
/// `world`.
#[derive(Debug, Clone, PartialEq)]
pub struct Support {
    pub zmp: [f64; 3],
    /// The region's vertices: in 3-D the support polygon (counter-clockwise);
    /// in the sagittal plane the interval `[x_min, x_max]` on the ground
    /// line, its two ends (one when they meet, none when no foot touches).
    pub region: Vec<[f64; 3]>,
    /// The signed distance of the ZMP to the region's boundary (m).
    pub margin: f64,
}

/// A point `along` the sagittal ground from the origin: on a slope the
/// distance along it (docs/model.md §10), elsewhere `x` on the plane
/// `z = z`.
fn on_ground(ground: &Ground, along: f64, z: f64) -> [f64; 3] {
    if ground.is_tilted() {
        [along * ground.cos, 0.0, along * ground.sin]
    } else {
        [along, 0.0, z]
    }
}

fn sagittal(ground: &Ground, zmp: f64, region: Region, z: f64, margin: f64) -> Support {
    let ends = if region.min > region.max {
        Vec::new()
    } else if region.min == region.max {
        vec![on_ground(ground, region.min, z)]
    } else {
        vec![
            on_ground(ground, region.min, z),
            on_ground(ground, region.max, z),
        ]
    };
    Support {
        zmp: on_ground(ground, zmp, z),
        region: ends,
        margin,
    }
}

/// The support at every sample, as the planner measures it: the steady
/// evaluation's series (on stairs its region moves with the ground force),
/// the walk's [`Walk::zmp_and_region`], and in 3-D each sample's support
/// polygon of docs/model.md §11 with the signed distance of its ZMP.
pub fn support(motion: &Motion) -> Result<Vec<Support>> {
    let model = &motion.model;
    let ground = &model.ground;
    match (&motion.spatial, motion.steps) {
        (None, None) => {
            let report = Stage::new(model).evaluate(&motion.hip, true)?;
            let s = report.series.expect("the series was asked for");
            Ok((0..s.t.len())
                .map(|i| {
                    let region = Region {
                        min: s.region_min[i],
                        max: s.region_max[i],
                    };
                    // The steady stage's ZMP on stairs is taken on the rear
                    // tread's plane, `z = 0` step-locally.
                    sagittal(ground, s.zmp_x[i], region, 0.0, s.margin[i])
                })
                .collect())
        }
        (None, Some(steps)) => {
            let walk = Walk::new(model, &motion.hip, steps);
            walk.sample_times()
                .into_iter()
                .zip(&motion.samples)
                .map(|((t, side), s)| {
                    let (_, holds, z_ref) = walk.feet_on(t, side);
                    let (zmp, region) = walk.zmp_and_region(&s.body, &holds, z_ref, None)?;
                    Ok(sagittal(ground, zmp, region, z_ref, region.margin(zmp)))
                })
                .collect()
        }
        (Some(m), _) => Ok(m
            .samples
            .iter()
            .map(|s| {
                let polygon = placed_support_polygon(model, &m.lateral, s);
                // On the ZMP's plane: a patch or a tread at its height, or
                // the slope's plane (its `x` the distance along it).
                let z = s.body.reference();
                let at = |v: [f64; 2]| {
                    let [x, _, z] = on_ground(ground, v[0], z);
                    [x, v[1], z]
                };
                Support {
                    zmp: at(s.zmp),
                    region: polygon.vertices.iter().map(|&v| at(v)).collect(),
                    margin: polygon.signed_distance(s.zmp),
                }
            })
            .collect()),
    }
}

/// The floating root at every sample, as the MJCF export's root
/// coordinates: the hip point `(x, y, z)` and the trunk's yaw, roll and
/// pitch.
pub fn roots(motion: &Motion) -> Vec<[f64; 6]> {
    match &motion.spatial {
        Some(m) => m
            .samples
            .iter()
            .map(|s| {
                let [q, _, _] = generalised_3d(&motion.model, s);
                [q[0], q[1], q[2], q[3], q[4], q[5]]
            })
            .collect(),
        None => motion
            .samples
            .iter()
            .map(|s| {
                let q = s.generalised(&motion.model)[0];
                [q[0], 0.0, q[1], 0.0, 0.0, q[2]]
            })
            .collect(),
    }
}

/// The unit quaternion `(x, y, z, w)` of a turn by `angle` about the unit
/// `axis`.
fn about(axis: [f64; 3], angle: f64) -> [f64; 4] {
    let (s, c) = (0.5 * angle).sin_cos();
    [axis[0] * s, axis[1] * s, axis[2] * s, c]
}

/// The Hamilton product `a b` (`b` first, then `a`).
fn product(a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
    let [ax, ay, az, aw] = a;
    let [bx, by, bz, bw] = b;
    [
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    ]
}

/// The TF tree at one sample: `world` → `trunk` at `root`, then each URDF
/// joint's parent → child, at the joint's origin turned by its angle.
fn transforms(root: [f64; 6], joints: &[Joint], angles: &[[f64; 3]]) -> Vec<Transform> {
    let [x, y, z, yaw, roll, pitch] = root;
    // The MJCF root's hinges in order: yaw about z, roll about x, pitch
    // about −y.
    let trunk = product(
        product(about([0.0, 0.0, 1.0], yaw), about([1.0, 0.0, 0.0], roll)),
        about([0.0, -1.0, 0.0], pitch),
    );
    let mut out = Vec::with_capacity(1 + joints.len());
    out.push(Transform {
        parent: WORLD.into(),
        child: "trunk".into(),
        translation: [x, y, z],
        rotation: trunk,
    });
    for (j, q) in joints.iter().zip(angles) {
        out.push(Transform {
            parent: j.parent.clone(),
            child: j.child.clone(),
            translation: j.origin,
            rotation: about(j.axis, q[0]),
        });
    }
    out
}

/// The MCAP file's bytes: chunked, with the summary, the indexes and the
/// CRCs, uncompressed (no C library to build).
pub fn mcap(motion: &Motion) -> Result<Vec<u8>> {
    let support = support(motion)?;
    let rows = motion.rows();
    let roots = roots(motion);
    let joints = motion.urdf_joints();
    let names = motion.joint_names();
    let mut w = Writer::with_options(
        Cursor::new(Vec::new()),
        WriteOptions::new().profile("ros2").compression(None),
    )
    .expect("an MCAP in memory opens");
    let mut channels = [0u16; TOPICS.len()];
    for (id, (topic, def)) in channels.iter_mut().zip(TOPICS) {
        let schema = w
            .add_schema(def.name, "ros2msg", def.schema().as_bytes())
            .expect("schemas add");
        let mut metadata = BTreeMap::new();
        if topic == "/robot_description" {
            metadata.insert("offered_qos_profiles".to_string(), LATCHED.to_string());
        }
        *id = w
            .add_channel(schema, topic, "cdr", &metadata)
            .expect("channels add");
    }
    let mut sequence = [0u32; TOPICS.len()];
    let mut put = |w: &mut Writer<Cursor<Vec<u8>>>, topic: usize, t: f64, data: Vec<u8>| {
        let time = nanoseconds(t) as u64;
        sequence[topic] += 1;
        let header = MessageHeader {
            channel_id: channels[topic],
            sequence: sequence[topic],
            log_time: time,
            publish_time: time,
        };
        w.write_to_known_channel(&header, &data)
            .expect("messages write to memory");
    };
    put(&mut w, 0, 0.0, ros::string(&motion.urdf()));
    let points: Vec<TrajectoryPoint> = rows
        .iter()
        .map(|r| TrajectoryPoint {
            positions: r.joints.iter().map(|j| j[0]).collect(),
            velocities: r.joints.iter().map(|j| j[1]).collect(),
            accelerations: r.joints.iter().map(|j| j[2]).collect(),
            effort: r.efforts.clone(),
            time_from_start: Time::of(r.time),
        })
        .collect();
    put(&mut w, 1, 0.0, ros::joint_trajectory(names, &points));
    for ((row, root), (s, p)) in rows.iter().zip(&roots).zip(support.iter().zip(&points)) {
        let (t, stamp) = (row.time, Time::of(row.time));
        let state = Joints {
            names,
            positions: &p.positions,
            velocities: &p.velocities,
            efforts: &p.effort,
        };
        put(&mut w, 2, t, ros::joint_state(stamp, state));
        let tf = transforms(*root, &joints, &row.joints);
        put(&mut w, 3, t, ros::tf_message(stamp, &tf));
        put(&mut w, 4, t, ros::point_stamped(stamp, WORLD, s.zmp));
        put(
            &mut w,
            5,
            t,
            ros::point_stamped(stamp, WORLD, [root[0], root[1], root[2]]),
        );
        put(&mut w, 6, t, ros::polygon_stamped(stamp, WORLD, &s.region));
        put(&mut w, 7, t, ros::float64(s.margin));
    }
    w.finish().expect("the summary writes to memory");
    let mut bytes = w.into_inner().into_inner();
    sort_summary(&mut bytes);
    Ok(bytes)
}

/// The MCAP opcodes of a schema, a channel and the footer.
const SCHEMA: u8 = 0x03;
const CHANNEL: u8 = 0x04;
const FOOTER: u8 = 0x02;

/// The mcap writer repeats the schemas and channels in the summary in hash
/// order, so that one plan would give different bytes from run to run:
/// sorted by id within their groups (each group keeps its place and
/// length, so the summary offsets stay right) the file is the same every
/// time, and the footer's summary CRC is computed anew.
fn sort_summary(bytes: &mut [u8]) {
    // Footer: opcode, length, summary start, summary offset start, CRC;
    // then the closing magic.
    let footer = bytes.len() - 8 - (1 + 8 + 20);
    assert_eq!(bytes[footer], FOOTER, "the writer ends in a footer");
    let word = |b: &[u8], at: usize| u64::from_le_bytes(b[at..at + 8].try_into().unwrap());
    let start = word(bytes, footer + 9) as usize;
    let mut at = start;
    while at < footer {
        let op = bytes[at];
        let group = at;
        let mut records = Vec::new();
        while at < footer && bytes[at] == op {
            let end = at + 9 + word(bytes, at + 1) as usize;
            records.push(bytes[at..end].to_vec());
            at = end;
        }
        if op == SCHEMA || op == CHANNEL {
            // Both records open with their u16 id.
            records.sort_by_key(|r| u16::from_le_bytes([r[9], r[10]]));
            bytes[group..at].copy_from_slice(&records.concat());
        }
    }
    let crc = crc32fast::hash(&bytes[start..footer + 9 + 16]);
    bytes[footer + 25..footer + 29].copy_from_slice(&crc.to_le_bytes());
}

#[cfg(test)]
mod tests {
    use super::{about, product};

    #[test]
    fn quaternions_compose_turns_in_order() {
        let close = |a: [f64; 4], b: [f64; 4]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-15);
        let z = [0.0, 0.0, 1.0];
        assert!(close(
            product(about(z, 0.5), about(z, 0.25)),
            about(z, 0.75)
        ));
        // A quarter turn about x, then one about z: x → y → z → x, a third
        // of a turn about (1, 1, 1)/√3.
        let h = std::f64::consts::FRAC_PI_2;
        let q = product(about(z, h), about([1.0, 0.0, 0.0], h));
        assert!(close(q, [0.5; 4]), "{q:?}");
        assert!(!close(
            product(about([1.0, 0.0, 0.0], h), about(z, h)),
            [0.5; 4]
        ));
    }
}
