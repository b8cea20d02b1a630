//! Inverse dynamics checked two ways: a static pose against gravity torques
//! summed by hand, and the planned gait against whole-body balance laws that
//! do not go through the link-by-link recursion.

use gaitplan::model::jet::{Jet, Jet2};
use gaitplan::motion::dynamics::{
    contacts, joint_torques, leg_wrenches, split_reaction, steady_feet, Body,
};
use gaitplan::motion::foot::{FootPhase, FootState, FootTrajectory, Side};
use gaitplan::motion::hip::HipTrajectory;
use gaitplan::motion::zmp::Region;
use gaitplan::plan::evaluate::steady_actuators;
use gaitplan::plan::walk::Walk;
use gaitplan::{HipKnots, Model, Preset, Robot, Sampling};

fn model(preset: Preset) -> Model {
    Model::new(Robot::default(), preset.gait(), Sampling::default()).unwrap()
}

fn still(x: f64, z: f64, angle: f64, phase: FootPhase) -> FootState {
    FootState {
        ankle: Jet2::new(Jet::constant(x), Jet::constant(z)),
        angle: Jet::constant(angle),
        phase,
    }
}

/// `Σ_i (c_i − p) × m_i (a_i − g) + I_i φ̈_i` over the given links: the
/// moment about `p` that the rest of the world must apply to them.
fn needed_moment(links: &[(f64, f64, Jet2, f64)], p: (f64, f64), g: f64) -> f64 {
    links
        .iter()
        .map(|(m, i, c, a)| {
            let r = (c.x.v - p.0, c.z.v - p.1);
            let f = (m * c.x.dd, m * (c.z.dd + g));
            r.0 * f.1 - r.1 * f.0 + i * a
        })
        .sum()
}

#[test]
fn static_pose_torques_are_the_gravity_torques() {
    let m = model(Preset::PaperFig7);
    let r = &m.robot;
    let g = r.gravity;
    // Standing on the flat left foot, the right foot held still in the air.
    let feet = [
        still(0.0, r.foot.ankle_height, 0.0, FootPhase::RestBefore),
        still(0.32, 0.22, 0.15, FootPhase::Swing),
    ];
    let body = Body::new(&m, Jet::constant(0.06), feet, 0.0).unwrap();
    let [stance, swing] = joint_torques(&m, &body).unwrap();
    // Static: ZMP = centre of mass, carrying the whole weight.
    let links = body.links(&m);
    let mass: f64 = links.iter().map(|l| l.0).sum();
    let com_x = links.iter().map(|l| l.0 * l.2.x.v).sum::<f64>() / mass;
    assert!((body.zmp(&m).unwrap() - com_x).abs() < 1e-12);
    let weight = mass * g;
    // By hand: the moment of gravity about a joint of the links below it,
    // CCW positive, is Σ −m g (x_c − x_joint); the joint must supply the
    // opposite, and the knee angle's sign is the reverse of CCW.
    let x = |p: &Jet2| p.x.v;
    let sw = &body.legs[1];
    let foot_c = feet[1].com(&r.foot);
    let shin_c = sw.shin_com;
    let thigh_c = sw.thigh_com;
    let ankle = x(&feet[1].ankle);
    let knee = x(&sw.knee);
    let hip = x(&body.hip);
    let swing_ankle = r.foot.mass * g * (x(&foot_c) - ankle);
    let swing_knee =
        -(r.foot.mass * g * (x(&foot_c) - knee) + r.shin.mass * g * (x(&shin_c) - knee));
    let swing_hip = r.foot.mass * g * (x(&foot_c) - hip)
        + r.shin.mass * g * (x(&shin_c) - hip)
        + r.thigh.mass * g * (x(&thigh_c) - hip);
    let tol = 1e-9;
    assert!(
        (swing.ankle - swing_ankle).abs() < tol,
        "{} vs {swing_ankle}",
        swing.ankle
    );
    assert!(
        (swing.knee - swing_knee).abs() < tol,
        "{} vs {swing_knee}",
        swing.knee
    );
    assert!(
        (swing.hip - swing_hip).abs() < tol,
        "{} vs {swing_hip}",
        swing.hip
    );
    // Stance leg: the ground pushes the whole weight up at the centre of
    // mass, the leg's own links pull down.
    let st = &body.legs[0];
    let s_foot = feet[0].com(&r.foot);
    let s_ankle = x(&feet[0].ankle);
    let s_knee = x(&st.knee);
    let below = |p: f64, with_shin: bool, with_thigh: bool| {
        let mut v = r.foot.mass * g * (x(&s_foot) - p);
        if with_shin {
            v += r.shin.mass * g * (x(&st.shin_com) - p);
        }
        if with_thigh {
            v += r.thigh.mass * g * (x(&st.thigh_com) - p);
        }
        v
    };
    let stance_ankle = -weight * (com_x - s_ankle) + below(s_ankle, false, false);
    let stance_knee = -(-weight * (com_x - s_knee) + below(s_knee, true, false));
    let stance_hip = -weight * (com_x - hip) + below(hip, true, true);
    assert!(
        (stance.ankle - stance_ankle).abs() < tol,
        "{} vs {stance_ankle}",
        stance.ankle
    );
    assert!(
        (stance.knee - stance_knee).abs() < tol,
        "{} vs {stance_knee}",
        stance.knee
    );
    assert!(
        (stance.hip - stance_hip).abs() < tol,
        "{} vs {stance_hip}",
        stance.hip
    );
    // And they are not trivially zero.
    assert!(stance.ankle.abs() > 1.0 && swing.knee.abs() > 0.1);
}

