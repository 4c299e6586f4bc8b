//! The device abstraction: one trait for every haptic device, modelled on OpenHaptics' HD API
//! and CHAI3D's generic device, plus the code every driver shares (velocity estimation).
//!
//! ```text
//! lifecycle   open -> calibrate -> enable_forces(true) -> { read, write }* -> enable_forces(false) -> close
//! clocking    SelfClocked:    the server's loop sleeps to absolute deadlines and calls read/write
//!             DeviceClocked:  the device's own scheduler paces the loop; the server blocks in
//!                             wait_frame() and then calls read/write (OpenHaptics)
//! units       SI at the trait: metres, newtons, N·m, seconds; drivers convert at their boundary
//! frames      positions and forces in the DEVICE frame (origin = workspace centre); the server
//!             maps them into the world with its world_T_device transform
//! ```
//!
//! Errors come in two tiers (docs/runtime.md §4): setup errors ([`DeviceOpenError`],
//! [`DeviceCalibrateError`]) may own strings; the in-loop [`DeviceFault`] is `Copy` and never
//! allocates.
use crate::math::{Iso3, Point3, Real, Vec3};

#[cfg(feature = "openhaptics")]
pub mod openhaptics;

pub mod amplifier;
pub mod conformance;
pub mod faulty;
pub mod limiter;
pub mod replay;
pub mod simulated;

pub use faulty::{FaultInjecting, FaultKind, FaultWindow};
pub use limiter::{ForceLimiter, LimiterParameters, LimiterReport};
pub use replay::{ReplayDevice, ReplayLoadError};
pub use simulated::{Script, SimulatedDevice, SimulatedParameters};

/// How the loop is paced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Clocking {
    /// The server sleeps to absolute deadlines (`clock_nanosleep(TIMER_ABSTIME)`).
    SelfClocked,
    /// The device's scheduler paces the loop at `rate_hz`; the server waits in
    /// [`HapticDevice::wait_frame`].
    DeviceClocked {
        /// The device scheduler's rate \[Hz\].
        rate_hz: Real,
    },
}

/// What a device is and can do (CHAI3D's `cHapticDeviceInfo`, OpenHaptics' `HD_NOMINAL_*`).
#[derive(Debug, Clone, PartialEq)]
pub struct DeviceInfo {
    /// Human-readable model name.
    pub name: String,
    /// Degrees of freedom sensed: 3 (position) or 6 (position + orientation).
    pub dof_in: u8,
    /// Degrees of freedom actuated: 3 (force) or 6 (force + torque).
    pub dof_out: u8,
    /// Radius of the sphere (about the device origin) the end effector can reach \[m\].
    pub workspace_radius_m: Real,
    /// Peak force the device may be commanded \[N\].
    pub max_force_n: Real,
    /// Force the device can hold indefinitely \[N\].
    pub max_continuous_force_n: Real,
    /// Peak torque on 6-output devices \[N·m\]; 0 on 3-output devices.
    pub max_torque_nm: Real,
    /// Stiffness the device renders stably at 1 kHz \[N/m\].
    pub nominal_stiffness_n_per_m: Real,
    /// Damping the device renders stably \[N·s/m\].
    pub nominal_damping_n_s_per_m: Real,
    /// Position resolution (encoder quantum at the end effector) \[m\].
    pub position_resolution_m: Real,
    /// How the loop is paced.
    pub clocking: Clocking,
}

impl DeviceInfo {
    /// SensAble/3D Systems PHANTOM Premium 1.5/6-DOF (the paper's device).
    ///
    /// ```text
    /// peak force 8.5 N, continuous 1.4 N          datasheet (Premium 1.5 High Force/6DOF)
    /// workspace 381 x 267 x 191 mm                -> 0.12 m sphere (brief)
    /// peak torque 515 mN·m (roll, pitch)          datasheet; yaw is lower (170 mN·m) [we use the lower bound below]
    /// stiffness 3.5 N/mm, position res. 0.03 mm   datasheet, approximate
    /// damping 3 N·s/m                              [our choice] a conservative rendering limit
    /// ```
    pub fn phantom_premium_1_5_6dof() -> Self {
        Self {
            name: "PHANTOM Premium 1.5/6DOF (simulated limits)".to_owned(),
            dof_in: 6,
            dof_out: 6,
            workspace_radius_m: 0.12,
            max_force_n: 8.5,
            max_continuous_force_n: 1.4,
            max_torque_nm: 0.17,
            nominal_stiffness_n_per_m: 3500.0,
            nominal_damping_n_s_per_m: 3.0,
            position_resolution_m: 3.0e-5,
            clocking: Clocking::SelfClocked,
        }
    }
}

