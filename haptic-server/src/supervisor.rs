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
//!
//! Panics (docs/reliability.md): each thread has a panic boundary. The servo thread's
//! ([`run_guarded`]) ramps the force to zero through the limiter and releases the device; the
//! publisher's asks the servo to stop (it ramps down as on SIGINT); the supervisor's (around
//! its loop, plus a guard for anything else in the scope) asks both to stop before the scope
//! joins them. `run` then returns [`RunError::Panicked`] naming the thread: the process exits,
//! it never hangs. The watchdog ([`crate::watchdog`]) reports a servo thread that has not
//! ticked for `STALL_PERIODS` periods.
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
    ServiceNames, SnapshotField, TelemetryFrame, WirePayload,
};

use std::panic::{AssertUnwindSafe, catch_unwind};

use crate::config::{DeviceChoice, ServerConfig};
use crate::device::faulty::{Delay, FaultInjecting, FaultKind, FaultWindow};
use crate::device::{HapticDevice, SimulatedDevice};
use crate::ipc::{
    FramePair, HANDOFF_CAPACITY, HandoffSink, IpcSink, frame_queue, run_publisher_with,
};
use crate::rt::setup::{self, RtGranted};
use crate::rt::stats::ServoStats;
use crate::rt::{
    GuardedEnd, LoopControl, LoopEnd, MonotonicClock, STALL_PERIODS, Servo, run_guarded,
};
use crate::watchdog::{Watchdog, WatchdogEvent};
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
    /// The servo thread panicked (a bug) before its loop ran, or could not be joined.
    #[error("the servo thread panicked; this is a bug, please report it")]
    ServoPanicked,
    /// A thread of the server panicked (a bug, or `--inject-fault panic*`): the force was
    /// ramped out through the limiter and the device released, then the run ended.
    #[error(
        "the {thread} thread panicked (a bug, please report it; or an injected fault); {}",
        if *ramped_to_zero { "the force was ramped to zero and the device released" } else { "the force did NOT reach zero before the device was released" }
    )]
    Panicked {
        /// `servo`, `publisher` or `supervisor`.
        thread: &'static str,
        /// Whether the force reached zero before the device was released.
        ramped_to_zero: bool,
    },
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
    /// Largest change of the force written between two ticks \[N\] (at most `slew * period`).
    pub max_force_step_n: f64,
    /// Ticks that came more than `STALL_PERIODS` periods after the previous one.
    pub stalls: u64,
    /// Stalls the supervisor's watchdog reported while the servo thread was silent.
    pub watchdog_stalls: u64,
    /// Real-time refusals, one sentence each (empty without `--rt`).
    pub rt_refusals: Vec<String>,
    /// Wall time of the loop \[s\].
    pub duration_s: f64,
    /// Region builds run on the servo thread (0 unless `--inline-builds` or the `paper` tier).
    pub servo_builds: u64,
    /// Region builds run on the builder thread.
    pub builder_builds: u64,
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
            use crate::device::openhaptics::{OpenHapticsDevice, OpenHapticsParameters, frame};
            // the scene's `[device] axes` overrides the rotation the device's model implies
            let dev = OpenHapticsDevice::with_parameters(OpenHapticsParameters {
                device_name: name.clone(),
                frame_r_hd: config.scene.device.axes.map(frame::axes_rotation),
            });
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
            // the skeleton tier's field; the precomputed tier's anchors carried by the load
            // paths of the same object; the paper tier's interpolation
            field: match model {
                SceneModel::Skeleton(m) => wire_bridge::snapshot::field_section(m.parameters()),
                SceneModel::Precomputed(m) => wire_bridge::snapshot::anchored_field_section(
                    &scene.physical_parameters(m.object()),
                ),
                SceneModel::Paper(_) => SnapshotField::default(),
            },
        },
    )
}

fn ipc_err(e: impl core::fmt::Debug) -> RunError {
    RunError::Ipc(format!("{e:?}"))
}

