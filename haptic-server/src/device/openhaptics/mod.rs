//! OpenHaptics HD API driver for a PHANTOM or Touch (feature `openhaptics`;
//! docs/real-device.md).
//!
//! ```text
//! open        clear the HD error stack; hdInitDevice(HD_DEFAULT_DEVICE | name)
//!             the device's numbers: HD_DEVICE_MODEL_TYPE, HD_NOMINAL_MAX_FORCE,
//!             HD_NOMINAL_MAX_CONTINUOUS_FORCE, HD_USABLE_WORKSPACE_DIMENSIONS,
//!             HD_MAX_WORKSPACE_DIMENSIONS, HD_INPUT_DOF, HD_UPDATE_RATE, stiffness, damping;
//!             whether HD_CURRENT_VELOCITY is answered   -> info(), the frame, the limiter
//!             hdStartScheduler; calibration (synchronous callbacks): hdCheckCalibration,
//!             NEEDS_UPDATE -> hdUpdateCalibration(auto | inkwell) and check again; not OK ->
//!             refuse with DeviceOpenError::NotCalibrated naming the fix
//!             hdScheduleAsynchronous(servo_callback, shared, HD_MAX_SCHEDULER_PRIORITY)
//!             clear the error stack
//! callback    (HD thread, device-clocked) callback.rs: reading, command, watchdog, errors
//! read/write  the servo thread through seqlocks, never a lock; write bumps the command
//!             counter the watchdog watches
//! wait_frame  the servo thread parks until the frame counter moves (or times out)
//! close/Drop  stop flag -> the callback sends a last zero-force frame, then disables output
//!             and ends; hdStopScheduler; hdUnschedule (only if it did not end);
//!             hdDisableDevice; clear the error stack
//! frames      HD is y-up, z towards the user, mm, origin off the workspace centre; the
//!             driver reports z-up, metres, origin = usable-workspace centre (frame.rs)
//! ```
//!
//! Faults, as the servo sees them (`read`): a fatal error (device fault, timer, frame error)
//! ended the callback -> `Vendor { code }` on every read and `SchedulerStopped` from
//! `wait_frame`; a force error latched the output off -> `Vendor { code }` until the next
//! `enable_forces(true)`; the watchdog tripped -> `Io` until the servo writes zero again; a
//! transient error (`HD_COMM_ERROR`) -> `Vendor { code }` on the read after it, zero force
//! while it lasts.
//!
//! Linking: `build.rs` sets the cfg `openhaptics_sdk` where libHD is found (or with the
//! tests-only feature `hd-standin`, where the symbols come from `crates/hd-standin`).
//! Without it this module still compiles and [`OpenHapticsDevice::open`] returns
//! [`DeviceOpenError::SdkMissing`].
//!
//! A panic inside the callback is caught there (it never unwinds into the HD scheduler): the
//! frame ends with zero force, output off, the callback ends, and the servo's reads return
//! `Vendor { code: CALLBACK_PANICKED }` ([`callback::CALLBACK_PANICKED`]).
//!
//! A reading carries the servo time it was first read at: one the callback has not renewed
//! (the HD thread stopped or hung) keeps it, and the tick names a `frozen_reading` after
//! `FROZEN_TICKS` such reads.
//!
//! Writes take effect in the next HD frame (one frame of latency).
#![allow(unsafe_code)]
#![warn(clippy::undocumented_unsafe_blocks)]
#![cfg_attr(not(openhaptics_sdk), allow(dead_code))]

pub mod callback;
#[cfg(openhaptics_sdk)]
mod ffi;
pub mod frame;

/// The stand-in libHD (tests only): naming it here links its symbols into every binary that
/// links haptic-server with the `hd-standin` feature.
#[cfg(feature = "hd-standin")]
pub use hd_standin as standin;

use std::sync::Arc;
use std::sync::atomic::Ordering;

