//! The paper's grid search (eq. 17, docs/model.md §8) checked against direct
//! evaluations on a coarse grid, so it stays fast in debug builds.

use gaitplan::motion::hip::HipTrajectory;
use gaitplan::plan::search::{grid_search, plan, Grid};
use gaitplan::{evaluate, HipKnots, Model, Preset, Robot, Sampling, Stage};

fn model(preset: Preset) -> Model {
    Model::new(Robot::default(), preset.gait(), Sampling::default()).unwrap()
}

#[test]
fn best_point_is_the_direct_evaluation_and_no_point_beats_it() {
    for preset in [Preset::PaperFig7, Preset::PaperFig8] {
        let m = model(preset);
        let grid = Grid::paper(&m, 0.02);
        let stage = Stage::new(&m);
        let found = grid_search(&stage, &grid).unwrap();
        let direct = evaluate(&m, found.best, false).unwrap();
        assert_eq!(found.best_margin, direct.margin.min);
        let map = &found.map;
        assert_eq!(map.x_sd.len(), 14); // 0..0.24 by 0.02, then 0.25
        assert_eq!(map.x_ed.len(), 14);
        let mut infeasible = 0;
        for (i, row) in map.margin.iter().enumerate() {
            assert_eq!(row.len(), map.x_ed.len());
            for (j, cell) in row.iter().enumerate() {
                let hip = HipKnots {
                    x_sd: map.x_sd[i],
                    x_ed: map.x_ed[j],
                };
                match cell {
                    Some(v) => {
                        assert!(*v <= found.best_margin, "{hip:?}: {v} beats the best");
                        // Each map entry is the margin a direct evaluation gives.
                        if (i + j) % 5 == 0 {
                            assert_eq!(*v, evaluate(&m, hip, false).unwrap().margin.min);
                        }
                    }
                    None => {
                        infeasible += 1;
                        let e = evaluate(&m, hip, false).unwrap_err();
                        assert!(matches!(e.code(), "unreachable" | "airborne"));
                    }
                }
            }
        }
        assert_eq!(found.evaluated, 14 * 14);
        assert_eq!(found.infeasible, infeasible);
        // Ties go to the first point in (x_sd, x_ed) order.
        let first = map
            .margin
            .iter()
            .enumerate()
            .flat_map(|(i, r)| r.iter().enumerate().map(move |(j, v)| (i, j, *v)))
            .find(|&(_, _, v)| v == Some(found.best_margin))
            .unwrap();
        assert_eq!(
            (map.x_sd[first.0], map.x_ed[first.1]),
            (found.best.x_sd, found.best.x_ed)
        );
    }
}

#[test]
fn unreachable_box_is_no_feasible_point_not_a_panic() {
    let m = model(Preset::PaperFig7);
    let grid = Grid {
        resolution: 0.05,
        x_sd: [1.5, 1.7],
        x_ed: [1.5, 1.7],
    };
    let e = plan(&m, &grid, true, false).unwrap_err();
    assert_eq!(e.code(), "no_feasible_point");
    assert_eq!(e.field_name(), None);
    // Through the JSON door too, with the counts in the message.
    let body = br#"{"search": {"resolution": 0.05, "x_sd": [1.5, 1.7], "x_ed": [1.5, 1.7]}}"#;
    let e = gaitplan::api::plan_json(body).unwrap_err();
    assert_eq!(e.code(), "no_feasible_point");
    assert!(e.to_string().contains("all 25 of 25"), "{e}");
}

#[test]
fn plan_reports_the_best_point_with_actuators_and_walk() {
    let body =
        br#"{"preset": "paper-fig8", "search": {"resolution": 0.02, "map": true}, "steps": 2}"#;
    let p = gaitplan::api::plan_json(body).unwrap();
    let m = model(Preset::PaperFig8);
    let direct = evaluate(&m, p.hip.knots(), false).unwrap();
    assert_eq!(p.margin, direct.margin);
    assert_eq!(Some(&p.actuators), direct.actuators.as_ref());
    let map = p.search.map.as_ref().unwrap();
    assert_eq!(p.search.evaluated, map.x_sd.len() * map.x_ed.len());
    let walk = p.walk.as_ref().unwrap();
    assert_eq!(walk.steps, 2);
    assert!((walk.margin.steady.min - p.margin.min).abs() < 1e-12);
    // The walk's peaks cover its steady steps, so they are at least the
    // steady period's.
    let steady = HipTrajectory::two_knot(&m.gait, p.hip.knots());
    let a = gaitplan::plan::evaluate::steady_actuators(&m, &steady, false).unwrap();
    assert!(
        walk.actuators.as_ref().unwrap().peak_torque.left_knee >= a.peak_torque.left_knee - 1e-9
    );
}

