//! Lingering close: a connection the server closes keeps being read, and
//! what arrives discarded, for a bounded time and volume before the socket
//! is closed.
//!
//! An answer sent before the request body was read (413, 401, an
//! unsupported Content-Type) ends the HTTP/1.1 connection with the body
//! still arriving. Closing a socket whose receive buffer holds unread data
//! makes the kernel send a reset, and a client still writing its body (most
//! write the whole body before they read: Python's `http.client`,
//! `requests`) sees "connection reset" instead of the answer. So, as
//! nginx's lingering close does, the write side is shut (the client sees
//! the end of the answer) and the read side drained until the client
//! closes, for at most [`LINGER_TIME`] and [`LINGER_BYTES`], whichever
//! comes first; a slow or endless client cannot hold a connection longer.
//! A client that has closed already costs one read that returns 0.

use std::io;
use std::pin::Pin;
use std::task::{Context, Poll};
use std::time::Duration;
use tokio::io::{AsyncRead, AsyncReadExt, AsyncWrite, AsyncWriteExt, ReadBuf};
use tokio::net::{TcpListener, TcpStream};

/// Longest a closed connection is drained.
pub const LINGER_TIME: Duration = Duration::from_secs(5);

/// Most bytes a closed connection is drained of.
pub const LINGER_BYTES: u64 = 128 << 20;

/// A stream that lingers when dropped (see the module docs).
pub struct Lingering<S: AsyncRead + AsyncWrite + Unpin + Send + 'static> {
    inner: Option<S>,
}

impl<S: AsyncRead + AsyncWrite + Unpin + Send + 'static> Lingering<S> {
    pub fn new(inner: S) -> Lingering<S> {
        Lingering { inner: Some(inner) }
    }

    fn get(&mut self) -> &mut S {
        self.inner.as_mut().expect("present until dropped")
    }
}

/// Shuts the write side, then reads and discards until the peer closes,
/// [`LINGER_BYTES`] are read or [`LINGER_TIME`] passes.
async fn drain<S: AsyncRead + AsyncWrite + Unpin>(mut stream: S) {
    let started = tokio::time::Instant::now();
    let read = tokio::time::timeout(LINGER_TIME, async {
        let _ = stream.shutdown().await;
        let mut buf = vec![0u8; 64 << 10];
        let mut total = 0u64;
        while total < LINGER_BYTES {
            match stream.read(&mut buf).await {
                Ok(0) | Err(_) => break,
                Ok(n) => total += n as u64,
            }
        }
        total
    })
    .await;
    tracing::debug!(
        discarded = ?read.ok(),
        elapsed = ?started.elapsed(),
        "connection closed after lingering"
    );
}

impl<S: AsyncRead + AsyncWrite + Unpin + Send + 'static> Drop for Lingering<S> {
    fn drop(&mut self) {
        if let (Some(stream), Ok(runtime)) =
            (self.inner.take(), tokio::runtime::Handle::try_current())
        {
            runtime.spawn(drain(stream));
        }
    }
}

impl<S: AsyncRead + AsyncWrite + Unpin + Send + 'static> AsyncRead for Lingering<S> {
    fn poll_read(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &mut ReadBuf<'_>,
    ) -> Poll<io::Result<()>> {
        Pin::new(self.get_mut().get()).poll_read(cx, buf)
    }
}

impl<S: AsyncRead + AsyncWrite + Unpin + Send + 'static> AsyncWrite for Lingering<S> {
    fn poll_write(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &[u8],
    ) -> Poll<io::Result<usize>> {
        Pin::new(self.get_mut().get()).poll_write(cx, buf)
    }

    fn poll_flush(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        Pin::new(self.get_mut().get()).poll_flush(cx)
    }

    fn poll_shutdown(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        Pin::new(self.get_mut().get()).poll_shutdown(cx)
    }

    fn poll_write_vectored(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        bufs: &[io::IoSlice<'_>],
    ) -> Poll<io::Result<usize>> {
        Pin::new(self.get_mut().get()).poll_write_vectored(cx, bufs)
    }

    fn is_write_vectored(&self) -> bool {
        self.inner.as_ref().is_some_and(S::is_write_vectored)
    }
}

/// A TCP listener whose connections linger when closed, for `axum::serve`;
/// `tap` runs on every accepted stream (TCP_NODELAY).
pub struct LingeringListener {
    tcp: TcpListener,
    tap: fn(&mut TcpStream),
}

impl LingeringListener {
    pub fn new(tcp: TcpListener, tap: fn(&mut TcpStream)) -> LingeringListener {
        LingeringListener { tcp, tap }
    }
}

impl axum::serve::Listener for LingeringListener {
    type Io = Lingering<TcpStream>;
    type Addr = std::net::SocketAddr;

    async fn accept(&mut self) -> (Self::Io, Self::Addr) {
        loop {
            match self.tcp.accept().await {
                Ok((mut stream, peer)) => {
                    (self.tap)(&mut stream);
                    return (Lingering::new(stream), peer);
                }
                Err(e) => {
                    // Out of file descriptors and the like: wait, as
                    // axum's own TCP listener does, rather than spin.
                    tracing::warn!(error = %e, "accept failed");
                    tokio::time::sleep(Duration::from_secs(1)).await;
                }
            }
        }
    }

    fn local_addr(&self) -> io::Result<Self::Addr> {
        self.tcp.local_addr()
    }
}
