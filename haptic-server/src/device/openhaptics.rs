//! OpenHaptics HD API driver for a real PHANTOM (feature `openhaptics`).
//!
//! ```text
//! open       hdInitDevice(HD_DEFAULT_DEVICE | name) -> hHD; hdGetError
//!            hdScheduleAsynchronous(servo_callback, shared, HD_MAX_SCHEDULER_PRIORITY)
//!            hdStartScheduler
//! enable     hdEnable(HD_FORCE_OUTPUT) (inside the next frame, on the HD thread)
//! callback   (HD servo thread, ~1 kHz, device-clocked)
//!            hdBeginFrame(hHD)
//!            hdGetDoublev(HD_CURRENT_POSITION, p[3])        end-effector position [mm]
//!            hdGetDoublev(HD_CURRENT_TRANSFORM, m[16])      column-major; its rotation is used
//!            hdGetIntegerv(HD_CURRENT_BUTTONS, &b)
//!            hdSetDoublev(HD_CURRENT_FORCE, f[3])           newtons (force needs no conversion)
//!            hdEndFrame(hHD); hdGetError -> fault slot
//!            publish the reading, bump the frame counter, unpark the servo thread
//! wait_frame the servo thread parks until the frame counter moves (or times out)
//! read/write exchange through atomics (a seqlock for the reading), never a lock
//! close      hdStopScheduler; hdUnschedule; hdDisableDevice
//! units      HD speaks millimetres: positions are converted mm -> m at this boundary
//! ```
//!
//! Linking: `build.rs` links libHD and sets the cfg `openhaptics_sdk` only where the SDK is
//! found. Without it this module still compiles and [`OpenHapticsDevice::open`] returns
//! [`DeviceOpenError::SdkMissing`].
//!
//! Writes take effect in the next HD frame (one frame of latency: the servo computes from the
//! reading of frame k and its force is sent in frame k+1).
#![allow(unsafe_code)]
#![warn(clippy::undocumented_unsafe_blocks)]

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU32, AtomicU64, Ordering};

use super::{
    Clocking, DeviceCalibrateError, DeviceFault, DeviceInfo, DeviceOpenError, DeviceState,
    ForceCommand, HapticDevice,
};
use crate::math::{Iso3, Real};

/// Millimetres per metre: HD positions are in mm.
const MM_PER_M: Real = 1000.0;

/// State shared between the HD scheduler thread and the servo thread (atomics only).
#[cfg_attr(not(openhaptics_sdk), allow(dead_code))]
#[derive(Debug, Default)]
struct Shared {
    /// Seqlock counter: odd while the callback writes the reading.
    seq: AtomicU64,
    /// Column-major 4x4 transform from HD (translation in mm), as f64 bits.
    transform: [AtomicU64; 16],
    buttons: AtomicU32,
    /// Force to send \[N\] (device frame), as f64 bits.
    force: [AtomicU64; 3],
    /// Force output requested.
    enable: AtomicBool,
    /// Frames completed.
    frames: AtomicU64,
    /// Last HD error code (0 = none).
    error: AtomicU32,
    /// The servo thread to wake each frame.
    waiter: std::sync::OnceLock<std::thread::Thread>,
    /// Stop scheduling.
    stop: AtomicBool,
    /// Device handle.
    hhd: AtomicU32,
}

#[cfg(openhaptics_sdk)]
mod ffi {
    //! The subset of `HD/hd.h` used here (types from `hdDefines.h`).
    pub type Hhd = u32;
    pub type HdEnum = u32;
    pub type HdCallbackCode = u32;
    pub type HdSchedulerHandle = core::ffi::c_ulong;
    pub type HdSchedulerCallback = unsafe extern "C" fn(*mut core::ffi::c_void) -> HdCallbackCode;

    #[repr(C)]
    #[derive(Debug, Clone, Copy)]
    pub struct HdErrorInfo {
        pub error_code: u32,
        pub internal_error_code: i32,
        pub hhd: Hhd,
    }

