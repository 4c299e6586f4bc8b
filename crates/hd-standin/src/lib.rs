//! A stand-in for the OpenHaptics HD library (libHD), **for tests only**.
//!
//! It exports, with the SDK's names, signatures (`HDAPI`/`HDCALLBACK` = `extern "system"`)
//! and constants (`hdDefines.h`), the subset of the HD API that haptic-server's OpenHaptics
//! driver calls, so CI builds and runs the driver's real FFI path (`cfg(openhaptics_sdk)`)
//! against it. Linked into a test binary through haptic-server's `hd-standin` feature, the
//! symbols below resolve the driver's `extern` block exactly as libHD's would.
//!
//! ```text
//! device      hdInitDevice / hdDisableDevice; one device ("Default Device" or NULL)
//! properties  hdGetDoublev / hdGetIntegerv / hdGetString: model, nominal max force and
//!             continuous force [N], usable and max workspace [mm], DOF, update rate [Hz],
//!             calibration style, stiffness [N/mm], damping [N·s/mm]  (Config)
//! frames      hdBeginFrame latches the scripted pose (position [mm], rotation, velocity
//!             [mm/s], buttons); hdSetDoublev(HD_CURRENT_FORCE) sets the frame's force;
//!             hdEndFrame sends it (zero while HD_FORCE_OUTPUT is disabled) and records it
//! scheduler   hdStartScheduler starts one thread calling every scheduled callback once per
//!             period (1 ms, absolute deadlines); a callback returning HD_CALLBACK_DONE is
//!             removed; hdScheduleSynchronous blocks until its callback is done;
//!             hdStopScheduler joins the thread
//! errors      a stack (hdGetError pops the most recent, HD_SUCCESS when empty); an injected
//!             error is pushed every frame until cleared; a force error (0x02xx) switches
//!             force output off, as the library does; a force above the nominal maximum at
//!             hdEndFrame raises HD_EXCEEDED_MAX_FORCE and switches output off
//! calibration hdCheckCalibration reports Config::calibration; hdUpdateCalibration(style)
//!             with a supported style turns NEEDS_UPDATE into OK (NEEDS_MANUAL_INPUT stays)
//! ```
//!
//! The control API ([`StandIn`]) scripts the stylus, injects errors and reads back what the
//! device received ([`Event`]s, in order). There is one process-wide device: a test takes it
//! with [`StandIn::exclusive`], which serialises tests and resets the device.
#![allow(unsafe_code)]
#![warn(clippy::undocumented_unsafe_blocks)]

use std::ffi::{CStr, CString, c_char, c_ulong, c_void};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, LazyLock, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// The HD constants used here, with `hdDefines.h`'s values.
pub mod hd {
    #![allow(missing_docs)]
    pub const HD_SUCCESS: u32 = 0x0000;
    pub const HD_INVALID_ENUM: u32 = 0x0100;
    pub const HD_INVALID_VALUE: u32 = 0x0101;
    pub const HD_INVALID_OPERATION: u32 = 0x0102;
    pub const HD_BAD_HANDLE: u32 = 0x0104;
    pub const HD_WARM_MOTORS: u32 = 0x0200;
    pub const HD_EXCEEDED_MAX_FORCE: u32 = 0x0201;
    pub const HD_EXCEEDED_MAX_FORCE_IMPULSE: u32 = 0x0202;
    pub const HD_EXCEEDED_MAX_VELOCITY: u32 = 0x0203;
    pub const HD_FORCE_ERROR: u32 = 0x0204;
    pub const HD_DEVICE_FAULT: u32 = 0x0300;
    pub const HD_DEVICE_ALREADY_INITIATED: u32 = 0x0301;
    pub const HD_COMM_ERROR: u32 = 0x0302;
    pub const HD_COMM_CONFIG_ERROR: u32 = 0x0303;
    pub const HD_TIMER_ERROR: u32 = 0x0304;
    pub const HD_ILLEGAL_BEGIN: u32 = 0x0400;
    pub const HD_ILLEGAL_END: u32 = 0x0401;

