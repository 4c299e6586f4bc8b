//! `mesh-worker --serve ADDR`: the live view. One HTTP page (three.js, embedded in the binary)
//! and a WebSocket that streams the deformed mesh as binary messages (docs/view.md).
//!
//! ```text
//! worker task (graphics rate)                 view thread (own current-thread tokio runtime)
//!   scene snapshot loaded -> ViewFeed::scene    GET /                 index.html
//!     (rest mesh message, once per scene)        GET /view.js          the page's module
//!   mesh published       -> ViewFeed::frame     GET /three.bundle.js  three.js + OrbitControls
//!     (frame message, newest device frame's      GET /three.LICENSE    its licence
//!      tool positions)                           GET /ws               WebSocket:
//!   server gone          -> ViewFeed::release      rest mesh on connect and on a scene change,
//!                                                   then the newest frame whenever one is new,
//!            watch channel (newest only) ------>    a status message every 250 ms
//! ```
//!
//! Never slows the worker: a frame is encoded once (O(V) bytes, no per-client work on the
//! worker) and handed over through a `tokio::sync::watch` channel that holds only the newest;
//! each client task sends whatever is newest when its socket is ready, so a slow browser skips
//! frames instead of queueing them. With no client connected the worker encodes a frame at
//! most every [`IDLE_ENCODE`] (so one that connects later gets a recent shape at once). The
//! HTTP server runs on its own thread and runtime, not on the worker's.
//!
//! Probe positions come from the `device` topic (`DeviceFrame::tool_positions`), drained to
//! the newest sample each frame by a subscriber of the worker's own node; it is released with
//! the worker's other ports when the server goes away.
//!
//! Security: the default address is loopback; another address needs `--serve-public` (the
//! data is read-only, but anyone who can reach the port can watch). A WebSocket request whose
//! `Origin` is not this server's own address is refused, so another web page open in the
//! same browser cannot read the stream.
use std::net::SocketAddr;
use std::sync::Arc;
use std::time::{Duration, Instant};

use axum::Router;
use axum::body::Bytes;
use axum::extract::State;
use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use shm_protocol::service::{self, FixedService};
use shm_protocol::{AnchorFrame, DeviceFrame, MAX_ANCHORS, MAX_CONTACTS, MAX_TOOLS, SceneSnapshot};
use shm_protocol::{ServiceNames, WirePayload as _};
use tokio::sync::watch;

use crate::scene::DeformedScene;

type S = ipc_threadsafe::Service;

/// The page.
pub const INDEX_HTML: &str = include_str!("../web/index.html");
/// The page's module (imports `./three.bundle.js`).
pub const VIEW_JS: &str = include_str!("../web/view.js");
/// three.js and OrbitControls as one ES module (`scripts/vendor-three.sh`).
pub const THREE_BUNDLE_JS: &[u8] = include_bytes!("../web/three.bundle.js");
/// three.js's licence.
pub const THREE_LICENSE: &str = include_str!("../web/three.LICENSE");

/// The address `--serve` takes without a value.
pub const DEFAULT_ADDR: &str = "127.0.0.1:8088";
/// With no client connected, a frame is encoded at most this often.
pub const IDLE_ENCODE: Duration = Duration::from_millis(250);
/// How often each client gets a status message.
pub const STATUS_PERIOD: Duration = Duration::from_millis(250);
/// A frame older than this makes the status "stale".
pub const STALE_AFTER: Duration = Duration::from_millis(500);
/// How often the feed retries opening the `device` topic while it is missing.
const DEVICE_RETRY: Duration = Duration::from_millis(500);

