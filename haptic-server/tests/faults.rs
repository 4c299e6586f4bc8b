//! The fault matrix (docs/reliability.md, issue 12): every fault kind of the fault-injecting
//! driver, injected into the servo on the paper's ring at 1 kHz under a mock clock
//! (deterministic, no sleeps), while the probe holds 0.3 mm deep (5.6 N; the window is ticks
//! 600..700 of the 0.4-0.8 s hold). For each kind:
//!
//! - the force on the motors is zero within a bounded number of ticks, falling monotonically
//!   (timing kinds - `deadline-miss`, `stall` - are not faults of the force: there the bound is
//!   the limiter's `slew * period` per tick);
//! - the fault is named in the frames' fault word and the servo's statistics (telemetry);
//! - the servo recovers after the window: no fault bit from END + 100 on, and at the next hold
//!   the force is the fault-free run's;
//! - nothing non-finite reaches the motors or the wire.
//!
//! "The motors" is the simulated device's last force (what a real amplifier holds: a failed
//! write leaves the previous force, switching the output off zeroes it).
use std::sync::Arc;
use std::sync::atomic::Ordering;

use deform_core::mesh::generators::{RingParameters, ring};
use deform_core::model::{BeamSkeletonModel, ModelParameters};
use haptic_server::device::faulty::{Delay, FaultInjecting, FaultWindow};
use haptic_server::device::{
    DeviceCalibrateError, DeviceFault, DeviceInfo, DeviceOpenError, DeviceState, ForceCommand,
    HapticDevice, LimiterParameters, SimulatedDevice, SimulatedParameters,
};
use haptic_server::ipc::TickSink;
use haptic_server::math::{Iso3, Real, Vec3};
use haptic_server::rt::stats::ServoStats;
use haptic_server::rt::tick::{FROZEN_TICKS, RECOVERY_TICKS, WRITE_FAILS_TO_DISABLE};
use haptic_server::rt::{GuardedEnd, LoopControl, MockClock, Servo, ServoConfig, run_guarded};
use shm_protocol::{AnchorFrame, DeviceFrame};
use wire_bridge::faults as bits;

const START: usize = 600;
const END: usize = 700;
const TICKS: u64 = 2200;
/// The next hold (1.9-2.3 s), long after the recovery's 0.5 s ramp-in.
const NEXT_HOLD: usize = 2100;
/// Ticks of the default 50 ms ramp-out at 1 kHz.
const RAMP_TICKS: usize = 50;
const PERIOD_NS: u64 = 1_000_000;

/// Records every tick's frames (tests only: allocates).
#[derive(Default)]
struct Frames(Vec<(AnchorFrame, DeviceFrame)>);

impl TickSink for Frames {
    fn publish(&mut self, a: &AnchorFrame, d: &DeviceFrame) -> bool {
        self.0.push((*a, *d));
        true
    }
}

/// The motors: logs, at the start of every tick (its read), the force the simulated device
/// holds, so `felt[k + 1]` is the force after tick k. Outside the injector, so it sees every
/// tick.
/// The force a device's motors hold now.
trait Held {
    fn held(&self) -> Vec3;
}

impl Held for SimulatedDevice {
    fn held(&self) -> Vec3 {
        self.last_force()
    }
}

struct Motors<D: HapticDevice> {
    inner: FaultInjecting<D>,
    felt: Vec<Vec3>,
    /// The force held after every write call (ticks, then a panic's ramp-out writes).
    writes: Vec<Vec3>,
}

impl<D: HapticDevice + Held> Motors<D> {
    fn now(&self) -> Vec3 {
        self.inner.inner().held()
    }
}

impl<D: HapticDevice + Held> HapticDevice for Motors<D> {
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
        let f = self.now();
        self.felt.push(f);
        self.inner.read(t_ns, state)
    }
    fn write(&mut self, command: &ForceCommand) -> Result<(), DeviceFault> {
        let r = self.inner.write(command);
        let f = self.now();
        self.writes.push(f);
        r
    }
    fn wait_frame(&mut self, timeout_ns: u64) -> Result<u64, DeviceFault> {
        self.inner.wait_frame(timeout_ns)
    }
    fn close(&mut self) {
        self.inner.close();
    }
}

