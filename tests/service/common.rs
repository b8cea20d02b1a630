//! A real server on 127.0.0.1:0 per test, real clients, and the library's
//! own answers to compare with.

use gaitplan::api::proto::pb;
use gaitplan::service::server::{Config, Server};
use prost::Message;
use prost_reflect::{DescriptorPool, DynamicMessage, SerializeOptions};
use serde_json::Value;
use std::io::BufRead;
use std::net::SocketAddr;
use std::process::{Child, Command, Stdio};
use std::time::Duration;
use tokio::sync::oneshot;
use tokio::task::JoinHandle;
use tonic::transport::Channel;

pub const PROTOBUF: &str = "application/x-protobuf";

/// The CHECKS.md case (a), with its series.
pub const CHECK_A: &str = include_str!("../data/check_a.json");

/// A plan of a few hundred grid points: with [`hold`] it keeps its slot
/// for as long as the test wants.
pub const PLAN: &str = r#"{"search": {"resolution": 0.01}}"#;

/// The test-only fault header (`src/service/faults.rs`).
pub const FAULT: &str = "x-gaitplan-fault";

/// The fault asking a call's work to wait at its `n`-th cancellation check
/// until released (see [`release`]), drained or abandoned: slow by
/// construction, whatever the machine's speed.
pub fn hold(n: u64) -> String {
    format!("hold={n}")
}

