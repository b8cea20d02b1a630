//! One client's `Replan` latency over gRPC on a kept walk (docs/performance.md,
//! *Replanning*): the quarter turn of `benches/replan.rs`, replanned from
//! its plan's state with four steps to go, each call warm-started from the
//! previous answer; the first call (which plans and keeps the walk) is not
//! counted.
//!
//! With `--stream HZ` it sends the same warm-started state `N` times over
//! one `ReplanStream` at `HZ` per second instead, and counts the answers
//! and the states the server dropped.
//!
//! With `--advance` each call is instead the plan's state one control tick
//! (10 ms) after the previous call's, warm-started from its answer: a
//! control loop's calls, where no two QPs are the same.
//!
//! usage: cargo run --release --example replan_latency -- [--grpc ADDR] [--calls N] [--stream HZ | --advance]
//! against a running `gaitplan serve`; prints the median, p90, p99 and max.

use gaitplan::api::proto::pb;
use serde_json::{json, Value};
use std::time::Instant;

#[path = "../benches/common/mod.rs"]
mod common;

/// The walk's replan requests from its optimised plan's state at `t` and
/// at the `count − 1` control ticks of 10 ms after it, as protobuf.
fn requests(t: f64, count: usize) -> Vec<pb::ReplanRequest> {
    let walk = json!({"preset": "paper-fig8", "lateral": {}, "knots_per_phase": 16,
                      "footsteps": serde_json::from_str::<Value>(&common::quarter_turn()).unwrap()});
    let mut with_series = walk.clone();
    with_series["output"] = json!({"series": true});
    let plan = gaitplan::api::optimise_json(with_series.to_string().as_bytes()).unwrap();
    let s = plan.walk.unwrap().series.unwrap();
    let k0 = s.t.iter().position(|&u| u >= t - 1e-9).unwrap();
    let dt = s.t[k0 + 1] - s.t[k0];
    let per_tick = (0.01 / dt).round() as usize;
    let walk: gaitplan::api::OptimiseRequest =
        gaitplan::api::decode_json(walk.to_string().as_bytes()).unwrap();
    let at = |k: usize| {
        let d = |v: &[f64]| (v[k + 1] - v[k - 1]) / (2.0 * dt);
        let dd = |v: &[f64]| (v[k + 1] - 2.0 * v[k] + v[k - 1]) / (dt * dt);
        pb::ReplanRequest {
            walk: Some(pb::OptimiseRequest {
                preset: walk.preset.clone(),
                knots_per_phase: walk.knots_per_phase,
                lateral: Some(pb::LateralInput::default()),
                footsteps: walk
                    .footsteps
                    .clone()
                    .unwrap()
                    .into_iter()
                    .map(|f| pb::FootstepInput {
                        side: f.side,
                        x: f.x,
                        y: f.y,
                        z: f.z,
                        yaw: f.yaw,
                        gait: None,
                    })
                    .collect(),
                ..Default::default()
            }),
            from: Some(pb::ReplanFrom {
                t: Some(s.t[k]),
                hip: Some(pb::ReplanHip {
                    x: Some(s.hip_x[k]),
                    y: Some(s.hip_y[k]),
                    z: Some(s.hip_z[k]),
                    yaw: Some(s.hip_yaw[k]),
                    velocity: Some(pb::ReplanRate {
                        x: Some(d(&s.hip_x)),
                        y: Some(d(&s.hip_y)),
                        yaw: Some(d(&s.hip_yaw)),
                    }),
                    acceleration: Some(pb::ReplanAcceleration {
                        x: Some(dd(&s.hip_x)),
                        y: Some(dd(&s.hip_y)),
                    }),
                }),
                ..Default::default()
            }),
        }
    };
    (0..count).map(|i| at(k0 + i * per_tick)).collect()
}

