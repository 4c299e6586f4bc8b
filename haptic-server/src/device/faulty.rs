//! `FaultInjecting<D>`: wraps any driver and injects faults on a schedule of tick windows
//! (issue 12; ARCHITECTURE.md "Reliability campaign").
//!
//! ```text
//! schedule   KIND@START..END (ticks START <= k < END, k = the k-th read, from 0) or KIND@START
//!            (one tick); repeatable: `haptic-server run --inject-fault nan@500..700`
//! read k     nan            the inner reading with x = NaN           (a driver returning NaN)
//!            inf            the inner reading with z = +infinity
//!            frozen         the inner device is not read: the state keeps the last reading,
//!                           its timestamp included (a stopped device thread)
//!            jump           the inner reading + JUMP_M along x        (an encoder glitch)
//!            read-error     Err(DeviceFault::Io), state untouched
//!            deadline-miss  the read takes DEADLINE_MISS_PERIODS periods (spin or mock time)
//!            stall          the read blocks STALL_NS once per tick of the window
//!                           (kill -STOP / -CONT, a debugger, a preempted VM)
//!            panic          the read panics (a bug in a driver or the tick)
//!            hang           the first read of the window spins (a busy loop, no sleep) until
//!                           `hang_release()` is set or HANG_NS of CLOCK_MONOTONIC have passed:
//!                           a servo thread stuck in a loop; the device's amplifier lease
//!                           (`device::amplifier`) ramps the force out meanwhile
//! wait k     scheduler-stop wait_frame (device-clocked drivers) times out: it takes
//!                           `timeout_ns` and fails with DeviceFault::SchedulerStopped
//! write k    write-error    Err(DeviceFault::Io), the inner device not written (it keeps
//!                           the last force it got, as a real amplifier does)
//! ```
//!
//! `panic-publisher@N` and `panic-supervisor@N` are not device faults: the supervisor reads them
//! from the same schedule (the publisher panics after N frames, the supervisor once the servo
//! has ticked N times). Everything here is allocation-free after construction; the wrapper
//! runs on the servo thread and passes every other call through.
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use super::{
    DeviceCalibrateError, DeviceFault, DeviceInfo, DeviceOpenError, DeviceState, ForceCommand,
    HapticDevice,
};
use crate::math::Vec3;

/// Size of an injected `jump` \[m\] (along the device x axis).
pub const JUMP_M: f64 = 0.02;
/// How long one `deadline-miss` read takes \[periods\].
pub const DEADLINE_MISS_PERIODS: u64 = 3;
/// How long one `stall` read blocks \[ns\] (0.3 s: the stall of issue 12).
pub const STALL_NS: u64 = 300_000_000;

/// Longest an injected `hang` lasts \[ns\] (2 s: long enough for any lease to run out,
/// bounded so that a stop request still ends the process).
pub const HANG_NS: u64 = 2_000_000_000;

/// What is injected.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FaultKind {
    /// Reading with x = NaN.
    Nan,
    /// Reading with z = +infinity.
    Inf,
    /// The reading (and its timestamp) repeats.
    Frozen,
    /// The reading jumps by [`JUMP_M`].
    Jump,
    /// `read` fails.
    ReadError,
    /// `write` fails.
    WriteError,
    /// Each read takes [`DEADLINE_MISS_PERIODS`] periods.
    DeadlineMiss,
    /// Each read blocks [`STALL_NS`].
    Stall,
    /// The read panics (servo thread).
    Panic,
    /// `wait_frame` times out (device-clocked drivers: a stopped device scheduler).
    SchedulerStop,
    /// The read spins until released or [`HANG_NS`] (a hung servo thread).
    Hang,
    /// The publisher thread panics (handled by the supervisor).
    PanicPublisher,
    /// The supervisor panics (handled by the supervisor).
    PanicSupervisor,
}

impl FaultKind {
    /// Every kind, in the order of the module docs.
    pub const ALL: [FaultKind; 13] = [
        FaultKind::Nan,
        FaultKind::Inf,
        FaultKind::Frozen,
        FaultKind::Jump,
        FaultKind::ReadError,
        FaultKind::WriteError,
        FaultKind::DeadlineMiss,
        FaultKind::Stall,
        FaultKind::Panic,
        FaultKind::SchedulerStop,
        FaultKind::Hang,
        FaultKind::PanicPublisher,
        FaultKind::PanicSupervisor,
    ];