    pub const HD_INVALID_HANDLE: Hhd = 0xFFFF_FFFF;
    pub const HD_SUCCESS: u32 = 0x0000;
    pub const HD_CURRENT_BUTTONS: HdEnum = 0x2000;
    pub const HD_CURRENT_POSITION: HdEnum = 0x2050;
    pub const HD_CURRENT_TRANSFORM: HdEnum = 0x2052;
    pub const HD_CURRENT_FORCE: HdEnum = 0x2700;
    pub const HD_FORCE_OUTPUT: HdEnum = 0x4000;
    pub const HD_CALLBACK_DONE: HdCallbackCode = 0;
    pub const HD_CALLBACK_CONTINUE: HdCallbackCode = 1;
    pub const HD_MAX_SCHEDULER_PRIORITY: u16 = 0xffff;

    unsafe extern "C" {
        pub fn hdInitDevice(config_name: *const core::ffi::c_char) -> Hhd;
        pub fn hdDisableDevice(hhd: Hhd);
        pub fn hdEnable(cap: HdEnum);
        pub fn hdDisable(cap: HdEnum);
        pub fn hdBeginFrame(hhd: Hhd);
        pub fn hdEndFrame(hhd: Hhd);
        pub fn hdGetDoublev(name: HdEnum, value: *mut f64);
        pub fn hdGetIntegerv(name: HdEnum, value: *mut i32);
        pub fn hdSetDoublev(name: HdEnum, value: *const f64);
        pub fn hdGetError() -> HdErrorInfo;
        pub fn hdScheduleAsynchronous(
            callback: HdSchedulerCallback,
            user_data: *mut core::ffi::c_void,
            priority: u16,
        ) -> HdSchedulerHandle;
        pub fn hdUnschedule(handle: HdSchedulerHandle);
        pub fn hdStartScheduler();
        pub fn hdStopScheduler();
    }
}

/// The HD scheduler callback: one device frame.
///
/// # Safety
///
/// `user` is the pointer produced by `Arc::into_raw` in `open`, kept alive until after
/// `hdUnschedule` in `close`.
#[cfg(openhaptics_sdk)]
unsafe extern "C" fn servo_callback(user: *mut core::ffi::c_void) -> ffi::HdCallbackCode {
    // SAFETY: see the function's contract: `user` points to a live `Shared`.
    let shared = unsafe { &*(user as *const Shared) };
    if shared.stop.load(Ordering::Acquire) {
        return ffi::HD_CALLBACK_DONE;
    }
    let hhd = shared.hhd.load(Ordering::Relaxed);
    let mut m = [0.0f64; 16];
    let mut p = [0.0f64; 3];
    let mut buttons = 0i32;
    let f = [
        f64::from_bits(shared.force[0].load(Ordering::Relaxed)),
        f64::from_bits(shared.force[1].load(Ordering::Relaxed)),
        f64::from_bits(shared.force[2].load(Ordering::Relaxed)),
    ];
    // SAFETY: called on the HD scheduler thread inside a frame; `p` holds the 3 doubles
    // HD_CURRENT_POSITION writes, `m` the 16 of HD_CURRENT_TRANSFORM, `buttons` one int, `f`
    // the 3 doubles HD_CURRENT_FORCE reads.
    let err = unsafe {
        ffi::hdBeginFrame(hhd);
        ffi::hdGetDoublev(ffi::HD_CURRENT_POSITION, p.as_mut_ptr());
        ffi::hdGetDoublev(ffi::HD_CURRENT_TRANSFORM, m.as_mut_ptr());
        ffi::hdGetIntegerv(ffi::HD_CURRENT_BUTTONS, &mut buttons);
        if shared.enable.load(Ordering::Relaxed) {
            ffi::hdEnable(ffi::HD_FORCE_OUTPUT);
        } else {
            ffi::hdDisable(ffi::HD_FORCE_OUTPUT);
        }
        ffi::hdSetDoublev(ffi::HD_CURRENT_FORCE, f.as_ptr());
        ffi::hdEndFrame(hhd);
        ffi::hdGetError()
    };
    if err.error_code != ffi::HD_SUCCESS {
        shared.error.store(err.error_code, Ordering::Relaxed);
    }
    // the position query is authoritative for the translation
    m[12..15].copy_from_slice(&p);
    let _ = shared.seq.fetch_add(1, Ordering::AcqRel);
    for (slot, v) in shared.transform.iter().zip(m) {
        slot.store(v.to_bits(), Ordering::Relaxed);
    }
    shared.buttons.store(buttons as u32, Ordering::Relaxed);
    let _ = shared.seq.fetch_add(1, Ordering::AcqRel);
    let _ = shared.frames.fetch_add(1, Ordering::Release);
    if let Some(t) = shared.waiter.get() {
        t.unpark();
    }
    ffi::HD_CALLBACK_CONTINUE
}

