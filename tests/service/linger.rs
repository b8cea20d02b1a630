//! Answers sent before the body is read reach clients that write their
//! whole body before reading (Python's `http.client`, `requests`): the
//! server keeps draining the connection, within its bounds, instead of
//! resetting it.

use super::common::*;
use gaitplan::service::linger::{LINGER_BYTES, LINGER_TIME};
use gaitplan::service::server::Config;
use std::io::{ErrorKind, Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::time::{Duration, Instant};

/// 64 MiB: far over the 1 MiB default body limit.
const BIG: usize = 64 << 20;

/// Writes `head` and then `body_len` bytes, all of them, before reading
/// anything, then reads the answer to its end (as a naive client does).
fn write_all_then_read(addr: SocketAddr, head: &str, body_len: usize) -> String {
    let start = Instant::now();
    let mut tcp = TcpStream::connect(addr).unwrap();
    tcp.set_read_timeout(Some(Duration::from_secs(30))).unwrap();
    tcp.write_all(head.as_bytes()).unwrap();
    let chunk = vec![b' '; 1 << 20];
    let mut left = body_len;
    while left > 0 {
        let n = left.min(chunk.len());
        tcp.write_all(&chunk[..n])
            .unwrap_or_else(|e| panic!("writing the body, {} bytes left: {e}", left));
        left -= n;
    }
    let mut answer = Vec::new();
    tcp.read_to_end(&mut answer)
        .expect("the answer reads to its end");
    eprintln!(
        "{} bytes written, then the answer read, in {:?}",
        body_len,
        start.elapsed()
    );
    String::from_utf8_lossy(&answer).into_owned()
}

fn post(path: &str, extra: &str, len: usize) -> String {
    format!("POST {path} HTTP/1.1\r\nHost: gaitplan\r\n{extra}Content-Length: {len}\r\n\r\n")
}

async fn blocking<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> T {
    tokio::task::spawn_blocking(f).await.unwrap()
}

fn assert_answer(answer: &str, status: &str, code: &str) {
    assert!(
        answer.starts_with(&format!("HTTP/1.1 {status}")),
        "{}",
        &answer[..answer.len().min(300)]
    );
    assert!(answer.contains(&format!(r#""code":"{code}""#)), "{answer}");
    assert!(answer.to_ascii_lowercase().contains("connection: close"));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_413_reaches_a_client_that_writes_64_mib_first() {
    let s = start_default().await;
    let addr = s.http;
    for path in ["/v1/evaluate", "/v1/batch"] {
        let head = post(path, "Content-Type: application/json\r\n", BIG);
        let answer = blocking(move || write_all_then_read(addr, &head, BIG)).await;
        assert_answer(&answer, "413", "too_large");
    }
    // A chunked body declares no length: refused once the limit is read.
    let head = "POST /v1/evaluate HTTP/1.1\r\nHost: gaitplan\r\nTransfer-Encoding: chunked\r\n\r\n";
    let answer = blocking(move || {
        let mut tcp = TcpStream::connect(addr).unwrap();
        tcp.write_all(head.as_bytes()).unwrap();
        let chunk = format!("100000\r\n{}\r\n", " ".repeat(1 << 20));
        for _ in 0..64 {
            tcp.write_all(chunk.as_bytes()).unwrap();
        }
        tcp.write_all(b"0\r\n\r\n").unwrap();
        let mut answer = Vec::new();
        tcp.read_to_end(&mut answer).unwrap();
        String::from_utf8_lossy(&answer).into_owned()
    })
    .await;
    assert_answer(&answer, "413", "too_large");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn expect_100_continue_gets_the_413_without_a_100() {
    let s = start_default().await;
    let addr = s.http;
    // A client that waits: the final answer comes at once, no 100.
    let answer = blocking(move || {
        let mut tcp = TcpStream::connect(addr).unwrap();
        tcp.set_read_timeout(Some(Duration::from_secs(30))).unwrap();
        let head = post("/v1/evaluate", "Expect: 100-continue\r\n", BIG);
        tcp.write_all(head.as_bytes()).unwrap();
        let mut answer = Vec::new();
        tcp.read_to_end(&mut answer).unwrap();
        String::from_utf8_lossy(&answer).into_owned()
    })
    .await;
    assert_answer(&answer, "413", "too_large");
    assert!(!answer.contains("100 Continue"), "{answer}");
    // A client that sends the body anyway (curl does after a second).
    let head = post("/v1/evaluate", "Expect: 100-continue\r\n", BIG);
    let answer = blocking(move || write_all_then_read(addr, &head, BIG)).await;
    assert_answer(&answer, "413", "too_large");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_401_and_a_refused_media_type_reach_a_client_writing_its_body() {
    let mut config = Config::ephemeral();
    config.auth_tokens = Some("sesame".into());
    let s = start(config).await;
    let addr = s.http;
    let len = 8 << 20;
    let head = post("/v1/plan", "", len);
    let answer = blocking(move || write_all_then_read(addr, &head, len)).await;
    assert_answer(&answer, "401", "unauthorized");

    let s = start_default().await;
    let addr = s.http;
    let head = post("/v1/evaluate", "Content-Type: text/csv\r\n", len);
    let answer = blocking(move || write_all_then_read(addr, &head, len)).await;
    assert_answer(&answer, "415", "unsupported_media_type");
}

/// Writes until the server closes, returning the bytes written and when
/// the write failed.
fn write_until_closed(tcp: &mut TcpStream, chunk: &[u8], pause: Duration) -> (u64, Instant) {
    let mut written = 0u64;
    loop {
        match tcp.write(chunk) {
            Ok(n) => written += n as u64,
            Err(e) => {
                assert!(
                    matches!(e.kind(), ErrorKind::ConnectionReset | ErrorKind::BrokenPipe),
                    "{e}"
                );
                return (written, Instant::now());
            }
        }
        std::thread::sleep(pause);
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn lingering_is_bounded_in_time_and_volume() {
    let s = start_default().await;
    let addr = s.http;
    // A slow client (1 kB every 50 ms) is cut off after LINGER_TIME.
    let (elapsed, written) = blocking(move || {
        let mut tcp = TcpStream::connect(addr).unwrap();
        let head = post("/v1/evaluate", "", BIG);
        tcp.write_all(head.as_bytes()).unwrap();
        let start = Instant::now();
        let (written, at) = write_until_closed(&mut tcp, &[b' '; 1000], Duration::from_millis(50));
        (at - start, written)
    })
    .await;
    eprintln!("slow client cut off after {elapsed:?} and {written} bytes");
    assert!(
        elapsed >= LINGER_TIME && elapsed < LINGER_TIME + Duration::from_secs(5),
        "closed after {elapsed:?} and {written} bytes"
    );
    // An endless fast client is cut off after LINGER_BYTES (and the
    // socket buffers), long before LINGER_TIME.
    let (elapsed, written) = blocking(move || {
        let mut tcp = TcpStream::connect(addr).unwrap();
        let head = post("/v1/evaluate", "", usize::MAX >> 1);
        tcp.write_all(head.as_bytes()).unwrap();
        let start = Instant::now();
        let (written, at) = write_until_closed(&mut tcp, &[b' '; 1 << 20], Duration::ZERO);
        (at - start, written)
    })
    .await;
    eprintln!("endless client cut off after {elapsed:?} and {written} bytes");
    assert!(
        (LINGER_BYTES..LINGER_BYTES + (64 << 20)).contains(&written),
        "closed after {elapsed:?} and {written} bytes"
    );
    assert!(elapsed < LINGER_TIME, "closed after {elapsed:?}");
}
