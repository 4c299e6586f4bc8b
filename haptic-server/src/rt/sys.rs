//! The few POSIX calls the servo loop needs, as safe wrappers over `libc`.
//!
//! `libc` exposes only `unsafe` functions, so this module (besides the vendor FFI in
//! `device/openhaptics.rs`) is the one place with `unsafe` in the server: each block calls a
//! plain syscall with arguments that live on the stack for the duration of the call.
#![allow(unsafe_code)]
#![warn(clippy::undocumented_unsafe_blocks)]

/// `CLOCK_MONOTONIC` now in nanoseconds (the time base of every wire timestamp): the
/// workspace's one clock, `wire_bridge::clock::monotonic_ns`.
pub use wire_bridge::clock::monotonic_ns as monotonic_now_ns;

/// Sleeps until the absolute `CLOCK_MONOTONIC` time `deadline_ns`
/// (`clock_nanosleep(TIMER_ABSTIME)`), resuming after signals.
pub fn sleep_until_ns(deadline_ns: u64) {
    let ts = libc::timespec {
        tv_sec: (deadline_ns / 1_000_000_000) as libc::time_t,
        tv_nsec: (deadline_ns % 1_000_000_000) as libc::c_long,
    };
    loop {
        // SAFETY: `ts` is a valid timespec; the remainder pointer may be null with
        // TIMER_ABSTIME.
        let rc = unsafe {
            libc::clock_nanosleep(
                libc::CLOCK_MONOTONIC,
                libc::TIMER_ABSTIME,
                &ts,
                core::ptr::null_mut(),
            )
        };
        if rc != libc::EINTR {
            return;
        }
    }
}

/// The calling thread's errno after a failed call.
fn errno() -> i32 {
    std::io::Error::last_os_error().raw_os_error().unwrap_or(0)
}

/// `sched_setscheduler(0, SCHED_FIFO, priority)` for the calling thread. Returns the errno on
/// failure (EPERM without CAP_SYS_NICE / rtprio limit).
pub fn set_fifo(priority: i32) -> Result<(), i32> {
    let p = libc::sched_param {
        sched_priority: priority,
    };
    // SAFETY: `p` is a valid sched_param; pid 0 = the calling thread.
    let rc = unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &p) };
    if rc == 0 { Ok(()) } else { Err(errno()) }
}

/// `mlockall(MCL_CURRENT | MCL_FUTURE)`. Returns the errno on failure.
pub fn lock_memory() -> Result<(), i32> {
    // SAFETY: no pointers; flags are valid constants.
    let rc = unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) };
    if rc == 0 { Ok(()) } else { Err(errno()) }
}

/// `munlockall()` (after the loop stops).
pub fn unlock_memory() {
    // SAFETY: no arguments.
    let _ = unsafe { libc::munlockall() };
}

/// Pins the calling thread to `cpu` (`sched_setaffinity`). Returns the errno on failure
/// (EINVAL for a CPU that does not exist).
pub fn pin_to_cpu(cpu: usize) -> Result<(), i32> {
    if cpu >= libc::CPU_SETSIZE as usize {
        return Err(libc::EINVAL);
    }
    // SAFETY: an all-zero cpu_set_t is a valid empty set.
    let mut set: libc::cpu_set_t = unsafe { core::mem::zeroed() };
    // SAFETY: `cpu` < CPU_SETSIZE (checked above), `set` is a valid cpu_set_t.
    unsafe { libc::CPU_SET(cpu, &mut set) };
    // SAFETY: `set` is valid for reads of size_of::<cpu_set_t>() bytes; pid 0 = this thread.
    let rc = unsafe { libc::sched_setaffinity(0, core::mem::size_of::<libc::cpu_set_t>(), &set) };
    if rc == 0 { Ok(()) } else { Err(errno()) }
}

/// `prctl(PR_SET_TIMERSLACK, ns)`: lets a CFS (non-FIFO) thread wake closer to its deadline.
pub fn set_timer_slack_ns(ns: u64) {
    // SAFETY: PR_SET_TIMERSLACK takes one integer argument.
    let _ = unsafe { libc::prctl(libc::PR_SET_TIMERSLACK, ns as libc::c_ulong, 0, 0, 0) };
}

/// A readable name for an errno value.
pub fn errno_name(e: i32) -> &'static str {
    match e {
        libc::EPERM => {
            "EPERM (not permitted: needs root, CAP_SYS_NICE/CAP_IPC_LOCK or an rtprio/memlock limit)"
        }
        libc::EINVAL => "EINVAL (invalid argument, e.g. a CPU that does not exist)",
        libc::ENOMEM => "ENOMEM (memlock limit too low)",
        libc::EAGAIN => "EAGAIN (resource temporarily unavailable)",
        _ => "an unexpected error",
    }
}

/// `kill(pid, sig)`: sends `sig` to the process `pid` (`haptic-server launch` forwards
/// SIGINT/SIGTERM to its children). Returns the errno on failure (ESRCH: no such process).
pub fn send_signal(pid: u32, sig: i32) -> Result<(), i32> {
    let Ok(pid) = libc::pid_t::try_from(pid) else {
        return Err(libc::EINVAL);
    };
    if pid <= 0 {
        return Err(libc::EINVAL);
    }
    // SAFETY: no pointers; a positive pid names one process, `sig` is passed through.
    let rc = unsafe { libc::kill(pid, sig) };
    if rc == 0 { Ok(()) } else { Err(errno()) }
}
