//! The lateral plane (docs/model.md §11): the 3-D ZMP, the support polygon
//! and the lateral sway.

use gaitplan::model::lateral::{Lateral, LateralKnots, LateralSpec, LinkOverrides};
use gaitplan::model::{Gait, HipKnots, Model, Preset, Robot, Sampling};
use gaitplan::plan::spatial::evaluate_lateral;

fn fig8() -> Model {
    Model::new(
        Robot::default(),
        Preset::PaperFig8.gait(),
        Sampling::default(),
    )
    .unwrap()
}

fn lateral(model: &Model) -> Lateral {
    Lateral::new(
        &model.robot,
        LateralSpec::default(),
        LinkOverrides::default(),
    )
    .unwrap()
}

#[test]
fn check_d_and_e() {
    let m = fig8();
    let l = lateral(&m);
    let hip = HipKnots {
        x_sd: 0.17,
        x_ed: 0.325,
    };
    let r = evaluate_lateral(
        &m,
        &l,
        hip,
        LateralKnots {
            y_s: -0.025,
            y_e: 0.03,
        },
        false,
    )
    .unwrap();
    let g = &r.margin;
    println!(
        "{} {} {:?} {} {:?} {:?} {}",
        g.min, g.min_time, g.min_kind, g.mean, g.sagittal_min, g.lateral_min, g.friction_required
    );
    let r = evaluate_lateral(&m, &l, hip, LateralKnots { y_s: 0.0, y_e: 0.0 }, false).unwrap();
    let g = &r.margin;
    println!(
        "{} {} {:?} {} {:?} {:?} {}",
        g.min, g.min_time, g.min_kind, g.mean, g.sagittal_min, g.lateral_min, g.friction_required
    );
    let _ = Gait::default();
}
