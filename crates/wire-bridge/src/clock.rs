//! `CLOCK_MONOTONIC` in nanoseconds, the time base of every header on the wire.
use iceoryx2_bb_posix::clock::{ClockType, Time};

/// `CLOCK_MONOTONIC` now \[ns\]; 0 if the clock cannot be read (never on Linux).
///
/// # Example
///
/// ```
/// let a = wire_bridge::clock::monotonic_ns();
/// let b = wire_bridge::clock::monotonic_ns();
/// assert!(a > 0 && b >= a);
/// ```
pub fn monotonic_ns() -> u64 {
    match Time::now_with_clock(ClockType::Monotonic) {
        Ok(t) => t
            .seconds()
            .saturating_mul(1_000_000_000)
            .saturating_add(u64::from(t.nanoseconds())),
        Err(_) => 0,
    }
}