/// The device state read in one tick (device frame, SI).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeviceState {
    /// `CLOCK_MONOTONIC` time of the reading \[ns\].
    pub time_ns: u64,
    /// End-effector pose in the device frame (translation \[m\], rotation).
    pub device_t_tool: Iso3,
    /// End-effector velocity from the shared [`VelocityEstimator`] \[m/s\].
    pub velocity: Vec3,
    /// Button bits (bit i = button i pressed).
    pub buttons: u32,
}

impl Default for DeviceState {
    fn default() -> Self {
        Self {
            time_ns: 0,
            device_t_tool: Iso3::identity(),
            velocity: Vec3::zeros(),
            buttons: 0,
        }
    }
}

impl DeviceState {
    /// The end-effector position \[m\] (device frame).
    pub fn position(&self) -> Point3 {
        Point3::from(self.device_t_tool.translation.vector)
    }
}

/// A force (and torque) command in the device frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceCommand {
    /// Force applied to the user's hand \[N\].
    pub force: Vec3,
    /// Torque \[N·m\] (ignored by 3-output devices).
    pub torque: Vec3,
}

impl ForceCommand {
    /// Zero force and torque.
    pub fn zero() -> Self {
        Self {
            force: Vec3::zeros(),
            torque: Vec3::zeros(),
        }
    }
}

/// An in-loop device fault. `Copy`, never allocates; the servo reacts by ramping force to zero.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum DeviceFault {
    /// `read`/`write` before `open` or after `close`. Fix: follow the lifecycle.
    #[error("device not open")]
    NotOpen,
    /// The device returned NaN or infinity. The reading is discarded.
    #[error("non-finite device reading")]
    NonFiniteReading,
    /// The end effector is outside the device's workspace sphere (a scripted motion that
    /// leaves it, or a broken encoder). The reading is clamped to the workspace.
    #[error("device reading outside the workspace")]
    OutOfWorkspace,
    /// The device's scheduler stopped or missed its frame (device-clocked drivers).
    #[error("device scheduler stopped or timed out")]
    SchedulerStopped,
    /// `wait_frame` on a self-clocked device.
    #[error("device is self-clocked")]
    NotDeviceClocked,
    /// A read or write did not reach the device (a bus or driver I/O error; the
    /// fault-injecting driver's `read-error` and `write-error`). The reading is discarded; a
    /// failed write leaves the device with the last force it received.
    #[error("device I/O error")]
    Io,
    /// A vendor error code (OpenHaptics `HDErrorInfo.errorCode`).
    #[error("vendor error {code:#06x}")]
    Vendor {
        /// The vendor's code.
        code: u32,
    },
}

impl DeviceFault {
    /// A bit for the wire's fault field (layout: `wire_bridge::faults`).
    pub const fn bit(self) -> u32 {
        use wire_bridge::faults as w;
        match self {
            DeviceFault::NotOpen => w::DEVICE_NOT_OPEN,
            DeviceFault::NonFiniteReading => w::DEVICE_NON_FINITE_READING,
            DeviceFault::OutOfWorkspace => w::DEVICE_OUT_OF_WORKSPACE,
            DeviceFault::SchedulerStopped => w::DEVICE_SCHEDULER_STOPPED,
            DeviceFault::NotDeviceClocked => w::DEVICE_NOT_DEVICE_CLOCKED,
            DeviceFault::Io => w::DEVICE_IO_ERROR,
            DeviceFault::Vendor { .. } => w::DEVICE_VENDOR_ERROR,
        }
    }
}

/// Why a device could not be opened.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum DeviceOpenError {
    /// The vendor SDK is not installed / not linked. Fix: install it (OpenHaptics: libHD) and
    /// rebuild with the feature, or use `--device simulated`.
    #[error(
        "{driver}: vendor SDK not available ({detail}); install it and rebuild, or use --device simulated"
    )]
    SdkMissing {
        /// Driver name.
        driver: &'static str,
        /// What was looked for.
        detail: &'static str,
    },
    /// No such device is connected or configured. Fix: plug it in / check the device name.
    #[error("{driver}: device {device:?} not found; check the cable and the device name")]
    NotFound {
        /// Driver name.
        driver: &'static str,
        /// The device name asked for.
        device: String,
    },
    /// The device is not calibrated and the driver cannot calibrate it by itself. Fix: `fix`
    /// says what to do with the device (the stylus in its inkwell, the arm in its reset
    /// pose), then start again.
    #[error("{driver}: the device is not calibrated; {fix}")]
    NotCalibrated {
        /// Driver name.
        driver: &'static str,
        /// What the user has to do.
        fix: &'static str,
    },
    /// `open` on an open device. Fix: `close` first.
    #[error("device already open")]
    AlreadyOpen,
    /// The device's parameters are invalid (e.g. a scripted motion outside the workspace).
    /// Fix: see the message.
    #[error("invalid device parameters: {0}")]
    InvalidParameters(String),
    /// A vendor error during initialisation. Fix: see the vendor's message.
    #[error("{driver}: vendor error {code:#06x} during {during}")]
    Vendor {
        /// Driver name.
        driver: &'static str,
        /// The vendor code.
        code: u32,
        /// The call that failed.
        during: &'static str,
    },
}

