//! `gaitplan probe`: asks a running `gaitplan serve` on this host for a
//! probe path and exits 0 on `200 OK`, for container health checks in an
//! image with no shell and no curl (`deploy/Dockerfile`'s HEALTHCHECK).
//! With `GAITPLAN_TLS_CERT` set, as for the server beside it, it asks over
//! TLS and trusts exactly that certificate.

use std::io::{Read, Write};
use std::net::{IpAddr, Ipv4Addr, Ipv6Addr, SocketAddr, TcpStream, ToSocketAddrs};
use std::time::Duration;

/// Arguments of `gaitplan probe`.
#[derive(Debug, Clone, PartialEq, clap::Args)]
pub struct Args {
    /// The server's HTTP listen address, read like `gaitplan serve --http`
    /// (an unspecified address such as `0.0.0.0` is asked on loopback).
    #[arg(long = "http", env = "GAITPLAN_HTTP", default_value = "127.0.0.1:8080")]
    pub http: String,
    /// The path to ask for.
    #[arg(long, default_value = "/readyz")]
    pub path: String,
    /// Longest the whole probe may take, e.g. `2s`.
    #[arg(long, default_value = "2s", value_parser = humantime::parse_duration)]
    pub timeout: Duration,
    /// The server's certificate (`gaitplan serve --tls-cert`): ask over TLS.
    #[arg(long, env = "GAITPLAN_TLS_CERT")]
    pub tls_cert: Option<std::path::PathBuf>,
}

/// Where to connect to reach a server listening on `listen`.
pub fn target(listen: &str) -> Result<SocketAddr, String> {
    let mut addr = listen
        .to_socket_addrs()
        .map_err(|e| format!("--http {listen}: {e}"))?
        .next()
        .ok_or_else(|| format!("--http {listen}: no address"))?;
    if addr.ip().is_unspecified() {
        addr.set_ip(match addr.ip() {
            IpAddr::V4(_) => IpAddr::V4(Ipv4Addr::LOCALHOST),
            IpAddr::V6(_) => IpAddr::V6(Ipv6Addr::LOCALHOST),
        });
    }
    Ok(addr)
}

/// GETs `path` over HTTP/1.0 and returns the status line.
pub fn probe(args: &Args) -> Result<String, String> {
    let addr = target(&args.http)?;
    let stream = TcpStream::connect_timeout(&addr, args.timeout)
        .map_err(|e| format!("cannot connect to {addr}: {e}"))?;
    let io = |e: std::io::Error| format!("{addr}: {e}");
    stream.set_read_timeout(Some(args.timeout)).map_err(io)?;
    stream.set_write_timeout(Some(args.timeout)).map_err(io)?;
    match &args.tls_cert {
        None => exchange(stream, addr, &args.path),
        Some(cert) => {
            let config = crate::service::tls::pinned_client(cert).map_err(|e| e.to_string())?;
            let name = rustls::pki_types::ServerName::IpAddress(addr.ip().into());
            let connection = rustls::ClientConnection::new(std::sync::Arc::new(config), name)
                .map_err(|e| format!("{addr}: {e}"))?;
            exchange(
                rustls::StreamOwned::new(connection, stream),
                addr,
                &args.path,
            )
        }
    }
}

/// One request and its status line over `stream`.
fn exchange(mut stream: impl Read + Write, addr: SocketAddr, path: &str) -> Result<String, String> {
    let io = |e: std::io::Error| format!("{addr}: {e}");
    write!(
        stream,
        "GET {} HTTP/1.0\r\nHost: {addr}\r\nUser-Agent: gaitplan-probe\r\n\r\n",
        path
    )
    .map_err(io)?;
    let mut response = Vec::new();
    stream
        .take(64 * 1024)
        .read_to_end(&mut response)
        .map_err(io)?;
    let text = String::from_utf8_lossy(&response);
    let status = text.lines().next().unwrap_or("").trim().to_string();
    if status.split_whitespace().nth(1) == Some("200") {
        Ok(status)
    } else {
        Err(format!("{addr}{path}: {status:?}"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unspecified_addresses_are_asked_on_loopback() {
        assert_eq!(
            target("0.0.0.0:8080").unwrap(),
            "127.0.0.1:8080".parse().unwrap()
        );
        assert_eq!(target("[::]:81").unwrap(), "[::1]:81".parse().unwrap());
        assert_eq!(target("10.1.2.3:9").unwrap(), "10.1.2.3:9".parse().unwrap());
    }
}
