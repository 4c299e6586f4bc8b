//! The worker loop: a tokio task at graphics rate over iceoryx2 `ipc_threadsafe` ports.
//!
//! ```text
//! every 1/fps \[s\] (tokio interval, MissedTickBehavior::Skip):
//!   Idle          -> every 100 ms try to open `scene`; a subscriber gets the history sample
//!   AwaitingScene -> scene sample? decode, rebuild (blocking pool), open `anchors` -> Live
//!                    nothing for stale_ms -> release the ports -> Idle
//!   Live          -> new scene sample with another hash? rebuild
//!                    drain `anchors` to the newest frame (older ones are dropped: skip ahead)
//!                    new frame? interpolate every vertex, publish on `mesh`, maybe export
//!                    no frame for stale_ms? say so once, keep the last shape (in memory),
//!                    release every port (mesh too), clean up dead nodes -> Idle
//!                    (at once, 50 ms after the last frame, when no publisher is left on
//!                    `anchors`: the server exited cleanly)
//! ```
//!
//! Restart detection: a frame from another publisher (`sample.origin()`), a sequence number
//! below the last one, or a switch to another scene each count as a server restart.
//!
//! A second scene on the topic (another hash; a restarted server, a replay, or a stray
//! publisher) is rebuilt *beside* the current one (on the blocking pool, one build at a
//! time, so the frames keep coming meanwhile) and adopted only when the anchor frames carry
//! its hash. Until then the current scene and the frames that match it stay in use, so
//! a snapshot nobody drives never makes the worker reject the real frames. The two scenes
//! swap roles whenever the frames switch; frames of any third hash are rejected (counted).
//!
//! What the worker reads is checked before use (issue 12): a scene sample of another
//! protocol or layout, over `MAX_SCENE_BLOB_BYTES`, with a
//! `blob_len` that disagrees with its payload or a blob that does not decode within its own
//! length is skipped, counted (`rejected_scenes`) and logged once; a frame whose interpolated
//! shape is not finite in `f32` (huge or non-finite displacements) is dropped, the in-memory
//! shape reset to rest, counted (`non_finite_frames`) and logged once; a frame with a count or
//! value out of its physical range (`shm_protocol::range`) is never used, counted
//! (`out_of_range_frames`) and logged once; export file names keep
//! only `[A-Za-z0-9._-]` of the snapshot's name (`export::file_stem`).
//!
//! `skipped` counts graphics deadlines the worker missed because a frame took longer than
//! the period (it then continues with the newest anchor frame, never with a backlog). The
//! anchor frames the server publishes between two graphics frames are not "skipped": the
//! worker only ever wants the newest.
//!
//! Latency: `mesh.header.publish_time_ns - anchor.header.device_time_ns` (both
//! `CLOCK_MONOTONIC`) per published mesh, in an hdrhistogram \[µs\]; frames whose device time
//! is 0 (not stamped) are not counted.
//!
//! The worker never blocks the server: it only reads, and every topic uses safe overflow.
use std::path::PathBuf;
use std::time::{Duration, Instant};

use hdrhistogram::Histogram;
use iceoryx2::identifiers::UniquePublisherId;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::PortFactory as _;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory;
use shm_protocol::service::{self, ServiceCreateError, ServiceOpenError};
use shm_protocol::{
    AnchorFrame, Header, MAX_SCENE_BLOB_BYTES, MeshHeader, SceneHeader, SceneSnapshot, ServiceNames,
};

use crate::clock::monotonic_ns;
use crate::export::{self, ExportFormat, MeshExportError};
use crate::scene::DeformedScene;

type S = ipc_threadsafe::Service;

/// How often the worker retries opening the scene while no server is up.
const RETRY: Duration = Duration::from_millis(100);
/// With no anchor frame for this long and no publisher left on `anchors`, the server has
/// exited (cleanly) and the worker lets go at once instead of waiting for `--stale-ms`.
const STOPPED_AFTER: Duration = Duration::from_millis(50);

/// Lowest graphics rate \[Hz\] (a frame every 1000 s); below it the period is absurd.
pub const MIN_FPS: f64 = 1e-3;
/// Highest graphics rate \[Hz\].
pub const MAX_FPS: f64 = 10_000.0;
/// Longest `--duration-s` \[s\] (11.6 days).
pub const MAX_DURATION_S: f64 = 1e6;

