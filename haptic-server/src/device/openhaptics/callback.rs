//! What runs on the HD scheduler thread, and the state it shares with the servo thread.
//!
//! Everything here is atomics: no lock, no allocation, no formatting (the callback runs at
//! 1 kHz on the HD thread, next to the motors). The two directions are seqlocks with a
//! single writer each:
//!
//! ```text
//! writer   s = seq; seq <- s + 1 (Relaxed); fence(Release); data <- ... (Relaxed); seq <- s + 2 (Release)
//! reader   s1 = seq (Acquire); odd -> retry; data (Relaxed); fence(Acquire); s2 = seq (Relaxed);
//!          s1 == s2 -> the data is one writer's, whole
//! reading  HD thread -> servo: transform (mm, column-major), velocity (mm/s), buttons
//! command  servo -> HD thread: force in the HD frame [N]; its sequence number doubles as the
//!          write counter the watchdog watches
//! ```
//!
//! One frame of the callback:
//!
//! ```text
//! stop requested or a fatal error pending -> frame with zero force, hdDisable(HD_FORCE_OUTPUT), DONE
//! hdBeginFrame; position, transform, (velocity), buttons
//! drain the error stack (all of it, bounded): Fatal -> zero force, end frame, output off, DONE
//!                                             Force -> latch output off; Transient -> zero force
//! command (seqlock) -> watchdog: no new write for WATCHDOG_STALE_FRAMES frames while output is
//!   wanted -> ramp the last force to zero over WATCHDOG_RAMP_FRAMES, then output off; re-armed
//!   when the servo writes again, with a zero force (its own ramp-out ended)
//! output wanted and not latched and watchdog not tripped: hdEnable once (on the edge), before
//!   the frame's force; else zero force, and hdDisable once (on the edge) after that frame
//! hdSetDoublev(HD_CURRENT_FORCE); hdEndFrame; drain again (acted on in this or the next frame)
//! publish the reading; frames += 1; unpark the servo thread; CONTINUE
//! ```
//!
//! The frame runs inside `catch_unwind`: a panic may not unwind into the HD scheduler (C code;
//! Rust would abort the process, and with it every guarantee the driver makes about the force).
//! A caught panic ends the frame that was open with zero force (or sends one frame of zero
//! force), disables output, latches [`CALLBACK_PANICKED`] as the driver's fatal code and
//! returns `HD_CALLBACK_DONE`: the callback is never scheduled again, every `read` of the servo
//! returns `Vendor { code: CALLBACK_PANICKED }` and `wait_frame` `SchedulerStopped`, and
//! `close` stops the scheduler and releases the device as usual. A second panic while doing
//! that is caught too and leaves only `hdDisable(HD_FORCE_OUTPUT)`.
use std::sync::OnceLock;
use std::sync::atomic::{AtomicBool, AtomicU32, AtomicU64, Ordering, fence};

/// Frames without a servo write, while output is wanted, before the watchdog ramps out.
pub const WATCHDOG_STALE_FRAMES: u32 = 30;
/// Frames of the watchdog's ramp from the last force to zero.
pub const WATCHDOG_RAMP_FRAMES: u32 = 20;
/// Frames of zero force after a transient error (the frame it was seen in and the next).
pub const TRANSIENT_HOLD_FRAMES: u32 = 2;
/// Most errors taken off the HD error stack per drain.
pub const ERROR_DRAIN_MAX: usize = 64;
/// Seqlock read attempts before giving up.
pub const SEQLOCK_TRIES: usize = 10_000;
/// The watchdog re-arms on a write no larger than this \[N\].
pub const REARM_FORCE_N: f64 = 1e-9;

/// The driver's own fatal code for a panic caught in the HD callback (not an HD error code:
/// those are below 0x1000).
pub const CALLBACK_PANICKED: u32 = 0x00C0_FFEE;

/// Watchdog states.
pub const WD_ARMED: u32 = 0;
/// Ramping the force to zero.
pub const WD_RAMPING: u32 = 1;
/// Output off until the servo writes zero again.
pub const WD_TRIPPED: u32 = 2;

fn load3(a: &[AtomicU64; 3]) -> [f64; 3] {
    [
        f64::from_bits(a[0].load(Ordering::Relaxed)),
        f64::from_bits(a[1].load(Ordering::Relaxed)),
        f64::from_bits(a[2].load(Ordering::Relaxed)),
    ]
}

