//! Loop statistics the servo thread writes with relaxed atomics and a non-RT thread reads:
//! fixed-bucket histograms of lateness and period (bucket edges from
//! [`shm_protocol::histogram_bucket_upper_ns`]), tick/overrun/fault counters and the largest
//! force written. No locks, no allocation after construction.
use std::sync::atomic::{AtomicU32, AtomicU64, Ordering};

use shm_protocol::{HISTOGRAM_BUCKETS, histogram_bucket_upper_ns};

const EDGES: [u64; HISTOGRAM_BUCKETS] = {
    let mut e = [0u64; HISTOGRAM_BUCKETS];
    let mut i = 0;
    while i < HISTOGRAM_BUCKETS {
        e[i] = histogram_bucket_upper_ns(i);
        i += 1;
    }
    e
};

/// The bucket a value \[ns\] falls into (values above the last edge go into the last bucket).
pub fn bucket_of(v_ns: u64) -> usize {
    EDGES
        .partition_point(|&e| e < v_ns)
        .min(HISTOGRAM_BUCKETS - 1)
}

/// A fixed-bucket histogram of nanosecond values, written with relaxed atomics.
#[derive(Debug)]
pub struct AtomicHistogram {
    buckets: [AtomicU64; HISTOGRAM_BUCKETS],
    max: AtomicU64,
    count: AtomicU64,
}

impl Default for AtomicHistogram {
    fn default() -> Self {
        Self {
            buckets: [const { AtomicU64::new(0) }; HISTOGRAM_BUCKETS],
            max: AtomicU64::new(0),
            count: AtomicU64::new(0),
        }
    }
}

impl AtomicHistogram {
    /// Records one value \[ns\]. Wait-free.
    pub fn record(&self, v_ns: u64) {
        let _ = self.buckets[bucket_of(v_ns)].fetch_add(1, Ordering::Relaxed);
        let _ = self.max.fetch_max(v_ns, Ordering::Relaxed);
        let _ = self.count.fetch_add(1, Ordering::Relaxed);
    }

    /// Copies the bucket counts.
    pub fn snapshot(&self) -> HistogramSnapshot {
        let mut buckets = [0u64; HISTOGRAM_BUCKETS];
        for (b, a) in buckets.iter_mut().zip(&self.buckets) {
            *b = a.load(Ordering::Relaxed);
        }
        HistogramSnapshot {
            buckets,
            max: self.max.load(Ordering::Relaxed),
        }
    }
}

/// A copy of a histogram's counts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HistogramSnapshot {
    /// Counts per bucket.
    pub buckets: [u64; HISTOGRAM_BUCKETS],
    /// Exact largest value recorded \[ns\].
    pub max: u64,
}

impl HistogramSnapshot {
    /// Number of values.
    pub fn count(&self) -> u64 {
        self.buckets.iter().sum()
    }

    /// The `q`-quantile (0..=1) as the upper edge of its bucket \[ns\] (12.5 % resolution),
    /// capped by the exact maximum; 0 when empty.
    ///
    /// # Example
    ///
    /// ```
    /// use haptic_server::rt::stats::AtomicHistogram;
    /// let h = AtomicHistogram::default();
    /// for v in [1_000u64, 50_000, 50_000, 50_000] { h.record(v); }
    /// let s = h.snapshot();
    /// assert_eq!(s.quantile(0.5), 50_000); // bucket (45 us, 50 us]
    /// assert_eq!(s.quantile(0.0), 1_125); // bucket 0's upper edge
    /// assert_eq!(s.quantile(1.0), 50_000); // capped by the exact maximum
    /// ```
    pub fn quantile(&self, q: f64) -> u64 {
        let n = self.count();
        if n == 0 {
            return 0;
        }
        let rank = ((q.clamp(0.0, 1.0) * n as f64).ceil() as u64).max(1);
        let mut acc = 0;
        for (i, &c) in self.buckets.iter().enumerate() {
            acc += c;
            if acc >= rank {
                return histogram_bucket_upper_ns(i).min(self.max);
            }
        }
        self.max
    }

    /// p50, p99, p99.9 and max \[ns\].
    pub fn summary(&self) -> [u64; 4] {
        [
            self.quantile(0.5),
            self.quantile(0.99),
            self.quantile(0.999),
            self.max,
        ]
    }
}

