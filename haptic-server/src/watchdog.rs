//! The supervisor's watchdog: notices a servo thread that has not ticked for too long.
//!
//! ```text
//! every supervisor poll (telemetry period, 100 ms):
//!   silent = now - last_tick            (the servo's last tick time, a relaxed atomic)
//!   silent > limit (STALL_PERIODS periods) and not yet reported -> Stalled { silent }  (once)
//!   a new tick after a report                                   -> Resumed { after }
//! ```
//!
//! The watchdog only reports (log, `stalled` on telemetry, a counter): the supervisor owns no
//! device. The first tick after the stall is bounded by the limiter (`slew * period`, never
//! the stall's wall-clock gap) and flagged `stalled` by the servo itself. Non-real-time.

/// What a check found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WatchdogEvent {
    /// The servo thread has not ticked for `silent_ns` (reported once per stall).
    Stalled {
        /// Time since its last tick \[ns\].
        silent_ns: u64,
    },
    /// It ticks again, `after_ns` after the tick before the stall.
    Resumed {
        /// Gap between the last tick before the stall and the first seen after it \[ns\].
        after_ns: u64,
    },
}

/// The watchdog's state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Watchdog {
    limit_ns: u64,
    stalled_at_tick_ns: Option<u64>,
    reports: u64,
}

impl Watchdog {
    /// A watchdog that reports a silence of more than `limit_ns`.
    pub fn new(limit_ns: u64) -> Self {
        Self {
            limit_ns,
            stalled_at_tick_ns: None,
            reports: 0,
        }
    }

    /// Stalls reported so far.
    pub fn reports(&self) -> u64 {
        self.reports
    }

    /// Checks at `now_ns` given the servo's last tick time and tick count (no report before
    /// the first tick).
    ///
    /// ```
    /// use haptic_server::watchdog::{Watchdog, WatchdogEvent};
    /// let mut w = Watchdog::new(50_000_000); // 50 periods at 1 kHz
    /// assert_eq!(w.check(1_010_000_000, 1_000_000_000, 10), None);
    /// assert_eq!(
    ///     w.check(1_300_000_000, 1_000_000_000, 10),
    ///     Some(WatchdogEvent::Stalled { silent_ns: 300_000_000 })
    /// );
    /// assert_eq!(w.check(1_400_000_000, 1_000_000_000, 10), None); // once per stall
    /// assert_eq!(
    ///     w.check(1_401_000_000, 1_400_500_000, 11),
    ///     Some(WatchdogEvent::Resumed { after_ns: 400_500_000 })
    /// );
    /// assert_eq!(w.reports(), 1);
    /// ```
    pub fn check(&mut self, now_ns: u64, last_tick_ns: u64, ticks: u64) -> Option<WatchdogEvent> {
        if ticks == 0 {
            return None;
        }
        match self.stalled_at_tick_ns {
            None => {
                let silent_ns = now_ns.saturating_sub(last_tick_ns);
                if silent_ns > self.limit_ns {
                    self.stalled_at_tick_ns = Some(last_tick_ns);
                    self.reports += 1;
                    Some(WatchdogEvent::Stalled { silent_ns })
                } else {
                    None
                }
            }
            Some(t) if last_tick_ns != t => {
                self.stalled_at_tick_ns = None;
                Some(WatchdogEvent::Resumed {
                    after_ns: last_tick_ns.saturating_sub(t),
                })
            }
            Some(_) => None,
        }
    }
}