/// [`run`] with an already constructed device (wrapped in the fault-injecting driver with
/// `config.inject`, as every device is).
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
    // every driver goes through the fault injector (an empty schedule passes through)
    let rate = config.servo.rate_hz;
    let period_ns = if rate.is_finite() && rate >= 1.0 {
        (1e9 / rate).round() as u64
    } else {
        1_000_000
    };
    if !config.inject.is_empty() {
        let list: Vec<String> = config.inject.iter().map(ToString::to_string).collect();
        tracing::warn!(faults = %list.join(" "), "fault injection scheduled (ticks)");
    }
    let device = FaultInjecting::new(device, &config.inject, period_ns, Delay::Real);
    run_injected(config, device, replay)
}

fn run_injected<D: HapticDevice + 'static>(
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
    let mut physics = config
        .physics()
        .map_err(|e| RunError::Model(e.to_string()))?;
    // the region builds on their own thread (issue 13), unless asked to stay in the tick
    let builder = if config.inline_builds {
        None
    } else {
        crate::rt::builds::attach(physics.model_mut(), INTERIM_SAMPLES)
            .map_err(|e| RunError::ServoStart(format!("builder thread: {e}")))?
    };
    let snapshot = snapshot_of(physics.model(), config, &physics.stage_names());
    let summary = serve(config, device, physics, snapshot, replay);
    let builder_builds = builder.map_or(0, crate::rt::builds::BuilderThread::finish);
    summary.map(|mut s| {
        s.builder_builds = builder_builds;
        s
    })
}

/// Surface points sampled for the interim compliance a new contact is felt through until its
/// build arrives from the builder thread.
pub const INTERIM_SAMPLES: usize = 256;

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

    install_panic_hook();
    let stats = Arc::new(ServoStats::default());
    let control = LoopControl::new(0);
    if let Some(limit) = config.await_worker_s {
        await_worker(&services, limit, &control);
    }
    let publisher_stop = AtomicBool::new(false);
    let amplifier_stop = AtomicBool::new(false);
    let amplifier = device.amplifier();
    let queue = frame_queue();
    let publisher_panic_after = first_tick_of(&config.inject, FaultKind::PanicPublisher);
    let supervisor_panic_at = first_tick_of(&config.inject, FaultKind::PanicSupervisor);
    // The servo thread and the publisher thread, scoped so both borrow the hand-off queue.
    let (end, refusals) = std::thread::scope(|scope| -> Result<(Ended, Vec<String>), RunError> {
        // whatever panics in this closure, both threads are told to stop before the scope
        // joins them (the servo ramps the force out): a panic never hangs the process
        let _guard = StopOnPanic {
            control: &control,
            publisher_stop: &publisher_stop,
        };
        // the device's amplifier lease, stepped at the device rate until the scope ends (the
        // flag is set on every way out of this closure, before the scope joins)
        let _amplifier_guard = SetOnDrop(&amplifier_stop);
        if let Some(amp) = amplifier {
            spawn_amplifier(
                scope,
                amp,
                crate::device::amplifier::TICK_NS,
                &amplifier_stop,
            )?;
        }
        let sink = HandoffSink::new(&queue)
            .ok_or_else(|| RunError::Ipc("hand-off producer taken".into()))?;
        let consumer = queue
            .acquire_consumer()
            .ok_or_else(|| RunError::Ipc("hand-off consumer taken".into()))?;
        let publisher = spawn_publisher(
            scope,
            consumer,
            names.clone(),
            (&publisher_stop, &control),
            publisher_panic_after,
        )?;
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
        let supervised = catch_unwind(AssertUnwindSafe(|| {
            supervise(
                config,
                &services,
                replay.as_ref(),
                (&control, &stats),
                (&servo, &publisher),
                supervisor_panic_at,
                &mut telemetry,
            );
        }));
        if supervised.is_err() {
            tracing::error!("the supervisor panicked; ramping the force to zero");
            let _ = stats
                .fault_bits
                .fetch_or(wire_bridge::faults::SERVO_PANICKED, Ordering::Relaxed);
            control.request_stop();
        }
        let end = stop(servo, publisher, &publisher_stop, &control);
        telemetry();
        let end = end?;
        if supervised.is_err() {
            return Err(RunError::Panicked {
                thread: "supervisor",
                ramped_to_zero: matches!(end, Ended::Loop(e) if e.ramped_to_zero),
            });
        }
        Ok((end, refusals))
    })?;
    drop(services);
    summarise(&stats, rate, end, refusals)
}