/// Waits until `n` calls are held at their hold point on the server at
/// `base` (`http://host:port`). Polls an event; the 60 s cap only catches
/// a hang.
pub async fn wait_held_at(client: &reqwest::Client, base: &str, n: usize) {
    for _ in 0..1200 {
        let r = client
            .get(format!("{base}/healthz"))
            .header(FAULT, "held")
            .send()
            .await
            .unwrap();
        if r.text().await.unwrap().parse::<usize>().unwrap() >= n {
            return;
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    panic!("{n} calls never held");
}

/// Releases every call held now on the server at `base`.
pub async fn release_at(client: &reqwest::Client, base: &str) {
    let r = client
        .get(format!("{base}/healthz"))
        .header(FAULT, "release")
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 204);
}

pub struct Running {
    pub http: SocketAddr,
    pub grpc: SocketAddr,
    stop: Option<oneshot::Sender<()>>,
    done: JoinHandle<std::io::Result<()>>,
}

pub async fn start(config: Config) -> Running {
    let server = Server::bind(config).await.expect("binds on loopback");
    let http = server.http_addr().unwrap();
    let grpc = server.grpc_addr().unwrap();
    let (stop, stopped) = oneshot::channel::<()>();
    let done = tokio::spawn(server.run(async {
        let _ = stopped.await;
    }));
    Running {
        http,
        grpc,
        stop: Some(stop),
        done,
    }
}

pub async fn start_default() -> Running {
    start(Config::ephemeral()).await
}

impl Running {
    pub fn url(&self, path: &str) -> String {
        format!("http://{}{path}", self.http)
    }

    pub async fn channel(&self) -> Channel {
        Channel::from_shared(format!("http://{}", self.grpc))
            .unwrap()
            .connect()
            .await
            .expect("gRPC connects")
    }

    pub async fn planner(&self) -> pb::planner_client::PlannerClient<Channel> {
        pb::planner_client::PlannerClient::new(self.channel().await)
    }

    /// Asks the server to shut down (as SIGTERM would).
    pub fn signal(&mut self) {
        if let Some(stop) = self.stop.take() {
            let _ = stop.send(());
        }
    }

    /// Signals shutdown and waits (at most 30 s) for `run` to return.
    pub async fn stop(mut self) -> std::io::Result<()> {
        self.signal();
        tokio::time::timeout(Duration::from_secs(30), self.done)
            .await
            .expect("the server stops")
            .expect("the server task does not panic")
    }

    /// The current value of one sample line of `/metrics` (0 when absent).
    pub async fn metric(&self, client: &reqwest::Client, series: &str) -> f64 {
        self.sample(client, series).await.unwrap_or(0.0)
    }

    /// Posts the evaluate of a feasible hip (a call of a few milliseconds).
    pub async fn post_evaluate(&self, client: &reqwest::Client) -> reqwest::Response {
        client
            .post(self.url("/v1/evaluate"))
            .body(r#"{"hip": {"x_sd": 0.12, "x_ed": 0.33}}"#)
            .send()
            .await
            .unwrap()
    }

    /// The value of one sample line of `/metrics`, if it is there.
    pub async fn sample(&self, client: &reqwest::Client, series: &str) -> Option<f64> {
        scrape(client, &self.url(""), series).await
    }

    /// Waits until `series` reaches `n`.
    pub async fn wait_metric(&self, client: &reqwest::Client, series: &str, n: f64) {
        wait_metric_at(client, &self.url(""), series, n).await
    }

    /// Posts `body` to `path` with the fault header `fault` (see [`hold`])
    /// in a task of its own: the test waits for the hold, then lets the
    /// call finish, or aborts the task to hang up.
    pub fn spawn_post(
        &self,
        path: &str,
        fault: &str,
        body: &'static str,
    ) -> JoinHandle<reqwest::Result<reqwest::Response>> {
        let request = http_client()
            .post(self.url(path))
            .header(FAULT, fault)
            .body(body)
            .send();
        tokio::spawn(request)
    }

    /// Waits until an evaluate is admitted: a slot is free (a planner that
    /// gave up records its cancellation a moment before it returns its
    /// slot).
    pub async fn wait_admitted(&self, client: &reqwest::Client) {
        for _ in 0..1200 {
            match self.post_evaluate(client).await.status().as_u16() {
                200 => return,
                429 => tokio::time::sleep(Duration::from_millis(50)).await,
                other => panic!("evaluate answered {other}"),
            }
        }
        panic!("the slot never freed");
    }

    /// Waits until `n` calls are held (see [`hold`]).
    pub async fn wait_held(&self, client: &reqwest::Client, n: usize) {
        wait_held_at(client, &self.url(""), n).await
    }

    /// Releases every call held now.
    pub async fn release(&self, client: &reqwest::Client) {
        release_at(client, &self.url("")).await
    }
}

/// The value of one sample line of the `/metrics` of the server at `base`
/// (`http://host:port`), if it is there.
pub async fn scrape(client: &reqwest::Client, base: &str, series: &str) -> Option<f64> {
    let text = client
        .get(format!("{base}/metrics"))
        .send()
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
    text.lines()
        .find_map(|l| l.strip_prefix(series)?.trim().parse().ok())
}

/// Waits (at most 30 s: a loaded machine is slow) until `series` of the
/// server at `base` reaches `n`.
pub async fn wait_metric_at(client: &reqwest::Client, base: &str, series: &str, n: f64) {
    for _ in 0..600 {
        if scrape(client, base, series).await.unwrap_or(0.0) >= n {
            return;
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    panic!("{series} never reached {n}");
}

pub fn http_client() -> reqwest::Client {
    reqwest::Client::builder()
        .timeout(Duration::from_secs(60))
        .build()
        .unwrap()
}

pub fn pool() -> DescriptorPool {
    DescriptorPool::decode(pb::FILE_DESCRIPTOR_SET).expect("descriptor set decodes")
}

/// A JSON request as protobuf bytes, converted by the descriptors alone
/// (proto3's JSON mapping), independently of the server's conversions.
pub fn json_to_protobuf(json: &str, message: &str) -> Vec<u8> {
    let desc = pool().get_message_by_name(message).expect("message exists");
    let mut de = serde_json::Deserializer::from_str(json);
    DynamicMessage::deserialize(desc, &mut de)
        .expect("JSON maps onto the message")
        .encode_to_vec()
}

pub fn to_typed<M: Message + Default>(json: &str, message: &str) -> M {
    M::decode(&json_to_protobuf(json, message)[..]).unwrap()
}

/// A protobuf answer as JSON with the proto field names, by the
/// descriptors alone.
pub fn protobuf_to_json(bytes: &[u8], message: &str) -> Value {
    let desc = pool().get_message_by_name(message).expect("message exists");
    let msg = DynamicMessage::decode(desc, bytes).expect("answer decodes");
    let options = SerializeOptions::new()
        .use_proto_field_name(true)
        .skip_default_fields(false)
        .stringify_64_bit_integers(false);
    let mut v = msg
        .serialize_with_options(serde_json::value::Serializer, &options)
        .unwrap();
    drop_empty_lateral(&mut v);
    v
}

/// Series keys of the lateral plane (docs/api.md "The lateral plane") and
/// of footstep walks (`hip_yaw`, `zmp_z`, the feet's `y` and `yaw`, the
/// walk's `footsteps`). The JSON answer leaves them out when empty, and proto3
/// cannot tell an empty repeated field from an absent one, so here an empty
/// one is absent too.
const LATERAL_ONLY: [&str; 15] = [
    "hip_yaw",
    "zmp_z",
    "y",
    "yaw",
    "footsteps",
    "zmp_y",
    "hip_y",
    "region",
    "left_hip_yaw",
    "left_hip_roll",
    "left_ankle_roll",
    "right_hip_yaw",
    "right_hip_roll",
    "right_ankle_roll",
    "y_knots",
];

fn drop_empty_lateral(v: &mut Value) {
    match v {
        Value::Object(m) => {
            m.retain(|k, v| {
                !(LATERAL_ONLY.contains(&k.as_str()) && v.as_array().is_some_and(Vec::is_empty))
            });
            m.values_mut().for_each(drop_empty_lateral);
        }
        Value::Array(a) => a.iter_mut().for_each(drop_empty_lateral),
        _ => {}
    }
}

/// The library's JSON as protobuf's JSON mapping shows it: no nulls (an
/// unset optional is absent) and map rows as `{"values": [{"value": m}]}`.
pub fn as_protobuf_json(v: &Value) -> Value {
    match v {
        Value::Object(m) => Value::Object(
            m.iter()
                .filter(|(_, v)| !v.is_null())
                .map(|(k, v)| {
                    let v = match (k.as_str(), v) {
                        ("margin", Value::Array(rows)) if rows.iter().all(Value::is_array) => {
                            Value::Array(rows.iter().map(map_row).collect())
                        }
                        _ => as_protobuf_json(v),
                    };
                    (k.clone(), v)
                })
                .collect(),
        ),
        Value::Array(a) => Value::Array(a.iter().map(as_protobuf_json).collect()),
        other => other.clone(),
    }
}

fn map_row(row: &Value) -> Value {
    let values = row
        .as_array()
        .unwrap()
        .iter()
        .map(|m| match m {
            Value::Null => serde_json::json!({}),
            m => serde_json::json!({ "value": m }),
        })
        .collect();
    serde_json::json!({ "values": Value::Array(values) })
}

/// Asserts equal JSON with every number equal to the bit.
pub fn assert_same(got: &Value, want: &Value, path: &str) {
    match (got, want) {
        (Value::Object(g), Value::Object(w)) => {
            let mut gk: Vec<_> = g.keys().collect();
            let mut wk: Vec<_> = w.keys().collect();
            gk.sort();
            wk.sort();
            assert_eq!(gk, wk, "keys at {path}");
            for (k, v) in w {
                assert_same(&g[k], v, &format!("{path}.{k}"));
            }
        }
        (Value::Array(g), Value::Array(w)) => {
            assert_eq!(g.len(), w.len(), "length at {path}");
            for (i, (g, w)) in g.iter().zip(w).enumerate() {
                assert_same(g, w, &format!("{path}[{i}]"));
            }
        }
        (Value::Number(g), Value::Number(w)) => match (g.as_u64(), w.as_u64()) {
            (Some(g), Some(w)) => assert_eq!(g, w, "at {path}"),
            _ => assert_eq!(
                g.as_f64().unwrap().to_bits(),
                w.as_f64().unwrap().to_bits(),
                "at {path}: {g} vs {w}"
            ),
        },
        _ => assert_eq!(got, want, "at {path}"),
    }
}

/// The library's own evaluate answer to `json`.
pub fn library_evaluate(json: &str) -> Value {
    serde_json::to_value(gaitplan::api::evaluate_json(json.as_bytes()).unwrap()).unwrap()
}

/// The library's evaluate answer as the CLI and server print it.
pub fn library_evaluate_bytes(json: &str) -> Vec<u8> {
    serde_json::to_vec(&gaitplan::api::evaluate_json(json.as_bytes()).unwrap()).unwrap()
}

pub fn library_plan_bytes(json: &str) -> Vec<u8> {
    serde_json::to_vec(&gaitplan::api::plan_json(json.as_bytes()).unwrap()).unwrap()
}

/// Byte equality that reports where, not both whole bodies.
pub fn assert_bytes(got: &[u8], want: &[u8], what: &str) {
    if got != want {
        let at = got.iter().zip(want).take_while(|(a, b)| a == b).count();
        let show = |b: &[u8]| {
            String::from_utf8_lossy(&b[at.saturating_sub(40)..(at + 40).min(b.len())]).into_owned()
        };
        panic!(
            "{what}: {} vs {} bytes, first difference at {at}: {:?} vs {:?}",
            got.len(),
            want.len(),
            show(got),
            show(want)
        );
    }
}

/// The library's own plan answer to `json`.
pub fn library_plan(json: &str) -> Value {
    serde_json::to_value(gaitplan::api::plan_json(json.as_bytes()).unwrap()).unwrap()
}

/// The library's error body for `json` sent to `evaluate`.
pub fn library_evaluate_error(json: &str) -> Value {
    let e = gaitplan::api::evaluate_json(json.as_bytes()).unwrap_err();
    serde_json::to_value(gaitplan::api::ErrorBody::from(&e)).unwrap()
}

pub fn library_plan_error(json: &str) -> Value {
    let e = gaitplan::api::plan_json(json.as_bytes()).unwrap_err();
    serde_json::to_value(gaitplan::api::ErrorBody::from(&e)).unwrap()
}

/// The `gaitplan-error-code` metadata of a gRPC status.
pub fn error_code(s: &tonic::Status) -> &str {
    s.metadata()
        .get("gaitplan-error-code")
        .and_then(|v| v.to_str().ok())
        .unwrap_or_default()
}

/// Status and JSON body of an HTTP answer.
pub async fn error_of(r: reqwest::Response) -> (u16, Value) {
    let status = r.status().as_u16();
    (
        status,
        serde_json::from_slice(&r.bytes().await.unwrap()).unwrap(),
    )
}

/// Kills the child if the test fails before it exits.
struct Reap(Child);

impl Drop for Reap {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// The built binary serving on ephemeral ports with JSON logs.
pub struct Binary {
    child: Reap,
    logs: std::sync::mpsc::Receiver<Value>,
    pub http: String,
    pub grpc: String,
}

impl Binary {
    pub fn start(extra: &[&str]) -> Binary {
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
                .args(extra)
                .env_remove("GAITPLAN_HTTP")
                .env_remove("GAITPLAN_GRPC")
                .stdin(Stdio::null())
                .stdout(Stdio::null())
                .stderr(Stdio::piped())
                .spawn()
                .expect("the binary starts"),
        );
        let (tx, logs) = std::sync::mpsc::channel::<Value>();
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
        let listening = logs
            .recv_timeout(Duration::from_secs(30))
            .expect("a first log line");
        assert_eq!(listening["fields"]["message"], "gaitplan listening");
        let addr = |name: &str| listening["fields"][name].as_str().unwrap().to_string();
        let (http, grpc) = (addr("http"), addr("grpc"));
        assert_ne!(http, "127.0.0.1:0", "the chosen port is logged");
        Binary {
            child,
            logs,
            http,
            grpc,
        }
    }

    /// Waits until `n` calls are held (see [`hold`]).
    pub async fn wait_held(&self, c: &reqwest::Client, n: usize) {
        wait_held_at(c, &format!("http://{}", self.http), n).await
    }

    pub fn sigterm(&self) {
        let kill = Command::new("kill")
            .args(["-TERM", &self.child.0.id().to_string()])
            .status()
            .unwrap();
        assert!(kill.success());
    }

    /// Waits (at most 30 s) for the process to exit; its status and every
    /// log line it wrote.
    pub async fn exit(mut self) -> (std::process::ExitStatus, Vec<Value>) {
        for _ in 0..300 {
            if let Some(status) = self.child.0.try_wait().unwrap() {
                // The reader ends at the pipe's end of file.
                return (status, self.logs.iter().collect());
            }
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
        panic!("the server does not exit");
    }
}

/// `gaitplan evaluate` on `body`, its answer parsed.
pub fn cli_evaluate(body: &str) -> Value {
    cli_answer("evaluate", body)
}

/// `gaitplan <op>` on `body`, its answer parsed.
pub fn cli_answer(op: &str, body: &str) -> Value {
    use std::io::Write;
    let mut child = Command::new(env!("CARGO_BIN_EXE_gaitplan"))
        .args([op, "--input", "-"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(body.as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success(), "{body}");
    serde_json::from_slice(&out.stdout).unwrap()
}

/// The `evaluate` of `body` over HTTP JSON (the library's bytes), HTTP
/// protobuf and gRPC (both `want_pb`, the library's answer as protobuf JSON).
pub async fn assert_evaluate_on_the_network(
    s: &Running,
    planner: &mut pb::planner_client::PlannerClient<Channel>,
    body: &str,
    want_pb: &Value,
) {
    let c = http_client();
    let r = c
        .post(s.url("/v1/evaluate"))
        .header("content-type", "application/json")
        .body(body.to_string())
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200, "{body}");
    assert_bytes(
        &r.bytes().await.unwrap(),
        &library_evaluate_bytes(body),
        &format!("HTTP JSON {body}"),
    );

    let r = c
        .post(s.url("/v1/evaluate"))
        .header("content-type", PROTOBUF)
        .header("accept", PROTOBUF)
        .body(json_to_protobuf(body, "gaitplan.v1.EvaluateRequest"))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200, "{body}");
    assert_same(
        &protobuf_to_json(&r.bytes().await.unwrap(), "gaitplan.v1.EvaluateResponse"),
        want_pb,
        &format!("HTTP protobuf {body}"),
    );

    let got = planner
        .evaluate(to_typed::<pb::EvaluateRequest>(
            body,
            "gaitplan.v1.EvaluateRequest",
        ))
        .await
        .unwrap()
        .into_inner();
    assert_same(
        &protobuf_to_json(&got.encode_to_vec(), "gaitplan.v1.EvaluateResponse"),
        want_pb,
        &format!("gRPC {body}"),
    );
}