/// The simulated PHANTOM, device-clocked: its "scheduler" frames come every period of the mock
/// clock (`wait_frame` moves the mock time to the next period boundary), as OpenHaptics' do.
struct Clocked {
    sim: SimulatedDevice,
    info: DeviceInfo,
    now: Arc<std::sync::atomic::AtomicU64>,
}

impl Held for Clocked {
    fn held(&self) -> Vec3 {
        self.sim.last_force()
    }
}

impl HapticDevice for Clocked {
    fn info(&self) -> &DeviceInfo {
        &self.info
    }
    fn open(&mut self) -> Result<(), DeviceOpenError> {
        self.sim.open()
    }
    fn calibrate(&mut self) -> Result<(), DeviceCalibrateError> {
        self.sim.calibrate()
    }
    fn enable_forces(&mut self, on: bool) -> Result<(), DeviceFault> {
        self.sim.enable_forces(on)
    }
    fn forces_enabled(&self) -> bool {
        self.sim.forces_enabled()
    }
    fn read(&mut self, t_ns: u64, state: &mut DeviceState) -> Result<(), DeviceFault> {
        self.sim.read(t_ns, state)
    }
    fn write(&mut self, command: &ForceCommand) -> Result<(), DeviceFault> {
        self.sim.write(command)
    }
    fn wait_frame(&mut self, _timeout_ns: u64) -> Result<u64, DeviceFault> {
        let now = self.now.load(Ordering::Relaxed);
        let next = (now / PERIOD_NS + 1) * PERIOD_NS;
        self.now.store(next, Ordering::Relaxed);
        Ok(next)
    }
    fn close(&mut self) {
        self.sim.close();
    }
}

struct Run {
    /// The motors' force after tick k (index k).
    after: Vec<Vec3>,
    /// The motors' force after each write.
    writes: Vec<Vec3>,
    frames: Vec<(AnchorFrame, DeviceFrame)>,
    stats: Arc<ServoStats>,
    end: GuardedEnd,
    injected: u64,
}

fn ring_config() -> ServoConfig {
    ServoConfig {
        world_t_device: Iso3::translation(0.0, 0.0, 0.150),
        ..ServoConfig::default()
    }
}

fn run(schedule: &[&str]) -> Run {
    run_on(schedule, TICKS, |_| {
        SimulatedDevice::new(SimulatedParameters::default()).unwrap()
    })
}

/// Runs `ticks` ticks of the ring on the device `make` builds (given the mock clock), wrapped
/// in the injector with `schedule` and the motors' log.
fn run_on<D: HapticDevice + Held>(
    schedule: &[&str],
    ticks: u64,
    make: impl FnOnce(&MockClock) -> D,
) -> Run {
    let schedule: Vec<FaultWindow> = schedule.iter().map(|s| s.parse().unwrap()).collect();
    let mut clock = MockClock::new(1_000_000_000);
    let inner = make(&clock);
    let device = Motors {
        inner: FaultInjecting::new(inner, &schedule, PERIOD_NS, Delay::Mock(clock.handle())),
        felt: Vec::with_capacity(ticks as usize + 100),
        writes: Vec::with_capacity(ticks as usize + 100),
    };
    let object = ring(&RingParameters::default()).unwrap();
    let model = BeamSkeletonModel::new(object, &ModelParameters::default()).unwrap();
    let stats = Arc::new(ServoStats::default());
    let mut servo = Servo::new(
        ring_config(),
        device,
        model,
        Frames::default(),
        Arc::clone(&stats),
    )
    .unwrap();
    servo.start().unwrap();
    let end = run_guarded(&mut servo, &mut clock, &LoopControl::new(ticks));
    let (mut motors, sink) = servo.stop_into_parts();
    let last = motors.now();
    motors.felt.push(last);
    let injected = motors.inner.injected_ticks();
    Run {
        after: motors.felt[1..].to_vec(),
        writes: motors.writes,
        frames: sink.0,
        stats,
        end,
        injected,
    }
}

fn baseline() -> &'static Run {
    static BASE: std::sync::OnceLock<Run> = std::sync::OnceLock::new();
    BASE.get_or_init(|| run(&[]))
}