    pub const HD_CURRENT_BUTTONS: u32 = 0x2000;
    pub const HD_CURRENT_POSITION: u32 = 0x2050;
    pub const HD_CURRENT_VELOCITY: u32 = 0x2051;
    pub const HD_CURRENT_TRANSFORM: u32 = 0x2052;
    pub const HD_DEVICE_MODEL_TYPE: u32 = 0x2501;
    pub const HD_MAX_WORKSPACE_DIMENSIONS: u32 = 0x2550;
    pub const HD_USABLE_WORKSPACE_DIMENSIONS: u32 = 0x2551;
    pub const HD_INPUT_DOF: u32 = 0x2553;
    pub const HD_OUTPUT_DOF: u32 = 0x2554;
    pub const HD_CALIBRATION_STYLE: u32 = 0x2555;
    pub const HD_UPDATE_RATE: u32 = 0x2600;
    pub const HD_NOMINAL_MAX_STIFFNESS: u32 = 0x2602;
    pub const HD_NOMINAL_MAX_FORCE: u32 = 0x2603;
    pub const HD_NOMINAL_MAX_CONTINUOUS_FORCE: u32 = 0x2604;
    pub const HD_NOMINAL_MAX_DAMPING: u32 = 0x2609;
    pub const HD_CURRENT_FORCE: u32 = 0x2700;
    pub const HD_FORCE_OUTPUT: u32 = 0x4000;

    pub const HD_CALIBRATION_OK: u32 = 0x5000;
    pub const HD_CALIBRATION_NEEDS_UPDATE: u32 = 0x5001;
    pub const HD_CALIBRATION_NEEDS_MANUAL_INPUT: u32 = 0x5002;
    pub const HD_CALIBRATION_ENCODER_RESET: i32 = 1 << 0;
    pub const HD_CALIBRATION_AUTO: i32 = 1 << 1;
    pub const HD_CALIBRATION_INKWELL: i32 = 1 << 2;

    pub const HD_CALLBACK_DONE: u32 = 0;
    pub const HD_CALLBACK_CONTINUE: u32 = 1;
    pub const HD_INVALID_HANDLE: u32 = 0xFFFF_FFFF;
}

/// `HDErrorInfo` (`hdDefines.h`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct HdErrorInfo {
    /// The `HD_` error code.
    pub error_code: u32,
    /// The device's internal code (the stand-in: 0).
    pub internal_error_code: i32,
    /// The device handle.
    pub hhd: u32,
}

/// `HDSchedulerCallback`.
pub type HdSchedulerCallback = unsafe extern "system" fn(*mut c_void) -> u32;

/// The handle `hdInitDevice` returns.
pub const DEVICE_HANDLE: u32 = 1;

/// Calibration state reported by `hdCheckCalibration`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Calibration {
    /// `HD_CALIBRATION_OK`.
    Ok,
    /// `HD_CALIBRATION_NEEDS_UPDATE`: `hdUpdateCalibration` with a supported style fixes it.
    NeedsUpdate,
    /// `HD_CALIBRATION_NEEDS_MANUAL_INPUT`: the user must act (inkwell, reset pose).
    NeedsManualInput,
}

/// What the stand-in device is.
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    /// `HD_DEVICE_MODEL_TYPE`.
    pub model: String,
    /// `HD_NOMINAL_MAX_FORCE` \[N\].
    pub max_force_n: f64,
    /// `HD_NOMINAL_MAX_CONTINUOUS_FORCE` \[N\].
    pub max_continuous_force_n: f64,
    /// `HD_NOMINAL_MAX_STIFFNESS` \[N/mm\].
    pub max_stiffness_n_per_mm: f64,
    /// `HD_NOMINAL_MAX_DAMPING` \[N·s/mm\].
    pub max_damping_n_s_per_mm: f64,
    /// `HD_USABLE_WORKSPACE_DIMENSIONS`: min x, y, z, max x, y, z \[mm\].
    pub usable_workspace_mm: [f64; 6],
    /// `HD_MAX_WORKSPACE_DIMENSIONS` \[mm\].
    pub max_workspace_mm: [f64; 6],
    /// `HD_INPUT_DOF`.
    pub input_dof: i32,
    /// `HD_OUTPUT_DOF`.
    pub output_dof: i32,
    /// `HD_UPDATE_RATE` \[Hz\].
    pub update_rate_hz: i32,
    /// `hdCheckCalibration`'s answer at start.
    pub calibration: Calibration,
    /// `HD_CALIBRATION_STYLE`: the styles `hdUpdateCalibration` accepts.
    pub calibration_styles: i32,
    /// Whether `HD_CURRENT_VELOCITY` is answered (else `HD_INVALID_ENUM`).
    pub reports_velocity: bool,
    /// An error `hdInitDevice` raises (returning `HD_INVALID_HANDLE`).
    pub init_error: Option<u32>,
    /// The scheduler's period.
    pub period: Duration,
}

