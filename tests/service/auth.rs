//! Bearer-token authentication over HTTP and gRPC: a missing or wrong
//! token is refused 401 / UNAUTHENTICATED before the planner sees the call
//! (its evaluations counter does not move), the probes stay open, and a
//! server exposed beyond loopback without tokens says so in its log.

use crate::common::*;
use gaitplan::api::proto::pb;
use gaitplan::service::server::Config;
use serde_json::Value;
use std::io::{BufRead, Read, Write};
use std::process::{Command, Stdio};
use std::time::Duration;
use tonic::Code;

const TOKEN: &str = "tok-3f9a1c0e2b";
const EVALUATE: &str = r#"{"hip": {"x_sd": 0.12, "x_ed": 0.33}}"#;

fn with_tokens(tokens: &str) -> Config {
    let mut config = Config::ephemeral();
    config.auth_tokens = Some(tokens.into());
    config
}

/// All the planner's evaluations so far, over every op.
async fn evaluations(s: &Running, c: &reqwest::Client) -> f64 {
    let mut n = 0.0;
    for op in ["evaluate", "plan", "optimise"] {
        let series = format!(r#"gaitplan_planner_evaluations_total{{op="{op}"}}"#);
        n += s.metric(c, &series).await;
    }
    n
}

fn grpc_request<T>(msg: T, authorization: Option<&str>) -> tonic::Request<T> {
    let mut r = tonic::Request::new(msg);
    if let Some(a) = authorization {
        r.metadata_mut().insert("authorization", a.parse().unwrap());
    }
    r
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn http_calls_need_a_valid_token() {
    let s = start(with_tokens(&format!("other-token,{TOKEN}"))).await;
    let c = http_client();
    let before = evaluations(&s, &c).await;
    let refused = [
        None,
        Some("Bearer wrong".to_string()),
        Some(format!("Bearer {TOKEN}x")),
        Some(format!("Basic {TOKEN}")),
        Some(TOKEN.to_string()),
        Some("Bearer ".to_string()),
    ];
    for (path, body) in [
        ("/v1/evaluate", EVALUATE.to_string()),
        (
            "/v1/plan",
            r#"{"search": {"resolution": 0.02}}"#.to_string(),
        ),
        (
            "/v1/optimise",
            r#"{"optimise": {"iterations": 1}}"#.to_string(),
        ),
        ("/v1/batch", format!("{EVALUATE}\n{EVALUATE}\n")),
    ] {
        for auth in &refused {
            let mut r = c.post(s.url(path)).body(body.clone());
            if let Some(a) = auth {
                r = r.header("authorization", a);
            }
            let r = r.send().await.unwrap();
            assert_eq!(r.headers()["www-authenticate"], "Bearer");
            let (status, e) = error_of(r).await;
            assert_eq!(status, 401, "{path} with {auth:?}: {e}");
            assert_eq!(e["error"]["code"], "unauthorized", "{e}");
            assert!(e["error"]["message"].as_str().unwrap().contains("Bearer"));
        }
    }
    assert_eq!(
        evaluations(&s, &c).await,
        before,
        "refused calls never reach the planner"
    );
    // An unknown route under /v1 is refused too: nothing about the API
    // leaks without a token.
    let r = c.get(s.url("/v1/nothing")).send().await.unwrap();
    assert_eq!(r.status(), 401);

    for auth in [format!("Bearer {TOKEN}"), "bearer other-token".to_string()] {
        let r = c
            .post(s.url("/v1/evaluate"))
            .header("authorization", auth)
            .body(EVALUATE)
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 200);
        assert_bytes(
            &r.bytes().await.unwrap(),
            &library_evaluate_bytes(EVALUATE),
            "an authenticated evaluate",
        );
    }
    assert!(evaluations(&s, &c).await > before);

    for path in ["/healthz", "/readyz", "/metrics", "/openapi.json"] {
        let r = c.get(s.url(path)).send().await.unwrap();
        assert_eq!(r.status(), 200, "{path} stays open");
    }
    s.stop().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn grpc_calls_need_a_valid_token() {
    use tonic_health::pb::{health_client::HealthClient, HealthCheckRequest};
    let s = start(with_tokens(TOKEN)).await;
    let c = http_client();
    let before = evaluations(&s, &c).await;
    let mut planner = s.planner().await;
    let request: pb::EvaluateRequest = to_typed(EVALUATE, "gaitplan.v1.EvaluateRequest");
    for auth in [None, Some("Bearer nope"), Some(TOKEN), Some("Basic x")] {
        let status = planner
            .evaluate(grpc_request(request.clone(), auth))
            .await
            .unwrap_err();
        assert_eq!(status.code(), Code::Unauthenticated, "{auth:?}");
        assert_eq!(error_code(&status), "unauthorized");
        let status = planner
            .plan(grpc_request(pb::PlanRequest::default(), auth))
            .await
            .unwrap_err();
        assert_eq!(status.code(), Code::Unauthenticated, "{auth:?}");
        let stream = tokio_stream::iter(vec![request.clone(), request.clone()]);
        let status = planner
            .evaluate_batch(grpc_request(stream, auth))
            .await
            .unwrap_err();
        assert_eq!(status.code(), Code::Unauthenticated, "{auth:?}");
    }
    assert_eq!(
        evaluations(&s, &c).await,
        before,
        "refused calls never reach the planner"
    );
    let bearer = format!("Bearer {TOKEN}");
    let ok = planner
        .evaluate(grpc_request(request.clone(), Some(&bearer)))
        .await
        .expect("an authenticated call is answered")
        .into_inner();
    assert_same(
        &as_protobuf_json(&library_evaluate(EVALUATE)),
        &protobuf_to_json(
            &prost::Message::encode_to_vec(&ok),
            "gaitplan.v1.EvaluateResponse",
        ),
        "report",
    );
    assert!(evaluations(&s, &c).await > before);
    let refused = s
        .metric(
            &c,
            r#"gaitplan_requests_total{endpoint="/gaitplan.v1.Planner/Evaluate",status="UNAUTHENTICATED",transport="grpc"}"#,
        )
        .await;
    assert_eq!(refused, 4.0, "refusals are counted");

    // Health stays open.
    let health = HealthClient::new(s.channel().await)
        .check(HealthCheckRequest {
            service: String::new(),
        })
        .await;
    assert!(health.is_ok(), "{health:?}");
    drop(planner);
    s.stop().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn tokens_from_a_file_and_protected_metrics() {
    let dir = std::env::temp_dir().join(format!("gaitplan-auth-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("tokens");
    std::fs::write(&file, format!("# the robots team\n{TOKEN}\n\nsecond\n")).unwrap();
    let mut config = Config::ephemeral();
    config.auth_tokens_file = Some(file.clone());
    config.auth_metrics = true;
    let s = start(config).await;
    let c = http_client();
    for (token, want) in [(None, 401), (Some("second"), 200), (Some(TOKEN), 200)] {
        for path in ["/metrics", "/v1/evaluate"] {
            let mut r = if path == "/metrics" {
                c.get(s.url(path))
            } else {
                c.post(s.url(path)).body(EVALUATE)
            };
            if let Some(t) = token {
                r = r.bearer_auth(t);
            }
            assert_eq!(r.send().await.unwrap().status(), want, "{path} {token:?}");
        }
    }
    for path in ["/healthz", "/readyz"] {
        assert_eq!(c.get(s.url(path)).send().await.unwrap().status(), 200);
    }
    s.stop().await.unwrap();

    // A file without tokens refuses to start rather than run open.
    std::fs::write(&file, "# nobody yet\n").unwrap();
    let mut config = Config::ephemeral();
    config.auth_tokens_file = Some(file);
    let e = gaitplan::service::server::Server::bind(config)
        .await
        .err()
        .unwrap();
    assert!(e.to_string().contains("holds no token"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The first `n` JSON log lines of `gaitplan serve` with `args` and `env`.
fn first_logs(args: &[&str], env: &[(&str, &str)], until: &str) -> Vec<Value> {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_gaitplan"));
    cmd.arg("serve")
        .args(args)
        .arg("--json-logs")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    for (name, _) in std::env::vars() {
        if name.starts_with("GAITPLAN_") {
            cmd.env_remove(name);
        }
    }
    for (k, v) in env {
        cmd.env(k, v);
    }
    let mut child = cmd.spawn().expect("the binary starts");
    let stderr = child.stderr.take().unwrap();
    let (tx, rx) = std::sync::mpsc::channel::<Value>();
    std::thread::spawn(move || {
        for line in std::io::BufReader::new(stderr)
            .lines()
            .map_while(Result::ok)
        {
            if tx.send(serde_json::from_str(&line).unwrap()).is_err() {
                break;
            }
        }
    });
    let mut logs = Vec::new();
    while let Ok(v) = rx.recv_timeout(Duration::from_secs(30)) {
        let done = v["fields"]["message"] == until;
        logs.push(v);
        if done {
            break;
        }
    }
    // The warnings are written while binding, before the server serves:
    // once it has answered a request, they are all in the pipe.
    if let Some(http) = logs.last().and_then(|l| l["fields"]["http"].as_str()) {
        let port = http.rsplit(':').next().unwrap();
        let mut tcp = std::net::TcpStream::connect(format!("127.0.0.1:{port}")).unwrap();
        tcp.write_all(b"GET /healthz HTTP/1.0\r\n\r\n").unwrap();
        let mut answer = String::new();
        tcp.read_to_string(&mut answer).unwrap();
        assert!(
            answer.starts_with("HTTP/1.") && answer.contains(" 200 "),
            "{answer}"
        );
    }
    let _ = child.kill();
    let _ = child.wait();
    // The reader ends at the pipe's end of file.
    logs.extend(rx.iter());
    logs
}

fn warned(logs: &[Value]) -> bool {
    logs.iter().any(|l| {
        l["level"] == "WARN"
            && l["fields"]["message"]
                .as_str()
                .is_some_and(|m| m.contains("WITHOUT authentication"))
    })
}

#[test]
fn binding_beyond_loopback_without_tokens_warns() {
    let exposed = ["--http", "0.0.0.0:0", "--grpc", "127.0.0.1:0"];
    let logs = first_logs(&exposed, &[], "gaitplan listening");
    assert!(warned(&logs), "{logs:?}");
    let logs = first_logs(
        &exposed,
        &[("GAITPLAN_AUTH_TOKENS", TOKEN)],
        "gaitplan listening",
    );
    assert!(!warned(&logs), "{logs:?}");
    let listening = logs
        .iter()
        .find(|l| l["fields"]["message"] == "gaitplan listening")
        .unwrap();
    assert_eq!(listening["fields"]["auth_tokens"], 1);
    let logs = first_logs(
        &["--http", "127.0.0.1:0", "--grpc", "127.0.0.1:0"],
        &[],
        "gaitplan listening",
    );
    assert!(!warned(&logs), "loopback alone does not warn: {logs:?}");
}
