//! The feet beyond the paper: contact-exact rolling, strides that start and
//! end at rest, and the heel-off delay searched with the hip knots.

use gaitplan::api::{decode_json, PlanRequest};
use gaitplan::model::{FootModel, StrideEnds};
use gaitplan::motion::foot::{FootPhase, FootTrajectory, Side};
use gaitplan::plan::search::{delay_axis, plan, plan_with_delays, Grid};
use gaitplan::plan::Job;
use gaitplan::{evaluate, Gait, HipKnots, Model, Preset, Robot, Sampling};

fn gait(preset: Preset, foot_model: FootModel, stride_ends: StrideEnds) -> Gait {
    Gait {
        foot_model,
        stride_ends,
        ..preset.gait()
    }
}

fn all_variants() -> Vec<Gait> {
    let mut v = Vec::new();
    for p in [Preset::PaperFig7, Preset::PaperFig8] {
        for m in [FootModel::Spline, FootModel::Rolling] {
            for e in [StrideEnds::Clamped, StrideEnds::Rest] {
                v.push(gait(p, m, e));
                v.push(Gait {
                    heel_off_delay: 0.06,
                    ..gait(p, m, e)
                });
            }
        }
    }
    v
}

#[test]
fn rolling_feet_keep_the_pivot_on_the_ground_without_slipping() {
    let r = Robot::default();
    let f = r.foot;
    for g in all_variants()
        .into_iter()
        .filter(|g| g.foot_model == FootModel::Rolling)
    {
        let ft = FootTrajectory::new(&r, &g);
        let [th, td, tc, end] = ft.bounds();
        let (toe_x, heel_x) = ft.pivots();
        for i in 0..=1000 {
            let tau = th + (td - th) * i as f64 / 1000.0;
            let toe = ft.spline_state(tau, FootPhase::ToeOff).toe(&f);
            assert!(toe.z.v.abs() < 1e-12 && (toe.x.v - toe_x).abs() < 1e-12);
            assert!(toe.x.d.abs() < 1e-12 && toe.z.d.abs() < 1e-12);
            let tau = tc + (end - tc) * i as f64 / 1000.0;
            let heel = ft.spline_state(tau, FootPhase::HeelStrike).heel(&f);
            assert!(heel.z.v.abs() < 1e-12 && (heel.x.v - heel_x).abs() < 1e-12);
        }
        // Lift-off and touchdown at rest, seen from the swing.
        let lift = ft.spline_state(td, FootPhase::Swing).toe(&f);
        let land = ft.spline_state(tc, FootPhase::Swing).heel(&f);
        for v in [lift.x.d, lift.z.d, land.x.d, land.z.d] {
            assert!(v.abs() < 1e-12, "{v}");
        }
        // The swing joins each roll C².
        for (t, roll) in [(td, FootPhase::ToeOff), (tc, FootPhase::HeelStrike)] {
            let (a, b) = (
                ft.spline_state(t, roll),
                ft.spline_state(t, FootPhase::Swing),
            );
            for (p, q) in [(a.ankle.x, b.ankle.x), (a.ankle.z, b.ankle.z)] {
                assert!((p.v - q.v).abs() < 1e-12 && (p.d - q.d).abs() < 1e-10);
                assert!((p.dd - q.dd).abs() < 1e-8, "{} vs {}", p.dd, q.dd);
            }
        }
        // And the report says so.
        let m = Model::new(r, g, Sampling::default()).unwrap();
        let best = plan(&m, &Grid::paper(&m, 0.02), false, false).unwrap();
        let mr = best.margin;
        assert!(mr.pivot_error < 1e-12 && mr.pivot_slip < 1e-12);
        assert_eq!(mr.foot_model, FootModel::Rolling);
    }
}

