//! Closed-loop load generator for `gaitplan serve`: `N` clients each send
//! one request, wait for the answer, and send the next, for a bounded time,
//! over HTTP JSON, HTTP protobuf or gRPC. Reports throughput and latency
//! percentiles of the successful answers, and counts every other outcome.
//!
//! ```sh
//! cargo run --release -- serve &
//! cargo run --release --example loadgen -- --mode json --op evaluate --clients 64 --seconds 10
//! ```
//! Loopback only: it talks to the addresses given (default 127.0.0.1).

use gaitplan::api::proto::pb;
use prost::Message;
use std::time::{Duration, Instant};
use tokio::task::JoinSet;

#[derive(Clone, Copy, PartialEq)]
enum Mode {
    Json,
    Protobuf,
    Grpc,
}

struct Args {
    mode: Mode,
    op: String,
    clients: usize,
    seconds: f64,
    http: String,
    grpc: String,
    body: String,
}

fn args() -> Args {
    let mut a = Args {
        mode: Mode::Json,
        op: "evaluate".into(),
        clients: 64,
        seconds: 10.0,
        http: "127.0.0.1:8080".into(),
        grpc: "127.0.0.1:50051".into(),
        body: String::new(),
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || it.next().unwrap_or_else(|| panic!("{flag} needs a value"));
        match flag.as_str() {
            "--mode" => {
                a.mode = match value().as_str() {
                    "json" => Mode::Json,
                    "protobuf" => Mode::Protobuf,
                    "grpc" => Mode::Grpc,
                    m => panic!("--mode json|protobuf|grpc, not {m}"),
                }
            }
            "--op" => a.op = value(),
            "--clients" => a.clients = value().parse().expect("--clients N"),
            "--seconds" => a.seconds = value().parse().expect("--seconds S"),
            "--http" => a.http = value(),
            "--grpc" => a.grpc = value(),
            "--body" => a.body = value(),
            f => panic!("unknown flag {f}"),
        }
    }
    if a.body.is_empty() {
        a.body = match a.op.as_str() {
            "evaluate" => r#"{"preset": "paper-fig7", "hip": {"x_sd": 0.17, "x_ed": 0.3}}"#,
            "plan" => r#"{"preset": "paper-fig7", "search": {"resolution": 0.01}}"#,
            op => panic!("--op evaluate|plan, not {op}"),
        }
        .into();
    }
    a
}

/// The request as protobuf, by the server's own decoding of the JSON DTO.
fn protobuf_body(a: &Args) -> Vec<u8> {
    match a.op.as_str() {
        "evaluate" => evaluate_message(&a.body).encode_to_vec(),
        _ => plan_message(&a.body).encode_to_vec(),
    }
}

fn evaluate_message(json: &str) -> pb::EvaluateRequest {
    let r: gaitplan::api::EvaluateRequest = gaitplan::api::decode_json(json.as_bytes()).unwrap();
    let hip = r.hip.unwrap();
    pb::EvaluateRequest {
        preset: r.preset,
        hip: Some(pb::HipInput {
            x_sd: hip.x_sd,
            x_ed: hip.x_ed,
            ..Default::default()
        }),
        ..Default::default()
    }
}

fn plan_message(json: &str) -> pb::PlanRequest {
    let r: gaitplan::api::PlanRequest = gaitplan::api::decode_json(json.as_bytes()).unwrap();
    let s = r.search.unwrap_or_default();
    pb::PlanRequest {
        preset: r.preset,
        search: Some(pb::SearchInput {
            resolution: s.resolution,
            ..Default::default()
        }),
        ..Default::default()
    }
}

/// What one client saw: latencies of the answers that succeeded, and the
/// counts of shed (429 / RESOURCE_EXHAUSTED) and other failures.
#[derive(Default)]
struct Seen {
    ok: Vec<Duration>,
    shed: u64,
    failed: u64,
}

async fn http_client(a: &Args, until: Instant) -> Seen {
    let c = reqwest::Client::new();
    let url = format!("http://{}/v1/{}", a.http, a.op);
    let (ct, body) = match a.mode {
        Mode::Protobuf => ("application/x-protobuf", protobuf_body(a)),
        _ => ("application/json", a.body.clone().into_bytes()),
    };
    let mut seen = Seen::default();
    while Instant::now() < until {
        let t = Instant::now();
        let r = c
            .post(&url)
            .header("content-type", ct)
            .header("accept", ct)
            .body(body.clone())
            .send()
            .await;
        match r {
            Ok(r) if r.status() == 200 => match r.bytes().await {
                Ok(_) => seen.ok.push(t.elapsed()),
                Err(_) => seen.failed += 1,
            },
            Ok(r) if r.status() == 429 => seen.shed += 1,
            _ => seen.failed += 1,
        }
    }
    seen
}

async fn grpc_client(a: &Args, until: Instant) -> Seen {
    let mut c = pb::planner_client::PlannerClient::connect(format!("http://{}", a.grpc))
        .await
        .expect("the gRPC listener answers");
    let evaluate = a.op == "evaluate";
    let (eval, plan) = if evaluate {
        (evaluate_message(&a.body), pb::PlanRequest::default())
    } else {
        (pb::EvaluateRequest::default(), plan_message(&a.body))
    };
    let mut seen = Seen::default();
    while Instant::now() < until {
        let t = Instant::now();
        let r = if evaluate {
            c.evaluate(eval.clone()).await.map(|_| ())
        } else {
            c.plan(plan.clone()).await.map(|_| ())
        };
        match r {
            Ok(()) => seen.ok.push(t.elapsed()),
            Err(s) if s.code() == tonic::Code::ResourceExhausted => seen.shed += 1,
            Err(_) => seen.failed += 1,
        }
    }
    seen
}

#[tokio::main]
async fn main() {
    let a = std::sync::Arc::new(args());
    let start = Instant::now();
    let until = start + Duration::from_secs_f64(a.seconds);
    let mut set = JoinSet::new();
    for _ in 0..a.clients {
        let a = a.clone();
        set.spawn(async move {
            match a.mode {
                Mode::Grpc => grpc_client(&a, until).await,
                _ => http_client(&a, until).await,
            }
        });
    }
    let mut all = Seen::default();
    while let Some(s) = set.join_next().await {
        let s = s.expect("a client task");
        all.ok.extend(s.ok);
        all.shed += s.shed;
        all.failed += s.failed;
    }
    let wall = start.elapsed().as_secs_f64();
    all.ok.sort();
    let pct = |p: f64| {
        all.ok
            .get(((all.ok.len() as f64 * p) as usize).min(all.ok.len().saturating_sub(1)))
            .map_or(f64::NAN, |d| d.as_secs_f64() * 1e3)
    };
    let mode = match a.mode {
        Mode::Json => "http-json",
        Mode::Protobuf => "http-protobuf",
        Mode::Grpc => "grpc",
    };
    println!(
        "{mode} {} clients={} {:.1}s: ok={} ({:.0}/s) shed={} failed={} p50={:.2}ms p90={:.2}ms p99={:.2}ms",
        a.op,
        a.clients,
        wall,
        all.ok.len(),
        all.ok.len() as f64 / wall,
        all.shed,
        all.failed,
        pct(0.5),
        pct(0.9),
        pct(0.99)
    );
}
