//! The ROS 2 recording (docs/ros.md), read back with the mcap crate's
//! reader and a CDR decoder of its own: every topic's messages counted,
//! the joint states the CSV's numbers bit for bit, the TF chain putting
//! each knee, ankle and foot where the planner's kinematics puts them, and
//! the ZMP, region and margin those of the planner's evaluation.

use gaitplan::export::{export_json, motion, recording, Format, Motion, Op};
use gaitplan::motion::spatial::Frame;
use gaitplan::plan::evaluate::Stage;
use gaitplan::plan::report::Series;
use gaitplan::plan::spatial::SpatialStage;
use gaitplan::plan::walk::Walk;
use std::collections::BTreeMap;

type V = [f64; 3];
type Q = [f64; 4];

const FIG8: &str = r#"{"preset": "paper-fig8", "hip": {"x_sd": 0.17, "x_ed": 0.325}}"#;
const FIG8_WALK: &str =
    r#"{"preset": "paper-fig8", "hip": {"x_sd": 0.17, "x_ed": 0.325}, "steps": 2}"#;
const LATERAL: &str = r#"{"preset": "paper-fig8",
    "lateral": {"hip_width": 0.18, "foot_width": 0.12, "step_width": 0.24},
    "hip": {"x_sd": 0.17, "x_ed": 0.325, "y_s": -0.04, "y_e": 0.05}}"#;
const LATERAL_WALK: &str = r#"{"preset": "paper-fig8", "steps": 2,
    "lateral": {"hip_width": 0.18, "foot_width": 0.12, "step_width": 0.24},
    "hip": {"x_sd": 0.17, "x_ed": 0.325, "y_s": -0.04, "y_e": 0.05}}"#;

/// A CDR message being read (the encoding of `src/export/cdr.rs`).
struct Cdr<'a> {
    buf: &'a [u8],
    at: usize,
}

impl<'a> Cdr<'a> {
    fn new(buf: &'a [u8]) -> Cdr<'a> {
        assert_eq!(buf[..4], [0, 1, 0, 0], "little-endian CDR");
        Cdr { buf, at: 4 }
    }
    fn take(&mut self, n: usize) -> &'a [u8] {
        while !(self.at - 4).is_multiple_of(n) {
            assert_eq!(self.buf[self.at], 0, "padding is zero");
            self.at += 1;
        }
        let out = &self.buf[self.at..self.at + n];
        self.at += n;
        out
    }
    fn u32(&mut self) -> u32 {
        u32::from_le_bytes(self.take(4).try_into().unwrap())
    }
    fn i32(&mut self) -> i32 {
        i32::from_le_bytes(self.take(4).try_into().unwrap())
    }
    fn f32(&mut self) -> f32 {
        f32::from_le_bytes(self.take(4).try_into().unwrap())
    }
    fn f64(&mut self) -> f64 {
        f64::from_le_bytes(self.take(8).try_into().unwrap())
    }
    fn string(&mut self) -> String {
        let n = self.u32() as usize;
        let bytes = &self.buf[self.at..self.at + n];
        self.at += n;
        assert_eq!(bytes[n - 1], 0, "strings end in NUL");
        String::from_utf8(bytes[..n - 1].to_vec()).unwrap()
    }
    fn f64s(&mut self) -> Vec<f64> {
        (0..self.u32()).map(|_| self.f64()).collect()
    }
    fn strings(&mut self) -> Vec<String> {
        (0..self.u32()).map(|_| self.string()).collect()
    }
    /// `std_msgs/Header`: stamp in ns and frame.
    fn header(&mut self) -> (i64, String) {
        let sec = self.i32() as i64;
        let ns = self.u32() as i64;
        (sec * 1_000_000_000 + ns, self.string())
    }
    fn v3(&mut self) -> V {
        [self.f64(), self.f64(), self.f64()]
    }
    fn done(&self) {
        assert_eq!(self.at, self.buf.len(), "nothing left over");
    }
}

