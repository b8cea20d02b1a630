//! `plan` on the paper's case (docs/model.md §8): the whole grid search plus the
//! report at the best point, at the 5 mm and 1 mm resolutions quoted in the
//! docs. Evaluations per second = grid points / median time.

use criterion::{criterion_group, criterion_main, Criterion};
use gaitplan::plan::search::{plan, Grid};
use gaitplan::{Model, Preset, Robot, Sampling};
use std::hint::black_box;

fn bench_plan(c: &mut Criterion) {
    let model = Model::new(
        Robot::default(),
        Preset::PaperFig7.gait(),
        Sampling::default(),
    )
    .expect("the paper's case is valid");
    let mut group = c.benchmark_group("plan_paper_fig7");
    group.sample_size(10);
    for (name, resolution) in [("5mm", 0.005), ("1mm", 0.001)] {
        let grid = Grid::paper(&model, resolution);
        let (a, b) = grid.axes().expect("valid grid");
        eprintln!("plan {name}: {} grid points", a.len() * b.len());
        group.bench_function(name, |bench| {
            bench
                .iter(|| plan(black_box(&model), black_box(&grid), false, false).expect("feasible"))
        });
    }
    group.finish();
}

criterion_group!(benches, bench_plan);
criterion_main!(benches);