/// A PHANTOM through OpenHaptics.
#[derive(Debug)]
pub struct OpenHapticsDevice {
    info: DeviceInfo,
    device_name: Option<String>,
    shared: Arc<Shared>,
    open: bool,
    enabled: bool,
    last_frame: u64,
    #[cfg(openhaptics_sdk)]
    schedule: Option<(ffi::HdSchedulerHandle, *const Shared)>,
}

// SAFETY: the raw pointer in `schedule` is only an `Arc` handle given to the HD scheduler and
// reclaimed in `close`; all shared state is atomics.
#[cfg(openhaptics_sdk)]
unsafe impl Send for OpenHapticsDevice {}

impl OpenHapticsDevice {
    /// A driver for the HD device `name` (`None` = the default device). Nothing is opened
    /// yet. The info is the PHANTOM Premium 1.5/6DOF's, device-clocked at 1 kHz.
    pub fn new(name: Option<String>) -> Self {
        let mut info = DeviceInfo::phantom_premium_1_5_6dof();
        info.name = format!(
            "OpenHaptics {}",
            name.as_deref().unwrap_or("default device")
        );
        info.clocking = Clocking::DeviceClocked { rate_hz: 1000.0 };
        // The HD_CURRENT_FORCE path used here renders force only.
        info.dof_out = 3;
        Self {
            info,
            device_name: name,
            shared: Arc::new(Shared::default()),
            open: false,
            enabled: false,
            last_frame: 0,
            #[cfg(openhaptics_sdk)]
            schedule: None,
        }
    }

