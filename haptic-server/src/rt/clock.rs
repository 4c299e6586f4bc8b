//! Time, injected (docs/runtime.md §3): the servo loop asks a [`Clock`] for the time and to sleep
//! to an absolute deadline, so tests run deterministically on a [`MockClock`].
//!
//! ```text
//! MonotonicClock   now = clock_gettime(CLOCK_MONOTONIC)    sleep = clock_nanosleep(TIMER_ABSTIME)
//! MockClock        now = a counter                          sleep = jump to the deadline (+ scripted lateness)
//! ```
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use super::sys;

/// A time source with absolute-deadline sleep. All times are `CLOCK_MONOTONIC`-like \[ns\].
pub trait Clock: Send {
    /// The current time \[ns\].
    fn now_ns(&self) -> u64;
    /// Sleeps until `deadline_ns` (returns at once if it has passed).
    fn sleep_until(&mut self, deadline_ns: u64);
}

/// The real clock: `CLOCK_MONOTONIC` and `clock_nanosleep(TIMER_ABSTIME)`.
#[derive(Debug, Clone, Copy, Default)]
pub struct MonotonicClock;

impl Clock for MonotonicClock {
    fn now_ns(&self) -> u64 {
        sys::monotonic_now_ns()
    }
    fn sleep_until(&mut self, deadline_ns: u64) {
        sys::sleep_until_ns(deadline_ns);
    }
}

/// A deterministic clock for tests: sleeping jumps to the deadline plus the next value of a
/// scripted lateness pattern (cycled), and the time can be shared with the test via
/// [`MockClock::handle`].
#[derive(Debug, Clone)]
pub struct MockClock {
    now: Arc<AtomicU64>,
    lateness_ns: Vec<u64>,
    next: usize,
}

impl MockClock {
    /// A clock at `start_ns` that wakes exactly on its deadlines.
    pub fn new(start_ns: u64) -> Self {
        Self::with_lateness(start_ns, Vec::new()) // rt-ok: constructor, before start
    }

    /// A clock that wakes `lateness_ns[k % len]` after its k-th deadline.
    pub fn with_lateness(start_ns: u64, lateness_ns: Vec<u64>) -> Self {
        Self {
            now: Arc::new(AtomicU64::new(start_ns)),
            lateness_ns,
            next: 0,
        }
    }

    /// A shared handle to the current time.
    pub fn handle(&self) -> Arc<AtomicU64> {
        Arc::clone(&self.now)
    }

    /// Moves the time forward by `dt_ns`.
    pub fn advance(&self, dt_ns: u64) {
        let _ = self.now.fetch_add(dt_ns, Ordering::Relaxed);
    }
}

impl Clock for MockClock {
    fn now_ns(&self) -> u64 {
        self.now.load(Ordering::Relaxed)
    }
    fn sleep_until(&mut self, deadline_ns: u64) {
        let late = if self.lateness_ns.is_empty() {
            0
        } else {
            let l = self.lateness_ns[self.next % self.lateness_ns.len()];
            self.next += 1;
            l
        };
        let now = self.now.load(Ordering::Relaxed);
        self.now
            .store(now.max(deadline_ns) + late, Ordering::Relaxed);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mock_clock_jumps_to_deadline_plus_lateness() {
        let mut c = MockClock::with_lateness(100, vec![5, 0]);
        c.sleep_until(1000);
        assert_eq!(c.now_ns(), 1005);
        c.sleep_until(2000);
        assert_eq!(c.now_ns(), 2000);
        c.sleep_until(10); // past deadline: no jump back
        assert_eq!(c.now_ns(), 2005);
    }

    #[test]
    fn monotonic_clock_sleeps_at_least_to_the_deadline() {
        let mut c = MonotonicClock;
        let t0 = c.now_ns();
        let deadline = t0 + 2_000_000;
        c.sleep_until(deadline);
        assert!(c.now_ns() >= deadline);
    }
}
