//! The operators' HTTP server (docs/operations.md): the page and its
//! assets, its event stream (Server-Sent Events), `/metrics` and
//! `/healthz`. Read-only: nothing it serves changes the service. Bound to
//! the loopback by default; any other address needs a token, which every
//! request for data (`/events`, `/metrics`, `/healthz`) must then carry
//! (`?token=` or `Authorization: Bearer`). The page and its assets hold no
//! data and are served without it (a browser fetches them by their own
//! URLs; the page passes its own `?token=` on to its event stream).
//!
//! It runs on a thread of its own with a single-threaded tokio runtime.
//! The decision service never waits for it: the service's feed is bounded
//! (`telemetry`), and so is each page's queue of updates; an update a slow
//! page has no room for is dropped and counted, and a page whose queue has
//! stayed full for [`STALLED_TICKS`] ticks is disconnected (its browser
//! reconnects and starts again from a snapshot).

use std::net::{SocketAddr, TcpListener as StdListener};
use std::sync::atomic::Ordering::Relaxed;
use std::sync::{Arc, Mutex, PoisonError};
use std::thread::JoinHandle;
use std::time::Duration;

use serde::Serialize;
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::{mpsc, watch};

use super::board::{Board, BridgeInfo};
use super::metrics::{render, PageCounters};
use super::page::asset;
use super::telemetry::{Feed, Telemetry};

/// Interval between updates to the pages \[ms\].
pub const TICK_MS: u64 = 200;
/// Updates a page's queue holds.
pub const CLIENT_QUEUE: usize = 32;
/// Ticks a page's queue may stay full before it is disconnected (10 s).
pub const STALLED_TICKS: u32 = 50;
/// Pages connected at once.
pub const MAX_CLIENTS: usize = 16;
/// A heartbeat older than this makes `/healthz` say the service stalled \[s\].
pub const STALLED_AFTER_S: f64 = 2.0;
/// Longest request head read \[bytes\].
const MAX_HEAD: usize = 8192;
/// Time a client has to send its request, and a page to take an update.
const IO_TIMEOUT: Duration = Duration::from_secs(10);

/// Where and how the server listens.
#[derive(Clone, Debug)]
pub struct HttpConfig {
    /// Address to bind (port 0: any free one).
    pub addr: SocketAddr,
    /// Token every request must carry, if set.
    pub token: Option<String>,
}

/// Why the server did not start.
#[derive(Debug, thiserror::Error)]
pub enum HttpError {
    /// A non-loopback address without a token.
    #[error("--http {0}: an address other than the loopback needs a token (--http-token)")]
    OpenWithoutToken(SocketAddr),
    /// The address could not be bound (in use, not ours).
    #[error("--http {addr}: cannot listen: {cause}")]
    Bind {
        /// The address.
        addr: SocketAddr,
        /// The system's answer.
        cause: std::io::Error,
    },
    /// The runtime could not start.
    #[error("operators' server: {0}")]
    Runtime(std::io::Error),
}

/// A running server; stopped (and joined) by [`LiveServer::stop`] or on
/// drop.
pub struct LiveServer {
    addr: SocketAddr,
    stop: Option<watch::Sender<bool>>,
    thread: Option<JoinHandle<()>>,
    page: Arc<PageCounters>,
}

/// What the request handlers share.
struct Shared {
    token: Option<String>,
    telemetry: Arc<Telemetry>,
    page: Arc<PageCounters>,
    hub: Mutex<Hub>,
}

/// The board and the pages following it.
struct Hub {
    board: Board,
    clients: Vec<Client>,
}

struct Client {
    tx: mpsc::Sender<Arc<str>>,
    full_ticks: u32,
}

impl Shared {
    fn hub(&self) -> std::sync::MutexGuard<'_, Hub> {
        // A handler that panicked leaves a board that is still whole.
        self.hub.lock().unwrap_or_else(PoisonError::into_inner)
    }
}

impl LiveServer {
    /// Binds `cfg.addr` and serves `bridges` from `telemetry` and its
    /// `feed` on a thread of its own.
    pub fn start(
        cfg: HttpConfig,
        telemetry: Arc<Telemetry>,
        feed: Feed,
        bridges: Vec<BridgeInfo>,
    ) -> Result<Self, HttpError> {
        if !cfg.addr.ip().is_loopback() && cfg.token.is_none() {
            return Err(HttpError::OpenWithoutToken(cfg.addr));
        }
        let bind = |cause| HttpError::Bind {
            addr: cfg.addr,
            cause,
        };
        let listener = StdListener::bind(cfg.addr).map_err(bind)?;
        listener.set_nonblocking(true).map_err(bind)?;
        let addr = listener.local_addr().map_err(bind)?;
        let runtime = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .map_err(HttpError::Runtime)?;
        let page = Arc::new(PageCounters::default());
        let shared = Arc::new(Shared {
            token: cfg.token,
            telemetry,
            page: Arc::clone(&page),
            hub: Mutex::new(Hub {
                board: Board::new(bridges),
                clients: Vec::new(),
            }),
        });
        let (stop, stopped) = watch::channel(false);
        let thread = std::thread::Builder::new()
            .name("railquake-http".into())
            .spawn(move || runtime.block_on(run(listener, shared, feed, stopped)))
            .map_err(HttpError::Runtime)?;
        Ok(Self {
            addr,
            stop: Some(stop),
            thread: Some(thread),
            page,
        })
    }

