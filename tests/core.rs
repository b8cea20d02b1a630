//! Properties that pin the planner core to docs/model.md: the paper's cases,
//! contact sequence, dt-independence and the static ZMP.

use gaitplan::model::jet::{Jet, Jet2};
use gaitplan::motion::foot::{FootTrajectory, Side};
use gaitplan::motion::hip::HipTrajectory;
use gaitplan::motion::kinematics::leg_ik;
use gaitplan::motion::zmp::ZmpSums;
use gaitplan::plan::search::{grid_search, Grid};
use gaitplan::{evaluate, Gait, HipKnots, Model, Preset, Robot, Sampling, Stage};

fn model(preset: Preset, dt: f64) -> Model {
    Model::new(
        Robot::default(),
        preset.gait(),
        Sampling {
            dt,
            ..Sampling::default()
        },
    )
    .unwrap()
}

#[test]
fn fig8_near_its_optimum_is_stable_at_every_instant() {
    let m = model(Preset::PaperFig8, 0.005);
    let r = evaluate(
        &m,
        HipKnots {
            x_sd: 0.17,
            x_ed: 0.325,
        },
        true,
    )
    .unwrap();
    assert!(r.margin.min > 0.05, "margin {}", r.margin.min);
    let s = r.series.unwrap();
    for i in 0..s.t.len() {
        assert!(s.region_min[i] < s.zmp_x[i] && s.zmp_x[i] < s.region_max[i]);
    }
}

#[test]
fn fig7_best_margin_is_about_zero() {
    // docs/model.md §7: the rear heel leaves ~16 ms after heel strike and the ZMP
    // sits at the stance toe just before the next one, so no hip of the
    // two-knot family does much better than zero.
    let m = model(Preset::PaperFig7, 0.005);
    let stage = Stage::new(&m);
    let found = grid_search(&stage, &Grid::paper(&m, 0.005)).unwrap();
    assert!(
        found.best_margin.abs() < 0.002,
        "best {}",
        found.best_margin
    );
    assert_eq!((found.best.x_sd, found.best.x_ed), (0.17, 0.3));
    assert!((found.best_margin - -0.0010058).abs() < 1e-6);
}

#[test]
fn margin_does_not_depend_on_dt() {
    // Without the contact-switch instants and one-sided limits the margin
    // changed sign between 5 ms and 0.1 ms (docs/model.md §7).
    let margins: Vec<f64> = [0.005, 0.0025, 0.001, 0.0005]
        .iter()
        .map(|&dt| {
            let m = model(Preset::PaperFig7, dt);
            evaluate(
                &m,
                HipKnots {
                    x_sd: 0.17,
                    x_ed: 0.30,
                },
                false,
            )
            .unwrap()
            .margin
            .min
        })
        .collect();
    for m in &margins {
        assert!((m - -0.0010058).abs() < 1e-6, "{margins:?}");
    }
}

#[test]
fn contact_regions_follow_the_double_support_sequence() {
    let m = model(Preset::PaperFig7, 0.001);
    let r = evaluate(
        &m,
        HipKnots {
            x_sd: 0.15,
            x_ed: 0.3,
        },
        true,
    )
    .unwrap();
    let s = r.series.unwrap();
    let f = m.robot.foot;
    let (e0, e1) = (r.margin.events[0], r.margin.events[1]);
    let at = |t: f64| s.t.iter().position(|&x| (x - t).abs() < 1e-9).unwrap();
    // Each foot's heel/toe x from its own state in the series.
    let heel_x = |x: f64, a: f64| x + f.ankle_height * a.sin() - f.heel_length * a.cos();
    let toe_x = |x: f64, a: f64| x + f.ankle_height * a.sin() + f.toe_length * a.cos();
    let check = |t: f64, lo_is_rear_heel: bool, hi_is_front_toe: bool| {
        let i = at(t);
        let rear_lo = if lo_is_rear_heel {
            heel_x(s.left.x[i], s.left.angle[i])
        } else {
            toe_x(s.left.x[i], s.left.angle[i])
        };
        let front_hi = if hi_is_front_toe {
            toe_x(s.right.x[i], s.right.angle[i])
        } else {
            heel_x(s.right.x[i], s.right.angle[i])
        };
        assert!((s.region_min[i] - rear_lo).abs() < 1e-12, "t {t}");
        assert!((s.region_max[i] - front_hi).abs() < 1e-12, "t {t}");
    };
    assert!(e0 < e1 && e1 < m.gait.double_support);
    check(0.005, true, false); // [rear heel, front heel]
    check(0.1, false, false); // [rear toe, front heel]
    check(0.17, false, true); // [rear toe, front toe]
                              // Single support: the front foot alone, flat at D_s.
    let i = at(0.5);
    assert!((s.region_min[i] - (0.5 - f.heel_length)).abs() < 1e-12);
    assert!((s.region_max[i] - (0.5 + f.toe_length)).abs() < 1e-12);
}

