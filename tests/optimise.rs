//! The optimiser against the paper's grid: never worse, converged to the
//! true two-knot optimum, and better with more knots.

use gaitplan::motion::hip::HipTrajectory;
use gaitplan::plan::optimise::{optimise, HipFamily, Options, Status};
use gaitplan::plan::search::{grid_search, Grid};
use gaitplan::{Gait, HipKnots, Model, Preset, Robot, Sampling, Stage};

fn model(gait: Gait) -> Model {
    Model::new(Robot::default(), gait, Sampling::default()).unwrap()
}

fn others() -> Vec<(&'static str, Gait)> {
    let fig7 = Preset::PaperFig7.gait();
    vec![
        ("fig7", fig7),
        ("fig8", Preset::PaperFig8.gait()),
        (
            "fig7 with heel-off delay",
            Gait {
                heel_off_delay: 0.05,
                ..fig7
            },
        ),
        (
            "short slow steps",
            Gait {
                step_length: 0.4,
                step_period: 1.0,
                double_support: 0.25,
                apex_time: 0.625,
                apex_x: 0.2,
                ..fig7
            },
        ),
        (
            "low hip",
            Gait {
                hip_height: 0.7,
                apex_lift: 0.08,
                ..fig7
            },
        ),
    ]
}

#[test]
fn two_knot_optimum_beats_the_grid_and_matches_a_fine_local_grid() {
    for (name, gait) in others() {
        let m = model(gait);
        let stage = Stage::new(&m);
        let grid = grid_search(&stage, &Grid::paper(&m, 0.005)).unwrap();
        let opt = optimise(&m, &Options::default(), false).unwrap();
        assert_eq!(opt.status, Status::Converged, "{name}");
        assert!(
            opt.margin.min >= grid.best_margin,
            "{name}: optimiser {} < 5 mm grid {}",
            opt.margin.min,
            grid.best_margin
        );
        // A 0.25 mm grid ±2 mm around the optimum finds nothing better.
        let (cx, cy) = (opt.hip.x_sd, opt.hip.x_ed);
        let (bx, by) = m.search_box();
        let clip = |c: f64, [lo, hi]: [f64; 2]| [(c - 0.002).max(lo), (c + 0.002).min(hi)];
        let fine = grid_search(
            &stage,
            &Grid {
                resolution: 0.00025,
                x_sd: clip(cx, bx),
                x_ed: clip(cy, by),
            },
        )
        .unwrap();
        assert!(
            (opt.margin.min - fine.best_margin).abs() < 1e-5 || opt.margin.min > fine.best_margin,
            "{name}: optimiser {} vs 0.25 mm grid {}",
            opt.margin.min,
            fine.best_margin
        );
    }
}

#[test]
fn more_knots_give_strictly_more_margin_and_stay_feasible() {
    for preset in [Preset::PaperFig7, Preset::PaperFig8] {
        let m = model(preset.gait());
        let base = optimise(&m, &Options::default(), false).unwrap();
        let mut last = base.margin.min;
        for k in [1, 2] {
            let opt = optimise(
                &m,
                &Options {
                    knots_per_phase: k,
                    ..Options::default()
                },
                false,
            )
            .unwrap();
            assert!(
                opt.margin.min > last + 1e-3,
                "{preset:?} m={k}: {} vs {last}",
                opt.margin.min
            );
            last = opt.margin.min;
            assert_eq!(opt.hip.knots.len(), 2 + 2 * k);
            let (bx, by) = m.search_box();
            assert!(opt.hip.x_sd >= bx[0] - 1e-9 && opt.hip.x_sd <= bx[1] + 1e-9);
            assert!(opt.hip.x_ed >= by[0] - 1e-9 && opt.hip.x_ed <= by[1] + 1e-9);
            // The hip is the C² periodic spline through the reported knots,
            // reachable at every instant (evaluate would fail otherwise).
            let times: Vec<f64> = opt.hip.knots.iter().map(|k| k.t).collect();
            let xs: Vec<f64> = opt.hip.knots.iter().map(|k| k.x).collect();
            let hip = HipTrajectory::through(&m.gait, &times, &xs);
            let again = Stage::new(&m).margin(&hip).unwrap();
            assert_eq!(again.min, opt.margin.min);
            let (a, b) = (hip.eval(0.0), hip.eval(m.gait.step_period));
            assert!((b.v - a.v - m.gait.step_length).abs() < 1e-12);
            assert!((b.d - a.d).abs() < 1e-9 && (b.dd - a.dd).abs() < 1e-8);
        }
    }
}

#[test]
fn many_knots_beat_zmp_preview_control() {
    // Independently measured under docs/model.md: ZMP preview control with its
    // full-model second stage reaches +11.6 mm (Fig. 7) and +112.6 mm
    // (Fig. 8) at 1.3–1.5 m/s² RMS hip acceleration.
    for (preset, m_knots, target) in [
        (Preset::PaperFig7, 8, 0.0116),
        (Preset::PaperFig8, 16, 0.1126),
    ] {
        let m = model(preset.gait());
        let opt = optimise(
            &m,
            &Options {
                knots_per_phase: m_knots,
                max_iterations: 200,
                ..Options::default()
            },
            false,
        )
        .unwrap();
        assert!(opt.margin.min > target, "{preset:?}: {}", opt.margin.min);
        assert!(
            opt.hip_rms_acceleration <= 1.5,
            "{preset:?}: {}",
            opt.hip_rms_acceleration
        );
    }
}