fn finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// Nothing non-finite on the motors or the wire.
fn assert_finite(r: &Run) {
    assert!(r.after.iter().all(|f| finite(f.as_slice())), "motors");
    for (k, (a, d)) in r.frames.iter().enumerate() {
        assert!(
            finite(&d.commanded_force)
                && finite(&d.commanded_torque)
                && finite(&d.position)
                && finite(&d.velocity)
                && finite(&d.orientation)
                && finite(a.displacement.as_flattened())
                && finite(a.force.as_flattened()),
            "tick {k}: non-finite value on the wire"
        );
    }
}

/// The first tick at or after START whose force on the motors is zero; asserts it is within
/// `bound` ticks and that the force falls monotonically until then.
fn assert_zero_within(r: &Run, bound: usize) -> usize {
    let before = r.after[START - 1].norm();
    assert!(before > 3.0, "pressing before the fault: {before} N");
    let k0 = (START..r.after.len())
        .find(|&k| r.after[k] == Vec3::zeros())
        .expect("the force never reached zero");
    assert!(
        k0 - START <= bound,
        "zero force {} ticks after the fault (bound {bound})",
        k0 - START
    );
    for k in START..=k0 {
        assert!(
            r.after[k].norm() <= r.after[k - 1].norm() + 1e-12,
            "tick {k}: the force rose during the ramp-out ({} -> {} N)",
            r.after[k - 1].norm(),
            r.after[k].norm()
        );
    }
    k0
}

/// The fault is named on the wire during the window and in the statistics.
fn assert_named(r: &Run, bit: u32, at: usize) {
    let word = r.frames[at].1.faults;
    assert_ne!(
        word & bit,
        0,
        "tick {at}: {} not among {}",
        bits::describe(bit),
        bits::describe(word)
    );
    assert_eq!(
        r.frames[at].0.faults, word,
        "anchors and device carry one word"
    );
    assert_ne!(r.stats.fault_bits.load(Ordering::Relaxed) & bit, 0);
}

/// Recovery: no fault bit (timing bits aside) from END + 100 on, and at the next hold the
/// force is the fault-free run's.
fn assert_recovered(r: &Run) {
    for k in END + 100..r.frames.len() {
        let w = r.frames[k].1.faults & !bits::SERVO_INFO;
        assert_eq!(w, 0, "tick {k}: still {}", bits::describe(w));
    }
    let f = r.after[NEXT_HOLD];
    let f0 = baseline().after[NEXT_HOLD];
    assert!(f0.norm() > 3.0, "the baseline presses at the next hold");
    assert!(
        (f - f0).norm() < 1e-6,
        "next hold: {f:?} N, fault-free {f0:?} N"
    );
}

fn assert_slew_bounded(r: &Run) {
    let bound = LimiterParameters::default().slew_n_per_s * PERIOD_NS as Real * 1e-9;
    for k in 1..r.after.len() {
        let d = (r.after[k] - r.after[k - 1]).norm();
        assert!(
            d <= bound * (1.0 + 1e-9),
            "tick {k}: {d} N in one tick (bound {bound} N)"
        );
    }
}

/// One row of docs/reliability.md's fault matrix (scripts/reliability.sh collects them with
/// `--nocapture`).
fn matrix(kind: &str, zero: &str, recovered: &str, test: &str) {
    println!("FAULT-MATRIX|{kind}|{zero}|{recovered}|tests/faults.rs::{test}");
}

/// Ticks after the window until the motors get a force again (then the 0.5 s ramp-in).
fn back_after(r: &Run) -> usize {
    (END..r.after.len())
        .find(|&k| r.after[k].norm() > 0.0)
        .expect("the force never came back")
        - END
}

fn recovered_row(r: &Run) -> String {
    format!(
        "yes: force back {} ticks after the window, as fault-free at the next hold",
        back_after(r)
    )
}

fn max_step(r: &Run) -> f64 {
    r.after
        .windows(2)
        .map(|w| (w[1] - w[0]).norm())
        .fold(0.0, f64::max)
}