#[test]
fn right_foot_is_the_left_one_period_later_and_one_step_on() {
    let m = model(Preset::PaperFig7, 0.005);
    let r = evaluate(
        &m,
        HipKnots {
            x_sd: 0.15,
            x_ed: 0.3,
        },
        true,
    )
    .unwrap();
    let s = r.series.unwrap();
    let ft = FootTrajectory::new(&m.robot, &m.gait);
    for (i, &t) in s.t.iter().enumerate() {
        let side = if i + 1 == s.t.len() {
            Side::Left
        } else {
            Side::Right
        };
        let left_later = ft.state(t + m.gait.step_period, side);
        assert!((s.right.x[i] - (left_later.ankle.x.v - m.gait.step_length)).abs() < 1e-12);
        assert_eq!(s.right.z[i], left_later.ankle.z.v);
        assert_eq!(s.right.angle[i], left_later.angle.v);
    }
}

#[test]
fn static_pose_puts_the_zmp_under_the_centre_of_mass() {
    // A standing robot with every velocity and acceleration zero.
    let r = Robot::default();
    let still = |x: f64, z: f64| Jet2::new(Jet::constant(x), Jet::constant(z));
    let hip = still(0.08, 0.72);
    let ankles = [still(-0.1, 0.1), still(0.25, 0.1)];
    let mut sums = ZmpSums::default();
    let mut moment = 0.0;
    let g = r.gravity;
    let mut add = |m: f64, i: f64, c: Jet2| {
        sums.add(m, i, &c, 0.0, g);
        moment += m * c.x.v;
    };
    add(r.trunk.mass, r.trunk.inertia, still(0.08, 0.72 + 0.3));
    let f = r.foot;
    for a in ankles {
        let leg = leg_ik(&r, hip, a, gaitplan::model::error::Leg::Left, 0.0).unwrap();
        add(r.thigh.mass, r.thigh.inertia, leg.thigh_com);
        add(r.shin.mass, r.shin.inertia, leg.shin_com);
        let foot_x = a.x.v - f.heel_length + 0.5 * (f.heel_length + f.toe_length);
        add(f.mass, f.inertia, still(foot_x, 0.05));
    }
    let com_x = moment / r.total_mass();
    assert!((sums.x() - com_x).abs() < 1e-14);
}

#[test]
fn hip_advances_one_step_per_period_through_the_report() {
    let m = model(Preset::PaperFig7, 0.005);
    let gait: &Gait = &m.gait;
    let hip = HipTrajectory::two_knot(
        gait,
        HipKnots {
            x_sd: 0.16,
            x_ed: 0.31,
        },
    );
    let r = Stage::new(&m).evaluate(&hip, true).unwrap();
    let s = r.series.unwrap();
    let n = s.t.len() - 1;
    assert!((s.hip_x[n] - s.hip_x[0] - gait.step_length).abs() < 1e-12);
    assert!((s.hip_x[0] - 0.16).abs() < 1e-12);
    // Joint angles are continuous over the period's end (steady gait):
    // the left knee at the end equals the right knee at the start.
    assert!((s.joints.left_knee[n] - s.joints.right_knee[0]).abs() < 1e-9);
    assert!((s.joint_velocities.right_hip[n] - s.joint_velocities.left_hip[0]).abs() < 1e-9);
}

#[test]
fn unreachable_and_airborne_are_errors() {
    let m = model(Preset::PaperFig7, 0.005);
    let e = evaluate(
        &m,
        HipKnots {
            x_sd: 0.6,
            x_ed: 0.3,
        },
        false,
    )
    .unwrap_err();
    assert_eq!((e.code(), e.field_name()), ("unreachable", Some("hip")));
    // A very fast, short period with a high swing throws the robot up.
    let g = Gait {
        step_period: 0.2,
        double_support: 0.04,
        apex_time: 0.12,
        apex_lift: 0.3,
        hip_height: 0.6,
        ..Gait::default()
    };
    let m = Model::new(
        Robot::default(),
        g,
        Sampling {
            dt: 0.002,
            ..Sampling::default()
        },
    )
    .unwrap();
    let e = evaluate(
        &m,
        HipKnots {
            x_sd: 0.1,
            x_ed: 0.3,
        },
        false,
    )
    .unwrap_err();
    assert_eq!(e.code(), "airborne", "{e}");
}