/// Installs (once per process) a panic hook that reports a panic on the servo thread in one
/// line, without a backtrace, so the ramp-out starts at once (a backtrace with
/// `RUST_BACKTRACE=1` takes milliseconds to symbolise while the force is still on); other
/// threads keep the default hook.
pub fn install_panic_hook() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let default = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if std::thread::current().name() == Some("servo") {
                eprintln!("the servo thread panicked: {info}; ramping the force out");
            } else {
                default(info);
            }
        }));
    });
}

/// How the servo thread ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Ended {
    /// Before its loop (setup failed; reported on the ready channel).
    NotStarted,
    /// Its loop ended as asked.
    Loop(LoopEnd),
}

/// `node.wait(period)`, except that an interrupted sleep with no SIGINT or SIGTERM behind it is
/// no termination request. iceoryx2 reports every interrupted `nanosleep` as
/// `NodeWaitFailure::Interrupt`; after `kill -STOP` / `kill -CONT` (a debugger, a preempted VM)
/// that ended the server about every other time. A zero wait then asks iceoryx2's signal
/// handler whether SIGINT or SIGTERM really arrived (`TerminationRequest`) or not (`Ok`).
fn wait_for_signals(node: &Node<ipc::Service>, period: Duration) -> Result<(), NodeWaitFailure> {
    match node.wait(period) {
        Err(NodeWaitFailure::Interrupt) => node.wait(Duration::ZERO),
        other => other,
    }
}

/// The first tick of a scheduled fault of `kind`.
fn first_tick_of(schedule: &[FaultWindow], kind: FaultKind) -> Option<u64> {
    schedule
        .iter()
        .filter(|w| w.kind == kind)
        .map(|w| w.start)
        .min()
}

/// Sets its flag when dropped.
struct SetOnDrop<'a>(&'a AtomicBool);

impl Drop for SetOnDrop<'_> {
    fn drop(&mut self) {
        self.0.store(true, Ordering::Release);
    }
}

/// The device side of a self-clocked driver's output ([`crate::device::amplifier`]): steps its
/// lease once a device tick (`period_ns`, absolute deadlines on `CLOCK_MONOTONIC`) until `stop`,
/// so a servo thread that hangs ends in zero force; each lease that runs out is logged with the
/// device ticks it took to reach zero.
fn spawn_amplifier<'scope>(
    scope: &'scope std::thread::Scope<'scope, '_>,
    amp: crate::device::amplifier::Amplifier,
    period_ns: u64,
    stop: &'scope AtomicBool,
) -> Result<(), RunError> {
    let period = Duration::from_nanos(period_ns.max(1));
    let _ = std::thread::Builder::new()
        .name("amplifier".into())
        .spawn_scoped(scope, move || {
            let mut next = Instant::now();
            let mut trips = 0;
            let mut zeroed = 0;
            while !stop.load(Ordering::Acquire) {
                // a late thread skips the ticks it missed (no burst of steps that would
                // age the lease faster than the device's time)
                next = (next + period).max(Instant::now());
                let now = Instant::now();
                if next > now {
                    std::thread::sleep(next - now);
                }
                amp.step();
                let r = amp.report();
                if r.trips > trips {
                    trips = r.trips;
                    tracing::error!(
                        lease_ticks = crate::device::amplifier::LEASE_TICKS,
                        "device amplifier: no force command for the lease (the servo thread hangs); ramping the force to zero"
                    );
                }
                if r.trips > 0 && r.zero_tick != 0 && r.zero_tick != zeroed {
                    zeroed = r.zero_tick;
                    tracing::warn!(
                        device_ticks = r.zero_tick - r.last_renewal_tick,
                        "device amplifier: zero force; output held off until the servo commands zero"
                    );
                }
            }
        })
        .map_err(|e| RunError::ServoStart(e.to_string()))?;
    Ok(())
}