#[tokio::main]
async fn main() {
    let mut args = std::env::args().skip(1);
    let (mut grpc, mut calls, mut stream) = ("127.0.0.1:50051".to_string(), 100usize, None);
    let mut advance = false;
    while let Some(a) = args.next() {
        match a.as_str() {
            "--grpc" => grpc = args.next().expect("--grpc ADDR"),
            "--calls" => calls = args.next().expect("--calls N").parse().expect("a count"),
            "--advance" => advance = true,
            "--stream" => {
                stream = Some(
                    args.next()
                        .expect("--stream HZ")
                        .parse::<f64>()
                        .expect("a rate"),
                )
            }
            other => panic!("unknown argument {other}"),
        }
    }
    let mut c = pb::planner_client::PlannerClient::connect(format!("http://{grpc}"))
        .await
        .expect("gRPC connects");
    // Mid single support of the step landing on footstep 6: four to go.
    let t = 3.6 + 0.18 + 0.5 * (0.9 - 0.18);
    if advance {
        return advancing(&mut c, requests(t, calls + 1)).await;
    }
    let mut req = requests(t, 1).remove(0);
    let first = c.replan(req.clone()).await.expect("replans").into_inner();
    req.from.as_mut().unwrap().warm_start = first.hip;
    if let Some(hz) = stream {
        return stream_at(&mut c, req, calls, hz).await;
    }
    let mut times = Vec::with_capacity(calls);
    for _ in 0..calls {
        let start = Instant::now();
        let r = c.replan(req.clone()).await.expect("replans").into_inner();
        times.push(start.elapsed().as_secs_f64() * 1e3);
        assert_eq!(r.kept, Some(true));
    }
    times.sort_by(f64::total_cmp);
    let at = |q: f64| times[((times.len() - 1) as f64 * q).round() as usize];
    println!(
        "{calls} warm Replan calls over gRPC: median {:.1} ms, p90 {:.1} ms, p99 {:.1} ms, max {:.1} ms",
        at(0.5),
        at(0.9),
        at(0.99),
        times[times.len() - 1]
    );
}

/// `calls` states over one `ReplanStream`, one every `1/hz` s: how many
/// were answered and dropped, and each answer's delay after its state.
async fn stream_at(
    c: &mut pb::planner_client::PlannerClient<tonic::transport::Channel>,
    req: pb::ReplanRequest,
    calls: usize,
    hz: f64,
) {
    let (tx, rx) = tokio::sync::mpsc::channel(calls);
    let sent = std::sync::Arc::new(std::sync::Mutex::new(Vec::with_capacity(calls)));
    let clock = sent.clone();
    tokio::spawn(async move {
        let mut tick = tokio::time::interval(std::time::Duration::from_secs_f64(1.0 / hz));
        tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Burst);
        for _ in 0..calls {
            tick.tick().await;
            clock.lock().unwrap().push(Instant::now());
            tx.send(req.clone()).await.expect("the stream is open");
        }
    });
    let mut answers = c
        .replan_stream(tokio_stream::wrappers::ReceiverStream::new(rx))
        .await
        .expect("the stream opens")
        .into_inner();
    let (mut answered, mut dropped, mut delays) = (0usize, 0u64, Vec::new());
    while answered + (dropped as usize) < calls {
        let item = answers
            .message()
            .await
            .expect("an item")
            .expect("not ended");
        let index = item.index.expect("an index") as usize;
        delays.push(sent.lock().unwrap()[index].elapsed().as_secs_f64() * 1e3);
        dropped += item.dropped.unwrap_or(0);
        answered += 1;
        assert!(
            matches!(
                item.result,
                Some(pb::replan_stream_item::Result::Response(_))
            ),
            "state {index} answered with an error"
        );
    }
    delays.sort_by(f64::total_cmp);
    let at = |q: f64| delays[((delays.len() - 1) as f64 * q).round() as usize];
    println!(
        "{calls} warm states at {hz} Hz over one ReplanStream: {answered} answered, {dropped} \
         dropped; answer after its state: median {:.1} ms, p99 {:.1} ms, max {:.1} ms",
        at(0.5),
        at(0.99),
        delays[delays.len() - 1]
    );
}

/// `Replan` calls at successive ticks, each warm-started from the answer
/// before it; the first (which plans and keeps the walk) is not counted.
async fn advancing(
    c: &mut pb::planner_client::PlannerClient<tonic::transport::Channel>,
    states: Vec<pb::ReplanRequest>,
) {
    let mut warm = None;
    let mut times = Vec::with_capacity(states.len());
    for (i, mut req) in states.into_iter().enumerate() {
        req.from.as_mut().unwrap().warm_start = warm.take();
        let start = Instant::now();
        let r = c.replan(req).await.expect("replans").into_inner();
        if i > 0 {
            times.push(start.elapsed().as_secs_f64() * 1e3);
            assert_eq!(r.kept, Some(true));
        }
        warm = r.hip;
    }
    times.sort_by(f64::total_cmp);
    let at = |q: f64| times[((times.len() - 1) as f64 * q).round() as usize];
    println!(
        "{} Replan calls over gRPC, 10 ms apart in the walk, each warm-started from the \
         previous answer: median {:.1} ms, p90 {:.1} ms, p99 {:.1} ms, max {:.1} ms",
        times.len(),
        at(0.5),
        at(0.9),
        at(0.99),
        times[times.len() - 1]
    );
}