    /// The command-line name.
    pub const fn name(self) -> &'static str {
        match self {
            FaultKind::Nan => "nan",
            FaultKind::Inf => "inf",
            FaultKind::Frozen => "frozen",
            FaultKind::Jump => "jump",
            FaultKind::ReadError => "read-error",
            FaultKind::WriteError => "write-error",
            FaultKind::DeadlineMiss => "deadline-miss",
            FaultKind::Stall => "stall",
            FaultKind::Panic => "panic",
            FaultKind::SchedulerStop => "scheduler-stop",
            FaultKind::Hang => "hang",
            FaultKind::PanicPublisher => "panic-publisher",
            FaultKind::PanicSupervisor => "panic-supervisor",
        }
    }

    /// Whether the device wrapper injects it (the others are the supervisor's).
    pub const fn is_device_fault(self) -> bool {
        !matches!(self, FaultKind::PanicPublisher | FaultKind::PanicSupervisor)
    }
}

/// One scheduled fault: `kind` on ticks `start <= k < end`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FaultWindow {
    /// What.
    pub kind: FaultKind,
    /// First tick (0 = the first read).
    pub start: u64,
    /// One past the last tick.
    pub end: u64,
}

impl FaultWindow {
    /// Whether tick `k` is in the window.
    pub const fn contains(&self, k: u64) -> bool {
        self.start <= k && k < self.end
    }
}

/// Why a `KIND@START..END` does not parse.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FaultSpecError {
    /// No `@`. Fix: `KIND@START..END`, e.g. `nan@500..700`.
    #[error("expected KIND@START..END or KIND@START (e.g. nan@500..700)")]
    Syntax,
    /// Unknown kind. Fix: one of the listed kinds.
    #[error(
        "unknown fault kind {0:?}; use nan, inf, frozen, jump, read-error, write-error, deadline-miss, stall, panic, scheduler-stop, hang, panic-publisher or panic-supervisor"
    )]
    Kind(String),
    /// A tick is not a whole number. Fix: ticks are counted from 0.
    #[error("tick {0:?} is not a whole number >= 0")]
    Tick(String),
    /// `END <= START`. Fix: END is one past the last tick.
    #[error("empty window {start}..{end}: END must be greater than START")]
    Empty {
        /// Start.
        start: u64,
        /// End.
        end: u64,
    },
}

impl core::str::FromStr for FaultWindow {
    type Err = FaultSpecError;

    /// Parses `KIND@START..END` or `KIND@START`.
    ///
    /// ```
    /// use haptic_server::device::faulty::{FaultKind, FaultWindow};
    /// let w: FaultWindow = "write-error@100..250".parse().unwrap();
    /// assert_eq!((w.kind, w.start, w.end), (FaultKind::WriteError, 100, 250));
    /// let p: FaultWindow = "panic@7".parse().unwrap();
    /// assert_eq!((p.start, p.end), (7, 8));
    /// assert!("nan@5..5".parse::<FaultWindow>().is_err());
    /// ```
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let (kind, range) = s.split_once('@').ok_or(FaultSpecError::Syntax)?;
        let kind = FaultKind::ALL
            .into_iter()
            .find(|k| k.name() == kind.trim())
            .ok_or_else(|| FaultSpecError::Kind(kind.to_owned()))?;
        let tick = |t: &str| {
            t.trim()
                .parse::<u64>()
                .map_err(|_| FaultSpecError::Tick(t.to_owned()))
        };
        let (start, end) = match range.split_once("..") {
            Some((a, b)) => (tick(a)?, tick(b)?),
            None => {
                let a = tick(range)?;
                (a, a.saturating_add(1))
            }
        };
        if end <= start {
            return Err(FaultSpecError::Empty { start, end });
        }
        Ok(Self { kind, start, end })
    }
}

impl core::fmt::Display for FaultWindow {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "{}@{}..{}", self.kind.name(), self.start, self.end)
    }
}

/// The scene's `[[faults]]` (seconds of servo time) as tick windows at `rate_hz`: tick
/// `round(start_s * rate)` up to `round(end_s * rate)` (at least one tick). Kinds the scene
/// parser accepted are this module's ([`deform_core::scene::FAULT_KINDS`] is
/// [`FaultKind::ALL`]'s names, tested); an unknown one is skipped.
pub fn scene_windows(faults: &[deform_core::scene::FaultSpec], rate_hz: f64) -> Vec<FaultWindow> {
    let rate = if rate_hz.is_finite() && rate_hz > 0.0 {
        rate_hz
    } else {
        1000.0
    };
    let tick = |s: f64| (s * rate).round().clamp(0.0, u64::MAX as f64) as u64;
    faults
        .iter()
        .filter_map(|f| {
            let kind = FaultKind::ALL.into_iter().find(|k| k.name() == f.kind)?;
            let start = tick(f.start_s);
            let end = f.end_s.map_or(start + 1, tick).max(start + 1);
            Some(FaultWindow { kind, start, end })
        })
        .collect() // rt-ok: configuration, before start
}