impl Default for Config {
    /// A Touch-sized device: 3.3 N peak, 0.88 N continuous, a 160 x 120 x 70 mm usable box
    /// whose centre is off the HD origin (0, 10, -35) mm, calibrated, 1 kHz.
    fn default() -> Self {
        Self {
            model: "HD stand-in (tests only)".to_owned(),
            max_force_n: 3.3,
            max_continuous_force_n: 0.88,
            max_stiffness_n_per_mm: 0.5,
            max_damping_n_s_per_mm: 0.002,
            usable_workspace_mm: [-80.0, -50.0, -70.0, 80.0, 70.0, 0.0],
            max_workspace_mm: [-210.0, -110.0, -85.0, 210.0, 205.0, 130.0],
            input_dof: 6,
            output_dof: 3,
            update_rate_hz: 1000,
            calibration: Calibration::Ok,
            calibration_styles: hd::HD_CALIBRATION_INKWELL,
            reports_velocity: true,
            init_error: None,
            period: Duration::from_millis(1),
        }
    }
}

/// The stylus in one frame (HD frame: x right, y up, z towards the user).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Position \[mm\].
    pub position_mm: [f64; 3],
    /// Rotation, column-major 3x3.
    pub rotation: [f64; 9],
    /// Velocity \[mm/s\].
    pub velocity_mm_s: [f64; 3],
    /// Button bits.
    pub buttons: i32,
}

impl Pose {
    /// At `position_mm`, identity rotation, at rest, no button.
    pub fn at(position_mm: [f64; 3]) -> Self {
        Self {
            position_mm,
            rotation: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
            velocity_mm_s: [0.0; 3],
            buttons: 0,
        }
    }
}

/// What the device saw, in order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Event {
    /// `hdInitDevice` succeeded.
    Init,
    /// `hdEnable(cap)`.
    Enable(u32),
    /// `hdDisable(cap)`.
    Disable(u32),
    /// The library switched force output off itself (a force error).
    LibraryForceOff(u32),
    /// A frame ended: the force set in it \[N\] (HD frame) and whether output was enabled
    /// (the motors got `force` if so, zero if not).
    Frame {
        /// Frame number from 0.
        n: u64,
        /// The force set with `hdSetDoublev(HD_CURRENT_FORCE)` (zero if none).
        force: [f64; 3],
        /// `HD_FORCE_OUTPUT` enabled at the end of the frame.
        output: bool,
    },
    /// `hdUpdateCalibration(style)`.
    CalibrationUpdate(i32),
    /// `hdStartScheduler`.
    SchedulerStarted,
    /// `hdStopScheduler`.
    SchedulerStopped,
    /// `hdUnschedule`.
    Unscheduled,
    /// `hdDisableDevice`.
    DeviceDisabled,
}

impl Event {
    /// The force the motors got in a frame event (zero while output is disabled).
    pub fn motor_force(&self) -> Option<[f64; 3]> {
        match *self {
            Event::Frame { force, output, .. } => Some(if output { force } else { [0.0; 3] }),
            _ => None,
        }
    }
}

type Script = Box<dyn FnMut(u64) -> Pose + Send>;

struct State {
    config: Config,
    model_c: CString,
    initialized: bool,
    calibration: Calibration,
    pose: Pose,
    script: Option<Script>,
    in_frame: bool,
    frame_force: [f64; 3],
    output: bool,
    errors: Vec<HdErrorInfo>,
    injected: Option<u32>,
    frames: u64,
    over_limit: u64,
    events: Vec<Event>,
}

impl State {
    fn new(config: Config) -> Self {
        let model_c = CString::new(config.model.replace('\0', " ")).unwrap_or_default();
        let calibration = config.calibration;
        let centre = centre(&config.usable_workspace_mm);
        Self {
            config,
            model_c,
            initialized: false,
            calibration,
            pose: Pose::at(centre),
            script: None,
            in_frame: false,
            frame_force: [0.0; 3],
            output: false,
            errors: Vec::new(),
            injected: None,
            frames: 0,
            over_limit: 0,
            events: Vec::new(),
        }
    }

