//! The listener's connections, served one hyper HTTP/1.1 connection each, with the
//! bounds `axum::serve` has no place for:
//!
//! - **Header timeout**: a request head must arrive whole within `header_timeout` of
//!   its first byte (of the connection's opening for the first request), or the
//!   connection is dropped, so that a client sending a byte a second holds nothing.
//! - **Idle timeout**: a keep-alive connection with nothing in progress is closed
//!   `idle_timeout` after its last answer.
//! - **Connection cap**: at `max_connections` open, a new connection closes the
//!   connection idle the longest; with none idle it is answered 503 and closed, so the
//!   process keeps descriptors for its own files and `/healthz` keeps answering.
//! - **Send buffer**: a stream asks for a small socket send buffer, so that a stalled
//!   gateway fills it in a fraction of a second and the stream's lag check sees the
//!   stall, instead of the kernel's buffer of up to 4 MiB absorbing seconds of it.
//!
//! Activity is tracked per connection: requests in progress (until their answer's body
//! is finished or dropped), when it last went idle, and when the head now arriving began.

use super::metrics::Metrics;
use super::problem::{PROBLEM_JSON, Problem, ProblemType};
use axum::Router;
use axum::body::Body;
use axum::extract::Request;
use axum::response::{IntoResponse as _, Response};
use http_body_util::BodyExt as _;
use hyper::body::Incoming;
use hyper_util::rt::{TokioIo, TokioTimer};
use std::collections::HashMap;
use std::pin::Pin;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::task::{Context, Poll};
use std::time::{Duration, Instant};
use tokio::io::{AsyncRead, AsyncWrite, ReadBuf};
use tokio::net::TcpStream;
use tokio::sync::{Notify, watch};
use tower::ServiceExt as _;

/// Bounds on the server's connections.
#[derive(Debug, Clone)]
pub struct ConnectionLimits {
    /// Connections open at once (see the module documentation for what happens at it).
    pub max_connections: usize,
    /// Longest time a request head may take to arrive whole.
    pub header_timeout: Duration,
    /// Longest time a connection with nothing in progress stays open.
    pub idle_timeout: Duration,
    /// Socket send buffer a stream asks for (bytes; the kernel doubles it for its own
    /// bookkeeping); 0 leaves the kernel's automatic sizing.
    pub stream_send_buffer: usize,
}

impl Default for ConnectionLimits {
    fn default() -> Self {
        Self {
            max_connections: default_max_connections(),
            header_timeout: Duration::from_secs(10),
            idle_timeout: Duration::from_secs(60),
            stream_send_buffer: 16 << 10,
        }
    }
}

/// Half the process's open-file limit, between 16 and 4,096: the other half is left for
/// the robot files, the pacer, the runtime and upgraded WebSocket connections.
fn default_max_connections() -> usize {
    #[cfg(target_os = "linux")]
    let limit = rustix::process::getrlimit(rustix::process::Resource::Nofile).current;
    #[cfg(not(target_os = "linux"))]
    let limit: Option<u64> = None;
    limit.map_or(4_096, |n| (n / 2).clamp(16, 4_096) as usize)
}

/// 503 `too-many-connections`, written straight to a socket that hyper never serves.
fn full_answer() -> Vec<u8> {
    let problem = Problem::new(
        ProblemType::TooManyConnections,
        "every connection slot has a request in progress (--max-connections); retry later",
    );
    let body = serde_json::to_vec(&problem).unwrap_or_default();
    let mut out = format!(
        "HTTP/1.1 503 Service Unavailable\r\ncontent-type: {PROBLEM_JSON}\r\nretry-after: 1\r\nconnection: close\r\ncontent-length: {}\r\n\r\n",
        body.len()
    )
    .into_bytes();
    out.extend(body);
    out
}

/// No head is arriving.
const NONE: u64 = u64::MAX;

/// What one connection is doing, shared by its reader, its requests and the cap.
#[derive(Debug)]
struct Activity {
    /// Requests in progress, each until its answer's body ends or is dropped.
    busy: AtomicUsize,
    /// When the connection last went idle (ms since the server's epoch).
    idle_since: AtomicU64,
    /// When the first byte of the head now arriving came ([`NONE`] if none is).
    head_since: AtomicU64,
    /// No request has come yet: the first head is timed from the opening.
    fresh: AtomicBool,
    /// Send buffer asked for and not yet applied (0: none).
    send_buffer: AtomicUsize,
    /// Asks the connection to close once nothing is in progress.
    close: Notify,
    epoch: Instant,
}

impl Activity {
    fn now(&self) -> u64 {
        self.epoch.elapsed().as_millis() as u64
    }

    fn is_idle(&self) -> bool {
        self.busy.load(Ordering::Acquire) == 0 && self.head_since.load(Ordering::Acquire) == NONE
    }