/// First four bytes of every message: `BSKV`.
pub const MAGIC: [u8; 4] = *b"BSKV";
/// The message format's version (docs/view.md).
pub const VERSION: u16 = 1;
/// Message kind: the rest mesh.
pub const KIND_REST: u16 = 1;
/// Message kind: one deformed frame.
pub const KIND_FRAME: u16 = 2;
/// Message kind: the status.
pub const KIND_STATUS: u16 = 3;
/// Bytes of a rest-mesh message before its name.
pub const REST_HEADER_BYTES: usize = 40;
/// Bytes of a frame message before its positions.
pub const FRAME_HEADER_BYTES: usize = 72;
/// Bytes of a status message.
pub const STATUS_BYTES: usize = 32;
/// `f32`s per contact region in a frame message.
pub const CONTACT_FLOATS: usize = 8;

/// Status: no frame yet.
pub const STATE_WAITING: u32 = 0;
/// Status: frames are arriving.
pub const STATE_LIVE: u32 = 1;
/// Status: the newest frame is older than [`STALE_AFTER`].
pub const STATE_STALE: u32 = 2;

/// Why the view could not start.
#[derive(Debug, thiserror::Error)]
pub enum ServeError {
    /// The address could not be bound. Fix: pick a free port (`--serve 127.0.0.1:PORT`) or
    /// stop the process that holds it.
    #[error("could not listen on {addr}: {cause}; pick another port with --serve 127.0.0.1:PORT")]
    Bind {
        /// The address asked for.
        addr: SocketAddr,
        /// The OS error.
        cause: std::io::Error,
    },
    /// The view's thread or runtime could not be started. Fix: see the OS error.
    #[error("could not start the view's thread: {0}")]
    Thread(std::io::Error),
}

/// One scene's rest-mesh message and what the frames need of it.
#[derive(Debug)]
pub struct RestScene {
    hash: u64,
    anchors: usize,
    message: Bytes,
}

/// The newest frame, as every client gets it.
#[derive(Debug)]
struct ViewFrame {
    scene: Arc<RestScene>,
    sequence: u64,
    at: Instant,
    message: Bytes,
}

type Newest = Option<Arc<ViewFrame>>;

struct DeviceLink {
    _svc: FixedService<S, DeviceFrame>,
    sub: Subscriber<S, DeviceFrame, ()>,
}

/// The worker's side of the view: encodes scenes and frames and hands them to the server.
/// Dropping it stops the server (its clients see the stream end).
pub struct ViewFeed {
    addr: SocketAddr,
    tx: watch::Sender<Newest>,
    scenes: Vec<Arc<RestScene>>,
    device: Option<DeviceLink>,
    device_retry: Instant,
    tools: Vec<[f64; 3]>,
    last_encode: Option<Instant>,
    stop: Option<tokio::sync::oneshot::Sender<()>>,
}

impl core::fmt::Debug for ViewFeed {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("ViewFeed")
            .field("addr", &self.addr)
            .field("scenes", &self.scenes.len())
            .field("device", &self.device.is_some())
            .finish_non_exhaustive()
    }
}

#[derive(Clone)]
struct AppState {
    rx: watch::Receiver<Newest>,
}

/// Whether `addr` is a loopback address (127.0.0.0/8 or ::1).
#[must_use]
pub fn is_loopback(addr: &SocketAddr) -> bool {
    addr.ip().is_loopback()
}

/// Parses `--serve`'s value: `PORT` (on 127.0.0.1), `localhost:PORT`, `IPv4:PORT` or
/// `[IPv6]:PORT`.
///
/// # Errors
///
/// A one-line message naming the accepted forms.
pub fn parse_addr(s: &str) -> Result<SocketAddr, String> {
    let s = s.trim();
    if let Ok(port) = s.parse::<u16>() {
        return Ok(SocketAddr::from(([127, 0, 0, 1], port)));
    }
    if let Some(port) = s.strip_prefix("localhost:") {
        return port
            .parse::<u16>()
            .map(|p| SocketAddr::from(([127, 0, 0, 1], p)))
            .map_err(|_| format!("{port:?} is not a port number"));
    }
    s.parse::<SocketAddr>().map_err(|_| {
        format!("{s:?} is not PORT, localhost:PORT, IP:PORT or [IPv6]:PORT (e.g. 127.0.0.1:8088)")
    })
}

