//! TLS on both listeners: HTTPS and gRPC over TLS answer what the library
//! answers, plaintext is refused on a TLS port, tokens still apply inside
//! TLS, a client that never completes its handshake holds up nobody, and
//! `gaitplan probe` checks a TLS server against its own certificate.

use crate::common::*;
use gaitplan::api::proto::pb;
use gaitplan::service::server::Config;
use std::path::PathBuf;
use std::time::Duration;
use tonic::transport::{Certificate, Channel, ClientTlsConfig};

const EVALUATE: &str = r#"{"hip": {"x_sd": 0.12, "x_ed": 0.33}}"#;

/// A fresh self-signed certificate for `localhost` and 127.0.0.1, written
/// as PEM files in a directory of its own.
struct Pki {
    dir: PathBuf,
    cert_pem: String,
}

impl Pki {
    fn new(name: &str) -> Pki {
        let dir = std::env::temp_dir().join(format!("gaitplan-tls-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let key = rcgen::generate_simple_self_signed(vec!["localhost".into(), "127.0.0.1".into()])
            .unwrap();
        let cert_pem = key.cert.pem();
        std::fs::write(dir.join("cert.pem"), &cert_pem).unwrap();
        std::fs::write(dir.join("key.pem"), key.signing_key.serialize_pem()).unwrap();
        Pki { dir, cert_pem }
    }

    fn cert(&self) -> PathBuf {
        self.dir.join("cert.pem")
    }

    fn key(&self) -> PathBuf {
        self.dir.join("key.pem")
    }

    fn config(&self) -> Config {
        let mut config = Config::ephemeral();
        config.tls_cert = Some(self.cert());
        config.tls_key = Some(self.key());
        config
    }

    fn https_client(&self) -> reqwest::Client {
        reqwest::Client::builder()
            .tls_built_in_root_certs(false)
            .add_root_certificate(reqwest::Certificate::from_pem(self.cert_pem.as_bytes()).unwrap())
            .timeout(Duration::from_secs(30))
            .build()
            .unwrap()
    }

    async fn grpc_channel(&self, s: &Running) -> Result<Channel, tonic::transport::Error> {
        let tls = ClientTlsConfig::new()
            .ca_certificate(Certificate::from_pem(&self.cert_pem))
            .domain_name("localhost");
        Channel::from_shared(format!("https://localhost:{}", s.grpc.port()))
            .unwrap()
            .tls_config(tls)?
            .connect()
            .await
    }
}

impl Drop for Pki {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

fn https(s: &Running, path: &str) -> String {
    format!("https://localhost:{}{path}", s.http.port())
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn https_answers_what_the_library_answers_over_http1_and_http2() {
    let pki = Pki::new("https");
    let s = start(pki.config()).await;
    for client in [
        pki.https_client(),
        reqwest::Client::builder()
            .add_root_certificate(reqwest::Certificate::from_pem(pki.cert_pem.as_bytes()).unwrap())
            .http2_prior_knowledge()
            .build()
            .unwrap(),
    ] {
        let r = client
            .post(https(&s, "/v1/evaluate"))
            .header("content-type", "application/json")
            .body(EVALUATE)
            .send()
            .await
            .expect("the TLS handshake succeeds against the configured certificate");
        assert_eq!(r.status(), 200);
        let body = r.bytes().await.unwrap();
        assert_bytes(&body, &library_evaluate_bytes(EVALUATE), "HTTPS evaluate");
        let ready = client.get(https(&s, "/readyz")).send().await.unwrap();
        assert_eq!(ready.status(), 200);
    }
    s.stop().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn grpc_over_tls_answers_what_the_library_answers() {
    let pki = Pki::new("grpc");
    let s = start(pki.config()).await;
    let channel = pki.grpc_channel(&s).await.expect("gRPC connects over TLS");
    let mut planner = pb::planner_client::PlannerClient::new(channel.clone());
    let got = planner
        .evaluate(to_typed::<pb::EvaluateRequest>(
            EVALUATE,
            "gaitplan.v1.EvaluateRequest",
        ))
        .await
        .expect("Evaluate over TLS")
        .into_inner();
    let want =
        pb::EvaluateResponse::from(&gaitplan::api::evaluate_json(EVALUATE.as_bytes()).unwrap());
    assert_eq!(got, want);
    let mut health = tonic_health::pb::health_client::HealthClient::new(channel);
    let serving = health
        .check(tonic_health::pb::HealthCheckRequest::default())
        .await
        .unwrap()
        .into_inner();
    assert_eq!(
        serving.status(),
        tonic_health::pb::health_check_response::ServingStatus::Serving
    );
    s.stop().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn plaintext_and_untrusted_clients_are_refused() {
    let pki = Pki::new("refused");
    let s = start(pki.config()).await;
    // Plain HTTP to the TLS port: the handshake fails, no answer comes.
    let plain = http_client()
        .get(format!("http://{}/readyz", s.http))
        .send()
        .await;
    assert!(plain.is_err(), "plaintext HTTP got {plain:?}");
    // Plaintext gRPC to the TLS port.
    let plain_grpc = async {
        let channel = Channel::from_shared(format!("http://{}", s.grpc))
            .unwrap()
            .connect()
            .await?;
        let mut planner = pb::planner_client::PlannerClient::new(channel);
        let r = planner
            .evaluate(to_typed::<pb::EvaluateRequest>(
                EVALUATE,
                "gaitplan.v1.EvaluateRequest",
            ))
            .await;
        Ok::<_, tonic::transport::Error>(r)
    };
    match tokio::time::timeout(Duration::from_secs(15), plain_grpc).await {
        Ok(Ok(Ok(r))) => panic!("plaintext gRPC answered {r:?}"),
        Ok(_) => {}
        Err(_) => panic!("plaintext gRPC hung"),
    }
    // A client that trusts another certificate refuses the server's.
    let other = Pki::new("other");
    let r = other.https_client().get(https(&s, "/readyz")).send().await;
    assert!(r.is_err(), "a client trusting another CA got {r:?}");
    let untrusted = match other.grpc_channel(&s).await {
        Err(_) => true,
        Ok(channel) => pb::planner_client::PlannerClient::new(channel)
            .evaluate(pb::EvaluateRequest::default())
            .await
            .is_err(),
    };
    assert!(untrusted, "a gRPC client trusting another CA was served");
    // The server is unharmed.
    let ok = pki.https_client().get(https(&s, "/readyz")).send().await;
    assert_eq!(ok.unwrap().status(), 200);
    s.stop().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_silent_client_does_not_hold_up_others() {
    let pki = Pki::new("silent");
    let s = start(pki.config()).await;
    // Connections that never start their handshake.
    let mut silent = Vec::new();
    for _ in 0..16 {
        silent.push(tokio::net::TcpStream::connect(s.http).await.unwrap());
    }
    let r = pki.https_client().get(https(&s, "/healthz")).send().await;
    assert_eq!(r.unwrap().status(), 200);
    // Served while every silent connection is still open: had the
    // handshake waited behind them, the server would have dropped them
    // first (after its 10 s handshake bound).
    for tcp in &silent {
        let mut buf = [0u8; 1];
        let read = tcp.try_read(&mut buf);
        assert!(
            matches!(&read, Err(e) if e.kind() == std::io::ErrorKind::WouldBlock),
            "a silent connection was closed before the handshake was served: {read:?}"
        );
    }
    drop(silent);
    s.stop().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn tokens_apply_inside_tls_on_both_transports() {
    let pki = Pki::new("auth");
    let mut config = pki.config();
    config.auth_tokens = Some("tls-token-81c2".into());
    let s = start(config).await;
    let c = pki.https_client();
    let post = |token: Option<&str>| {
        let mut r = c
            .post(https(&s, "/v1/evaluate"))
            .header("content-type", "application/json")
            .body(EVALUATE);
        if let Some(t) = token {
            r = r.bearer_auth(t);
        }
        r.send()
    };
    assert_eq!(post(None).await.unwrap().status(), 401);
    assert_eq!(post(Some("wrong")).await.unwrap().status(), 401);
    assert_eq!(post(Some("tls-token-81c2")).await.unwrap().status(), 200);

    let mut planner = pb::planner_client::PlannerClient::new(pki.grpc_channel(&s).await.unwrap());
    let request = |token: Option<&str>| {
        let mut r = tonic::Request::new(to_typed::<pb::EvaluateRequest>(
            EVALUATE,
            "gaitplan.v1.EvaluateRequest",
        ));
        if let Some(t) = token {
            r.metadata_mut()
                .insert("authorization", format!("Bearer {t}").parse().unwrap());
        }
        r
    };
    let refused = planner.evaluate(request(None)).await.unwrap_err();
    assert_eq!(refused.code(), tonic::Code::Unauthenticated);
    let refused = planner.evaluate(request(Some("wrong"))).await.unwrap_err();
    assert_eq!(refused.code(), tonic::Code::Unauthenticated);
    planner
        .evaluate(request(Some("tls-token-81c2")))
        .await
        .expect("a valid token over TLS is served");
    s.stop().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_probe_speaks_tls_and_pins_the_certificate() {
    let pki = Pki::new("probe");
    let s = start(pki.config()).await;
    let mut args = gaitplan::cli::probe::Args {
        http: s.http.to_string(),
        path: "/readyz".into(),
        timeout: Duration::from_secs(5),
        tls_cert: Some(pki.cert()),
    };
    let probe = |args: gaitplan::cli::probe::Args| {
        tokio::task::spawn_blocking(move || gaitplan::cli::probe::probe(&args))
    };
    let status = probe(args.clone()).await.unwrap().expect("probe over TLS");
    assert!(status.contains("200"), "{status}");
    let other = Pki::new("probe-other");
    args.tls_cert = Some(other.cert());
    let err = probe(args.clone()).await.unwrap().unwrap_err();
    assert!(
        err.contains("certificate") || err.contains("Certificate"),
        "{err}"
    );
    args.tls_cert = None;
    assert!(
        probe(args).await.unwrap().is_err(),
        "plaintext probe of a TLS port"
    );
    s.stop().await.unwrap();
}

#[tokio::test]
async fn bad_certificate_files_are_named() {
    let pki = Pki::new("bad");
    let garbage = pki.dir.join("garbage.pem");
    std::fs::write(&garbage, "not a certificate").unwrap();
    for (cert, key, names) in [
        (garbage.clone(), pki.key(), "garbage.pem"),
        (pki.cert(), garbage.clone(), "garbage.pem"),
        (pki.dir.join("missing.pem"), pki.key(), "missing.pem"),
        // A certificate file given as the key.
        (pki.cert(), pki.cert(), "cert.pem"),
    ] {
        let mut config = Config::ephemeral();
        config.tls_cert = Some(cert);
        config.tls_key = Some(key);
        let err = match gaitplan::service::server::Server::bind(config).await {
            Ok(_) => panic!("bound with bad TLS files"),
            Err(e) => e.to_string(),
        };
        assert!(err.contains(names), "{err}");
    }
    let mut half = Config::ephemeral();
    half.tls_cert = Some(pki.cert());
    assert!(gaitplan::service::server::Server::bind(half).await.is_err());
}