/// How an injected delay (`deadline-miss`, `stall`) passes.
#[derive(Debug, Clone)]
pub enum Delay {
    /// On the real clock: `deadline-miss` spins on `CLOCK_MONOTONIC`, `stall` sleeps.
    Real,
    /// On a mock clock's shared time (`rt::MockClock::handle`): the time jumps.
    Mock(Arc<AtomicU64>),
}

/// The wrapper (module docs).
#[derive(Debug)]
pub struct FaultInjecting<D: HapticDevice> {
    inner: D,
    windows: Vec<FaultWindow>,
    reads: u64,
    period_ns: u64,
    delay: Delay,
    injected_ticks: u64,
    hang_release: Arc<AtomicBool>,
}

impl<D: HapticDevice> FaultInjecting<D> {
    /// Wraps `inner` with the device faults of `schedule` (the supervisor's kinds are
    /// ignored here). `period_ns` is the servo's tick period (the unit of `deadline-miss`).
    pub fn new(inner: D, schedule: &[FaultWindow], period_ns: u64, delay: Delay) -> Self {
        Self {
            inner,
            windows: schedule
                .iter()
                .copied()
                .filter(|w| w.kind.is_device_fault())
                .collect(), // rt-ok: construction, before start
            reads: 0,
            period_ns,
            delay,
            injected_ticks: 0,
            hang_release: Arc::new(AtomicBool::new(false)),
        }
    }

    /// Setting this ends an injected `hang` (tests; a hang also ends after [`HANG_NS`]).
    pub fn hang_release(&self) -> Arc<AtomicBool> {
        Arc::clone(&self.hang_release)
    }

    /// The wrapped device.
    pub fn inner(&self) -> &D {
        &self.inner
    }

    /// Gives the wrapped device back.
    pub fn into_inner(self) -> D {
        self.inner
    }

    /// Reads so far (the next read is tick `reads()`).
    pub fn reads(&self) -> u64 {
        self.reads
    }

    /// Reads or writes in which a fault was injected.
    pub fn injected_ticks(&self) -> u64 {
        self.injected_ticks
    }

    fn active(&self, tick: u64, kind: FaultKind) -> bool {
        self.windows
            .iter()
            .any(|w| w.kind == kind && w.contains(tick))
    }

    fn delay_ns(&self, ns: u64, spin: bool) {
        match &self.delay {
            Delay::Mock(now) => {
                let _ = now.fetch_add(ns, Ordering::Relaxed);
            }
            Delay::Real if spin => {
                let until = crate::rt::sys::monotonic_now_ns().saturating_add(ns);
                while crate::rt::sys::monotonic_now_ns() < until {
                    std::hint::spin_loop();
                }
            }
            Delay::Real => std::thread::sleep(std::time::Duration::from_nanos(ns)),
        }
    }
}

impl<D: HapticDevice> HapticDevice for FaultInjecting<D> {
    fn info(&self) -> &DeviceInfo {
        self.inner.info()
    }
    fn open(&mut self) -> Result<(), DeviceOpenError> {
        self.inner.open()
    }
    fn calibrate(&mut self) -> Result<(), DeviceCalibrateError> {
        self.inner.calibrate()
    }
    fn enable_forces(&mut self, on: bool) -> Result<(), DeviceFault> {
        self.inner.enable_forces(on)
    }
    fn forces_enabled(&self) -> bool {
        self.inner.forces_enabled()
    }

    fn read(&mut self, t_ns: u64, state: &mut DeviceState) -> Result<(), DeviceFault> {
        let k = self.reads;
        self.reads += 1;
        let mut any = false;
        if self.active(k, FaultKind::Panic) {
            panic!("fault injection: servo thread panic");
        }
        if self.active(k, FaultKind::Hang) && (k == 0 || !self.active(k - 1, FaultKind::Hang)) {
            any = true;
            let until = crate::rt::sys::monotonic_now_ns().saturating_add(HANG_NS);
            while !self.hang_release.load(Ordering::Acquire)
                && crate::rt::sys::monotonic_now_ns() < until
            {
                std::hint::spin_loop();
            }
        }
        if self.active(k, FaultKind::Stall) {
            any = true;
            self.delay_ns(STALL_NS, false);
        }
        if self.active(k, FaultKind::DeadlineMiss) {
            any = true;
            self.delay_ns(DEADLINE_MISS_PERIODS * self.period_ns, true);
        }
        if self.active(k, FaultKind::ReadError) {
            self.injected_ticks += 1;
            return Err(DeviceFault::Io);
        }
        if self.active(k, FaultKind::Frozen) {
            self.injected_ticks += 1;
            return Ok(());
        }
        let result = self.inner.read(t_ns, state);
        let p = &mut state.device_t_tool.translation.vector;
        if self.active(k, FaultKind::Nan) {
            any = true;
            p.x = f64::NAN;
        }
        if self.active(k, FaultKind::Inf) {
            any = true;
            p.z = f64::INFINITY;
        }
        if self.active(k, FaultKind::Jump) {
            any = true;
            *p += Vec3::new(JUMP_M, 0.0, 0.0);
        }
        if any {
            self.injected_ticks += 1;
        }
        result
    }

