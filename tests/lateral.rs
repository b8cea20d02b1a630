//! The lateral plane (docs/model.md §11): the 3-D ZMP, the support polygon,
//! the lateral sway and the spatial legs.

use gaitplan::api::evaluate_json;
use gaitplan::model::error::{Error, Leg};
use gaitplan::model::jet::Jet;
use gaitplan::model::lateral::{
    InertiaOverrides, Lateral, LateralKnots, LateralSpec, LinkOverrides,
};
use gaitplan::model::{HipKnots, Model, Preset, Robot, Sampling};
use gaitplan::motion::foot::{FootState, FootTrajectory, Side};
use gaitplan::motion::hip::HipTrajectory;
use gaitplan::motion::polygon::Polygon;
use gaitplan::motion::spatial::{spatial_joints, spatial_leg, Frame, SpatialLeg, Sums3, Vec3};
use gaitplan::motion::sway::Sway;
use gaitplan::plan::evaluate::evaluate;
use gaitplan::plan::spatial::evaluate_lateral;
use serde_json::Value;
use std::f64::consts::FRAC_PI_2;

fn model(preset: Preset) -> Model {
    Model::new(Robot::default(), preset.gait(), Sampling::default()).unwrap()
}

fn lateral(model: &Model, overrides: LinkOverrides) -> Lateral {
    Lateral::new(&model.robot, LateralSpec::default(), overrides).unwrap()
}

fn json(body: &str) -> Value {
    serde_json::to_value(evaluate_json(body.as_bytes()).unwrap()).unwrap()
}

fn close(got: &Value, want: f64, tol: f64, what: &str) {
    let g = got.as_f64().unwrap_or_else(|| panic!("{what}: {got}"));
    assert!((g - want).abs() <= tol, "{what}: {g} vs {want}");
}

const CHECK: &str = r#"{"preset": "paper-fig8",
    "lateral": {"hip_width": 0.2, "foot_width": 0.1, "step_width": 0.2},
    "sampling": {"dt": 0.005, "contact_tolerance": 0.001},
    "hip": {"x_sd": 0.17, "x_ed": 0.325, "y_s": YS, "y_e": YE}}"#;

#[test]
fn check_d_sways_onto_the_stance_foot() {
    let r = json(&CHECK.replace("YS", "-0.025").replace("YE", "0.03"));
    let m = &r["margin"];
    close(&m["min"], 0.024181656, 1e-6, "min");
    close(&m["min_time"], 0.9, 1e-6, "min_time");
    assert_eq!(m["min_kind"], "phase_boundary_left");
    close(&m["mean"], 0.044670408, 1e-6, "mean");
    close(&m["sagittal_min"], 0.088811948, 1e-6, "sagittal_min");
    close(&m["lateral_min"], 0.024181656, 1e-6, "lateral_min");
    close(&m["friction_required"], 0.216480135, 1e-6, "friction");
}

#[test]
fn check_e_without_sway_the_zmp_leaves_the_foot_sideways() {
    let r = json(&CHECK.replace("YS", "0").replace("YE", "0"));
    let m = &r["margin"];
    close(&m["sagittal_min"], 0.088155900, 1e-6, "sagittal_min");
    close(&m["min"], -0.055124470, 1e-6, "min");
    close(&m["lateral_min"], -0.055124470, 1e-6, "lateral_min");
    close(&m["min_time"], 0.57, 1e-6, "min_time");
    assert_eq!(m["min_kind"], "sample");
    // ... and the sagittal margin is exactly the sagittal model's.
    let planar = evaluate(
        &model(Preset::PaperFig8),
        HipKnots {
            x_sd: 0.17,
            x_ed: 0.325,
        },
        false,
    )
    .unwrap();
    close(
        &m["sagittal_min"],
        planar.margin.min,
        1e-12,
        "sagittal = §7",
    );
}

