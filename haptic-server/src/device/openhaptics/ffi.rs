//! The subset of `HD/hd.h` used here (types and values from `hdDefines.h`, checked against
//! the SDK header). `HDAPI` and `HDCALLBACK` are `__stdcall` on 32-bit Windows and the C
//! convention elsewhere: `extern "system"`.
#![allow(dead_code)]

pub type Hhd = u32;
pub type HdEnum = u32;
pub type HdCallbackCode = u32;
pub type HdSchedulerHandle = core::ffi::c_ulong;
pub type HdSchedulerCallback = unsafe extern "system" fn(*mut core::ffi::c_void) -> HdCallbackCode;

/// `HDErrorInfo`.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct HdErrorInfo {
    pub error_code: u32,
    pub internal_error_code: i32,
    pub hhd: Hhd,
}

pub const HD_INVALID_HANDLE: Hhd = 0xFFFF_FFFF;

pub const HD_SUCCESS: u32 = 0x0000;
pub const HD_INVALID_ENUM: u32 = 0x0100;
pub const HD_BAD_HANDLE: u32 = 0x0104;
pub const HD_WARM_MOTORS: u32 = 0x0200;
pub const HD_EXCEEDED_MAX_FORCE: u32 = 0x0201;
pub const HD_FORCE_ERROR: u32 = 0x0204;
pub const HD_DEVICE_FAULT: u32 = 0x0300;
pub const HD_DEVICE_ALREADY_INITIATED: u32 = 0x0301;
pub const HD_COMM_ERROR: u32 = 0x0302;
pub const HD_COMM_CONFIG_ERROR: u32 = 0x0303;
pub const HD_TIMER_ERROR: u32 = 0x0304;
pub const HD_ILLEGAL_BEGIN: u32 = 0x0400;
pub const HD_ILLEGAL_END: u32 = 0x0401;
pub const HD_FRAME_ERROR: u32 = 0x0402;
pub const HD_INVALID_PRIORITY: u32 = 0x0500;
pub const HD_SCHEDULER_FULL: u32 = 0x0501;
pub const HD_INVALID_LICENSE: u32 = 0x0600;

pub const HD_CURRENT_BUTTONS: HdEnum = 0x2000;
pub const HD_CURRENT_POSITION: HdEnum = 0x2050;
pub const HD_CURRENT_VELOCITY: HdEnum = 0x2051;
pub const HD_CURRENT_TRANSFORM: HdEnum = 0x2052;
pub const HD_DEVICE_MODEL_TYPE: HdEnum = 0x2501;
pub const HD_MAX_WORKSPACE_DIMENSIONS: HdEnum = 0x2550;
pub const HD_USABLE_WORKSPACE_DIMENSIONS: HdEnum = 0x2551;
pub const HD_INPUT_DOF: HdEnum = 0x2553;
pub const HD_OUTPUT_DOF: HdEnum = 0x2554;
pub const HD_CALIBRATION_STYLE: HdEnum = 0x2555;
pub const HD_UPDATE_RATE: HdEnum = 0x2600;
pub const HD_NOMINAL_MAX_STIFFNESS: HdEnum = 0x2602;
pub const HD_NOMINAL_MAX_FORCE: HdEnum = 0x2603;
pub const HD_NOMINAL_MAX_CONTINUOUS_FORCE: HdEnum = 0x2604;
pub const HD_NOMINAL_MAX_DAMPING: HdEnum = 0x2609;
pub const HD_CURRENT_FORCE: HdEnum = 0x2700;
pub const HD_FORCE_OUTPUT: HdEnum = 0x4000;

pub const HD_CALIBRATION_OK: HdEnum = 0x5000;
pub const HD_CALIBRATION_NEEDS_UPDATE: HdEnum = 0x5001;
pub const HD_CALIBRATION_NEEDS_MANUAL_INPUT: HdEnum = 0x5002;
pub const HD_CALIBRATION_ENCODER_RESET: i32 = 1 << 0;
pub const HD_CALIBRATION_AUTO: i32 = 1 << 1;
pub const HD_CALIBRATION_INKWELL: i32 = 1 << 2;

pub const HD_CALLBACK_DONE: HdCallbackCode = 0;
pub const HD_CALLBACK_CONTINUE: HdCallbackCode = 1;
pub const HD_MAX_SCHEDULER_PRIORITY: u16 = 0xffff;

unsafe extern "system" {
    pub fn hdInitDevice(config_name: *const core::ffi::c_char) -> Hhd;
    pub fn hdDisableDevice(hhd: Hhd);
    pub fn hdEnable(cap: HdEnum);
    pub fn hdDisable(cap: HdEnum);
    pub fn hdBeginFrame(hhd: Hhd);
    pub fn hdEndFrame(hhd: Hhd);
    pub fn hdGetDoublev(name: HdEnum, value: *mut f64);
    pub fn hdGetIntegerv(name: HdEnum, value: *mut i32);
    pub fn hdGetString(name: HdEnum) -> *const core::ffi::c_char;
    pub fn hdSetDoublev(name: HdEnum, value: *const f64);
    pub fn hdGetError() -> HdErrorInfo;
    pub fn hdCheckCalibration() -> HdEnum;
    pub fn hdUpdateCalibration(style: HdEnum);
    pub fn hdScheduleAsynchronous(
        callback: HdSchedulerCallback,
        user_data: *mut core::ffi::c_void,
        priority: u16,
    ) -> HdSchedulerHandle;
    pub fn hdScheduleSynchronous(
        callback: HdSchedulerCallback,
        user_data: *mut core::ffi::c_void,
        priority: u16,
    );
    pub fn hdUnschedule(handle: HdSchedulerHandle);
    pub fn hdStartScheduler();
    pub fn hdStopScheduler();
}

/// How the driver treats an HD error code.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorClass {
    /// The device or its scheduler cannot go on (device fault, timer, frame nesting, bad
    /// handle, comm configuration, licence): the callback ends with a zero-force frame and
    /// output off.
    Fatal,
    /// A force error (`0x02xx`: warm motors, exceeded force / impulse / velocity): the
    /// library switched output off; the driver latches it off until the next
    /// `enable_forces(true)`.
    Force,
    /// Anything else (a communication glitch, a function error): zero force while it
    /// lasts; the output stays enabled.
    Transient,
}

/// The class of `code` (not `HD_SUCCESS`).
pub const fn classify(code: u32) -> ErrorClass {
    match code {
        HD_DEVICE_FAULT | HD_TIMER_ERROR | HD_COMM_CONFIG_ERROR | HD_BAD_HANDLE
        | HD_ILLEGAL_BEGIN | HD_ILLEGAL_END | HD_FRAME_ERROR | HD_INVALID_LICENSE => {
            ErrorClass::Fatal
        }
        0x0200..=0x02FF => ErrorClass::Force,
        _ => ErrorClass::Transient,
    }
}
