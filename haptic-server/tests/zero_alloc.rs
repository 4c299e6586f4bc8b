//! Zero heap allocations after start (docs/runtime.md §2).
//!
//! A counting global allocator, armed only on the test's own thread, counts every
//! `alloc`/`realloc` while 10 000 ticks (plus the force ramp-down) of the full servo loop run:
//! the built-in default scene (`scenes/ring.toml`: the simulated PHANTOM's press-hold-release,
//! about three presses, so contact regions form, rebuild and release, on the paper's ring, with
//! the scene's physics exactly as the server builds it), and the production
//! publishing path - the wait-free hand-off queue drained by a publisher thread into real
//! iceoryx2 services with a connected subscriber - under the mock clock. Only the servo
//! thread (this test's thread) is armed: the publisher thread's iceoryx2 loans allocate 48 B
//! per sample inside iceoryx2 0.10 (see `ipc.rs`), which is why it is not the servo thread.
//! It lives in its own test binary so no other test shares the allocator; the counters are
//! per thread, so its two cases (the default ring, and the three-finger grasp scene with
//! two script-driven tools) may run in parallel without counting each other.
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::Arc;
use std::sync::atomic::Ordering;

use haptic_server::config::{DeviceChoice, ServerConfig};
use haptic_server::device::{SimulatedDevice, SimulatedParameters};
use haptic_server::ipc::{HandoffSink, IpcSink, frame_queue, run_publisher};
use haptic_server::rt::stats::ServoStats;
use haptic_server::rt::{LoopControl, MockClock, Servo, run_loop};
use iceoryx2::prelude::*;
use shm_protocol::service;
use shm_protocol::{AnchorFrame, DeviceFrame, ServiceNames};
use std::sync::atomic::AtomicBool;

struct Counting;

thread_local! {
    static ARMED: Cell<bool> = const { Cell::new(false) };
    static ALLOCS: Cell<u64> = const { Cell::new(0) };
    static BYTES: Cell<u64> = const { Cell::new(0) };
}

fn armed() -> bool {
    ARMED.try_with(Cell::get).unwrap_or(false)
}

fn count(bytes: usize) {
    let _ = ALLOCS.try_with(|a| a.set(a.get() + 1));
    let _ = BYTES.try_with(|b| b.set(b.get() + bytes as u64));
}