use super::{
    Clocking, DeviceCalibrateError, DeviceFault, DeviceInfo, DeviceOpenError, DeviceState,
    ForceCommand, HapticDevice,
};
use crate::math::{Iso3, Real, Vec3};
use callback::{Shared, WD_ARMED};
pub use frame::HdFrame;

/// Window of the continuous-force limit \[s\] the driver asks the limiter for
/// ([`HapticDevice::continuous_force_window_s`]). Our choice: 2 s lets a press use the peak
/// force for about 0.15 s on a Touch (3.3 N peak, 0.88 N continuous) and holds anything
/// sustained at the continuous rating; the motors' thermal time constant is longer, so this
/// is on the safe side.
pub const CONTINUOUS_WINDOW_S: Real = 2.0;

/// How long `close` waits for the callback's last frame \[ms\].
pub const STOP_TIMEOUT_MS: u64 = 250;

/// Driver knobs.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct OpenHapticsParameters {
    /// The HD device name (`None` = `HD_DEFAULT_DEVICE`).
    pub device_name: Option<String>,
    /// Overrides the HD-to-device-frame rotation (default: by model,
    /// [`frame::frame_r_hd_for_model`]; y-up to z-up).
    pub frame_r_hd: Option<nalgebra::UnitQuaternion<Real>>,
}

/// The calibration state found at open.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CalibrationOutcome {
    /// Not checked yet (not open).
    Unknown,
    /// `HD_CALIBRATION_OK` at once.
    Calibrated,
    /// It needed an update and `hdUpdateCalibration` with this style fixed it.
    Updated {
        /// `HD_CALIBRATION_AUTO` or `HD_CALIBRATION_INKWELL`.
        style: i32,
    },
}

/// A PHANTOM or Touch through OpenHaptics.
#[derive(Debug)]
pub struct OpenHapticsDevice {
    info: DeviceInfo,
    params: OpenHapticsParameters,
    frame: HdFrame,
    shared: Arc<Shared>,
    open: bool,
    enabled: bool,
    last_frame: u64,
    /// The HD frame of the last reading returned and the servo time it was first returned at.
    last_reading: Option<(u64, u64)>,
    velocity: Option<Vec3>,
    calibration: CalibrationOutcome,
    #[cfg(openhaptics_sdk)]
    schedule: Option<(ffi::HdSchedulerHandle, *const Shared)>,
}

// SAFETY: the raw pointer in `schedule` is only an `Arc` handle given to the HD scheduler and
// reclaimed in `close`; all shared state is atomics.
#[cfg(openhaptics_sdk)]
unsafe impl Send for OpenHapticsDevice {}

impl OpenHapticsDevice {
    /// A driver for the HD device `name` (`None` = the default device). Nothing is opened
    /// yet: until `open` reads the device's own numbers, the info is the PHANTOM Premium
    /// 1.5's, device-clocked at 1 kHz.
    pub fn new(name: Option<String>) -> Self {
        Self::with_parameters(OpenHapticsParameters {
            device_name: name,
            frame_r_hd: None,
        })
    }

    /// A driver with `params`.
    pub fn with_parameters(params: OpenHapticsParameters) -> Self {
        let mut info = DeviceInfo::phantom_premium_1_5_6dof();
        info.name = format!(
            "OpenHaptics {}",
            params.device_name.as_deref().unwrap_or("default device")
        );
        info.clocking = Clocking::DeviceClocked { rate_hz: 1000.0 };
        // The HD_CURRENT_FORCE path used here renders force only.
        info.dof_out = 3;
        info.max_torque_nm = 0.0;
        Self {
            info,
            params,
            frame: HdFrame::default(),
            shared: Arc::new(Shared::default()),
            open: false,
            enabled: false,
            last_frame: 0,
            last_reading: None,
            velocity: None,
            calibration: CalibrationOutcome::Unknown,
            #[cfg(openhaptics_sdk)]
            schedule: None,
        }
    }

    /// The HD-to-device-frame mapping in use (from the device at open).
    pub fn hd_frame(&self) -> &HdFrame {
        &self.frame
    }

