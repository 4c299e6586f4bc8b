//! The non-real-time side of `haptic-server run`.
//!
//! ```text
//! main thread (supervisor)                      servo thread (RT)
//!  build object + model, scene snapshot
//!  create every service (anchors, device,
//!    telemetry, scene, mesh); publish scene
//!  spawn ------------------------------------->  RT setup (--rt), own node, open publishers,
//!                                                 Servo::new, start (open device, ramp in)
//!  <------------------------------- ready / setup error
//!  report RT refusals once (tracing)
//!  every 100 ms: node.wait (SIGINT/SIGTERM),     run_loop: sleep to deadline, tick, count
//!    telemetry publish + log, duration check,
//!    scene history for late joiners
//!  stop request ------------------------------>  ramp force to zero, release device
//!  join, final telemetry, summary
//! ```
//!
//! Signals: iceoryx2's node installs its SIGINT/SIGTERM handler on the first `node.wait`,
//! which the supervisor calls right after creating its node; a termination request then
//! makes the servo ramp down and every iceoryx2 resource is dropped in order.
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::thread::ScopedJoinHandle;
use std::time::{Duration, Instant};

use iceoryx2::node::{Node, NodeBuilder, NodeWaitFailure};
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::prelude::{LogLevel, ipc, set_log_level_from_env_or};
use iceoryx2::service::port_factory::PortFactory;
use iceoryx2_bb_lock_free::spsc::queue::Consumer;
use shm_protocol::service::{self, FixedService, ServiceCreateError, SliceService};
use shm_protocol::{
    AnchorFrame, DeviceFrame, Header, MeshHeader, SceneHeader, SceneSnapshot, ServiceNameError,
    ServiceNames, TelemetryFrame, WirePayload,
};

use crate::config::{DeviceChoice, ServerConfig};
use crate::device::{HapticDevice, SimulatedDevice};
use crate::ipc::{FramePair, HANDOFF_CAPACITY, HandoffSink, IpcSink, frame_queue, run_publisher};
use crate::rt::setup::{self, RtGranted};
use crate::rt::stats::ServoStats;
use crate::rt::{LoopControl, LoopEnd, MonotonicClock, Servo, run_loop};
use deform_core::physics::Physics;
use deform_core::tiers::SceneModel;
use wire_bridge::snapshot::SnapshotRecord;

/// Why `run` failed. Bad-input variants map to exit code 2 ([`RunError::is_bad_input`]).
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The scene file cannot be served. Fix: see the message (it names the file, the line
    /// and what would be valid).
    #[error("scene: {0}")]
    Scene(#[from] crate::config::SceneConfigError),
    /// The scene name or prefix cannot form service names. Fix: see the inner error.
    #[error("bad service namespace: {0}")]
    Names(#[from] ServiceNameError),
    /// A configuration value is out of range. Fix: see the message.
    #[error("bad configuration: {0}")]
    BadConfig(String),
    /// The device driver is not compiled in. Fix: rebuild with the feature.
    #[error(
        "the {0} driver is not compiled in; rebuild with `--features {0}` or use --device simulated"
    )]
    DriverMissing(&'static str),
    /// The object or model could not be built. Fix: see the message.
    #[error("building the model failed: {0}")]
    Model(String),
    /// A service could not be created. Fix: see the inner error.
    #[error(transparent)]
    Service(#[from] ServiceCreateError),
    /// iceoryx2 could not create a node or a port. Fix: check /dev/shm and /tmp/iceoryx2.
    #[error("shared memory setup failed: {0}; check that /dev/shm and /tmp/iceoryx2 are writable")]
    Ipc(String),
    /// The servo thread failed before its loop started (device open, publishers).
    /// Fix: see the message.
    #[error("servo start failed: {0}")]
    ServoStart(String),
    /// The servo thread panicked (a bug).
    #[error("the servo thread panicked; this is a bug, please report it")]
    ServoPanicked,
}

impl RunError {
    /// Whether the error is the user's input (exit code 2) rather than the environment.
    pub fn is_bad_input(&self) -> bool {
        matches!(
            self,
            RunError::Scene(_)
                | RunError::Names(_)
                | RunError::BadConfig(_)
                | RunError::DriverMissing(_)
                | RunError::Model(_)
        )
    }
}

/// The end-of-run summary.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RunSummary {
    /// Ticks run (including the ramp-down).
    pub ticks: u64,
    /// Achieved tick rate \[Hz\].
    pub rate_hz: f64,
    /// Configured tick rate \[Hz\].
    pub configured_rate_hz: f64,
    /// Lateness quantiles \[us\].
    pub lateness_us: LatencySummary,
    /// Period quantiles \[us\].
    pub period_us: LatencySummary,
    /// Ticks that started more than one period late.
    pub overruns: u64,
    /// Largest force written to the device \[N\].
    pub max_force_n: f64,
    /// Ticks with any fault bit.
    pub faults: u64,
    /// OR of the fault bits seen.
    pub fault_bits: u32,
    /// Whether the force ramped to zero before the device was released.
    pub ramped_to_zero: bool,
    /// Real-time refusals, one sentence each (empty without `--rt`).
    pub rt_refusals: Vec<String>,
    /// Wall time of the loop \[s\].
    pub duration_s: f64,
}

/// p50 / p99 / p99.9 / max.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct LatencySummary {
    /// Median.
    pub p50: f64,
    /// 99th percentile.
    pub p99: f64,
    /// 99.9th percentile.
    pub p999: f64,
    /// Maximum (exact).
    pub max: f64,
}

