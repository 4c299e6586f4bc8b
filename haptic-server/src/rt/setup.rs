//! Real-time setup of the servo thread, asked for with `--rt` and checked: SCHED_FIFO,
//! mlockall and CPU affinity. Each refusal is recorded (never fatal) so the non-RT thread can
//! report it once in plain words; the loop carries on without it.
use super::sys;

/// What to ask for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RtRequest {
    /// SCHED_FIFO priority (1..=99), or `None` to stay under CFS.
    pub fifo_priority: Option<i32>,
    /// Lock all current and future pages (`mlockall`).
    pub lock_memory: bool,
    /// Pin the servo thread to this CPU.
    pub cpu: Option<usize>,
}

impl RtRequest {
    /// No real-time setup (the default without `--rt`).
    pub const NONE: RtRequest = RtRequest {
        fifo_priority: None,
        lock_memory: false,
        cpu: None,
    };

    /// What `--rt` asks for: FIFO 80, mlockall, the last CPU.
    pub fn full() -> Self {
        let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
        Self {
            fifo_priority: Some(80),
            lock_memory: true,
            cpu: Some(cpus.saturating_sub(1)),
        }
    }
}

/// What was granted; `*_errno` holds the refusal's errno.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RtGranted {
    /// SCHED_FIFO granted.
    pub fifo: bool,
    /// mlockall granted.
    pub locked: bool,
    /// Affinity granted.
    pub pinned: bool,
    /// errno of a refused SCHED_FIFO.
    pub fifo_errno: Option<i32>,
    /// errno of a refused mlockall.
    pub lock_errno: Option<i32>,
    /// errno of a refused affinity.
    pub pin_errno: Option<i32>,
}

impl RtGranted {
    /// Bits for the telemetry frame: bit 0 FIFO, bit 1 mlockall, bit 2 affinity.
    pub fn bits(&self) -> u32 {
        u32::from(self.fifo) | (u32::from(self.locked) << 1) | (u32::from(self.pinned) << 2)
    }

    /// One plain sentence per refusal (empty when everything asked for was granted).
    pub fn refusals(&self, asked: &RtRequest) -> Vec<String> {
        let mut v = Vec::new();
        if let (Some(p), Some(e)) = (asked.fifo_priority, self.fifo_errno) {
            v.push(format!(
                "SCHED_FIFO priority {p} was refused: {}; the servo loop runs under the normal scheduler (expect more jitter)",
                sys::errno_name(e)
            ));
        }
        if let (true, Some(e)) = (asked.lock_memory, self.lock_errno) {
            v.push(format!(
                "mlockall was refused: {}; pages may be swapped out under memory pressure",
                sys::errno_name(e)
            ));
        }
        if let (Some(c), Some(e)) = (asked.cpu, self.pin_errno) {
            v.push(format!(
                "pinning the servo thread to CPU {c} was refused: {}; it may migrate between CPUs",
                sys::errno_name(e)
            ));
        }
        v
    }
}

/// Applies `req` to the calling thread (call it on the servo thread before the loop).
pub fn apply(req: &RtRequest) -> RtGranted {
    let mut g = RtGranted::default();
    if let Some(cpu) = req.cpu {
        match sys::pin_to_cpu(cpu) {
            Ok(()) => g.pinned = true,
            Err(e) => g.pin_errno = Some(e),
        }
    }
    if req.lock_memory {
        match sys::lock_memory() {
            Ok(()) => g.locked = true,
            Err(e) => g.lock_errno = Some(e),
        }
    }
    if let Some(p) = req.fifo_priority {
        match sys::set_fifo(p.clamp(1, 99)) {
            Ok(()) => g.fifo = true,
            Err(e) => g.fifo_errno = Some(e),
        }
    } else {
        // Under CFS a 50 us default timer slack doubles the median lateness; 1 ns is the
        // smallest allowed (docs/runtime.md §2.1).
        sys::set_timer_slack_ns(1);
    }
    g
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refusals_are_worded_once_per_refused_item() {
        let g = RtGranted {
            fifo: false,
            locked: true,
            pinned: false,
            fifo_errno: Some(libc::EPERM),
            lock_errno: None,
            pin_errno: Some(libc::EINVAL),
        };
        let r = g.refusals(&RtRequest::full());
        assert_eq!(r.len(), 2);
        assert!(r[0].contains("SCHED_FIFO") && r[0].contains("EPERM"));
        assert!(r[1].contains("CPU") && r[1].contains("EINVAL"));
        assert_eq!(g.bits(), 0b010);
    }

    #[test]
    fn pinning_to_a_missing_cpu_is_refused_not_fatal() {
        // run on a helper thread so the test thread's affinity is untouched
        let g = std::thread::spawn(|| {
            apply(&RtRequest {
                fifo_priority: None,
                lock_memory: false,
                cpu: Some(100_000),
            })
        })
        .join()
        .unwrap();
        assert!(!g.pinned);
        assert_eq!(g.pin_errno, Some(libc::EINVAL));
    }
}
