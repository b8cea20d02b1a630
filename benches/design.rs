//! `design` of 1 000 foot motions (docs/api.md `design`): 10 toe-off ×
//! 10 heel-strike angles × 10 apex lifts, each with its own stage and the
//! paper's hip grid at 50 mm, then the front; and the same in 3-D, each
//! candidate's hip the decoupled 3-D plan. Candidates per second =
//! 1 000 / median time.

use criterion::{criterion_group, criterion_main, Criterion};
use gaitplan::api::decode_json;
use gaitplan::api::design::DesignRequest;
use std::hint::black_box;

/// The benchmark's 1 000 candidates, in 3-D with `lateral`.
fn problem(lateral: &str) -> gaitplan::plan::design::Problem {
    let body = format!(
        r#"{{"ranges": {{"toe_off_angle": [-0.36, 0.0, 0.04],
                        "heel_strike_angle": [0.02, 0.2, 0.02],
                        "apex_lift": [0.07, 0.16, 0.01]}},
             "limits": {{"knee": {{"torque": 120.0}}}},
             "hip_search": {{"resolution": 0.05}}{lateral}}}"#
    );
    let request: DesignRequest = decode_json(body.as_bytes()).expect("a valid request");
    let problem = request.resolve().expect("within the bounds");
    assert_eq!(problem.candidates(), 1000);
    problem
}

fn bench_design(c: &mut Criterion) {
    let (plane, spatial) = (problem(""), problem(r#", "lateral": {}"#));
    let mut group = c.benchmark_group("design");
    group.sample_size(10);
    group.bench_function("1000_candidates", |bench| {
        bench.iter(|| gaitplan::plan::design::design(black_box(&plane)).expect("a design"))
    });
    group.bench_function("1000_candidates_3d", |bench| {
        bench.iter(|| gaitplan::plan::design::design(black_box(&spatial)).expect("a design"))
    });
    group.finish();
}

criterion_group!(benches, bench_design);
criterion_main!(benches);