/// Tells the servo and the publisher to stop if dropped while panicking.
struct StopOnPanic<'a> {
    control: &'a LoopControl,
    publisher_stop: &'a AtomicBool,
}

impl Drop for StopOnPanic<'_> {
    fn drop(&mut self) {
        if std::thread::panicking() {
            self.control.request_stop();
            self.publisher_stop.store(true, Ordering::Release);
        }
    }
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
    // a server killed just before (SIGKILL) leaves its node behind: free what it held
    let _ = node.try_cleanup_dead_nodes();
    // `anchors` last: a reader that finds it finds every other topic of the server too
    let device = retry_served(|| service::create::<_, DeviceFrame>(&node, names))?;
    let telemetry = retry_served(|| service::create::<_, TelemetryFrame>(&node, names))?;
    let scene = retry_served(|| service::create_scene(&node, names))?;
    // the mesh topic is the worker's: one that outlived a killed server still holds it
    let mesh = match service::create_mesh(&node, names) {
        Err(ServiceCreateError::AlreadyServed { .. }) => {
            service::open_mesh(&node, names).map_err(|e| RunError::Ipc(e.to_string()))?
        }
        other => other?,
    };
    let anchors = retry_served(|| service::create::<_, AnchorFrame>(&node, names))?;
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

/// How long a starting server waits for services another live process still holds (a worker
/// holds a killed server's topics until it notices, after its `--stale-ms`, 500 ms by default).
pub const SERVED_WAIT: Duration = Duration::from_secs(5);

/// Runs `create` until it no longer fails with `AlreadyServed` or [`SERVED_WAIT`] passes
/// (then that error: a second server really runs), saying once that it waits.
fn retry_served<T>(
    mut create: impl FnMut() -> Result<T, ServiceCreateError>,
) -> Result<T, ServiceCreateError> {
    let until = Instant::now() + SERVED_WAIT;
    let mut said = false;
    loop {
        match create() {
            Err(ServiceCreateError::AlreadyServed { service }) if Instant::now() < until => {
                if !said {
                    said = true;
                    tracing::info!(
                        %service,
                        wait_s = SERVED_WAIT.as_secs_f64(),
                        "service still held (a killed server's readers let go after their stale time); waiting"
                    );
                }
                std::thread::sleep(Duration::from_millis(50));
            }
            other => return other,
        }
    }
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
        match wait_for_signals(&services.node, Duration::from_millis(10)) {
            Ok(()) => {}
            Err(_) => {
                tracing::info!("termination requested while waiting for the worker");
                control.request_stop();
                break;
            }
        }
    }
}

/// What the publisher thread returns: frames sent and failed, or that it panicked.
type PublisherEnd = Result<(u64, u64), PublisherPanicked>;

/// The publisher thread panicked (its panic boundary asked the servo to stop).
#[derive(Debug, Clone, Copy)]
struct PublisherPanicked;

