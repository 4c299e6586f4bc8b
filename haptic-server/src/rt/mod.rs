//! The real-time half: clock, statistics, real-time setup, the tick and the loop around it.
//!
//! ```text
//! self-clocked loop (default):
//!   deadline_0 = now + T
//!   loop { sleep_until(deadline_k)   clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME)
//!          tick(deadline_k)          lateness_k = wake - deadline_k  -> histogram
//!          if wake - deadline_k > T:  overrun += 1
//!          deadline_{k+1} = deadline_k + T, or wake + T after a stall of more than
//!                           MAX_CATCH_UP periods (the missed ticks are not replayed) }
//! device-clocked loop: wait_frame() replaces the sleep; the frame time is the deadline.
//! stopping: the limiter ramps the force to zero (at most STOP_TICKS ticks), then the loop ends.
//! a panic (run_guarded): caught at the loop boundary; the limiter alone ramps the force out,
//!   one write per period, then the thread releases the device and reports the panic.
//! ```
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::atomic::{AtomicBool, Ordering};

pub mod builds;
pub mod clock;
pub mod setup;
pub mod stats;
pub mod sys;
pub mod tick;

pub use clock::{Clock, MockClock, MonotonicClock};
pub use setup::{RtGranted, RtRequest};
pub use stats::ServoStats;
pub use tick::{Servo, ServoBuildError, ServoConfig, ServoStartError, TickReport};

use crate::device::{Clocking, HapticDevice};
use crate::ipc::TickSink;
use deform_core::physics::Physics;

/// After a stall longer than this many periods, the loop realigns instead of catching up.
pub const MAX_CATCH_UP: u64 = 50;
/// Most ticks spent ramping the force out on stop.
pub const STOP_TICKS: u64 = 10_000;
/// A gap of more than this many periods between two ticks is a stall (reported on the tick
/// after it, and by the supervisor's watchdog while it lasts).
pub const STALL_PERIODS: u64 = MAX_CATCH_UP;

/// How the loop is told to stop: an atomic flag and an optional tick budget.
#[derive(Debug, Default)]
pub struct LoopControl {
    stop: AtomicBool,
    max_ticks: u64,
}

impl LoopControl {
    /// Run until [`LoopControl::request_stop`] (`max_ticks` = 0) or for `max_ticks` ticks.
    pub fn new(max_ticks: u64) -> Self {
        Self {
            stop: AtomicBool::new(false),
            max_ticks,
        }
    }

    /// Asks the loop to ramp down and end (any thread, async-signal-safe).
    pub fn request_stop(&self) {
        self.stop.store(true, Ordering::Relaxed);
    }

    /// Whether a stop was requested.
    pub fn stop_requested(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }
}

/// How the loop ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LoopEnd {
    /// Ticks run, including the ramp-down.
    pub ticks: u64,
    /// Whether the force reached zero before the loop ended.
    pub ramped_to_zero: bool,
}

/// Runs the servo until `control` says stop, then ramps the force to zero. Allocation-free,
/// lock-free and log-free: this is the body of the RT thread.
pub fn run_loop<D, F, K, C>(
    servo: &mut Servo<D, F, K>,
    clock: &mut C,
    control: &LoopControl,
) -> LoopEnd
where
    D: HapticDevice,
    F: Physics,
    K: TickSink,
    C: Clock,
{
    let period = servo.period_ns();
    let device_clocked = matches!(servo.clocking(), Clocking::DeviceClocked { .. });
    let mut deadline = clock.now_ns() + period;
    let mut ticks = 0u64;
    let mut stop_ticks = 0u64;
    loop {
        let stopping =
            control.stop_requested() || (control.max_ticks > 0 && ticks >= control.max_ticks);
        if stopping {
            if stop_ticks == 0 {
                servo.begin_stop();
            }
            if servo.is_quiet() {
                return LoopEnd {
                    ticks,
                    ramped_to_zero: true,
                };
            }
            if stop_ticks >= STOP_TICKS {
                return LoopEnd {
                    ticks,
                    ramped_to_zero: false,
                };
            }
            stop_ticks += 1;
        }
        if device_clocked {
            match servo.wait_frame(MAX_CATCH_UP * period) {
                Ok(t) => deadline = t,
                Err(f) => {
                    // a stopped scheduler: the tick runs on the loop's clock and latches
                    servo.note_fault(f.bit());
                    deadline = clock.now_ns();
                }
            }
        } else {
            clock.sleep_until(deadline);
        }
        let _ = servo.tick(clock, deadline, stopping);
        ticks += 1;
        if device_clocked {
            continue;
        }
        let now = clock.now_ns();
        let stats = servo.stats();
        let woke_late = stats
            .last_tick_ns
            .load(Ordering::Relaxed)
            .saturating_sub(deadline);
        if woke_late > period {
            let _ = stats.overruns.fetch_add(1, Ordering::Relaxed);
        }
        deadline += period;
        if now > deadline + MAX_CATCH_UP * period {
            deadline = now + period;
        }
    }
}

/// What a panic on the servo thread left.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PanicEnd {
    /// Ticks run before the panic.
    pub ticks: u64,
    /// Writes of the ramp-out after it.
    pub ramp_writes: u64,
    /// Whether the force reached zero.
    pub ramped_to_zero: bool,
}

/// How [`run_guarded`] ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GuardedEnd {
    /// The loop ended as asked.
    Ended(LoopEnd),
    /// Something on the servo thread panicked; the force was then ramped out.
    Panicked(PanicEnd),
}

/// [`run_loop`] with the panic boundary of the servo thread: a panic anywhere in the tick
/// (driver, physics, sink) is caught here, the fault bit `panicked` is set in the statistics,
/// and [`Servo::ramp_out_after_panic`] ramps the force to zero through the limiter (itself
/// guarded: a second panic gives up the ramp). The caller then releases the device
/// ([`Servo::stop`]). The default panic hook has already printed the panic.
pub fn run_guarded<D, F, K, C>(
    servo: &mut Servo<D, F, K>,
    clock: &mut C,
    control: &LoopControl,
) -> GuardedEnd
where
    D: HapticDevice,
    F: Physics,
    K: TickSink,
    C: Clock,
{
    match catch_unwind(AssertUnwindSafe(|| run_loop(servo, clock, control))) {
        Ok(end) => GuardedEnd::Ended(end),
        Err(payload) => {
            drop(payload);
            let stats = std::sync::Arc::clone(servo.stats());
            let _ = stats
                .fault_bits
                .fetch_or(wire_bridge::faults::SERVO_PANICKED, Ordering::Relaxed);
            let (ramp_writes, ramped_to_zero) =
                catch_unwind(AssertUnwindSafe(|| servo.ramp_out_after_panic(clock)))
                    .unwrap_or((0, false));
            GuardedEnd::Panicked(PanicEnd {
                ticks: stats.ticks.load(Ordering::Relaxed),
                ramp_writes,
                ramped_to_zero,
            })
        }
    }
}
