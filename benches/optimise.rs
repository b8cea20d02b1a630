//! `optimise` with 0, 1, 2 and 16 extra knots per phase against the paper's
//! grid search at 5 mm and 1 mm, on the paper case (Fig. 7), and with 16 on
//! Fig. 8 (the one that beats ZMP preview control there).

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use gaitplan::plan::optimise::{optimise, Options};
use gaitplan::plan::search::{plan, Grid};
use gaitplan::{Model, Preset, Robot, Sampling};

fn bench(c: &mut Criterion) {
    let m = Model::new(
        Robot::default(),
        Preset::PaperFig7.gait(),
        Sampling::default(),
    )
    .unwrap();
    let mut g = c.benchmark_group("optimise_vs_grid");
    g.sample_size(10);
    for res in [0.005, 0.001] {
        let grid = Grid::paper(&m, res);
        g.bench_function(format!("plan/{}mm", res * 1000.0), |b| {
            b.iter(|| plan(black_box(&m), &grid, false, false).unwrap())
        });
    }
    for k in [0, 1, 2, 16] {
        let o = Options {
            knots_per_phase: k,
            ..Options::default()
        };
        g.bench_function(format!("optimise/m{k}"), |b| {
            b.iter(|| optimise(black_box(&m), &o, false).unwrap())
        });
    }
    let fig8 = Model::new(
        Robot::default(),
        Preset::PaperFig8.gait(),
        Sampling::default(),
    )
    .unwrap();
    let o = Options {
        knots_per_phase: 16,
        ..Options::default()
    };
    g.bench_function("optimise/fig8/m16", |b| {
        b.iter(|| optimise(black_box(&fig8), &o, false).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