fn store3(a: &[AtomicU64; 3], v: [f64; 3]) {
    for (slot, x) in a.iter().zip(v) {
        slot.store(x.to_bits(), Ordering::Relaxed);
    }
}

/// State of the callback itself (only the HD thread touches it; atomics make it `Sync`).
#[derive(Debug, Default)]
pub struct CallbackLocal {
    /// The command sequence number last seen.
    pub last_cmd_seq: AtomicU64,
    /// Frames since the command last changed.
    pub stale: AtomicU32,
    /// Frames left in the watchdog's ramp.
    pub ramp_left: AtomicU32,
    /// The force the watchdog ramps from \[N\] (HD frame).
    pub ramp_from: [AtomicU64; 3],
    /// The force the motors got in the last frame \[N\] (HD frame).
    pub last_sent: [AtomicU64; 3],
    /// The last command read whole \[N\] (HD frame).
    pub last_cmd: [AtomicU64; 3],
    /// The enable epoch last seen.
    pub epoch_seen: AtomicU64,
    /// Frames of zero force left after a transient error.
    pub hold: AtomicU32,
    /// A fatal error seen after `hdEndFrame`, handled at the next frame.
    pub pending_fatal: AtomicU32,
    /// Between `hdBeginFrame` and `hdEndFrame` (a panic in between must end the frame).
    pub in_frame: AtomicBool,
}

/// State shared between the HD scheduler thread and the servo thread (atomics only).
#[derive(Debug, Default)]
pub struct Shared {
    /// Reading seqlock counter: odd while the callback writes.
    pub seq: AtomicU64,
    /// Column-major 4x4 transform from HD (translation in mm), as f64 bits.
    pub transform: [AtomicU64; 16],
    /// Velocity \[mm/s\] (HD frame), as f64 bits.
    pub velocity: [AtomicU64; 3],
    /// Button bits.
    pub buttons: AtomicU32,
    /// Frames completed.
    pub frames: AtomicU64,
    /// The value of `frames` when the reading in the seqlock was taken (inside the seqlock).
    pub reading_frame: AtomicU64,
    /// Fault injection (tests, `OpenHapticsDevice::inject_callback_panic`): the callback
    /// panics inside the frame numbered this (`frames` at its start; 0 = never).
    pub panic_at_frame: AtomicU64,
    /// Panics caught in the callback.
    pub callback_panics: AtomicU64,
    /// Command seqlock counter (odd while the servo writes; `/ 2` = writes so far).
    pub cmd_seq: AtomicU64,
    /// Force to send \[N\] (HD frame), as f64 bits.
    pub force: [AtomicU64; 3],
    /// The servo wants force output.
    pub want_output: AtomicBool,
    /// Bumped by every `enable_forces(true)`: clears the force latch and the watchdog.
    pub enable_epoch: AtomicU64,
    /// Force output is enabled (as the callback last set it).
    pub output_on: AtomicBool,
    /// A force error latched the output off (its code; 0 = none).
    pub force_latch: AtomicU32,
    /// The most recent error code since the servo's last read (0 = none).
    pub error: AtomicU32,
    /// The callback ended on this fatal error (0 = running or stopped normally).
    pub ended: AtomicU32,
    /// Watchdog state (`WD_*`).
    pub watchdog: AtomicU32,
    /// Watchdog ramps started.
    pub watchdog_trips: AtomicU64,
    /// HD errors taken off the stack by the callback.
    pub errors_seen: AtomicU64,
    /// Whether the device answers `HD_CURRENT_VELOCITY`.
    pub has_velocity: AtomicBool,
    /// Stop requested (close).
    pub stop: AtomicBool,
    /// The callback has ended (final frame sent, output off, `HD_CALLBACK_DONE` returned).
    pub stopped: AtomicBool,
    /// Device handle.
    pub hhd: AtomicU32,
    /// The servo thread to wake each frame (set by its first `wait_frame`).
    pub waiter: OnceLock<std::thread::Thread>,
    /// The callback's own state.
    pub cb: CallbackLocal,
}

