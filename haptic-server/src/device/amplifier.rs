//! The device side of the force output: an amplifier stage with a command lease, so that a
//! servo thread that hangs (stuck in a loop or blocked, not panicked) still ends in zero force.
//! Modelled on the OpenHaptics HD-thread watchdog (`device::openhaptics`, feature
//! `openhaptics`) and on the command timeout of industrial drives.
//!
//! ```text
//! servo thread (RT, atomics only)            device side (its own clock: `step` every TICK_NS)
//!  write F: ARMED -> WRITING (CAS)             ARMED: renewed since the last step, or zero on the
//!                                                motors? stale = 0 : stale + 1
//!           store F, renewed = true             stale >= LEASE_TICKS -> ARMED -> TRIPPED (CAS; a write
//!           WRITING -> ARMED                      in progress wins: the servo is alive)
//!  write F while TRIPPED:                      TRIPPED: F <- F - clamp(F, step), step = min(slew * period,
//!    |F| <= REARM_N and motors at zero           |F at the trip| / RAMP_TICKS): linear, monotone, until 0
//!      -> TRIPPED -> ARMED, F applied
//!    else Err(DeviceFault::Io), not applied   (the servo latches a write fault, ramps its command to
//!                                              zero through its limiter, writes zero: re-armed, and
//!                                              recovers after RECOVERY_TICKS healthy ticks)
//! ```
//!
//! Bound: a servo that stops writing leaves the motors at zero within
//! `LEASE_TICKS + max(RAMP_TICKS, ceil(|F| / (slew * period)))` device ticks (`LEASE_TICKS +
//! RAMP_TICKS` = 70 for any force up to the PHANTOM's 8.5 N at 5000 N/s and 1 kHz). The stage
//! counts its own ticks, the renewal and the first zero, so tests assert the bound in device
//! ticks, never in wall-clock time.
//!
//! [`super::SimulatedDevice`] holds its motors here; the server steps the stage from its own
//! thread at the device rate ([`crate::supervisor`]). Drivers with a device-side scheduler do
//! the same on it (the OpenHaptics callback's watchdog).
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU32, AtomicU64, Ordering};

use crate::math::{Real, Vec3};

/// Device ticks without a new command before the stage ramps the force out (50 ms at the
/// stage's 1 kHz: the supervisor watchdog's `STALL_PERIODS` at 1 kHz; shorter leases trip on
/// this VM's 10-20 ms host preemptions of a debug build).
pub const LEASE_TICKS: u64 = 50;
/// The stage's device tick \[ns\] (1 kHz: the PHANTOM's own servo rate), whatever the
/// server's rate.
pub const TICK_NS: u64 = 1_000_000;
/// Device ticks of the stage's ramp from the force at the trip to zero (the OpenHaptics
/// watchdog's 20 frames), unless the slew step makes it longer.
pub const RAMP_TICKS: u64 = 20;
/// A command no larger than this re-arms a tripped stage \[N\].
pub const REARM_N: Real = 1e-9;

const ARMED: u32 = 0;
const WRITING: u32 = 1;
const TRIPPED: u32 = 2;

/// What the stage has done (device ticks, from its own count).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct AmplifierReport {
    /// Device ticks stepped.
    pub ticks: u64,
    /// Times the lease ran out (the force was ramped out by the stage).
    pub trips: u64,
    /// Device tick of the last renewal before the last trip.
    pub last_renewal_tick: u64,
    /// Device tick at which the motors first held zero after the last trip (0: not yet).
    pub zero_tick: u64,
    /// Writes refused while tripped.
    pub refused_writes: u64,
}

/// The shared state (atomics only).
#[derive(Debug)]
struct Shared {
    force: [AtomicU64; 3],
    state: AtomicU32,
    renewed: AtomicBool,
    stale: AtomicU64,
    ticks: AtomicU64,
    trips: AtomicU64,
    last_renewal_tick: AtomicU64,
    zero_tick: AtomicU64,
    refused: AtomicU64,
    step_n: AtomicU64,
    ramp_step_n: AtomicU64,
}

/// The motors and their lease (cheap to clone: every clone is the same stage).
#[derive(Debug, Clone)]
pub struct Amplifier {
    shared: Arc<Shared>,
}

