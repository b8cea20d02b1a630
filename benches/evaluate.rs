//! One steady-period evaluation of the paper case (Fig. 7 at its 5 mm grid
//! optimum): from scratch, the report on a kept stage (a service call), and
//! the margin alone on a prepared stage (the search's hot path).

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use gaitplan::motion::hip::HipTrajectory;
use gaitplan::plan::evaluate::evaluate_on;
use gaitplan::{evaluate, HipKnots, Model, Preset, Robot, Sampling, Stage};

fn model(dt: f64) -> Model {
    let sampling = Sampling {
        dt,
        ..Sampling::default()
    };
    Model::new(Robot::default(), Preset::PaperFig7.gait(), sampling).unwrap()
}

fn bench(c: &mut Criterion) {
    let hip = HipKnots {
        x_sd: 0.17,
        x_ed: 0.30,
    };
    for (name, dt) in [("5ms", 0.005), ("1ms", 0.001)] {
        let m = model(dt);
        c.bench_function(&format!("evaluate/full/{name}"), |b| {
            b.iter(|| evaluate(black_box(&m), black_box(hip), false).unwrap())
        });
        c.bench_function(&format!("evaluate/stage/{name}"), |b| {
            b.iter(|| Stage::new(black_box(&m)))
        });
        let stage = Stage::new(&m);
        // What a service call on a kept stage runs: the margin report and
        // the actuator peaks.
        c.bench_function(&format!("evaluate/kept/{name}"), |b| {
            b.iter(|| evaluate_on(black_box(&stage), black_box(hip), false).unwrap())
        });
        c.bench_function(&format!("evaluate/margin/{name}"), |b| {
            b.iter(|| {
                let h = HipTrajectory::two_knot(&m.gait, black_box(hip));
                stage.margin(&h).unwrap()
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