    /// The calibration found at open.
    pub fn calibration_outcome(&self) -> CalibrationOutcome {
        self.calibration
    }

    /// Whether the device answers `HD_CURRENT_VELOCITY` (known after open).
    pub fn reports_velocity(&self) -> bool {
        self.shared.has_velocity.load(Ordering::Relaxed)
    }

    /// Watchdog ramps started since open (the servo stopped writing).
    pub fn watchdog_trips(&self) -> u64 {
        self.shared.watchdog_trips.load(Ordering::Relaxed)
    }

    /// HD errors the callback took off the error stack since open.
    pub fn errors_seen(&self) -> u64 {
        self.shared.errors_seen.load(Ordering::Relaxed)
    }

    /// HD frames since open.
    pub fn frames(&self) -> u64 {
        self.shared.frames.load(Ordering::Acquire)
    }

    /// Panics caught in the HD callback since open (each ends the callback).
    pub fn callback_panics(&self) -> u64 {
        self.shared.callback_panics.load(Ordering::Relaxed)
    }

    /// Fault injection: the HD callback panics inside the frame `frames` from now (at least
    /// the next one), after `hdBeginFrame` and before the force is set. See
    /// [`callback::CALLBACK_PANICKED`] for what follows.
    pub fn inject_callback_panic(&self, frames: u64) {
        self.fault_injector().panic_in(frames);
    }

    /// A handle for injecting faults into the HD callback from another thread (tests; valid
    /// until the device is closed: a new `open` makes a new callback state).
    pub fn fault_injector(&self) -> CallbackFaultInjector {
        CallbackFaultInjector {
            shared: Arc::clone(&self.shared),
        }
    }
}

/// Injects faults into a running HD callback (from any thread; atomics only).
#[derive(Debug, Clone)]
pub struct CallbackFaultInjector {
    shared: Arc<Shared>,
}

impl CallbackFaultInjector {
    /// The callback panics inside the frame `frames` from now (at least the next one).
    pub fn panic_in(&self, frames: u64) {
        let sh = &self.shared;
        let at = sh
            .frames
            .load(Ordering::Acquire)
            .saturating_add(frames.max(1));
        sh.panic_at_frame.store(at, Ordering::Relaxed);
    }

    /// Panics caught in the callback so far.
    pub fn panics_caught(&self) -> u64 {
        self.shared.callback_panics.load(Ordering::Relaxed)
    }
}

#[cfg(openhaptics_sdk)]
mod sdk_impl {
    use super::*;
    use std::sync::atomic::AtomicU32;

    /// Empties the HD error stack; returns the most recent error (0 = none) and how many.
    pub(super) fn clear_errors() -> (u32, usize) {
        let mut first = 0;
        let mut n = 0;
        for _ in 0..callback::ERROR_DRAIN_MAX {
            // SAFETY: a plain query of the HD error stack.
            let e = unsafe { ffi::hdGetError() };
            if e.error_code == ffi::HD_SUCCESS {
                break;
            }
            if first == 0 {
                first = e.error_code;
            }
            n += 1;
        }
        (first, n)
    }

    fn get_double(name: ffi::HdEnum) -> Option<f64> {
        let mut v = [f64::NAN; 1];
        // SAFETY: every scalar property queried here writes one double.
        unsafe { ffi::hdGetDoublev(name, v.as_mut_ptr()) };
        (clear_errors().0 == 0 && v[0].is_finite()).then_some(v[0])
    }

    fn get_box(name: ffi::HdEnum) -> Option<[f64; 6]> {
        let mut v = [f64::NAN; 6];
        // SAFETY: the workspace queries write 6 doubles.
        unsafe { ffi::hdGetDoublev(name, v.as_mut_ptr()) };
        (clear_errors().0 == 0 && frame::box_is_valid(&v)).then_some(v)
    }