    fn push_error(&mut self, code: u32) {
        if self.errors.len() < 256 {
            self.errors.push(HdErrorInfo {
                error_code: code,
                internal_error_code: 0,
                hhd: DEVICE_HANDLE,
            });
        }
        if (0x0200..0x0300).contains(&code) && self.output {
            self.output = false;
            self.events.push(Event::LibraryForceOff(code));
        }
    }
}

fn centre(box_mm: &[f64; 6]) -> [f64; 3] {
    [
        0.5 * (box_mm[0] + box_mm[3]),
        0.5 * (box_mm[1] + box_mm[4]),
        0.5 * (box_mm[2] + box_mm[5]),
    ]
}

static STATE: LazyLock<Mutex<State>> = LazyLock::new(|| Mutex::new(State::new(Config::default())));
static CHANGED: Condvar = Condvar::new();
static TEST_LOCK: Mutex<()> = Mutex::new(());

fn state() -> MutexGuard<'static, State> {
    STATE
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

fn notify() {
    CHANGED.notify_all();
}

struct Entry {
    handle: c_ulong,
    callback: HdSchedulerCallback,
    data: usize,
    priority: u16,
    sync_done: Option<Arc<AtomicBool>>,
}

#[derive(Default)]
struct Sched {
    entries: Vec<Entry>,
    next_handle: c_ulong,
    thread: Option<JoinHandle<()>>,
    running: Option<Arc<AtomicBool>>,
    paused: bool,
}

static SCHED: LazyLock<Mutex<Sched>> = LazyLock::new(|| Mutex::new(Sched::default()));

fn sched() -> MutexGuard<'static, Sched> {
    SCHED
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

fn scheduler_thread(running: Arc<AtomicBool>, period: Duration) {
    let mut next = Instant::now() + period;
    while running.load(Ordering::Acquire) {
        let (paused, mut batch): (bool, Vec<(c_ulong, HdSchedulerCallback, usize, u16)>) = {
            let s = sched();
            (
                s.paused,
                s.entries
                    .iter()
                    .map(|e| (e.handle, e.callback, e.data, e.priority))
                    .collect(),
            )
        };
        if !paused {
            batch.sort_by_key(|b| std::cmp::Reverse(b.3));
            for (handle, callback, data, _) in batch {
                // SAFETY: the callback and its data were given to hdSchedule* by the caller,
                // who keeps the data alive while the callback is scheduled (the HD contract).
                let code = unsafe { callback(data as *mut c_void) };
                if code == hd::HD_CALLBACK_DONE {
                    let mut s = sched();
                    if let Some(i) = s.entries.iter().position(|e| e.handle == handle) {
                        let e = s.entries.remove(i);
                        if let Some(done) = e.sync_done {
                            done.store(true, Ordering::Release);
                        }
                    }
                    drop(s);
                    notify();
                }
            }
        }
        let now = Instant::now();
        if next > now {
            std::thread::sleep(next - now);
        } else if now - next > period * 20 {
            next = now;
        }
        next += period;
    }
}

// ---------------------------------------------------------------------------------------
// The HD API (hd.h), `HDAPI` = `extern "system"` (__stdcall on 32-bit Windows, C elsewhere).
// ---------------------------------------------------------------------------------------

/// `HHD hdInitDevice(HDstring pConfigName)`.
///
/// # Safety
///
/// `name` is null (`HD_DEFAULT_DEVICE`) or a NUL-terminated string.
#[unsafe(no_mangle)]
pub unsafe extern "system" fn hdInitDevice(name: *const c_char) -> u32 {
    let mut s = state();
    if !name.is_null() {
        // SAFETY: the caller passes a NUL-terminated string (function contract).
        let n = unsafe { CStr::from_ptr(name) };
        if n.to_bytes() != b"Default Device" && n.to_bytes() != b"Default PHANToM" {
            s.push_error(hd::HD_COMM_CONFIG_ERROR);
            return hd::HD_INVALID_HANDLE;
        }
    }
    if let Some(code) = s.config.init_error {
        s.push_error(code);
        return hd::HD_INVALID_HANDLE;
    }
    if s.initialized {
        s.push_error(hd::HD_DEVICE_ALREADY_INITIATED);
        return hd::HD_INVALID_HANDLE;
    }
    s.initialized = true;
    s.output = false;
    s.events.push(Event::Init);
    drop(s);
    notify();
    DEVICE_HANDLE
}

