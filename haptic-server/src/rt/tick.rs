//! The servo tick (docs/runtime.md §2): one call does
//!
//! ```text
//! read device -> tool pose (world) -> physics: contact, force, skeleton, anchors
//!   -> limit -> write device (once) -> publish anchors + device -> count
//! ```
//!
//! Lifecycle (docs/runtime.md §3): `Servo::new(config, ...)` sizes every buffer; `start` opens,
//! calibrates and enables the device; `tick` runs allocation-free, lock-free and log-free;
//! `begin_stop` ramps the force to zero; `stop` releases the device.
//!
//! Tools: one follows the device; a multi-tool scene's other tools are script-driven
//! ([`ScriptedTools`]: `Scene::scripted_tool_position(i, t)` with `t` = time since the first
//! tick) and move before the physics steps. Every tool's position goes on the wire
//! (`DeviceFrame::tool_positions`, `tool_count`); only the device tool's force (and torque)
//! is written to the device.
//!
//! Frames: the device reports in its own frame; `world_T_device` maps it into the world
//! (the object's frame). Forces are computed in the world and rotated back for the device.
//! Wire frames carry world-frame values.
//!
//! Faults (docs/runtime.md §4, docs/reliability.md): a fault in reading (not open, NaN, out of
//! workspace, an I/O error), a frozen reading (its timestamp repeated [`FROZEN_TICKS`] times),
//! a position jump (faster than [`MAX_SPEED_M_PER_S`] between readings), a failed write, a
//! stopped device scheduler or a fatal physics fault is counted and **latches**: the force
//! ramps to zero through the limiter, and only once it is zero and the device has been
//! healthy for [`RECOVERY_TICKS`] ticks does it ramp back in. [`WRITE_FAILS_TO_DISABLE`]
//! failed writes in a row also switch the device's force output off (a failed write leaves the
//! motors with the last force); recovery switches it back on and ramps in from zero.
//! Timing (`overrun`: woke more than a period late; `stalled`: more than
//! [`STALL_PERIODS`](super::STALL_PERIODS) periods since the previous tick) is named on the
//! wire but is no fault of the force: the limiter bounds the tick after it to `slew * period`.
//! Nothing non-finite reaches the device or the wire.
use std::sync::Arc;
use std::sync::atomic::Ordering;

use deform_core::contact::{Probe, ToolState};
use deform_core::physics::{Physics, TickOutput};
use deform_core::scene::Scene;
use shm_protocol::{
    AnchorFrame, DeviceFrame, Header, MAX_ANCHORS, MAX_CONTACTS, MAX_TOOLS, WirePayload,
};

use super::clock::Clock;
use super::stats::ServoStats;
use crate::device::{
    Clocking, DeviceFault, DeviceOpenError, DeviceState, ForceCommand, ForceLimiter, HapticDevice,
    LimiterParameters, VelocityEstimator,
};
use crate::ipc::TickSink;
use crate::math::{Iso3, Real, Vec3};
use wire_bridge::faults::{
    PHYSICS_FATAL, SERVO_COMMAND_REJECTED, SERVO_FROZEN_READING, SERVO_INFO, SERVO_OVERRUN,
    SERVO_POSITION_JUMP, SERVO_PUBLISH_FAILED, SERVO_STALLED, SERVO_WRITE_FAILED, physics_bits,
};

/// Healthy ticks in a row (after the force reached zero) before a latched fault clears.
pub const RECOVERY_TICKS: u32 = 20;
/// Readings with the same timestamp in a row that make a frozen reading.
pub const FROZEN_TICKS: u32 = 5;
/// Failed writes in a row after which the device's force output is switched off.
pub const WRITE_FAILS_TO_DISABLE: u32 = 3;
/// The fastest the end effector may move between two readings \[m/s\] (a hand moves at most a
/// few m/s); faster is a position jump. A margin of [`JUMP_MARGIN_RESOLUTIONS`] encoder
/// quanta is added.
pub const MAX_SPEED_M_PER_S: Real = 5.0;
/// Encoder quanta added to the jump bound (quantisation and noise).
pub const JUMP_MARGIN_RESOLUTIONS: Real = 10.0;