#[test]
fn stance_ankle_balances_the_robot_in_single_support() {
    for preset in [Preset::PaperFig7, Preset::PaperFig8] {
        let m = model(preset);
        let hip = HipTrajectory::two_knot(
            &m.gait,
            HipKnots {
                x_sd: 0.17,
                x_ed: 0.30,
            },
        );
        let ft = FootTrajectory::new(&m.robot, &m.gait);
        let g = &m.gait;
        let mut checked = 0;
        for i in 1..60 {
            let t = g.double_support + (g.step_period - g.double_support) * i as f64 / 60.0;
            let feet = steady_feet(&m, &ft, t, Side::Right);
            assert_eq!(feet[0].phase, FootPhase::Swing);
            let body = Body::new(&m, hip.eval(t), feet, t).unwrap();
            let torques = joint_torques(&m, &body).unwrap();
            // Everything but the stance (right) foot, about its fixed ankle:
            // only the ankle torque acts on it there besides gravity.
            let links = body.links(&m);
            let above: Vec<_> = links[..6].to_vec();
            let a = &feet[1].ankle;
            let need = needed_moment(&above, (a.x.v, a.z.v), m.robot.gravity);
            assert!(
                (torques[1].ankle + need).abs() < 1e-8 * (1.0 + need.abs()),
                "t = {t}: ankle {} vs {}",
                torques[1].ankle,
                -need
            );
            // The swing leg carries no ground load.
            let c = contacts(&m, &body).unwrap();
            assert_eq!(c[0].force, (0.0, 0.0));
            checked += 1;
        }
        assert_eq!(checked, 59);
    }
}

#[test]
fn trunk_is_balanced_by_the_hip_loads_over_a_whole_walk() {
    // The recursion runs up each leg from its foot; the trunk is never used,
    // so its own Newton–Euler balance is an independent check of the ground
    // reaction and its double-support split.
    let m = model(Preset::PaperFig7);
    let hip = HipTrajectory::two_knot(
        &m.gait,
        HipKnots {
            x_sd: 0.17,
            x_ed: 0.30,
        },
    );
    let w = Walk::new(&m, &hip, 1);
    let r = &m.robot;
    let g = r.gravity;
    let te = w.duration();
    for i in 0..=400 {
        let t = te * i as f64 / 400.0;
        let side = if i == 400 { Side::Left } else { Side::Right };
        let body = Body::new(&m, w.hip(t), w.feet(t, side), t).unwrap();
        let c = contacts(&m, &body).unwrap();
        let [l, rr] = [0, 1].map(|k| leg_wrenches(&m, &body, k, c[k]));
        let tc = &body.trunk_com;
        let fx = r.trunk.mass * tc.x.dd + l.hip.0 .0 + rr.hip.0 .0;
        let fz = r.trunk.mass * (tc.z.dd + g) + l.hip.0 .1 + rr.hip.0 .1;
        let (hx, hz) = (body.hip.x.v - tc.x.v, body.hip.z.v - tc.z.v);
        // Trunk: I α = Σ (H − c) × (−f_H) − τ_H over both hips.
        let moment =
            l.hip.1 + rr.hip.1 + hx * (l.hip.0 .1 + rr.hip.0 .1) - hz * (l.hip.0 .0 + rr.hip.0 .0);
        assert!(fx.abs() < 1e-8 && fz.abs() < 1e-8, "t = {t}: ({fx}, {fz})");
        assert!(moment.abs() < 1e-8, "t = {t}: {moment}");
    }
}

#[test]
fn the_split_keeps_the_total_and_its_moment() {
    let f = (30.0, 700.0);
    let rear = Region {
        min: -0.1,
        max: 0.13,
    };
    let front = Region {
        min: 0.4,
        max: 0.63,
    };
    for zmp in [-0.2, 0.0, 0.13, 0.2, 0.3, 0.4, 0.5, 0.7] {
        for regions in [
            [rear, front],
            [front, rear],
            [rear, rear],
            [rear, Region::EMPTY],
        ] {
            let c = split_reaction(f, zmp, regions);
            let fx = c[0].force.0 + c[1].force.0;
            let fz = c[0].force.1 + c[1].force.1;
            assert!((fx - f.0).abs() < 1e-12 && (fz - f.1).abs() < 1e-12);
            let moment_x = (c[0].x * c[0].force.1 + c[1].x * c[1].force.1) / fz;
            assert!((moment_x - zmp).abs() < 1e-12, "{zmp}: {moment_x}");
        }
    }
    // In the gap the share grows linearly towards the front foot.
    let c = split_reaction(f, 0.265, [rear, front]);
    assert!((c[1].force.1 - 350.0).abs() < 1e-9);
    assert_eq!((c[0].x, c[1].x), (0.13, 0.4));
    // A foot in the air takes nothing.
    let c = split_reaction(f, 0.0, [Region::EMPTY, rear]);
    assert_eq!(c[0].force, (0.0, 0.0));
}

#[test]
fn steady_peaks_are_the_largest_sampled_values() {
    let m = model(Preset::PaperFig8);
    let hip = HipTrajectory::two_knot(
        &m.gait,
        HipKnots {
            x_sd: 0.2,
            x_ed: 0.3,
        },
    );
    let a = steady_actuators(&m, &hip, true).unwrap();
    let s = a.series.as_ref().unwrap();
    assert_eq!(s.t.len(), m.samples + 1);
    let peak = |v: &Vec<f64>| v.iter().fold(0.0f64, |p, x| p.max(x.abs()));
    assert_eq!(a.peak_torque.left_knee, peak(&s.torque.left_knee));
    assert_eq!(a.peak_velocity.right_ankle, peak(&s.velocity.right_ankle));
    assert!(a.peak_torque.left_knee > 10.0);
}