/// Why calibration failed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum DeviceCalibrateError {
    /// `calibrate` before `open`. Fix: open first.
    #[error("calibrate before open")]
    NotOpen,
    /// The device needs manual calibration (e.g. put the PHANTOM in its inkwell). Fix: do so
    /// and restart.
    #[error("device needs manual calibration: {0}")]
    Manual(&'static str),
    /// A vendor error code.
    #[error("vendor error {0:#06x} during calibration")]
    Vendor(u32),
}

/// One trait for every haptic device (docs/runtime.md §5).
///
/// Only [`ForceLimiter`] calls [`write`](HapticDevice::write) in the server: every force the
/// user feels goes through its clamp, NaN rejection and ramps.
pub trait HapticDevice: Send {
    /// What the device is and can do.
    fn info(&self) -> &DeviceInfo;
    /// Opens the device (may block).
    ///
    /// # Errors
    ///
    /// [`DeviceOpenError`].
    fn open(&mut self) -> Result<(), DeviceOpenError>;
    /// Calibrates the device (may block).
    ///
    /// # Errors
    ///
    /// [`DeviceCalibrateError`].
    fn calibrate(&mut self) -> Result<(), DeviceCalibrateError>;
    /// Enables or disables force output.
    ///
    /// # Errors
    ///
    /// [`DeviceFault`] if the device is not open or refuses.
    fn enable_forces(&mut self, on: bool) -> Result<(), DeviceFault>;
    /// Whether force output is enabled.
    fn forces_enabled(&self) -> bool;
    /// Reads the raw state at time `t_ns` into `state` (pose and buttons; `velocity` is
    /// filled by the caller's [`VelocityEstimator`]). Allocation-free.
    ///
    /// # Errors
    ///
    /// [`DeviceFault`]; on `OutOfWorkspace` the state is still filled (clamped).
    fn read(&mut self, t_ns: u64, state: &mut DeviceState) -> Result<(), DeviceFault>;
    /// Writes a force (and torque on 6-output devices). Allocation-free. Call only through
    /// [`ForceLimiter`].
    ///
    /// # Errors
    ///
    /// [`DeviceFault`].
    fn write(&mut self, command: &ForceCommand) -> Result<(), DeviceFault>;
    /// Device-clocked drivers: blocks until the device's next frame or `timeout_ns`,
    /// returns the frame time \[ns\].
    ///
    /// # Errors
    ///
    /// [`DeviceFault::NotDeviceClocked`] for self-clocked devices (the default),
    /// [`DeviceFault::SchedulerStopped`] on timeout.
    fn wait_frame(&mut self, timeout_ns: u64) -> Result<u64, DeviceFault> {
        let _ = timeout_ns;
        Err(DeviceFault::NotDeviceClocked)
    }
    /// The end-effector velocity of the last [`read`](HapticDevice::read) \[m/s\] (device
    /// frame) when the driver knows it better than an estimate - the `replay` driver plays the
    /// recorded velocity back. `None` (the default): the servo uses its shared
    /// [`VelocityEstimator`]. Allocation-free.
    fn measured_velocity(&self) -> Option<Vec3> {
        None
    }
    /// The window \[s\] over which the device's continuous force rating
    /// (`info().max_continuous_force_n`) is enforced by the [`ForceLimiter`] (the exponential
    /// mean square of the force stays under the rating squared). `None` (the default): no
    /// continuous limit (the simulated device has no motors to heat).
    fn continuous_force_window_s(&self) -> Option<Real> {
        None
    }
    /// The device-side output stage with a command lease ([`amplifier`]), when the driver's
    /// motors sit behind one: the server steps it at the device rate from its own thread, so a
    /// hung servo thread still ends in zero force. `None` (the default): the device has its
    /// own (the OpenHaptics scheduler's watchdog) or none.
    fn amplifier(&self) -> Option<amplifier::Amplifier> {
        None
    }
    /// Releases the device (force output off first). Idempotent.
    fn close(&mut self);
}

/// Capacity of the [`VelocityEstimator`] ring.
pub const VELOCITY_RING: usize = 16;

