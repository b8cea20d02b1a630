//! `gaitplan serve`: the HTTP and gRPC listeners in one process, the limits
//! every call runs under, and graceful shutdown.
//!
//! Planning is CPU-bound, so every call runs on tokio's blocking pool,
//! never on the async workers, and at most `concurrency` calls run at once:
//! one more is shed at once (429 / RESOURCE_EXHAUSTED) rather than queued
//! without bound. A call that outlives its deadline is answered 504 /
//! DEADLINE_EXCEEDED. Work nobody waits for any more (deadline passed,
//! client gone) stops at its next check: a plan before its next grid point,
//! an optimisation between SQP iterations, a batch between lines; an
//! evaluate (milliseconds) runs to its end. Until it stops it keeps its
//! slot, so the limit always counts the CPU actually in use.
//!
//! On shutdown the server marks itself draining (`/readyz` and new calls
//! answer 503 / UNAVAILABLE, gRPC health NOT_SERVING), optionally keeps
//! listening for `shutdown_delay` so load balancers notice, then stops
//! accepting and lets in-flight requests finish within `drain_timeout`.
//! Calls still running then are answered 503 / UNAVAILABLE, so that every
//! call the server accepted gets an answer a client can retry on, never a
//! connection closed under it.

use crate::service::auth::Tokens;
use crate::service::metrics::Metrics;
pub use crate::service::state::{Cancelled, Shared};
use std::future::{Future, IntoFuture};
use std::io;
use std::net::SocketAddr;
use std::num::NonZeroUsize;
use std::sync::Arc;
use std::time::Duration;
use tokio::net::TcpListener;
use tokio::sync::{watch, Semaphore};
use tonic_health::server::HealthReporter;

/// Configuration of `gaitplan serve`; every flag has an environment variable.
#[derive(Debug, Clone, PartialEq, clap::Args)]
pub struct Config {
    /// HTTP listen address (port 0 picks a free port; the chosen address is logged).
    #[arg(long = "http", env = "GAITPLAN_HTTP", default_value = "127.0.0.1:8080")]
    pub http: String,
    /// gRPC listen address (port 0 picks a free port; the chosen address is logged).
    #[arg(
        long = "grpc",
        env = "GAITPLAN_GRPC",
        default_value = "127.0.0.1:50051"
    )]
    pub grpc: String,
    /// Most planner calls running at once; more are refused with 429 /
    /// RESOURCE_EXHAUSTED [default: twice the number of CPUs].
    #[arg(long, env = "GAITPLAN_CONCURRENCY")]
    pub concurrency: Option<NonZeroUsize>,
    /// Largest request body (HTTP) or message (gRPC) in bytes; larger ones
    /// are refused with 413 / RESOURCE_EXHAUSTED.
    #[arg(long, env = "GAITPLAN_BODY_LIMIT", default_value_t = 1 << 20)]
    pub body_limit: usize,
    /// Longest a call may run before it is answered 504 / DEADLINE_EXCEEDED
    /// (a gRPC client's shorter `grpc-timeout` wins), e.g. `30s`, `500ms`.
    #[arg(long, env = "GAITPLAN_REQUEST_DEADLINE", default_value = "30s", value_parser = humantime::parse_duration)]
    pub request_deadline: Duration,
    /// After SIGTERM/SIGINT, how long in-flight requests may take to finish
    /// before the server exits anyway.
    #[arg(long, env = "GAITPLAN_DRAIN_TIMEOUT", default_value = "20s", value_parser = humantime::parse_duration)]
    pub drain_timeout: Duration,
    /// How long a `ReplanStream` may go without a message before the
    /// server ends it with DEADLINE_EXCEEDED.
    #[arg(long, env = "GAITPLAN_STREAM_IDLE", default_value = "30s", value_parser = humantime::parse_duration)]
    pub stream_idle: Duration,
    /// After SIGTERM/SIGINT, how long to keep accepting (answering 503) before
    /// closing the listeners, so that load balancers see `/readyz` fail.
    #[arg(long, env = "GAITPLAN_SHUTDOWN_DELAY", default_value = "0s", value_parser = humantime::parse_duration)]
    pub shutdown_delay: Duration,
    /// Log one JSON object per line instead of text (env: true/false, 1/0, yes/no, on/off).
    #[arg(long, env = "GAITPLAN_JSON_LOGS", action = clap::ArgAction::SetTrue, value_parser = clap::builder::BoolishValueParser::new())]
    pub json_logs: bool,
    /// Which logs to write, in `tracing` filter syntax (`info`, `gaitplan=debug,tower_http=info`).
    #[arg(long, env = "GAITPLAN_LOG", default_value = "info")]
    pub log: String,
    /// File of bearer tokens, one per line (blank lines and `#` comments
    /// skipped): with tokens configured, calls to /v1/* and
    /// gaitplan.v1.Planner need `Authorization: Bearer <token>`.
    #[arg(long, env = "GAITPLAN_AUTH_TOKENS_FILE")]
    pub auth_tokens_file: Option<std::path::PathBuf>,
    /// Bearer tokens, comma separated (prefer the environment variable: a
    /// command line is visible to every user of the machine).
    #[arg(long, env = "GAITPLAN_AUTH_TOKENS", hide_env_values = true)]
    pub auth_tokens: Option<String>,
    /// With tokens configured, require one for /metrics too (env: true/false).
    #[arg(long, env = "GAITPLAN_AUTH_METRICS", action = clap::ArgAction::SetTrue, value_parser = clap::builder::BoolishValueParser::new())]
    pub auth_metrics: bool,
    /// PEM certificate chain (leaf first): with it and `--tls-key`, both
    /// listeners speak TLS only (HTTPS and gRPC over TLS).
    #[arg(long, env = "GAITPLAN_TLS_CERT", requires = "tls_key")]
    pub tls_cert: Option<std::path::PathBuf>,
    /// PEM private key (PKCS#8, PKCS#1 or SEC1) of `--tls-cert`.
    #[arg(long, env = "GAITPLAN_TLS_KEY", requires = "tls_cert")]
    pub tls_key: Option<std::path::PathBuf>,
}