/// Servo configuration (everything `new` needs besides device, physics and sink).
#[derive(Debug, Clone, PartialEq)]
pub struct ServoConfig {
    /// Tick rate \[Hz\], 1..=10 000. Default 1000.
    pub rate_hz: Real,
    /// Maps device coordinates into the world (object) frame. Default identity.
    pub world_t_device: Iso3,
    /// The tool's probe. Default: a 10 mm sphere (the paper's S1/S2 probe).
    pub probe: Probe,
    /// Scene hash stamped on every frame. Default 0.
    pub scene_hash: u64,
    /// Force limiter knobs.
    pub limiter: LimiterParameters,
    /// Velocity estimator window \[samples\]. Default 8 (8 ms at 1 kHz).
    pub velocity_window: usize,
    /// A multi-tool scene's script-driven tools; `None` (the default): one tool, the device's.
    pub scripted: Option<ScriptedTools>,
}

/// The tools of a multi-tool scene: one follows the device, the others (`driven_by =
/// "script"`, the fingers of a scripted hand) follow `scene.scripted_tool_position(i, t)`
/// with the servo's own clock, `t` = time since the loop's first tick \[s\].
///
/// ```text
/// tool i == device_tool   world_T_tool = world_T_device * device_T_tool (the reading)
/// tool i != device_tool   world_T_tool = translation(script_i(t)), identity rotation
///                         velocity_i   = (p_i(t_k) - p_i(t_{k-1})) / (t_k - t_{k-1})
/// force to the device     tool_forces[device_tool] only (the others are the hand's)
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct ScriptedTools {
    /// The scene: its tools in order (probes, motions).
    pub scene: Arc<Scene>,
    /// Index of the device-driven tool in `scene.tools`.
    pub device_tool: usize,
}

impl Default for ServoConfig {
    fn default() -> Self {
        Self {
            rate_hz: 1000.0,
            world_t_device: Iso3::identity(),
            probe: Probe::Sphere { radius: 0.010 },
            scene_hash: 0,
            limiter: LimiterParameters::default(),
            velocity_window: 8,
            scripted: None,
        }
    }
}

/// Why a servo could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ServoBuildError {
    /// The rate is not in 1..=10 000 Hz. Fix: `--rate-hz` in that range.
    #[error("rate {0} Hz is out of range; use 1..=10000 Hz")]
    BadRate(Real),
    /// The physics has more anchors than the wire carries. Fix: fewer anchors (at most
    /// `shm_protocol::MAX_ANCHORS`).
    #[error("the model has {count} anchors but the wire carries at most {max}; use fewer anchors")]
    TooManyAnchors {
        /// The physics' anchors.
        count: usize,
        /// The wire's capacity.
        max: usize,
    },
    /// The physics reports more regions than the wire carries. Fix: lower `max_contacts`.
    #[error(
        "the model reports up to {count} regions but the wire carries at most {max}; lower max_contacts"
    )]
    TooManyRegions {
        /// The physics' capacity.
        count: usize,
        /// The wire's capacity.
        max: usize,
    },
    /// The physics accepts no tool. Fix: size the physics for at least one tool.
    #[error("the model accepts no tool; size it for at least one")]
    NoTool,
    /// The probe is not finite and positive. Fix: a positive radius.
    #[error("probe shape is invalid: {0:?}; use a positive radius")]
    BadProbe(Probe),
    /// `world_t_device` is not finite. Fix: a finite transform.
    #[error("world_T_device is not finite")]
    BadTransform,
    /// More tools than the physics or the wire accepts. Fix: at most `max` tools.
    #[error("the scene has {count} tools but at most {max} are accepted; use fewer tools")]
    TooManyTools {
        /// Tools asked for.
        count: usize,
        /// The capacity (the physics', or the wire's `MAX_TOOLS`).
        max: usize,
    },
    /// `scripted.device_tool` is not a tool of the scene. Fix: the index of the
    /// device-driven tool.
    #[error("device tool index {index} is not a tool of the scene ({count} tools)")]
    BadDeviceTool {
        /// The index given.
        index: usize,
        /// The scene's tools.
        count: usize,
    },
}