/// The probe radius \[m\] from the snapshot's `probe` parameter (`Sphere { radius: R }` or
/// `Capsule { radius: R, .. }`); 0 when absent.
fn probe_radius(s: &SceneSnapshot) -> f32 {
    s.parameters
        .iter()
        .find(|(k, _)| k == "probe")
        .and_then(|(_, v)| {
            let rest = &v[v.find("radius:")? + "radius:".len()..];
            let end = rest
                .find(|c: char| !(c.is_ascii_digit() || "+-.eE ".contains(c)))
                .unwrap_or(rest.len());
            rest[..end].trim().parse::<f64>().ok()
        })
        .filter(|r| r.is_finite() && *r > 0.0)
        .map_or(0.0, |r| r as f32)
}

fn put_u16(b: &mut Vec<u8>, x: u16) {
    b.extend_from_slice(&x.to_le_bytes());
}
fn put_u32(b: &mut Vec<u8>, x: u32) {
    b.extend_from_slice(&x.to_le_bytes());
}
fn put_u64(b: &mut Vec<u8>, x: u64) {
    b.extend_from_slice(&x.to_le_bytes());
}
fn put_f32(b: &mut Vec<u8>, x: f32) {
    b.extend_from_slice(&x.to_le_bytes());
}
fn put_f64(b: &mut Vec<u8>, x: f64) {
    b.extend_from_slice(&x.to_le_bytes());
}
fn pad4(b: &mut Vec<u8>) {
    while !b.len().is_multiple_of(4) {
        b.push(0);
    }
}
fn preamble(b: &mut Vec<u8>, kind: u16) {
    b.extend_from_slice(&MAGIC);
    put_u16(b, VERSION);
    put_u16(b, kind);
}
fn count(n: usize) -> u32 {
    u32::try_from(n).unwrap_or(u32::MAX)
}
fn norm(v: [f64; 3]) -> f32 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt() as f32
}

/// The rest-mesh message of `s` (docs/view.md, kind 1).
#[must_use]
pub fn encode_rest(s: &SceneSnapshot, hash: u64) -> Vec<u8> {
    let (v, t, a) = (s.positions.len(), s.triangles.len(), s.anchors.len());
    let mut b = Vec::with_capacity(REST_HEADER_BYTES + s.name.len() + 12 * v + 12 * t + 8 * a);
    preamble(&mut b, KIND_REST);
    put_u64(&mut b, hash);
    put_u32(&mut b, count(v));
    put_u32(&mut b, count(t));
    put_u32(&mut b, count(a));
    put_u32(&mut b, count(s.name.len()));
    put_f32(&mut b, probe_radius(s));
    put_u32(&mut b, 0);
    b.extend_from_slice(s.name.as_bytes());
    pad4(&mut b);
    for p in &s.positions {
        for c in p {
            put_f32(&mut b, *c as f32);
        }
    }
    for tri in &s.triangles {
        for i in tri {
            put_u32(&mut b, *i);
        }
    }
    for anchor in &s.anchors {
        put_u32(&mut b, anchor.vertex);
    }
    for anchor in &s.anchors {
        b.push(anchor.kind);
    }
    pad4(&mut b);
    b
}

/// What a frame message carries besides the positions.
#[derive(Debug, Clone, Copy)]
pub struct FrameStamp {
    /// The scene hash.
    pub scene_hash: u64,
    /// The mesh sequence number (as on the `mesh` topic).
    pub sequence: u64,
    /// The anchor frame's sequence number.
    pub anchor_sequence: u64,
    /// The anchor frame's device time \[ns, `CLOCK_MONOTONIC`\].
    pub device_time_ns: u64,
    /// The mesh's publish time \[ns, `CLOCK_MONOTONIC`\].
    pub publish_time_ns: u64,
}