impl LatencySummary {
    /// From p50/p99/p99.9/max in nanoseconds.
    pub fn from_ns(q: [u64; 4]) -> Self {
        let us = |v: u64| v as f64 * 1e-3;
        Self {
            p50: us(q[0]),
            p99: us(q[1]),
            p999: us(q[2]),
            max: us(q[3]),
        }
    }
}

impl RunSummary {
    /// One human-readable line.
    pub fn line(&self) -> String {
        format!(
            "ticks {} | rate {:.1} Hz (asked {:.0}) | lateness p50 {:.1} us, p99 {:.1} us, p99.9 {:.1} us, max {:.1} us | overruns {} | max force {:.3} N | fault ticks {}",
            self.ticks,
            self.rate_hz,
            self.configured_rate_hz,
            self.lateness_us.p50,
            self.lateness_us.p99,
            self.lateness_us.p999,
            self.lateness_us.max,
            self.overruns,
            self.max_force_n,
            self.faults
        )
    }
}

/// What the servo thread sends back once it is ready to loop (or why it is not).
type Ready = Result<RtGranted, String>;

/// Runs the server with `config` (blocking) and returns the summary.
///
/// # Errors
///
/// [`RunError`].
pub fn run(config: &ServerConfig) -> Result<RunSummary, RunError> {
    match &config.device {
        DeviceChoice::Simulated(p) => {
            let dev =
                SimulatedDevice::new(p.clone()).map_err(|e| RunError::BadConfig(e.to_string()))?;
            run_with_device(config, dev)
        }
        #[cfg(feature = "openhaptics")]
        DeviceChoice::OpenHaptics(name) => {
            let dev = crate::device::openhaptics::OpenHapticsDevice::new(name.clone());
            run_with_device(config, dev)
        }
        #[cfg(not(feature = "openhaptics"))]
        DeviceChoice::OpenHaptics(_) => Err(RunError::DriverMissing("openhaptics")),
        DeviceChoice::Replay(None) => Err(RunError::BadConfig(
            "the replay driver needs --recording FILE (a file written by `deform record`)".into(),
        )),
        DeviceChoice::Replay(Some(path)) => {
            let dev = crate::device::ReplayDevice::load(path)
                .map_err(|e| RunError::BadConfig(e.to_string()))?;
            let end = ReplayEnd {
                ended: dev.ended_flag(),
                played: dev.played_counter(),
                samples: dev.len() as u64,
            };
            run_device(config, dev, Some(end))
        }
    }
}

/// What the supervisor watches of a replay: the end of the recording.
#[derive(Debug, Clone)]
struct ReplayEnd {
    ended: Arc<AtomicBool>,
    played: Arc<std::sync::atomic::AtomicU64>,
    samples: u64,
}