fn load(a: &[AtomicU64; 3]) -> Vec3 {
    Vec3::new(
        f64::from_bits(a[0].load(Ordering::Relaxed)),
        f64::from_bits(a[1].load(Ordering::Relaxed)),
        f64::from_bits(a[2].load(Ordering::Relaxed)),
    )
}

fn store(a: &[AtomicU64; 3], v: Vec3) {
    for (slot, x) in a.iter().zip(v.iter()) {
        slot.store(x.to_bits(), Ordering::Relaxed);
    }
}

impl Amplifier {
    /// A stage whose ramp-out takes at most `step_n` newtons per device tick (the limiter's
    /// `slew * period`; a non-finite or non-positive step is taken as 1 N).
    pub fn new(step_n: Real) -> Self {
        let step = if step_n.is_finite() && step_n > 0.0 {
            step_n
        } else {
            1.0
        };
        Self {
            shared: Arc::new(Shared {
                force: [AtomicU64::new(0), AtomicU64::new(0), AtomicU64::new(0)],
                state: AtomicU32::new(ARMED),
                renewed: AtomicBool::new(false),
                stale: AtomicU64::new(0),
                ticks: AtomicU64::new(0),
                trips: AtomicU64::new(0),
                last_renewal_tick: AtomicU64::new(0),
                zero_tick: AtomicU64::new(0),
                refused: AtomicU64::new(0),
                step_n: AtomicU64::new(step.to_bits()),
                ramp_step_n: AtomicU64::new(step.to_bits()),
            }),
        }
    }

    /// The force on the motors now \[N\].
    pub fn force(&self) -> Vec3 {
        load(&self.shared.force)
    }

    /// Whether the lease ran out and no zero command has re-armed the stage yet.
    pub fn tripped(&self) -> bool {
        self.shared.state.load(Ordering::Acquire) == TRIPPED
    }

    /// Servo side: applies `f` (allocation-free, lock-free). A stage that stands still (never
    /// stepped) never trips, so a device used without a stepping thread behaves as before.
    ///
    /// # Errors
    ///
    /// `Err(())` when the stage has tripped and `f` is not (near) zero: nothing is applied.
    #[allow(clippy::result_unit_err)]
    pub fn apply(&self, f: Vec3) -> Result<(), ()> {
        let s = &self.shared;
        if s.state
            .compare_exchange(ARMED, WRITING, Ordering::Acquire, Ordering::Relaxed)
            .is_ok()
        {
            store(&s.force, f);
            s.renewed.store(true, Ordering::Relaxed);
            s.state.store(ARMED, Ordering::Release);
            return Ok(());
        }
        // tripped: re-armed by a zero command once the motors are at zero
        if f.norm() <= REARM_N
            && self.force() == Vec3::zeros()
            && s.state
                .compare_exchange(TRIPPED, WRITING, Ordering::Acquire, Ordering::Relaxed)
                .is_ok()
        {
            store(&s.force, Vec3::zeros());
            s.stale.store(0, Ordering::Relaxed);
            s.renewed.store(true, Ordering::Relaxed);
            s.state.store(ARMED, Ordering::Release);
            return Ok(());
        }
        let _ = s.refused.fetch_add(1, Ordering::Relaxed);
        Err(())
    }

    /// Output off (forces disabled, device closed): zero on the motors, whatever the state.
    pub fn cut(&self) {
        store(&self.shared.force, Vec3::zeros());
    }

    /// Device side: one device tick (module docs). Call from one thread only.
    pub fn step(&self) {
        let s = &self.shared;
        let tick = s.ticks.fetch_add(1, Ordering::Relaxed) + 1;
        match s.state.load(Ordering::Acquire) {
            ARMED => {
                if s.renewed.swap(false, Ordering::Relaxed) {
                    s.stale.store(0, Ordering::Relaxed);
                    s.last_renewal_tick.store(tick, Ordering::Relaxed);
                    return;
                }
                // nothing to ramp: no trip (a servo not started yet, or stopped at zero)
                if load(&s.force) == Vec3::zeros() {
                    s.stale.store(0, Ordering::Relaxed);
                    return;
                }
                let stale = s.stale.fetch_add(1, Ordering::Relaxed) + 1;
                if stale >= LEASE_TICKS
                    && s.state
                        .compare_exchange(ARMED, TRIPPED, Ordering::AcqRel, Ordering::Relaxed)
                        .is_ok()
                {
                    let _ = s.trips.fetch_add(1, Ordering::Relaxed);
                    s.zero_tick.store(0, Ordering::Relaxed);
                    let max = f64::from_bits(s.step_n.load(Ordering::Relaxed));
                    let n = load(&s.force).norm();
                    let step = if n.is_finite() && n > 0.0 {
                        (n / RAMP_TICKS as Real).min(max)
                    } else {
                        max
                    };
                    s.ramp_step_n.store(step.to_bits(), Ordering::Relaxed);
                    self.ramp(tick);
                }
            }
            TRIPPED => self.ramp(tick),
            _ => {} // a write in progress: the servo is alive
        }
    }