    /// The address it listens on.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// The server's own counts.
    pub fn counters(&self) -> &PageCounters {
        &self.page
    }

    /// Stops it and waits for its thread.
    pub fn stop(mut self) {
        self.shut_down();
    }

    fn shut_down(&mut self) {
        if let Some(stop) = self.stop.take() {
            let _ = stop.send(true);
        }
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for LiveServer {
    fn drop(&mut self) {
        self.shut_down();
    }
}

/// The server's tasks: the feed into the board, the ticks to the pages, and
/// one task per connection; all end at the stop.
async fn run(
    listener: StdListener,
    shared: Arc<Shared>,
    mut feed: Feed,
    mut stopped: watch::Receiver<bool>,
) {
    let Ok(listener) = TcpListener::from_std(listener) else {
        log::error!("operators' server: cannot take over its socket");
        return;
    };
    let mut tick = tokio::time::interval(Duration::from_millis(TICK_MS));
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
    loop {
        tokio::select! {
            _ = stopped.changed() => break,
            // The feed never closes while this server holds the telemetry
            // (its sender is there).
            Some(o) = feed.recv() => {
                let mut hub = shared.hub();
                hub.board.apply(&o);
                // What else has arrived, under the same lock.
                while let Ok(o) = feed.try_recv() {
                    hub.board.apply(&o);
                }
            }
            _ = tick.tick() => broadcast(&shared),
            c = listener.accept() => if let Ok((stream, _)) = c {
                let shared = Arc::clone(&shared);
                let stopped = stopped.clone();
                tokio::spawn(async move {
                    let mut stopped = stopped;
                    tokio::select! {
                        _ = handle(stream, &shared) => {}
                        _ = stopped.changed() => {}
                    }
                });
            },
        }
    }
}

/// One update to every page; a full queue drops it, a queue full for too
/// long (or closed) ends its page's stream.
fn broadcast(shared: &Shared) {
    let mut hub = shared.hub();
    if hub.clients.is_empty() {
        // Nobody to tell: keep the marks moving all the same.
        hub.board.update();
        return;
    }
    let message = event("update", &Message::Update(hub.board.update()));
    let page = &shared.page;
    hub.clients
        .retain_mut(|c| match c.tx.try_send(Arc::clone(&message)) {
            Ok(()) => {
                c.full_ticks = 0;
                true
            }
            Err(mpsc::error::TrySendError::Full(_)) => {
                page.dropped.fetch_add(1, Relaxed);
                c.full_ticks += 1;
                c.full_ticks < STALLED_TICKS
            }
            Err(mpsc::error::TrySendError::Closed(_)) => false,
        });
    page.clients.store(hub.clients.len() as u64, Relaxed);
}

#[derive(Serialize)]
#[serde(untagged)]
enum Message<'a> {
    Snapshot(Vec<super::board::BridgeSnapshot<'a>>),
    Update(Vec<super::board::BridgeUpdate<'a>>),
}

/// One Server-Sent Event (compact JSON holds no newline).
fn event(name: &str, m: &Message<'_>) -> Arc<str> {
    let json = serde_json::to_string(m).unwrap_or_else(|_| "null".into());
    format!("event: {name}\ndata: {json}\n\n").into()
}

/// A request's method, path, query and bearer token.
struct Request {
    method: String,
    path: String,
    query: String,
    bearer: Option<String>,
}

fn parse(head: &str) -> Option<Request> {
    let mut lines = head.split("\r\n");
    let mut first = lines.next()?.split(' ');
    let method = first.next()?.to_string();
    let target = first.next()?;
    first.next().filter(|v| v.starts_with("HTTP/1."))?;
    let (path, query) = target.split_once('?').unwrap_or((target, ""));
    let bearer = lines
        .filter_map(|l| l.split_once(':'))
        .find(|(k, _)| k.trim().eq_ignore_ascii_case("authorization"))
        .and_then(|(_, v)| {
            v.trim()
                .strip_prefix("Bearer ")
                .map(|t| t.trim().to_string())
        });
    Some(Request {
        method,
        path: path.to_string(),
        query: query.to_string(),
        bearer,
    })
}

/// Whether `r` carries `token` (in its query or as a bearer), compared in
/// time independent of where they differ.
fn authorised(r: &Request, token: &str) -> bool {
    let same = |a: &str| {
        a.len() == token.len()
            && a.bytes()
                .zip(token.bytes())
                .fold(0u8, |d, (x, y)| d | (x ^ y))
                == 0
    };
    r.query
        .split('&')
        .filter_map(|kv| kv.strip_prefix("token="))
        .any(same)
        || r.bearer.as_deref().is_some_and(same)
}

async fn read_head(stream: &mut TcpStream) -> Option<String> {
    let mut buf = Vec::with_capacity(1024);
    let mut chunk = [0u8; 1024];
    loop {
        let n = tokio::time::timeout(IO_TIMEOUT, stream.read(&mut chunk))
            .await
            .ok()?
            .ok()?;
        if n == 0 {
            return None;
        }
        buf.extend_from_slice(&chunk[..n]);
        if let Some(end) = buf.windows(4).position(|w| w == b"\r\n\r\n") {
            return String::from_utf8(buf[..end].to_vec()).ok();
        }
        if buf.len() > MAX_HEAD {
            return None;
        }
    }
}

async fn respond(stream: &mut TcpStream, status: &str, kind: &str, body: &[u8]) {
    let head = format!(
        "HTTP/1.1 {status}\r\nContent-Type: {kind}\r\nContent-Length: {}\r\nCache-Control: no-store\r\nX-Content-Type-Options: nosniff\r\nConnection: close\r\n\r\n",
        body.len()
    );
    let _ = tokio::time::timeout(IO_TIMEOUT, async {
        stream.write_all(head.as_bytes()).await?;
        stream.write_all(body).await?;
        stream.shutdown().await
    })
    .await;
}

async fn handle(mut stream: TcpStream, shared: &Shared) {
    let Some(request) = read_head(&mut stream).await.as_deref().and_then(parse) else {
        shared.page.refused.fetch_add(1, Relaxed);
        respond(
            &mut stream,
            "400 Bad Request",
            "text/plain",
            b"bad request\n",
        )
        .await;
        return;
    };
    let refuse = |_| shared.page.refused.fetch_add(1, Relaxed);
    let data = asset(&request.path).is_none();
    if let Some(token) = shared.token.as_ref().filter(|_| data) {
        if !authorised(&request, token) {
            refuse(());
            respond(
                &mut stream,
                "401 Unauthorized",
                "text/plain",
                b"a token is needed (?token= or Authorization: Bearer)\n",
            )
            .await;
            return;
        }
    }
    let known = matches!(request.path.as_str(), "/events" | "/metrics" | "/healthz")
        || asset(&request.path).is_some();
    if !known {
        refuse(());
        respond(&mut stream, "404 Not Found", "text/plain", b"not found\n").await;
        return;
    }
    if request.method != "GET" {
        refuse(());
        respond(
            &mut stream,
            "405 Method Not Allowed",
            "text/plain",
            b"read-only: GET only\n",
        )
        .await;
        return;
    }
    match request.path.as_str() {
        "/events" => events(stream, shared).await,
        "/metrics" => {
            let text = metrics(shared);
            respond(
                &mut stream,
                "200 OK",
                "text/plain; version=0.0.4; charset=utf-8",
                text.as_bytes(),
            )
            .await;
        }
        "/healthz" => {
            let (status, body) = health(shared);
            respond(&mut stream, status, "application/json", body.as_bytes()).await;
        }
        path => {
            if let Some((kind, body)) = asset(path) {
                respond(&mut stream, "200 OK", kind, body.as_bytes()).await;
            }
        }
    }
}

fn metrics(shared: &Shared) -> String {
    render(&shared.telemetry, &shared.hub().board, &shared.page)
}

/// `/healthz`: 200 while the decision loop beats (status `ok`, or
/// `degraded` when a bridge's advisory is), 503 once it has not for
/// [`STALLED_AFTER_S`] (or never has).
fn health(shared: &Shared) -> (&'static str, String) {
    #[derive(Serialize)]
    struct Bridge<'a> {
        name: &'a str,
        level: &'a str,
        health: &'a str,
    }
    #[derive(Serialize)]
    struct Health<'a> {
        status: &'a str,
        heartbeat_age_s: Option<f64>,
        bridges: Vec<Bridge<'a>>,
    }
    let age = shared.telemetry.since_beat();
    let hub = shared.hub();
    let bridges: Vec<Bridge<'_>> = hub
        .board
        .states()
        .map(|(info, s)| Bridge {
            name: &info.name,
            level: s.map_or("none yet", |s| s.level),
            health: s.map_or("none yet", |s| s.health),
        })
        .collect();
    let stalled = age.is_none_or(|a| a > STALLED_AFTER_S);
    let status = if stalled {
        "stalled"
    } else if bridges.iter().any(|b| b.health == "Degraded") {
        "degraded"
    } else {
        "ok"
    };
    let body = serde_json::to_string(&Health {
        status,
        heartbeat_age_s: age,
        bridges,
    })
    .unwrap_or_default();
    (
        if stalled {
            "503 Service Unavailable"
        } else {
            "200 OK"
        },
        body,
    )
}

/// The event stream: a snapshot, then the updates of every tick, until the
/// page goes, stalls, or the server stops.
async fn events(mut stream: TcpStream, shared: &Shared) {
    let Some((snapshot, mut rx)) = subscribe(shared) else {
        shared.page.refused.fetch_add(1, Relaxed);
        respond(
            &mut stream,
            "503 Service Unavailable",
            "text/plain",
            b"too many pages connected\n",
        )
        .await;
        return;
    };
    let head = "HTTP/1.1 200 OK\r\nContent-Type: text/event-stream\r\nCache-Control: no-store\r\nX-Content-Type-Options: nosniff\r\nConnection: keep-alive\r\n\r\nretry: 1000\n\n";
    let mut first = head.as_bytes().to_vec();
    first.extend_from_slice(snapshot.as_bytes());
    if !sent(&mut stream, &first).await {
        return;
    }
    while let Some(m) = rx.recv().await {
        if !sent(&mut stream, m.as_bytes()).await {
            return;
        }
    }
}

/// A new page's snapshot and queue of updates (None: too many pages).
fn subscribe(shared: &Shared) -> Option<(Arc<str>, mpsc::Receiver<Arc<str>>)> {
    let mut hub = shared.hub();
    if hub.clients.len() >= MAX_CLIENTS {
        return None;
    }
    let (tx, rx) = mpsc::channel(CLIENT_QUEUE);
    hub.clients.push(Client { tx, full_ticks: 0 });
    shared.page.clients.store(hub.clients.len() as u64, Relaxed);
    Some((
        event("snapshot", &Message::Snapshot(hub.board.snapshot())),
        rx,
    ))
}

/// Writes `bytes` within [`IO_TIMEOUT`]; whether they went.
async fn sent(stream: &mut TcpStream, bytes: &[u8]) -> bool {
    let write = async {
        stream.write_all(bytes).await?;
        stream.flush().await
    };
    matches!(tokio::time::timeout(IO_TIMEOUT, write).await, Ok(Ok(())))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A page that takes nothing: its queue fills ([`CLIENT_QUEUE`]
    /// updates), every update after that is dropped and counted, and after
    /// [`STALLED_TICKS`] full ticks it is let go; a page that reads keeps
    /// every update meanwhile.
    #[test]
    fn a_stalled_page_is_dropped_and_counted_and_let_go() {
        let (telemetry, _feed) = Telemetry::new(1);
        let shared = Shared {
            token: None,
            telemetry,
            page: Arc::new(PageCounters::default()),
            hub: Mutex::new(Hub {
                board: Board::new(Vec::new()),
                clients: Vec::new(),
            }),
        };
        let (stalled, _held) = mpsc::channel(CLIENT_QUEUE);
        let (reading, mut read) = mpsc::channel(CLIENT_QUEUE);
        shared.hub().clients.push(Client {
            tx: stalled,
            full_ticks: 0,
        });
        shared.hub().clients.push(Client {
            tx: reading,
            full_ticks: 0,
        });
        let mut received = 0;
        for _ in 0..CLIENT_QUEUE + STALLED_TICKS as usize {
            broadcast(&shared);
            while read.try_recv().is_ok() {
                received += 1;
            }
        }
        assert_eq!(received, CLIENT_QUEUE + STALLED_TICKS as usize);
        assert_eq!(shared.page.dropped.load(Relaxed), u64::from(STALLED_TICKS));
        assert_eq!(shared.hub().clients.len(), 1);
        assert_eq!(shared.page.clients.load(Relaxed), 1);
    }

    #[test]
    fn a_request_line_and_its_token_are_read() {
        let r =
            parse("GET /events?x=1&token=abc HTTP/1.1\r\nHost: h\r\nAuthorization: Bearer s3\r\n")
                .unwrap();
        assert_eq!((r.method.as_str(), r.path.as_str()), ("GET", "/events"));
        assert!(authorised(&r, "abc"));
        assert!(authorised(&r, "s3"));
        assert!(!authorised(&r, "ab"));
        assert!(!authorised(&r, "abcd"));
        assert!(parse("GET /\r\n").is_none(), "no version");
        assert!(parse("").is_none());
    }
}
