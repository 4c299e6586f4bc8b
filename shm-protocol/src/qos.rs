//! Every QoS setting of every topic, in one place. Creator and opener apply the same
//! values, so a peer built with other settings fails to open with a clear error instead of
//! silently getting another behaviour.
//!
//! ```text
//! topic      history  sub buffer  max pub  max sub  max nodes  overflow
//! anchors    1        128         2        8        16         safe (overwrite oldest)
//! device     1        128         2        8        16         safe
//! telemetry  1        16          2        8        16         safe
//! scene      1        2           2        8        16         safe
//! mesh       1        4           2        8        16         safe
//! ```
//!
//! Reasons:
//! - history 1 everywhere: a late joiner gets the newest sample at once (for `scene` this is
//!   how a worker started after the server reconstructs the scene);
//! - a 128-sample subscriber buffer on the per-tick topics is 128 ms of slack at 1 kHz, so a
//!   reader polling at 10-60 Hz (the `deform stats` counter, the system tests) sees every
//!   sample; the mesh worker only drains to the newest;
//! - safe overflow: the servo thread never waits on a slow reader - the oldest sample in that
//!   reader's buffer is overwritten;
//! - 2 publishers: one live server plus one restarted server whose dead predecessor has not
//!   been cleaned up yet;
//! - 8 subscribers: worker, inspector, recorder and tests with room to spare (each costs
//!   `buffer x payload` of shared memory, 5 MiB in total for `anchors`).

use crate::names::Topic;

/// The QoS of one topic.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Qos {
    /// Samples kept for late joiners.
    pub history: usize,
    /// Per-subscriber buffer \[samples\].
    pub subscriber_max_buffer: usize,
    /// Samples a subscriber may hold borrowed at once.
    pub subscriber_max_borrowed: usize,
    /// Maximum publishers.
    pub max_publishers: usize,
    /// Maximum subscribers.
    pub max_subscribers: usize,
    /// Maximum nodes that may open the service.
    pub max_nodes: usize,
    /// Overwrite the oldest sample when a subscriber's buffer is full (never block).
    pub safe_overflow: bool,
}

impl Qos {
    /// The QoS of `topic` (see the module table).
    pub const fn of(topic: Topic) -> Qos {
        let base = Qos {
            history: 1,
            subscriber_max_buffer: 128,
            subscriber_max_borrowed: 2,
            max_publishers: 2,
            max_subscribers: 8,
            max_nodes: 16,
            safe_overflow: true,
        };
        match topic {
            Topic::Anchors | Topic::Device => base,
            Topic::Telemetry => Qos {
                subscriber_max_buffer: 16,
                ..base
            },
            Topic::Scene => Qos {
                subscriber_max_buffer: 2,
                ..base
            },
            Topic::Mesh => Qos {
                subscriber_max_buffer: 4,
                ..base
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn history_fits_in_every_buffer() {
        // iceoryx2 refuses history > buffer without safe overflow; we want it to hold anyway.
        for t in Topic::ALL {
            let q = Qos::of(t);
            assert!(q.history <= q.subscriber_max_buffer, "{t:?}");
            assert!(q.safe_overflow, "{t:?} must never block the servo thread");
        }
    }
}
