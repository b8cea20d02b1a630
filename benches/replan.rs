//! What a replan costs on a kept walk (docs/model.md §12, *Replanning*;
//! docs/performance.md): docs/walk.md §8's quarter turn in 8 steps,
//! optimised, replanned at mid single support with four steps to go: on
//! the plan, on the plan warm-started from the previous answer, and 2 cm
//! and 0.1 m/s off it in x and y.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use gaitplan::api::replan::ReplanRequest;
use gaitplan::plan::Job;
use serde_json::{json, Value};

mod common;

fn bench(c: &mut Criterion) {
    let walk = json!({"preset": "paper-fig8", "lateral": {}, "knots_per_phase": 16,
                      "footsteps": serde_json::from_str::<Value>(&common::quarter_turn()).unwrap()});
    let mut with_series = walk.clone();
    with_series["output"] = json!({"series": true});
    let plan = gaitplan::api::optimise_json(with_series.to_string().as_bytes()).unwrap();
    let s = plan.walk.unwrap().series.unwrap();
    // Mid single support of the step landing on footstep 6: four to go.
    let t = 3.6 + 0.18 + 0.5 * (0.9 - 0.18);
    let k = s.t.iter().position(|&u| u >= t - 1e-9).unwrap();
    let dt = s.t[k + 1] - s.t[k];
    let d = |v: &[f64]| (v[k + 1] - v[k - 1]) / (2.0 * dt);
    let dd = |v: &[f64]| (v[k + 1] - 2.0 * v[k] + v[k - 1]) / (dt * dt);
    let from = |off: f64, rate: f64| {
        json!({"t": s.t[k], "hip": {
            "x": s.hip_x[k] + off, "y": s.hip_y[k] + off, "z": s.hip_z[k], "yaw": s.hip_yaw[k],
            "velocity": {"x": d(&s.hip_x) + rate, "y": d(&s.hip_y) + rate, "yaw": d(&s.hip_yaw)},
            "acceleration": {"x": dd(&s.hip_x), "y": dd(&s.hip_y)}}})
    };
    let job = |from: Value| {
        let mut r = walk.clone();
        r["from"] = from;
        let req: ReplanRequest = gaitplan::api::decode_json(r.to_string().as_bytes()).unwrap();
        req.call_job().unwrap()
    };
    let on = job(from(0.0, 0.0));
    let previous = on.run().unwrap();
    let mut warm = from(0.0, 0.0);
    warm["warm_start"] = serde_json::to_value(&previous.hip).unwrap();
    let cases = [
        ("on_plan", on),
        ("on_plan_warm", job(warm)),
        ("off_2cm_0.1mps", job(from(0.02, 0.1))),
    ];
    let mut g = c.benchmark_group("replan/fig8/quarter_turn/next_4_steps");
    g.sample_size(20);
    for (name, job) in &cases {
        let out = job.run().unwrap();
        assert!(out.kept && out.capturable, "{name}");
        g.bench_function(*name, |b| b.iter(|| black_box(job).run().unwrap()));
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