/// Velocity from a fixed, time-stamped ring of positions: the least-squares slope over the
/// last `window` samples (CHAI3D-style shared estimation; drivers do not each do it).
///
/// ```text
/// v = sum (t_i - t_mean)(p_i - p_mean) / sum (t_i - t_mean)^2      over the window
/// ```
///
/// A least-squares slope averages encoder quantisation over the window instead of
/// differentiating it. Samples older than `max_age_ns` (a pause) restart the estimate; with
/// fewer than two samples the velocity is zero.
#[derive(Debug, Clone)]
pub struct VelocityEstimator {
    t: [u64; VELOCITY_RING],
    p: [Vec3; VELOCITY_RING],
    head: usize,
    len: usize,
    window: usize,
    max_age_ns: u64,
}

impl VelocityEstimator {
    /// An estimator over the last `window` samples (clamped to `2..=VELOCITY_RING`),
    /// forgetting samples older than `max_age_ns`.
    pub fn new(window: usize, max_age_ns: u64) -> Self {
        Self {
            t: [0; VELOCITY_RING],
            p: [Vec3::zeros(); VELOCITY_RING],
            head: 0,
            len: 0,
            window: window.clamp(2, VELOCITY_RING),
            max_age_ns,
        }
    }

    /// Forgets every sample.
    pub fn reset(&mut self) {
        self.len = 0;
    }

    /// Adds a position sample at `t_ns` and returns the velocity estimate \[m/s\].
    /// Non-finite positions and non-increasing times are ignored (the last estimate stands).
    ///
    /// # Example
    ///
    /// ```
    /// use haptic_server::device::VelocityEstimator;
    /// use haptic_server::math::Vec3;
    /// let mut v = VelocityEstimator::new(8, 50_000_000);
    /// let mut est = Vec3::zeros();
    /// for k in 0..10u64 {
    ///     // 0.1 m/s along x, sampled at 1 kHz
    ///     est = v.push(k * 1_000_000, Vec3::new(1e-4 * k as f64, 0.0, 0.0));
    /// }
    /// assert!((est.x - 0.1).abs() < 1e-9 && est.y == 0.0);
    /// ```
    pub fn push(&mut self, t_ns: u64, p: Vec3) -> Vec3 {
        if !p.iter().all(|x| x.is_finite()) {
            return self.estimate();
        }
        if self.len > 0 {
            let last = self.t[(self.head + VELOCITY_RING - 1) % VELOCITY_RING];
            if t_ns <= last {
                return self.estimate();
            }
            if t_ns - last > self.max_age_ns {
                self.len = 0;
            }
        }
        self.t[self.head] = t_ns;
        self.p[self.head] = p;
        self.head = (self.head + 1) % VELOCITY_RING;
        self.len = (self.len + 1).min(VELOCITY_RING);
        self.estimate()
    }

    /// The current estimate \[m/s\].
    pub fn estimate(&self) -> Vec3 {
        let n = self.len.min(self.window);
        if n < 2 {
            return Vec3::zeros();
        }
        let idx = |k: usize| (self.head + VELOCITY_RING - n + k) % VELOCITY_RING;
        let t0 = self.t[idx(0)];
        let mut tm = 0.0;
        let mut pm = Vec3::zeros();
        for k in 0..n {
            tm += (self.t[idx(k)] - t0) as Real * 1e-9;
            pm += self.p[idx(k)];
        }
        tm /= n as Real;
        pm /= n as Real;
        let mut stt = 0.0;
        let mut stp = Vec3::zeros();
        for k in 0..n {
            let dt = (self.t[idx(k)] - t0) as Real * 1e-9 - tm;
            stt += dt * dt;
            stp += (self.p[idx(k)] - pm) * dt;
        }
        if stt > 0.0 { stp / stt } else { Vec3::zeros() }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn velocity_estimator_ignores_nan_and_restarts_after_pause() {
        let mut v = VelocityEstimator::new(4, 10_000_000);
        let _ = v.push(0, Vec3::zeros());
        let e = v.push(1_000_000, Vec3::new(0.001, 0.0, 0.0));
        assert!((e.x - 1.0).abs() < 1e-9);
        let e2 = v.push(2_000_000, Vec3::new(Real::NAN, 0.0, 0.0));
        assert_eq!(e, e2);
        // a 1 s pause restarts: one sample -> zero velocity
        let e3 = v.push(1_002_000_000, Vec3::new(5.0, 0.0, 0.0));
        assert_eq!(e3, Vec3::zeros());
    }

    #[test]
    fn fault_bits_are_distinct() {
        let all = [
            DeviceFault::NotOpen,
            DeviceFault::NonFiniteReading,
            DeviceFault::OutOfWorkspace,
            DeviceFault::SchedulerStopped,
            DeviceFault::NotDeviceClocked,
            DeviceFault::Io,
            DeviceFault::Vendor { code: 1 },
        ];
        let mut acc = 0;
        for f in all {
            assert_eq!(acc & f.bit(), 0);
            acc |= f.bit();
        }
    }
}