#[test]
fn without_sway_the_sagittal_numbers_are_the_planar_models() {
    for preset in [Preset::PaperFig7, Preset::PaperFig8] {
        let m = model(preset);
        let l = lateral(&m, LinkOverrides::default());
        for (x_sd, x_ed) in [(0.12, 0.33), (0.17, 0.3), (0.2, 0.3)] {
            let hip = HipKnots { x_sd, x_ed };
            let flat = evaluate(&m, hip, true).unwrap();
            let still = LateralKnots { y_s: 0.0, y_e: 0.0 };
            let spatial = evaluate_lateral(&m, &l, hip, still, true).unwrap();
            assert!((spatial.margin.sagittal_min.unwrap() - flat.margin.min).abs() < 1e-12);
            let (a, b) = (flat.series.unwrap(), spatial.series.unwrap());
            for i in 0..a.t.len() {
                assert!((a.zmp_x[i] - b.zmp_x[i]).abs() < 1e-12, "{preset:?} {i}");
                assert!((a.region_min[i] - b.region_min[i]).abs() < 1e-15);
                assert!((a.region_max[i] - b.region_max[i]).abs() < 1e-15);
                let pairs = [
                    (&a.joints.left_hip, &b.joints.left_hip),
                    (&a.joints.left_knee, &b.joints.left_knee),
                    (&a.joints.left_ankle, &b.joints.left_ankle),
                    (&a.joints.right_hip, &b.joints.right_hip),
                    (&a.joints.right_knee, &b.joints.right_knee),
                    (&a.joints.right_ankle, &b.joints.right_ankle),
                    (&a.joint_velocities.left_knee, &b.joint_velocities.left_knee),
                    (
                        &a.joint_accelerations.right_hip,
                        &b.joint_accelerations.right_hip,
                    ),
                ];
                for (p, q) in pairs {
                    assert!(
                        (p[i] - q[i]).abs() < 1e-9,
                        "{preset:?} {i}: {} {}",
                        p[i],
                        q[i]
                    );
                }
                for v in [
                    &b.joints.left_hip_yaw,
                    &b.joints.left_hip_roll,
                    &b.joints.left_ankle_roll,
                    &b.joints.right_hip_yaw,
                    &b.joints.right_hip_roll,
                    &b.joints.right_ankle_roll,
                ] {
                    assert!(v[i].abs() < 1e-12, "{i}: {}", v[i]);
                }
                assert_eq!(b.hip_y[i], 0.0);
            }
        }
    }
}

/// Anisotropic inertias for the thighs and shins, so that the gyroscopic
/// term `ω × Iω` and the rotated inertia matter.
fn anisotropic() -> LinkOverrides {
    let o = |roll, yaw| InertiaOverrides {
        roll: Some(roll),
        yaw: Some(yaw),
    };
    LinkOverrides {
        trunk: o(0.9, 0.4),
        thigh: o(0.25, 0.03),
        shin: o(0.11, 0.015),
        foot: o(0.004, 0.012),
    }
}

/// Both feet at step-local `t` of step 0 (left rear, right front), with the
/// right foot one step on.
fn feet_at(m: &Model, feet: &FootTrajectory, t: f64) -> [FootState; 2] {
    let left = feet.state(t, Side::Right);
    let mut right = feet.state(t + m.gait.step_period, Side::Right);
    right.ankle.x = right.ankle.x - Jet::constant(m.gait.step_length);
    [left, right]
}