/// The frame message (docs/view.md, kind 2): `positions` (`3V` coordinates), the anchor
/// forces and contact regions of `frame` (its first `anchors` anchors), and `tools`.
#[must_use]
pub fn encode_frame(
    stamp: &FrameStamp,
    positions: impl ExactSizeIterator<Item = f32>,
    frame: &AnchorFrame,
    anchors: usize,
    tools: &[[f64; 3]],
) -> Vec<u8> {
    let floats = positions.len();
    let a = anchors.min(MAX_ANCHORS).min(frame.anchor_count as usize);
    let c = (frame.contact_count as usize).min(MAX_CONTACTS);
    let k = tools.len().min(MAX_TOOLS);
    let mut b = Vec::with_capacity(
        FRAME_HEADER_BYTES + 4 * floats + 4 * a + 12 * k + 4 * CONTACT_FLOATS * c,
    );
    preamble(&mut b, KIND_FRAME);
    put_u64(&mut b, stamp.scene_hash);
    put_u64(&mut b, stamp.sequence);
    put_u64(&mut b, stamp.anchor_sequence);
    put_u64(&mut b, stamp.device_time_ns);
    put_u64(&mut b, stamp.publish_time_ns);
    put_u32(&mut b, count(floats / 3));
    put_u32(&mut b, count(a));
    put_u32(&mut b, count(k));
    put_u32(&mut b, count(c));
    let mut total = [0.0; 3];
    for r in &frame.contacts[..c] {
        for (t, f) in total.iter_mut().zip(r.force) {
            *t += f;
        }
    }
    put_f32(&mut b, norm(total));
    put_u32(&mut b, frame.faults);
    for x in positions.take(floats / 3 * 3) {
        put_f32(&mut b, x);
    }
    for f in &frame.force[..a] {
        put_f32(&mut b, norm(*f));
    }
    for t in &tools[..k] {
        for x in t {
            put_f32(&mut b, *x as f32);
        }
    }
    for r in &frame.contacts[..c] {
        for x in r.point.iter().chain(&r.normal) {
            put_f32(&mut b, *x as f32);
        }
        put_f32(&mut b, r.radius as f32);
        put_f32(&mut b, norm(r.force));
    }
    b
}

/// The status message (docs/view.md, kind 3).
#[must_use]
pub fn encode_status(state: u32, age_s: f64, frames: u64) -> Vec<u8> {
    let mut b = Vec::with_capacity(STATUS_BYTES);
    preamble(&mut b, KIND_STATUS);
    put_u32(&mut b, state);
    put_u32(&mut b, 0);
    put_f64(&mut b, age_s);
    put_u64(&mut b, frames);
    b
}

fn status_of(newest: &Newest) -> Vec<u8> {
    match newest {
        None => encode_status(STATE_WAITING, -1.0, 0),
        Some(f) => {
            let age = f.at.elapsed();
            let state = if age > STALE_AFTER {
                STATE_STALE
            } else {
                STATE_LIVE
            };
            encode_status(state, age.as_secs_f64(), f.sequence + 1)
        }
    }
}