    fn ramp(&self, tick: u64) {
        let s = &self.shared;
        let f = load(&s.force);
        let n = f.norm();
        let step = f64::from_bits(s.ramp_step_n.load(Ordering::Relaxed));
        // a remainder below a thousandth of a step is rounding: zero
        let next = if n.is_finite() && n > step * (1.0 + 1e-3) {
            f * ((n - step) / n)
        } else {
            Vec3::zeros()
        };
        store(&s.force, next);
        if next == Vec3::zeros() && s.zero_tick.load(Ordering::Relaxed) == 0 {
            s.zero_tick.store(tick, Ordering::Relaxed);
        }
    }

    /// What the stage has done.
    pub fn report(&self) -> AmplifierReport {
        let s = &self.shared;
        AmplifierReport {
            ticks: s.ticks.load(Ordering::Relaxed),
            trips: s.trips.load(Ordering::Relaxed),
            last_renewal_tick: s.last_renewal_tick.load(Ordering::Relaxed),
            zero_tick: s.zero_tick.load(Ordering::Relaxed),
            refused_writes: s.refused.load(Ordering::Relaxed),
        }
    }

    /// The bound of the module docs for a force of `force_n` newtons \[device ticks\].
    pub fn ticks_to_zero_bound(&self, force_n: Real) -> u64 {
        let step = f64::from_bits(self.shared.step_n.load(Ordering::Relaxed));
        LEASE_TICKS + RAMP_TICKS.max((force_n.max(0.0) / step).ceil() as u64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_renewed_lease_never_trips_and_a_lapsed_one_ramps_to_zero_monotonically() {
        let a = Amplifier::new(1.0);
        let f = Vec3::new(0.0, 3.0, -4.0); // 5 N: 0.25 N a tick over RAMP_TICKS
        for _ in 0..1000 {
            a.apply(f).unwrap();
            a.step();
        }
        assert_eq!(a.report().trips, 0);
        assert_eq!(a.force(), f);
        // the servo stops writing
        let mut prev = a.force().norm();
        let mut k = 0;
        while a.force() != Vec3::zeros() {
            a.step();
            k += 1;
            let n = a.force().norm();
            assert!(
                n <= prev && prev - n <= 0.25 + 1e-9,
                "tick {k}: {prev} -> {n}"
            );
            prev = n;
            assert!(k < 1000);
        }
        let r = a.report();
        assert_eq!(r.trips, 1);
        // the trip tick is the first ramp step: RAMP_TICKS steps from the LEASE_TICKS-th tick
        assert_eq!(k, LEASE_TICKS + RAMP_TICKS - 1);
        assert!(r.zero_tick - r.last_renewal_tick <= a.ticks_to_zero_bound(5.0));
        // a non-zero write is refused, a zero one re-arms
        assert!(a.tripped());
        assert!(a.apply(f).is_err());
        assert_eq!(a.force(), Vec3::zeros());
        a.apply(Vec3::zeros()).unwrap();
        assert!(!a.tripped());
        a.apply(f).unwrap();
        assert_eq!(a.force(), f);
        assert_eq!(a.report().refused_writes, 1);
    }

    #[test]
    fn an_unstepped_stage_is_a_plain_output() {
        let a = Amplifier::new(1.0);
        a.apply(Vec3::new(1.0, 2.0, 3.0)).unwrap();
        assert_eq!(a.force(), Vec3::new(1.0, 2.0, 3.0));
        a.cut();
        assert_eq!(a.force(), Vec3::zeros());
    }
}