    fn write(&mut self, command: &ForceCommand) -> Result<(), DeviceFault> {
        // the write of tick k follows its read
        let k = self.reads.saturating_sub(1);
        if self.active(k, FaultKind::WriteError) {
            self.injected_ticks += 1;
            return Err(DeviceFault::Io);
        }
        self.inner.write(command)
    }

    fn wait_frame(&mut self, timeout_ns: u64) -> Result<u64, DeviceFault> {
        // the wait before the read of tick `reads`
        if self.active(self.reads, FaultKind::SchedulerStop) {
            self.injected_ticks += 1;
            self.delay_ns(timeout_ns, false);
            return Err(DeviceFault::SchedulerStopped);
        }
        self.inner.wait_frame(timeout_ns)
    }

    fn measured_velocity(&self) -> Option<Vec3> {
        self.inner.measured_velocity()
    }

    fn amplifier(&self) -> Option<super::amplifier::Amplifier> {
        self.inner.amplifier()
    }

    fn continuous_force_window_s(&self) -> Option<crate::math::Real> {
        self.inner.continuous_force_window_s()
    }

    fn close(&mut self) {
        self.inner.close();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::device::{SimulatedDevice, SimulatedParameters};

    #[test]
    fn every_kind_parses_by_name_and_bad_specs_say_why() {
        for k in FaultKind::ALL {
            let w: FaultWindow = format!("{}@3..9", k.name()).parse().unwrap();
            assert_eq!((w.kind, w.start, w.end), (k, 3, 9));
            assert_eq!(w.to_string(), format!("{}@3..9", k.name()));
        }
        assert_eq!("nan".parse::<FaultWindow>(), Err(FaultSpecError::Syntax));
        assert!(matches!(
            "melt@1..2".parse::<FaultWindow>(),
            Err(FaultSpecError::Kind(_))
        ));
        assert!(matches!(
            "nan@-1..2".parse::<FaultWindow>(),
            Err(FaultSpecError::Tick(_))
        ));
        assert_eq!(
            "nan@9..3".parse::<FaultWindow>(),
            Err(FaultSpecError::Empty { start: 9, end: 3 })
        );
    }

    #[test]
    fn the_scene_parser_knows_exactly_these_kinds_and_seconds_become_ticks() {
        let names: Vec<&str> = FaultKind::ALL.iter().map(|k| k.name()).collect();
        assert_eq!(names, deform_core::scene::FAULT_KINDS);
        let spec = |kind: &str, start_s, end_s| deform_core::scene::FaultSpec {
            kind: kind.into(),
            start_s,
            end_s,
        };
        let w = scene_windows(
            &[spec("nan", 0.5, Some(0.7)), spec("panic", 1.2, None)],
            1000.0,
        );
        assert_eq!(
            w.iter().map(ToString::to_string).collect::<Vec<_>>(),
            ["nan@500..700", "panic@1200..1201"]
        );
        let w = scene_windows(&[spec("hang", 0.25, Some(0.2501))], 4000.0);
        assert_eq!((w[0].start, w[0].end), (1000, 1001)); // at least one tick
    }

    #[test]
    fn faults_apply_only_inside_their_window() {
        let sched: Vec<FaultWindow> = ["nan@2..4", "read-error@5", "write-error@6..7"]
            .iter()
            .map(|s| s.parse().unwrap())
            .collect();
        let inner = SimulatedDevice::new(SimulatedParameters::default()).unwrap();
        let mut d = FaultInjecting::new(inner, &sched, 1_000_000, Delay::Real);
        d.open().unwrap();
        d.enable_forces(true).unwrap();
        let mut s = DeviceState::default();
        let mut seen = Vec::new();
        for k in 0..8u64 {
            let r = d.read(k * 1_000_000, &mut s);
            let w = d.write(&ForceCommand::zero());
            seen.push((r.is_err(), s.position().x.is_nan(), w.is_err()));
        }
        let nan: Vec<bool> = seen.iter().map(|x| x.1).collect();
        assert_eq!(nan, [false, false, true, true, false, false, false, false]);
        let read_err: Vec<bool> = seen.iter().map(|x| x.0).collect();
        assert_eq!(
            read_err,
            [false, false, false, false, false, true, false, false]
        );
        let write_err: Vec<bool> = seen.iter().map(|x| x.2).collect();
        assert_eq!(
            write_err,
            [false, false, false, false, false, false, true, false]
        );
        assert_eq!(d.injected_ticks(), 4);
    }
}