// SAFETY: forwards to the system allocator unchanged; only counts.
#[allow(unsafe_code)]
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if armed() {
            count(layout.size());
        }
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        if armed() {
            count(layout.size());
        }
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if armed() {
            count(new_size);
        }
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn servo_loop_makes_no_heap_allocation_in_10000_ticks() {
    set_log_level_from_env_or(LogLevel::Error);
    let names = ServiceNames::new(&format!("test-alloc-{}", std::process::id()), "ring").unwrap();
    let node = NodeBuilder::new().create::<ipc::Service>().unwrap();
    let _a = service::create::<_, AnchorFrame>(&node, &names).unwrap();
    let _d = service::create::<_, DeviceFrame>(&node, &names).unwrap();
    let sub_svc = service::open::<_, AnchorFrame>(&node, &names).unwrap();
    let subscriber = sub_svc.subscriber_builder().create().unwrap();

    // The built-in default scene (scenes/ring.toml), as `haptic-server run` serves it, with
    // encoder noise so every tick's contact moves.
    let config = ServerConfig::default_scene();
    let stage = config.physics().unwrap();
    let DeviceChoice::Simulated(p) = &config.device else {
        panic!("the default scene uses the simulated device");
    };
    let device = SimulatedDevice::new(SimulatedParameters {
        noise_std_m: 1e-5,
        ..p.clone()
    })
    .unwrap();
    let queue = frame_queue();
    let stop_publisher = AtomicBool::new(false);
    let stats = Arc::new(ServoStats::default());
    std::thread::scope(|scope| {
        let mut consumer = queue.acquire_consumer().unwrap();
        let pub_names = names.clone();
        let stop = &stop_publisher;
        let publisher = scope.spawn(move || {
            let node = NodeBuilder::new().create::<ipc::Service>().unwrap();
            let mut sink = IpcSink::open(&node, &pub_names).unwrap();
            run_publisher(&mut consumer, &mut sink, stop)
        });
        let sink = HandoffSink::new(&queue).unwrap();
        let mut servo = Servo::new(
            config.servo.clone(),
            device,
            stage,
            sink,
            Arc::clone(&stats),
        )
        .unwrap();
        servo.start().unwrap();
        let mut clock = MockClock::new(1_000_000_000);

        // Warm-up: one full press cycle (region formation, first frames through the queue).
        let _ = run_loop(&mut servo, &mut clock, &LoopControl::new(1500));

        let control = LoopControl::new(10_000);
        ARMED.with(|a| a.set(true));
        let end = run_loop(&mut servo, &mut clock, &control);
        ARMED.with(|a| a.set(false));
        let allocs = ALLOCS.with(Cell::get);
        let bytes = BYTES.with(Cell::get);

        drop(servo);
        // Wait (with a deadline) for the publisher thread to deliver while it still lives: a
        // subscriber loses undelivered samples of a publisher that disconnects.
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs(10);
        let mut received = 0;
        while received == 0 && std::time::Instant::now() < deadline {
            received += drain(&subscriber);
            std::thread::yield_now();
        }
        stop_publisher.store(true, Ordering::Release);
        let (sent, failed) = publisher.join().unwrap();
        assert!(end.ticks >= 10_000, "ran {} ticks", end.ticks);
        assert!(end.ramped_to_zero);
        assert!(stats.max_force() > 0.1, "the probe really pressed");
        assert!(
            sent > 0 && failed == 0,
            "frames were really published: {sent} sent, {failed} failed"
        );
        assert!(received > 0, "the subscriber received frames");
        assert_eq!(
            (allocs, bytes),
            (0, 0),
            "heap allocations on the servo thread during {} ticks",
            end.ticks
        );
    });
}

fn drain(s: &iceoryx2::port::subscriber::Subscriber<ipc::Service, AnchorFrame, ()>) -> usize {
    let mut n = 0;
    while let Ok(Some(_)) = s.receive() {
        n += 1;
    }
    n
}

/// The grasp scene (`scenes/holed-cylinder-grasp.toml`): three capsule fingers, the first on
/// the simulated device, two script-driven, closing one after another. The armed window,
/// 0.5 s to 2.5 s of scene time (2000 ticks), sees all three regions form (0.85, 1.45 and
/// 2.05 s) and rebuild while the fingers close. It is 2000 ticks, not 10 000, because this scene's tick costs ~10 ms in an unoptimised build (the
/// capsule contact queries over 3024 triangles); the 10 000-tick case is the ring's above.
#[test]
fn servo_loop_with_scripted_fingers_makes_no_heap_allocation_while_regions_form() {
    use haptic_server::ipc::TickSink;

    /// Counts frames and the largest region count seen (allocation-free).
    struct CountingSink {
        frames: u64,
        max_regions: u32,
        tool_count: u32,
    }
    impl TickSink for CountingSink {
        fn publish(&mut self, anchors: &AnchorFrame, device: &DeviceFrame) -> bool {
            self.frames += 1;
            self.max_regions = self.max_regions.max(anchors.contact_count);
            self.tool_count = device.tool_count;
            true
        }
    }

    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../scenes/holed-cylinder-grasp.toml");
    let config = ServerConfig::from_scene(&path).unwrap();
    assert!(
        config.servo.scripted.is_some(),
        "the grasp has scripted fingers"
    );
    let stage = config.physics().unwrap();
    let DeviceChoice::Simulated(p) = &config.device else {
        panic!("the grasp scene uses the simulated device");
    };
    let device = SimulatedDevice::new(p.clone()).unwrap();
    let stats = Arc::new(ServoStats::default());
    let sink = CountingSink {
        frames: 0,
        max_regions: 0,
        tool_count: 0,
    };
    let mut servo = Servo::new(
        config.servo.clone(),
        device,
        stage,
        sink,
        Arc::clone(&stats),
    )
    .unwrap();
    servo.start().unwrap();
    let mut clock = MockClock::new(1_000_000_000);
    // Warm-up: 0.5 s, before the first contact (0.85 s).
    let _ = run_loop(&mut servo, &mut clock, &LoopControl::new(500));
    // (run_loop ramps the force out at its end; the next run ramps it back in.)

    let control = LoopControl::new(2000);
    ARMED.with(|a| a.set(true));
    let end = run_loop(&mut servo, &mut clock, &control);
    ARMED.with(|a| a.set(false));
    let allocs = ALLOCS.with(Cell::get);
    let bytes = BYTES.with(Cell::get);
    let (_device, sink) = servo.stop_into_parts();
    assert!(end.ticks >= 2000 && end.ramped_to_zero);
    assert_eq!(sink.tool_count, 3, "three tools on the wire");
    assert_eq!(sink.max_regions, 3, "all three fingers touched");
    assert!(stats.max_force() > 0.1, "the thumb really pressed");
    assert_eq!(
        (allocs, bytes),
        (0, 0),
        "heap allocations on the servo thread during {} ticks",
        end.ticks
    );
}

