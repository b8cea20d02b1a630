//! The search's hot path solves several evaluation instants side by side;
//! every number it gives must be the one-instant-at-a-time loop's, bit for
//! bit, on every terrain, foot model and sampling, and a hip that fails
//! must fail with the same error.

use gaitplan::model::terrain::Terrain;
use gaitplan::model::FootModel;
use gaitplan::motion::hip::HipTrajectory;
use gaitplan::plan::evaluate::{MarginSummary, Stage};
use gaitplan::{Gait, HipKnots, Model, Preset, Robot, Sampling};

fn bits(m: &MarginSummary) -> [u64; 4] {
    [m.min, m.min_time, m.mean, m.friction_required].map(f64::to_bits)
}

fn models() -> Vec<(String, Model)> {
    let mut out = Vec::new();
    let terrains = [
        Terrain::Level,
        Terrain::Slope { angle: 0.1 },
        Terrain::Slope { angle: -0.15 },
        Terrain::Stairs {
            rise: 0.1,
            riser_offset: 0.265,
        },
        Terrain::Stairs {
            rise: -0.08,
            riser_offset: 0.265,
        },
    ];
    for preset in [Preset::PaperFig7, Preset::PaperFig8] {
        for foot_model in [FootModel::Spline, FootModel::Rolling] {
            for dt in [0.005, 0.0037, 0.01] {
                for terrain in terrains {
                    let mut gait: Gait = preset.gait();
                    gait.foot_model = foot_model;
                    if matches!(terrain, Terrain::Stairs { .. }) {
                        gait.hip_height = 0.595;
                    }
                    let sampling = Sampling {
                        dt,
                        ..Sampling::default()
                    };
                    if let Ok(m) = Model::on(Robot::default(), gait, sampling, terrain) {
                        out.push((format!("{preset:?} {foot_model:?} {dt} {terrain:?}"), m));
                    }
                }
            }
        }
    }
    out
}

#[test]
fn lanes_reproduce_the_scalar_loop_bit_for_bit() {
    let (mut feasible, mut failing) = (0, 0);
    for (name, model) in models() {
        let stage = Stage::new(&model);
        let (xs, xe) = model.search_box();
        for i in 0..=6 {
            for j in 0..=6 {
                let knots = HipKnots {
                    x_sd: xs[0] + (xs[1] - xs[0]) * i as f64 / 6.0,
                    x_ed: xe[0] + (xe[1] - xe[0]) * j as f64 / 6.0,
                };
                let hip = HipTrajectory::two_knot(&model.gait, knots);
                match (stage.margin(&hip), stage.margin_scalar(&hip)) {
                    (Ok(fast), Ok(slow)) => {
                        assert_eq!(bits(&fast), bits(&slow), "{name} {knots:?}");
                        assert_eq!(fast.min_kind, slow.min_kind, "{name} {knots:?}");
                        feasible += 1;
                    }
                    (Err(a), Err(b)) => {
                        assert_eq!(format!("{a:?}"), format!("{b:?}"), "{name} {knots:?}");
                        failing += 1;
                    }
                    (a, b) => panic!("{name} {knots:?}: {a:?} vs {b:?}"),
                }
            }
        }
    }
    // Both kinds of hip occur, so both paths are exercised.
    assert!(feasible > 500 && failing > 50, "{feasible} {failing}");
}

#[test]
fn far_hips_fail_the_same_way() {
    let model = Model::new(
        Robot::default(),
        Preset::PaperFig7.gait(),
        Sampling::default(),
    )
    .unwrap();
    let stage = Stage::new(&model);
    for (x_sd, x_ed) in [(0.9, 0.3), (0.17, -0.6), (-2.0, 2.0)] {
        let hip = HipTrajectory::two_knot(&model.gait, HipKnots { x_sd, x_ed });
        let (a, b) = (stage.margin(&hip), stage.margin_scalar(&hip));
        assert!(a.is_err());
        assert_eq!(format!("{a:?}"), format!("{b:?}"));
    }
}

#[test]
fn pruned_best_is_the_grids_best() {
    use gaitplan::plan::search::{grid_best, grid_search, Grid};
    for (name, model) in models().into_iter().step_by(3) {
        let stage = Stage::new(&model);
        for res in [0.01, 0.023] {
            let grid = Grid::paper(&model, res);
            match (grid_best(&stage, &grid), grid_search(&stage, &grid)) {
                (Ok((knots, margin)), Ok(full)) => {
                    assert_eq!(knots, full.best, "{name} {res}");
                    assert_eq!(margin.to_bits(), full.best_margin.to_bits(), "{name} {res}");
                }
                (Err(a), Err(b)) => assert_eq!(format!("{a:?}"), format!("{b:?}")),
                (a, b) => panic!("{name} {res}: {a:?} vs {b:?}"),
            }
        }
    }
}

/// The stage's actuator pass (legs solved in lanes, the feet's parts kept
/// by the stage) gives the sample-by-sample Newton–Euler pass's torques,
/// velocities and series bit for bit, and fails with the same error.
#[test]
fn stage_actuators_reproduce_the_sample_by_sample_pass() {
    use gaitplan::motion::dynamics::sampled_actuators;
    let (mut feasible, mut failing) = (0, 0);
    for (name, model) in models() {
        let stage = Stage::new(&model);
        let (xs, xe) = model.search_box();
        for i in 0..=4 {
            for j in 0..=4 {
                let knots = HipKnots {
                    x_sd: xs[0] + (xs[1] - xs[0]) * i as f64 / 4.0,
                    x_ed: xe[0] + (xe[1] - xe[0]) * j as f64 / 4.0,
                };
                let hip = HipTrajectory::two_knot(&model.gait, knots);
                let series = (i + j) % 2 == 0;
                let fast = stage.actuators(&hip, series);
                let slow = sampled_actuators(&model, stage.samples(), &hip, series);
                assert_eq!(format!("{fast:?}"), format!("{slow:?}"), "{name} {knots:?}");
                match fast {
                    Ok(_) => feasible += 1,
                    Err(_) => failing += 1,
                }
            }
        }
    }
    assert!(feasible > 300 && failing > 30, "{feasible} {failing}");
}
