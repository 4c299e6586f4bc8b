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

/// What [`assert_mesh_follows`] measured, for the report.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshPacing {
    /// Rate of the anchor frames behind the meshes on the device clock \[Hz\].
    pub anchor_rate_hz: f64,
    /// Mesh rate on the wall clock over the last `window` meshes \[Hz\].
    pub mesh_rate_hz: f64,
}

/// Checks a worker's meshes against its server without trusting the wall clock:
///
/// - order: the worker's sequence rises and each mesh comes from a newer anchor frame;
/// - the device clock: the anchor frames behind the meshes came no faster than `server_hz`
///   (their sequence numbers against their device times, [`crate::assert_paced`] with
///   `server_slack`);
/// - the worker never runs ahead of its ticker: over the last `window` meshes at least
///   `window / 1.5` periods of `fps` pass (a first mesh late by up to a third of the window
///   still passes; a slow machine only makes the span longer).
///
/// # Panics
///
/// When one of these fails, or with fewer than `window + 1` meshes.
pub fn assert_mesh_follows(
    frames: &[MeshSample],
    server_hz: f64,
    server_slack: Duration,
    fps: f64,
    window: usize,
) -> MeshPacing {
    assert!(
        frames.len() > window,
        "{} meshes for a window of {window}",
        frames.len()
    );
    for w in frames.windows(2) {
        assert!(
            w[1].sequence > w[0].sequence && w[1].anchor_sequence > w[0].anchor_sequence,
            "each mesh comes from a newer anchor frame: {:?} then {:?}",
            w[0],
            w[1]
        );
    }
    let anchors: Vec<(u64, u64)> = frames
        .iter()
        .map(|f| (f.anchor_sequence, f.device_ns))
        .collect();
    let anchor_rate_hz = crate::assert_paced(
        "anchor frames behind the meshes",
        &anchors,
        server_hz,
        server_slack,
    );
    let tail = &frames[frames.len() - 1 - window..];
    let span_s = (tail[window].publish_ns - tail[0].publish_ns) as f64 * 1e-9;
    let mesh_rate_hz = window as f64 / span_s;
    assert!(
        mesh_rate_hz <= 1.5 * fps,
        "meshes at {mesh_rate_hz:.2} Hz over the last {window}, above {fps} fps"
    );
    MeshPacing {
        anchor_rate_hz,
        mesh_rate_hz,
    }
}