/// The scene snapshot of `model` served with `config` (what the `scene` topic carries).
pub fn snapshot_of(model: &SceneModel, config: &ServerConfig, stages: &[&str]) -> SceneSnapshot {
    let scene = &config.scene;
    let force_law = match model.skeleton_model() {
        Some(m) => format!("{:?}", m.parameters().force_law),
        None => "HertzInSeriesWithGlobalCompliance".to_owned(),
    };
    let parameters = vec![
        ("object".to_owned(), scene.object.kind().to_owned()),
        ("model_tier".into(), model.kind().to_owned()),
        (
            "youngs_modulus_pa".into(),
            scene.material.youngs_pa.to_string(),
        ),
        ("poisson_ratio".into(), scene.material.poisson.to_string()),
        ("force_law".into(), force_law),
        ("probe".into(), format!("{:?}", config.servo.probe)),
        ("stages".into(), stages.join(",")),
    ];
    wire_bridge::snapshot::of(
        model.object(),
        model.anchors(),
        &scene.interp_parameters(),
        SnapshotRecord {
            name: config.scene_name.clone(),
            rate_hz: config.servo.rate_hz,
            effects: scene
                .effects
                .enabled()
                .into_iter()
                .map(str::to_owned)
                .collect(),
            parameters,
        },
    )
}

fn ipc_err(e: impl core::fmt::Debug) -> RunError {
    RunError::Ipc(format!("{e:?}"))
}

/// [`run`] with an already constructed device.
///
/// # Errors
///
/// [`RunError`].
pub fn run_with_device<D: HapticDevice + 'static>(
    config: &ServerConfig,
    device: D,
) -> Result<RunSummary, RunError> {
    run_device(config, device, None)
}

fn run_device<D: HapticDevice + 'static>(
    config: &ServerConfig,
    device: D,
    replay: Option<ReplayEnd>,
) -> Result<RunSummary, RunError> {
    if let Some(d) = config.duration_s
        && !(d.is_finite() && d > 0.0)
    {
        return Err(RunError::BadConfig(format!(
            "duration {d} s must be finite and > 0"
        )));
    }
    let rate = config.servo.rate_hz;
    if !(rate.is_finite() && (1.0..=10_000.0).contains(&rate)) {
        return Err(RunError::BadConfig(format!(
            "rate {rate} Hz is out of range; use 1..=10000"
        )));
    }
    set_log_level_from_env_or(LogLevel::Error);
    // fail on a bad namespace before the (slow) model build
    let _ = ServiceNames::new(&config.prefix, &config.scene_name)?;

    // The object, the scene's pipeline (its physics) and the scene snapshot.
    let physics = config
        .physics()
        .map_err(|e| RunError::Model(e.to_string()))?;
    let snapshot = snapshot_of(physics.model(), config, &physics.stage_names());
    serve(config, device, physics, snapshot, replay)
}