/// A search told to stop gives up and says how far it got; one never
/// told to stop gives the very same answer as `grid_search`.
#[test]
fn a_stopped_search_reports_how_far_it_got() {
    use gaitplan::plan::search::{grid_search, grid_search_until, Grid};
    use std::sync::atomic::{AtomicUsize, Ordering};
    let model =
        gaitplan::Model::new(Default::default(), Default::default(), Default::default()).unwrap();
    let stage = gaitplan::Stage::new(&model);
    let grid = Grid::paper(&model, 0.002);
    let (a, b) = grid.axes().unwrap();
    let asked = AtomicUsize::new(0);
    let stop_after_100 = || asked.fetch_add(1, Ordering::Relaxed) >= 100;
    match grid_search_until(&stage, &grid, &stop_after_100) {
        Err(gaitplan::Error::Cancelled { evaluated }) => {
            assert!(
                evaluated >= 100 && evaluated < a.len() * b.len() / 2,
                "{evaluated}"
            )
        }
        other => panic!("{other:?}"),
    }
    let small = Grid::paper(&model, 0.02);
    assert_eq!(
        grid_search_until(&stage, &small, &|| false).unwrap(),
        grid_search(&stage, &small).unwrap()
    );
}

/// A resolution or heel-off step far below the axes' 1e-12 end tolerance
/// passed the size estimate `(hi − lo)/step`, and the axis then grew until
/// memory ran out (found by fuzzing: `heel_off_delay` `[0, 5e-210, 4.8e-47]`
/// goes on for 1e35 delays within the tolerance; a step below the spacing
/// of doubles, `0.1 + i·1e-300`, never moves). Both are now refused at once.
#[test]
fn a_step_below_the_spacing_of_doubles_is_refused_not_looped_on() {
    use gaitplan::api::{decode_json, PlanRequest};
    let field = |body: &str| {
        let req = decode_json::<PlanRequest>(body.as_bytes()).expect("decodes");
        let e = req
            .resolve()
            .and_then(|(m, _)| req.delays(&m).map(|_| ()))
            .expect_err("refused");
        e.field_name().map(str::to_string)
    };
    assert_eq!(
        field(r#"{"search": {"resolution": 1e-300, "x_sd": [0.1, 0.1], "x_ed": [0.3, 0.3]}}"#)
            .as_deref(),
        Some("search.resolution")
    );
    assert_eq!(
        field(r#"{"search": {"resolution": 1e-20, "x_sd": [0.1, 0.1], "x_ed": [0.3, 0.3]}}"#)
            .as_deref(),
        Some("search.resolution")
    );
    for delays in [
        "[0.1, 0.1, 1e-300]",
        "[0.0, 5.169518071602554e-210, 4.833696982775268e-47]",
    ] {
        let body = format!(r#"{{"search": {{"resolution": 0.1, "heel_off_delay": {delays}}}}}"#);
        assert_eq!(
            field(&body).as_deref(),
            Some("search.heel_off_delay"),
            "{body}"
        );
    }
    // Ranges of zero width with an ordinary step are still one point.
    let req = decode_json::<PlanRequest>(
        br#"{"search": {"resolution": 0.01, "x_sd": [0.1, 0.1], "x_ed": [0.3, 0.3], "heel_off_delay": [0.05, 0.05, 0.01]}}"#,
    )
    .unwrap();
    let (model, grid) = req.resolve().unwrap();
    assert_eq!(grid.axes().unwrap(), (vec![0.1], vec![0.3]));
    assert_eq!(req.delays(&model).unwrap(), Some(vec![0.05]));
}
