//! Panics and stalls in the whole server (`supervisor::run_with_device`: real shared memory,
//! real clock, the three threads), injected with the schedule `--inject-fault` fills:
//!
//! - a panic on the servo thread, the publisher thread or the supervisor ends the run with
//!   `RunError::Panicked` naming the thread, within a deadline (never a hang), after the
//!   force was ramped to zero monotonically through the limiter and the device released;
//! - a 0.3 s stall of the servo thread is reported by the supervisor's watchdog and the run
//!   carries on.
//!
//! The device logs the force after every write into preallocated atomics (lock-free). The
//! default scene (scenes/ring.toml) holds 5.6 N from 1 s to 2 s; the faults come at
//! tick 1500.
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::time::Duration;

use haptic_server::config::{DeviceChoice, ServerConfig};
use haptic_server::device::{
    DeviceCalibrateError, DeviceFault, DeviceInfo, DeviceOpenError, DeviceState, ForceCommand,
    HapticDevice, SimulatedDevice,
};
use haptic_server::supervisor::{self, RunError, RunSummary};

const LOG: usize = 200_000;

/// What the motors held after each write, and whether the device was closed.
struct Log {
    force_bits: Vec<AtomicU64>,
    len: AtomicUsize,
    closed: AtomicBool,
}

impl Log {
    fn forces(&self) -> Vec<f64> {
        let n = self.len.load(Ordering::Acquire).min(LOG);
        self.force_bits[..n]
            .iter()
            .map(|b| f64::from_bits(b.load(Ordering::Relaxed)))
            .collect()
    }
}

struct Logged {
    inner: SimulatedDevice,
    log: Arc<Log>,
}

impl HapticDevice for Logged {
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
        self.inner.read(t_ns, state)
    }
    fn write(&mut self, command: &ForceCommand) -> Result<(), DeviceFault> {
        let r = self.inner.write(command);
        let k = self.log.len.load(Ordering::Relaxed);
        if k < LOG {
            self.log.force_bits[k]
                .store(self.inner.last_force().norm().to_bits(), Ordering::Relaxed);
            self.log.len.store(k + 1, Ordering::Release);
        }
        r
    }
    fn close(&mut self) {
        self.inner.close();
        self.log.closed.store(true, Ordering::Release);
    }
}

/// Runs the default ring at 1 kHz with `faults` in its own namespace, on a thread, and waits
/// for the result with a deadline (the run is capped at 30 s; a hang fails at 25 s).
fn run(name: &str, faults: &[&str], duration_s: f64) -> (Result<RunSummary, RunError>, Arc<Log>) {
    let mut config = ServerConfig::default_scene();
    config.prefix = format!("test-{name}-{}", std::process::id());
    config.duration_s = Some(duration_s);
    config.inject = faults.iter().map(|s| s.parse().unwrap()).collect();
    let DeviceChoice::Simulated(p) = &config.device else {
        panic!("the default scene is simulated");
    };
    let log = Arc::new(Log {
        force_bits: (0..LOG).map(|_| AtomicU64::new(0)).collect(),
        len: AtomicUsize::new(0),
        closed: AtomicBool::new(false),
    });
    let device = Logged {
        inner: SimulatedDevice::new(p.clone()).unwrap(),
        log: Arc::clone(&log),
    };
    let (tx, rx) = std::sync::mpsc::channel();
    let _ = std::thread::spawn(move || {
        let _ = tx.send(supervisor::run_with_device(&config, device));
    });
    let result = rx
        .recv_timeout(Duration::from_secs(25))
        .expect("the server hung instead of ending");
    (result, log)
}

/// The probe pressed, nothing was non-finite, and the last writes fall monotonically to zero.
fn assert_ramped_down(log: &Log) {
    let f = log.forces();
    assert!(f.len() > 100, "{} writes", f.len());
    assert!(f.iter().all(|x| x.is_finite()));
    assert!(
        f.iter().copied().fold(0.0, f64::max) > 1.0,
        "the probe pressed before the fault: max {} N over {} writes",
        f.iter().copied().fold(0.0, f64::max),
        f.len()
    );
    assert_eq!(*f.last().unwrap(), 0.0, "zero at the end");
    // the ramp-out (at most 50 writes of the 50 ms ramp) and the release's zero fall
    // monotonically (from whatever the press gave at that moment: the phase of the real-time
    // script at tick 1500 depends on how fast this machine ticks)
    let tail = &f[f.len() - 51..];
    for w in tail.windows(2) {
        assert!(w[1] <= w[0] + 1e-12, "the ramp-out rose: {w:?}");
    }
    assert!(
        log.closed.load(Ordering::Acquire),
        "the device was released"
    );
}