/// One topic's messages: log time (ns) and payload.
type Topics = BTreeMap<String, Vec<(u64, Vec<u8>)>>;

fn recording(body: &str) -> (Topics, mcap::Summary) {
    let out = export_json(Op::Evaluate, Format::Mcap, body.as_bytes()).unwrap();
    assert_eq!(out.files.len(), 1);
    let f = &out.files[0];
    assert_eq!(f.name, "gaitplan.mcap");
    assert_eq!(f.encoding.as_deref(), Some("base64"));
    let bytes = f.bytes();
    assert_eq!(bytes[..8], *mcap::MAGIC);
    let summary = mcap::Summary::read(&bytes).unwrap().expect("a summary");
    let mut topics = Topics::new();
    let mut last = 0;
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let schema = m.channel.schema.as_ref().unwrap();
        assert_eq!(schema.encoding, "ros2msg");
        assert_eq!(m.channel.message_encoding, "cdr");
        assert!(m.log_time >= last, "log times never go back");
        assert_eq!(m.log_time, m.publish_time);
        last = m.log_time;
        topics
            .entry(m.channel.topic.clone())
            .or_default()
            .push((m.log_time, m.data.to_vec()));
    }
    (topics, summary)
}

fn csv(body: &str) -> Vec<Vec<f64>> {
    let out = export_json(Op::Evaluate, Format::Csv, body.as_bytes()).unwrap();
    out.files[0]
        .content
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect()
}

fn ns(t: f64) -> u64 {
    (t * 1e9).round() as u64
}

fn rotate(q: Q, v: V) -> V {
    // v + 2w (u × v) + 2 u × (u × v)
    let [x, y, z, w] = q;
    let cross = |a: V, b: V| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let u = [x, y, z];
    let t = cross(u, v).map(|c| 2.0 * c);
    let s = cross(u, t);
    [0, 1, 2].map(|k| v[k] + w * t[k] + s[k])
}

fn compose(a: Q, b: Q) -> Q {
    let [ax, ay, az, aw] = a;
    let [bx, by, bz, bw] = b;
    [
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    ]
}

/// Every frame of one TF message in `world`: its origin and orientation.
fn frames(data: &[u8], stamp: u64) -> BTreeMap<String, (V, Q)> {
    let mut c = Cdr::new(data);
    let mut parent_of = BTreeMap::new();
    for _ in 0..c.u32() {
        let (t, parent) = c.header();
        assert_eq!(t as u64, stamp);
        let child = c.string();
        let p = c.v3();
        let q = [c.f64(), c.f64(), c.f64(), c.f64()];
        let norm: f64 = q.iter().map(|v| v * v).sum();
        assert!((norm - 1.0).abs() < 1e-14, "unit quaternions");
        parent_of.insert(child, (parent, p, q));
    }
    c.done();
    let mut out = BTreeMap::new();
    out.insert("world".to_string(), ([0.0; 3], [0.0, 0.0, 0.0, 1.0]));
    while out.len() < parent_of.len() + 1 {
        let before = out.len();
        for (child, (parent, p, q)) in &parent_of {
            if out.contains_key(child) {
                continue;
            }
            if let Some(&(o, r)) = out.get(parent) {
                let d = rotate(r, *p);
                out.insert(
                    child.clone(),
                    ([0, 1, 2].map(|k| o[k] + d[k]), compose(r, *q)),
                );
            }
        }
        assert!(out.len() > before, "every frame reaches world");
    }
    out
}

fn close(a: V, b: V, tol: f64) -> bool {
    (0..3).all(|k| (a[k] - b[k]).abs() <= tol)
}