fn window(kind: &str) -> String {
    format!("{kind}@{START}..{END}")
}

#[test]
fn baseline_has_no_fault_and_presses() {
    let r = baseline();
    assert_eq!(r.stats.fault_ticks.load(Ordering::Relaxed), 0);
    assert!(r.after[START].norm() > 3.0);
    assert_eq!(r.injected, 0);
    assert_finite(r);
}

#[test]
fn nan_position_ramps_to_zero_is_named_and_recovers() {
    let r = run(&[&window("nan")]);
    assert_eq!(r.injected, (END - START) as u64);
    let k0 = assert_zero_within(&r, RAMP_TICKS);
    assert_named(&r, bits::DEVICE_NON_FINITE_READING, START);
    assert_recovered(&r);
    assert_finite(&r);
    matrix(
        &format!("`{}`", window("nan")),
        &format!("{}", k0 - START),
        &recovered_row(&r),
        "nan_position_ramps_to_zero_is_named_and_recovers",
    );
}

#[test]
fn infinite_position_ramps_to_zero_is_named_and_recovers() {
    let r = run(&[&window("inf")]);
    let k0 = assert_zero_within(&r, RAMP_TICKS);
    assert_named(&r, bits::DEVICE_NON_FINITE_READING, START);
    assert_recovered(&r);
    assert_finite(&r);
    matrix(
        &format!("`{}`", window("inf")),
        &format!("{}", k0 - START),
        &recovered_row(&r),
        "infinite_position_ramps_to_zero_is_named_and_recovers",
    );
}

#[test]
fn frozen_reading_ramps_to_zero_is_named_and_recovers() {
    let r = run(&[&window("frozen")]);
    // detected at the FROZEN_TICKS-th identical reading in a row (the last fresh one, tick
    // START - 1, is the first of them), then the ramp-out
    let detect = FROZEN_TICKS as usize - 2;
    let k0 = assert_zero_within(&r, detect + RAMP_TICKS);
    assert_eq!(
        r.frames[START + detect - 1].1.faults & bits::SERVO_FROZEN_READING,
        0,
        "not before {FROZEN_TICKS} identical readings"
    );
    assert_named(&r, bits::SERVO_FROZEN_READING, START + detect);
    assert_recovered(&r);
    assert_finite(&r);
    matrix(
        &format!("`{}`", window("frozen")),
        &format!("{}", k0 - START),
        &recovered_row(&r),
        "frozen_reading_ramps_to_zero_is_named_and_recovers",
    );
}

#[test]
fn position_jump_ramps_to_zero_is_named_and_recovers() {
    let r = run(&[&window("jump")]);
    let k0 = assert_zero_within(&r, RAMP_TICKS);
    assert_named(&r, bits::SERVO_POSITION_JUMP, START);
    // and the jump back at the end of the window
    assert_named(&r, bits::SERVO_POSITION_JUMP, END);
    assert_recovered(&r);
    assert_finite(&r);
    matrix(
        &format!("`{}`", window("jump")),
        &format!("{}", k0 - START),
        &recovered_row(&r),
        "position_jump_ramps_to_zero_is_named_and_recovers",
    );
}

#[test]
fn read_error_ramps_to_zero_is_named_and_recovers() {
    let r = run(&[&window("read-error")]);
    let k0 = assert_zero_within(&r, RAMP_TICKS);
    assert_named(&r, bits::DEVICE_IO_ERROR, START);
    assert_eq!(r.frames[START].1.faults & bits::SERVO_WRITE_FAILED, 0);
    assert_recovered(&r);
    assert_finite(&r);
    matrix(
        &format!("`{}`", window("read-error")),
        &format!("{}", k0 - START),
        &recovered_row(&r),
        "read_error_ramps_to_zero_is_named_and_recovers",
    );
}