/// `void hdDisableDevice(HHD hHD)`.
#[unsafe(no_mangle)]
pub extern "system" fn hdDisableDevice(hhd: u32) {
    let mut s = state();
    if hhd != DEVICE_HANDLE || !s.initialized {
        s.push_error(hd::HD_BAD_HANDLE);
        return;
    }
    s.initialized = false;
    s.output = false;
    s.events.push(Event::DeviceDisabled);
    drop(s);
    notify();
}

/// `void hdEnable(HDenum cap)`.
#[unsafe(no_mangle)]
pub extern "system" fn hdEnable(cap: u32) {
    let mut s = state();
    if !s.initialized {
        s.push_error(hd::HD_INVALID_OPERATION);
        return;
    }
    if cap == hd::HD_FORCE_OUTPUT {
        s.output = true;
    }
    s.events.push(Event::Enable(cap));
}

/// `void hdDisable(HDenum cap)`.
#[unsafe(no_mangle)]
pub extern "system" fn hdDisable(cap: u32) {
    let mut s = state();
    if cap == hd::HD_FORCE_OUTPUT {
        s.output = false;
    }
    s.events.push(Event::Disable(cap));
    drop(s);
    notify();
}

/// `HDboolean hdIsEnabled(HDenum cap)`.
#[unsafe(no_mangle)]
pub extern "system" fn hdIsEnabled(cap: u32) -> u8 {
    let s = state();
    u8::from(cap == hd::HD_FORCE_OUTPUT && s.output)
}

/// `void hdBeginFrame(HHD hHD)`: latches the (scripted) pose of this frame.
#[unsafe(no_mangle)]
pub extern "system" fn hdBeginFrame(hhd: u32) {
    let mut s = state();
    if hhd != DEVICE_HANDLE || !s.initialized {
        s.push_error(hd::HD_BAD_HANDLE);
        return;
    }
    if s.in_frame {
        s.push_error(hd::HD_ILLEGAL_BEGIN);
        return;
    }
    s.in_frame = true;
    s.frame_force = [0.0; 3];
    let n = s.frames;
    if let Some(mut script) = s.script.take() {
        s.pose = script(n);
        s.script = Some(script);
    }
}

/// `void hdEndFrame(HHD hHD)`: sends the frame's force and records it.
#[unsafe(no_mangle)]
pub extern "system" fn hdEndFrame(hhd: u32) {
    let mut s = state();
    if hhd != DEVICE_HANDLE || !s.initialized {
        s.push_error(hd::HD_BAD_HANDLE);
        return;
    }
    if !s.in_frame {
        s.push_error(hd::HD_ILLEGAL_END);
        return;
    }
    s.in_frame = false;
    let f = s.frame_force;
    let norm = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
    if s.output && (norm.is_nan() || norm > s.config.max_force_n) {
        s.over_limit += 1;
        s.push_error(hd::HD_EXCEEDED_MAX_FORCE);
    }
    let n = s.frames;
    let output = s.output;
    s.events.push(Event::Frame {
        n,
        force: f,
        output,
    });
    s.frames += 1;
    if let Some(code) = s.injected {
        s.push_error(code);
    }
    drop(s);
    notify();
}

fn write_doubles(dst: *mut f64, src: &[f64]) {
    for (i, v) in src.iter().enumerate() {
        // SAFETY: hdGetDoublev's contract: `dst` holds as many doubles as the query returns.
        unsafe { dst.add(i).write(*v) };
    }
}

/// `void hdGetDoublev(HDenum pname, HDdouble *params)`.
///
/// # Safety
///
/// `params` holds as many doubles as `pname` returns (3 for positions, 16 for transforms, 6
/// for workspaces, 1 for scalars).
#[unsafe(no_mangle)]
pub unsafe extern "system" fn hdGetDoublev(pname: u32, params: *mut f64) {
    let mut s = state();
    let p = s.pose;
    let c = &s.config;
    match pname {
        hd::HD_CURRENT_POSITION => write_doubles(params, &p.position_mm),
        hd::HD_CURRENT_VELOCITY if c.reports_velocity => write_doubles(params, &p.velocity_mm_s),
        hd::HD_CURRENT_TRANSFORM => {
            let r = p.rotation;
            let t = p.position_mm;
            write_doubles(
                params,
                &[
                    r[0], r[1], r[2], 0.0, r[3], r[4], r[5], 0.0, r[6], r[7], r[8], 0.0, t[0],
                    t[1], t[2], 1.0,
                ],
            );
        }
        hd::HD_NOMINAL_MAX_FORCE => write_doubles(params, &[c.max_force_n]),
        hd::HD_NOMINAL_MAX_CONTINUOUS_FORCE => write_doubles(params, &[c.max_continuous_force_n]),
        hd::HD_NOMINAL_MAX_STIFFNESS => write_doubles(params, &[c.max_stiffness_n_per_mm]),
        hd::HD_NOMINAL_MAX_DAMPING => write_doubles(params, &[c.max_damping_n_s_per_mm]),
        hd::HD_USABLE_WORKSPACE_DIMENSIONS => write_doubles(params, &c.usable_workspace_mm),
        hd::HD_MAX_WORKSPACE_DIMENSIONS => write_doubles(params, &c.max_workspace_mm),
        _ => s.push_error(hd::HD_INVALID_ENUM),
    }
}

