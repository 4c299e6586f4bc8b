//! A simulated publisher of the server's topics, for tests of the worker and the inspector
//! that must not depend on the real haptic server (`haptic-server run` is what production
//! and the system tests use).
//!
//! [`SimulatedServer`] creates `scene`, `anchors`, `device` and `telemetry` under its
//! namespace with shm-protocol's typed helpers (so QoS and attributes are the real ones), and
//! on its own thread publishes the snapshot once (re-offering the history to late
//! subscribers every 10 ms) plus one anchor and one device frame per tick and a telemetry
//! frame every 100 ticks. The motion is a scripted press:
//!
//! ```text
//! depth(t)  = d_max * (1 - cos(2 pi t / T)) / 2          T = 1 s, t from the first tick
//! contact   = outermost +x vertex, normal = its vertex normal, radius 4 mm
//! U_j(t)    = -depth(t) * 0.3 * n_contact                 every anchor, for a visible shape
//! ```
//!
//! Time stamps are real `CLOCK_MONOTONIC` \[ns\]; sequence numbers start at 0.
//!
//! Compiled only with the `testing` feature (tests enable it through their dev-dependency).
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::prelude::*;
use shm_protocol::service;
use shm_protocol::{
    AnchorFrame, ContactRegion, DeviceFrame, Header, SceneHeader, SceneSnapshot, ServiceNames,
    TelemetryFrame,
};

use crate::clock::monotonic_ns;

/// How the simulated server behaves.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulatedServerParameters {
    /// Namespace of the topics.
    pub names: ServiceNames,
    /// The scene it serves.
    pub snapshot: SceneSnapshot,
    /// Tick rate \[Hz\]. Default in [`SimulatedServerParameters::new`]: 1000.
    pub rate_hz: f64,
    /// Largest press depth \[m\]. Default 3 mm.
    pub max_depth_m: f64,
}

impl SimulatedServerParameters {
    /// 1 kHz, 3 mm press.
    pub fn new(names: ServiceNames, snapshot: SceneSnapshot) -> Self {
        Self {
            names,
            snapshot,
            rate_hz: 1000.0,
            max_depth_m: 0.003,
        }
    }
}

/// Why the simulated server could not start.
#[derive(Debug, thiserror::Error)]
pub enum SimulatedServerError {
    /// A service or port could not be made, or the snapshot not encoded. Fix: see the message
    /// (a unique prefix per test avoids clashes).
    #[error("simulated server: {0}")]
    Setup(String),
}

/// A running simulated server; stops (and removes its services) on drop.
#[derive(Debug)]
pub struct SimulatedServer {
    stop: Arc<AtomicBool>,
    ticks: Arc<AtomicU64>,
    handle: Option<JoinHandle<()>>,
}

impl SimulatedServer {
    /// Creates the services and starts publishing; returns once the services exist.
    ///
    /// # Errors
    ///
    /// [`SimulatedServerError`].
    pub fn start(p: SimulatedServerParameters) -> Result<Self, SimulatedServerError> {
        let stop = Arc::new(AtomicBool::new(false));
        let ticks = Arc::new(AtomicU64::new(0));
        let (tx, rx) = std::sync::mpsc::channel::<Result<(), String>>();
        let (s2, t2) = (stop.clone(), ticks.clone());
        let handle = std::thread::spawn(move || {
            if let Err(e) = serve(&p, &s2, &t2, &tx) {
                let _ = tx.send(Err(e));
            }
        });
        match rx.recv_timeout(Duration::from_secs(30)) {
            Ok(Ok(())) => Ok(Self {
                stop,
                ticks,
                handle: Some(handle),
            }),
            Ok(Err(e)) => Err(SimulatedServerError::Setup(e)),
            Err(_) => Err(SimulatedServerError::Setup(
                "the publisher thread did not start within 30 s".to_owned(),
            )),
        }
    }

    /// Ticks published so far.
    pub fn ticks(&self) -> u64 {
        self.ticks.load(Ordering::Relaxed)
    }
}

impl Drop for SimulatedServer {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}

fn e<E: core::fmt::Debug>(what: &str) -> impl FnOnce(E) -> String + '_ {
    move |err| format!("{what}: {err:?}")
}

/// The contact vertex of the scripted press: the outermost vertex along +x.
pub fn press_vertex(s: &SceneSnapshot) -> usize {
    s.positions
        .iter()
        .enumerate()
        .fold(
            (0, f64::MIN),
            |b, (i, p)| if p[0] > b.1 { (i, p[0]) } else { b },
        )
        .0
}

