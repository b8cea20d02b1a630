//! Joint torques in 3-D (docs/model.md §11, "Joint torques in 3-D"): the
//! spatial Newton–Euler of the 6-DoF legs against the sagittal model, the
//! whole ground wrench of the ZMP sums, the moments of everything below each
//! joint, and the power balance.

use gaitplan::api::evaluate_json;
use gaitplan::model::lateral::{
    InertiaOverrides, Lateral, LateralKnots, LateralSpec, LinkOverrides,
};
use gaitplan::model::{HipKnots, Model, Preset, Robot, Sampling};
use gaitplan::motion::dynamics::{joint_torques, Body};
use gaitplan::motion::hip::HipTrajectory;
use gaitplan::motion::spatial_dynamics::{joint_axes, leg_wrenches, SpatialSample};
use gaitplan::motion::sway::Sway;
use gaitplan::plan::evaluate::Stage;
use gaitplan::plan::spatial::SpatialStage;
use serde_json::Value;

type V = [f64; 3];

fn cross(a: V, b: V) -> V {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn dot(a: V, b: V) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn sub(a: V, b: V) -> V {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn add(a: V, b: V) -> V {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn model(preset: Preset) -> Model {
    Model::new(Robot::default(), preset.gait(), Sampling::default()).unwrap()
}

/// Anisotropic inertias on every link, so that `ω × Iω` and the rotated
/// inertias matter.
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

fn lateral(m: &Model, spec: LateralSpec, o: LinkOverrides) -> Lateral {
    Lateral::new(&m.robot, spec, o).unwrap()
}

/// The 3-D samples of one steady period.
fn samples(m: &Model, l: &Lateral, hip: (f64, f64), sway: (f64, f64)) -> Vec<SpatialSample> {
    let stage = SpatialStage::new(m, l).unwrap();
    let hip = HipTrajectory::two_knot(
        &m.gait,
        HipKnots {
            x_sd: hip.0,
            x_ed: hip.1,
        },
    );
    let sway = Sway::two_knot(
        &m.gait,
        LateralKnots {
            y_s: sway.0,
            y_e: sway.1,
        },
    );
    stage.samples(&hip, &sway).unwrap()
}

/// A model, its lateral plane, `(x_sd, x_ed)` and `(y_s, y_e)`.
type Case = (Model, Lateral, (f64, f64), (f64, f64));

/// Cases with sway, unequal widths and anisotropic inertias.
fn swaying() -> Vec<Case> {
    let mut out = Vec::new();
    for preset in [Preset::PaperFig7, Preset::PaperFig8] {
        let m = model(preset);
        let wide = LateralSpec {
            hip_width: Some(0.18),
            foot_width: Some(0.12),
            step_width: Some(0.24),
        };
        out.push((
            m,
            lateral(&m, LateralSpec::default(), LinkOverrides::default()),
            (0.17, 0.325),
            (-0.025, 0.03),
        ));
        out.push((
            m,
            lateral(&m, wide, anisotropic()),
            (0.15, 0.3),
            (-0.04, 0.05),
        ));
    }
    out
}

#[test]
fn without_sway_the_pitch_torques_are_the_sagittal_ones() {
    for preset in [Preset::PaperFig7, Preset::PaperFig8] {
        let m = model(preset);
        // Each ankle under its hip, no sway; the lateral inertias do not
        // enter the pitch torques of planar legs.
        for o in [LinkOverrides::default(), anisotropic()] {
            let l = lateral(&m, LateralSpec::default(), o);
            let (x_sd, x_ed) = (0.17, 0.3);
            let spatial = samples(&m, &l, (x_sd, x_ed), (0.0, 0.0));
            let stage = Stage::new(&m);
            let hip = HipTrajectory::two_knot(&m.gait, HipKnots { x_sd, x_ed });
            let planar: Vec<_> = stage.samples().collect();
            assert_eq!(planar.len(), spatial.len());
            let mut worst: f64 = 0.0;
            for ((t, feet), s) in planar.into_iter().zip(&spatial) {
                assert_eq!(t, s.body.time);
                let body = Body::new(&m, hip.eval(t), feet, t).unwrap();
                let flat = joint_torques(&m, &body).unwrap();
                let rates = body.joint_rates();
                for k in 0..2 {
                    let (a, b) = (flat[k], s.torques[k]);
                    for (p, q) in [(a.hip, b.hip), (a.knee, b.knee), (a.ankle, b.ankle)] {
                        worst = worst.max((p - q).abs());
                    }
                    let j = &s.joints[k];
                    for (r, q) in rates[k].iter().zip([j.hip.d, j.knee.d, j.ankle.d]) {
                        assert!((r - q).abs() < 1e-9, "{preset:?} {t}: rate {r} vs {q}");
                    }
                }
                // The ZMP's x is the sagittal one.
                assert!((body.zmp(&m).unwrap() - s.zmp[0]).abs() < 1e-12);
            }
            assert!(
                worst < 1e-9,
                "{preset:?}: pitch torques off by {worst:e} N m"
            );
            // The torques are not trivially small: the knee carries the body.
            let knee = spatial
                .iter()
                .map(|s| s.torques[1].knee.abs())
                .fold(0.0, f64::max);
            assert!(knee > 10.0, "{knee}");
        }
    }
}

#[test]
fn without_sway_the_roll_torques_hold_the_zmp_beside_the_stance_foot() {
    // With y_s = y_e = 0 the ZMP stays near the mid-plane while one foot
    // carries the robot (the sagittal model ignores this): in single support
    // the stance ankle's roll torque is the vertical reaction's moment about
    // the ankle's forward axis, the foot's own weight aside. Roll and yaw
    // torques are therefore not zero; the test pins their physics.
    let m = model(Preset::PaperFig8);
    let l = lateral(&m, LateralSpec::default(), LinkOverrides::default());
    let spatial = samples(&m, &l, (0.17, 0.325), (0.0, 0.0));
    let single: Vec<&SpatialSample> = spatial
        .iter()
        .filter(|s| s.body.time > m.gait.double_support + 0.05 && s.body.time < 0.85)
        .collect();
    assert!(single.len() > 50);
    for s in single {
        let c = &s.contacts[1];
        assert_eq!(s.contacts[0].force, [0.0; 3], "the left foot swings");
        let ankle = s.body.legs[1].ankle.value();
        // τ_roll = −(moment of the ground force about the ankle)·x̂ plus the
        // foot's weight at its centre of mass (which is on the ankle's y).
        let ground = cross(sub(c.at, ankle), c.force);
        let want = -ground[0];
        let got = s.torques[1].ankle_roll;
        assert!(
            (got - want).abs() < 1e-9 * (1.0 + want.abs()),
            "{}: {got} vs {want}",
            s.body.time
        );
        // The reaction acts at the ZMP, 0.1 m inside the right ankle's line.
        assert!((c.at[1] - s.zmp[1]).abs() < 1e-15);
        assert!(got.abs() > 0.5 * c.force[2] * (s.zmp[1] + 0.1).abs() - 1e-9);
    }
}

#[test]
fn the_contacts_carry_the_whole_reaction_at_the_zmp() {
    for (m, l, hip, sway) in swaying() {
        let g = m.robot.gravity;
        for s in samples(&m, &l, hip, sway) {
            let sums = s.body.sums(&m, &l);
            let total = add(s.contacts[0].force, s.contacts[1].force);
            // The ZMP sums' forces.
            let scale = sums.den;
            for (a, b) in total.iter().zip([sums.fx, sums.fy, sums.den]) {
                assert!((a - b).abs() < 1e-12 * scale, "{a} vs {b}");
            }
            // No horizontal moment about the ZMP; the free moment is the
            // whole reaction's about the vertical.
            let p = [s.zmp[0], s.zmp[1], 0.0];
            let mut moment = [0.0; 3];
            for c in &s.contacts {
                moment = add(moment, cross(sub(c.at, p), c.force));
                moment[2] += c.yaw_moment;
            }
            let (f, m_o) = s.body.ground_wrench(&m, &l);
            let about_p = sub(m_o, cross(p, f));
            for k in 0..3 {
                assert!(
                    (moment[k] - about_p[k]).abs() < 1e-10 * scale,
                    "{k}: {} vs {}",
                    moment[k],
                    about_p[k]
                );
            }
            assert!(about_p[0].abs() < 1e-10 * scale && about_p[1].abs() < 1e-10 * scale);
            // The trunk balances the legs' hip wrenches: Newton–Euler up both
            // legs leaves nothing for the trunk to need from elsewhere.
            let trunk = s.body.trunk_com;
            let mt = m.robot.trunk.mass;
            let a = trunk.acceleration();
            let mut force = [mt * a[0], mt * a[1], mt * (a[2] + g)];
            let mut torque = [0.0; 3];
            for k in 0..2 {
                let w = leg_wrenches(&m, &l, &s.body, k, &s.contacts[k]);
                let (fh, mh) = w.hip;
                force = add(force, fh);
                let arm = sub(s.body.legs[k].hip.value(), trunk.value());
                torque = add(torque, add(cross(arm, fh), mh));
            }
            for k in 0..3 {
                assert!(force[k].abs() < 1e-9, "force {k}: {}", force[k]);
                assert!(torque[k].abs() < 1e-9, "moment {k}: {}", torque[k]);
            }
        }
    }
}

#[test]
fn every_torque_is_the_moment_of_everything_below_its_joint() {
    // Not recursive: each joint's moment summed directly over the links
    // below it and the ground's share on the foot.
    for (m, l, hip, sway) in swaying() {
        let g = m.robot.gravity;
        for s in samples(&m, &l, hip, sway) {
            let links = s.body.links(&m, &l);
            for k in 0..2 {
                let leg = &s.body.legs[k];
                let c = &s.contacts[k];
                let below = |point: V, from: usize| {
                    let mut out = sub([0.0; 3], cross(sub(c.at, point), c.force));
                    out[2] -= c.yaw_moment;
                    for link in &links[1 + 3 * k + from..4 + 3 * k] {
                        let a = link.com.acceleration();
                        let f = [link.mass * a[0], link.mass * a[1], link.mass * (a[2] + g)];
                        out = add(
                            out,
                            add(cross(sub(link.com.value(), point), f), link.momentum_rate),
                        );
                    }
                    out
                };
                let hip_m = below(leg.hip.value(), 0);
                let knee_m = below(leg.knee.value(), 1);
                let ankle_m = below(leg.ankle.value(), 2);
                let axes = joint_axes(&s.body, k, &s.joints[k]);
                let want = [
                    dot(axes[0], hip_m),
                    dot(axes[1], hip_m),
                    dot(axes[2], hip_m),
                    dot(axes[3], knee_m),
                    dot(axes[4], ankle_m),
                    dot(axes[5], ankle_m),
                ];
                for (j, (w, t)) in want.iter().zip(s.torques[k].array()).enumerate() {
                    assert!(
                        (w - t).abs() < 1e-9,
                        "{} leg {k} joint {j}: {w} vs {t}",
                        s.body.time
                    );
                }
            }
        }
    }
}

#[test]
fn the_joints_power_is_the_rate_of_energy_less_the_ground_s() {
    // d/dt (kinetic + potential energy) = Σ τ q̇ + the ground forces' power
    // on the feet: a scalar check of every torque, its sign and its axis
    // against the motion's energy alone.
    for (m, l, hip, sway) in swaying() {
        let g = m.robot.gravity;
        let mut worst: f64 = 0.0;
        let mut largest: f64 = 0.0;
        for s in samples(&m, &l, hip, sway) {
            let links = s.body.links(&m, &l);
            let frames = [
                None,
                Some(s.body.legs[0].thigh),
                Some(s.body.legs[0].shin),
                Some(s.body.foot_frame(0)),
                Some(s.body.legs[1].thigh),
                Some(s.body.legs[1].shin),
                Some(s.body.foot_frame(1)),
            ];
            let mut energy_rate = 0.0;
            for (link, frame) in links.iter().zip(&frames) {
                let (v, a) = (link.com.rate(), link.com.acceleration());
                energy_rate += link.mass * (dot(v, a) + g * v[2]);
                if let Some(f) = frame {
                    energy_rate += dot(f.omega(), link.momentum_rate);
                }
            }
            let mut power = 0.0;
            for k in 0..2 {
                let j = &s.joints[k];
                let rates = [
                    j.hip_yaw.d,
                    j.hip_roll.d,
                    j.hip.d,
                    j.knee.d,
                    j.ankle.d,
                    j.ankle_roll.d,
                ];
                power += s.torques[k]
                    .array()
                    .iter()
                    .zip(rates)
                    .map(|(t, q)| t * q)
                    .sum::<f64>();
                // The ground's power on the foot's material point under it.
                let foot = &links[3 + 3 * k];
                let w = s.body.foot_frame(k).omega();
                let c = &s.contacts[k];
                let v = add(foot.com.rate(), cross(w, sub(c.at, foot.com.value())));
                power += dot(c.force, v) + c.yaw_moment * w[2];
            }
            worst = worst.max((energy_rate - power).abs());
            largest = largest.max(energy_rate.abs());
        }
        assert!(largest > 1.0, "{largest}");
        assert!(
            worst < 1e-9 * largest.max(1.0),
            "power balance off by {worst:e} W"
        );
    }
}

#[test]
fn three_d_reports_carry_the_twelve_joints_peaks() {
    let body = r#"{"preset": "paper-fig8", "lateral": {},
        "hip": {"x_sd": 0.17, "x_ed": 0.325, "y_s": -0.025, "y_e": 0.03},
        "output": {"series": true}}"#;
    let r: Value = serde_json::to_value(evaluate_json(body.as_bytes()).unwrap()).unwrap();
    let a = &r["actuators"];
    for joint in [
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
    ] {
        for (peak, series) in [("peak_torque", "torque"), ("peak_velocity", "velocity")] {
            let p = a[peak][joint]
                .as_f64()
                .unwrap_or_else(|| panic!("{peak}.{joint}"));
            let s = a["series"][series][joint].as_array().unwrap();
            assert_eq!(s.len(), 181);
            let max = s
                .iter()
                .map(|v| v.as_f64().unwrap().abs())
                .fold(0.0, f64::max);
            assert_eq!(p, max, "{peak}.{joint}");
        }
    }
    // The swaying hip needs roll torque at the stance hip and ankle.
    assert!(a["peak_torque"]["right_hip_roll"].as_f64().unwrap() > 10.0);
    assert!(a["peak_torque"]["right_ankle_roll"].as_f64().unwrap() > 1.0);
    // The sagittal report is unchanged: no lateral keys.
    let flat = r#"{"preset": "paper-fig8", "hip": {"x_sd": 0.17, "x_ed": 0.325}}"#;
    let f: Value = serde_json::to_value(evaluate_json(flat.as_bytes()).unwrap()).unwrap();
    let keys: Vec<&String> = f["actuators"]["peak_torque"]
        .as_object()
        .unwrap()
        .keys()
        .collect();
    assert_eq!(keys.len(), 6, "{keys:?}");
    // A 3-D plan carries them too.
    let plan = r#"{"preset": "paper-fig8", "lateral": {}, "search": {"resolution": 0.02}}"#;
    let p =
        serde_json::to_value(gaitplan::api::plan_answer_json(plan.as_bytes()).unwrap()).unwrap();
    assert!(p["actuators"]["peak_torque"]["left_ankle_roll"].is_number());
    assert!(p["actuators"].get("series").is_none());
}