#[test]
fn rest_ends_make_the_foot_acceleration_continuous() {
    let r = Robot::default();
    for g in all_variants() {
        let ft = FootTrajectory::new(&r, &g);
        let [th, _, _, end] = ft.bounds();
        for t in [th, end] {
            let (l, rr) = (ft.state(t, Side::Left), ft.state(t, Side::Right));
            let pairs = [
                (l.ankle.x, rr.ankle.x),
                (l.ankle.z, rr.ankle.z),
                (l.angle, rr.angle),
            ];
            for (a, b) in pairs {
                assert!((a.v - b.v).abs() < 1e-12 && (a.d - b.d).abs() < 1e-12);
                let jump = (a.dd - b.dd).abs();
                match g.stride_ends {
                    StrideEnds::Rest => assert!(jump < 1e-9, "{jump}"),
                    StrideEnds::Clamped => {}
                }
            }
        }
        let jumps = ft.acceleration_jumps();
        let biggest = jumps.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
        match g.stride_ends {
            StrideEnds::Rest => assert!(biggest < 1e-9),
            // Fig. 7's clamped angle spline starts with about 48 rad/s².
            StrideEnds::Clamped if g.toe_off_angle != 0.0 => assert!(biggest > 10.0),
            StrideEnds::Clamped => {}
        }
    }
}

#[test]
fn paper_feet_slide_and_land_moving() {
    // The spline feet of Fig. 7: the heel slides ~20 mm during heel strike
    // and lands moving forward at ~0.75 m/s.
    let m = Model::new(
        Robot::default(),
        Preset::PaperFig7.gait(),
        Sampling::default(),
    )
    .unwrap();
    let r = evaluate(
        &m,
        HipKnots {
            x_sd: 0.17,
            x_ed: 0.3,
        },
        false,
    )
    .unwrap()
    .margin;
    assert!((r.pivot_slip - 0.02).abs() < 0.002, "{}", r.pivot_slip);
    assert!(r.touchdown_velocity[0] > 0.5 && r.touchdown_velocity[1] < -0.1);
    assert!((r.acceleration_jumps.start[2] - -48.17).abs() < 0.01);
}

#[test]
fn heel_off_delay_search_is_the_best_of_separate_plans() {
    let base = Model::new(
        Robot::default(),
        Preset::PaperFig7.gait(),
        Sampling::default(),
    )
    .unwrap();
    let grid = Grid::paper(&base, 0.01);
    let delays = delay_axis([0.0, 0.12, 0.04], &base).unwrap();
    assert_eq!(delays, vec![0.0, 0.04, 0.08, 0.12]);
    let joint = plan_with_delays(&base, &grid, Some(&delays), false, false, &|| false).unwrap();
    let mut best = (f64::NEG_INFINITY, 0.0);
    let mut evaluated = 0;
    for &d in &delays {
        let g = Gait {
            heel_off_delay: d,
            ..base.gait
        };
        let m = Model::new(base.robot, g, base.sampling).unwrap();
        let p = plan(&m, &grid, false, false).unwrap();
        evaluated += p.search.evaluated;
        if p.margin.min > best.0 {
            best = (p.margin.min, d);
        }
    }
    assert_eq!(joint.margin.min, best.0);
    assert_eq!(joint.hip.heel_off_delay, Some(best.1));
    assert_eq!(joint.search.evaluated, evaluated);
    // Delaying heel-off lifts Fig. 7 well above zero (about +29 mm at 80 ms).
    assert!(joint.margin.min > 0.02);
}

#[test]
fn options_are_checked_at_the_door() {
    let bad = |body: &str| {
        let e = decode_json::<PlanRequest>(body.as_bytes())
            .and_then(|r| r.job()?.run())
            .unwrap_err();
        e.field_name().unwrap().to_string()
    };
    assert_eq!(
        bad(r#"{"gait": {"foot_model": "roller"}}"#),
        "gait.foot_model"
    );
    assert_eq!(bad(r#"{"gait": {"stride_ends": 1}}"#), "gait.stride_ends");
    assert_eq!(
        bad(r#"{"search": {"heel_off_delay": [0.1, 0.0, 0.01]}}"#),
        "search.heel_off_delay"
    );
    assert_eq!(
        bad(r#"{"search": {"heel_off_delay": [0.0, 0.2, 0.01]}}"#),
        "search.heel_off_delay"
    );
    assert_eq!(
        bad(r#"{"search": {"heel_off_delay": [0.0, 0.1, 0]}}"#),
        "search.heel_off_delay"
    );
}