    fn begin_request(self: &Arc<Self>) -> Busy {
        self.busy.fetch_add(1, Ordering::AcqRel);
        self.head_since.store(NONE, Ordering::Release);
        self.fresh.store(false, Ordering::Release);
        Busy(self.clone())
    }
}

/// One request in progress; dropping it ends it.
struct Busy(Arc<Activity>);

impl Drop for Busy {
    fn drop(&mut self) {
        self.0.idle_since.store(self.0.now(), Ordering::Release);
        self.0.busy.fetch_sub(1, Ordering::AcqRel);
    }
}

/// A handle on the connection a request came in on, for its handler.
#[derive(Clone, Debug)]
pub(crate) struct Connection(Arc<Activity>);

impl Connection {
    /// Asks for a socket send buffer of `bytes` (applied before the next write).
    pub(crate) fn bound_send_buffer(&self, bytes: usize) {
        self.0.send_buffer.store(bytes, Ordering::Release);
    }
}

/// The socket, noting when a head starts to arrive and applying a send-buffer request.
struct Tracked {
    tcp: TcpStream,
    activity: Arc<Activity>,
}

impl AsyncRead for Tracked {
    fn poll_read(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &mut ReadBuf<'_>,
    ) -> Poll<std::io::Result<()>> {
        let before = buf.filled().len();
        let polled = Pin::new(&mut self.tcp).poll_read(cx, buf);
        let a = &self.activity;
        if buf.filled().len() > before && a.busy.load(Ordering::Acquire) == 0 {
            let now = a.now();
            let _ = a
                .head_since
                .compare_exchange(NONE, now, Ordering::AcqRel, Ordering::Acquire);
        }
        polled
    }
}

impl Tracked {
    fn apply_send_buffer(&mut self) {
        let bytes = self.activity.send_buffer.swap(0, Ordering::AcqRel);
        if bytes > 0
            && let Err(e) = socket2::SockRef::from(&self.tcp).set_send_buffer_size(bytes)
        {
            tracing::warn!(error = %e, bytes, "cannot bound the socket send buffer");
        }
    }
}

impl AsyncWrite for Tracked {
    fn poll_write(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &[u8],
    ) -> Poll<std::io::Result<usize>> {
        self.apply_send_buffer();
        Pin::new(&mut self.tcp).poll_write(cx, buf)
    }