/// `void hdGetIntegerv(HDenum pname, HDint *params)`.
///
/// # Safety
///
/// `params` holds as many ints as `pname` returns (1 for every query answered here).
#[unsafe(no_mangle)]
pub unsafe extern "system" fn hdGetIntegerv(pname: u32, params: *mut i32) {
    let mut s = state();
    let v = match pname {
        hd::HD_CURRENT_BUTTONS => s.pose.buttons,
        hd::HD_INPUT_DOF => s.config.input_dof,
        hd::HD_OUTPUT_DOF => s.config.output_dof,
        hd::HD_UPDATE_RATE => s.config.update_rate_hz,
        hd::HD_CALIBRATION_STYLE => s.config.calibration_styles,
        _ => {
            s.push_error(hd::HD_INVALID_ENUM);
            return;
        }
    };
    // SAFETY: the caller's `params` holds one int (function contract).
    unsafe { params.write(v) };
}

/// `HDstring hdGetString(HDenum pname)`: the pointer stays valid until the stand-in is
/// reconfigured.
#[unsafe(no_mangle)]
pub extern "system" fn hdGetString(pname: u32) -> *const c_char {
    let mut s = state();
    if pname == hd::HD_DEVICE_MODEL_TYPE {
        s.model_c.as_ptr()
    } else {
        s.push_error(hd::HD_INVALID_ENUM);
        core::ptr::null()
    }
}

/// `void hdSetDoublev(HDenum pname, const HDdouble *params)`.
///
/// # Safety
///
/// `params` holds 3 doubles for `HD_CURRENT_FORCE`.
#[unsafe(no_mangle)]
pub unsafe extern "system" fn hdSetDoublev(pname: u32, params: *const f64) {
    let mut s = state();
    if pname != hd::HD_CURRENT_FORCE {
        s.push_error(hd::HD_INVALID_ENUM);
        return;
    }
    if !s.in_frame {
        s.push_error(hd::HD_INVALID_OPERATION);
        return;
    }
    // SAFETY: the caller's `params` holds 3 doubles (function contract).
    let f = unsafe { [params.read(), params.add(1).read(), params.add(2).read()] };
    s.frame_force = f;
}

/// `HDErrorInfo hdGetError(void)`: pops the most recent error (`HD_SUCCESS` when none).
#[unsafe(no_mangle)]
pub extern "system" fn hdGetError() -> HdErrorInfo {
    let mut s = state();
    s.errors.pop().unwrap_or(HdErrorInfo {
        error_code: hd::HD_SUCCESS,
        internal_error_code: 0,
        hhd: DEVICE_HANDLE,
    })
}

/// `HDenum hdCheckCalibration(void)`.
#[unsafe(no_mangle)]
pub extern "system" fn hdCheckCalibration() -> u32 {
    match state().calibration {
        Calibration::Ok => hd::HD_CALIBRATION_OK,
        Calibration::NeedsUpdate => hd::HD_CALIBRATION_NEEDS_UPDATE,
        Calibration::NeedsManualInput => hd::HD_CALIBRATION_NEEDS_MANUAL_INPUT,
    }
}

/// `void hdUpdateCalibration(HDenum style)`.
#[unsafe(no_mangle)]
pub extern "system" fn hdUpdateCalibration(style: u32) {
    let mut s = state();
    let style = style as i32;
    s.events.push(Event::CalibrationUpdate(style));
    if style & s.config.calibration_styles == 0 || style.count_ones() != 1 {
        s.push_error(hd::HD_INVALID_VALUE);
        return;
    }
    if s.calibration == Calibration::NeedsUpdate {
        s.calibration = Calibration::Ok;
    }
}