impl Config {
    /// The defaults of `gaitplan serve` with both ports picked by the system.
    pub fn ephemeral() -> Config {
        Config {
            http: "127.0.0.1:0".into(),
            grpc: "127.0.0.1:0".into(),
            concurrency: None,
            body_limit: 1 << 20,
            request_deadline: Duration::from_secs(30),
            drain_timeout: Duration::from_secs(20),
            stream_idle: Duration::from_secs(30),
            shutdown_delay: Duration::ZERO,
            json_logs: false,
            log: "info".into(),
            auth_tokens_file: None,
            auth_tokens: None,
            auth_metrics: false,
            tls_cert: None,
            tls_key: None,
        }
    }
}

/// Both listeners, bound and ready to serve.
pub struct Server {
    http: TcpListener,
    grpc: TcpListener,
    tls: Option<Arc<rustls::ServerConfig>>,
    shared: Arc<Shared>,
    drain_timeout: Duration,
    shutdown_delay: Duration,
}

impl Server {
    /// Binds both listeners (so their addresses are known before serving).
    pub async fn bind(config: Config) -> io::Result<Server> {
        let tokens = Tokens::load(
            config.auth_tokens_file.as_deref(),
            config.auth_tokens.as_deref(),
        )?;
        let tls =
            match (&config.tls_cert, &config.tls_key) {
                (Some(cert), Some(key)) => Some(crate::service::tls::server_config(cert, key)?),
                (None, None) => None,
                _ => return Err(io::Error::new(
                    io::ErrorKind::InvalidInput,
                    "TLS needs both a certificate (GAITPLAN_TLS_CERT) and a key (GAITPLAN_TLS_KEY)",
                )),
            };
        let http = TcpListener::bind(&config.http).await?;
        let grpc = TcpListener::bind(&config.grpc).await?;
        let concurrency = config.concurrency.map_or_else(
            || 2 * std::thread::available_parallelism().map_or(1, NonZeroUsize::get),
            NonZeroUsize::get,
        );
        let health = HealthReporter::new();
        let shared = Arc::new(Shared {
            metrics: Metrics::new(),
            slots: Arc::new(Semaphore::new(concurrency)),
            concurrency,
            body_limit: config.body_limit,
            deadline: config.request_deadline,
            stream_idle: config.stream_idle,
            draining: watch::Sender::new(false),
            abandoned: watch::Sender::new(false),
            health,
            tokens,
            auth_metrics: config.auth_metrics,
            #[cfg(feature = "fault-injection")]
            gate: Default::default(),
            #[cfg(feature = "fault-injection")]
            replan_received: watch::Sender::new(0),
        });
        let server = Server {
            http,
            grpc,
            tls,
            shared,
            drain_timeout: config.drain_timeout,
            shutdown_delay: config.shutdown_delay,
        };
        tracing::info!(
            http = %server.http_addr()?,
            grpc = %server.grpc_addr()?,
            concurrency,
            body_limit = config.body_limit,
            request_deadline = %humantime::format_duration(config.request_deadline),
            auth_tokens = server.shared.tokens.len(),
            tls = server.tls.is_some(),
            "gaitplan listening"
        );
        let exposed = [server.http_addr()?, server.grpc_addr()?]
            .into_iter()
            .filter(|a| !a.ip().is_loopback())
            .map(|a| a.to_string())
            .collect::<Vec<_>>();
        if !exposed.is_empty() && !server.shared.tokens.enabled() {
            tracing::warn!(
                addresses = %exposed.join(", "),
                "listening beyond loopback WITHOUT authentication: anyone who can reach \
                 these addresses can call the planner; set GAITPLAN_AUTH_TOKENS_FILE or \
                 GAITPLAN_AUTH_TOKENS"
            );
        }
        Ok(server)
    }

    pub fn http_addr(&self) -> io::Result<SocketAddr> {
        self.http.local_addr()
    }

    pub fn grpc_addr(&self) -> io::Result<SocketAddr> {
        self.grpc.local_addr()
    }