    fn get_int(name: ffi::HdEnum) -> Option<i32> {
        let mut v = 0i32;
        // SAFETY: the integer properties queried here write one int.
        unsafe { ffi::hdGetIntegerv(name, &mut v) };
        (clear_errors().0 == 0).then_some(v)
    }

    fn get_model() -> Option<String> {
        // SAFETY: hdGetString returns a NUL-terminated string owned by the library (or null).
        let p = unsafe { ffi::hdGetString(ffi::HD_DEVICE_MODEL_TYPE) };
        let ok = clear_errors().0 == 0;
        if p.is_null() || !ok {
            return None;
        }
        // SAFETY: non-null, NUL-terminated, valid while the device is initialised; copied now.
        let s = unsafe { std::ffi::CStr::from_ptr(p) };
        Some(s.to_string_lossy().into_owned())
    }

    fn run_sync(cb: ffi::HdSchedulerCallback, io: &[AtomicU32; 2]) -> u32 {
        // SAFETY: `io` outlives the call (hdScheduleSynchronous returns after the callback).
        unsafe {
            ffi::hdScheduleSynchronous(
                cb,
                io as *const [AtomicU32; 2] as *mut core::ffi::c_void,
                ffi::HD_MAX_SCHEDULER_PRIORITY,
            );
        }
        clear_errors().0
    }

