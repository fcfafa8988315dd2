//! The HTTP server loop: the axum router over hyper's HTTP/1.1 connections, with the
//! connection limit, the header timeout and a bounded drain (gcs.md §5 "Connection limits and
//! timeouts"; axum's own `serve` has none of them).
//!
//! - At most `max_connections` connections are served. When all slots are taken, the oldest
//!   connection that has not sent a request yet is dropped to make room (an idle crowd cannot
//!   lock the operator out; a connection that is being served is never dropped); when none is
//!   idle, the new connection is closed at once.
//! - A connection must send its request headers within `header_timeout_ms`, also between two
//!   requests on a kept-alive connection (hyper's header read timeout starts whenever the
//!   connection waits for a request head): half-sent headers and idle sockets are not held.
//! - With TLS ([`crate::tls`]), the handshake must also finish within `header_timeout_ms`.
//! - On stop, connections are asked to finish (no new requests), and after `drain` the rest
//!   are closed: a stop never waits for a viewer.

use std::collections::VecDeque;
use std::net::SocketAddr;
use std::sync::{Arc, Mutex, PoisonError};
use std::time::Duration;

use axum::extract::ConnectInfo;
use axum::Router;
use hyper::body::Incoming;
use hyper::server::conn::http1;
use hyper_util::rt::{TokioIo, TokioTimer};
use tokio::io::{AsyncRead, AsyncWrite};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::{oneshot, watch, OwnedSemaphorePermit, Semaphore};
use tokio::task::JoinSet;
use tokio_rustls::TlsAcceptor;
use tower::ServiceExt;

use crate::config::ConnectionLimits;

/// The connections that have not sent a request yet, oldest first, each with the switch
/// that drops it.
#[derive(Default)]
struct Fresh {
    next_id: u64,
    queue: VecDeque<(u64, oneshot::Sender<()>)>,
}

/// The connection slots.
struct Slots {
    free: Arc<Semaphore>,
    fresh: Mutex<Fresh>,
}

impl Slots {
    fn fresh(&self) -> std::sync::MutexGuard<'_, Fresh> {
        self.fresh.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// A slot: a free one, else one freed by dropping the oldest fresh connection.
    async fn acquire(&self) -> Option<OwnedSemaphorePermit> {
        if let Ok(p) = self.free.clone().try_acquire_owned() {
            return Some(p);
        }
        let evicted = self.fresh().queue.pop_front();
        let (_, drop_it) = evicted?;
        // The connection may have ended meanwhile: then its slot is free already.
        let _ = drop_it.send(());
        let wait = self.free.clone().acquire_owned();
        tokio::time::timeout(Duration::from_millis(200), wait)
            .await
            .ok()?
            .ok()
    }

    /// Registers a fresh connection; the receiver fires when it is evicted.
    fn register(&self) -> (u64, oneshot::Receiver<()>) {
        let (tx, rx) = oneshot::channel();
        let mut fresh = self.fresh();
        fresh.next_id += 1;
        let id = fresh.next_id;
        fresh.queue.push_back((id, tx));
        (id, rx)
    }

    /// The connection sent a request: it is no longer evictable.
    fn served(&self, id: u64) {
        self.fresh().queue.retain(|(i, _)| *i != id);
    }
}

/// How the station listens.
pub struct Listening {
    /// The bound socket.
    pub listener: TcpListener,
    /// Connection limits and timeouts.
    pub limits: ConnectionLimits,
    /// TLS, when enabled.
    pub tls: Option<TlsAcceptor>,
    /// How long open connections get to finish after `stop`.
    pub drain: Duration,
}