/// Why a servo could not start.
#[derive(Debug, thiserror::Error)]
pub enum ServoStartError {
    /// The device could not be opened or calibrated. Fix: see the inner error.
    #[error("device: {0}")]
    Open(#[from] DeviceOpenError),
    /// Force output could not be enabled. Fix: check the device's amplifiers / e-stop.
    #[error("enabling forces failed: {0}")]
    Enable(DeviceFault),
}

/// What one tick did (for tests; the loop only counts).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TickReport {
    /// Force written (device frame) \[N\].
    pub force: Vec3,
    /// Fault bits of this tick (layout: `wire_bridge::faults`).
    pub faults: u32,
}

/// The assembled tick.
pub struct Servo<D: HapticDevice, F: Physics, K: TickSink> {
    config: ServoConfig,
    period_ns: u64,
    limiter: ForceLimiter<D>,
    physics: F,
    sink: K,
    stats: Arc<ServoStats>,
    state: DeviceState,
    velocity: VelocityEstimator,
    tools: Vec<ToolState>,
    device_tool: usize,
    /// `world_t_device` is exactly the identity (tool poses are taken as read).
    identity_frame: bool,
    out: TickOutput,
    anchors: AnchorFrame,
    device: DeviceFrame,
    sequence: u64,
    last_start_ns: Option<u64>,
    /// First tick's time: the scripted tools' clock origin.
    first_tick_ns: Option<u64>,
    /// A fault is latched: the force ramps out until it is zero and the device healthy again.
    latched: bool,
    /// Healthy ticks in a row while latched.
    healthy_streak: u32,
    /// The previous reading's timestamp, and how many times in a row it repeated.
    last_reading_ns: Option<u64>,
    same_reading: u32,
    /// The servo time of the previous read.
    last_read_t: Option<u64>,
    /// The last finite reading: time \[ns\] and position (device frame).
    last_position: Option<(u64, Vec3)>,
    /// Failed writes in a row.
    write_fails: u32,
    /// The force output was switched off after failed writes.
    output_disabled: bool,
    /// Fault bits noted between ticks (a stopped device scheduler), taken by the next tick.
    pending: u32,
}

impl<D: HapticDevice, F: Physics, K: TickSink> core::fmt::Debug for Servo<D, F, K> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Servo")
            .field("rate_hz", &self.config.rate_hz)
            .field("sequence", &self.sequence)
            .finish_non_exhaustive()
    }
}