    /// The fix for a device that is not calibrated, by its calibration styles.
    pub(super) fn calibration_fix(styles: i32) -> &'static str {
        if styles & ffi::HD_CALIBRATION_INKWELL != 0 {
            "put the stylus in its inkwell (the Touch's docking station) and start again"
        } else if styles & ffi::HD_CALIBRATION_AUTO != 0 {
            "move the arm through its whole workspace (auto-calibration) or run the vendor's diagnostic (Touch Diagnostic), then start again"
        } else {
            "hold the arm in its reset position and reset the encoders with the vendor's diagnostic (PHANToM Test / Touch Setup), then start again"
        }
    }

    impl OpenHapticsDevice {
        /// Reads the device's own numbers into `info` and the frame.
        fn read_device_numbers(&mut self) {
            let info = &mut self.info;
            let model = get_model();
            if let Some(m) = &model {
                info.name = m.clone();
            }
            if let Some(f) = get_double(ffi::HD_NOMINAL_MAX_FORCE).filter(|f| *f > 0.0) {
                info.max_force_n = f;
            }
            if let Some(c) = get_double(ffi::HD_NOMINAL_MAX_CONTINUOUS_FORCE).filter(|c| *c > 0.0) {
                info.max_continuous_force_n = c;
            }
            info.max_continuous_force_n = info.max_continuous_force_n.min(info.max_force_n);
            if let Some(k) = get_double(ffi::HD_NOMINAL_MAX_STIFFNESS).filter(|k| *k > 0.0) {
                info.nominal_stiffness_n_per_m = k * 1000.0;
            }
            if let Some(b) = get_double(ffi::HD_NOMINAL_MAX_DAMPING).filter(|b| *b >= 0.0) {
                info.nominal_damping_n_s_per_m = b * 1000.0;
            }
            if let Some(d) = get_int(ffi::HD_INPUT_DOF).filter(|d| *d == 3 || *d == 6) {
                info.dof_in = d as u8;
            }
            if let Some(r) = get_int(ffi::HD_UPDATE_RATE).filter(|r| *r > 0) {
                info.clocking = Clocking::DeviceClocked {
                    rate_hz: Real::from(r),
                };
            }
            let usable = get_box(ffi::HD_USABLE_WORKSPACE_DIMENSIONS);
            let max = get_box(ffi::HD_MAX_WORKSPACE_DIMENSIONS).or(usable);
            let centre = usable.map_or_else(Vec3::zeros, |b| frame::box_centre_mm(&b));
            if let Some(b) = max {
                info.workspace_radius_m = frame::box_reach_mm(&b, &centre) / frame::MM_PER_M;
            }
            self.frame = HdFrame {
                frame_r_hd: self
                    .params
                    .frame_r_hd
                    .unwrap_or_else(|| frame::frame_r_hd_for_model(model.as_deref().unwrap_or(""))),
                centre_hd_mm: centre,
            };
            let mut v = [f64::NAN; 3];
            // SAFETY: HD_CURRENT_VELOCITY writes 3 doubles.
            unsafe { ffi::hdGetDoublev(ffi::HD_CURRENT_VELOCITY, v.as_mut_ptr()) };
            let has_velocity = clear_errors().0 == 0 && v.iter().all(|x| x.is_finite());
            self.shared
                .has_velocity
                .store(has_velocity, Ordering::Relaxed);
        }

        /// Checks the calibration and runs the update where the device can do it itself.
        fn ensure_calibrated(&mut self, hhd: ffi::Hhd) -> Result<(), DeviceOpenError> {
            let io = [AtomicU32::new(0), AtomicU32::new(hhd)];
            let check = |io: &[AtomicU32; 2]| {
                let e = run_sync(callback::calibration_check_callback, io);
                (io[0].load(Ordering::Relaxed), e)
            };
            let (status, e) = check(&io);
            if e != 0 {
                return Err(DeviceOpenError::Vendor {
                    driver: "openhaptics",
                    code: e,
                    during: "hdCheckCalibration",
                });
            }
            if status == ffi::HD_CALIBRATION_OK {
                self.calibration = CalibrationOutcome::Calibrated;
                return Ok(());
            }
            let styles = get_int(ffi::HD_CALIBRATION_STYLE).unwrap_or(0);
            if status == ffi::HD_CALIBRATION_NEEDS_UPDATE {
                let style = if styles & ffi::HD_CALIBRATION_AUTO != 0 {
                    Some(ffi::HD_CALIBRATION_AUTO)
                } else if styles & ffi::HD_CALIBRATION_INKWELL != 0 {
                    Some(ffi::HD_CALIBRATION_INKWELL)
                } else {
                    None
                };
                if let Some(style) = style {
                    io[0].store(style as u32, Ordering::Relaxed);
                    let _ = run_sync(callback::calibration_update_callback, &io);
                    let (after, e) = check(&io);
                    if e == 0 && after == ffi::HD_CALIBRATION_OK {
                        self.calibration = CalibrationOutcome::Updated { style };
                        return Ok(());
                    }
                }
            }
            Err(DeviceOpenError::NotCalibrated {
                driver: "openhaptics",
                fix: calibration_fix(styles),
            })
        }

        /// Undoes a half-done open: scheduler stopped, device released, errors cleared.
        fn abandon(&mut self, hhd: ffi::Hhd) {
            // SAFETY: no callback of ours is scheduled yet; stops the scheduler and releases
            // the device initialised by this open.
            unsafe {
                ffi::hdStopScheduler();
                ffi::hdDisableDevice(hhd);
            }
            let _ = clear_errors();
        }

        pub(super) fn open_sdk(&mut self) -> Result<(), DeviceOpenError> {
            if self.open {
                return Err(DeviceOpenError::AlreadyOpen);
            }
            let _ = clear_errors();
            let name = match &self.params.device_name {
                Some(n) => Some(std::ffi::CString::new(n.as_str()).map_err(|_| {
                    DeviceOpenError::InvalidParameters("device name contains a NUL byte".into())
                })?),
                None => None,
            };
            let ptr = name.as_ref().map_or(core::ptr::null(), |c| c.as_ptr());
            // SAFETY: `ptr` is null (HD_DEFAULT_DEVICE) or a NUL-terminated string alive for
            // the call.
            let hhd = unsafe { ffi::hdInitDevice(ptr) };
            let (code, _) = clear_errors();
            if hhd == ffi::HD_INVALID_HANDLE || code != 0 {
                if hhd != ffi::HD_INVALID_HANDLE {
                    // SAFETY: releases the handle just returned.
                    unsafe { ffi::hdDisableDevice(hhd) };
                    let _ = clear_errors();
                }
                return Err(match (&self.params.device_name, code) {
                    (Some(n), ffi::HD_COMM_CONFIG_ERROR) => DeviceOpenError::NotFound {
                        driver: "openhaptics",
                        device: n.clone(),
                    },
                    _ => DeviceOpenError::Vendor {
                        driver: "openhaptics",
                        code,
                        during: "hdInitDevice",
                    },
                });
            }
            self.shared = Arc::new(Shared::default());
            self.shared.hhd.store(hhd, Ordering::Relaxed);
            self.read_device_numbers();
            // SAFETY: starts the HD servo thread; the device was initialised above.
            unsafe { ffi::hdStartScheduler() };
            let (code, _) = clear_errors();
            if code != 0 {
                self.abandon(hhd);
                return Err(DeviceOpenError::Vendor {
                    driver: "openhaptics",
                    code,
                    during: "hdStartScheduler",
                });
            }
            if let Err(e) = self.ensure_calibrated(hhd) {
                self.abandon(hhd);
                return Err(e);
            }
            let raw = Arc::into_raw(Arc::clone(&self.shared));
            // SAFETY: `raw` stays valid until `close` reclaims it after the scheduler has
            // stopped; the callback only touches atomics through it.
            let handle = unsafe {
                ffi::hdScheduleAsynchronous(
                    callback::servo_callback,
                    raw as *mut core::ffi::c_void,
                    ffi::HD_MAX_SCHEDULER_PRIORITY,
                )
            };
            self.schedule = Some((handle, raw));
            self.open = true;
            self.last_frame = 0;
            self.last_reading = None;
            let (code, _) = clear_errors();
            if code != 0 {
                self.close();
                return Err(DeviceOpenError::Vendor {
                    driver: "openhaptics",
                    code,
                    during: "hdScheduleAsynchronous",
                });
            }
            Ok(())
        }

        pub(super) fn close_sdk(&mut self) {
            if !self.open {
                return;
            }
            let sh = &self.shared;
            sh.want_output.store(false, Ordering::Release);
            sh.write_command([0.0; 3]);
            sh.stop.store(true, Ordering::Release);
            // the callback sends its last zero-force frame, disables output and ends
            let start = crate::rt::sys::monotonic_now_ns();
            let deadline = start + STOP_TIMEOUT_MS * 1_000_000;
            while !sh.stopped.load(Ordering::Acquire) && sh.ended.load(Ordering::Acquire) == 0 {
                if crate::rt::sys::monotonic_now_ns() >= deadline {
                    break;
                }
                std::thread::sleep(std::time::Duration::from_micros(200));
            }
            let ended = sh.stopped.load(Ordering::Acquire);
            let hhd = sh.hhd.load(Ordering::Relaxed);
            if let Some((handle, raw)) = self.schedule.take() {
                // SAFETY: stops the scheduler (no callback runs after it returns), removes our
                // callback if it did not end itself, switches output off if the callback could
                // not, then releases the device; after that the callback never runs again, so
                // reclaiming the Arc is sound.
                unsafe {
                    ffi::hdStopScheduler();
                    if !ended {
                        ffi::hdUnschedule(handle);
                        ffi::hdDisable(ffi::HD_FORCE_OUTPUT);
                    }
                    ffi::hdDisableDevice(hhd);
                    drop(Arc::from_raw(raw));
                }
            }
            let _ = clear_errors();
            self.open = false;
            self.enabled = false;
        }

        pub(super) fn calibrate_sdk(&mut self) -> Result<(), DeviceCalibrateError> {
            if !self.open {
                return Err(DeviceCalibrateError::NotOpen);
            }
            let hhd = self.shared.hhd.load(Ordering::Relaxed);
            let io = [AtomicU32::new(0), AtomicU32::new(hhd)];
            let e = run_sync(callback::calibration_check_callback, &io);
            if e != 0 {
                return Err(DeviceCalibrateError::Vendor(e));
            }
            if io[0].load(Ordering::Relaxed) == ffi::HD_CALIBRATION_OK {
                Ok(())
            } else {
                let styles = get_int(ffi::HD_CALIBRATION_STYLE).unwrap_or(0);
                Err(DeviceCalibrateError::Manual(calibration_fix(styles)))
            }
        }
    }
}