impl ViewFeed {
    /// Binds `addr` and starts the view's server on its own thread.
    ///
    /// # Errors
    ///
    /// [`ServeError`].
    pub fn start(addr: SocketAddr) -> Result<Self, ServeError> {
        let listener =
            std::net::TcpListener::bind(addr).map_err(|cause| ServeError::Bind { addr, cause })?;
        listener
            .set_nonblocking(true)
            .map_err(|cause| ServeError::Bind { addr, cause })?;
        let bound = listener
            .local_addr()
            .map_err(|cause| ServeError::Bind { addr, cause })?;
        let (tx, rx) = watch::channel::<Newest>(None);
        let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
        let rt = tokio::runtime::Builder::new_current_thread()
            .enable_io()
            .enable_time()
            .build()
            .map_err(ServeError::Thread)?;
        let app = Router::new()
            .route("/", get(index))
            .route("/index.html", get(index))
            .route("/view.js", get(view_js))
            .route("/three.bundle.js", get(three_js))
            .route("/three.LICENSE", get(three_license))
            .route("/ws", get(ws))
            .with_state(AppState { rx });
        let _thread = std::thread::Builder::new()
            .name("view".into())
            .spawn(move || {
                rt.block_on(async move {
                    let listener = match tokio::net::TcpListener::from_std(listener) {
                        Ok(l) => l,
                        Err(e) => {
                            tracing::error!("the live view could not listen: {e}");
                            return;
                        }
                    };
                    let shutdown = async move {
                        let _ = stopped.await;
                    };
                    if let Err(e) = axum::serve(listener, app)
                        .with_graceful_shutdown(shutdown)
                        .await
                    {
                        tracing::error!("the live view stopped: {e}");
                    }
                });
            })
            .map_err(ServeError::Thread)?;
        if !is_loopback(&bound) {
            tracing::warn!(
                "the live view listens on {bound}, which is not a loopback address: anyone who can reach it can watch the mesh"
            );
        }
        tracing::info!("live view at http://{bound}/");
        Ok(Self {
            addr: bound,
            tx,
            scenes: Vec::new(),
            device: None,
            device_retry: Instant::now(),
            tools: Vec::with_capacity(MAX_TOOLS),
            last_encode: None,
            stop: Some(stop),
        })
    }

    /// The address the server listens on (the port is the OS's choice when asked for 0).
    #[must_use]
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// A scene snapshot was loaded (or is being built): keeps its rest-mesh message (the
    /// current and the candidate scene, and one more).
    pub fn scene(&mut self, snapshot: &SceneSnapshot, hash: u64) {
        if self.scenes.iter().any(|s| s.hash == hash) {
            return;
        }
        if self.scenes.len() >= 3 {
            let _ = self.scenes.remove(0);
        }
        self.scenes.push(Arc::new(RestScene {
            hash,
            anchors: snapshot.anchors.len(),
            message: Bytes::from(encode_rest(snapshot, hash)),
        }));
    }

    /// A mesh was published: encodes it (unless nobody watches and one was encoded less than
    /// [`IDLE_ENCODE`] ago) and hands it to the clients. `sequence` and `publish_time_ns`
    /// are the `mesh` sample's.
    pub fn frame(
        &mut self,
        node: &Node<S>,
        names: &ServiceNames,
        scene: &DeformedScene,
        frame: &AnchorFrame,
        sequence: u64,
        publish_time_ns: u64,
    ) {
        self.drain_device(node, names);
        let now = Instant::now();
        let watched = self.tx.receiver_count() > 1;
        if !watched && self.last_encode.is_some_and(|t| now - t < IDLE_ENCODE) {
            return;
        }
        let hash = scene.scene_hash();
        let Some(rest) = self.scenes.iter().find(|s| s.hash == hash).cloned() else {
            return;
        };
        let n = scene.vertex_count();
        let stamp = FrameStamp {
            scene_hash: hash,
            sequence,
            anchor_sequence: frame.header.sequence,
            device_time_ns: frame.header.device_time_ns,
            publish_time_ns,
        };
        let message = encode_frame(
            &stamp,
            (0..3 * n).map(|i| scene.position_coordinate(i)),
            frame,
            rest.anchors,
            &self.tools,
        );
        self.last_encode = Some(now);
        let _ = self.tx.send_replace(Some(Arc::new(ViewFrame {
            scene: rest,
            sequence,
            at: now,
            message: Bytes::from(message),
        })));
    }

    /// The worker let go of the server's topics: so does the view (the frames stop; clients
    /// see the status turn stale).
    pub fn release(&mut self) {
        self.device = None;
        self.device_retry = Instant::now() + DEVICE_RETRY;
    }