impl<D: HapticDevice, F: Physics, K: TickSink> Servo<D, F, K> {
    /// Assembles the tick and sizes every buffer.
    ///
    /// # Errors
    ///
    /// [`ServoBuildError`].
    pub fn new(
        config: ServoConfig,
        device: D,
        physics: F,
        sink: K,
        stats: Arc<ServoStats>,
    ) -> Result<Self, ServoBuildError> {
        if !(config.rate_hz.is_finite() && (1.0..=10_000.0).contains(&config.rate_hz)) {
            return Err(ServoBuildError::BadRate(config.rate_hz));
        }
        if physics.anchor_count() > MAX_ANCHORS {
            return Err(ServoBuildError::TooManyAnchors {
                count: physics.anchor_count(),
                max: MAX_ANCHORS,
            });
        }
        if physics.max_regions() > MAX_CONTACTS {
            return Err(ServoBuildError::TooManyRegions {
                count: physics.max_regions(),
                max: MAX_CONTACTS,
            });
        }
        if physics.max_tools() == 0 {
            return Err(ServoBuildError::NoTool);
        }
        if !config.probe.is_valid() {
            return Err(ServoBuildError::BadProbe(config.probe));
        }
        let t = &config.world_t_device;
        if !(t.translation.vector.iter().all(|x| x.is_finite())
            && t.rotation.coords.iter().all(|x| x.is_finite()))
        {
            return Err(ServoBuildError::BadTransform);
        }
        let device_tool_state = ToolState {
            world_t_tool: config.world_t_device,
            probe: config.probe,
            velocity: Vec3::zeros(),
        };
        let (tools, device_tool) = match &config.scripted {
            None => (vec![device_tool_state], 0), // rt-ok: sized once in new
            Some(s) => {
                let count = s.scene.tools.len();
                if s.device_tool >= count {
                    return Err(ServoBuildError::BadDeviceTool {
                        index: s.device_tool,
                        count,
                    });
                }
                let tools: Vec<ToolState> = s
                    .scene
                    .probes()
                    .into_iter()
                    .enumerate()
                    .map(|(i, probe)| {
                        if i == s.device_tool {
                            return device_tool_state;
                        }
                        let p = s.scene.scripted_tool_position(i, 0.0).unwrap_or([0.0; 3]);
                        ToolState {
                            world_t_tool: Iso3::translation(p[0], p[1], p[2]),
                            probe,
                            velocity: Vec3::zeros(),
                        }
                    })
                    .collect();
                if let Some(bad) = tools.iter().find(|t| !t.probe.is_valid()) {
                    return Err(ServoBuildError::BadProbe(bad.probe));
                }
                (tools, s.device_tool)
            }
        };
        let max_tools = physics.max_tools().min(MAX_TOOLS);
        if tools.len() > max_tools {
            return Err(ServoBuildError::TooManyTools {
                count: tools.len(),
                max: max_tools,
            });
        }
        let period_ns = (1e9 / config.rate_hz).round() as u64;
        let out = TickOutput::for_physics(&physics, tools.len());
        let anchors = AnchorFrame {
            header: Header::for_payload::<AnchorFrame>(config.scene_hash),
            anchor_count: physics.anchor_count() as u32,
            ..AnchorFrame::default()
        };
        let device_frame = DeviceFrame {
            header: Header::for_payload::<DeviceFrame>(config.scene_hash),
            tool_count: tools.len() as u32,
            ..DeviceFrame::default()
        };
        // A pause of 5 periods restarts the velocity estimate.
        let velocity = VelocityEstimator::new(config.velocity_window, 5 * period_ns);
        let identity_frame = config.world_t_device == Iso3::identity();
        let mut limiter = ForceLimiter::new(device, config.limiter);
        // every limit per tick, never per wall-clock gap (a stall is one period)
        limiter.set_tick_period_ns(period_ns);
        Ok(Self {
            limiter,
            period_ns,
            config,
            physics,
            sink,
            stats,
            state: DeviceState::default(),
            velocity,
            tools,
            device_tool,
            identity_frame,
            out,
            anchors,
            device: device_frame,
            sequence: 0,
            last_start_ns: None,
            first_tick_ns: None,
            latched: false,
            healthy_streak: 0,
            last_reading_ns: None,
            same_reading: 0,
            last_read_t: None,
            last_position: None,
            write_fails: 0,
            output_disabled: false,
            pending: 0,
        })
    }

    /// Tick period \[ns\].
    pub fn period_ns(&self) -> u64 {
        self.period_ns
    }

    /// The device's clocking mode.
    pub fn clocking(&self) -> Clocking {
        self.limiter.device().info().clocking
    }

    /// The statistics this servo writes.
    pub fn stats(&self) -> &Arc<ServoStats> {
        &self.stats
    }

    /// The limiter (read-only).
    pub fn limiter(&self) -> &ForceLimiter<D> {
        &self.limiter
    }

    /// The last anchor frame built.
    pub fn anchor_frame(&self) -> &AnchorFrame {
        &self.anchors
    }

    /// Opens, calibrates and enables the device (force ramps in from zero).
    ///
    /// # Errors
    ///
    /// [`ServoStartError`].
    pub fn start(&mut self) -> Result<(), ServoStartError> {
        self.limiter.open()?;
        self.limiter.enable().map_err(ServoStartError::Enable)?;
        self.velocity.reset();
        self.last_start_ns = None;
        self.first_tick_ns = None;
        self.latched = false;
        self.healthy_streak = 0;
        self.last_reading_ns = None;
        self.same_reading = 0;
        self.last_read_t = None;
        self.last_position = None;
        self.write_fails = 0;
        self.output_disabled = false;
        self.pending = 0;
        Ok(())
    }