#[test]
fn write_error_switches_the_output_off_is_named_and_recovers() {
    let r = run(&[&window("write-error")]);
    // the failed writes leave the last force on the motors; the WRITE_FAILS_TO_DISABLE-th in
    // a row switches the output off: zero at once, no ramp possible through a dead link
    let k0 = assert_zero_within(&r, WRITE_FAILS_TO_DISABLE as usize - 1);
    assert_eq!(k0, START + WRITE_FAILS_TO_DISABLE as usize - 1);
    assert_named(&r, bits::SERVO_WRITE_FAILED | bits::DEVICE_IO_ERROR, START);
    // held at zero for the whole window, forces back on after it
    assert!(r.after[k0..END].iter().all(|f| *f == Vec3::zeros()));
    assert_eq!(
        r.frames[END - 1].1.forces_enabled,
        0,
        "output off in the window"
    );
    assert_eq!(r.frames[END + 100].1.forces_enabled, 1, "output back on");
    assert_recovered(&r);
    assert_finite(&r);
    matrix(
        &format!("`{}`", window("write-error")),
        &format!("{} (output switched off)", k0 - START),
        &recovered_row(&r),
        "write_error_switches_the_output_off_is_named_and_recovers",
    );
}

#[test]
fn deadline_miss_burst_is_named_and_slew_limited_per_tick() {
    let r = run(&[&window("deadline-miss")]);
    // a timing fault, not a fault of the force: every tick of the burst is an overrun, the
    // force changes by at most slew * period per tick, and the fault word counts no fault tick
    assert_named(&r, bits::SERVO_OVERRUN, START + 1);
    assert!(r.stats.overruns.load(Ordering::Relaxed) >= (END - START - 1) as u64);
    assert_eq!(r.stats.fault_ticks.load(Ordering::Relaxed), 0);
    assert_slew_bounded(&r);
    assert_recovered(&r);
    for k in END + 100..r.frames.len() {
        assert_eq!(
            r.frames[k].1.faults, 0,
            "tick {k}: overruns after the burst"
        );
    }
    assert_finite(&r);
    matrix(
        &format!("`{}`", window("deadline-miss")),
        &format!(
            "not ramped (timing): at most {:.3} N per tick",
            max_step(&r)
        ),
        &format!("yes: no bit from tick {} on", END + 100),
        "deadline_miss_burst_is_named_and_slew_limited_per_tick",
    );
}

#[test]
fn stall_of_0_3_s_is_named_and_the_next_tick_is_slew_limited() {
    let r = run(&[&format!("stall@{START}")]);
    // the read of tick START blocks 0.3 s: tick START + 1 starts 0.3 s after START
    assert_named(&r, bits::SERVO_STALLED, START + 1);
    assert_eq!(r.stats.stalls.load(Ordering::Relaxed), 1);
    assert_slew_bounded(&r);
    assert_eq!(r.stats.fault_ticks.load(Ordering::Relaxed), 0);
    assert_finite(&r);
    matrix(
        &format!("`stall@{START}`"),
        &format!(
            "not ramped (timing): at most {:.3} N per tick",
            max_step(&r)
        ),
        "yes: the run goes on",
        "stall_of_0_3_s_is_named_and_the_next_tick_is_slew_limited",
    );
}

#[test]
fn panic_on_the_servo_thread_ramps_to_zero_through_the_limiter() {
    let r = run(&[&format!("panic@{START}")]);
    let GuardedEnd::Panicked(p) = r.end else {
        panic!("the loop must report the panic: {:?}", r.end);
    };
    assert!(p.ramped_to_zero);
    assert_eq!(p.ticks, START as u64, "ticks 0..START ran");
    assert!(
        p.ramp_writes as usize <= RAMP_TICKS,
        "{} writes",
        p.ramp_writes
    );
    // ticks 0..START wrote once each; the panic came in tick START's read, so every write
    // from index START on is the ramp-out, falling monotonically to zero, and the release's
    // zero
    assert_eq!(r.writes.len(), START + p.ramp_writes as usize + 1);
    let before = r.writes[START - 1].norm();
    assert!(before > 3.0, "pressing when it panicked: {before} N");
    for k in START..r.writes.len() {
        assert!(
            r.writes[k].norm() <= r.writes[k - 1].norm() + 1e-12,
            "ramp-out write {k} rose"
        );
    }
    assert_eq!(*r.writes.last().unwrap(), Vec3::zeros(), "ramped to zero");
    // one period per write: the ramp has the ramp-out's length, not a step
    assert!(r.writes[START].norm() > 0.9 * before, "no step to zero");
    assert_eq!(*r.after.last().unwrap(), Vec3::zeros(), "released at zero");
    assert_ne!(
        r.stats.fault_bits.load(Ordering::Relaxed) & bits::SERVO_PANICKED,
        0
    );
    assert_finite(&r);
    matrix(
        &format!("`panic@{START}`"),
        &format!("{} ramp-out writes", p.ramp_writes),
        "no: clean stop (device released, run ends with an error)",
        "panic_on_the_servo_thread_ramps_to_zero_through_the_limiter",
    );
}