impl Shared {
    /// HD thread (single writer): publishes a reading.
    pub fn publish_reading(&self, m: &[f64; 16], v: &[f64; 3], buttons: u32) {
        let s = self.seq.load(Ordering::Relaxed);
        self.seq.store(s.wrapping_add(1), Ordering::Relaxed);
        fence(Ordering::Release);
        for (slot, x) in self.transform.iter().zip(m) {
            slot.store(x.to_bits(), Ordering::Relaxed);
        }
        store3(&self.velocity, *v);
        self.buttons.store(buttons, Ordering::Relaxed);
        self.reading_frame
            .store(self.frames.load(Ordering::Relaxed), Ordering::Relaxed);
        self.seq.store(s.wrapping_add(2), Ordering::Release);
    }

    /// Servo thread: the last reading, whole (`None` if the writer kept it busy).
    pub fn read_reading(&self) -> Option<([f64; 16], [f64; 3], u32)> {
        self.read_reading_framed().map(|(m, v, b, _)| (m, v, b))
    }

    /// Servo thread: the last reading, whole, with the frame it was taken in (`None` if the
    /// writer kept it busy).
    pub fn read_reading_framed(&self) -> Option<([f64; 16], [f64; 3], u32, u64)> {
        for _ in 0..SEQLOCK_TRIES {
            let s1 = self.seq.load(Ordering::Acquire);
            if s1 % 2 == 1 {
                std::hint::spin_loop();
                continue;
            }
            let mut m = [0.0; 16];
            for (x, slot) in m.iter_mut().zip(&self.transform) {
                *x = f64::from_bits(slot.load(Ordering::Relaxed));
            }
            let v = load3(&self.velocity);
            let b = self.buttons.load(Ordering::Relaxed);
            let frame = self.reading_frame.load(Ordering::Relaxed);
            fence(Ordering::Acquire);
            if self.seq.load(Ordering::Relaxed) == s1 {
                return Some((m, v, b, frame));
            }
        }
        None
    }

    /// Servo thread (single writer): the next force \[N\] (HD frame).
    pub fn write_command(&self, f: [f64; 3]) {
        let s = self.cmd_seq.load(Ordering::Relaxed);
        self.cmd_seq.store(s.wrapping_add(1), Ordering::Relaxed);
        fence(Ordering::Release);
        store3(&self.force, f);
        self.cmd_seq.store(s.wrapping_add(2), Ordering::Release);
    }

    /// HD thread: the last command, whole, and its sequence number (`None` if the servo kept
    /// it busy).
    pub fn read_command(&self) -> Option<([f64; 3], u64)> {
        for _ in 0..64 {
            let s1 = self.cmd_seq.load(Ordering::Acquire);
            if s1 % 2 == 1 {
                std::hint::spin_loop();
                continue;
            }
            let f = load3(&self.force);
            fence(Ordering::Acquire);
            if self.cmd_seq.load(Ordering::Relaxed) == s1 {
                return Some((f, s1));
            }
        }
        None
    }

    fn wake(&self) {
        if let Some(t) = self.waiter.get() {
            t.unpark();
        }
    }
}

#[cfg(openhaptics_sdk)]
pub use sdk::{calibration_check_callback, calibration_update_callback, servo_callback};

#[cfg(openhaptics_sdk)]
mod sdk {
    use super::*;
    use crate::device::openhaptics::ffi::{self, ErrorClass};
    use std::panic::{AssertUnwindSafe, catch_unwind};

    const ZERO: [f64; 3] = [0.0; 3];

    /// The worst errors of one drain (0 = none of that class).
    #[derive(Debug, Default, Clone, Copy)]
    struct Drained {
        fatal: u32,
        force: u32,
        transient: u32,
    }

    /// Takes every error off the HD stack (at most [`ERROR_DRAIN_MAX`]).
    fn drain(sh: &Shared) -> Drained {
        let mut d = Drained::default();
        for _ in 0..ERROR_DRAIN_MAX {
            // SAFETY: a plain query of the HD error stack, on the HD thread.
            let e = unsafe { ffi::hdGetError() };
            if e.error_code == ffi::HD_SUCCESS {
                break;
            }
            let _ = sh.errors_seen.fetch_add(1, Ordering::Relaxed);
            sh.error.store(e.error_code, Ordering::Relaxed);
            match ffi::classify(e.error_code) {
                ErrorClass::Fatal => d.fatal = e.error_code,
                ErrorClass::Force => d.force = e.error_code,
                ErrorClass::Transient => d.transient = e.error_code,
            }
        }
        d
    }

