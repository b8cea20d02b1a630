//! The stages under one evaluation, and the cost of encoding a full series
//! response as JSON and as protobuf (paper case, Fig. 7, dt 5 ms).

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use gaitplan::api::proto::pb;
use gaitplan::model::spline::Spline;
use gaitplan::motion::foot::FootTrajectory;
use gaitplan::motion::hip::HipTrajectory;
use gaitplan::{evaluate, HipKnots, Model, Preset, Robot, Sampling};
use prost::Message;

fn bench(c: &mut Criterion) {
    let m = Model::new(
        Robot::default(),
        Preset::PaperFig7.gait(),
        Sampling::default(),
    )
    .unwrap();
    let hip = HipKnots {
        x_sd: 0.17,
        x_ed: 0.30,
    };
    let t = [0.0, 0.18, 0.54, 0.9, 1.08];
    let f = [0.0, 0.07, 0.25, 0.93, 1.0];
    c.bench_function("spline/clamped_5_knots", |b| {
        b.iter(|| Spline::clamped(black_box(&t), black_box(&f), 0.0, 0.0))
    });
    c.bench_function("spline/periodic_2_knots", |b| {
        b.iter(|| HipTrajectory::two_knot(black_box(&m.gait), black_box(hip)))
    });
    c.bench_function("foot/trajectories", |b| {
        b.iter(|| FootTrajectory::new(black_box(&m.robot), black_box(&m.gait)))
    });
    let report = evaluate(&m, hip, true).unwrap();
    c.bench_function("encode/json_series", |b| {
        b.iter(|| serde_json::to_vec(black_box(&report)).unwrap())
    });
    c.bench_function("encode/protobuf_series", |b| {
        b.iter(|| pb::EvaluateResponse::from(black_box(&report)).encode_to_vec())
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
