//! What the lateral plane costs (docs/model.md §11): one hip's margin on a
//! prepared stage, sagittal against 3-D (spatial legs, frame rates, support
//! polygon), and the stages themselves, at fig8's check hip; the 5 mm plan,
//! sagittal and decoupled 3-D; and the joint x–y optimiser at the knot
//! counts of the README's table.

use criterion::{black_box, criterion_group, criterion_main, Criterion};

mod common;
use common::quarter_turn;
use gaitplan::model::lateral::{Lateral, LateralKnots, LateralSpec, LinkOverrides};
use gaitplan::motion::hip::HipTrajectory;
use gaitplan::motion::sway::Sway;
use gaitplan::plan::optimise::{optimise_lateral_until, Options};
use gaitplan::plan::spatial::SpatialStage;
use gaitplan::{HipKnots, Model, Preset, Robot, Sampling, Stage};

fn bench(c: &mut Criterion) {
    let hip = HipKnots {
        x_sd: 0.17,
        x_ed: 0.325,
    };
    let knots = LateralKnots {
        y_s: -0.025,
        y_e: 0.03,
    };
    let m = Model::new(
        Robot::default(),
        Preset::PaperFig8.gait(),
        Sampling::default(),
    )
    .unwrap();
    let l = Lateral::new(&m.robot, LateralSpec::default(), LinkOverrides::default()).unwrap();
    let planar = Stage::new(&m);
    let spatial = SpatialStage::new(&m, &l).unwrap();
    c.bench_function("lateral/margin/sagittal", |b| {
        b.iter(|| {
            let h = HipTrajectory::two_knot(&m.gait, black_box(hip));
            planar.margin(&h).unwrap()
        })
    });
    c.bench_function("lateral/margin/3d", |b| {
        b.iter(|| {
            let h = HipTrajectory::two_knot(&m.gait, black_box(hip));
            let s = Sway::two_knot(&m.gait, black_box(knots));
            spatial.margin(&h, &s).unwrap()
        })
    });
    c.bench_function("lateral/stage/sagittal", |b| {
        b.iter(|| Stage::new(black_box(&m)))
    });
    c.bench_function("lateral/stage/3d", |b| {
        b.iter(|| SpatialStage::new(black_box(&m), &l).unwrap())
    });
    // The 5 mm plan end to end (request JSON to answer): the paper's grid,
    // and the decoupled 3-D one (the x grid on the 3-D model's sagittal_min,
    // then the y grid on the 3-D margin).
    let mut g = c.benchmark_group("lateral/plan");
    g.sample_size(10);
    for (name, body) in [
        ("sagittal", r#"{"preset": "paper-fig8"}"#),
        ("3d", r#"{"preset": "paper-fig8", "lateral": {}}"#),
    ] {
        g.bench_function(name, |b| {
            b.iter(|| gaitplan::api::plan_answer_json(black_box(body.as_bytes())).unwrap())
        });
    }
    g.finish();
    let mut g = c.benchmark_group("lateral/optimise");
    g.sample_size(10);
    let fig7 = Model::new(
        Robot::default(),
        Preset::PaperFig7.gait(),
        Sampling::default(),
    )
    .unwrap();
    for (name, model, k) in [
        ("fig7/m2", &fig7, 2),
        ("fig8/m0", &m, 0),
        ("fig8/m32", &m, 32),
    ] {
        let o = Options {
            knots_per_phase: k,
            ..Options::default()
        };
        g.bench_function(name, |b| {
            b.iter(|| {
                optimise_lateral_until(black_box(model), &l, l.default_knots(), &o, false, &|| {
                    false
                })
                .unwrap()
            })
        });
    }
    g.finish();
    // A walk of 8 steps from rest to rest, end to end: the steady optimum,
    // then both transitions shaped on their 3-D margins (docs/walk.md §7).
    let mut g = c.benchmark_group("lateral/walk");
    g.sample_size(10);
    // docs/walk.md §8's quarter turn in 8 steps as footsteps, optimised.
    let turn = format!(
        r#"{{"preset": "paper-fig8", "lateral": {{}}, "knots_per_phase": 16, "footsteps": {}}}"#,
        quarter_turn()
    );
    for (name, body) in [
        (
            "optimise/fig8/m16/8_steps",
            r#"{"preset": "paper-fig8", "lateral": {}, "knots_per_phase": 16, "steps": 8}"#,
        ),
        (
            "plan/fig8/8_steps",
            r#"{"preset": "paper-fig8", "lateral": {}, "steps": 8}"#,
        ),
        (
            "optimise/fig8/m16/footsteps_quarter_turn_8_steps",
            turn.as_str(),
        ),
    ] {
        g.bench_function(name, |b| {
            b.iter(|| match name.split('/').next() {
                Some("plan") => gaitplan::api::plan_answer_json(black_box(body.as_bytes()))
                    .map(drop)
                    .unwrap(),
                _ => gaitplan::api::optimise_json(black_box(body.as_bytes()))
                    .map(drop)
                    .unwrap(),
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