fn schedule(
    callback: HdSchedulerCallback,
    data: *mut c_void,
    priority: u16,
    sync: bool,
) -> (c_ulong, Option<Arc<AtomicBool>>) {
    let mut s = sched();
    s.next_handle += 1;
    let handle = s.next_handle;
    let done = sync.then(|| Arc::new(AtomicBool::new(false)));
    s.entries.push(Entry {
        handle,
        callback,
        data: data as usize,
        priority,
        sync_done: done.clone(),
    });
    (handle, done)
}

/// `HDSchedulerHandle hdScheduleAsynchronous(HDSchedulerCallback, void *pUserData, HDushort
/// nPriority)`.
#[unsafe(no_mangle)]
pub extern "system" fn hdScheduleAsynchronous(
    callback: HdSchedulerCallback,
    data: *mut c_void,
    priority: u16,
) -> c_ulong {
    schedule(callback, data, priority, false).0
}

/// `void hdScheduleSynchronous(HDSchedulerCallback, void *pUserData, HDushort nPriority)`:
/// blocks until the callback returns `HD_CALLBACK_DONE` (the scheduler must be running;
/// else `HD_INVALID_OPERATION`).
#[unsafe(no_mangle)]
pub extern "system" fn hdScheduleSynchronous(
    callback: HdSchedulerCallback,
    data: *mut c_void,
    priority: u16,
) {
    if sched().running.is_none() {
        state().push_error(hd::HD_INVALID_OPERATION);
        return;
    }
    let (handle, done) = schedule(callback, data, priority, true);
    let Some(done) = done else { return };
    let deadline = Instant::now() + Duration::from_secs(10);
    let mut s = state();
    while !done.load(Ordering::Acquire) {
        let now = Instant::now();
        if now >= deadline || sched().running.is_none() {
            drop(s);
            let mut sc = sched();
            sc.entries.retain(|e| e.handle != handle);
            drop(sc);
            state().push_error(hd::HD_TIMER_ERROR);
            return;
        }
        s = CHANGED
            .wait_timeout(s, (deadline - now).min(Duration::from_millis(5)))
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .0;
    }
}

/// `void hdUnschedule(HDSchedulerHandle)`.
#[unsafe(no_mangle)]
pub extern "system" fn hdUnschedule(handle: c_ulong) {
    let mut s = sched();
    let before = s.entries.len();
    s.entries.retain(|e| e.handle != handle);
    let removed = s.entries.len() != before;
    drop(s);
    let mut st = state();
    if removed {
        st.events.push(Event::Unscheduled);
    } else {
        st.push_error(hd::HD_INVALID_VALUE);
    }
}

/// `void hdStartScheduler(void)`.
#[unsafe(no_mangle)]
pub extern "system" fn hdStartScheduler() {
    let period = state().config.period;
    let mut s = sched();
    if s.running.is_some() {
        return;
    }
    let running = Arc::new(AtomicBool::new(true));
    let r = Arc::clone(&running);
    match std::thread::Builder::new()
        .name("hd-standin-scheduler".into())
        .spawn(move || scheduler_thread(r, period))
    {
        Ok(t) => {
            s.thread = Some(t);
            s.running = Some(running);
            drop(s);
            state().events.push(Event::SchedulerStarted);
        }
        Err(_) => {
            drop(s);
            state().push_error(hd::HD_TIMER_ERROR);
        }
    }
}

/// `void hdStopScheduler(void)`: returns once the scheduler thread has ended (no callback
/// runs after it).
#[unsafe(no_mangle)]
pub extern "system" fn hdStopScheduler() {
    let (thread, running) = {
        let mut s = sched();
        (s.thread.take(), s.running.take())
    };
    if let Some(r) = running {
        r.store(false, Ordering::Release);
    }
    if let Some(t) = thread {
        if t.thread().id() != std::thread::current().id() {
            let _ = t.join();
        }
        state().events.push(Event::SchedulerStopped);
        notify();
    }
}

// ---------------------------------------------------------------------------------------
// The control API for tests.
// ---------------------------------------------------------------------------------------

/// Exclusive use of the stand-in device by one test (see the crate docs).
#[derive(Debug)]
pub struct StandIn {
    _guard: MutexGuard<'static, ()>,
}