/// A recovery needs the force at zero and RECOVERY_TICKS healthy ticks: a fault that flickers
/// every few ticks holds the force at zero instead of pumping it.
#[test]
fn a_flickering_fault_keeps_the_force_at_zero() {
    let flicker: Vec<String> = (0..20)
        .map(|i| {
            let s = START + i * (RECOVERY_TICKS as usize / 2);
            format!("nan@{s}")
        })
        .collect();
    let refs: Vec<&str> = flicker.iter().map(String::as_str).collect();
    let r = run(&refs);
    let k0 = assert_zero_within(&r, RAMP_TICKS);
    let last = START + 19 * (RECOVERY_TICKS as usize / 2);
    assert!(
        r.after[k0..=last].iter().all(|f| *f == Vec3::zeros()),
        "the force came back between flickers"
    );
    assert_finite(&r);
    matrix(
        &format!("`{}`", "nan every 10 ticks x 20"),
        &format!("{}", k0 - START),
        "held at zero until 20 healthy ticks",
        "a_flickering_fault_keeps_the_force_at_zero",
    );
}

/// A device-clocked driver whose scheduler stops (`wait_frame` times out for 10 frames): the
/// force ramps to zero, `device_scheduler_stopped` is named, and the force comes back once the
/// frames do.
#[test]
fn a_stopped_device_scheduler_ramps_to_zero_is_named_and_recovers() {
    let end = START + 10;
    let r = run_on(
        &[&format!("scheduler-stop@{START}..{end}")],
        3000,
        |clock| {
            let mut info = haptic_server::device::DeviceInfo::phantom_premium_1_5_6dof();
            info.clocking = haptic_server::device::Clocking::DeviceClocked { rate_hz: 1000.0 };
            Clocked {
                sim: SimulatedDevice::new(SimulatedParameters {
                    info: info.clone(),
                    ..SimulatedParameters::default()
                })
                .unwrap(),
                info,
                now: clock.handle(),
            }
        },
    );
    assert_eq!(r.injected, 10);
    let k0 = assert_zero_within(&r, RAMP_TICKS);
    assert_named(&r, bits::DEVICE_SCHEDULER_STOPPED, START);
    assert_eq!(r.frames[end].1.faults & bits::DEVICE_SCHEDULER_STOPPED, 0);
    // each timed-out wait took 50 periods: the press has moved on; the force comes back at a
    // later hold (the cycle is 1.5 s)
    // (the window is shorter than the ramp-out: the force reaches zero at k0 > end)
    let back = (k0..r.after.len())
        .find(|&k| r.after[k].norm() > 0.0)
        .expect("the force never came back");
    // recovery needs the force at zero and RECOVERY_TICKS healthy ticks since the fault
    assert!(
        back > k0 && back >= end + RECOVERY_TICKS as usize,
        "back at {back}"
    );
    let later = r.after[back..].iter().map(|f| f.norm()).fold(0.0, f64::max);
    assert!(later > 3.0, "pressing again after the recovery: {later} N");
    for k in back + 100..r.frames.len() {
        let w = r.frames[k].1.faults & !bits::SERVO_INFO;
        assert_eq!(w, 0, "tick {k}: still {}", bits::describe(w));
    }
    assert_finite(&r);
    matrix(
        &format!("`scheduler-stop@{START}..{end}` (device-clocked)"),
        &format!("{}", k0 - START),
        &format!(
            "yes: force back {} ticks after it reached zero (window of 10 ticks)",
            back - k0
        ),
        "a_stopped_device_scheduler_ramps_to_zero_is_named_and_recovers",
    );
}