impl HapticDevice for OpenHapticsDevice {
    fn info(&self) -> &DeviceInfo {
        &self.info
    }

    #[cfg(not(openhaptics_sdk))]
    fn open(&mut self) -> Result<(), DeviceOpenError> {
        let _ = (&self.params, &self.frame, self.calibration);
        Err(DeviceOpenError::SdkMissing {
            driver: "openhaptics",
            detail: "libHD was not found when this binary was built (set OPENHAPTICS_LIB_DIR)",
        })
    }

    #[cfg(openhaptics_sdk)]
    fn open(&mut self) -> Result<(), DeviceOpenError> {
        self.open_sdk()
    }

    #[cfg(not(openhaptics_sdk))]
    fn calibrate(&mut self) -> Result<(), DeviceCalibrateError> {
        Err(DeviceCalibrateError::NotOpen)
    }

    #[cfg(openhaptics_sdk)]
    fn calibrate(&mut self) -> Result<(), DeviceCalibrateError> {
        self.calibrate_sdk()
    }

    fn enable_forces(&mut self, on: bool) -> Result<(), DeviceFault> {
        if !self.open {
            return Err(DeviceFault::NotOpen);
        }
        let sh = &self.shared;
        if on {
            let _ = sh.enable_epoch.fetch_add(1, Ordering::AcqRel);
        } else {
            sh.write_command([0.0; 3]);
        }
        sh.want_output.store(on, Ordering::Release);
        self.enabled = on;
        Ok(())
    }