    /// Notes fault bits seen between ticks (the loop's failed `wait_frame`: a stopped device
    /// scheduler); the next tick reports them and latches.
    pub fn note_fault(&mut self, bits: u32) {
        self.pending |= bits;
    }

    /// Whether a fault is latched (the force is ramping out or held at zero).
    pub fn fault_latched(&self) -> bool {
        self.latched
    }

    /// After a panic on the servo thread: ramps the force out through the limiter, one write
    /// of the ramp per period (sleeping to absolute deadlines, or on the device's frames),
    /// until it is zero or [`STOP_TICKS`](super::STOP_TICKS) writes. Returns the writes made
    /// and whether the force reached zero. Allocation-free; nothing but the limiter is used,
    /// so a half-finished tick does not matter.
    pub fn ramp_out_after_panic<C: Clock>(&mut self, clock: &mut C) -> (u64, bool) {
        self.limiter.ramp_out();
        let period = self.period_ns;
        let device_clocked = matches!(self.clocking(), Clocking::DeviceClocked { .. });
        let mut deadline = clock.now_ns().saturating_add(period);
        let mut writes = 0u64;
        while !self.limiter.is_quiet() {
            if writes >= super::STOP_TICKS {
                return (writes, false);
            }
            if device_clocked {
                let _ = self.limiter.wait_frame(super::MAX_CATCH_UP * period);
            } else {
                clock.sleep_until(deadline);
            }
            let t = clock.now_ns();
            let _ = self.limiter.write(t, &ForceCommand::zero());
            writes += 1;
            deadline = deadline.saturating_add(period);
            if t > deadline.saturating_add(super::MAX_CATCH_UP * period) {
                deadline = t.saturating_add(period);
            }
        }
        (writes, true)
    }

    /// Device-clocked drivers: waits for the next device frame.
    ///
    /// # Errors
    ///
    /// The device's [`DeviceFault`].
    pub fn wait_frame(&mut self, timeout_ns: u64) -> Result<u64, DeviceFault> {
        self.limiter.wait_frame(timeout_ns)
    }

    /// Starts ramping the force to zero (shutdown).
    pub fn begin_stop(&mut self) {
        self.limiter.ramp_out();
    }

    /// Whether the force has reached zero after [`Servo::begin_stop`].
    pub fn is_quiet(&self) -> bool {
        self.limiter.is_quiet()
    }

    /// Writes zero, disables forces, closes the device and gives it back.
    pub fn stop(mut self) -> D {
        self.limiter.shutdown();
        self.limiter.into_inner()
    }

    /// Like [`Servo::stop`], also giving back the sink.
    pub fn stop_into_parts(mut self) -> (D, K) {
        self.limiter.shutdown();
        (self.limiter.into_inner(), self.sink)
    }

    /// One tick at deadline `deadline_ns`. Allocation-free, lock-free, log-free.
    ///
    /// ```text
    /// clock_in -> read -> tools_in_world -> physics (finite reading only)
    ///   -> limit_and_write -> publish -> count
    /// ```
    pub fn tick<C: Clock>(&mut self, clock: &C, deadline_ns: u64, stopping: bool) -> TickReport {
        let t = clock.now_ns();
        let stats_arc = Arc::clone(&self.stats);
        let stats = &*stats_arc;
        let (prev_start, t0, timing) = self.clock_in(stats, t, deadline_ns);
        let (pose, mut faults, mut healthy) = self.read(t);
        faults |= timing | self.pending;
        if self.pending != 0 || self.write_fails > 0 {
            // a stopped scheduler, or the previous write did not reach the device
            healthy = false;
        }
        self.pending = 0;
        self.tools_in_world(t, t0, prev_start, pose);
        let mut world_force = Vec3::zeros();
        if pose.is_some() {
            let (force, bits, ok) = self.physics();
            world_force = force;
            faults |= bits;
            healthy &= ok;
        }
        let latched = self.latch(healthy);
        let (written, bits) = self.limit_and_write(stats, t, stopping || latched, world_force);
        faults |= bits;
        faults |= self.publish(clock, stats, faults, &written);
        count(stats, t, faults);
        stats.last_faults.store(faults, Ordering::Relaxed);
        stats.latched.store(self.latched, Ordering::Release);
        TickReport {
            force: written.force,
            faults,
        }
    }

