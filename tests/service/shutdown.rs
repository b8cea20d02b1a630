//! Graceful shutdown: in-flight requests finish, draining answers 503 /
//! UNAVAILABLE, and the built binary exits 0 on SIGTERM, also in the middle
//! of a storm of HTTP and gRPC calls.

use crate::common::*;
use gaitplan::api::proto::pb;
use gaitplan::service::server::Config;
use serde_json::Value;
use std::error::Error as _;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use tonic::transport::Channel;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_in_flight_request_finishes_during_shutdown() {
    let mut s = start_default().await;
    let c = http_client();
    // Held in its slot until the drain begins: in flight by construction.
    let held = s.spawn_post("/v1/plan", &hold(1), PLAN);
    s.wait_held(&c, 1).await;
    let addr = s.http;
    s.signal();
    let r = held.await.unwrap().expect("the held plan is answered");
    assert_eq!(r.status(), 200);
    assert_bytes(
        &r.bytes().await.unwrap(),
        &library_plan_bytes(PLAN),
        "the plan",
    );
    s.stop().await.expect("a clean stop");
    assert!(
        tokio::net::TcpStream::connect(addr).await.is_err(),
        "the listener is closed"
    );
}

/// A call still running when the drain's time is up is answered 503 /
/// UNAVAILABLE (with `Retry-After`), over both transports, never cut off
/// unanswered; the server then stops cleanly. The calls stall until the
/// server gives up on them (`stall=1`: a drain does not release them).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn calls_past_the_drain_timeout_are_answered_503() {
    let mut config = Config::ephemeral();
    config.drain_timeout = Duration::from_millis(200);
    let mut s = start(config).await;
    let c = http_client();
    let http = s.spawn_post("/v1/plan", "stall=1", PLAN);
    let mut planner = s.planner().await;
    let mut request =
        tonic::Request::new(to_typed::<pb::PlanRequest>(PLAN, "gaitplan.v1.PlanRequest"));
    request
        .metadata_mut()
        .insert(FAULT, "stall=1".parse().unwrap());
    let grpc = tokio::spawn(async move { planner.plan(request).await });
    s.wait_held(&c, 2).await;
    s.signal();

    let r = http
        .await
        .unwrap()
        .expect("an answer, not a closed connection");
    assert_eq!(r.headers()["retry-after"], "1");
    let (status, e) = error_of(r).await;
    assert_eq!(
        (status, e["error"]["code"].as_str()),
        (503, Some("unavailable")),
        "{e}"
    );
    let status = grpc.await.unwrap().unwrap_err();
    assert_eq!(status.code(), tonic::Code::Unavailable, "{status:?}");
    assert_eq!(error_code(&status), "unavailable");
    s.stop().await.expect("a clean stop");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_draining_server_answers_unavailable() {
    use tonic_health::pb::{
        health_check_response::ServingStatus, health_client::HealthClient, HealthCheckRequest,
    };
    let mut config = Config::ephemeral();
    config.shutdown_delay = Duration::from_millis(1500);
    let mut s = start(config).await;
    let c = http_client();
    let mut planner = s.planner().await;
    let mut health = HealthClient::new(s.channel().await);
    s.signal();
    let mut draining = false;
    for _ in 0..100 {
        if c.get(s.url("/readyz")).send().await.unwrap().status() == 503 {
            draining = true;
            break;
        }
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    assert!(draining, "/readyz turns 503");
    let r = s.post_evaluate(&c).await;
    assert_eq!(r.status(), 503);
    let e: Value = serde_json::from_slice(&r.bytes().await.unwrap()).unwrap();
    assert_eq!(e["error"]["code"], "unavailable");
    let status = planner
        .evaluate(pb::EvaluateRequest::default())
        .await
        .unwrap_err();
    assert_eq!(status.code(), tonic::Code::Unavailable);
    assert_eq!(error_code(&status), "unavailable");
    let r = health
        .check(HealthCheckRequest {
            service: String::new(),
        })
        .await
        .unwrap()
        .into_inner();
    assert_eq!(r.status(), ServingStatus::NotServing);
    drop((planner, health));
    s.stop().await.expect("a clean stop");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_binary_drains_and_exits_0_on_sigterm() {
    let server = Binary::start(&[]);
    let http = server.http.clone();
    let c = http_client();
    let url = format!("http://{http}/v1/plan");
    let held = tokio::spawn(
        c.post(url)
            .header("x-request-id", "sigterm-test")
            .header(FAULT, hold(1))
            .body(PLAN)
            .send(),
    );
    server.wait_held(&c, 1).await;
    server.sigterm();
    let r = held.await.unwrap().expect("the in-flight plan is answered");
    assert_eq!(r.status(), 200);
    assert_eq!(r.headers()["x-request-id"], "sigterm-test");

    let (exit, logs) = server.exit().await;
    assert!(exit.success());
    let finished = logs
        .iter()
        .find(|l| l["span"]["id"] == "sigterm-test" && l["fields"]["status"] == 200)
        .unwrap_or_else(|| panic!("the request's log line carries its id: {logs:?}"));
    assert_eq!(finished["span"]["path"], "/v1/plan");
    assert!(logs
        .iter()
        .any(|l| l["fields"]["message"] == "drained; stopped"));
}

/// How one call of the storm ended.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Ended {
    /// 200 / OK with the library's own answer.
    Served,
    /// 429 / RESOURCE_EXHAUSTED.
    Shed,
    /// 503 / UNAVAILABLE from a draining server.
    Draining,
    /// No answer: the connection was refused or closed.
    Refused,
}

#[derive(Debug)]
struct Call {
    sent: Instant,
    took: Duration,
    ended: Ended,
    http: bool,
}

/// HTTP evaluate calls, with and without series, in a closed loop until
/// the server is gone.
async fn http_storm(c: reqwest::Client, http: String, calls: Arc<Mutex<Vec<Call>>>) {
    let bodies = [EVALUATE, EVALUATE_SERIES].map(|b| (b, library_evaluate_bytes(b)));
    let path = "/v1/evaluate";
    for (body, want) in bodies.iter().cycle() {
        let sent = Instant::now();
        let ended = match c
            .post(format!("http://{http}{path}"))
            .header("content-type", "application/json")
            .body(*body)
            .send()
            .await
        {
            Err(_) => Ended::Refused,
            Ok(r) => {
                let status = r.status().as_u16();
                match r.bytes().await {
                    Err(_) => Ended::Refused,
                    Ok(bytes) => match status {
                        200 => {
                            assert_bytes(&bytes, want, path);
                            Ended::Served
                        }
                        429 => Ended::Shed,
                        503 => Ended::Draining,
                        other => panic!("{path}: {other} {}", String::from_utf8_lossy(&bytes)),
                    },
                }
            }
        };
        calls.lock().unwrap().push(Call {
            sent,
            took: sent.elapsed(),
            ended,
            http: true,
        });
        if ended == Ended::Refused {
            return;
        }
    }
}

/// gRPC Evaluate calls in a closed loop until the server is gone.
async fn grpc_storm(grpc: String, calls: Arc<Mutex<Vec<Call>>>) {
    let request: pb::EvaluateRequest = to_typed(EVALUATE, "gaitplan.v1.EvaluateRequest");
    let want =
        pb::EvaluateResponse::from(&gaitplan::api::evaluate_json(EVALUATE.as_bytes()).unwrap());
    let channel = Channel::from_shared(format!("http://{grpc}"))
        .unwrap()
        .connect()
        .await
        .expect("gRPC connects");
    let mut planner = pb::planner_client::PlannerClient::new(channel);
    loop {
        let sent = Instant::now();
        let ended = match planner.evaluate(request.clone()).await {
            Ok(r) => {
                assert_eq!(r.into_inner(), want);
                Ended::Served
            }
            Err(s) if s.code() == tonic::Code::ResourceExhausted => Ended::Shed,
            Err(s) if error_code(&s) == "unavailable" => Ended::Draining,
            // The connection closed under the call (after the signal).
            Err(s) if s.code() == tonic::Code::Unavailable || s.source().is_some() => {
                Ended::Refused
            }
            Err(s) => panic!("gRPC: {s:?}"),
        };
        calls.lock().unwrap().push(Call {
            sent,
            took: sent.elapsed(),
            ended,
            http: false,
        });
        if ended == Ended::Refused {
            return;
        }
    }
}

const EVALUATE: &str = r#"{"hip": {"x_sd": 0.12, "x_ed": 0.33}}"#;
const EVALUATE_SERIES: &str =
    r#"{"hip": {"x_sd": 0.15, "x_ed": 0.31}, "output": {"series": true}}"#;

/// SIGTERM while 24 HTTP and 8 gRPC clients hammer a server with 3 free
/// slots (evaluate calls) and one held plan takes a fourth: the held plan
/// is answered once the drain releases it, every call is answered
/// correctly, shed, answered 503 / UNAVAILABLE or finds the port closed,
/// nothing hangs, every answer the server logged reached its client, and
/// the process exits 0.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sigterm_during_a_storm_drains_and_exits_0() {
    let server = Binary::start(&["--concurrency", "4", "--request-deadline", "20s"]);
    let c = reqwest::Client::builder()
        .timeout(Duration::from_secs(30))
        .build()
        .unwrap();
    // The long plan is held in its slot until the drain begins.
    let slow = tokio::spawn(
        c.post(format!("http://{}/v1/plan", server.http))
            .header("content-type", "application/json")
            .header(FAULT, hold(1))
            .body(PLAN)
            .send(),
    );
    server.wait_held(&c, 1).await;

    let calls = Arc::new(Mutex::new(Vec::new()));
    let mut clients = Vec::new();
    for _ in 0..24 {
        clients.push(tokio::spawn(http_storm(
            c.clone(),
            server.http.clone(),
            calls.clone(),
        )));
    }
    for _ in 0..8 {
        clients.push(tokio::spawn(grpc_storm(server.grpc.clone(), calls.clone())));
    }
    let storm = Instant::now();
    // The storm has been both served and shed before the signal.
    let seen = |e: Ended| calls.lock().unwrap().iter().any(|c| c.ended == e);
    for _ in 0..1200 {
        if seen(Ended::Served) && seen(Ended::Shed) {
            break;
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    assert!(!slow.is_finished(), "the long plan is still in flight");
    let term = Instant::now();
    server.sigterm();

    let r = slow.await.unwrap().expect("the in-flight plan is answered");
    assert_eq!(r.status(), 200);
    assert_bytes(
        &r.bytes().await.unwrap(),
        &library_plan_bytes(PLAN),
        "the long plan",
    );
    for client in clients {
        tokio::time::timeout(Duration::from_secs(40), client)
            .await
            .expect("every storm client ends once the server is gone")
            .unwrap();
    }
    let (exit, logs) = server.exit().await;
    assert!(exit.success(), "exit status {exit:?}");
    let stopped = term.elapsed();
    assert!(logs
        .iter()
        .any(|l| l["fields"]["message"] == "drained; stopped"));

    let calls = std::mem::take(&mut *calls.lock().unwrap());
    // Calls sent before the signal are served or shed, or (read by the
    // server only once it drains) answered 503 / UNAVAILABLE; one still in
    // the network when the server closes its idle connection finds it
    // closed (HTTP/1.1's keep-alive race), and the count below shows that
    // no call the server answered was lost.
    for call in &calls {
        assert!(call.took < Duration::from_secs(21), "hung: {call:?}");
    }
    // Everything the server says it answered over HTTP reached a client.
    let logged = logs
        .iter()
        .filter(|l| {
            l["span"]["path"]
                .as_str()
                .is_some_and(|p| p.starts_with("/v1/"))
                && l["fields"]["status"].is_u64()
        })
        .count();
    let answered = 1 + calls
        .iter()
        .filter(|c| c.http && c.ended != Ended::Refused)
        .count();
    assert_eq!(logged, answered, "HTTP answers logged vs received");

    let count = |e: Ended| calls.iter().filter(|c| c.ended == e).count();
    let before: Vec<_> = calls.iter().filter(|c| c.sent < term).collect();
    let mut admitted: Vec<_> = before
        .iter()
        .filter(|c| c.ended == Ended::Served)
        .map(|c| c.took)
        .collect();
    admitted.sort();
    let p99 = admitted[(admitted.len() * 99 / 100).min(admitted.len() - 1)];
    eprintln!(
        "storm: {} calls ({} before SIGTERM over {:?}): {} served ({:.0}/s before SIGTERM, \
         p99 {:?}), {} shed, {} draining 503/UNAVAILABLE, {} refused after close; \
         exit 0 {:?} after SIGTERM",
        calls.len(),
        before.len(),
        term - storm,
        count(Ended::Served),
        admitted.len() as f64 / (term - storm).as_secs_f64(),
        p99,
        count(Ended::Shed),
        count(Ended::Draining),
        count(Ended::Refused),
        stopped,
    );
    assert!(count(Ended::Served) > 0 && count(Ended::Shed) > 0);
}