/// Serves `physics` with `device` (module docs):
///
/// ```text
/// create_services -> publish_scene -> [await_worker] -> spawn_publisher, spawn_servo
///   -> supervise -> stop -> summarise
/// ```
fn serve<D: HapticDevice + 'static, F: Physics + 'static>(
    config: &ServerConfig,
    device: D,
    physics: F,
    snapshot: SceneSnapshot,
    replay: Option<ReplayEnd>,
) -> Result<RunSummary, RunError> {
    let rate = config.servo.rate_hz;
    let names = ServiceNames::new(&config.prefix, &config.scene_name)?;
    let (blob, scene_hash) = snapshot
        .encode()
        .map_err(|e| RunError::Model(e.to_string()))?;
    tracing::info!(
        scene = %config.scene_name,
        vertices = snapshot.positions.len(),
        triangles = snapshot.triangles.len(),
        anchors = physics.anchor_count(),
        scene_hash = format_args!("{scene_hash:#018x}"),
        "model built"
    );
    let services = create_services(&names, blob.len())?;
    publish_scene(&services.scene_pub, &blob, scene_hash)?;
    tracing::info!(prefix = %names.prefix(), scene = %names.scene(), "services created");

    let stats = Arc::new(ServoStats::default());
    let control = LoopControl::new(0);
    if let Some(limit) = config.await_worker_s {
        await_worker(&services, limit, &control);
    }
    let publisher_stop = AtomicBool::new(false);
    let queue = frame_queue();
    // The servo thread and the publisher thread, scoped so both borrow the hand-off queue.
    let (end, refusals) = std::thread::scope(
        |scope| -> Result<(Option<LoopEnd>, Vec<String>), RunError> {
            let sink = HandoffSink::new(&queue)
                .ok_or_else(|| RunError::Ipc("hand-off producer taken".into()))?;
            let consumer = queue
                .acquire_consumer()
                .ok_or_else(|| RunError::Ipc("hand-off consumer taken".into()))?;
            let publisher = spawn_publisher(scope, consumer, names.clone(), &publisher_stop)?;
            let (servo, ready) = spawn_servo(
                scope,
                config,
                scene_hash,
                (device, physics),
                sink,
                &stats,
                &control,
            )?;
            let granted = match ready.recv() {
                Ok(Ok(g)) => g,
                Ok(Err(e)) => {
                    let _ = servo.join();
                    publisher_stop.store(true, Ordering::Release);
                    let _ = publisher.join();
                    return Err(RunError::ServoStart(e));
                }
                Err(_) => {
                    publisher_stop.store(true, Ordering::Release);
                    return Err(RunError::ServoPanicked);
                }
            };
            let refusals = granted.refusals(&config.rt);
            for r in &refusals {
                tracing::warn!("{r}");
            }
            tracing::info!(rate_hz = rate, "servo loop running");
            let mut seq = 0u64;
            let mut telemetry = || {
                publish_telemetry(
                    &services.telemetry_pub,
                    &stats,
                    rate,
                    granted.bits(),
                    scene_hash,
                    &mut seq,
                );
            };
            supervise(
                config,
                &services,
                replay.as_ref(),
                &control,
                &stats,
                &servo,
                &mut telemetry,
            );
            let end = stop(servo, publisher, &publisher_stop)?;
            telemetry();
            Ok((end, refusals))
        },
    )?;
    drop(services);
    summarise(&stats, rate, end, refusals)
}

/// The supervisor's iceoryx2 resources, in drop order (the node last).
struct Services {
    _anchors: FixedService<ipc::Service, AnchorFrame>,
    _device: FixedService<ipc::Service, DeviceFrame>,
    mesh: SliceService<ipc::Service, f32, MeshHeader>,
    scene_pub: Publisher<ipc::Service, [u8], SceneHeader>,
    telemetry_pub: Publisher<ipc::Service, TelemetryFrame, ()>,
    _scene: SliceService<ipc::Service, u8, SceneHeader>,
    _telemetry: FixedService<ipc::Service, TelemetryFrame>,
    node: Node<ipc::Service>,
}

/// The supervisor's node (its first `wait` installs the SIGINT/SIGTERM handler), every
/// service, and the telemetry and scene publishers (the scene's sized for `blob_len` bytes).
fn create_services(names: &ServiceNames, blob_len: usize) -> Result<Services, RunError> {
    let node: Node<ipc::Service> = NodeBuilder::new()
        .name(&"haptic_server".try_into().map_err(ipc_err)?)
        .create::<ipc::Service>()
        .map_err(ipc_err)?;
    let _ = node.wait(Duration::ZERO);
    let anchors = service::create::<_, AnchorFrame>(&node, names)?;
    let device = service::create::<_, DeviceFrame>(&node, names)?;
    let telemetry = service::create::<_, TelemetryFrame>(&node, names)?;
    let scene = service::create_scene(&node, names)?;
    let mesh = service::create_mesh(&node, names)?;
    let telemetry_pub = telemetry.publisher_builder().create().map_err(ipc_err)?;
    let scene_pub = scene
        .publisher_builder()
        .initial_max_slice_len(blob_len.max(1))
        .create()
        .map_err(ipc_err)?;
    Ok(Services {
        _anchors: anchors,
        _device: device,
        mesh,
        scene_pub,
        telemetry_pub,
        _scene: scene,
        _telemetry: telemetry,
        node,
    })
}