    /// Drains the `device` topic to its newest valid sample (opening it when missing).
    fn drain_device(&mut self, node: &Node<S>, names: &ServiceNames) {
        if self.device.is_none() {
            if Instant::now() < self.device_retry {
                return;
            }
            self.device_retry = Instant::now() + DEVICE_RETRY;
            let Ok(svc) = service::open::<S, DeviceFrame>(node, names) else {
                return;
            };
            let Ok(sub) = svc.subscriber_builder().create() else {
                return;
            };
            self.device = Some(DeviceLink { _svc: svc, sub });
        }
        let Some(d) = &self.device else { return };
        let mut newest: Option<DeviceFrame> = None;
        loop {
            match d.sub.receive() {
                Ok(Some(s)) => {
                    let f = s.payload();
                    if f.header().check::<DeviceFrame>(None).is_ok()
                        && shm_protocol::range::check_device(f).is_ok()
                    {
                        newest = Some(*f);
                    }
                }
                Ok(None) => break,
                Err(_) => {
                    self.device = None;
                    break;
                }
            }
        }
        if let Some(f) = newest {
            self.tools.clear();
            let k = (f.tool_count as usize).min(MAX_TOOLS);
            self.tools.extend_from_slice(&f.tool_positions[..k]);
        }
    }
}

impl Drop for ViewFeed {
    fn drop(&mut self) {
        if let Some(stop) = self.stop.take() {
            let _ = stop.send(());
        }
    }
}

fn text(content_type: &'static str, body: &'static [u8]) -> Response {
    (
        [
            (header::CONTENT_TYPE, HeaderValue::from_static(content_type)),
            (header::CACHE_CONTROL, HeaderValue::from_static("no-cache")),
        ],
        body,
    )
        .into_response()
}

async fn index() -> Response {
    text("text/html; charset=utf-8", INDEX_HTML.as_bytes())
}
async fn view_js() -> Response {
    text("text/javascript; charset=utf-8", VIEW_JS.as_bytes())
}
async fn three_js() -> Response {
    text("text/javascript; charset=utf-8", THREE_BUNDLE_JS)
}
async fn three_license() -> Response {
    text("text/plain; charset=utf-8", THREE_LICENSE.as_bytes())
}

/// Whether a WebSocket request may connect: no `Origin` (not a browser) or the origin of
/// this very server (`http://<Host>`).
fn origin_allowed(headers: &HeaderMap) -> bool {
    let Some(origin) = headers.get(header::ORIGIN) else {
        return true;
    };
    let (Ok(origin), Some(Ok(host))) = (
        origin.to_str(),
        headers.get(header::HOST).map(HeaderValue::to_str),
    ) else {
        return false;
    };
    origin.strip_prefix("http://") == Some(host)
}

async fn ws(ws: WebSocketUpgrade, headers: HeaderMap, State(state): State<AppState>) -> Response {
    if !origin_allowed(&headers) {
        return (
            StatusCode::FORBIDDEN,
            "the live view's stream is only for its own page\n",
        )
            .into_response();
    }
    ws.on_upgrade(move |socket| stream(socket, state.rx))
}

