//! Reading the worker's `mesh` topic.
use std::time::{Duration, Instant};

use iceoryx2::prelude::*;
use shm_protocol::{MeshHeader, ServiceNames, service};

use crate::until;

/// One received mesh sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshSample {
    /// The worker's mesh sequence number.
    pub sequence: u64,
    /// Publish time \[ns, `CLOCK_MONOTONIC`\].
    pub publish_ns: u64,
    /// Device time of the anchor frame it was interpolated from \[ns\].
    pub device_ns: u64,
    /// Sequence number of that anchor frame.
    pub anchor_sequence: u64,
    /// Vertices in the sample.
    pub vertices: usize,
    /// Largest |x - rest| over the vertices \[m\]; NaN when the vertex count is not the rest
    /// shape's.
    pub max_displacement_m: f64,
}

/// Collects `count` mesh samples published after `after_ns` (older ones are the history
/// sample of an earlier worker), or panics after `within`. Every sample's header is checked
/// and its payload length matches its vertex count.
///
/// # Panics
///
/// On a timeout, a bad header or a payload of the wrong length.
pub fn collect_mesh(
    node: &Node<ipc::Service>,
    names: &ServiceNames,
    rest: &[[f64; 3]],
    count: usize,
    within: Duration,
    after_ns: u64,
) -> Vec<MeshSample> {
    let deadline = Instant::now() + within;
    let svc = until(deadline, "the mesh service", || {
        service::open_mesh(node, names).ok()
    });
    let sub = svc.subscriber_builder().create().expect("mesh subscriber");
    let mut got = Vec::new();
    while got.len() < count {
        assert!(
            Instant::now() < deadline,
            "only {} of {count} mesh samples",
            got.len()
        );
        while let Some(s) = sub.receive().expect("receive mesh") {
            let h: MeshHeader = *s.user_header();
            h.header
                .check::<MeshHeader>(None)
                .expect("a valid mesh header");
            if h.header.publish_time_ns <= after_ns {
                continue;
            }
            let n = h.vertex_count as usize;
            assert_eq!(s.payload().len(), 3 * n, "payload of {n} vertices");
            let max = if n == rest.len() {
                s.payload()
                    .chunks_exact(3)
                    .zip(rest)
                    .map(|(x, r)| {
                        (0..3)
                            .map(|i| (f64::from(x[i]) - r[i]).powi(2))
                            .sum::<f64>()
                            .sqrt()
                    })
                    .fold(0.0, f64::max)
            } else {
                f64::NAN
            };
            assert!(
                n != rest.len() || max.is_finite(),
                "non-finite vertex in mesh {}",
                h.header.sequence
            );
            got.push(MeshSample {
                sequence: h.header.sequence,
                publish_ns: h.header.publish_time_ns,
                device_ns: h.header.device_time_ns,
                anchor_sequence: h.anchor_sequence,
                vertices: n,
                max_displacement_m: max,
            });
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    got
}