/// Publishes the encoded scene snapshot once (late joiners get it from the history).
fn publish_scene(
    scene_pub: &Publisher<ipc::Service, [u8], SceneHeader>,
    blob: &[u8],
    scene_hash: u64,
) -> Result<(), RunError> {
    let mut s = scene_pub.loan_slice_uninit(blob.len()).map_err(ipc_err)?;
    let mut header = Header::for_payload::<SceneHeader>(scene_hash);
    header.publish_time_ns = wire_bridge::clock::monotonic_ns();
    *s.user_header_mut() = SceneHeader {
        header,
        blob_len: blob.len() as u64,
    };
    let _ = s.write_from_slice(blob).send().map_err(ipc_err)?;
    Ok(())
}

/// Startup only: waits up to `limit_s` for a mesh worker to load the scene (its mesh
/// publisher appears once it has); a termination request stops the run.
fn await_worker(services: &Services, limit_s: f64, control: &LoopControl) {
    let started = Instant::now();
    let limit = Duration::from_secs_f64(limit_s);
    loop {
        let _ = services.scene_pub.update_connections();
        if services.mesh.dynamic_config().number_of_publishers() > 0 {
            tracing::info!(
                waited_ms = started.elapsed().as_millis() as u64,
                "mesh worker ready"
            );
            break;
        }
        if started.elapsed() >= limit {
            tracing::warn!(
                "no mesh worker published within {:.1} s; starting without it",
                limit.as_secs_f64()
            );
            break;
        }
        match services.node.wait(Duration::from_millis(10)) {
            Ok(()) => {}
            Err(_) => {
                tracing::info!("termination requested while waiting for the worker");
                control.request_stop();
                break;
            }
        }
    }
}

/// The publisher thread: its own node and ports (ipc ports are !Send), then
/// [`run_publisher`] until `stop`. Returns once the thread reported its ports ready.
fn spawn_publisher<'scope>(
    scope: &'scope std::thread::Scope<'scope, '_>,
    mut consumer: Consumer<'scope, FramePair, HANDOFF_CAPACITY>,
    names: ServiceNames,
    stop: &'scope AtomicBool,
) -> Result<ScopedJoinHandle<'scope, (u64, u64)>, RunError> {
    let (pub_tx, pub_rx) = mpsc::channel::<Result<(), String>>();
    let publisher = std::thread::Builder::new()
        .name("publisher".into())
        .spawn_scoped(scope, move || -> (u64, u64) {
            let prepared = (|| -> Result<_, String> {
                let node = NodeBuilder::new()
                    .name(
                        &"haptic_server_publisher"
                            .try_into()
                            .map_err(|e| format!("{e:?}"))?,
                    )
                    .create::<ipc::Service>()
                    .map_err(|e| format!("publisher node: {e:?}"))?;
                let sink = IpcSink::open(&node, &names).map_err(|e| e.to_string())?;
                Ok((node, sink))
            })();
            match prepared {
                Ok((node, mut sink)) => {
                    let _ = pub_tx.send(Ok(()));
                    let counts = run_publisher(&mut consumer, &mut sink, stop);
                    drop(sink);
                    drop(node);
                    counts
                }
                Err(e) => {
                    let _ = pub_tx.send(Err(e));
                    (0, 0)
                }
            }
        })
        .map_err(|e| RunError::ServoStart(e.to_string()))?;
    match pub_rx.recv() {
        Ok(Ok(())) => Ok(publisher),
        Ok(Err(e)) => {
            let _ = publisher.join();
            Err(RunError::ServoStart(e))
        }
        Err(_) => Err(RunError::ServoPanicked),
    }
}

/// The servo thread: RT setup (`config.rt`), `Servo::new` (frames stamped with
/// `scene_hash`), `start`, then [`run_loop`] until `control` stops it and the device is
/// released. Returns its handle and the channel on which it reports ready (or why not).
fn spawn_servo<'scope, D: HapticDevice + 'static, F: Physics + 'static>(
    scope: &'scope std::thread::Scope<'scope, '_>,
    config: &ServerConfig,
    scene_hash: u64,
    (device, physics): (D, F),
    sink: HandoffSink<'scope>,
    stats: &Arc<ServoStats>,
    control: &'scope LoopControl,
) -> Result<
    (
        ScopedJoinHandle<'scope, Option<LoopEnd>>,
        mpsc::Receiver<Ready>,
    ),
    RunError,