/// The bodies of the robot at one instant: (mass, centre of mass, frame,
/// inertia) for the trunk, both thighs, shins and feet.
fn bodies(
    m: &Model,
    l: &Lateral,
    hip: [Jet; 2],
    feet: [(FootState, f64); 2],
) -> Vec<(f64, Vec3, Frame, [f64; 3])> {
    let r = &m.robot;
    let z_h = Jet::constant(m.gait.hip_height);
    let reach = r.trunk.com_ratio * r.trunk.length;
    let th = m.gait.trunk_angle;
    let trunk = Vec3::new(
        hip[0] + Jet::constant(reach * th.cos()),
        hip[1],
        Jet::constant(m.gait.hip_height + reach * th.sin()),
    );
    let i = &l.inertias;
    let mut out = vec![(
        r.trunk.mass,
        trunk,
        Frame::pitched(Jet::constant(th - FRAC_PI_2)),
        i.trunk.diagonal(),
    )];
    for (k, (foot, y)) in feet.into_iter().enumerate() {
        let side = if k == 0 { Leg::Left } else { Leg::Right };
        let offset = if y > 0.0 { 0.5 } else { -0.5 } * l.hip_width;
        let joint = Vec3::new(hip[0], hip[1] + Jet::constant(offset), z_h);
        let ankle = Vec3::new(foot.ankle.x, Jet::constant(y), foot.ankle.z);
        let leg = spatial_leg(r, joint, ankle, foot.angle, side, 0.0).unwrap();
        out.push((r.thigh.mass, leg.thigh_com, leg.thigh, i.thigh.diagonal()));
        out.push((r.shin.mass, leg.shin_com, leg.shin, i.shin.diagonal()));
        let c = foot.com(&r.foot);
        out.push((
            r.foot.mass,
            Vec3::new(c.x, Jet::constant(y), c.z),
            Frame::pitched(foot.angle),
            i.foot.diagonal(),
        ));
    }
    out
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// The ZMP from docs/model.md §11's sums over `bodies`.
fn zmp_of(bodies: &[(f64, Vec3, Frame, [f64; 3])], g: f64) -> [f64; 2] {
    let mut s = Sums3::default();
    for (m, c, f, i) in bodies {
        let inertia = gaitplan::model::lateral::Inertia3 {
            roll: i[0],
            pitch: i[1],
            yaw: i[2],
        };
        s.add(*m, c, f.momentum_rate(&inertia), g);
    }
    s.zmp()
}

/// Total linear and angular momentum about the world origin, from positions,
/// velocities and angular velocities only (no accelerations).
fn momentum(bodies: &[(f64, Vec3, Frame, [f64; 3])]) -> ([f64; 3], [f64; 3]) {
    let (mut p, mut h) = ([0.0; 3], [0.0; 3]);
    for (m, c, f, i) in bodies {
        let v = c.rate();
        let r = f.matrix();
        let w = f.omega();
        // I^w ω = R I Rᵀ ω
        let wl = [0, 1, 2].map(|a| (0..3).map(|b| r[b][a] * w[b]).sum::<f64>());
        let iw: Vec<f64> = (0..3)
            .map(|a| (0..3).map(|b| r[a][b] * i[b] * wl[b]).sum())
            .collect();
        let lin = cross(c.value(), v);
        for k in 0..3 {
            p[k] += m * v[k];
            h[k] += m * lin[k] + iw[k];
        }
    }
    (p, h)
}

#[test]
fn zmp_equals_a_newton_euler_ground_wrench_with_anisotropic_inertias() {
    for preset in [Preset::PaperFig7, Preset::PaperFig8] {
        let m = model(preset);
        let l = lateral(&m, anisotropic());
        let hip = HipKnots {
            x_sd: 0.15,
            x_ed: 0.31,
        };
        let knots = LateralKnots {
            y_s: -0.03,
            y_e: 0.04,
        };
        let feet = FootTrajectory::new(&m.robot, &m.gait);
        let x_h = HipTrajectory::two_knot(&m.gait, hip);
        let y_h = Sway::two_knot(&m.gait, knots);
        let w = 0.5 * l.step_width;
        let at = |t: f64| {
            let [a, b] = feet_at(&m, &feet, t);
            bodies(&m, &l, [x_h.eval(t), y_h.eval(t)], [(a, w), (b, -w)])
        };
        let report = evaluate_lateral(&m, &l, hip, knots, true).unwrap();
        let series = report.series.unwrap();
        let g = m.robot.gravity;
        let total: f64 = at(0.3).iter().map(|b| b.0).sum();
        for i in [4usize, 20, 30, 60, 90, 130, 170] {
            let t = series.t[i];
            let zmp = zmp_of(&at(t), g);
            // Same bodies, the library's own sums.
            assert!((zmp[0] - series.zmp_x[i]).abs() < 1e-12, "{t}");
            assert!((zmp[1] - series.zmp_y[i]).abs() < 1e-12, "{t}");
            // Newton–Euler: the ground wrench is the rate of total momentum
            // (central differences of momenta built from velocities only)
            // less gravity's; the ZMP is where its horizontal moment vanishes.
            let h = 1e-5;
            let (p0, h0) = momentum(&at(t - h));
            let (p1, h1) = momentum(&at(t + h));
            let com: [f64; 3] = {
                let b = at(t);
                [0, 1, 2].map(|k| {
                    b.iter()
                        .map(|(mass, pos, _, _)| mass * pos.value()[k])
                        .sum::<f64>()
                        / total
                })
            };
            let fz = (p1[2] - p0[2]) / (2.0 * h) + total * g;
            let gravity_moment = cross(com, [0.0, 0.0, total * g]);
            let mx = (h1[0] - h0[0]) / (2.0 * h) + gravity_moment[0];
            let my = (h1[1] - h0[1]) / (2.0 * h) + gravity_moment[1];
            let (px, py) = (-my / fz, mx / fz);
            assert!(
                (px - zmp[0]).abs() < 1e-6,
                "{preset:?} {t}: x {px} vs {}",
                zmp[0]
            );
            assert!(
                (py - zmp[1]).abs() < 1e-6,
                "{preset:?} {t}: y {py} vs {}",
                zmp[1]
            );
        }
    }
}

#[test]
fn a_static_pose_puts_the_zmp_under_the_centre_of_mass() {
    let m = model(Preset::PaperFig7);
    let l = lateral(&m, anisotropic());
    let foot = |x: f64| FootState {
        ankle: gaitplan::model::jet::Jet2::new(Jet::constant(x), Jet::constant(0.1)),
        angle: Jet::constant(0.0),
        phase: gaitplan::motion::foot::FootPhase::RestBefore,
    };
    let b = bodies(
        &m,
        &l,
        [Jet::constant(0.07), Jet::constant(0.04)],
        [(foot(0.0), 0.1), (foot(0.2), -0.1)],
    );
    let total: f64 = b.iter().map(|x| x.0).sum();
    let com = [0, 1].map(|k| b.iter().map(|x| x.0 * x.1.value()[k]).sum::<f64>() / total);
    let zmp = zmp_of(&b, m.robot.gravity);
    assert!((zmp[0] - com[0]).abs() < 1e-14 && (zmp[1] - com[1]).abs() < 1e-14);
}

#[test]
fn the_next_step_is_this_one_mirrored() {
    let m = model(Preset::PaperFig7);
    let l = lateral(&m, anisotropic());
    let knots = LateralKnots {
        y_s: -0.02,
        y_e: 0.035,
    };
    let feet = FootTrajectory::new(&m.robot, &m.gait);
    let x_h = HipTrajectory::two_knot(
        &m.gait,
        HipKnots {
            x_sd: 0.16,
            x_ed: 0.3,
        },
    );
    let y_h = Sway::two_knot(&m.gait, knots);
    let (tc, d, w) = (m.gait.step_period, m.gait.step_length, 0.5 * l.step_width);
    for i in 1..90 {
        let t = i as f64 * 0.01 + 0.0007;
        let [rear, front] = feet_at(&m, &feet, t);
        let here = zmp_of(
            &bodies(&m, &l, [x_h.eval(t), y_h.eval(t)], [(rear, w), (front, -w)]),
            m.robot.gravity,
        );
        // Step 1: the right foot is the rear one, the left the front one,
        // everything one step on; the sway is y_h(t + T_c).
        let shift = |mut f: FootState| {
            f.ankle.x = f.ankle.x + Jet::constant(d);
            f
        };
        let mut x1 = x_h.eval(t);
        x1.v += d;
        let next = zmp_of(
            &bodies(
                &m,
                &l,
                [x1, y_h.eval(t + tc)],
                [(shift(front), w), (shift(rear), -w)],
            ),
            m.robot.gravity,
        );
        assert!((next[0] - here[0] - d).abs() < 1e-12, "{t}");
        assert!(
            (next[1] + here[1]).abs() < 1e-12,
            "{t}: {} {}",
            next[1],
            here[1]
        );
    }
}

fn solve(hip: [f64; 3], ankle: [f64; 3], pitch: f64) -> SpatialLeg {
    let r = Robot::default();
    let t = Jet::new(0.3, 1.0, 0.0);
    let moving = |p: [f64; 3], s: f64| {
        Vec3::new(
            Jet::constant(p[0]) + (t * 2.0).sin() * s,
            Jet::constant(p[1]) + (t * 3.0).cos() * s,
            Jet::constant(p[2]),
        )
    };
    spatial_leg(
        &r,
        moving(hip, 0.02),
        moving(ankle, 0.01),
        Jet::constant(pitch) + (t * 1.5).sin() * 0.1,
        Leg::Left,
        0.3,
    )
    .unwrap()
}

#[test]
fn knee_axis_and_joint_decompositions() {
    let mat = |f: &Frame| f.matrix();
    let mul = |a: [[f64; 3]; 3], b: [[f64; 3]; 3]| {
        [0, 1, 2].map(|i| [0, 1, 2].map(|j| (0..3).map(|k| a[i][k] * b[k][j]).sum::<f64>()))
    };
    let rx = |q: f64| {
        [
            [1.0, 0.0, 0.0],
            [0.0, q.cos(), -q.sin()],
            [0.0, q.sin(), q.cos()],
        ]
    };
    let ry = |q: f64| {
        [
            [q.cos(), 0.0, q.sin()],
            [0.0, 1.0, 0.0],
            [-q.sin(), 0.0, q.cos()],
        ]
    };
    let rz = |q: f64| {
        [
            [q.cos(), -q.sin(), 0.0],
            [q.sin(), q.cos(), 0.0],
            [0.0, 0.0, 1.0],
        ]
    };
    let trunk = Frame::pitched(Jet::constant(0.12));
    for (hip, ankle, pitch) in [
        ([0.1, 0.14, 0.75], [0.0, 0.08, 0.12], 0.0),
        ([0.3, -0.05, 0.72], [0.05, 0.1, 0.15], -0.35),
        ([-0.1, 0.2, 0.7], [0.1, 0.02, 0.1], 0.2),
    ] {
        let leg = solve(hip, ankle, pitch);
        let foot_pitch = pitch + (0.3f64 * 1.5).sin() * 0.1;
        let foot = Frame::pitched(Jet::constant(foot_pitch));
        let k = leg.axis.value();
        let u = [foot_pitch.cos(), 0.0, foot_pitch.sin()];
        let line = (leg.hip - leg.ankle).value();
        let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        assert!(dot(k, u).abs() < 1e-14 && dot(k, line).abs() < 1e-14);
        assert!(k[1] > 0.0 && (dot(k, k) - 1.0).abs() < 1e-14);
        // The links keep their lengths and the knee bends forward.
        let r = Robot::default();
        let thigh = (leg.hip - leg.knee).value();
        let shin = (leg.knee - leg.ankle).value();
        assert!((dot(thigh, thigh).sqrt() - r.thigh.length).abs() < 1e-12);
        assert!((dot(shin, shin).sqrt() - r.shin.length).abs() < 1e-12);
        let j = spatial_joints(&trunk, &leg, &foot);
        assert!(j.knee.v > 0.0);
        assert!(j.hip_roll.v.abs() <= FRAC_PI_2);
        let close = |a: [[f64; 3]; 3], b: [[f64; 3]; 3]| {
            for i in 0..3 {
                for c in 0..3 {
                    assert!((a[i][c] - b[i][c]).abs() < 1e-12, "{a:?} vs {b:?}");
                }
            }
        };
        let hip_rot = mul(mul(rz(j.hip_yaw.v), rx(j.hip_roll.v)), ry(-j.hip.v));
        close(mul(mat(&trunk), hip_rot), mat(&leg.thigh));
        close(mul(mat(&leg.thigh), ry(j.knee.v)), mat(&leg.shin));
        let ankle_rot = mul(ry(-j.ankle.v), rx(j.ankle_roll.v));
        close(mul(mat(&leg.shin), ankle_rot), mat(&foot));
        // The joint angles' rates are those of the decomposition.
        let h = 1e-6;
        let at = |s: f64| {
            let t = Jet::constant(0.3 + s);
            let moving = |p: [f64; 3], a: f64| {
                Vec3::new(
                    Jet::constant(p[0]) + (t * 2.0).sin() * a,
                    Jet::constant(p[1]) + (t * 3.0).cos() * a,
                    Jet::constant(p[2]),
                )
            };
            let q = Jet::constant(pitch) + (t * 1.5).sin() * 0.1;
            let l = spatial_leg(
                &r,
                moving(hip, 0.02),
                moving(ankle, 0.01),
                q,
                Leg::Left,
                0.0,
            )
            .unwrap();
            spatial_joints(&trunk, &l, &Frame::pitched(q))
        };
        let (a, b) = (at(-h), at(h));
        for (jet, lo, hi) in [
            (j.hip_roll, a.hip_roll.v, b.hip_roll.v),
            (j.hip_yaw, a.hip_yaw.v, b.hip_yaw.v),
            (j.ankle_roll, a.ankle_roll.v, b.ankle_roll.v),
            (j.knee, a.knee.v, b.knee.v),
        ] {
            let fd = (hi - lo) / (2.0 * h);
            assert!((jet.d - fd).abs() < 1e-6, "{} vs {fd}", jet.d);
        }
    }
}

#[test]
fn signed_distance_on_hand_made_polygons() {
    let square = Polygon::hull(&[[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]]);
    // Inside: the nearest edge.
    assert!((square.signed_distance([0.5, 0.4]) - 0.4).abs() < 1e-15);
    assert!((square.signed_distance([1.8, 0.5]) - 0.2).abs() < 1e-15);
    // Outside near an edge: minus the distance to it.
    assert!((square.signed_distance([1.0, -0.3]) + 0.3).abs() < 1e-15);
    // Outside near a vertex: minus the distance to the vertex.
    assert!((square.signed_distance([2.3, 1.4]) + 0.5).abs() < 1e-15);
    // On the boundary.
    assert_eq!(square.signed_distance([2.0, 0.5]), 0.0);
    // A segment (one toe edge): minus the distance to it, 0 on it.
    let edge = Polygon::hull(&[[0.3, -0.05], [0.3, 0.05]]);
    assert_eq!(edge.vertices.len(), 2);
    assert!((edge.signed_distance([0.4, 0.0]) + 0.1).abs() < 1e-15);
    assert!((edge.signed_distance([0.3, 0.08]) + 0.03).abs() < 1e-15);
    assert!(edge.signed_distance([0.3, 0.01]).abs() < 1e-15);
    // A point.
    let dot = Polygon::hull(&[[1.0, 1.0]]);
    assert!((dot.signed_distance([1.3, 1.4]) + 0.5).abs() < 1e-15);
    // A triangle with an obtuse vertex.
    let tri = Polygon::hull(&[[0.0, 0.0], [4.0, 0.0], [1.0, 1.0]]);
    assert_eq!(tri.vertices, vec![[0.0, 0.0], [4.0, 0.0], [1.0, 1.0]]);
    assert!((tri.signed_distance([1.0, 1.5]) + 0.5).abs() < 1e-15);
    assert!(tri.signed_distance([1.0, 0.2]) > 0.0);
}

#[test]
fn support_polygons_are_the_sole_corners() {
    let r = json(
        r#"{"preset": "paper-fig7", "lateral": {}, "hip": {"x_sd": 0.15, "x_ed": 0.3},
            "output": {"series": true}}"#,
    );
    let s = &r["series"];
    let region = s["region"].as_array().unwrap();
    assert_eq!(region.len(), 181);
    // Single support on the right (front) foot, flat: its four corners.
    let single: Vec<[f64; 2]> = serde_json::from_value(region[90].clone()).unwrap();
    let want = [[0.4, -0.15], [0.63, -0.15], [0.63, -0.05], [0.4, -0.05]];
    assert_eq!(single.len(), 4);
    for (a, b) in single.iter().zip(want) {
        assert!((a[0] - b[0]).abs() < 1e-12 && (a[1] - b[1]).abs() < 1e-12);
    }
    // Default sway: y_h(0) = +W/8 (still over the rear, left foot).
    close(&s["hip_y"][0], 0.025, 1e-15, "hip_y(0)");
    close(&s["hip_y"][36], -0.025, 1e-15, "hip_y(T_d)");
    for key in ["zmp_y", "hip_y"] {
        assert_eq!(s[key].as_array().unwrap().len(), 181);
    }
    for joint in ["left_hip_yaw", "left_hip_roll", "right_ankle_roll"] {
        assert_eq!(s["joints"][joint].as_array().unwrap().len(), 181);
    }
}

