//! Hostile input and overload: valid-JSON-but-hostile requests each get
//! their 4xx quickly with the process's memory bounded, and a storm of far
//! more concurrent calls than slots gets only correct answers or 429s.

use crate::common::*;
use gaitplan::service::server::Config;
use std::num::NonZeroUsize;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};
use tokio::io::{AsyncReadExt, AsyncWriteExt};

/// This process's resident set [KiB] (the server runs in-process).
fn rss_kib() -> u64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .unwrap_or(0)
}

/// Samples the resident set every 5 ms until dropped; the peak [KiB].
struct Sampler {
    stop: Arc<AtomicBool>,
    peak: Arc<AtomicU64>,
}

impl Sampler {
    fn start() -> Sampler {
        let stop = Arc::new(AtomicBool::new(false));
        let peak = Arc::new(AtomicU64::new(rss_kib()));
        let (s, p) = (stop.clone(), peak.clone());
        std::thread::spawn(move || {
            while !s.load(Ordering::Relaxed) {
                p.fetch_max(rss_kib(), Ordering::Relaxed);
                std::thread::sleep(Duration::from_millis(5));
            }
        });
        Sampler { stop, peak }
    }

    fn peak(&self) -> u64 {
        self.peak
            .fetch_max(rss_kib(), Ordering::Relaxed)
            .max(rss_kib())
    }
}

impl Drop for Sampler {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
    }
}