> {
    let mut servo_config = config.servo.clone();
    servo_config.scene_hash = scene_hash;
    let rt_request = config.rt;
    let (ready_tx, ready_rx) = mpsc::channel::<Ready>();
    let thread_stats = Arc::clone(stats);
    let handle = std::thread::Builder::new()
        .name("servo".into())
        .spawn_scoped(scope, move || -> Option<LoopEnd> {
            let granted = setup::apply(&rt_request);
            let prepared = Servo::new(servo_config, device, physics, sink, thread_stats)
                .map_err(|e| e.to_string())
                .and_then(|mut servo| servo.start().map(|()| servo).map_err(|e| e.to_string()));
            let mut servo = match prepared {
                Ok(s) => s,
                Err(e) => {
                    let _ = ready_tx.send(Err(e));
                    if granted.locked {
                        crate::rt::sys::unlock_memory();
                    }
                    return None;
                }
            };
            let _ = ready_tx.send(Ok(granted));
            drop(ready_tx);
            let mut clock = MonotonicClock;
            let end = run_loop(&mut servo, &mut clock, control);
            let _device = servo.stop();
            if granted.locked {
                crate::rt::sys::unlock_memory();
            }
            Some(end)
        })
        .map_err(|e| RunError::ServoStart(e.to_string()))?;
    Ok((handle, ready_rx))
}

/// Supervises at the telemetry rate until the servo ends or a stop is requested (signal,
/// `--duration-s`, the end of a replay without `--duration-s`): telemetry every period, the
/// statistics logged every second, the scene publisher's connections kept for late joiners.
fn supervise(
    config: &ServerConfig,
    services: &Services,
    replay: Option<&ReplayEnd>,
    control: &LoopControl,
    stats: &ServoStats,
    servo: &ScopedJoinHandle<'_, Option<LoopEnd>>,
    telemetry: &mut impl FnMut(),
) {
    let started = Instant::now();
    let period = Duration::from_secs_f64(config.telemetry_period_s.clamp(0.01, 1.0));
    let mut last_log = Instant::now();
    let mut replay_reported = false;
    loop {
        match services.node.wait(period) {
            Ok(()) => {}
            Err(NodeWaitFailure::Interrupt) | Err(NodeWaitFailure::TerminationRequest) => {
                tracing::info!("termination requested; ramping force to zero");
                control.request_stop();
            }
        }
        if let Some(d) = config.duration_s
            && started.elapsed().as_secs_f64() >= d
        {
            control.request_stop();
        }
        if let Some(r) = replay
            && !replay_reported
            && r.ended.load(Ordering::Relaxed)
        {
            replay_reported = true;
            report_replay_end(r, config.duration_s.is_some(), control);
        }
        let _ = services.scene_pub.update_connections();
        telemetry();
        if last_log.elapsed() >= Duration::from_secs(1) {
            last_log = Instant::now();
            log_stats(stats);
        }
        if servo.is_finished() || control.stop_requested() {
            break;
        }
    }
}

/// The recording has ended: hold its last pose until `--duration-s` ends, or stop.
fn report_replay_end(r: &ReplayEnd, has_duration: bool, control: &LoopControl) {
    let played = r.played.load(Ordering::Relaxed);
    if has_duration {
        tracing::info!(
            played,
            samples = r.samples,
            "replay: the recording has ended; holding its last pose until --duration-s ends"
        );
    } else {
        tracing::info!(
            played,
            samples = r.samples,
            "replay: the recording has ended; stopping (no --duration-s)"
        );
        control.request_stop();
    }
}

/// Joins the servo thread (it has ramped the force to zero and released the device), then
/// stops and joins the publisher once it has drained the queue. Returns the loop's end
/// (`None`: the servo thread ended before its loop).
fn stop(
    servo: ScopedJoinHandle<'_, Option<LoopEnd>>,
    publisher: ScopedJoinHandle<'_, (u64, u64)>,
    publisher_stop: &AtomicBool,
) -> Result<Option<LoopEnd>, RunError> {
    let end = servo.join().map_err(|_| RunError::ServoPanicked)?;
    publisher_stop.store(true, Ordering::Release);
    let (sent, failed) = publisher.join().map_err(|_| RunError::ServoPanicked)?;
    tracing::info!(sent, failed, "publisher drained");
    Ok(end)
}