/// Serves `router` as `how` says until `stop` becomes true, then drains.
pub async fn serve(
    how: Listening,
    router: Router,
    mut stop: watch::Receiver<bool>,
) -> std::io::Result<()> {
    let Listening {
        listener,
        limits,
        tls,
        drain,
    } = how;
    let slots = Arc::new(Slots {
        free: Arc::new(Semaphore::new(limits.max_connections.max(1))),
        fresh: Mutex::default(),
    });
    let mut connections = JoinSet::new();
    loop {
        let accepted = tokio::select! {
            _ = stop.wait_for(|s| *s) => break,
            accepted = listener.accept() => accepted,
        };
        let (stream, peer) = match accepted {
            Ok(a) => a,
            Err(e) => {
                // Out of file descriptors or a reset before accept: keep serving.
                tracing::warn!("accept failed: {e}");
                tokio::time::sleep(Duration::from_millis(20)).await;
                continue;
            }
        };
        while connections.try_join_next().is_some() {}
        let Some(permit) = slots.acquire().await else {
            tracing::warn!(
                "connection from {peer} refused: {} in use",
                limits.max_connections
            );
            continue;
        };
        let conn = Connection {
            router: router.clone(),
            slots: slots.clone(),
            header_timeout: Duration::from_millis(limits.header_timeout_ms.max(1)),
            stop: stop.clone(),
            peer,
        };
        connections.spawn(conn.accept(stream, tls.clone(), permit));
    }
    drop(listener);
    if tokio::time::timeout(drain, async {
        while connections.join_next().await.is_some() {}
    })
    .await
    .is_err()
    {
        tracing::info!("{} connections closed after the drain", connections.len());
        connections.shutdown().await;
    }
    Ok(())
}

/// One accepted connection.
struct Connection {
    router: Router,
    slots: Arc<Slots>,
    header_timeout: Duration,
    stop: watch::Receiver<bool>,
    peer: SocketAddr,
}

impl Connection {
    /// Serves the connection, after the TLS handshake when `tls` is set.
    async fn accept(
        self,
        stream: TcpStream,
        tls: Option<TlsAcceptor>,
        permit: OwnedSemaphorePermit,
    ) {
        let Some(acceptor) = tls else {
            return self.run(stream, permit).await;
        };
        match tokio::time::timeout(self.header_timeout, acceptor.accept(stream)).await {
            Ok(Ok(stream)) => self.run(stream, permit).await,
            Ok(Err(e)) => tracing::debug!("TLS handshake with {} failed: {e}", self.peer),
            Err(_) => tracing::debug!("TLS handshake with {} timed out", self.peer),
        }
    }

    async fn run<I>(mut self, stream: I, _permit: OwnedSemaphorePermit)
    where
        I: AsyncRead + AsyncWrite + Unpin + Send + 'static,
    {
        let peer = self.peer;
        let (id, evict) = self.slots.register();
        // Fires only when evicted; a sender dropped because the connection got served is not.
        let evicted = async move {
            if evict.await.is_err() {
                std::future::pending::<()>().await;
            }
        };
        tokio::pin!(evicted);
        let (router, slots) = (self.router.clone(), self.slots.clone());
        let service = hyper::service::service_fn(move |mut req: hyper::Request<Incoming>| {
            slots.served(id);
            req.extensions_mut().insert(ConnectInfo(peer));
            router.clone().oneshot(req)
        });
        let conn = http1::Builder::new()
            .timer(TokioTimer::new())
            .header_read_timeout(self.header_timeout)
            .serve_connection(TokioIo::new(stream), service)
            .with_upgrades();
        tokio::pin!(conn);
        let mut stopping = false;
        loop {
            tokio::select! {
                result = conn.as_mut() => {
                    if let Err(e) = result {
                        tracing::debug!("connection from {peer}: {e}");
                    }
                    break;
                }
                _ = &mut evicted => {
                    tracing::debug!("idle connection from {peer} dropped for a new one");
                    break;
                }
                _ = self.stop.wait_for(|s| *s), if !stopping => {
                    stopping = true;
                    conn.as_mut().graceful_shutdown();
                }
            }
        }
        self.slots.served(id);
    }
}
