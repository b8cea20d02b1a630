//! Graceful shutdown: in-flight requests finish, draining answers 503 /
//! UNAVAILABLE, and the built binary exits 0 on SIGTERM.

use crate::common::*;
use gaitplan::api::proto::pb;
use gaitplan::server::Config;
use serde_json::Value;
use std::io::BufRead;
use std::process::{Child, Command, Stdio};
use std::time::Duration;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_in_flight_request_finishes_during_shutdown() {
    let mut s = start_default().await;
    let c = http_client();
    let slow = tokio::spawn(c.post(s.url("/v1/plan")).body(slow_plan()).send());
    s.wait_in_flight(&c, 2.0).await;
    let addr = s.http;
    s.signal();
    let r = slow.await.unwrap().expect("the slow plan is answered");
    assert_eq!(r.status(), 200);
    let plan: Value = serde_json::from_slice(&r.bytes().await.unwrap()).unwrap();
    assert!(plan["search"]["evaluated"].as_u64().unwrap() > 1000);
    s.stop().await.expect("a clean stop");
    assert!(
        tokio::net::TcpStream::connect(addr).await.is_err(),
        "the listener is closed"
    );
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
    let r = c
        .post(s.url("/v1/evaluate"))
        .body(r#"{"hip": {"x_sd": 0.12, "x_ed": 0.33}}"#)
        .send()
        .await
        .unwrap();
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

/// Kills the child if the test fails before it exits.
struct Reap(Child);

impl Drop for Reap {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_binary_drains_and_exits_0_on_sigterm() {
    let mut child = Reap(
        Command::new(env!("CARGO_BIN_EXE_gaitplan"))
            .args([
                "serve",
                "--http",
                "127.0.0.1:0",
                "--grpc",
                "127.0.0.1:0",
                "--json-logs",
            ])
            .env_remove("GAITPLAN_HTTP")
            .env_remove("GAITPLAN_GRPC")
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("the binary starts"),
    );
    let (tx, rx) = std::sync::mpsc::channel::<Value>();
    let stderr = child.0.stderr.take().unwrap();
    std::thread::spawn(move || {
        for line in std::io::BufReader::new(stderr)
            .lines()
            .map_while(Result::ok)
        {
            let v: Value = serde_json::from_str(&line).expect("every log line is JSON");
            if tx.send(v).is_err() {
                break;
            }
        }
    });
    let listening = rx
        .recv_timeout(Duration::from_secs(30))
        .expect("a first log line");
    assert_eq!(listening["fields"]["message"], "gaitplan listening");
    let http = listening["fields"]["http"].as_str().unwrap().to_string();
    assert_ne!(http, "127.0.0.1:0", "the chosen port is logged");

    let c = http_client();
    let url = format!("http://{http}/v1/plan");
    let slow = tokio::spawn(
        c.post(url)
            .header("x-request-id", "sigterm-test")
            .body(slow_plan())
            .send(),
    );
    for _ in 0..200 {
        let text = c
            .get(format!("http://{http}/metrics"))
            .send()
            .await
            .unwrap()
            .text()
            .await
            .unwrap();
        if text.contains(r#"gaitplan_requests_in_flight{transport="http"} 2"#) {
            break;
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    let kill = Command::new("kill")
        .args(["-TERM", &child.0.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let r = slow.await.unwrap().expect("the in-flight plan is answered");
    assert_eq!(r.status(), 200);
    assert_eq!(r.headers()["x-request-id"], "sigterm-test");

    let mut exit = None;
    for _ in 0..300 {
        if let Some(status) = child.0.try_wait().unwrap() {
            exit = Some(status);
            break;
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    assert!(exit.expect("the server exits").success());
    let logs: Vec<Value> = rx.try_iter().collect();
    let finished = logs
        .iter()
        .find(|l| l["span"]["id"] == "sigterm-test" && l["fields"]["status"] == 200)
        .unwrap_or_else(|| panic!("the request's log line carries its id: {logs:?}"));
    assert_eq!(finished["span"]["path"], "/v1/plan");
    assert!(logs
        .iter()
        .any(|l| l["fields"]["message"] == "drained; stopped"));
}