/// Exporting deformed meshes to files.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ExportParameters {
    /// Directory the files go to (must exist).
    pub dir: PathBuf,
    /// Export every N-th published frame (N >= 1; 1 = every frame).
    pub every: u64,
    /// File format.
    pub format: ExportFormat,
}

/// Everything the worker loop needs.
#[derive(Debug, Clone, PartialEq)]
pub struct WorkerParameters {
    /// The namespace (`<prefix>/<scene>/...`).
    pub names: ServiceNames,
    /// Graphics rate \[Hz\]. Default 60 (a display's refresh rate).
    pub fps: f64,
    /// No anchor frame for this long means the server is gone. Default 500 ms: 500 missed
    /// ticks at 1 kHz, far above any scheduling hiccup seen on the build machines (< 20 ms).
    pub stale: Duration,
    /// Optional mesh export.
    pub export: Option<ExportParameters>,
    /// Stop after this long (None = until a signal).
    pub duration: Option<Duration>,
    /// The iceoryx2 node name.
    pub node_name: String,
    /// Serve the live view on this address (`--serve`; `crate::serve`). None = no view.
    pub serve: Option<std::net::SocketAddr>,
}

impl WorkerParameters {
    /// Defaults for a namespace: 60 Hz, stale after 500 ms, no export, no time limit.
    pub fn new(names: ServiceNames) -> Self {
        Self {
            names,
            fps: 60.0,
            stale: Duration::from_millis(500),
            export: None,
            duration: None,
            node_name: "mesh_worker".to_owned(),
            serve: None,
        }
    }
}

/// What a run did; printed at the end (one JSON object with `--json`).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct WorkerSummary {
    /// Meshes published.
    pub frames: u64,
    /// Graphics deadlines missed (module docs).
    pub skipped: u64,
    /// Achieved publish rate over the run \[Hz\] (0 with fewer than 2 frames).
    pub fps: f64,
    /// End-to-end latency device sample -> mesh publish, median \[µs\].
    pub latency_p50_us: u64,
    /// 99th percentile \[µs\].
    pub latency_p99_us: u64,
    /// Maximum \[µs\].
    pub latency_max_us: u64,
    /// Frames that contributed to the latency figures.
    pub latency_samples: u64,
    /// Scenes rebuilt from a snapshot.
    pub scenes_loaded: u64,
    /// Server restarts detected (new publisher, sequence reset or new scene hash).
    pub restarts: u64,
    /// Times the server went stale (no frame for the stale time) or stopped (no publisher).
    pub stale_events: u64,
    /// Dead iceoryx2 nodes cleaned up.
    pub dead_nodes_cleaned: u64,
    /// Anchor frames rejected (other scene, version or layout).
    pub rejected_frames: u64,
    /// Scene samples rejected (other version or layout, too large, inconsistent length,
    /// undecodable).
    pub rejected_scenes: u64,
    /// Frames dropped because their interpolated shape was not finite in `f32`.
    pub non_finite_frames: u64,
    /// Anchor frames rejected because a count or value was out of its physical range
    /// (`shm_protocol::range`: non-finite, a displacement over 1 m, a negative depth, ...).
    pub out_of_range_frames: u64,
    /// Subscriber slots refused (other readers held them all); the worker retried.
    pub port_refusals: u64,
    /// Files exported.
    pub exported: u64,
    /// Vertices of the current scene (0 if none was loaded).
    pub vertices: usize,
    /// Largest vertex displacement of the last frame \[m\].
    pub max_displacement_m: f64,
}