/// One client: the rest mesh whenever the scene changes, the newest frame whenever one is
/// new, a status every [`STATUS_PERIOD`]; ends when the client or the worker goes.
async fn stream(mut socket: WebSocket, mut rx: watch::Receiver<Newest>) {
    let mut sent_scene: Option<u64> = None;
    let mut sent_frame: Option<u64> = None;
    let mut status = tokio::time::interval(STATUS_PERIOD);
    status.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
    loop {
        let newest = rx.borrow_and_update().clone();
        if let Some(f) = newest {
            if sent_scene != Some(f.scene.hash) {
                if socket
                    .send(Message::Binary(f.scene.message.clone()))
                    .await
                    .is_err()
                {
                    return;
                }
                sent_scene = Some(f.scene.hash);
                sent_frame = None;
            }
            if sent_frame != Some(f.sequence) {
                if socket
                    .send(Message::Binary(f.message.clone()))
                    .await
                    .is_err()
                {
                    return;
                }
                sent_frame = Some(f.sequence);
            }
        }
        tokio::select! {
            changed = rx.changed() => {
                if changed.is_err() {
                    let _ = socket.send(Message::Close(None)).await;
                    return;
                }
            }
            _ = status.tick() => {
                let message = status_of(&rx.borrow());
                if socket.send(Message::Binary(Bytes::from(message))).await.is_err() {
                    return;
                }
            }
            incoming = socket.recv() => match incoming {
                None | Some(Err(_) | Ok(Message::Close(_))) => return,
                Some(Ok(_)) => {}
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn u32_at(b: &[u8], at: usize) -> u32 {
        u32::from_le_bytes(b[at..at + 4].try_into().unwrap())
    }
    fn u64_at(b: &[u8], at: usize) -> u64 {
        u64::from_le_bytes(b[at..at + 8].try_into().unwrap())
    }
    fn f32_at(b: &[u8], at: usize) -> f32 {
        f32::from_le_bytes(b[at..at + 4].try_into().unwrap())
    }

    #[test]
    fn addresses_parse_and_loopback_is_told_apart() {
        assert_eq!(
            parse_addr("8088").unwrap(),
            "127.0.0.1:8088".parse().unwrap()
        );
        assert_eq!(
            parse_addr("localhost:0").unwrap(),
            "127.0.0.1:0".parse().unwrap()
        );
        assert_eq!(parse_addr("[::1]:9").unwrap(), "[::1]:9".parse().unwrap());
        assert!(parse_addr("example.org:80").is_err());
        assert!(parse_addr("127.0.0.1").is_err());
        assert!(is_loopback(&parse_addr("127.0.0.2:1").unwrap()));
        assert!(is_loopback(&parse_addr("[::1]:1").unwrap()));
        assert!(!is_loopback(&parse_addr("0.0.0.0:1").unwrap()));
        assert!(!is_loopback(&parse_addr("192.0.2.1:1").unwrap()));
    }

    #[test]
    fn origin_check_accepts_own_page_and_clients_without_origin_only() {
        let mut h = HeaderMap::new();
        assert!(origin_allowed(&h));
        h.insert(header::HOST, HeaderValue::from_static("127.0.0.1:8088"));
        h.insert(
            header::ORIGIN,
            HeaderValue::from_static("http://127.0.0.1:8088"),
        );
        assert!(origin_allowed(&h));
        h.insert(
            header::ORIGIN,
            HeaderValue::from_static("http://evil.example"),
        );
        assert!(!origin_allowed(&h));
        h.remove(header::HOST);
        assert!(!origin_allowed(&h));
    }

    #[test]
    fn rest_message_layout_matches_the_docs() {
        let s = crate::scene::ring_snapshot(12, 6).unwrap();
        let b = encode_rest(&s, 0xabcd);
        assert_eq!(&b[..4], b"BSKV");
        assert_eq!(
            u32_at(&b, 4),
            u32::from(VERSION) | (u32::from(KIND_REST) << 16)
        );
        assert_eq!(u64_at(&b, 8), 0xabcd);
        let (v, t, a, l) = (
            u32_at(&b, 16) as usize,
            u32_at(&b, 20) as usize,
            u32_at(&b, 24) as usize,
            u32_at(&b, 28) as usize,
        );
        assert_eq!(
            (v, t, a, l),
            (
                s.positions.len(),
                s.triangles.len(),
                s.anchors.len(),
                s.name.len()
            )
        );
        let mut at = REST_HEADER_BYTES + l.next_multiple_of(4);
        assert_eq!(
            &b[REST_HEADER_BYTES..REST_HEADER_BYTES + l],
            s.name.as_bytes()
        );
        assert_eq!(f32_at(&b, at + 12), s.positions[1][0] as f32);
        at += 12 * v;
        assert_eq!(u32_at(&b, at + 4 * 3 * (t - 1) + 8), s.triangles[t - 1][2]);
        at += 12 * t;
        assert_eq!(u32_at(&b, at), s.anchors[0].vertex);
        at += 4 * a;
        assert_eq!(b[at + a - 1], s.anchors[a - 1].kind);
        assert_eq!(b.len(), (at + a).next_multiple_of(4));
    }

    #[test]
    fn frame_message_layout_matches_the_docs() {
        let mut f = AnchorFrame {
            anchor_count: 3,
            contact_count: 2,
            faults: 5,
            ..AnchorFrame::default()
        };
        f.header.sequence = 77;
        f.force[1] = [3.0, 4.0, 0.0];
        f.contacts[0].force = [0.0, 0.0, -1.0];
        f.contacts[1].force = [0.0, 0.0, -2.0];
        f.contacts[1].radius = 0.25;
        f.contacts[1].point = [1.0, 2.0, 3.0];
        let stamp = FrameStamp {
            scene_hash: 9,
            sequence: 41,
            anchor_sequence: 77,
            device_time_ns: 1000,
            publish_time_ns: 2000,
        };
        let positions = [0.5f32, 1.5, 2.5, 3.5, 4.5, 5.5];
        let tools = [[0.1, 0.2, 0.3]];
        // the scene has 2 anchors, the frame 3: the scene's count wins
        let b = encode_frame(&stamp, positions.iter().copied(), &f, 2, &tools);
        assert_eq!(
            u32_at(&b, 4),
            u32::from(VERSION) | (u32::from(KIND_FRAME) << 16)
        );
        assert_eq!(
            [
                u64_at(&b, 8),
                u64_at(&b, 16),
                u64_at(&b, 24),
                u64_at(&b, 32),
                u64_at(&b, 40)
            ],
            [9, 41, 77, 1000, 2000]
        );
        assert_eq!(
            [
                u32_at(&b, 48),
                u32_at(&b, 52),
                u32_at(&b, 56),
                u32_at(&b, 60)
            ],
            [2, 2, 1, 2]
        );
        assert_eq!(f32_at(&b, 64), 3.0);
        assert_eq!(u32_at(&b, 68), 5);
        let mut at = FRAME_HEADER_BYTES;
        assert_eq!(f32_at(&b, at + 20), 5.5);
        at += 24;
        assert_eq!([f32_at(&b, at), f32_at(&b, at + 4)], [0.0, 5.0]);
        at += 8;
        assert_eq!(f32_at(&b, at + 8), 0.3);
        at += 12;
        at += 4 * CONTACT_FLOATS;
        assert_eq!(f32_at(&b, at), 1.0);
        assert_eq!(f32_at(&b, at + 24), 0.25);
        assert_eq!(f32_at(&b, at + 28), 2.0);
        assert_eq!(b.len(), at + 4 * CONTACT_FLOATS);
    }

    #[test]
    fn status_message_layout_and_states() {
        let b = encode_status(STATE_STALE, 1.5, 12);
        assert_eq!(b.len(), STATUS_BYTES);
        assert_eq!(
            u32_at(&b, 4),
            u32::from(VERSION) | (u32::from(KIND_STATUS) << 16)
        );
        assert_eq!(u32_at(&b, 8), STATE_STALE);
        assert_eq!(f64::from_le_bytes(b[16..24].try_into().unwrap()), 1.5);
        assert_eq!(u64_at(&b, 24), 12);
        assert_eq!(u32_at(&status_of(&None), 8), STATE_WAITING);
    }

    #[test]
    fn probe_radius_is_read_from_the_snapshot_parameters() {
        let mut s = crate::scene::ring_snapshot(12, 6).unwrap();
        s.parameters = vec![("probe".into(), "Sphere { radius: 0.005 }".into())];
        assert_eq!(probe_radius(&s), 0.005);
        s.parameters = vec![(
            "probe".into(),
            "Capsule { radius: 8e-3, half_length: 0.01 }".into(),
        )];
        assert_eq!(probe_radius(&s), 0.008);
        s.parameters = vec![("probe".into(), "Sphere { radius: -1 }".into())];
        assert_eq!(probe_radius(&s), 0.0);
        s.parameters.clear();
        assert_eq!(probe_radius(&s), 0.0);
    }
}