/// The end-of-run summary from the statistics and the loop's end.
fn summarise(
    stats: &ServoStats,
    rate: f64,
    end: Option<LoopEnd>,
    refusals: Vec<String>,
) -> Result<RunSummary, RunError> {
    let end = end.ok_or_else(|| RunError::ServoStart("servo thread ended early".into()))?;
    let duration = stats.achieved_duration_s();
    Ok(summary(stats, rate, &end, refusals, duration))
}

fn log_stats(stats: &ServoStats) {
    let l = stats.lateness.snapshot().summary();
    tracing::info!(
        ticks = stats.ticks.load(Ordering::Relaxed),
        rate_hz = format_args!("{:.1}", stats.achieved_rate_hz()),
        lateness_p99_us = format_args!("{:.1}", l[1] as f64 * 1e-3),
        lateness_max_us = format_args!("{:.1}", l[3] as f64 * 1e-3),
        overruns = stats.overruns.load(Ordering::Relaxed),
        max_force_n = format_args!("{:.3}", stats.max_force()),
        "servo"
    );
}

fn summary(
    stats: &ServoStats,
    rate: f64,
    end: &LoopEnd,
    rt_refusals: Vec<String>,
    duration_s: f64,
) -> RunSummary {
    RunSummary {
        ticks: stats.ticks.load(Ordering::Relaxed),
        rate_hz: stats.achieved_rate_hz(),
        configured_rate_hz: rate,
        lateness_us: LatencySummary::from_ns(stats.lateness.snapshot().summary()),
        period_us: LatencySummary::from_ns(stats.period.snapshot().summary()),
        overruns: stats.overruns.load(Ordering::Relaxed),
        max_force_n: stats.max_force(),
        faults: stats.fault_ticks.load(Ordering::Relaxed),
        fault_bits: stats.fault_bits.load(Ordering::Relaxed),
        ramped_to_zero: end.ramped_to_zero,
        rt_refusals,
        duration_s,
    }
}

/// Fills a telemetry frame from the shared statistics.
pub fn telemetry_frame(
    stats: &ServoStats,
    rate_hz: f64,
    rt_bits: u32,
    scene_hash: u64,
    seq: u64,
) -> TelemetryFrame {
    let lateness = stats.lateness.snapshot();
    let period = stats.period.snapshot();
    let mut f = TelemetryFrame {
        header: Header::for_payload::<TelemetryFrame>(scene_hash),
        ticks: stats.ticks.load(Ordering::Relaxed),
        overruns: stats.overruns.load(Ordering::Relaxed),
        fault_ticks: stats.fault_ticks.load(Ordering::Relaxed),
        fault_bits: stats.fault_bits.load(Ordering::Relaxed),
        rt_granted: rt_bits,
        rate_hz,
        achieved_rate_hz: stats.achieved_rate_hz(),
        max_force_n: stats.max_force(),
        lateness_ns: lateness.summary(),
        period_ns: period.summary(),
        lateness_buckets: lateness.buckets,
    };
    f.header.sequence = seq;
    f.header.device_time_ns = stats.last_tick_ns.load(Ordering::Relaxed);
    f.header.publish_time_ns = wire_bridge::clock::monotonic_ns();
    let _ = f.scrub();
    f
}

fn publish_telemetry(
    publisher: &iceoryx2::port::publisher::Publisher<ipc::Service, TelemetryFrame, ()>,
    stats: &ServoStats,
    rate_hz: f64,
    rt_bits: u32,
    scene_hash: u64,
    seq: &mut u64,
) {
    let f = telemetry_frame(stats, rate_hz, rt_bits, scene_hash, *seq);
    *seq += 1;
    if let Err(e) = publisher.send_copy(f) {
        tracing::warn!("telemetry publish failed: {e:?}");
    }
}
