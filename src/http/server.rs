//! The accept loop behind `reachmap serve`: hyper's HTTP/1.1 connections with the hygiene
//! `axum::serve` lacks, so slow or idle clients cannot hold the server's descriptors.
//!
//! - A request head must arrive within the header-read timeout, counted from the connection's
//!   start or the previous response (hyper's `header_read_timeout`): a client trickling its
//!   headers, or keeping an idle connection alive, is closed.
//! - A connection that moves no byte either way for the idle timeout is closed ([`IdleTimeout`]):
//!   a client that stopped reading its response or sending its body. While one of its requests
//!   computes, the connection is not idle: the request timeout bounds that time, and its 503
//!   must reach the client rather than the connection closing under it.
//! - At most `max_connections` are open; the next waits in the listen queue until one closes.
//! - An accept error that is not about one connection (`EMFILE`, `ENFILE`, `ENOBUFS`) is logged
//!   and retried after a pause doubling from 10 ms to 1 s, so the loop neither spins nor exits,
//!   and serves again once descriptors are free.
//!
//! On shutdown the listener closes, idle connections close, in-flight requests finish.

use super::compute::InFlight;
use crate::config::Config;
use axum::Router;
use hyper_util::rt::{TokioIo, TokioTimer};
use hyper_util::service::TowerToHyperService;
use std::future::Future;
use std::io;
use std::net::SocketAddr;
use std::pin::{pin, Pin};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::task::{Context, Poll};
use std::time::Duration;
use tokio::io::{AsyncRead, AsyncWrite, ReadBuf};
use tokio::net::TcpListener;
use tokio::sync::{watch, Semaphore};
use tokio::time::{Instant, Sleep};

/// First pause after an accept error that is not about one connection.
const MIN_BACKOFF: Duration = Duration::from_millis(10);
/// Longest pause between accept retries.
const MAX_BACKOFF: Duration = Duration::from_secs(1);
/// Header fields hyper parses before answering a bare 431 itself: above the 100 that
/// [`super::middleware::head`] answers with a problem body.
const HYPER_MAX_HEADERS: usize = 256;

/// How the server treats connections.
#[derive(Debug, Clone, Copy)]
pub struct ConnectionLimits {
    /// Connections open at once.
    pub max_connections: usize,
    /// Time for a request head to arrive.
    pub header_read_timeout: Duration,
    /// Time a connection may move no byte.
    pub idle_timeout: Duration,
}

impl ConnectionLimits {
    /// The limits of a configuration.
    pub fn from_config(config: &Config) -> Self {
        ConnectionLimits {
            max_connections: config.max_connections,
            header_read_timeout: Duration::from_millis(config.header_read_timeout_ms),
            idle_timeout: Duration::from_millis(config.idle_timeout_ms),
        }
    }
}

/// The two ends of the TCP connection a request came on, in every request's extensions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Connection {
    /// The client (or proxy) address.
    pub peer: SocketAddr,
    /// The address of this server the client connected to.
    pub local: Option<SocketAddr>,
}

/// Serve `app` on `listener` until `shutdown` resolves; in-flight requests then finish before
/// this returns.
pub async fn serve(
    listener: TcpListener,
    app: Router,
    limits: ConnectionLimits,
    shutdown: impl Future<Output = ()> + Send + 'static,
) -> io::Result<()> {
    let slots = Arc::new(Semaphore::new(limits.max_connections));
    // Connections hold a receiver: `stop` tells them to finish, `closed` resolves when all have.
    let (stop, stopping) = watch::channel(false);
    let mut shutdown = pin!(shutdown);
    let mut backoff = MIN_BACKOFF;
    loop {
        let slot = tokio::select! {
            slot = slots.clone().acquire_owned() => slot.map_err(io::Error::other)?,
            () = &mut shutdown => break,
        };
        let stream = tokio::select! {
            accepted = listener.accept() => match accepted {
                Ok((stream, peer)) => (stream, peer),
                Err(e) if is_connection_error(&e) => continue,
                Err(e) => {
                    tracing::warn!(error = %e, retry_ms = backoff.as_millis() as u64, "accept failed");
                    tokio::select! {
                        () = tokio::time::sleep(backoff) => {},
                        () = &mut shutdown => break,
                    }
                    backoff = (backoff * 2).min(MAX_BACKOFF);
                    continue;
                }
            },
            () = &mut shutdown => break,
        };
        backoff = MIN_BACKOFF;
        let (stream, peer) = stream;
        let connection = Connection {
            peer,
            local: stream.local_addr().ok(),
        };
        let io = IdleTimeout::new(stream, limits.idle_timeout);
        let computing = io.computing();
        let io = TokioIo::new(io);
        let app = tower::ServiceExt::map_request(
            app.clone(),
            move |mut req: axum::extract::Request<hyper::body::Incoming>| {
                req.extensions_mut().insert(connection);
                req
            },
        );
        let service = TowerToHyperService::new(tower::ServiceExt::map_future(app, move |answer| {
            let computing = InFlight::enter(&computing);
            async move {
                let response = answer.await;
                drop(computing);
                response
            }
        }));
        let mut stopping = stopping.clone();
        tokio::spawn(async move {
            let _slot = slot;
            let mut http = hyper::server::conn::http1::Builder::new();
            http.timer(TokioTimer::new())
                .header_read_timeout(limits.header_read_timeout)
                .max_headers(HYPER_MAX_HEADERS);
            let mut conn = pin!(http.serve_connection(io, service).with_upgrades());
            let finished = tokio::select! {
                result = conn.as_mut() => Some(result),
                _ = stopping.wait_for(|&stop| stop) => None,
            };
            let result = match finished {
                Some(result) => result,
                None => {
                    conn.as_mut().graceful_shutdown();
                    conn.await
                }
            };
            if let Err(e) = result {
                tracing::debug!(error = %e, "connection closed with an error");
            }
            drop(stopping);
        });
    }
    drop(listener);
    let _ = stop.send(true);
    drop(stopping);
    stop.closed().await;
    Ok(())
}