    /// Latches a fault (`healthy` false) or clears it once the force is zero and the device
    /// has been healthy for [`RECOVERY_TICKS`] ticks (switching a disabled output back on:
    /// the gain ramps in from zero). Returns whether the force must ramp out.
    fn latch(&mut self, healthy: bool) -> bool {
        if !healthy {
            self.latched = true;
            self.healthy_streak = 0;
            return true;
        }
        if self.latched {
            self.healthy_streak = self.healthy_streak.saturating_add(1);
            if self.healthy_streak >= RECOVERY_TICKS && self.limiter.is_quiet() {
                if self.output_disabled {
                    if self.limiter.enable().is_err() {
                        self.healthy_streak = 0;
                        return true;
                    }
                    self.output_disabled = false;
                }
                self.latched = false;
            }
        }
        self.latched
    }

    /// Records the tick's lateness and period; returns the previous tick's start, the first
    /// tick's time (the scripted tools' clock origin) and the timing bits (`overrun`,
    /// `stalled`).
    fn clock_in(
        &mut self,
        stats: &ServoStats,
        t: u64,
        deadline_ns: u64,
    ) -> (Option<u64>, u64, u32) {
        let late = t.saturating_sub(deadline_ns);
        stats.lateness.record(late);
        let mut timing = 0u32;
        if late > self.period_ns {
            timing |= SERVO_OVERRUN;
        }
        let prev_start = self.last_start_ns;
        if let Some(t0) = prev_start {
            let gap = t.saturating_sub(t0);
            stats.period.record(gap);
            if gap > super::STALL_PERIODS * self.period_ns {
                timing |= SERVO_STALLED;
                let _ = stats.stalls.fetch_add(1, Ordering::Relaxed);
            }
        } else if stats.ticks.load(Ordering::Relaxed) == 0 {
            stats.first_tick_ns.store(t, Ordering::Relaxed);
        }
        self.last_start_ns = Some(t);
        let t0 = *self.first_tick_ns.get_or_insert(t);
        (prev_start, t0, timing)
    }

    /// Reads the device through the limiter. Returns the tool pose (device frame; `None` when
    /// not finite), the fault bits and whether the reading is healthy.
    fn read(&mut self, t: u64) -> (Option<Iso3>, u32, bool) {
        let mut faults = 0u32;
        let mut healthy = true;
        if let Err(f) = self.limiter.read(t, &mut self.state) {
            faults |= f.bit();
            healthy = false;
        }
        // frozen: the reading's timestamp repeats while the servo's clock moves on (catch-up
        // ticks at one instant of a mock clock are not frozen readings)
        let time = self.state.time_ns;
        if self.last_reading_ns != Some(time) {
            self.same_reading = 1;
        } else if self.last_read_t != Some(t) {
            self.same_reading = self.same_reading.saturating_add(1);
        }
        self.last_reading_ns = Some(time);
        self.last_read_t = Some(t);
        if self.same_reading >= FROZEN_TICKS {
            faults |= SERVO_FROZEN_READING;
            healthy = false;
        }
        let pose = self.state.device_t_tool;
        let finite = pose.translation.vector.iter().all(|x| x.is_finite())
            && pose.rotation.coords.iter().all(|x| x.is_finite());
        if !finite {
            faults |= DeviceFault::NonFiniteReading.bit();
            healthy = false;
        } else {
            let p = pose.translation.vector;
            if let Some((t_prev, p_prev)) = self.last_position {
                // over the time between the readings, at least a period (catch-up ticks)
                let dt = time.saturating_sub(t_prev).max(self.period_ns) as Real * 1e-9;
                let resolution = self.limiter.device().info().position_resolution_m;
                let bound = MAX_SPEED_M_PER_S * dt + JUMP_MARGIN_RESOLUTIONS * resolution;
                if (p - p_prev).norm() > bound {
                    faults |= SERVO_POSITION_JUMP;
                    healthy = false;
                }
            }
            self.last_position = Some((time, p));
        }
        (finite.then_some(pose), faults, healthy)
    }