    fn output(sh: &Shared, on: bool) {
        if sh.output_on.load(Ordering::Relaxed) == on {
            return;
        }
        // SAFETY: toggles a capability of the current device, on the HD thread.
        unsafe {
            if on {
                ffi::hdEnable(ffi::HD_FORCE_OUTPUT);
            } else {
                ffi::hdDisable(ffi::HD_FORCE_OUTPUT);
            }
        }
        sh.output_on.store(on, Ordering::Relaxed);
    }

    /// The last frame: zero force sent, then output off; the callback ends.
    fn final_frame(sh: &Shared, hhd: ffi::Hhd, in_frame: bool) -> ffi::HdCallbackCode {
        // SAFETY: on the HD thread; `ZERO` holds the 3 doubles HD_CURRENT_FORCE reads.
        unsafe {
            if !in_frame {
                ffi::hdBeginFrame(hhd);
            }
            ffi::hdSetDoublev(ffi::HD_CURRENT_FORCE, ZERO.as_ptr());
            ffi::hdEndFrame(hhd);
            ffi::hdDisable(ffi::HD_FORCE_OUTPUT);
        }
        sh.cb.in_frame.store(false, Ordering::Relaxed);
        sh.output_on.store(false, Ordering::Relaxed);
        store3(&sh.cb.last_sent, ZERO);
        let _ = drain(sh);
        sh.stopped.store(true, Ordering::Release);
        sh.wake();
        ffi::HD_CALLBACK_DONE
    }

    /// After a panic caught in the callback: the open frame (or a new one) ends with zero
    /// force, output off, [`CALLBACK_PANICKED`] latched, the callback ends.
    fn after_panic(sh: &Shared, hhd: ffi::Hhd) -> ffi::HdCallbackCode {
        let _ = sh.callback_panics.fetch_add(1, Ordering::Relaxed);
        let _ =
            sh.ended
                .compare_exchange(0, CALLBACK_PANICKED, Ordering::AcqRel, Ordering::Relaxed);
        let in_frame = sh.cb.in_frame.load(Ordering::Relaxed);
        let done = catch_unwind(AssertUnwindSafe(|| final_frame(sh, hhd, in_frame)));
        done.unwrap_or_else(|_| {
            // a second panic: at least switch the output off, and end
            // SAFETY: toggles a capability of the current device, on the HD thread.
            unsafe { ffi::hdDisable(ffi::HD_FORCE_OUTPUT) };
            sh.output_on.store(false, Ordering::Relaxed);
            sh.stopped.store(true, Ordering::Release);
            sh.wake();
            ffi::HD_CALLBACK_DONE
        })
    }

    /// The HD scheduler callback: one device frame (see the module docs).
    ///
    /// # Safety
    ///
    /// `user` is the pointer produced by `Arc::into_raw` in `open`, kept alive until after
    /// `hdStopScheduler` (and `hdUnschedule` when the callback did not end) in `close`.
    pub unsafe extern "system" fn servo_callback(
        user: *mut core::ffi::c_void,
    ) -> ffi::HdCallbackCode {
        // SAFETY: see the function's contract: `user` points to a live `Shared`.
        let sh = unsafe { &*(user as *const Shared) };
        let hhd = sh.hhd.load(Ordering::Relaxed);
        // the panic boundary: nothing unwinds into the HD scheduler
        match catch_unwind(AssertUnwindSafe(|| frame(sh, hhd))) {
            Ok(code) => code,
            Err(payload) => {
                // dropping the payload may itself panic (a payload with a panicking Drop)
                let _ = catch_unwind(AssertUnwindSafe(move || drop(payload)));
                after_panic(sh, hhd)
            }
        }
    }