/// Errors about one connection (the client gave up before it was accepted), not the listener.
fn is_connection_error(e: &io::Error) -> bool {
    matches!(
        e.kind(),
        io::ErrorKind::ConnectionRefused
            | io::ErrorKind::ConnectionAborted
            | io::ErrorKind::ConnectionReset
    )
}

/// A connection that fails with `TimedOut` once no byte has moved either way for `timeout`
/// while none of its requests computes.
pub struct IdleTimeout<T> {
    io: T,
    timeout: Duration,
    last_progress: Instant,
    timer: Pin<Box<Sleep>>,
    computing: Arc<AtomicUsize>,
}

impl<T> IdleTimeout<T> {
    /// Watch `io`.
    pub fn new(io: T, timeout: Duration) -> Self {
        let now = Instant::now();
        IdleTimeout {
            io,
            timeout,
            last_progress: now,
            timer: Box::pin(tokio::time::sleep_until(now + timeout)),
            computing: Arc::new(AtomicUsize::new(0)),
        }
    }

    /// The count of this connection's requests computing their responses, shared with its
    /// service.
    fn computing(&self) -> Arc<AtomicUsize> {
        self.computing.clone()
    }

    /// Called when the inner I/O is not ready: whether the connection has been idle too long
    /// (otherwise the timer is armed to wake the task when it will have been).
    fn idle_too_long(&mut self, cx: &mut Context<'_>) -> bool {
        if self.computing.load(Ordering::Relaxed) > 0 {
            // Its response is progress to come; the idle time starts again after it.
            self.last_progress = Instant::now();
            return false;
        }
        let deadline = self.last_progress + self.timeout;
        if self.timer.deadline() != deadline {
            self.timer.as_mut().reset(deadline);
        }
        self.timer.as_mut().poll(cx).is_ready()
    }

    /// A read or write of the inner I/O as this connection answers it: ready counts as
    /// progress, not ready past the idle timeout is `TimedOut`.
    fn moved<R>(
        &mut self,
        cx: &mut Context<'_>,
        polled: Poll<io::Result<R>>,
    ) -> Poll<io::Result<R>> {
        match polled {
            Poll::Ready(r) => {
                self.last_progress = Instant::now();
                Poll::Ready(r)
            }
            Poll::Pending if self.idle_too_long(cx) => Poll::Ready(Err(Self::timed_out())),
            Poll::Pending => Poll::Pending,
        }
    }

    fn timed_out() -> io::Error {
        io::Error::new(io::ErrorKind::TimedOut, "connection idle for too long")
    }
}

impl<T: AsyncRead + Unpin> AsyncRead for IdleTimeout<T> {
    fn poll_read(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &mut ReadBuf<'_>,
    ) -> Poll<io::Result<()>> {
        let polled = Pin::new(&mut self.io).poll_read(cx, buf);
        self.moved(cx, polled)
    }
}

impl<T: AsyncWrite + Unpin> AsyncWrite for IdleTimeout<T> {
    fn poll_write(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &[u8],
    ) -> Poll<io::Result<usize>> {
        let polled = Pin::new(&mut self.io).poll_write(cx, buf);
        self.moved(cx, polled)
    }

    fn poll_flush(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        match Pin::new(&mut self.io).poll_flush(cx) {
            Poll::Pending if self.idle_too_long(cx) => Poll::Ready(Err(Self::timed_out())),
            other => other,
        }
    }

    fn poll_shutdown(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        Pin::new(&mut self.io).poll_shutdown(cx)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tokio::io::{AsyncReadExt, AsyncWriteExt};

    #[tokio::test]
    async fn idle_io_times_out_and_active_io_does_not() {
        let timeout = Duration::from_millis(400);
        let (mut client, server) = tokio::io::duplex(64);
        let mut server = IdleTimeout::new(server, timeout);
        // A byte every 200 ms keeps it alive well past the timeout.
        let mut byte = [0u8; 1];
        for _ in 0..5 {
            tokio::time::sleep(Duration::from_millis(200)).await;
            client.write_all(b"x").await.unwrap();
            server.read_exact(&mut byte).await.unwrap();
        }
        // Then silence: the read fails once the timeout has passed.
        let started = Instant::now();
        let e = server.read(&mut byte).await.unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::TimedOut);
        let waited = started.elapsed();
        assert!(waited >= timeout && waited < timeout * 3, "{waited:?}");
    }

    #[tokio::test]
    async fn a_connection_is_not_idle_while_a_request_computes() {
        let timeout = Duration::from_millis(200);
        let (mut client, server) = tokio::io::duplex(64);
        let mut server = IdleTimeout::new(server, timeout);
        let computing = InFlight::enter(&server.computing());
        let mut byte = [0u8; 1];
        // Silent for three timeouts while computing: the read waits instead of failing.
        let waited = tokio::time::timeout(timeout * 3, server.read(&mut byte)).await;
        assert!(
            waited.is_err(),
            "the read ended while computing: {waited:?}"
        );
        drop(computing);
        client.write_all(b"x").await.unwrap();
        server.read_exact(&mut byte).await.unwrap();
        // Done computing: silence times out again.
        let e = server.read(&mut byte).await.unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::TimedOut);
    }
}