/// Why the worker stopped with an error.
#[derive(Debug, thiserror::Error)]
pub enum WorkerRunError {
    /// A parameter is out of range. Fix: see the message.
    #[error("{0}")]
    BadParameter(String),
    /// The iceoryx2 node could not be created. Fix: `/dev/shm` and `/tmp/iceoryx2` must be
    /// writable by this user.
    #[error("could not create the iceoryx2 node: {0}; check /dev/shm and /tmp/iceoryx2")]
    Node(String),
    /// The `mesh` service could not be opened or created. Fix: see the inner error.
    #[error("could not open the mesh topic: {0}")]
    MeshOpen(#[from] ServiceOpenError),
    /// The `mesh` service could not be created. Fix: see the inner error.
    #[error("could not create the mesh topic: {0}")]
    MeshCreate(#[from] ServiceCreateError),
    /// A port could not be created or used. Fix: see the cause (too many ports: stop other
    /// workers of this scene).
    #[error("iceoryx2 port failure on {what}: {cause}")]
    Port {
        /// Which port.
        what: &'static str,
        /// iceoryx2's error.
        cause: String,
    },
    /// An exported file could not be written. Fix: see the inner error.
    #[error(transparent)]
    Export(#[from] MeshExportError),
    /// The live view could not start (`--serve`). Fix: see the inner error.
    #[error(transparent)]
    Serve(#[from] crate::serve::ServeError),
}

fn port_err(what: &'static str) -> impl FnOnce(&dyn core::fmt::Debug) -> WorkerRunError {
    move |e| WorkerRunError::Port {
        what,
        cause: format!("{e:?}"),
    }
}

enum Link {
    Idle {
        next_try: Instant,
    },
    AwaitingScene {
        scene: SceneLink,
        since: Instant,
    },
    Live {
        scene: SceneLink,
        anchors_svc: PortFactory<S, AnchorFrame, ()>,
        anchors: Subscriber<S, AnchorFrame, ()>,
        last_data: Instant,
        origin: Option<UniquePublisherId>,
        last_sequence: Option<u64>,
    },
}

struct SceneLink {
    _svc: PortFactory<S, [u8], SceneHeader>,
    sub: Subscriber<S, [u8], SceneHeader>,
}

/// A scene rebuilt on the blocking pool while the worker is live.
struct Build {
    hash: u64,
    started: Instant,
    task: tokio::task::JoinHandle<Result<DeformedScene, crate::SceneRebuildError>>,
}

struct MeshLink {
    _svc: PortFactory<S, [f32], MeshHeader>,
    publisher: Publisher<S, [f32], MeshHeader>,
}

struct Worker {
    p: WorkerParameters,
    node: Node<S>,
    link: Link,
    mesh: Option<MeshLink>,
    scene: Option<DeformedScene>,
    /// A second scene seen on the topic, adopted when the frames carry its hash (module docs).
    candidate: Option<DeformedScene>,
    /// The candidate being rebuilt while live, and the newest snapshot waiting for its turn.
    building: Option<Build>,
    queued: Option<(SceneSnapshot, u64)>,
    frame: AnchorFrame,
    export_buf: Vec<f32>,
    latency: Histogram<u64>,
    summary: WorkerSummary,
    mesh_sequence: u64,
    /// A refused subscriber slot was reported (reset when the worker goes live).
    port_refused_said: bool,
    /// The scene loaded in `AwaitingScene` whose `go_live` still has to succeed.
    ready_hash: Option<u64>,
    first_publish: Option<Instant>,
    last_publish: Option<Instant>,
    /// The live view (`--serve`), fed each published frame.
    view: Option<crate::serve::ViewFeed>,
}

/// Runs the worker until `shutdown` resolves or the duration ends.
///
/// # Errors
///
/// [`WorkerRunError`]: bad parameters, no iceoryx2 node, no mesh topic, a port failure or
/// an export failure. A missing, stale or restarting server is not an error.
pub async fn run(
    p: WorkerParameters,
    shutdown: impl Future<Output = ()> + Send,
) -> Result<WorkerSummary, WorkerRunError> {
    if !(p.fps.is_finite() && (MIN_FPS..=MAX_FPS).contains(&p.fps)) {
        return Err(WorkerRunError::BadParameter(format!(
            "--fps {} is outside [{MIN_FPS}, {MAX_FPS}] Hz",
            p.fps
        )));
    }
    if p.duration.is_some_and(|d| d.as_secs_f64() > MAX_DURATION_S) {
        return Err(WorkerRunError::BadParameter(format!(
            "--duration-s is above {MAX_DURATION_S:e} s"
        )));
    }
    if p.stale.is_zero() {
        return Err(WorkerRunError::BadParameter(
            "--stale-ms must be at least 1".to_owned(),
        ));
    }
    if let Some(e) = &p.export {
        if e.every == 0 {
            return Err(WorkerRunError::BadParameter(
                "--export-every must be at least 1".to_owned(),
            ));
        }
        if !e.dir.is_dir() {
            return Err(WorkerRunError::BadParameter(format!(
                "--export-dir {} is not a directory; create it first",
                e.dir.display()
            )));
        }
    }
    let name = NodeName::new(&p.node_name).map_err(|e| WorkerRunError::Node(format!("{e:?}")))?;
    let node = NodeBuilder::new()
        .name(&name)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<S>()
        .map_err(|e| WorkerRunError::Node(format!("{e:?}")))?;
    // A worker killed earlier may have left its node behind; its mesh publisher would hold
    // one of the topic's two publisher slots.
    let cleaned = node.try_cleanup_dead_nodes();
    let view = p.serve.map(crate::serve::ViewFeed::start).transpose()?;
    let period = Duration::from_secs_f64(1.0 / p.fps);
    let end = p.duration.and_then(|d| Instant::now().checked_add(d));
    let mut w = Worker {
        node,
        link: Link::Idle {
            next_try: Instant::now(),
        },
        mesh: None,
        scene: None,
        candidate: None,
        building: None,
        queued: None,
        frame: AnchorFrame::default(),
        export_buf: Vec::new(),
        latency: Histogram::new_with_bounds(1, 60_000_000, 3)
            .map_err(|e| WorkerRunError::BadParameter(format!("{e:?}")))?,
        summary: WorkerSummary {
            frames: 0,
            skipped: 0,
            fps: 0.0,
            latency_p50_us: 0,
            latency_p99_us: 0,
            latency_max_us: 0,
            latency_samples: 0,
            scenes_loaded: 0,
            restarts: 0,
            stale_events: 0,
            dead_nodes_cleaned: cleaned.cleanups,
            rejected_frames: 0,
            rejected_scenes: 0,
            non_finite_frames: 0,
            out_of_range_frames: 0,
            port_refusals: 0,
            exported: 0,
            vertices: 0,
            max_displacement_m: 0.0,
        },
        mesh_sequence: 0,
        port_refused_said: false,
        ready_hash: None,
        first_publish: None,
        last_publish: None,
        view,
        p,
    };
    tracing::info!(
        "waiting for the server on {}",
        w.p.names.name(shm_protocol::Topic::Scene)
    );
    let mut ticker = tokio::time::interval(period);
    ticker.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
    let mut previous: Option<tokio::time::Instant> = None;
    let shutdown = core::pin::pin!(shutdown);
    let mut shutdown = shutdown;
    loop {
        tokio::select! {
            biased;
            () = &mut shutdown => break,
            t = ticker.tick() => {
                if let Some(prev) = previous {
                    let periods = (t - prev).as_secs_f64() / period.as_secs_f64();
                    let missed = periods.round() as u64;
                    w.summary.skipped += missed.saturating_sub(1);
                }
                previous = Some(t);
                w.tick().await?;
            }
        }
        if end.is_some_and(|e| Instant::now() >= e) {
            break;
        }
    }
    Ok(w.finish())
}

impl Worker {
    async fn tick(&mut self) -> Result<(), WorkerRunError> {
        let now = Instant::now();
        match &mut self.link {
            Link::Idle { next_try } => {
                if now >= *next_try {
                    self.link = match self.open_scene() {
                        Some(scene) => Link::AwaitingScene { scene, since: now },
                        None => Link::Idle {
                            next_try: now + RETRY,
                        },
                    };
                }
                Ok(())
            }
            Link::AwaitingScene { scene, since } => {
                let since = *since;
                match Self::receive_scene(&scene.sub, &mut self.summary.rejected_scenes) {
                    Some((snapshot, hash)) => {
                        self.load(snapshot, hash).await;
                        if self.has_scene(hash) {
                            self.go_live()?;
                        }
                    }
                    None if now - since > self.p.stale => {
                        // A service without a live publisher (a dead server's leftovers):
                        // let go of it so a new server can create it, then try again.
                        self.release("no scene snapshot arrived");
                    }
                    // The service of a server that has just stopped cleanly (no publisher
                    // left): let go at once rather than after the stale time, or a server
                    // restarted meanwhile would find it still held and its new scene unseen.
                    None if now - since > 2 * RETRY
                        && scene._svc.dynamic_config().number_of_publishers() == 0 =>
                    {
                        self.release("the scene topic has no publisher");
                    }
                    // the scene is loaded but a subscriber slot was refused: retry each tick
                    None if self.ready_hash.is_some_and(|h| self.has_scene(h)) => {
                        self.go_live()?;
                    }
                    None => {}
                }
                Ok(())
            }
            Link::Live { .. } => self.live_tick(now).await,
        }
    }

    fn open_scene(&mut self) -> Option<SceneLink> {
        let svc = match service::open_scene::<S>(&self.node, &self.p.names) {
            Ok(svc) => svc,
            Err(ServiceOpenError::NotFound { .. }) => return None,
            Err(e) => {
                tracing::warn!("{e}");
                return None;
            }
        };
        match svc.subscriber_builder().create() {
            Ok(sub) => Some(SceneLink { _svc: svc, sub }),
            Err(e) => {
                self.port_refused("scene", &e);
                None
            }
        }
    }

    /// A subscriber slot was refused (other readers hold them all): counted, said once per
    /// episode, retried later; never a reason to exit.
    fn port_refused(&mut self, topic: &str, e: &dyn core::fmt::Debug) {
        self.summary.port_refusals += 1;
        if !self.port_refused_said {
            self.port_refused_said = true;
            tracing::warn!(
                "could not subscribe to the {topic} topic ({e:?}): its subscriber slots are taken by other readers; retrying (counted in port_refusals)"
            );
        }
    }

    /// The newest valid snapshot on the topic; invalid samples are counted in `rejected` and
    /// the first one is logged (module docs).
    fn receive_scene(
        sub: &Subscriber<S, [u8], SceneHeader>,
        rejected: &mut u64,
    ) -> Option<(SceneSnapshot, u64)> {
        let mut newest = None;
        while let Ok(Some(s)) = sub.receive() {
            let h = *s.user_header();
            let len = s.payload().len();
            let checked = match h.header.check::<SceneHeader>(None) {
                Err(e) => Err(e.to_string()),
                Ok(()) if len > MAX_SCENE_BLOB_BYTES => Err(format!(
                    "a blob of {len} bytes (at most {MAX_SCENE_BLOB_BYTES})"
                )),
                Ok(()) if h.blob_len != len as u64 => Err(format!(
                    "the header says {} blob bytes, the sample holds {len}",
                    h.blob_len
                )),
                Ok(()) => SceneSnapshot::decode(s.payload(), h.header.scene_hash)
                    .map_err(|e| e.to_string()),
            };
            match checked {
                Ok(snapshot) => newest = Some((snapshot, h.header.scene_hash)),
                Err(e) => {
                    *rejected += 1;
                    if *rejected == 1 {
                        tracing::warn!(
                            "scene sample rejected: {e} (such samples are counted in rejected_scenes; said once)"
                        );
                    }
                }
            }
        }
        newest
    }

    /// Whether the current or the candidate scene has `hash`.
    fn has_scene(&self, hash: u64) -> bool {
        [&self.scene, &self.candidate]
            .iter()
            .any(|s| s.as_ref().map(DeformedScene::scene_hash) == Some(hash))
    }

    /// Rebuilds the scene unless it is already loaded (same hash).
    /// A first scene becomes the current one; a later one with another hash becomes the
    /// candidate (module docs).
    async fn load(&mut self, snapshot: SceneSnapshot, hash: u64) {
        if self.has_scene(hash) {
            tracing::info!("scene {:#018x} unchanged; keeping the weights", hash);
            return;
        }
        if let Some(v) = &mut self.view {
            v.scene(&snapshot, hash);
        }
        let started = Instant::now();
        let built =
            tokio::task::spawn_blocking(move || DeformedScene::new(&snapshot, hash, None)).await;
        self.loaded(built, hash, started);
    }

    fn loaded(
        &mut self,
        built: Result<Result<DeformedScene, crate::SceneRebuildError>, tokio::task::JoinError>,
        hash: u64,
        started: Instant,
    ) {
        match built {
            Ok(Ok(scene)) => {
                tracing::info!(
                    "loaded scene {:?} ({:#018x}): {} vertices, weights in {:.0} ms",
                    scene.name(),
                    hash,
                    scene.vertex_count(),
                    started.elapsed().as_secs_f64() * 1e3
                );
                self.summary.scenes_loaded += 1;
                if self.scene.is_none() {
                    self.adopt(scene);
                } else {
                    tracing::info!(
                        "a second scene ({hash:#018x}) is on the topic; the worker keeps the current one until anchor frames carry the new hash"
                    );
                    self.candidate = Some(scene);
                }
            }
            Ok(Err(e)) => tracing::error!("could not rebuild the scene: {e}"),
            Err(e) => tracing::error!("scene rebuild task failed: {e}"),
        }
    }

    /// While live, a new snapshot is rebuilt on the blocking pool without holding up the
    /// frames; one build at a time, the newest snapshot waiting (older waiting ones are
    /// dropped), so a publisher that keeps sending new scenes costs one build at a time.
    fn build_in_background(&mut self, snapshot: SceneSnapshot, hash: u64) {
        if self.has_scene(hash) || self.building.as_ref().is_some_and(|b| b.hash == hash) {
            return;
        }
        if let Some(v) = &mut self.view {
            v.scene(&snapshot, hash);
        }
        if self.building.is_some() {
            self.queued = Some((snapshot, hash));
            return;
        }
        tracing::info!("new scene snapshot {hash:#018x}: rebuilding beside the current one");
        self.building = Some(Build {
            hash,
            started: Instant::now(),
            task: tokio::task::spawn_blocking(move || DeformedScene::new(&snapshot, hash, None)),
        });
    }

    /// Takes a finished background build (module docs) and starts the queued one.
    async fn poll_build(&mut self) {
        if !self.building.as_ref().is_some_and(|b| b.task.is_finished()) {
            return;
        }
        if let Some(b) = self.building.take() {
            let built = b.task.await;
            if !self.has_scene(b.hash) {
                self.loaded(built, b.hash, b.started);
            }
        }
        if let Some((snapshot, hash)) = self.queued.take() {
            self.build_in_background(snapshot, hash);
        }
    }

    /// Makes `scene` the current one (sizing the export buffer).
    fn adopt(&mut self, scene: DeformedScene) {
        self.summary.vertices = scene.vertex_count();
        self.export_buf = vec![0.0; 3 * scene.vertex_count()];
        self.scene = Some(scene);
    }

    /// The anchor frames switched to the candidate's hash: it becomes current, the old
    /// current becomes the candidate.
    fn switch_scene(&mut self) {
        if let Some(next) = self.candidate.take() {
            tracing::info!(
                "anchor frames carry scene {:#018x}: switched to it",
                next.scene_hash()
            );
            self.summary.restarts += 1;
            self.candidate = self.scene.take();
            self.adopt(next);
        }
    }

    fn go_live(&mut self) -> Result<(), WorkerRunError> {
        let Link::AwaitingScene { .. } = &self.link else {
            return Ok(());
        };
        let anchors_svc = match service::open::<S, AnchorFrame>(&self.node, &self.p.names) {
            Ok(s) => s,
            Err(e) => {
                tracing::warn!("{e}");
                return Ok(());
            }
        };
        let anchors = match anchors_svc.subscriber_builder().create() {
            Ok(a) => a,
            Err(e) => {
                self.port_refused("anchors", &e);
                self.ready_hash = self.scene.as_ref().map(DeformedScene::scene_hash);
                return Ok(());
            }
        };
        self.ensure_mesh()?;
        self.port_refused_said = false;
        self.ready_hash = None;
        let old = core::mem::replace(
            &mut self.link,
            Link::Idle {
                next_try: Instant::now(),
            },
        );
        if let Link::AwaitingScene { scene, .. } = old {
            self.link = Link::Live {
                scene,
                anchors_svc,
                anchors,
                last_data: Instant::now(),
                origin: None,
                last_sequence: None,
            };
        }
        Ok(())
    }

    fn ensure_mesh(&mut self) -> Result<(), WorkerRunError> {
        if self.mesh.is_some() {
            return Ok(());
        }
        let svc = match service::open_mesh::<S>(&self.node, &self.p.names) {
            Ok(s) => s,
            Err(ServiceOpenError::NotFound { .. }) => {
                match service::create_mesh::<S>(&self.node, &self.p.names) {
                    Ok(s) => s,
                    Err(ServiceCreateError::AlreadyServed { .. }) => {
                        service::open_mesh::<S>(&self.node, &self.p.names)?
                    }
                    Err(e) => return Err(e.into()),
                }
            }
            Err(e) => return Err(e.into()),
        };
        let len = 3 * self.summary.vertices.max(1);
        let publisher = svc
            .publisher_builder()
            .initial_max_slice_len(len)
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .create()
            .map_err(|e| port_err("mesh publisher")(&e))?;
        self.mesh = Some(MeshLink {
            _svc: svc,
            publisher,
        });
        Ok(())
    }

    async fn live_tick(&mut self, now: Instant) -> Result<(), WorkerRunError> {
        // 1. a new scene snapshot (server restarted with another scene)?
        let update = match &self.link {
            Link::Live { scene, .. } => {
                Self::receive_scene(&scene.sub, &mut self.summary.rejected_scenes)
            }
            _ => None,
        };
        if let Some((snapshot, hash)) = update {
            self.build_in_background(snapshot, hash);
        }
        self.poll_build().await;
        let Some(scene_hash) = self.scene.as_ref().map(DeformedScene::scene_hash) else {
            return Ok(());
        };
        let other_hash = self.candidate.as_ref().map(DeformedScene::scene_hash);
        // 2. drain the anchors to the newest frame (of the current or the candidate scene).
        let mut got = false;
        let mut restarted = false;
        let (mut active, mut switched) = (scene_hash, false);
        if let Link::Live {
            anchors,
            anchors_svc,
            last_data,
            origin,
            last_sequence,
            ..
        } = &mut self.link
        {
            loop {
                let sample = match anchors.receive() {
                    Ok(Some(s)) => s,
                    Ok(None) => break,
                    Err(e) => return Err(port_err("anchors subscriber")(&e)),
                };
                *last_data = now;
                let f = sample.payload();
                if f.header.check::<AnchorFrame>(None).is_err() {
                    self.summary.rejected_frames += 1;
                    continue;
                }
                if let Err(e) = shm_protocol::range::check_anchors(f) {
                    self.summary.out_of_range_frames += 1;
                    if self.summary.out_of_range_frames == 1 {
                        tracing::warn!(
                            "anchor frame {} rejected: {e} (such frames are counted in out_of_range_frames and never used; said once)",
                            f.header.sequence
                        );
                    }
                    continue;
                }
                let hash = f.header.scene_hash;
                if hash != active {
                    let other = if switched {
                        Some(scene_hash)
                    } else {
                        other_hash
                    };
                    if other != Some(hash) {
                        self.summary.rejected_frames += 1;
                        continue;
                    }
                    active = hash;
                    switched = !switched;
                }
                let o = sample.origin();
                let seq = f.header.sequence;
                if origin.is_some_and(|x| x != o) || last_sequence.is_some_and(|s| seq < s) {
                    restarted = true;
                }
                *origin = Some(o);
                *last_sequence = Some(seq);
                self.frame = *f;
                got = true;
            }
            // A server that exited cleanly has removed its publisher: no need to wait for
            // the stale time (a killed one still counts until its node is cleaned up).
            if !got
                && now - *last_data > STOPPED_AFTER
                && anchors_svc.dynamic_config().number_of_publishers() == 0
            {
                self.summary.stale_events += 1;
                tracing::warn!(
                    "server stopped (no publisher on anchors); keeping the last shape and waiting for a new server"
                );
                self.release("server stopped");
                return Ok(());
            }
            if !got && now - *last_data > self.p.stale {
                let ms = self.p.stale.as_millis();
                self.summary.stale_events += 1;
                tracing::warn!(
                    "server stale: no anchor frame for {ms} ms; keeping the last shape and waiting for a new server"
                );
                self.release("server stale");
                return Ok(());
            }
        }
        if switched {
            self.switch_scene();
        } else if restarted {
            self.summary.restarts += 1;
            tracing::info!("server restarted (new publisher or sequence reset); same scene");
        }
        if got {
            self.publish()?;
        }
        Ok(())
    }

    fn publish(&mut self) -> Result<(), WorkerRunError> {
        let (Some(scene), Some(mesh)) = (self.scene.as_mut(), self.mesh.as_ref()) else {
            return Ok(());
        };
        scene.apply(&self.frame);
        if !scene.shape_is_finite() {
            scene.reset();
            self.summary.non_finite_frames += 1;
            if self.summary.non_finite_frames == 1 {
                tracing::warn!(
                    "anchor frame {} interpolates to a shape that is not finite in f32; dropped (such frames are counted in non_finite_frames; said once)",
                    self.frame.header.sequence
                );
            }
            return Ok(());
        }
        let n = scene.vertex_count();
        let loan = mesh
            .publisher
            .loan_slice_uninit(3 * n)
            .map_err(|e| port_err("mesh loan")(&e))?;
        let mut sample = {
            let scene: &DeformedScene = scene;
            loan.write_from_fn(|i| scene.position_coordinate(i))
        };
        let publish_time_ns = monotonic_ns();
        *sample.user_header_mut() = MeshHeader {
            header: Header {
                sequence: self.mesh_sequence,
                device_time_ns: self.frame.header.device_time_ns,
                publish_time_ns,
                ..Header::for_payload::<MeshHeader>(scene.scene_hash())
            },
            vertex_count: n as u32,
            reserved: 0,
            anchor_sequence: self.frame.header.sequence,
        };
        sample.send().map_err(|e| port_err("mesh send")(&e))?;
        if let Some(v) = &mut self.view {
            let sequence = self.mesh_sequence;
            v.frame(
                &self.node,
                &self.p.names,
                scene,
                &self.frame,
                sequence,
                publish_time_ns,
            );
        }
        let now = Instant::now();
        self.first_publish.get_or_insert(now);
        self.last_publish = Some(now);
        self.mesh_sequence += 1;
        self.summary.frames += 1;
        let device = self.frame.header.device_time_ns;
        if device > 0 && publish_time_ns >= device {
            let us = (publish_time_ns - device) / 1000;
            self.latency.saturating_record(us.max(1));
        }
        if let Some(e) = &self.p.export
            && self.summary.frames.is_multiple_of(e.every)
        {
            scene.write_positions(&mut self.export_buf);
            let path = export::frame_path(&e.dir, scene.name(), self.summary.frames, e.format);
            export::write(
                &path,
                &self.export_buf,
                scene.object().mesh().triangles(),
                e.format,
            )?;
            self.summary.exported += 1;
        }
        Ok(())
    }

    /// Lets go of every service, `mesh` included (the server creates them all at start-up and
    /// cannot while a live process still holds a dead server's services), and cleans up dead
    /// nodes. Keeps the scene, its weights and the last shape in memory; the `mesh` topic
    /// comes back with the new server.
    fn release(&mut self, why: &str) {
        self.ready_hash = None;
        self.link = Link::Idle {
            next_try: Instant::now() + RETRY,
        };
        self.mesh = None;
        if let Some(v) = &mut self.view {
            v.release();
        }
        let c = self.node.try_cleanup_dead_nodes();
        self.summary.dead_nodes_cleaned += c.cleanups;
        tracing::info!(
            "{why}: released the server's topics; cleaned {} dead node(s) ({} failed)",
            c.cleanups,
            c.failed_cleanups
        );
    }

    fn finish(mut self) -> WorkerSummary {
        let s = &mut self.summary;
        if let (Some(a), Some(b)) = (self.first_publish, self.last_publish)
            && s.frames > 1
        {
            let dt = (b - a).as_secs_f64();
            if dt > 0.0 {
                s.fps = (s.frames - 1) as f64 / dt;
            }
        }
        s.latency_samples = self.latency.len();
        if !self.latency.is_empty() {
            s.latency_p50_us = self.latency.value_at_quantile(0.5);
            s.latency_p99_us = self.latency.value_at_quantile(0.99);
            s.latency_max_us = self.latency.max();
        }
        s.max_displacement_m = self
            .scene
            .as_ref()
            .map_or(0.0, DeformedScene::max_displacement);
        self.summary
    }
}