/// Sends a body of `len` bytes of `{"a":[0,0,0,…` over a raw connection,
/// without ever holding it in memory; the status line of the answer.
async fn stream_body(addr: std::net::SocketAddr, len: usize) -> String {
    let mut conn = tokio::net::TcpStream::connect(addr).await.unwrap();
    let head = format!(
        "POST /v1/evaluate HTTP/1.1\r\nhost: x\r\ncontent-type: application/json\r\n\
         content-length: {len}\r\nconnection: close\r\n\r\n"
    );
    conn.write_all(head.as_bytes()).await.unwrap();
    let (mut rd, mut wr) = conn.into_split();
    let writer = tokio::spawn(async move {
        let chunk = b"0,".repeat(32 * 1024);
        let _ = wr.write_all(b"{\"a\":[").await;
        let mut sent = 6;
        while sent < len {
            let n = chunk.len().min(len - sent);
            if wr.write_all(&chunk[..n]).await.is_err() {
                break; // the server answered and closed: the point
            }
            sent += n;
        }
    });
    let mut answer = vec![0u8; 1024];
    let n = rd.read(&mut answer).await.unwrap_or(0);
    writer.abort();
    String::from_utf8_lossy(&answer[..n])
        .lines()
        .next()
        .unwrap_or("")
        .to_string()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn hostile_requests_get_a_quick_4xx_in_bounded_memory() {
    let s = start_default().await;
    let c = http_client();
    let sampler = Sampler::start();
    let baseline = rss_kib();
    let million: String = format!("[{}0]", "0,".repeat(999_999));
    let deep = format!("{}{}", "[".repeat(100_000), "]".repeat(100_000));
    let hip = r#""hip": {"x_sd": 0.12, "x_ed": 0.33}"#;
    let cases: Vec<(&str, String, u16, &str)> = vec![
        (
            "10^6-element array",
            format!(r#"{{"hip": {{"x_sd": {million}}}}}"#),
            413,
            "too_large",
        ),
        (
            "deep nesting",
            format!(r#"{{"hip": {deep}}}"#),
            400,
            "invalid_json",
        ),
        (
            "deep nesting, small",
            format!(r#"{{"hip": {}{}}}"#, "[".repeat(10_000), "]".repeat(10_000)),
            400,
            "invalid_json",
        ),
        (
            "huge number",
            r#"{"hip": {"x_sd": 1e999999, "x_ed": 0.33}}"#.into(),
            400,
            "invalid_json",
        ),
        (
            "long number",
            format!(
                r#"{{"hip": {{"x_sd": 1{}, "x_ed": 0.33}}}}"#,
                "0".repeat(500_000)
            ),
            400,
            "invalid_json",
        ),
        (
            "dt 1e-12",
            format!(r#"{{"sampling": {{"dt": 1e-12}}, {hip}}}"#),
            422,
            "invalid_field",
        ),
        (
            "steps 10^9",
            format!(r#"{{"steps": 1000000000, {hip}}}"#),
            422,
            "invalid_field",
        ),
        (
            "steps 2^63",
            format!(r#"{{"steps": 9223372036854775808, {hip}}}"#),
            422,
            "invalid_field",
        ),
        (
            "plan resolution 1e-9",
            r#"{"search": {"resolution": 1e-9}}"#.into(),
            422,
            "invalid_field",
        ),
    ];
    for (what, body, status, code) in &cases {
        let path = if what.starts_with("plan") {
            "/v1/plan"
        } else {
            "/v1/evaluate"
        };
        let t = Instant::now();
        let r = c
            .post(s.url(path))
            .body(body.clone())
            .send()
            .await
            .unwrap_or_else(|e| panic!("{what}: {e:?}"));
        if r.status() == 413 {
            // Its body unread, the connection closes: the client is told.
            assert_eq!(r.headers()["connection"], "close", "{what}");
        }
        let (got, e) = error_of(r).await;
        let took = t.elapsed();
        println!("{what}: {got} {} in {took:?}", e["error"]["code"]);
        assert_eq!(
            (got, e["error"]["code"].as_str()),
            (*status, Some(*code)),
            "{what}: {e}"
        );
    }
    let t = Instant::now();
    let line = stream_body(s.http, 100 * 1000 * 1000).await;
    println!("100 MB body: {line} in {:?}", t.elapsed());
    assert!(line.starts_with("HTTP/1.1 413"), "{line:?}");
    let peak = sampler.peak();
    let grew = peak.saturating_sub(baseline);
    println!("resident set: baseline {baseline} KiB, peak {peak} KiB (+{grew} KiB)");
    assert!(grew < 64 * 1024, "memory grew by {grew} KiB");
    let r = c
        .post(s.url("/v1/evaluate"))
        .body(format!("{{{hip}}}"))
        .send()
        .await;
    assert_eq!(r.unwrap().status(), 200, "still serving");
    s.stop().await.unwrap();
}

/// 300 plans at once against a server whose two slots are held: every one
/// is shed 429 at once (none waits, none is reset), `/healthz` answers
/// throughout, and once released the two held plans and the next one are
/// answered in full.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_storm_on_full_slots_is_shed_and_healthz_keeps_answering() {
    const CALLS: usize = 300;
    let mut config = Config::ephemeral();
    config.concurrency = NonZeroUsize::new(2);
    let s = start(config).await;
    let body = PLAN;
    let want = library_plan_bytes(body);
    let c = reqwest::Client::builder()
        .timeout(Duration::from_secs(60))
        .pool_max_idle_per_host(CALLS)
        .build()
        .unwrap();
    let held: Vec<_> = (0..2)
        .map(|_| s.spawn_post("/v1/plan", &hold(1), body))
        .collect();
    s.wait_held(&c, 2).await;
    let start = Instant::now();
    let mut calls = Vec::new();
    for _ in 0..CALLS {
        let (c, url) = (c.clone(), s.url("/v1/plan"));
        calls.push(tokio::spawn(async move {
            let t = Instant::now();
            let r = c
                .post(url)
                .body(body)
                .send()
                .await
                .expect("no hang, no reset");
            let status = r.status().as_u16();
            let bytes = r.bytes().await.unwrap();
            (status, bytes, t.elapsed())
        }));
    }
    let mut health = Vec::new();
    for _ in 0..5 {
        let t = Instant::now();
        let r = c.get(s.url("/healthz")).send().await.unwrap();
        assert_eq!(r.status(), 200);
        health.push(t.elapsed());
    }
    let mut shed = Vec::new();
    for call in calls {
        let (status, bytes, took) = call.await.unwrap();
        assert_eq!(status, 429, "{}", String::from_utf8_lossy(&bytes));
        let e: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
        assert_eq!(e["error"]["code"], "overloaded");
        shed.push(took);
    }
    let elapsed = start.elapsed();
    shed.sort();
    println!(
        "storm: {CALLS} shed (429) in {elapsed:?}, p99 {:?}; /healthz during the storm: max {:?}",
        shed[(shed.len() * 99).div_ceil(100) - 1],
        health.iter().max().unwrap()
    );
    s.release(&c).await;
    for call in held {
        let r = call.await.unwrap().unwrap();
        assert_eq!(r.status(), 200);
        assert_bytes(&r.bytes().await.unwrap(), &want, "a held plan");
    }
    let r = c.post(s.url("/v1/plan")).body(body).send().await.unwrap();
    assert_eq!(r.status(), 200, "normal service afterwards");
    assert_bytes(&r.bytes().await.unwrap(), &want, "after the storm");
    s.stop().await.unwrap();
}