/// The publisher thread: its own node and ports (ipc ports are !Send), then
/// [`run_publisher_with`] until `stop` (panicking after `panic_after` frames when a fault is
/// injected). A panic in it is caught and asks the servo (`control`) to stop. Returns once the
/// thread reported its ports ready.
fn spawn_publisher<'scope>(
    scope: &'scope std::thread::Scope<'scope, '_>,
    mut consumer: Consumer<'scope, FramePair, HANDOFF_CAPACITY>,
    names: ServiceNames,
    (stop, control): (&'scope AtomicBool, &'scope LoopControl),
    panic_after: Option<u64>,
) -> Result<ScopedJoinHandle<'scope, PublisherEnd>, RunError> {
    let (pub_tx, pub_rx) = mpsc::channel::<Result<(), String>>();
    let publisher = std::thread::Builder::new()
        .name("publisher".into())
        .spawn_scoped(scope, move || -> PublisherEnd {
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
                    let counts = catch_unwind(AssertUnwindSafe(|| {
                        run_publisher_with(&mut consumer, &mut sink, stop, panic_after)
                    }));
                    if counts.is_err() {
                        // the servo ramps down as on SIGINT; the supervisor reports it
                        control.request_stop();
                    }
                    drop(sink);
                    drop(node);
                    counts.map_err(|_| PublisherPanicked)
                }
                Err(e) => {
                    let _ = pub_tx.send(Err(e));
                    Ok((0, 0))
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
        ScopedJoinHandle<'scope, Option<GuardedEnd>>,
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
        .spawn_scoped(scope, move || -> Option<GuardedEnd> {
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
            // the panic boundary: a panic ramps the force out through the limiter
            let end = run_guarded(&mut servo, &mut clock, control);
            servo.stats().servo_builds.store(
                deform_core::physics::region_builds_on_this_thread(),
                Ordering::Relaxed,
            );
            // release the device (write zero, forces off, close), guarded too
            let _ = catch_unwind(AssertUnwindSafe(move || drop(servo.stop())));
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
///
/// The watchdog runs here: a servo thread silent for more than `STALL_PERIODS` periods is
/// reported once per stall (and its resumption), with the `stalled` bit on telemetry.
/// `panic_at` (fault injection) panics once the servo has ticked that many times.
fn supervise(
    config: &ServerConfig,
    services: &Services,
    replay: Option<&ReplayEnd>,
    (control, stats): (&LoopControl, &ServoStats),
    (servo, publisher): (
        &ScopedJoinHandle<'_, Option<GuardedEnd>>,
        &ScopedJoinHandle<'_, PublisherEnd>,
    ),
    panic_at: Option<u64>,
    telemetry: &mut impl FnMut(),
) {
    let started = Instant::now();
    let period = Duration::from_secs_f64(config.telemetry_period_s.clamp(0.01, 1.0));
    let mut last_log = Instant::now();
    let mut replay_reported = false;
    let rate = config.servo.rate_hz;
    let tick_ns = (1e9 / rate).round() as u64;
    let mut watchdog = Watchdog::new(STALL_PERIODS * tick_ns);
    let mut faults = FaultLog::default();
    loop {
        match wait_for_signals(&services.node, period) {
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
        if !servo.is_finished() {
            watch(&mut watchdog, stats, tick_ns);
        }
        faults.log(stats);
        if let Some(n) = panic_at
            && stats.ticks.load(Ordering::Relaxed) >= n
        {
            panic!("fault injection: supervisor panic");
        }
        let _ = services.scene_pub.update_connections();
        telemetry();
        if last_log.elapsed() >= Duration::from_secs(1) {
            last_log = Instant::now();
            log_stats(stats);
        }
        if servo.is_finished() || publisher.is_finished() || control.stop_requested() {
            break;
        }
    }
}

/// The log of the servo's faults, at the supervisor's poll rate: each fault kind the first time
/// it is seen, and every latch (force ramping to zero) and clear (force ramping back in).
#[derive(Debug, Default)]
struct FaultLog {
    seen: u32,
    latched: bool,
}

impl FaultLog {
    fn log(&mut self, stats: &ServoStats) {
        use wire_bridge::faults::{SERVO_INFO, describe};
        // latched first: its Release store follows the tick's fault bits
        let latched = stats.latched.load(Ordering::Acquire);
        let bits = stats.fault_bits.load(Ordering::Relaxed);
        let new = bits & !self.seen;
        self.seen |= new;
        if new & !SERVO_INFO != 0 {
            tracing::warn!(faults = %describe(new & !SERVO_INFO), "fault first seen");
        }
        if new & SERVO_INFO != 0 {
            tracing::info!(timing = %describe(new & SERVO_INFO), "timing first seen");
        }
        if latched != self.latched {
            self.latched = latched;
            let now = wire_bridge::faults::describe(stats.last_faults.load(Ordering::Relaxed));
            if latched {
                tracing::warn!(faults = %now, "fault latched: the force ramps to zero");
            } else {
                tracing::info!("fault cleared: the force ramps back in");
            }
        }
    }
}

/// One watchdog check: reports a servo thread silent for too long, and its resumption.
fn watch(watchdog: &mut Watchdog, stats: &ServoStats, tick_ns: u64) {
    let now = wire_bridge::clock::monotonic_ns();
    let last = stats.last_tick_ns.load(Ordering::Relaxed);
    let ticks = stats.ticks.load(Ordering::Relaxed);
    match watchdog.check(now, last, ticks) {
        Some(WatchdogEvent::Stalled { silent_ns }) => {
            let _ = stats.watchdog_stalls.fetch_add(1, Ordering::Relaxed);
            let _ = stats
                .fault_bits
                .fetch_or(wire_bridge::faults::SERVO_STALLED, Ordering::Relaxed);
            tracing::warn!(
                silent_ms = format_args!("{:.1}", silent_ns as f64 * 1e-6),
                periods = silent_ns / tick_ns.max(1),
                "watchdog: the servo thread has not ticked (stalled)"
            );
        }
        Some(WatchdogEvent::Resumed { after_ns }) => {
            tracing::info!(
                stalled_ms = format_args!("{:.1}", after_ns as f64 * 1e-6),
                "watchdog: the servo thread ticks again; the first tick is slew-limited per period"
            );
        }
        None => {}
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

/// Asks the servo to stop (the supervisor is done), joins it (it has ramped the force to zero
/// and released the device), then stops and joins the publisher once it has drained the
/// queue. Returns the loop's end, or [`RunError::Panicked`] naming the thread that panicked.
fn stop(
    servo: ScopedJoinHandle<'_, Option<GuardedEnd>>,
    publisher: ScopedJoinHandle<'_, PublisherEnd>,
    publisher_stop: &AtomicBool,
    control: &LoopControl,
) -> Result<Ended, RunError> {
    control.request_stop();
    let end = servo.join();
    publisher_stop.store(true, Ordering::Release);
    let published = publisher.join();
    let end = match end {
        Err(_) => return Err(RunError::ServoPanicked),
        Ok(None) => Ended::NotStarted,
        Ok(Some(GuardedEnd::Ended(e))) => Ended::Loop(e),
        Ok(Some(GuardedEnd::Panicked(p))) => {
            tracing::error!(
                ticks = p.ticks,
                ramp_writes = p.ramp_writes,
                ramped_to_zero = p.ramped_to_zero,
                "the servo thread panicked; the force was ramped out and the device released"
            );
            return Err(RunError::Panicked {
                thread: "servo",
                ramped_to_zero: p.ramped_to_zero,
            });
        }
    };
    match published {
        Ok(Ok((sent, failed))) => {
            tracing::info!(sent, failed, "publisher drained");
            Ok(end)
        }
        Ok(Err(PublisherPanicked)) | Err(_) => {
            tracing::error!("the publisher thread panicked; the servo ramped the force to zero");
            Err(RunError::Panicked {
                thread: "publisher",
                ramped_to_zero: matches!(end, Ended::Loop(e) if e.ramped_to_zero),
            })
        }
    }
}

/// The end-of-run summary from the statistics and the loop's end.
fn summarise(
    stats: &ServoStats,
    rate: f64,
    end: Ended,
    refusals: Vec<String>,
) -> Result<RunSummary, RunError> {
    let Ended::Loop(end) = end else {
        return Err(RunError::ServoStart("servo thread ended early".into()));
    };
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
        fault_ticks = stats.fault_ticks.load(Ordering::Relaxed),
        faults = %wire_bridge::faults::describe(stats.fault_bits.load(Ordering::Relaxed)),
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
        max_force_step_n: stats.max_force_step(),
        stalls: stats.stalls.load(Ordering::Relaxed),
        watchdog_stalls: stats.watchdog_stalls.load(Ordering::Relaxed),
        rt_refusals,
        duration_s,
        servo_builds: stats.servo_builds.load(Ordering::Relaxed),
        builder_builds: 0,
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