    fn poll_write_vectored(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        bufs: &[std::io::IoSlice<'_>],
    ) -> Poll<std::io::Result<usize>> {
        self.apply_send_buffer();
        Pin::new(&mut self.tcp).poll_write_vectored(cx, bufs)
    }

    fn is_write_vectored(&self) -> bool {
        self.tcp.is_write_vectored()
    }

    fn poll_flush(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<std::io::Result<()>> {
        Pin::new(&mut self.tcp).poll_flush(cx)
    }

    fn poll_shutdown(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<std::io::Result<()>> {
        Pin::new(&mut self.tcp).poll_shutdown(cx)
    }
}

/// The open connections, for the cap.
pub(crate) struct Connections {
    limits: ConnectionLimits,
    open: Mutex<HashMap<u64, Arc<Activity>>>,
    next: AtomicU64,
    epoch: Instant,
    metrics: Arc<Metrics>,
    /// The whole HTTP answer to a connection over the cap with none idle to close.
    full: Vec<u8>,
}

impl Connections {
    pub(crate) fn new(limits: ConnectionLimits, metrics: Arc<Metrics>) -> Self {
        Self {
            limits,
            open: Mutex::new(HashMap::new()),
            next: AtomicU64::new(0),
            epoch: Instant::now(),
            metrics,
            full: full_answer(),
        }
    }

    fn open(&self) -> std::sync::MutexGuard<'_, HashMap<u64, Arc<Activity>>> {
        self.open.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Registers a new connection, making room by closing the connection idle the
    /// longest; `None` if every connection is busy.
    fn admit(&self) -> Option<(u64, Arc<Activity>)> {
        let mut open = self.open();
        if open.len() >= self.limits.max_connections {
            let idlest = open
                .iter()
                .filter(|(_, a)| a.is_idle())
                .min_by_key(|(_, a)| a.idle_since.load(Ordering::Acquire))
                .map(|(&id, _)| id)?;
            if let Some(a) = open.remove(&idlest) {
                a.close.notify_one();
                self.metrics.connection_closed("evicted");
            }
        }
        let id = self.next.fetch_add(1, Ordering::Relaxed);
        let now = self.epoch.elapsed().as_millis() as u64;
        let activity = Arc::new(Activity {
            busy: AtomicUsize::new(0),
            idle_since: AtomicU64::new(now),
            head_since: AtomicU64::new(NONE),
            fresh: AtomicBool::new(true),
            send_buffer: AtomicUsize::new(0),
            close: Notify::new(),
            epoch: self.epoch,
        });
        open.insert(id, activity.clone());
        self.metrics.set_connections(open.len());
        Some((id, activity))
    }

    fn leave(&self, id: u64) {
        let mut open = self.open();
        open.remove(&id);
        self.metrics.set_connections(open.len());
    }

    /// Serves one accepted socket until it closes. A connection with nothing in progress
    /// is simply closed (evicted, idle, or at shutdown): hyper's graceful close would
    /// wait for a first request on a connection that never sent one. One with a request
    /// in progress is closed gracefully, after its answer.
    pub(crate) async fn serve(
        self: Arc<Self>,
        tcp: TcpStream,
        app: Router,
        mut shutdown: watch::Receiver<bool>,
    ) {
        let _ = tcp.set_nodelay(true);
        let Some((id, activity)) = self.admit() else {
            self.metrics.connection_closed("refused");
            let _ = tcp.try_write(&self.full);
            return;
        };
        let handle = Connection(activity.clone());
        let service = hyper::service::service_fn(move |mut req: Request<Incoming>| {
            let busy = handle.0.begin_request();
            req.extensions_mut().insert(handle.clone());
            let answer = app.clone().oneshot(req.map(Body::new));
            async move {
                let resp = answer.await?;
                // The request is in progress until its answer's body is done with.
                Ok::<_, std::convert::Infallible>(resp.map(|body| {
                    Body::new(body.map_frame(move |frame| {
                        let _in_progress = &busy;
                        frame
                    }))
                }))
            }
        });
        let io = TokioIo::new(Tracked {
            tcp,
            activity: activity.clone(),
        });
        let conn = hyper::server::conn::http1::Builder::new()
            .timer(TokioTimer::new())
            // The header and idle timeouts are kept here, from the socket's activity.
            .header_read_timeout(None)
            .serve_connection(io, service)
            .with_upgrades();
        tokio::pin!(conn);
        let limits = &self.limits;
        let tick = (limits.header_timeout.min(limits.idle_timeout) / 4)
            .clamp(Duration::from_millis(20), Duration::from_secs(1));
        let mut ticks = tokio::time::interval(tick);
        let mut closing = false;
        loop {
            tokio::select! {
                r = conn.as_mut() => {
                    if let Err(e) = r {
                        tracing::debug!(error = %e, "connection ended with an error");
                    }
                    break;
                }
                () = activity.close.notified(), if !closing => {
                    if activity.is_idle() {
                        break;
                    }
                    closing = true;
                    conn.as_mut().graceful_shutdown();
                }
                _ = shutdown.wait_for(|&s| s), if !closing => {
                    if activity.is_idle() {
                        break;
                    }
                    closing = true;
                    conn.as_mut().graceful_shutdown();
                }
                _ = ticks.tick() => {
                    if activity.busy.load(Ordering::Acquire) > 0 {
                        continue;
                    }
                    let now = activity.now();
                    let idle_since = activity.idle_since.load(Ordering::Acquire);
                    let head = match activity.head_since.load(Ordering::Acquire) {
                        _ if activity.fresh.load(Ordering::Acquire) => Some(idle_since),
                        NONE => None,
                        since => Some(since),
                    };
                    if head.is_some_and(|h| now.saturating_sub(h) > limits.header_timeout.as_millis() as u64) {
                        self.metrics.connection_closed("header_timeout");
                        break;
                    }
                    let idle = now.saturating_sub(idle_since);
                    if head.is_none() && idle > limits.idle_timeout.as_millis() as u64 {
                        self.metrics.connection_closed("idle_timeout");
                        break;
                    }
                }
            }
        }
        self.leave(id);
    }
}

/// Longest request target read (bytes); a longer one is answered 414.
pub const MAX_TARGET_BYTES: usize = 8 << 10;
/// Most header bytes (names and values) read; more is answered 431. hyper refuses far
/// larger heads (over 400 kB, or over 100 fields) itself, with an empty 431 or 400.
pub const MAX_HEADER_BYTES: usize = 32 << 10;

/// Middleware: a problem+json 414 or 431 for a head too large to serve.
pub(crate) async fn bound_head(req: Request, next: axum::middleware::Next) -> Response {
    let target = req.uri().path_and_query().map_or(0, |p| p.as_str().len());
    if target > MAX_TARGET_BYTES {
        return Problem::new(
            ProblemType::UriTooLong,
            format!("the request target is {target} bytes; the limit is {MAX_TARGET_BYTES}"),
        )
        .into_response();
    }
    let headers: usize = req
        .headers()
        .iter()
        .map(|(name, value)| name.as_str().len() + value.len())
        .sum();
    if headers > MAX_HEADER_BYTES {
        return Problem::new(
            ProblemType::HeadersTooLarge,
            format!("the header fields are {headers} bytes; the limit is {MAX_HEADER_BYTES}"),
        )
        .into_response();
    }
    next.run(req).await
}