impl StandIn {
    /// Waits for the device, stops a scheduler left running, and resets everything to
    /// `Config::default()`.
    pub fn exclusive() -> Self {
        let guard = TEST_LOCK
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        hdStopScheduler();
        *sched() = Sched::default();
        *state() = State::new(Config::default());
        Self { _guard: guard }
    }

    /// Changes the configuration (the pose is re-centred in the usable workspace; the
    /// calibration state is the new config's).
    pub fn configure(&self, f: impl FnOnce(&mut Config)) {
        let mut s = state();
        let mut c = s.config.clone();
        f(&mut c);
        let mut fresh = State::new(c);
        fresh.initialized = s.initialized;
        fresh.events = std::mem::take(&mut s.events);
        *s = fresh;
    }

    /// The configuration.
    pub fn config(&self) -> Config {
        state().config.clone()
    }

    /// Holds the stylus at `pose` (drops a script).
    pub fn set_pose(&self, pose: Pose) {
        let mut s = state();
        s.script = None;
        s.pose = pose;
    }

    /// Moves the stylus by `script(frame)` (evaluated at each `hdBeginFrame`).
    pub fn set_script(&self, script: impl FnMut(u64) -> Pose + Send + 'static) {
        state().script = Some(Box::new(script));
    }

    /// The centre of the usable workspace \[mm\] (HD frame).
    pub fn usable_centre_mm(&self) -> [f64; 3] {
        centre(&state().config.usable_workspace_mm)
    }

    /// From now on every frame pushes `code` on the error stack until [`StandIn::clear_error`]
    /// (a force error also switches output off, once, as the library does).
    pub fn inject_error(&self, code: u32) {
        state().injected = Some(code);
    }

    /// Stops the injected error.
    pub fn clear_error(&self) {
        state().injected = None;
    }

    /// Pushes `code` on the error stack once.
    pub fn push_error(&self, code: u32) {
        state().push_error(code);
    }

    /// Stops (`true`) or resumes the scheduler's callbacks (frames stop coming).
    pub fn pause_scheduler(&self, paused: bool) {
        sched().paused = paused;
    }

    /// Sets the calibration state.
    pub fn set_calibration(&self, c: Calibration) {
        state().calibration = c;
    }

    /// The calibration state now.
    pub fn calibration(&self) -> Calibration {
        state().calibration
    }

    /// Every event so far.
    pub fn events(&self) -> Vec<Event> {
        state().events.clone()
    }

    /// Frames ended so far.
    pub fn frames(&self) -> u64 {
        state().frames
    }

    /// Whether `HD_FORCE_OUTPUT` is enabled now.
    pub fn output_enabled(&self) -> bool {
        state().output
    }

    /// Whether the device is initialised (between `hdInitDevice` and `hdDisableDevice`).
    pub fn initialized(&self) -> bool {
        state().initialized
    }

    /// Whether the scheduler thread runs.
    pub fn scheduler_running(&self) -> bool {
        sched().running.is_some()
    }

    /// Callbacks scheduled now.
    pub fn scheduled(&self) -> usize {
        sched().entries.len()
    }

    /// Errors left on the stack.
    pub fn pending_errors(&self) -> usize {
        state().errors.len()
    }

    /// Frames that ended with output enabled and a force above `HD_NOMINAL_MAX_FORCE`.
    pub fn over_limit_frames(&self) -> u64 {
        state().over_limit
    }

    /// Waits until `pred(events, frames)` holds or `timeout` passes; returns whether it held.
    pub fn wait_for(&self, timeout: Duration, mut pred: impl FnMut(&[Event], u64) -> bool) -> bool {
        let deadline = Instant::now() + timeout;
        let mut s = state();
        loop {
            if pred(&s.events, s.frames) {
                return true;
            }
            let now = Instant::now();
            if now >= deadline {
                return false;
            }
            s = CHANGED
                .wait_timeout(s, (deadline - now).min(Duration::from_millis(10)))
                .unwrap_or_else(std::sync::PoisonError::into_inner)
                .0;
        }
    }

    /// Waits until `n` more frames have ended (from now) or `timeout` passes.
    pub fn wait_frames(&self, n: u64, timeout: Duration) -> bool {
        let start = self.frames();
        self.wait_for(timeout, |_, f| f >= start + n)
    }
}

impl Drop for StandIn {
    fn drop(&mut self) {
        hdStopScheduler();
    }
}