fn serve(
    p: &SimulatedServerParameters,
    stop: &AtomicBool,
    ticks: &AtomicU64,
    ready: &std::sync::mpsc::Sender<Result<(), String>>,
) -> Result<(), String> {
    let node = NodeBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(e("node"))?;
    let scene_svc = service::create_scene(&node, &p.names).map_err(e("scene"))?;
    let anchors_svc = service::create::<_, AnchorFrame>(&node, &p.names).map_err(e("anchors"))?;
    let device_svc = service::create::<_, DeviceFrame>(&node, &p.names).map_err(e("device"))?;
    let tele_svc = service::create::<_, TelemetryFrame>(&node, &p.names).map_err(e("telemetry"))?;
    let (blob, hash) = p.snapshot.encode().map_err(e("encode"))?;
    let scene_pub = scene_svc
        .publisher_builder()
        .initial_max_slice_len(blob.len())
        .create()
        .map_err(e("scene publisher"))?;
    let anchors_pub = anchors_svc
        .publisher_builder()
        .create()
        .map_err(e("anchors publisher"))?;
    let device_pub = device_svc
        .publisher_builder()
        .create()
        .map_err(e("device publisher"))?;
    let tele_pub = tele_svc
        .publisher_builder()
        .create()
        .map_err(e("telemetry publisher"))?;
    let mut scene = scene_pub
        .loan_slice_uninit(blob.len())
        .map_err(e("scene loan"))?;
    *scene.user_header_mut() = SceneHeader {
        header: Header {
            publish_time_ns: monotonic_ns(),
            ..Header::for_payload::<SceneHeader>(hash)
        },
        blob_len: blob.len() as u64,
    };
    scene
        .write_from_slice(&blob)
        .send()
        .map_err(e("scene send"))?;
    let _ = ready.send(Ok(()));

    let v = press_vertex(&p.snapshot);
    let x = p.snapshot.positions[v];
    let n = vertex_normal(&p.snapshot, v);
    let period = Duration::from_secs_f64(1.0 / p.rate_hz);
    let start = Instant::now();
    let mut next = start;
    let mut seq = 0u64;
    let mut anchors = AnchorFrame {
        header: Header::for_payload::<AnchorFrame>(hash),
        anchor_count: p.snapshot.anchors.len() as u32,
        contact_count: 1,
        ..AnchorFrame::default()
    };
    let mut device = DeviceFrame {
        header: Header::for_payload::<DeviceFrame>(hash),
        tool_count: 1,
        forces_enabled: 1,
        ..DeviceFrame::default()
    };
    let mut tele = TelemetryFrame {
        header: Header::for_payload::<TelemetryFrame>(hash),
        rate_hz: p.rate_hz,
        ..TelemetryFrame::default()
    };
    while !stop.load(Ordering::Relaxed) {
        let t_dev = monotonic_ns();
        let t = (Instant::now() - start).as_secs_f64();
        let depth = p.max_depth_m * 0.5 * (1.0 - (2.0 * core::f64::consts::PI * t).cos());
        for d in anchors
            .displacement
            .iter_mut()
            .take(p.snapshot.anchors.len())
        {
            *d = [
                -0.3 * depth * n[0],
                -0.3 * depth * n[1],
                -0.3 * depth * n[2],
            ];
        }
        let k = 300.0; // N/m, for a plausible force
        anchors.contacts[0] = ContactRegion {
            id: 1,
            point: x,
            normal: n,
            depth,
            area: 5e-5,
            radius: 0.004,
            force: [-k * depth * n[0], -k * depth * n[1], -k * depth * n[2]],
            ..ContactRegion::default()
        };
        for (j, f) in anchors
            .force
            .iter_mut()
            .take(p.snapshot.anchors.len())
            .enumerate()
        {
            *f = [0.1 * depth * k * (j as f64 + 1.0), 0.0, 0.0];
        }
        anchors.header.sequence = seq;
        anchors.header.device_time_ns = t_dev;
        device.header.sequence = seq;
        device.header.device_time_ns = t_dev;
        device.position = [
            x[0] - depth * n[0],
            x[1] - depth * n[1],
            x[2] - depth * n[2],
        ];
        device.tool_positions[0] = device.position;
        device.commanded_force = [k * depth * n[0], k * depth * n[1], k * depth * n[2]];
        let now = monotonic_ns();
        anchors.header.publish_time_ns = now;
        device.header.publish_time_ns = now;
        anchors_pub.send_copy(anchors).map_err(e("anchors send"))?;
        device_pub.send_copy(device).map_err(e("device send"))?;
        if seq.is_multiple_of(10) {
            // Late subscribers of the scene get the history sample on the next connection
            // update (iceoryx2 delivers history on send or update_connections).
            let _ = scene_pub.update_connections();
        }
        if seq.is_multiple_of(100) {
            tele.header.sequence = seq / 100;
            tele.header.device_time_ns = t_dev;
            tele.header.publish_time_ns = monotonic_ns();
            tele.ticks = seq + 1;
            tele.achieved_rate_hz = (seq + 1) as f64 / t.max(1e-9);
            tele_pub.send_copy(tele).map_err(e("telemetry send"))?;
        }
        seq += 1;
        ticks.store(seq, Ordering::Relaxed);
        next += period;
        let now = Instant::now();
        if next > now {
            std::thread::sleep(next - now);
        } else {
            next = now;
        }
    }
    Ok(())
}

/// Area-weighted vertex normal of `v` from the snapshot's triangles (outward for a mesh
/// wound counter-clockwise seen from outside).
fn vertex_normal(s: &SceneSnapshot, v: usize) -> [f64; 3] {
    let mut acc = [0.0; 3];
    for t in &s.triangles {
        if !t.contains(&(v as u32)) {
            continue;
        }
        let [a, b, c] = t.map(|i| s.positions[i as usize]);
        let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let w = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
        acc[0] += u[1] * w[2] - u[2] * w[1];
        acc[1] += u[2] * w[0] - u[0] * w[2];
        acc[2] += u[0] * w[1] - u[1] * w[0];
    }
    let l = (acc[0] * acc[0] + acc[1] * acc[1] + acc[2] * acc[2]).sqrt();
    if l > 0.0 {
        acc.map(|x| x / l)
    } else {
        [1.0, 0.0, 0.0]
    }
}