/// The fault paths allocate nothing either: the default ring through the fault-injecting
/// driver with a window of every device fault kind (NaN, infinity, frozen, jump, read error,
/// write error - which switches the output off and back on -, a deadline-miss burst and a
/// 0.3 s stall, both on the mock clock; `scheduler-stop` needs a device-clocked driver) inside
/// the armed 6000 ticks: latching, ramping out,
/// recovering and ramping back in, all counted.
#[test]
fn servo_loop_makes_no_heap_allocation_through_every_device_fault() {
    use haptic_server::device::faulty::{Delay, FaultInjecting, FaultWindow};
    let config = ServerConfig::default_scene();
    let stage = config.physics().unwrap();
    let DeviceChoice::Simulated(p) = &config.device else {
        panic!("the default scene uses the simulated device");
    };
    let schedule: Vec<FaultWindow> = [
        "nan@1600..1700",
        "inf@2000..2100",
        "frozen@2400..2500",
        "jump@2800..2900",
        "read-error@3200..3300",
        "write-error@3600..3700",
        "deadline-miss@4000..4100",
        "stall@4500",
    ]
    .iter()
    .map(|s| s.parse().unwrap())
    .collect();
    let mut clock = MockClock::new(1_000_000_000);
    let device = FaultInjecting::new(
        SimulatedDevice::new(p.clone()).unwrap(),
        &schedule,
        1_000_000,
        Delay::Mock(clock.handle()),
    );
    let stats = Arc::new(ServoStats::default());
    let mut servo = Servo::new(
        config.servo.clone(),
        device,
        stage,
        haptic_server::ipc::DiscardSink,
        Arc::clone(&stats),
    )
    .unwrap();
    servo.start().unwrap();
    let _ = run_loop(&mut servo, &mut clock, &LoopControl::new(1500));
    let control = LoopControl::new(6000);
    ARMED.with(|a| a.set(true));
    let end = run_loop(&mut servo, &mut clock, &control);
    ARMED.with(|a| a.set(false));
    let allocs = ALLOCS.with(Cell::get);
    let bytes = BYTES.with(Cell::get);
    let device = servo.stop();
    assert!(end.ticks >= 6000 && end.ramped_to_zero);
    assert!(
        device.injected_ticks() >= 700,
        "{}",
        device.injected_ticks()
    );
    let bits = stats.fault_bits.load(Ordering::Relaxed);
    for bit in [
        wire_bridge::faults::DEVICE_NON_FINITE_READING,
        wire_bridge::faults::SERVO_FROZEN_READING,
        wire_bridge::faults::SERVO_POSITION_JUMP,
        wire_bridge::faults::DEVICE_IO_ERROR,
        wire_bridge::faults::SERVO_WRITE_FAILED,
        wire_bridge::faults::SERVO_OVERRUN,
        wire_bridge::faults::SERVO_STALLED,
    ] {
        assert_ne!(
            bits & bit,
            0,
            "{} never happened",
            wire_bridge::faults::describe(bit)
        );
    }
    assert_eq!(
        (allocs, bytes),
        (0, 0),
        "heap allocations on the servo thread during {} faulty ticks",
        end.ticks
    );
}