#[test]
fn a_servo_thread_panic_ramps_to_zero_and_ends_the_run_with_an_error() {
    // tick 1500: the hold (1-2 s of scenes/ring.toml's press) when the loop keeps up
    let (result, log) = run("servo-panic", &["panic@1500"], 30.0);
    match result {
        Err(RunError::Panicked {
            thread: "servo",
            ramped_to_zero: true,
        }) => {}
        other => panic!("expected the servo's panic, got {other:?}"),
    }
    assert_ramped_down(&log);
    // exactly 1500 tick writes, then the ramp-out (one write per period, falling), then the
    // release's zero
    let f = log.forces();
    let ramp = &f[1499..];
    for w in ramp.windows(2) {
        assert!(w[1] <= w[0] + 1e-12, "the ramp-out rose: {w:?}");
    }
    assert!(ramp.len() <= 52, "ramp-out of {} writes", ramp.len());
    println!(
        "FAULT-MATRIX|`panic@1500` (whole server)|{} ramp-out writes|no: clean stop, `RunError::Panicked {{ thread: \"servo\" }}`, exit 1|tests/panics.rs::a_servo_thread_panic_ramps_to_zero_and_ends_the_run_with_an_error",
        ramp.len() - 2
    );
}

#[test]
fn a_publisher_panic_stops_the_servo_cleanly_and_ends_the_run_with_an_error() {
    let (result, log) = run("publisher-panic", &["panic-publisher@1500"], 30.0);
    match result {
        Err(RunError::Panicked {
            thread: "publisher",
            ramped_to_zero: true,
        }) => {}
        other => panic!("expected the publisher's panic, got {other:?}"),
    }
    assert_ramped_down(&log);
    println!(
        "FAULT-MATRIX|`panic-publisher@1500`|the normal stop's ramp-out (50 ms)|no: clean stop, `RunError::Panicked {{ thread: \"publisher\" }}`, exit 1|tests/panics.rs::a_publisher_panic_stops_the_servo_cleanly_and_ends_the_run_with_an_error"
    );
}

#[test]
fn a_supervisor_panic_stops_the_servo_cleanly_and_ends_the_run_with_an_error() {
    let (result, log) = run("supervisor-panic", &["panic-supervisor@1500"], 30.0);
    match result {
        Err(RunError::Panicked {
            thread: "supervisor",
            ramped_to_zero: true,
        }) => {}
        other => panic!("expected the supervisor's panic, got {other:?}"),
    }
    assert_ramped_down(&log);
    println!(
        "FAULT-MATRIX|`panic-supervisor@1500`|the normal stop's ramp-out (50 ms)|no: clean stop, `RunError::Panicked {{ thread: \"supervisor\" }}`, exit 1|tests/panics.rs::a_supervisor_panic_stops_the_servo_cleanly_and_ends_the_run_with_an_error"
    );
}

#[test]
fn the_watchdog_reports_a_stalled_servo_thread_and_the_run_goes_on() {
    // the read of tick 300 blocks 0.3 s (kill -STOP / -CONT); the supervisor polls every
    // 100 ms and reports a silence of more than 50 periods (50 ms)
    let (result, log) = run("stall", &["stall@300"], 1.5);
    let summary = result.expect("a stall is no reason to stop");
    assert!(summary.watchdog_stalls >= 1, "{summary:?}");
    assert!(summary.stalls >= 1, "{summary:?}");
    assert!(summary.ramped_to_zero);
    assert_eq!(
        summary.faults, 0,
        "a stall is a timing bit, not a fault tick"
    );
    assert_ne!(summary.fault_bits & wire_bridge::faults::SERVO_STALLED, 0);
    let f = log.forces();
    assert!(f.iter().all(|x| x.is_finite()));
    assert_eq!(*f.last().unwrap(), 0.0);
    println!(
        "FAULT-MATRIX|`stall@300` (whole server, real 0.3 s sleep)|not ramped (timing); the watchdog reported {} stall(s)|yes: the run goes on|tests/panics.rs::the_watchdog_reports_a_stalled_servo_thread_and_the_run_goes_on",
        summary.watchdog_stalls
    );
}
