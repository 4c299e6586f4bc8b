//! Publishing the per-tick `anchors` and `device` topics.
//!
//! ```text
//! servo thread --HandoffSink::publish (wait-free SPSC push, 64 frames)--> publisher thread
//!   publisher thread: pop every frame, loan + send on iceoryx2 (IpcSink), poll every 250 us
//! ```
//!
//! Why a hand-off and not loan + send on the servo thread: iceoryx2 0.10 allocates a small
//! shared state on the heap for every loaned sample (`ChunkMutSharedState::new`, 48 B; the
//! zero-allocation test measured 2 allocations per tick with direct publishing). The servo
//! thread must not allocate, so it pushes the finished frames into a fixed-capacity lock-free
//! queue (`iceoryx2_bb_lock_free::spsc::queue`, preallocated) and a non-RT publisher thread
//! does the loan + send. Every frame is sent (nothing is coalesced); if the queue is full the
//! frame is dropped and counted. The cost is up to one poll interval of extra latency.
//!
//! [`IpcSink`] (direct loan + send) remains for callers that accept the allocation (benches).
//! The services are created by the supervisor at start-up; iceoryx2 `ipc` ports are `!Send`,
//! so the publishers are made on the thread that uses them.
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use iceoryx2::node::Node;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::prelude::ipc;
use iceoryx2_bb_lock_free::spsc::queue::{Consumer, Producer, Queue};
use shm_protocol::service::{self, FixedService, ServiceOpenError};
use shm_protocol::{AnchorFrame, DeviceFrame, ServiceNames};

/// Where a tick's frames go.
pub trait TickSink {
    /// Publishes both frames; returns false if either could not be sent (counted, never
    /// fatal). Must not allocate or block.
    fn publish(&mut self, anchors: &AnchorFrame, device: &DeviceFrame) -> bool;
}

/// A sink that drops the frames: for benchmarks of the compute part of the tick only, and
/// for the allocation test's control run. (Not a "null device": the device is always real
/// or simulated.)
#[derive(Debug, Clone, Copy, Default)]
pub struct DiscardSink;

impl TickSink for DiscardSink {
    fn publish(&mut self, _anchors: &AnchorFrame, _device: &DeviceFrame) -> bool {
        true
    }
}

/// Why the servo thread could not open its publishers.
#[derive(Debug, thiserror::Error)]
pub enum SinkOpenError {
    /// A service could not be opened. Fix: see the inner error (the supervisor must have
    /// created it first).
    #[error(transparent)]
    Open(#[from] ServiceOpenError),
    /// The publisher port could not be created (too many publishers, shared memory).
    /// Fix: stop other servers of this scene or raise `max_publishers` in `shm_protocol::qos`.
    #[error("could not create a publisher on {service}: {cause}")]
    Publisher {
        /// Topic.
        service: &'static str,
        /// iceoryx2's error.
        cause: String,
    },
}

/// The servo thread's iceoryx2 publishers.
pub struct IpcSink {
    anchors: Publisher<ipc::Service, AnchorFrame, ()>,
    device: Publisher<ipc::Service, DeviceFrame, ()>,
    _anchors_service: FixedService<ipc::Service, AnchorFrame>,
    _device_service: FixedService<ipc::Service, DeviceFrame>,
}

impl core::fmt::Debug for IpcSink {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str("IpcSink")
    }
}

impl IpcSink {
    /// Opens `anchors` and `device` under `names` on `node` and creates one publisher each.
    ///
    /// # Errors
    ///
    /// [`SinkOpenError`].
    pub fn open(node: &Node<ipc::Service>, names: &ServiceNames) -> Result<Self, SinkOpenError> {
        let a = service::open::<_, AnchorFrame>(node, names)?;
        let d = service::open::<_, DeviceFrame>(node, names)?;
        let anchors = a
            .publisher_builder()
            .create()
            .map_err(|e| SinkOpenError::Publisher {
                service: "anchors",
                cause: format!("{e:?}"), // rt-ok: setup of the publisher thread
            })?;
        let device = d
            .publisher_builder()
            .create()
            .map_err(|e| SinkOpenError::Publisher {
                service: "device",
                cause: format!("{e:?}"), // rt-ok: setup of the publisher thread
            })?;
        Ok(Self {
            anchors,
            device,
            _anchors_service: a,
            _device_service: d,
        })
    }
}

impl TickSink for IpcSink {
    fn publish(&mut self, anchors: &AnchorFrame, device: &DeviceFrame) -> bool {
        let a = self.anchors.send_copy(*anchors).is_ok();
        let d = self.device.send_copy(*device).is_ok();
        a && d
    }
}

/// Capacity of the servo -> publisher queue \[frames\]: 64 ms of slack at 1 kHz against a
/// 250 us poll, and 350 KiB of preallocated frames.
pub const HANDOFF_CAPACITY: usize = 64;

/// One tick's frames.
pub type FramePair = (AnchorFrame, DeviceFrame);

/// The servo -> publisher queue (allocate it once, e.g. in a `Box`, before the threads start).
pub type FrameQueue = Queue<FramePair, HANDOFF_CAPACITY>;

/// A new queue on the heap.
pub fn frame_queue() -> Box<FrameQueue> {
    Box::new(FrameQueue::new()) // rt-ok: allocated once before the threads start
}

/// The servo thread's end of the hand-off: a wait-free push, no allocation, no syscall.
pub struct HandoffSink<'q> {
    producer: Producer<'q, FramePair, HANDOFF_CAPACITY>,
}

impl core::fmt::Debug for HandoffSink<'_> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str("HandoffSink")
    }
}

impl<'q> HandoffSink<'q> {
    /// The producer end of `queue`, or `None` if it was already taken.
    pub fn new(queue: &'q FrameQueue) -> Option<Self> {
        Some(Self {
            producer: queue.acquire_producer()?,
        })
    }
}

impl TickSink for HandoffSink<'_> {
    fn publish(&mut self, anchors: &AnchorFrame, device: &DeviceFrame) -> bool {
        self.producer.push(&(*anchors, *device))
    }
}

/// Poll interval of the publisher thread.
pub const PUBLISH_POLL: Duration = Duration::from_micros(250);

/// The publisher thread's loop: sends every queued frame through `sink` until `stop` is set
/// and the queue is drained. Returns the number of frame pairs sent and failed.
pub fn run_publisher(
    consumer: &mut Consumer<'_, FramePair, HANDOFF_CAPACITY>,
    sink: &mut IpcSink,
    stop: &AtomicBool,
) -> (u64, u64) {
    run_publisher_with(consumer, sink, stop, None)
}

/// [`run_publisher`] that panics once `panic_after` frames were handled (fault injection:
/// `--inject-fault panic-publisher@N`); `None` never panics.
pub fn run_publisher_with(
    consumer: &mut Consumer<'_, FramePair, HANDOFF_CAPACITY>,
    sink: &mut IpcSink,
    stop: &AtomicBool,
    panic_after: Option<u64>,
) -> (u64, u64) {
    let (mut sent, mut failed) = (0u64, 0u64);
    loop {
        let stopping = stop.load(Ordering::Acquire);
        let mut any = false;
        while let Some((a, d)) = consumer.pop() {
            if panic_after.is_some_and(|n| sent + failed >= n) {
                panic!("fault injection: publisher panic");
            }
            any = true;
            if sink.publish(&a, &d) {
                sent += 1;
            } else {
                failed += 1;
            }
        }
        if stopping && !any {
            return (sent, failed);
        }
        std::thread::sleep(PUBLISH_POLL);
    }
}