/// The planner's knee, ankle and foot axis `x` of leg `k` at sample `i`,
/// in world coordinates; the sagittal model's `y` is the URDF's leg offset.
fn kinematics(m: &Motion, i: usize, k: usize) -> (V, V, V) {
    match &m.spatial {
        Some(sp) => {
            let b = &sp.samples[i].body;
            let l = &b.legs[k];
            (l.knee.value(), l.ankle.value(), b.foot_frame(k).x.value())
        }
        None => {
            let b = &m.samples[i].body;
            let y = if k == 0 { 0.1 } else { -0.1 };
            let (knee, ankle) = (b.legs[k].knee, b.feet[k].ankle);
            let x = Frame::pitched(b.feet[k].angle).x.value();
            ([knee.x.v, y, knee.z.v], [ankle.x.v, y, ankle.z.v], x)
        }
    }
}

/// The planner's own series of the motion (steady or walk, 2-D or 3-D).
fn series(m: &Motion) -> Series {
    let series = match (&m.spatial, m.steps) {
        (None, None) => Stage::new(&m.model).evaluate(&m.hip, true).unwrap().series,
        (None, Some(n)) => {
            Walk::new(&m.model, &m.hip, n)
                .evaluate(true)
                .unwrap()
                .series
        }
        (Some(s), None) => {
            SpatialStage::new(&m.model, &s.lateral)
                .unwrap()
                .evaluate(&m.hip, &s.sway, true)
                .unwrap()
                .series
        }
        (Some(s), Some(n)) => {
            let walk = Walk::new(&m.model, &m.hip, n);
            SpatialStage::new(&m.model, &s.lateral)
                .unwrap()
                .evaluate_walk(&walk, &walk.sway(&s.sway), true)
                .unwrap()
                .series
        }
    };
    series.unwrap()
}