    /// Moves the scripted tools to their positions at `t - t0`, then (a finite reading only)
    /// the device tool to `world_T_device * pose` with the device's (or the estimated)
    /// velocity.
    fn tools_in_world(&mut self, t: u64, t0: u64, prev_start: Option<u64>, pose: Option<Iso3>) {
        if let Some(s) = &self.config.scripted {
            let t_scene = t.saturating_sub(t0) as Real * 1e-9;
            let dt = prev_start.map_or(0.0, |p| t.saturating_sub(p) as Real * 1e-9);
            for (i, tool) in self.tools.iter_mut().enumerate() {
                if i == s.device_tool {
                    continue;
                }
                if let Some(p) = s.scene.scripted_tool_position(i, t_scene) {
                    tool.move_to(p, dt);
                }
            }
        }
        let Some(pose) = pose else {
            return;
        };
        let estimate = self.velocity.push(t, pose.translation.vector);
        let v_dev = self
            .limiter
            .device()
            .measured_velocity()
            .unwrap_or(estimate);
        self.state.velocity = v_dev;
        let w = &self.config.world_t_device;
        let tool = &mut self.tools[self.device_tool];
        if self.identity_frame {
            // exact: no `0 + x` rounding of -0.0 (a replay reproduces its recording's bits)
            tool.world_t_tool = pose;
            tool.velocity = v_dev;
        } else {
            tool.world_t_tool = w * pose;
            tool.velocity = w.rotation * v_dev;
        }
    }

    /// Steps the physics. Returns the device tool's world force (zero when not finite), the
    /// physics' fault bits and whether the step is healthy (no fatal fault, a finite force).
    fn physics(&mut self) -> (Vec3, u32, bool) {
        self.physics.step(&self.tools, &mut self.out);
        let bits = physics_bits(&self.out.faults);
        let mut healthy = bits & PHYSICS_FATAL == 0;
        let mut world_force = self
            .out
            .tool_forces
            .get(self.device_tool)
            .copied()
            .unwrap_or_else(Vec3::zeros);
        if !world_force.iter().all(|x| x.is_finite()) {
            world_force = Vec3::zeros();
            healthy = false;
        }
        (world_force, bits, healthy)
    }

    /// Ramps the force out (`ramp_out`: stopping or unhealthy) or back in, rotates the world
    /// force and the device tool's torque into the device frame and writes them once through
    /// the limiter. Returns what was written and the fault bits of the write.
    fn limit_and_write(
        &mut self,
        stats: &ServoStats,
        t: u64,
        ramp_out: bool,
        world_force: Vec3,
    ) -> (ForceCommand, u32) {
        if ramp_out {
            self.limiter.ramp_out();
        } else {
            self.limiter.resume();
        }
        let mut world_torque = self
            .out
            .tool_torques
            .get(self.device_tool)
            .copied()
            .unwrap_or_else(Vec3::zeros);
        if !world_torque.iter().all(|x| x.is_finite()) {
            world_torque = Vec3::zeros();
        }
        let device_r_world = self.config.world_t_device.rotation.inverse();
        let cmd = ForceCommand {
            force: device_r_world * world_force,
            torque: device_r_world * world_torque,
        };
        let mut faults = 0u32;
        let before = self.limiter.last_written().force;
        let written = match self.limiter.write(t, &cmd) {
            Ok(r) => {
                self.write_fails = 0;
                if r.rejected {
                    faults |= SERVO_COMMAND_REJECTED;
                }
                r.written
            }
            Err(f) => {
                faults |= f.bit() | SERVO_WRITE_FAILED;
                self.write_fails = self.write_fails.saturating_add(1);
                if self.write_fails >= WRITE_FAILS_TO_DISABLE && !self.output_disabled {
                    // the motors hold the last force a failed write left: switch them off
                    self.limiter.disable_output();
                    self.output_disabled = true;
                }
                ForceCommand::zero()
            }
        };
        stats.record_force(written.force.norm());
        if !self.output_disabled {
            // the step the motors saw (a failed write changes nothing on them)
            stats.record_force_step((self.limiter.last_written().force - before).norm());
        }
        (written, faults)
    }