/// Everything the servo thread counts, shared with the supervisor through an `Arc`.
#[derive(Debug, Default)]
pub struct ServoStats {
    /// Wake-up minus deadline \[ns\].
    pub lateness: AtomicHistogram,
    /// Tick start minus previous tick start \[ns\].
    pub period: AtomicHistogram,
    /// Ticks run.
    pub ticks: AtomicU64,
    /// Ticks that started more than one period after their deadline.
    pub overruns: AtomicU64,
    /// Ticks with any fault bit.
    pub fault_ticks: AtomicU64,
    /// OR of all fault bits seen.
    pub fault_bits: AtomicU32,
    /// Largest force magnitude written, as `f64::to_bits` (non-negative floats order like
    /// their bits).
    pub max_force_bits: AtomicU64,
    /// Time of the first tick \[ns\].
    pub first_tick_ns: AtomicU64,
    /// Time of the newest tick \[ns\].
    pub last_tick_ns: AtomicU64,
    /// Publishes that failed (loan or send error); the tick carries on.
    pub publish_failures: AtomicU64,
    /// Ticks that came more than `rt::STALL_PERIODS` periods after the previous one.
    pub stalls: AtomicU64,
    /// Stalls the supervisor's watchdog noticed while the servo thread was silent.
    pub watchdog_stalls: AtomicU64,
    /// Largest change of the written force between two ticks \[N\], as `f64::to_bits`.
    pub max_force_step_bits: AtomicU64,
    /// The newest tick's fault bits.
    pub last_faults: AtomicU32,
    /// Whether a fault is latched (the force ramping out or held at zero) after the newest tick.
    pub latched: std::sync::atomic::AtomicBool,
    /// Region builds run on the servo thread (written when its loop ends; 0 when the builder
    /// thread runs them).
    pub servo_builds: AtomicU64,
}

impl ServoStats {
    /// Records the force magnitude written this tick \[N\].
    pub fn record_force(&self, n: f64) {
        if n.is_finite() && n >= 0.0 {
            let _ = self
                .max_force_bits
                .fetch_max(n.to_bits(), Ordering::Relaxed);
        }
    }

    /// Records the change of the written force since the previous tick \[N\].
    pub fn record_force_step(&self, n: f64) {
        if n.is_finite() && n >= 0.0 {
            let _ = self
                .max_force_step_bits
                .fetch_max(n.to_bits(), Ordering::Relaxed);
        }
    }

    /// Largest change of the written force between two ticks \[N\] (the slew limit bounds it by
    /// `slew * period`).
    pub fn max_force_step(&self) -> f64 {
        f64::from_bits(self.max_force_step_bits.load(Ordering::Relaxed))
    }

    /// Largest force magnitude written \[N\].
    pub fn max_force(&self) -> f64 {
        f64::from_bits(self.max_force_bits.load(Ordering::Relaxed))
    }

    /// Time from the first to the newest tick \[s\].
    pub fn achieved_duration_s(&self) -> f64 {
        let t0 = self.first_tick_ns.load(Ordering::Relaxed);
        let t1 = self.last_tick_ns.load(Ordering::Relaxed);
        t1.saturating_sub(t0) as f64 * 1e-9
    }

    /// Achieved rate over the run \[Hz\] (0 before two ticks).
    pub fn achieved_rate_hz(&self) -> f64 {
        let n = self.ticks.load(Ordering::Relaxed);
        let t0 = self.first_tick_ns.load(Ordering::Relaxed);
        let t1 = self.last_tick_ns.load(Ordering::Relaxed);
        if n < 2 || t1 <= t0 {
            return 0.0;
        }
        (n - 1) as f64 / ((t1 - t0) as f64 * 1e-9)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bucket_of_matches_edges() {
        assert_eq!(bucket_of(0), 0);
        assert_eq!(bucket_of(1125), 0);
        assert_eq!(bucket_of(1126), 1);
        assert_eq!(bucket_of(2000), 7);
        assert_eq!(bucket_of(u64::MAX), HISTOGRAM_BUCKETS - 1);
    }

    #[test]
    fn quantiles_of_a_known_distribution() {
        let h = AtomicHistogram::default();
        // 990 values at 10 us, 9 at 1 ms, 1 at 5 ms
        for _ in 0..990 {
            h.record(10_000);
        }
        for _ in 0..9 {
            h.record(1_000_000);
        }
        h.record(5_000_000);
        let s = h.snapshot();
        assert_eq!(s.count(), 1000);
        // 10 us sits exactly on an edge ((9+1) << 3 * 125 = 10 us)
        assert_eq!(s.quantile(0.5), 10_000);
        assert_eq!(s.quantile(0.99), 10_000);
        // 1 ms lies in the bucket ((15 << 9) * 125, (16 << 9) * 125] = (0.96 ms, 1.024 ms]
        assert_eq!(s.quantile(0.999), 1_024_000);
        assert_eq!(s.quantile(1.0), 5_000_000);
        assert_eq!(s.summary()[3], 5_000_000);
    }

    #[test]
    fn max_force_is_tracked() {
        let s = ServoStats::default();
        s.record_force(1.5);
        s.record_force(0.5);
        s.record_force(f64::NAN);
        assert_eq!(s.max_force(), 1.5);
    }
}
