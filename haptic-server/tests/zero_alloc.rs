//! Zero heap allocations after start (DESIGN.md, The servo tick; STYLE.md §5.2).
//!
//! A counting global allocator, armed only on the test's own thread, counts every
//! `alloc`/`realloc` while 10 000 ticks (plus the force ramp-down) of the full servo loop run:
//! simulated PHANTOM with the default press-hold-release (6 presses, so contact regions form,
//! rebuild and release), the beam-skeleton model of the paper's ring, and the production
//! publishing path - the wait-free hand-off queue drained by a publisher thread into real
//! iceoryx2 services with a connected subscriber - under the mock clock. Only the servo
//! thread (this test's thread) is armed: the publisher thread's iceoryx2 loans allocate 48 B
//! per sample inside iceoryx2 0.10 (see `ipc.rs`), which is why it is not the servo thread.
//! It lives in its own test binary so no other test shares the allocator.
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use deform_core::mesh::generators::{RingParameters, ring};
use deform_core::model::ModelParameters;
use haptic_server::config::ServerConfig;
use haptic_server::device::{SimulatedDevice, SimulatedParameters};
use haptic_server::ipc::{HandoffSink, IpcSink, frame_queue, run_publisher};
use haptic_server::rt::stats::ServoStats;
use haptic_server::rt::{LoopControl, MockClock, Servo, run_loop};
use haptic_server::skeleton::ModelStage;
use iceoryx2::prelude::*;
use shm_protocol::service;
use shm_protocol::{AnchorFrame, DeviceFrame, ServiceNames};
use std::sync::atomic::AtomicBool;

struct Counting;

static ALLOCS: AtomicU64 = AtomicU64::new(0);
static BYTES: AtomicU64 = AtomicU64::new(0);

thread_local! {
    static ARMED: Cell<bool> = const { Cell::new(false) };
}

fn armed() -> bool {
    ARMED.try_with(Cell::get).unwrap_or(false)
}

// SAFETY: forwards to the system allocator unchanged; only counts.
#[allow(unsafe_code)]
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if armed() {
            let _ = ALLOCS.fetch_add(1, Ordering::Relaxed);
            let _ = BYTES.fetch_add(layout.size() as u64, Ordering::Relaxed);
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
            let _ = ALLOCS.fetch_add(1, Ordering::Relaxed);
            let _ = BYTES.fetch_add(layout.size() as u64, Ordering::Relaxed);
        }
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if armed() {
            let _ = ALLOCS.fetch_add(1, Ordering::Relaxed);
            let _ = BYTES.fetch_add(new_size as u64, Ordering::Relaxed);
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

    let object = ring(&RingParameters::default()).unwrap();
    let stage = ModelStage::new(object, &ModelParameters::default(), 1).unwrap();
    let device = SimulatedDevice::new(SimulatedParameters {
        noise_std_m: 1e-5,
        ..Default::default()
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
            ServerConfig::default_ring().servo,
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
        let allocs = ALLOCS.load(Ordering::Relaxed);
        let bytes = BYTES.load(Ordering::Relaxed);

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
