//! Zero heap allocations after start (DESIGN.md, The servo tick; STYLE.md §5.2).
//!
//! A counting global allocator, armed only on the test's own thread, counts every
//! `alloc`/`realloc` while 10 000 ticks (plus the force ramp-down) of the full servo loop run:
//! simulated PHANTOM with the default press-hold-release (6 presses, so contact regions form,
//! rebuild and release), the beam-skeleton model of the paper's ring, and real iceoryx2
//! publishers with a connected subscriber, under the mock clock. It lives in its own test
//! binary so no other test shares the allocator.
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use deform_core::mesh::generators::{RingParameters, ring};
use deform_core::model::ModelParameters;
use haptic_server::config::ServerConfig;
use haptic_server::device::{SimulatedDevice, SimulatedParameters};
use haptic_server::ipc::IpcSink;
use haptic_server::rt::stats::ServoStats;
use haptic_server::rt::{LoopControl, MockClock, Servo, run_loop};
use haptic_server::skeleton::ModelStage;
use iceoryx2::prelude::*;
use shm_protocol::service;
use shm_protocol::{AnchorFrame, DeviceFrame, ServiceNames};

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
    let sink = IpcSink::open(&node, &names).unwrap();
    let stats = Arc::new(ServoStats::default());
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

    // Warm-up: one full press cycle (region formation, first connection to the subscriber).
    let _ = run_loop(&mut servo, &mut clock, &LoopControl::new(1500));
    let received_before = drain(&subscriber);
    assert!(received_before > 0, "the subscriber is connected");

    let control = LoopControl::new(10_000);
    ARMED.with(|a| a.set(true));
    let end = run_loop(&mut servo, &mut clock, &control);
    ARMED.with(|a| a.set(false));

    let allocs = ALLOCS.load(Ordering::Relaxed);
    let bytes = BYTES.load(Ordering::Relaxed);
    assert!(end.ticks >= 10_000, "ran {} ticks", end.ticks);
    assert!(end.ramped_to_zero);
    assert!(stats.max_force() > 0.1, "the probe really pressed");
    assert!(drain(&subscriber) > 0, "frames were really published");
    assert_eq!(
        (allocs, bytes),
        (0, 0),
        "heap allocations during {} ticks",
        end.ticks
    );
}

fn drain(s: &iceoryx2::port::subscriber::Subscriber<ipc::Service, AnchorFrame, ()>) -> usize {
    let mut n = 0;
    while let Ok(Some(_)) = s.receive() {
        n += 1;
    }
    n
}