    /// One frame of the callback (see the module docs).
    fn frame(sh: &Shared, hhd: ffi::Hhd) -> ffi::HdCallbackCode {
        let cb = &sh.cb;
        let pending = cb.pending_fatal.swap(0, Ordering::Relaxed);
        if pending != 0 {
            sh.ended.store(pending, Ordering::Release);
            return final_frame(sh, hhd, false);
        }
        if sh.stop.load(Ordering::Acquire) {
            return final_frame(sh, hhd, false);
        }
        let mut m = [0.0f64; 16];
        let mut p = [0.0f64; 3];
        let mut v = [0.0f64; 3];
        let mut buttons = 0i32;
        let has_velocity = sh.has_velocity.load(Ordering::Relaxed);
        // SAFETY: on the HD thread; `p` holds the 3 doubles HD_CURRENT_POSITION writes, `m`
        // the 16 of HD_CURRENT_TRANSFORM, `v` the 3 of HD_CURRENT_VELOCITY, `buttons` one int.
        unsafe {
            ffi::hdBeginFrame(hhd);
            cb.in_frame.store(true, Ordering::Relaxed);
            ffi::hdGetDoublev(ffi::HD_CURRENT_POSITION, p.as_mut_ptr());
            ffi::hdGetDoublev(ffi::HD_CURRENT_TRANSFORM, m.as_mut_ptr());
            if has_velocity {
                ffi::hdGetDoublev(ffi::HD_CURRENT_VELOCITY, v.as_mut_ptr());
            }
            ffi::hdGetIntegerv(ffi::HD_CURRENT_BUTTONS, &mut buttons);
        }
        // the position query is authoritative for the translation
        m[12..15].copy_from_slice(&p);
        let at = sh.panic_at_frame.load(Ordering::Relaxed);
        if at != 0 && sh.frames.load(Ordering::Relaxed) >= at {
            sh.panic_at_frame.store(0, Ordering::Relaxed);
            panic!("fault injection: panic in the HD callback");
        }
        let pre = drain(sh);
        if pre.fatal != 0 {
            sh.ended.store(pre.fatal, Ordering::Release);
            sh.publish_reading(&m, &v, buttons as u32);
            let _ = sh.frames.fetch_add(1, Ordering::Release);
            return final_frame(sh, hhd, true);
        }
        let epoch = sh.enable_epoch.load(Ordering::Acquire);
        if epoch != cb.epoch_seen.load(Ordering::Relaxed) {
            // a fresh enable_forces(true): clear the latch and the watchdog
            cb.epoch_seen.store(epoch, Ordering::Relaxed);
            sh.force_latch.store(0, Ordering::Relaxed);
            sh.watchdog.store(WD_ARMED, Ordering::Relaxed);
            cb.stale.store(0, Ordering::Relaxed);
        }
        if pre.force != 0 {
            sh.force_latch.store(pre.force, Ordering::Release);
        }
        if pre.transient != 0 {
            cb.hold.store(TRANSIENT_HOLD_FRAMES, Ordering::Relaxed);
        }
        // the command, and the watchdog on its sequence number
        let (cmd, seq) = match sh.read_command() {
            Some((f, s)) => {
                store3(&cb.last_cmd, f);
                (f, s)
            }
            None => (load3(&cb.last_cmd), cb.last_cmd_seq.load(Ordering::Relaxed)),
        };
        let fresh = seq != cb.last_cmd_seq.load(Ordering::Relaxed);
        let stale = if fresh {
            cb.last_cmd_seq.store(seq, Ordering::Relaxed);
            0
        } else {
            cb.stale.load(Ordering::Relaxed).saturating_add(1)
        };
        cb.stale.store(stale, Ordering::Relaxed);
        let want = sh.want_output.load(Ordering::Acquire);
        let finite = cmd.iter().all(|x| x.is_finite());
        let mut f = if finite { cmd } else { ZERO };
        let mut wd = sh.watchdog.load(Ordering::Relaxed);
        if wd == WD_ARMED && want && stale >= WATCHDOG_STALE_FRAMES {
            wd = WD_RAMPING;
            cb.ramp_left.store(WATCHDOG_RAMP_FRAMES, Ordering::Relaxed);
            let from = load3(&cb.last_sent);
            for (slot, x) in cb.ramp_from.iter().zip(from) {
                slot.store(x.to_bits(), Ordering::Relaxed);
            }
            let _ = sh.watchdog_trips.fetch_add(1, Ordering::Relaxed);
        } else if wd == WD_TRIPPED && fresh && finite {
            let n2 = cmd[0] * cmd[0] + cmd[1] * cmd[1] + cmd[2] * cmd[2];
            if n2 <= REARM_FORCE_N * REARM_FORCE_N {
                wd = WD_ARMED;
            }
        }
        if wd == WD_RAMPING {
            let left = cb.ramp_left.load(Ordering::Relaxed).saturating_sub(1);
            cb.ramp_left.store(left, Ordering::Relaxed);
            let g = f64::from(left) / f64::from(WATCHDOG_RAMP_FRAMES);
            let from = load3(&cb.ramp_from);
            f = [from[0] * g, from[1] * g, from[2] * g];
            if left == 0 {
                wd = WD_TRIPPED;
            }
        }
        sh.watchdog.store(wd, Ordering::Release);
        let latched = sh.force_latch.load(Ordering::Relaxed) != 0;
        let hold = cb.hold.load(Ordering::Relaxed);
        if hold > 0 {
            cb.hold.store(hold - 1, Ordering::Relaxed);
        }
        if !want || latched || hold > 0 || wd == WD_TRIPPED {
            f = ZERO;
        }
        // on: before this frame's force; off: after a frame of zero force (never mid-force)
        let desired = want && !latched && wd != WD_TRIPPED;
        if desired {
            output(sh, true);
        }
        // SAFETY: inside the frame begun above; `f` holds the 3 doubles HD_CURRENT_FORCE reads.
        unsafe {
            ffi::hdSetDoublev(ffi::HD_CURRENT_FORCE, f.as_ptr());
            ffi::hdEndFrame(hhd);
        }
        cb.in_frame.store(false, Ordering::Relaxed);
        if !desired {
            output(sh, false);
        }
        let sent = if sh.output_on.load(Ordering::Relaxed) {
            f
        } else {
            ZERO
        };
        store3(&cb.last_sent, sent);
        let post = drain(sh);
        if post.fatal != 0 {
            cb.pending_fatal.store(post.fatal, Ordering::Relaxed);
        }
        if post.force != 0 {
            sh.force_latch.store(post.force, Ordering::Release);
            output(sh, false);
        }
        if post.transient != 0 {
            cb.hold.store(TRANSIENT_HOLD_FRAMES, Ordering::Relaxed);
        }
        sh.publish_reading(&m, &v, buttons as u32);
        let _ = sh.frames.fetch_add(1, Ordering::Release);
        sh.wake();
        ffi::HD_CALLBACK_CONTINUE
    }

