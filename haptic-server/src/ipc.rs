//! Publishing from the servo thread: the per-tick `anchors` and `device` topics.
//!
//! The supervisor creates every service at start-up (`supervisor.rs`); the servo thread opens
//! `anchors` and `device` on its own node (iceoryx2 `ipc` ports are `!Send`, so they are made
//! on the thread that uses them) and publishes with `send_copy` into a loaned shared-memory
//! chunk: no heap allocation, no blocking (safe overflow), no logging.
use iceoryx2::node::Node;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::prelude::ipc;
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
                cause: format!("{e:?}"),
            })?;
        let device = d
            .publisher_builder()
            .create()
            .map_err(|e| SinkOpenError::Publisher {
                service: "device",
                cause: format!("{e:?}"),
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