    fn forces_enabled(&self) -> bool {
        self.enabled
    }

    fn read(&mut self, t_ns: u64, state: &mut DeviceState) -> Result<(), DeviceFault> {
        if !self.open {
            return Err(DeviceFault::NotOpen);
        }
        let sh = &self.shared;
        let Some((m, v, buttons, frame)) = sh.read_reading_framed() else {
            return Err(DeviceFault::Io);
        };
        // the reading's time is the servo time it was first read at: a reading the callback
        // has not renewed keeps its timestamp, so the tick sees a frozen reading when the HD
        // thread stops publishing (a stopped or hung scheduler) while the servo goes on
        let time_ns = match self.last_reading {
            Some((f, t)) if f == frame && t <= t_ns => t,
            _ => {
                self.last_reading = Some((frame, t_ns));
                t_ns
            }
        };
        if m.iter().chain(v.iter()).any(|x| !x.is_finite()) {
            return Err(DeviceFault::NonFiniteReading);
        }
        // column-major 4x4: rotation in m[0..3], m[4..7], m[8..11]; translation m[12..15] [mm]
        let rot = nalgebra::Matrix3::new(m[0], m[4], m[8], m[1], m[5], m[9], m[2], m[6], m[10]);
        let r_hd = nalgebra::UnitQuaternion::from_matrix(&rot);
        let mut p = self.frame.position(&Vec3::new(m[12], m[13], m[14]));
        state.time_ns = time_ns;
        state.buttons = buttons;
        self.velocity = sh
            .has_velocity
            .load(Ordering::Relaxed)
            .then(|| self.frame.velocity(&Vec3::new(v[0], v[1], v[2])));
        let r = self.info.workspace_radius_m;
        let outside = p.norm() > r;
        if outside {
            p *= r / p.norm();
        }
        state.device_t_tool =
            Iso3::from_parts(nalgebra::Translation3::from(p), self.frame.rotation(&r_hd));
        let ended = sh.ended.load(Ordering::Acquire);
        if ended != 0 {
            return Err(DeviceFault::Vendor { code: ended });
        }
        let latch = sh.force_latch.load(Ordering::Acquire);
        if latch != 0 {
            let _ = sh.error.swap(0, Ordering::Relaxed);
            return Err(DeviceFault::Vendor { code: latch });
        }
        let code = sh.error.swap(0, Ordering::Relaxed);
        if code != 0 {
            return Err(DeviceFault::Vendor { code });
        }
        if sh.watchdog.load(Ordering::Acquire) != WD_ARMED {
            return Err(DeviceFault::Io);
        }
        if outside {
            return Err(DeviceFault::OutOfWorkspace);
        }
        Ok(())
    }