#[test]
fn zmp_jacobian_matches_finite_differences() {
    let m = model(Preset::PaperFig7.gait());
    let stage = Stage::new(&m);
    let times: Vec<f64> = stage.instant_times().collect();
    let fam = HipFamily::new(&m.gait, 2, &times);
    let p = fam.from_two_knot(HipKnots {
        x_sd: 0.15,
        x_ed: 0.29,
    });
    let lin = stage.linearise(&fam.trajectory(&p)).unwrap();
    let h = 1e-6;
    for k in 0..fam.len() {
        let shifted = |s: f64| {
            let mut q = p.clone();
            q[k] += s;
            stage.linearise(&fam.trajectory(&q)).unwrap()
        };
        let (lo, hi) = (shifted(-h), shifted(h));
        for i in (0..lin.len()).step_by(7) {
            let g = lin[i].zmp_gradient;
            let exact: f64 = (0..3).map(|o| g[o] * fam.basis[o][(i, k)]).sum();
            let fd = (hi[i].lower - lo[i].lower) / (2.0 * h);
            assert!(
                (exact - fd).abs() < 1e-5 * (1.0 + fd.abs()),
                "knot {k}, instant {i}: {exact} vs {fd}"
            );
            let (l, dl) = lin[i].legs[0];
            let fd_leg = (hi[i].legs[0].0 - lo[i].legs[0].0) / (2.0 * h);
            assert!((dl * fam.basis[0][(i, k)] - fd_leg).abs() < 1e-6, "{l}");
        }
    }
}

#[test]
fn infeasible_start_is_restored_not_a_panic() {
    let m = model(Preset::PaperFig8.gait());
    // Fig. 8 at the box corner (0, 0.5) cannot reach its feet.
    let opt = optimise(
        &m,
        &Options {
            start: Some(HipKnots {
                x_sd: 0.0,
                x_ed: 0.5,
            }),
            ..Options::default()
        },
        false,
    )
    .unwrap();
    assert_eq!(opt.status, Status::InfeasibleStart);
    assert!(opt
        .margin
        .warnings
        .iter()
        .any(|w| w.code == "infeasible_start"));
    assert!(opt.margin.min > 0.0);
}

#[test]
fn bad_options_name_their_field() {
    let m = model(Preset::PaperFig7.gait());
    for (o, field) in [
        (
            Options {
                knots_per_phase: 33,
                ..Options::default()
            },
            "knots_per_phase",
        ),
        (
            Options {
                smoothness_weight: -1.0,
                ..Options::default()
            },
            "smoothness_weight",
        ),
        (
            Options {
                max_iterations: 0,
                ..Options::default()
            },
            "max_iterations",
        ),
        (
            Options {
                tolerance: 0.0,
                ..Options::default()
            },
            "tolerance",
        ),
        (
            Options {
                start: Some(HipKnots {
                    x_sd: f64::NAN,
                    x_ed: 0.3,
                }),
                ..Options::default()
            },
            "start.x_sd",
        ),
    ] {
        let e = optimise(&m, &o, false).unwrap_err();
        assert_eq!(e.field_name(), Some(field));
    }
}

/// The SQP's QPs solved exactly by the active-set method reach Clarabel's
/// optimum (docs/model.md §9, *The QP solver*): both presets, every
/// `knots_per_phase`, driven to the optimum (`tolerance` 1e-10).
#[test]
fn the_active_set_qp_reaches_clarabels_optimum() {
    use gaitplan::plan::optimise::qp::Solver;
    for preset in [Preset::PaperFig7, Preset::PaperFig8] {
        let m = model(preset.gait());
        for k in 0..=32 {
            let run = |solver| {
                let o = Options {
                    knots_per_phase: k,
                    tolerance: 1e-10,
                    max_iterations: 1000,
                    solver,
                    ..Options::default()
                };
                optimise(&m, &o, false).unwrap()
            };
            let (exact, reference) = (run(Solver::ActiveSet), run(Solver::Clarabel));
            assert_eq!(exact.status, Status::Converged, "{preset:?} m = {k}");
            let gap = (exact.margin.min - reference.margin.min).abs();
            assert!(gap <= 1e-6, "{preset:?} m = {k}: {gap:e} m apart");
        }
    }
}

/// The same in 3-D, for every `knots_per_phase` the active-set method takes
/// (its null space up to 100 dimensions: `m ≤ 24`; above, Clarabel solves
/// either way), at the default tolerance.
#[test]
fn the_active_set_qp_reaches_clarabels_3d_optimum() {
    use gaitplan::model::lateral::{Lateral, LateralSpec, LinkOverrides};
    use gaitplan::plan::optimise::optimise_lateral_until;
    use gaitplan::plan::optimise::qp::Solver;
    for preset in [Preset::PaperFig7, Preset::PaperFig8] {
        let m = model(preset.gait());
        let l = Lateral::new(&m.robot, LateralSpec::default(), LinkOverrides::default()).unwrap();
        for k in 0..=24 {
            let run = |solver| {
                let o = Options {
                    knots_per_phase: k,
                    solver,
                    ..Options::default()
                };
                optimise_lateral_until(&m, &l, l.default_knots(), &o, false, &|| false).unwrap()
            };
            let (exact, reference) = (run(Solver::ActiveSet), run(Solver::Clarabel));
            assert_eq!(exact.status, reference.status, "{preset:?} m = {k}");
            let gap = (exact.margin.min - reference.margin.min).abs();
            assert!(gap <= 1e-6, "{preset:?} m = {k}: {gap:e} m apart");
        }
    }
}