#[test]
fn bad_lateral_input_names_the_field() {
    let field = |body: &str| match evaluate_json(body.as_bytes()) {
        Err(e @ Error::InvalidField { .. }) => e.field_name().unwrap().to_string(),
        other => panic!("{body}: {other:?}"),
    };
    let hip = r#""hip": {"x_sd": 0.15, "x_ed": 0.3}"#;
    let with = |lat: &str| format!(r#"{{"lateral": {lat}, {hip}}}"#);
    assert_eq!(field(&with(r#"{"hip_width": -0.2}"#)), "lateral.hip_width");
    assert_eq!(field(&with(r#"{"foot_width": 0}"#)), "lateral.foot_width");
    assert_eq!(
        field(&with(r#"{"step_width": 0.05}"#)),
        "lateral.step_width"
    );
    assert_eq!(field(&with(r#"{"hip_width": 0.05}"#)), "lateral.step_width");
    assert_eq!(field(&with(r#"{"width": 0.2}"#)), "lateral.width");
    assert_eq!(
        field(r#"{"hip": {"x_sd": 0.15, "x_ed": 0.3, "y_s": 0.01, "y_e": 0.0}}"#),
        "hip.y_s"
    );
    assert_eq!(
        field(r#"{"hip": {"x_sd": 0.15, "x_ed": 0.3, "y_e": 0.0}}"#),
        "hip.y_e"
    );
    assert_eq!(
        field(&format!(
            r#"{{"lateral": {{}}, "terrain": {{"kind": "slope", "angle": 0.5}}, {hip}}}"#
        )),
        "terrain.angle"
    );
    assert_eq!(
        field(&format!(
            r#"{{"robot": {{"thigh": {{"inertia_roll": -1}}}}, {hip}}}"#
        )),
        "robot.thigh.inertia_roll"
    );
    // Whole walks in 3-D check `steps` as the sagittal ones.
    assert_eq!(
        field(&format!(r#"{{"lateral": {{}}, "steps": 0, {hip}}}"#)),
        "steps"
    );
    assert_eq!(
        field(&format!(
            r#"{{"lateral": {{}}, "steps": 3, "terrain": {{"kind": "stairs", "rise": 0.5}}, {hip}}}"#
        )),
        "terrain.rise"
    );
    // A level terrain given explicitly is fine, and so are stairs.
    json(&format!(
        r#"{{"lateral": {{}}, "steps": 3, "terrain": {{"kind": "stairs", "rise": 0.05}}, {hip}}}"#
    ));
    json(&format!(
        r#"{{"lateral": {{}}, "terrain": {{"kind": "level"}}, {hip}}}"#
    ));
}

fn plan_of(body: &str) -> Value {
    serde_json::to_value(gaitplan::api::plan_answer_json(body.as_bytes()).unwrap()).unwrap()
}

#[test]
fn the_decoupled_plan_grids_sagittal_then_lateral() {
    let p = plan_of(
        r#"{"preset": "paper-fig8", "lateral": {}, "search": {"resolution": 0.01, "map": true}}"#,
    );
    let s = &p["search"];
    assert_eq!(s["evaluated"], 26 * 26);
    assert_eq!(s["lateral"]["evaluated"], 21 * 21);
    // Stage 1's best is the largest sagittal_min of its map (first on ties).
    let best = |map: &Value| {
        let mut b: Option<(f64, usize, usize)> = None;
        for (i, row) in map.as_array().unwrap().iter().enumerate() {
            for (j, m) in row.as_array().unwrap().iter().enumerate() {
                if let Some(m) = m.as_f64() {
                    if b.is_none_or(|(v, _, _)| m > v) {
                        b = Some((m, i, j));
                    }
                }
            }
        }
        b.unwrap()
    };
    let (_, i, j) = best(&s["map"]["margin"]);
    assert_eq!(p["hip"]["x_sd"], s["map"]["x_sd"][i]);
    assert_eq!(p["hip"]["x_ed"], s["map"]["x_ed"][j]);
    let (lat, k, l) = best(&s["lateral"]["map"]["margin"]);
    assert_eq!(p["hip"]["y_s"], s["lateral"]["map"]["y_s"][k]);
    assert_eq!(p["hip"]["y_e"], s["lateral"]["map"]["y_e"][l]);
    assert_eq!(p["margin"]["lateral_min"].as_f64().unwrap(), lat);
    // The answer's report is evaluate's at the best point.
    let h = &p["hip"];
    let e = json(&format!(
        r#"{{"preset": "paper-fig8", "lateral": {{}}, "hip": {{"x_sd": {}, "x_ed": {},
            "y_s": {}, "y_e": {}}}}}"#,
        h["x_sd"], h["x_ed"], h["y_s"], h["y_e"]
    ));
    assert_eq!(e["margin"], p["margin"]);
    // Bad lateral ranges name their field; x knots are searched, not given.
    for (body, field) in [
        (
            r#"{"lateral": {}, "search": {"y_s": [0.1, -0.1]}}"#,
            "search.y_s",
        ),
        (r#"{"search": {"y_e": [-0.1, 0.1]}}"#, "search.y_e"),
        (r#"{"lateral": {}, "hip": {"x_sd": 0.1}}"#, "hip.x_sd"),
        (r#"{"hip": {"y_s": 0.01}}"#, "hip.y_s"),
        (
            r#"{"lateral": {}, "search": {"heel_off_delay": [0.05, 0.0, 0.01]}}"#,
            "search.heel_off_delay",
        ),
    ] {
        match gaitplan::api::plan_answer_json(body.as_bytes()) {
            Err(e @ Error::InvalidField { .. }) => {
                assert_eq!(e.field_name(), Some(field), "{body}")
            }
            other => panic!("{body}: {other:?}"),
        }
    }
}

/// With `search.heel_off_delay` the decoupled 3-D search runs on every
/// delay's stage: the answer is the 3-D plan of the delay with the largest
/// 3-D margin (ties to the earliest), the delay is reported, the counts add
/// up over the delays, and a walk or an export is that delay's.
#[test]
fn the_3d_plan_searches_the_heel_off_delay_too() {
    let base = r#""preset": "paper-fig8", "lateral": {}, "search": {"resolution": 0.02"#;
    let delays = [0.0, 0.02, 0.04];
    let searched = plan_of(&format!(
        r#"{{{base}, "heel_off_delay": [0, 0.04, 0.02]}}}}"#
    ));
    let alone: Vec<Value> = delays
        .iter()
        .map(|d| {
            plan_of(&format!(
                r#"{{{base}}}, "gait": {{"heel_off_delay": {d}}}}}"#
            ))
        })
        .collect();
    let margins: Vec<f64> = alone
        .iter()
        .map(|p| p["margin"]["min"].as_f64().unwrap())
        .collect();
    let k = (0..delays.len()).fold(0, |b, k| if margins[k] > margins[b] { k } else { b });
    assert_eq!(searched["hip"]["heel_off_delay"], delays[k], "{margins:?}");
    let mut hip = searched["hip"].clone();
    hip.as_object_mut().unwrap().remove("heel_off_delay");
    assert_eq!(hip, alone[k]["hip"]);
    assert_eq!(searched["margin"], alone[k]["margin"]);
    assert_eq!(searched["actuators"], alone[k]["actuators"]);
    for count in ["evaluated", "infeasible"] {
        let sum = |at: &dyn Fn(&Value) -> &Value| -> u64 {
            alone.iter().map(|p| at(p).as_u64().unwrap()).sum()
        };
        assert_eq!(
            searched["search"][count].as_u64().unwrap(),
            sum(&|p| &p["search"][count])
        );
        assert_eq!(
            searched["search"]["lateral"][count].as_u64().unwrap(),
            sum(&|p| &p["search"]["lateral"][count])
        );
    }
    // Without the search, no delay is reported and nothing else changes.
    assert!(alone[0]["hip"].get("heel_off_delay").is_none());
    // The walk is the chosen delay's.
    let walk = |body: String| plan_of(&body)["walk"].clone();
    assert_eq!(
        walk(format!(
            r#"{{{base}, "heel_off_delay": [0, 0.04, 0.02]}}, "steps": 2}}"#
        )),
        walk(format!(
            r#"{{{base}}}, "gait": {{"heel_off_delay": {}}}, "steps": 2}}"#,
            delays[k]
        ))
    );
    // So is the export.
    let export = |body: String| {
        gaitplan::export::export_json(
            gaitplan::export::Op::Plan,
            gaitplan::export::Format::Csv,
            body.as_bytes(),
        )
        .unwrap()
    };
    assert_eq!(
        export(format!(
            r#"{{{base}, "heel_off_delay": [0, 0.04, 0.02]}}}}"#
        )),
        export(format!(
            r#"{{{base}}}, "gait": {{"heel_off_delay": {}}}}}"#,
            delays[k]
        ))
    );
}

/// The decoupled 5 mm plans of both presets (the README's table).
#[test]
#[ignore = "prints the results table; a few seconds"]
fn decoupled_plan_table() {
    for preset in ["paper-fig7", "paper-fig8"] {
        let p = plan_of(&format!(r#"{{"preset": "{preset}", "lateral": {{}}}}"#));
        println!(
            "{preset}: hip {} margin {:.4} mm sagittal {:.4} lateral {:.4}",
            p["hip"],
            p["margin"]["min"].as_f64().unwrap() * 1e3,
            p["margin"]["sagittal_min"].as_f64().unwrap() * 1e3,
            p["margin"]["lateral_min"].as_f64().unwrap() * 1e3
        );
    }
}