fn check(body: &str) {
    let m = motion(Op::Evaluate, body.as_bytes()).unwrap();
    let rows = csv(body);
    let n = rows.len();
    let (topics, summary) = recording(body);
    let names = m.joint_names();
    let j = names.len();

    // Counts per topic, in the messages and in the summary's statistics.
    let counts: BTreeMap<&str, usize> = topics.iter().map(|(k, v)| (k.as_str(), v.len())).collect();
    let want: BTreeMap<&str, usize> = recording::TOPICS
        .iter()
        .map(|(t, _)| {
            (
                *t,
                if *t == "/robot_description" || *t == "/joint_trajectory" {
                    1
                } else {
                    n
                },
            )
        })
        .collect();
    assert_eq!(counts, want);
    let stats = summary.stats.as_ref().unwrap();
    assert_eq!(stats.message_count as usize, 2 + 6 * n);
    assert_eq!(stats.channel_count, 8);
    assert!(stats.chunk_count >= 1, "chunked");
    assert!(!summary.chunk_indexes.is_empty(), "indexed");
    for (id, c) in &summary.channels {
        let (_, def) = recording::TOPICS
            .iter()
            .find(|(t, _)| *t == c.topic)
            .unwrap();
        assert_eq!(c.schema.as_ref().unwrap().name, def.name);
        assert_eq!(
            stats.channel_message_counts[id] as usize,
            counts[c.topic.as_str()]
        );
    }
    assert_eq!(stats.message_end_time, ns(rows[n - 1][0]));

    // /robot_description: the URDF export.
    let mut c = Cdr::new(&topics["/robot_description"][0].1);
    assert_eq!(
        c.string(),
        export_json(Op::Evaluate, Format::Urdf, body.as_bytes())
            .unwrap()
            .files[0]
            .content
    );
    c.done();

    // /joint_states: the CSV's angle, velocity and torque columns, bit for bit.
    for (i, ((t, data), row)) in topics["/joint_states"].iter().zip(&rows).enumerate() {
        assert_eq!(*t, ns(row[0]), "sample {i}");
        let mut c = Cdr::new(data);
        let (stamp, frame) = c.header();
        assert_eq!((stamp as u64, frame.as_str()), (*t, ""));
        assert_eq!(c.strings(), names);
        let (p, v, e) = (c.f64s(), c.f64s(), c.f64s());
        c.done();
        for k in 0..j {
            let col = &row[1 + 4 * k..5 + 4 * k];
            assert_eq!(p[k].to_bits(), col[0].to_bits(), "{} at {i}", names[k]);
            assert_eq!(v[k].to_bits(), col[1].to_bits(), "{} at {i}", names[k]);
            assert_eq!(e[k].to_bits(), col[3].to_bits(), "{} at {i}", names[k]);
        }
    }

    // /joint_trajectory: every sample, accelerations too.
    let mut c = Cdr::new(&topics["/joint_trajectory"][0].1);
    assert_eq!(c.header(), (0, String::new()));
    assert_eq!(c.strings(), names);
    assert_eq!(c.u32() as usize, n);
    for row in &rows {
        let q = [c.f64s(), c.f64s(), c.f64s(), c.f64s()];
        for (d, list) in q.iter().enumerate() {
            let col: Vec<u64> = (0..j).map(|k| row[1 + 4 * k + d].to_bits()).collect();
            assert_eq!(list.iter().map(|v| v.to_bits()).collect::<Vec<_>>(), col);
        }
        let t = c.i32() as u64 * 1_000_000_000 + c.u32() as u64;
        assert_eq!(t, ns(row[0]));
    }
    c.done();

    // /tf: the chain puts the knees, ankles and feet where the planner does.
    for (i, (t, data)) in topics["/tf"].iter().enumerate() {
        let f = frames(data, *t);
        assert_eq!(
            f.len(),
            2 + names.len(),
            "world, trunk and a link per joint"
        );
        for (k, side) in ["left", "right"].iter().enumerate() {
            let (knee, ankle, forward) = kinematics(&m, i, k);
            let shin = f[&format!("{side}_shin")];
            let foot = f[&format!("{side}_foot")];
            assert!(
                close(shin.0, knee, 1e-12),
                "{side} knee at {i}: {:?} {knee:?}",
                shin.0
            );
            assert!(
                close(foot.0, ankle, 1e-12),
                "{side} ankle at {i}: {:?} {ankle:?}",
                foot.0
            );
            let x = rotate(foot.1, [1.0, 0.0, 0.0]);
            assert!(
                close(x, forward, 1e-12),
                "{side} foot axis at {i}: {x:?} {forward:?}"
            );
        }
    }

    // /zmp, /support_polygon, /margin: the planner's evaluation at the
    // samples; /com: the hip point.
    let s = series(&m);
    let at = |t: f64| {
        s.t.iter()
            .position(|&u| (u - t).abs() < 1e-9)
            .unwrap_or_else(|| panic!("the series has the sample at {t}"))
    };
    let slope = m.model.ground.is_tilted();
    for (i, row) in rows.iter().enumerate() {
        let k = at(row[0]);
        let point = |topic: &str| {
            let mut c = Cdr::new(&topics[topic][i].1);
            assert_eq!(c.header(), (ns(row[0]) as i64, "world".to_string()));
            let p = c.v3();
            c.done();
            p
        };
        let zmp = point("/zmp");
        let y = if s.zmp_y.is_empty() { 0.0 } else { s.zmp_y[k] };
        if !slope {
            assert!(
                close([zmp[0], zmp[1], 0.0], [s.zmp_x[k], y, 0.0], 1e-12),
                "zmp at {i}"
            );
        }
        let com = point("/com");
        let hip_y = if s.hip_y.is_empty() { 0.0 } else { s.hip_y[k] };
        assert!(
            close(com, [s.hip_x[k], hip_y, s.hip_z[k]], 1e-12),
            "hip at {i}"
        );
        let mut c = Cdr::new(&topics["/margin"][i].1);
        let margin = c.f64();
        c.done();
        assert!(
            (margin - s.margin[k]).abs() < 1e-12,
            "margin at {i}: {margin} {}",
            s.margin[k]
        );
        let mut c = Cdr::new(&topics["/support_polygon"][i].1);
        c.header();
        let vertices: Vec<[f32; 3]> = (0..c.u32()).map(|_| [c.f32(), c.f32(), c.f32()]).collect();
        c.done();
        let want: Vec<[f32; 2]> = if s.region.is_empty() {
            vec![[s.region_min[k] as f32, 0.0], [s.region_max[k] as f32, 0.0]]
        } else {
            s.region[k]
                .iter()
                .map(|v| [v[0] as f32, v[1] as f32])
                .collect()
        };
        if !slope {
            let got: Vec<[f32; 2]> = vertices.iter().map(|v| [v[0], v[1]]).collect();
            assert_eq!(got, want, "region at {i}");
        }
    }
}