    fn reading(&self) -> ([f64; 16], u32) {
        loop {
            let s0 = self.shared.seq.load(Ordering::Acquire);
            if s0 % 2 == 1 {
                std::hint::spin_loop();
                continue;
            }
            let mut m = [0.0; 16];
            for (v, slot) in m.iter_mut().zip(&self.shared.transform) {
                *v = f64::from_bits(slot.load(Ordering::Relaxed));
            }
            let b = self.shared.buttons.load(Ordering::Relaxed);
            if self.shared.seq.load(Ordering::Acquire) == s0 {
                return (m, b);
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
        let _ = &self.device_name;
        Err(DeviceOpenError::SdkMissing {
            driver: "openhaptics",
            detail: "libHD was not found when this binary was built (set OPENHAPTICS_LIB_DIR)",
        })
    }

    #[cfg(openhaptics_sdk)]
    fn open(&mut self) -> Result<(), DeviceOpenError> {
        if self.open {
            return Err(DeviceOpenError::AlreadyOpen);
        }
        let name = match &self.device_name {
            Some(n) => Some(std::ffi::CString::new(n.as_str()).map_err(|_| {
                DeviceOpenError::InvalidParameters("device name contains a NUL byte".into())
            })?),
            None => None,
        };
        let ptr = name.as_ref().map_or(core::ptr::null(), |c| c.as_ptr());
        // SAFETY: `ptr` is null (HD_DEFAULT_DEVICE) or a NUL-terminated string alive for the call.
        let hhd = unsafe { ffi::hdInitDevice(ptr) };
        // SAFETY: plain query of the thread's last HD error.
        let err = unsafe { ffi::hdGetError() };
        if hhd == ffi::HD_INVALID_HANDLE || err.error_code != ffi::HD_SUCCESS {
            return Err(DeviceOpenError::Vendor {
                driver: "openhaptics",
                code: err.error_code,
                during: "hdInitDevice",
            });
        }
        self.shared.hhd.store(hhd, Ordering::Relaxed);
        self.shared.stop.store(false, Ordering::Release);
        let _ = self.shared.waiter.set(std::thread::current());
        let raw = Arc::into_raw(Arc::clone(&self.shared));
        // SAFETY: `raw` stays valid until `close` reclaims it after hdUnschedule; the callback
        // only reads atomics through it.
        let handle = unsafe {
            ffi::hdScheduleAsynchronous(
                servo_callback,
                raw as *mut core::ffi::c_void,
                ffi::HD_MAX_SCHEDULER_PRIORITY,
            )
        };
        // SAFETY: starts the HD servo thread; the device was initialised above.
        unsafe { ffi::hdStartScheduler() };
        // SAFETY: plain error query.
        let err = unsafe { ffi::hdGetError() };
        self.schedule = Some((handle, raw));
        self.open = true;
        if err.error_code != ffi::HD_SUCCESS {
            self.close();
            return Err(DeviceOpenError::Vendor {
                driver: "openhaptics",
                code: err.error_code,
                during: "hdStartScheduler",
            });
        }
        Ok(())
    }

    fn calibrate(&mut self) -> Result<(), DeviceCalibrateError> {
        if !self.open {
            return Err(DeviceCalibrateError::NotOpen);
        }
        // The Premium 1.5 calibrates at reset (arm in its neutral pose); auto-calibration
        // styles need no call here.
        Ok(())
    }

    fn enable_forces(&mut self, on: bool) -> Result<(), DeviceFault> {
        if !self.open {
            return Err(DeviceFault::NotOpen);
        }
        if !on {
            for f in &self.shared.force {
                f.store(0f64.to_bits(), Ordering::Relaxed);
            }
        }
        self.shared.enable.store(on, Ordering::Relaxed);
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
        let code = self.shared.error.swap(0, Ordering::Relaxed);
        let (m, buttons) = self.reading();
        if m.iter().any(|x| !x.is_finite()) {
            return Err(DeviceFault::NonFiniteReading);
        }
        // column-major 4x4: rotation in m[0..3], m[4..7], m[8..11]; translation m[12..15] [mm]
        let rot = nalgebra::Matrix3::new(m[0], m[4], m[8], m[1], m[5], m[9], m[2], m[6], m[10]);
        let rotation = nalgebra::UnitQuaternion::from_matrix(&rot);
        let translation =
            nalgebra::Translation3::new(m[12] / MM_PER_M, m[13] / MM_PER_M, m[14] / MM_PER_M);
        state.time_ns = t_ns;
        state.device_t_tool = Iso3::from_parts(translation, rotation);
        state.buttons = buttons;
        if code != 0 {
            return Err(DeviceFault::Vendor { code });
        }
        Ok(())
    }

    fn write(&mut self, command: &ForceCommand) -> Result<(), DeviceFault> {
        if !self.open {
            return Err(DeviceFault::NotOpen);
        }
        let f = if self.enabled {
            command.force
        } else {
            crate::math::Vec3::zeros()
        };
        for (slot, v) in self.shared.force.iter().zip(f.iter()) {
            let v = if v.is_finite() { *v } else { 0.0 };
            slot.store(v.to_bits(), Ordering::Relaxed);
        }
        Ok(())
    }

    fn wait_frame(&mut self, timeout_ns: u64) -> Result<u64, DeviceFault> {
        if !self.open {
            return Err(DeviceFault::NotOpen);
        }
        let start = crate::rt::sys::monotonic_now_ns();
        loop {
            let f = self.shared.frames.load(Ordering::Acquire);
            if f != self.last_frame {
                self.last_frame = f;
                return Ok(crate::rt::sys::monotonic_now_ns());
            }
            let now = crate::rt::sys::monotonic_now_ns();
            if now >= start + timeout_ns {
                return Err(DeviceFault::SchedulerStopped);
            }
            std::thread::park_timeout(std::time::Duration::from_nanos(start + timeout_ns - now));
        }
    }

    #[cfg(not(openhaptics_sdk))]
    fn close(&mut self) {
        self.open = false;
        self.enabled = false;
    }

    #[cfg(openhaptics_sdk)]
    fn close(&mut self) {
        if !self.open {
            return;
        }
        for f in &self.shared.force {
            f.store(0f64.to_bits(), Ordering::Relaxed);
        }
        self.shared.enable.store(false, Ordering::Relaxed);
        self.shared.stop.store(true, Ordering::Release);
        if let Some((handle, raw)) = self.schedule.take() {
            // SAFETY: stops the scheduler, removes our callback, then releases the device;
            // after hdUnschedule the callback no longer runs, so reclaiming the Arc is sound.
            unsafe {
                ffi::hdStopScheduler();
                ffi::hdUnschedule(handle);
                ffi::hdDisableDevice(self.shared.hhd.load(Ordering::Relaxed));
                drop(Arc::from_raw(raw));
            }
        }
        self.open = false;
        self.enabled = false;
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
}