    /// Fills the anchor and device frames (with `faults`), stamps and scrubs them and hands
    /// them to the sink. Returns `SERVO_PUBLISH_FAILED` (counted) when the sink refused them.
    fn publish<C: Clock>(
        &mut self,
        clock: &C,
        stats: &ServoStats,
        faults: u32,
        written: &ForceCommand,
    ) -> u32 {
        self.fill_frames(faults, written);
        let now = clock.now_ns();
        self.anchors.header.publish_time_ns = now;
        self.device.header.publish_time_ns = now;
        let _ = self.anchors.scrub();
        let _ = self.device.scrub();
        let mut bits = 0u32;
        if !self.sink.publish(&self.anchors, &self.device) {
            bits = SERVO_PUBLISH_FAILED;
            let _ = stats.publish_failures.fetch_add(1, Ordering::Relaxed);
        }
        self.sequence += 1;
        bits
    }

    fn fill_frames(&mut self, faults: u32, written: &ForceCommand) {
        let a = &mut self.anchors;
        a.header.flags = 0;
        a.header.sequence = self.sequence;
        a.header.device_time_ns = self.state.time_ns;
        a.faults = faults;
        for (dst, src) in a
            .displacement
            .iter_mut()
            .zip(&self.out.anchor_displacements)
        {
            *dst = [src.x, src.y, src.z];
        }
        for (dst, src) in a.force.iter_mut().zip(&self.out.anchor_forces) {
            *dst = [src.x, src.y, src.z];
        }
        let n = self.out.regions.len().min(MAX_CONTACTS);
        for (dst, src) in a.contacts.iter_mut().zip(&self.out.regions[..n]) {
            *dst = wire_bridge::region::to_wire(src);
        }
        a.contact_count = n as u32;

        let d = &mut self.device;
        let w = &self.config.world_t_device;
        let world_tool = self.tools[self.device_tool].world_t_tool;
        d.header.flags = 0;
        d.header.sequence = self.sequence;
        d.header.device_time_ns = self.state.time_ns;
        d.buttons = self.state.buttons;
        d.forces_enabled = u32::from(self.limiter.device().forces_enabled());
        d.faults = faults;
        let p = world_tool.translation.vector;
        d.position = [p.x, p.y, p.z];
        let q = world_tool.rotation.coords;
        d.orientation = [q.x, q.y, q.z, q.w];
        let v = self.tools[self.device_tool].velocity;
        d.velocity = [v.x, v.y, v.z];
        let f = w.rotation * written.force;
        d.commanded_force = [f.x, f.y, f.z];
        let tq = w.rotation * written.torque;
        d.commanded_torque = [tq.x, tq.y, tq.z];
        for (dst, tool) in d.tool_positions.iter_mut().zip(&self.tools) {
            let p = tool.world_t_tool.translation.vector;
            *dst = [p.x, p.y, p.z];
        }
    }
}

/// Counts the tick: its fault bits (if any; timing bits alone are no fault tick), its time,
/// one more tick.
fn count(stats: &ServoStats, t: u64, faults: u32) {
    if faults != 0 {
        if faults & !SERVO_INFO != 0 {
            let _ = stats.fault_ticks.fetch_add(1, Ordering::Relaxed);
        }
        let _ = stats.fault_bits.fetch_or(faults, Ordering::Relaxed);
    }
    stats.last_tick_ns.store(t, Ordering::Relaxed);
    let _ = stats.ticks.fetch_add(1, Ordering::Relaxed);
}