    /// Synchronous callback: `hdCheckCalibration` inside a frame, the answer stored in the
    /// `AtomicU32` behind `user`.
    ///
    /// # Safety
    ///
    /// `user` points to an `AtomicU32` and a device handle (`[AtomicU32; 2]`: answer, hHD)
    /// alive for the (synchronous) call.
    pub unsafe extern "system" fn calibration_check_callback(
        user: *mut core::ffi::c_void,
    ) -> ffi::HdCallbackCode {
        // SAFETY: see the contract.
        let io = unsafe { &*(user as *const [AtomicU32; 2]) };
        let hhd = io[1].load(Ordering::Relaxed);
        // SAFETY: on the HD thread, one frame around the query.
        let status = unsafe {
            ffi::hdBeginFrame(hhd);
            let s = ffi::hdCheckCalibration();
            ffi::hdEndFrame(hhd);
            s
        };
        io[0].store(status, Ordering::Relaxed);
        ffi::HD_CALLBACK_DONE
    }

    /// Synchronous callback: `hdUpdateCalibration(style)` when the device needs an update.
    ///
    /// # Safety
    ///
    /// As [`calibration_check_callback`]; `io[0]` holds the style.
    pub unsafe extern "system" fn calibration_update_callback(
        user: *mut core::ffi::c_void,
    ) -> ffi::HdCallbackCode {
        // SAFETY: see the contract.
        let io = unsafe { &*(user as *const [AtomicU32; 2]) };
        let style = io[0].load(Ordering::Relaxed);
        // SAFETY: on the HD thread; the update is asked only when the device says it needs one.
        unsafe {
            if ffi::hdCheckCalibration() == ffi::HD_CALIBRATION_NEEDS_UPDATE {
                ffi::hdUpdateCalibration(style);
            }
        }
        ffi::HD_CALLBACK_DONE
    }
}