    /// Serves until `shutdown` completes, then drains (see the module docs).
    pub async fn run(self, shutdown: impl Future<Output = ()>) -> io::Result<()> {
        let shared = self.shared;
        let http_app = crate::service::http::router(shared.clone());
        let grpc_app = crate::service::grpc::router(shared.clone()).await;
        let (stop, stopped) = watch::channel(false);
        let until = |mut rx: watch::Receiver<bool>| async move {
            // An error means the sender is gone: stop then too.
            let _ = rx.wait_for(|&s| s).await;
        };
        let http = serve(
            self.http,
            self.tls.clone(),
            http_app,
            until(stopped.clone()),
        )?;
        let grpc = serve(self.grpc, self.tls, grpc_app, until(stopped))?;
        let servers = async { tokio::try_join!(http, grpc) };
        tokio::pin!(servers);
        tokio::select! {
            r = &mut servers => return r.map(|_| ()),
            () = shutdown => {}
        }
        tracing::info!(
            in_flight = shared.metrics.in_flight_total(),
            "shutdown requested: draining"
        );
        shared.begin_drain().await;
        tokio::select! {
            r = &mut servers => return r.map(|_| ()),
            () = tokio::time::sleep(self.shutdown_delay) => {}
        }
        stop.send_replace(true);
        if let Ok(r) = tokio::time::timeout(self.drain_timeout, &mut servers).await {
            r?;
            tracing::info!("drained; stopped");
            return Ok(());
        }
        tracing::warn!(
            in_flight = shared.metrics.in_flight_total(),
            "drain timeout elapsed; answering the calls still in flight 503 / UNAVAILABLE"
        );
        shared.abandon();
        // Those answers are written and their connections closed at once;
        // only a connection stuck elsewhere (a client that never finishes
        // its body) is left to the process's exit.
        match tokio::time::timeout(ABANDON_GRACE, &mut servers).await {
            Ok(r) => {
                r?;
                tracing::info!("drained (calls past the drain timeout answered 503); stopped");
            }
            Err(_) => tracing::warn!(
                in_flight = shared.metrics.in_flight_total(),
                "connections still open after the drain; closing them"
            ),
        }
        Ok(())
    }
}

/// How long calls answered 503 at the drain timeout have to be written.
const ABANDON_GRACE: Duration = Duration::from_secs(2);

/// Small request/response pairs must not wait for Nagle's algorithm (with
/// delayed ACKs it added ~40 ms to every gRPC call).
fn nodelay(tcp: &mut tokio::net::TcpStream) {
    if let Err(e) = tcp.set_nodelay(true) {
        tracing::warn!(error = %e, "cannot set TCP_NODELAY");
    }
}

/// Serves `app` on `tcp`, through TLS when configured, until `stop`.
fn serve(
    tcp: TcpListener,
    tls: Option<Arc<rustls::ServerConfig>>,
    app: axum::Router,
    stop: impl Future<Output = ()> + Send + 'static,
) -> io::Result<BoxFuture<io::Result<()>>> {
    Ok(match tls {
        None => Box::pin(
            axum::serve(
                crate::service::linger::LingeringListener::new(tcp, nodelay),
                app,
            )
            .with_graceful_shutdown(stop)
            .into_future(),
        ),
        Some(config) => Box::pin(
            axum::serve(
                crate::service::tls::TlsListener::new(tcp, config, nodelay)?,
                app,
            )
            .with_graceful_shutdown(stop)
            .into_future(),
        ),
    })
}

type BoxFuture<T> = std::pin::Pin<Box<dyn Future<Output = T> + Send>>;

/// Binds and serves until `shutdown` completes.
pub async fn run(config: Config, shutdown: impl Future<Output = ()>) -> io::Result<()> {
    Server::bind(config).await?.run(shutdown).await
}

/// Completes on SIGTERM or SIGINT (Ctrl-C).
pub async fn shutdown_signal() {
    let interrupt = async {
        if let Err(e) = tokio::signal::ctrl_c().await {
            tracing::error!(error = %e, "cannot listen for SIGINT");
            std::future::pending::<()>().await;
        }
    };
    #[cfg(unix)]
    let terminate = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(e) => {
                tracing::error!(error = %e, "cannot listen for SIGTERM");
                std::future::pending::<()>().await;
            }
        }
    };
    #[cfg(not(unix))]
    let terminate = std::future::pending::<()>();
    tokio::select! {
        () = interrupt => tracing::info!("SIGINT received"),
        () = terminate => tracing::info!("SIGTERM received"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        config: Config,
    }

    /// The tests' servers run what `gaitplan serve` runs, ports aside.
    #[test]
    fn ephemeral_is_the_cli_defaults_on_port_0() {
        for (name, _) in std::env::vars() {
            if name.starts_with("GAITPLAN_") {
                std::env::remove_var(name);
            }
        }
        let cli = Cli::parse_from(["serve", "--http", "127.0.0.1:0", "--grpc", "127.0.0.1:0"]);
        assert_eq!(cli.config, Config::ephemeral());
    }
}