#[test]
fn a_sagittal_steady_period_records_every_topic() {
    check(FIG8);
}

#[test]
fn a_sagittal_walk_records_every_topic() {
    check(FIG8_WALK);
}

#[test]
fn a_3d_steady_period_records_every_topic() {
    check(LATERAL);
}

#[test]
fn a_3d_walk_records_every_topic() {
    check(LATERAL_WALK);
}

#[test]
fn a_walk_on_a_slope_records_its_points_on_the_ground() {
    let body = r#"{"preset": "paper-fig8", "steps": 1, "hip": {"x_sd": 0.17, "x_ed": 0.325},
        "terrain": {"kind": "slope", "angle": 0.05}}"#;
    check(body);
    let (topics, _) = recording(body);
    let m = motion(Op::Evaluate, body.as_bytes()).unwrap();
    let g = m.model.ground;
    for (_, data) in &topics["/zmp"] {
        let mut c = Cdr::new(data);
        c.header();
        let p = c.v3();
        // On the slope through the origin: z = x tan α.
        assert!((p[2] - p[0] * g.sin / g.cos).abs() < 1e-12, "{p:?}");
        assert!(p[0] != 0.0);
    }
}

/// The lateral plane on a slope and on stairs (docs/model.md §11): the
/// ZMP and the polygon's corners on the slope's plane, or on the rear
/// tread's plane, which is the CSV's `zmp_z`.
#[test]
fn a_3d_walk_on_a_slope_or_stairs_records_its_points_on_the_zmp_s_plane() {
    let slope = r#"{"preset": "paper-fig7", "lateral": {}, "steps": 1,
        "hip": {"x_sd": 0.17, "x_ed": 0.30}, "terrain": {"kind": "slope", "angle": 0.05}}"#;
    let stairs = r#"{"preset": "paper-fig7", "lateral": {}, "steps": 1,
        "gait": {"hip_height": 0.595}, "hip": {"x_sd": 0.145, "x_ed": 0.28},
        "terrain": {"kind": "stairs", "rise": 0.1}}"#;
    for body in [slope, stairs] {
        check(body);
        let (topics, _) = recording(body);
        let m = motion(Op::Evaluate, body.as_bytes()).unwrap();
        let g = m.model.ground;
        let samples = &m.spatial.as_ref().unwrap().samples;
        assert_eq!(topics["/zmp"].len(), samples.len());
        for ((_, data), s) in topics["/zmp"].iter().zip(samples) {
            let mut c = Cdr::new(data);
            c.header();
            let p = c.v3();
            let z = if g.is_tilted() {
                p[0] * g.sin / g.cos
            } else {
                s.body.reference()
            };
            assert!((p[2] - z).abs() < 1e-12, "{p:?}");
            assert!((p[1] - s.zmp[1]).abs() < 1e-12, "{p:?}");
        }
    }
}

#[test]
fn one_plan_gives_the_same_file_every_time() {
    let bytes = || {
        export_json(Op::Evaluate, Format::Mcap, LATERAL.as_bytes())
            .unwrap()
            .files[0]
            .bytes()
    };
    let first = bytes();
    for _ in 0..4 {
        assert!(bytes() == first, "the same bytes");
    }
}