    fn write(&mut self, command: &ForceCommand) -> Result<(), DeviceFault> {
        if !self.open {
            return Err(DeviceFault::NotOpen);
        }
        let f = if self.enabled && command.force.iter().all(|x| x.is_finite()) {
            self.frame.force_to_hd(&command.force)
        } else {
            Vec3::zeros()
        };
        self.shared.write_command([f.x, f.y, f.z]);
        Ok(())
    }

    fn wait_frame(&mut self, timeout_ns: u64) -> Result<u64, DeviceFault> {
        if !self.open {
            return Err(DeviceFault::NotOpen);
        }
        let sh = &self.shared;
        if sh.waiter.get().is_none() {
            let _ = sh.waiter.set(std::thread::current());
        }
        let start = crate::rt::sys::monotonic_now_ns();
        loop {
            // the callback ended (fatal error): no frame will come
            if sh.stopped.load(Ordering::Acquire) {
                return Err(DeviceFault::SchedulerStopped);
            }
            let f = sh.frames.load(Ordering::Acquire);
            if f != self.last_frame {
                self.last_frame = f;
                return Ok(crate::rt::sys::monotonic_now_ns());
            }
            let now = crate::rt::sys::monotonic_now_ns();
            if now >= start + timeout_ns {
                return Err(DeviceFault::SchedulerStopped);
            }
            // capped: another thread may own the unpark (the servo moved threads)
            let left = (start + timeout_ns - now).min(1_000_000);
            std::thread::park_timeout(std::time::Duration::from_nanos(left));
        }
    }

    fn measured_velocity(&self) -> Option<Vec3> {
        self.velocity
    }

    fn continuous_force_window_s(&self) -> Option<Real> {
        Some(CONTINUOUS_WINDOW_S)
    }

    #[cfg(not(openhaptics_sdk))]
    fn close(&mut self) {
        self.open = false;
        self.enabled = false;
    }

    #[cfg(openhaptics_sdk)]
    fn close(&mut self) {
        self.close_sdk();
    }
}

impl Drop for OpenHapticsDevice {
    /// Stops the HD scheduler cleanly (a last zero-force frame, then output off) if the
    /// device is still open: a servo that unwinds or is dropped never leaves a force behind.
    fn drop(&mut self) {
        self.close();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[cfg(not(openhaptics_sdk))]
    #[test]
    fn open_without_sdk_says_what_is_missing() {
        let mut d = OpenHapticsDevice::new(None);
        let e = d.open().unwrap_err();
        assert!(matches!(e, DeviceOpenError::SdkMissing { .. }));
        assert!(e.to_string().contains("--device simulated"));
        assert!(matches!(d.info().clocking, Clocking::DeviceClocked { .. }));
    }

    #[test]
    fn seqlock_round_trips_a_reading_and_a_command() {
        let sh = Shared::default();
        let mut m = [0.0; 16];
        m[12] = 1.5;
        sh.publish_reading(&m, &[1.0, 2.0, 3.0], 5);
        let (m2, v, b) = sh.read_reading().unwrap();
        assert_eq!((m2[12], v, b), (1.5, [1.0, 2.0, 3.0], 5));
        sh.write_command([0.5, -0.5, 1.0]);
        let (f, seq) = sh.read_command().unwrap();
        assert_eq!((f, seq), ([0.5, -0.5, 1.0], 2));
    }
}
