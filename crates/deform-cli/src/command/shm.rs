//! What the inspector subcommands share: the iceoryx2 node, opening a topic with errors a
//! user can act on (exit code 1, a bad name 2), the clock, and the JSON form of every payload.
use std::time::{Duration, Instant};

use anyhow::Result;
use iceoryx2::node::Node;
use iceoryx2::prelude::{NodeBuilder, SignalHandlingMode, ipc};
use serde_json::{Value, json};
use shm_protocol::record::{RecordedAnchors, RecordedDevice, RecordedTelemetry};
use shm_protocol::service::ServiceOpenError;
use shm_protocol::{
    AnchorFrame, DeviceFrame, Header, MeshHeader, SceneSnapshot, ServiceNames, TelemetryFrame,
    Topic,
};

use super::{InputError, NoSuchTopic, RuntimeError};
use crate::cli::{NamespaceArgs, TopicArg};

/// The service type of the inspector (single-threaded; tokio is not needed for polling).
pub type S = ipc::Service;

impl From<TopicArg> for Topic {
    fn from(t: TopicArg) -> Self {
        match t {
            TopicArg::Anchors => Topic::Anchors,
            TopicArg::Device => Topic::Device,
            TopicArg::Telemetry => Topic::Telemetry,
            TopicArg::Scene => Topic::Scene,
            TopicArg::Mesh => Topic::Mesh,
        }
    }
}

/// A node of the inspector; iceoryx2's own signal handler is off (SIGINT ends the process).
pub fn node() -> Result<Node<S>> {
    iceoryx2::prelude::set_log_level_from_env_or(iceoryx2::prelude::LogLevel::Error);
    NodeBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<S>()
        .map_err(|e| {
            anyhow::anyhow!(
                "could not create an iceoryx2 node: {e:?}; check /dev/shm and /tmp/iceoryx2"
            )
        })
}

/// The namespace of the arguments (bad names are input errors).
pub fn names(ns: &NamespaceArgs) -> Result<ServiceNames> {
    ServiceNames::new(&ns.prefix, &ns.scene).map_err(|e| InputError(e.to_string()).into())
}

/// Maps an open error to a message the user can act on: "no such topic" ([`NoSuchTopic`]) and
/// a protocol or QoS mismatch ([`RuntimeError`]) exit 1, a bad name ([`InputError`]) 2.
pub fn open_error(e: ServiceOpenError, names: &ServiceNames) -> anyhow::Error {
    match e {
        ServiceOpenError::NotFound { service } => NoSuchTopic(format!(
            "no such topic {service:?}; is haptic-server running with --prefix {} --scene-name {}? (`deform topics` lists what exists)",
            names.prefix(),
            names.scene()
        ))
        .into(),
        e @ (ServiceOpenError::ProtocolMismatch { .. } | ServiceOpenError::QosMismatch { .. }) => {
            RuntimeError(e.to_string()).into()
        }
        e @ ServiceOpenError::InvalidName { .. } => InputError(e.to_string()).into(),
        e => e.into(),
    }
}

/// `CLOCK_MONOTONIC` \[ns\] (the time base of every header): the workspace's one clock.
pub use wire_bridge::clock::monotonic_ns as now_ns;

/// Prints a progress line on stderr at most once per second, when progress lines are wanted
/// ([`progress_enabled`](super::progress_enabled): stderr is a terminal, or `-v`).
#[derive(Debug)]
pub struct Progress {
    what: &'static str,
    next: Instant,
    enabled: bool,
}

impl Progress {
    /// First line after one second.
    pub fn new(what: &'static str) -> Self {
        Self {
            what,
            next: Instant::now() + Duration::from_secs(1),
            enabled: super::progress_enabled(),
        }
    }

    /// Prints `message()` if a second has passed since the last line.
    pub fn tick(&mut self, message: impl FnOnce() -> String) {
        if self.enabled && Instant::now() >= self.next {
            eprintln!("deform {}: {}", self.what, message());
            self.next += Duration::from_secs(1);
        }
    }
}

/// The header as JSON.
pub fn header_json(h: &Header) -> Value {
    json!({
        "protocol_version": h.protocol_version,
        "flags": h.flags,
        "scene_hash": format!("{:#018x}", h.scene_hash),
        "sequence": h.sequence,
        "device_time_ns": h.device_time_ns,
        "publish_time_ns": h.publish_time_ns,
    })
}

/// An anchor frame as JSON, arrays cut to the valid counts.
pub fn anchors_json(f: &AnchorFrame) -> Value {
    let mut r = serde_json::to_value(RecordedAnchors::from(f)).unwrap_or(Value::Null);
    let na = (f.anchor_count as usize).min(f.displacement.len());
    let nc = (f.contact_count as usize).min(f.contacts.len());
    if let Value::Object(m) = &mut r {
        m.insert("header".into(), header_json(&f.header));
        for (key, n) in [("displacement", na), ("force", na), ("contacts", nc)] {
            if let Some(Value::Array(a)) = m.get_mut(key) {
                a.truncate(n);
            }
        }
    }
    r
}

/// A device frame as JSON, tool positions cut to the valid count.
pub fn device_json(f: &DeviceFrame) -> Value {
    let mut r = serde_json::to_value(RecordedDevice::from(f)).unwrap_or(Value::Null);
    if let Value::Object(m) = &mut r {
        m.insert("header".into(), header_json(&f.header));
        if let Some(Value::Array(a)) = m.get_mut("tool_positions") {
            a.truncate(f.tool_count as usize);
        }
    }
    r
}

/// A telemetry frame as JSON (the histogram buckets are left out; `lateness_ns` holds its
/// p50/p99/p99.9/max).
pub fn telemetry_json(f: &TelemetryFrame) -> Value {
    let mut r = serde_json::to_value(RecordedTelemetry::from(f)).unwrap_or(Value::Null);
    if let Value::Object(m) = &mut r {
        m.insert("header".into(), header_json(&f.header));
        let _ = m.remove("lateness_buckets");
    }
    r
}

/// A scene snapshot as JSON: counts and metadata, not the arrays.
pub fn scene_json(h: &Header, blob: &[u8]) -> Value {
    match SceneSnapshot::decode(blob, h.scene_hash) {
        Ok(s) => json!({
            "header": header_json(h),
            "name": s.name,
            "vertices": s.positions.len(),
            "triangles": s.triangles.len(),
            "anchors": s.anchors.len(),
            "support_vertices": s.support.iter().filter(|x| **x).count(),
            "hole_vertices": s.surface.iter().filter(|x| **x == 1).count(),
            "effects": s.effects,
            "rate_hz": s.rate_hz,
            "parameters": s.parameters,
            "blob_bytes": blob.len(),
        }),
        Err(e) => json!({ "header": header_json(h), "error": e.to_string() }),
    }
}

/// A mesh sample as JSON: header, counts, bounding box \[m\].
pub fn mesh_json(h: &MeshHeader, positions: &[f32]) -> Value {
    let mut lo = [f32::INFINITY; 3];
    let mut hi = [f32::NEG_INFINITY; 3];
    for v in positions.chunks_exact(3) {
        for i in 0..3 {
            lo[i] = lo[i].min(v[i]);
            hi[i] = hi[i].max(v[i]);
        }
    }
    json!({
        "header": header_json(&h.header),
        "vertex_count": h.vertex_count,
        "anchor_sequence": h.anchor_sequence,
        "bbox_min": lo,
        "bbox_max": hi,
    })
}

type Sub<P, H> = iceoryx2::port::subscriber::Subscriber<S, P, H>;
type Factory<P, H> = iceoryx2::service::port_factory::publish_subscribe::PortFactory<S, P, H>;

/// A subscriber on any one of our topics (with its service handle, held for the port's
/// lifetime).
#[allow(dead_code)] // the service handles are held, not read
enum Port {
    /// `anchors`.
    Anchors(Factory<AnchorFrame, ()>, Sub<AnchorFrame, ()>),
    /// `device`.
    Device(Factory<DeviceFrame, ()>, Sub<DeviceFrame, ()>),
    /// `telemetry`.
    Telemetry(Factory<TelemetryFrame, ()>, Sub<TelemetryFrame, ()>),
    /// `scene`.
    Scene(
        Factory<[u8], shm_protocol::SceneHeader>,
        Sub<[u8], shm_protocol::SceneHeader>,
    ),
    /// `mesh`.
    Mesh(Factory<[f32], MeshHeader>, Sub<[f32], MeshHeader>),
}

/// A subscriber on one topic that validates every sample: one of another protocol or layout,
/// a scene blob over [`MAX_SCENE_BLOB_BYTES`](shm_protocol::MAX_SCENE_BLOB_BYTES) or
/// disagreeing with its `blob_len`, a mesh over
/// [`MAX_MESH_FLOATS`](shm_protocol::MAX_MESH_FLOATS) or disagreeing with its `vertex_count` is
/// skipped (never copied), counted, and reported once on stderr.
pub struct TopicReader {
    port: Port,
    command: &'static str,
    service: String,
    rejected: std::cell::Cell<u64>,
}

/// An owned copy of one received sample.
#[derive(Debug, Clone)]
pub enum AnySample {
    /// `anchors`.
    Anchors(Box<AnchorFrame>),
    /// `device`.
    Device(Box<DeviceFrame>),
    /// `telemetry`.
    Telemetry(Box<TelemetryFrame>),
    /// `scene`: header and blob.
    Scene(Header, Vec<u8>),
    /// `mesh`: header and positions.
    Mesh(MeshHeader, Vec<f32>),
}

impl AnySample {
    /// The common header.
    pub fn header(&self) -> &Header {
        match self {
            AnySample::Anchors(f) => &f.header,
            AnySample::Device(f) => &f.header,
            AnySample::Telemetry(f) => &f.header,
            AnySample::Scene(h, _) => h,
            AnySample::Mesh(h, _) => &h.header,
        }
    }

    /// The decoded sample as JSON.
    pub fn to_json(&self) -> Value {
        match self {
            AnySample::Anchors(f) => anchors_json(f),
            AnySample::Device(f) => device_json(f),
            AnySample::Telemetry(f) => telemetry_json(f),
            AnySample::Scene(h, b) => scene_json(h, b),
            AnySample::Mesh(h, p) => mesh_json(h, p),
        }
    }

    /// One human-readable line.
    pub fn text(&self) -> String {
        let h = self.header();
        let head = format!("seq {:>8}  t_dev {:>16} ns", h.sequence, h.device_time_ns);
        let norm = |v: &[f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        match self {
            AnySample::Anchors(f) => {
                let n = (f.anchor_count as usize).min(f.displacement.len());
                let umax = f.displacement[..n].iter().map(norm).fold(0.0, f64::max);
                let c = (f.contact_count as usize).min(f.contacts.len());
                let depth = f.contacts[..c].iter().map(|r| r.depth).fold(0.0, f64::max);
                let force: f64 = f.contacts[..c].iter().map(|r| norm(&r.force)).sum();
                format!(
                    "{head}  anchors {n}  max |U| {:.3} mm  regions {c}  max depth {:.3} mm  |F| {force:.3} N  faults {}",
                    umax * 1e3,
                    depth * 1e3,
                    wire_bridge::faults::describe(f.faults)
                )
            }
            AnySample::Device(f) => format!(
                "{head}  position [{:.4}, {:.4}, {:.4}] m  force [{:.3}, {:.3}, {:.3}] N  buttons {:#x}  enabled {}  faults {}",
                f.position[0],
                f.position[1],
                f.position[2],
                f.commanded_force[0],
                f.commanded_force[1],
                f.commanded_force[2],
                f.buttons,
                f.forces_enabled,
                wire_bridge::faults::describe(f.faults)
            ),
            AnySample::Telemetry(f) => format!(
                "{head}  ticks {}  rate {:.1} Hz (of {:.0})  overruns {}  lateness p50 {} p99 {} max {} us  faults {}",
                f.ticks,
                f.achieved_rate_hz,
                f.rate_hz,
                f.overruns,
                f.lateness_ns[0] / 1000,
                f.lateness_ns[1] / 1000,
                f.lateness_ns[3] / 1000,
                f.fault_ticks
            ),
            AnySample::Scene(h, b) => match SceneSnapshot::decode(b, h.scene_hash) {
                Ok(s) => format!(
                    "{head}  scene {:?}  {} vertices  {} triangles  {} anchors  effects {}",
                    s.name,
                    s.positions.len(),
                    s.triangles.len(),
                    s.anchors.len(),
                    s.effects.join(",")
                ),
                Err(e) => format!("{head}  undecodable scene: {e}"),
            },
            AnySample::Mesh(h, _) => format!(
                "{head}  {} vertices  from anchor frame {}",
                h.vertex_count, h.anchor_sequence
            ),
        }
    }

    /// The recording form.
    pub fn to_recorded(&self) -> shm_protocol::record::RecordedSample {
        use shm_protocol::record::RecordedSample as R;
        match self {
            AnySample::Anchors(f) => R::Anchors(f.as_ref().into()),
            AnySample::Device(f) => R::Device(f.as_ref().into()),
            AnySample::Telemetry(f) => R::Telemetry(f.as_ref().into()),
            AnySample::Scene(h, b) => R::Scene {
                header: h.into(),
                blob: b.clone(),
            },
            AnySample::Mesh(h, p) => R::Mesh {
                header: (&h.header).into(),
                anchor_sequence: h.anchor_sequence,
                positions: p.clone(),
            },
        }
    }
}

/// Every subscriber slot of a topic is taken (the message names the topic and the fix).
#[derive(Debug)]
pub struct SlotsTaken(pub String);

impl core::fmt::Display for SlotsTaken {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for SlotsTaken {}

/// How often a reader waiting for a free subscriber slot tries again.
const SLOT_RETRY: std::time::Duration = std::time::Duration::from_millis(50);

impl TopicReader {
    /// [`open`](Self::open), waiting up to `wait` for a free subscriber slot when every slot
    /// of the topic is taken by other readers: said once on stderr ("waiting up to ..."), then
    /// retried every 50 ms; after `wait` the same one-line error as `open`. Any other error
    /// is returned at once.
    ///
    /// # Errors
    ///
    /// As [`open`](Self::open).
    pub fn open_waiting(
        node: &Node<S>,
        names: &ServiceNames,
        topic: Topic,
        command: &'static str,
        wait: std::time::Duration,
    ) -> Result<Self> {
        let deadline = std::time::Instant::now() + wait;
        let mut said = false;
        loop {
            match Self::open(node, names, topic, command) {
                Err(e) if e.downcast_ref::<SlotsTaken>().is_some() => {
                    if std::time::Instant::now() >= deadline {
                        return Err(RuntimeError(e.to_string()).into());
                    }
                    if !said {
                        said = true;
                        eprintln!(
                            "deform {command}: every subscriber slot of {} is taken by other readers; waiting up to {:.1} s for one to free",
                            names.name(topic),
                            wait.as_secs_f64()
                        );
                    }
                    std::thread::sleep(SLOT_RETRY.min(deadline - std::time::Instant::now()));
                }
                r => return r,
            }
        }
    }

    /// Opens `topic` and subscribes (a late subscriber gets the newest sample as history);
    /// `command` names the subcommand in the one-time rejection note.
    ///
    /// # Errors
    ///
    /// No such topic, protocol mismatch, iceoryx2 failures; every subscriber
    /// slot taken ([`SlotsTaken`], which [`open_waiting`](Self::open_waiting) waits out).
    pub fn open(
        node: &Node<S>,
        names: &ServiceNames,
        topic: Topic,
        command: &'static str,
    ) -> Result<Self> {
        use shm_protocol::service as svc;
        let err = |e| open_error(e, names);
        let sub_err = |e: &iceoryx2::port::subscriber::SubscriberCreateError| -> anyhow::Error {
            use iceoryx2::port::subscriber::SubscriberCreateError as E;
            match e {
                E::ExceedsMaxSupportedSubscribers => SlotsTaken(format!(
                    "every subscriber slot of {} is taken by other readers; stop an idle one (`deform topics` shows the counts) and try again",
                    names.name(topic)
                ))
                .into(),
                e => anyhow::anyhow!("could not subscribe to {}: {e:?}", names.name(topic)),
            }
        };
        let port = match topic {
            Topic::Anchors => {
                let f = svc::open::<S, AnchorFrame>(node, names).map_err(err)?;
                let s = f.subscriber_builder().create().map_err(|e| sub_err(&e))?;
                Port::Anchors(f, s)
            }
            Topic::Device => {
                let f = svc::open::<S, DeviceFrame>(node, names).map_err(err)?;
                let s = f.subscriber_builder().create().map_err(|e| sub_err(&e))?;
                Port::Device(f, s)
            }
            Topic::Telemetry => {
                let f = svc::open::<S, TelemetryFrame>(node, names).map_err(err)?;
                let s = f.subscriber_builder().create().map_err(|e| sub_err(&e))?;
                Port::Telemetry(f, s)
            }
            Topic::Scene => {
                let f = svc::open_scene::<S>(node, names).map_err(err)?;
                let s = f.subscriber_builder().create().map_err(|e| sub_err(&e))?;
                Port::Scene(f, s)
            }
            Topic::Mesh => {
                let f = svc::open_mesh::<S>(node, names).map_err(err)?;
                let s = f.subscriber_builder().create().map_err(|e| sub_err(&e))?;
                Port::Mesh(f, s)
            }
        };
        Ok(Self {
            port,
            command,
            service: names.name(topic),
            rejected: std::cell::Cell::new(0),
        })
    }

    /// Samples skipped so far (wrong protocol or layout, too large, inconsistent lengths,
    /// values out of their physical range: `shm_protocol::range`).
    pub fn rejected(&self) -> u64 {
        self.rejected.get()
    }

    fn reject(&self, why: &str) {
        let n = self.rejected.get() + 1;
        self.rejected.set(n);
        if n == 1 {
            eprintln!(
                "deform {}: skipping a sample on {}: {why} (such samples are counted and skipped; said once)",
                self.command, self.service
            );
        }
    }

    /// The next valid sample, if any; invalid ones before it are skipped and counted
    /// ([`TopicReader`]).
    ///
    /// # Errors
    ///
    /// iceoryx2 receive failures.
    pub fn receive(&self) -> Result<Option<AnySample>> {
        use shm_protocol::{MAX_MESH_FLOATS, MAX_SCENE_BLOB_BYTES, SceneHeader};
        let rx = |e: &dyn core::fmt::Debug| anyhow::anyhow!("receive failed: {e:?}");
        loop {
            let got = match &self.port {
                Port::Anchors(_, s) => match s.receive().map_err(|e| rx(&e))? {
                    None => return Ok(None),
                    Some(x) => x
                        .payload()
                        .header
                        .check::<AnchorFrame>(None)
                        .map_err(|e| e.to_string())
                        .and_then(|()| {
                            shm_protocol::range::check_anchors(x.payload())
                                .map_err(|e| format!("out of range: {e}"))
                        })
                        .map(|()| AnySample::Anchors(Box::new(*x.payload()))),
                },
                Port::Device(_, s) => match s.receive().map_err(|e| rx(&e))? {
                    None => return Ok(None),
                    Some(x) => x
                        .payload()
                        .header
                        .check::<DeviceFrame>(None)
                        .map_err(|e| e.to_string())
                        .and_then(|()| {
                            shm_protocol::range::check_device(x.payload())
                                .map_err(|e| format!("out of range: {e}"))
                        })
                        .map(|()| AnySample::Device(Box::new(*x.payload()))),
                },
                Port::Telemetry(_, s) => match s.receive().map_err(|e| rx(&e))? {
                    None => return Ok(None),
                    Some(x) => x
                        .payload()
                        .header
                        .check::<TelemetryFrame>(None)
                        .map_err(|e| e.to_string())
                        .and_then(|()| {
                            shm_protocol::range::check_telemetry(x.payload())
                                .map_err(|e| format!("out of range: {e}"))
                        })
                        .map(|()| AnySample::Telemetry(Box::new(*x.payload()))),
                },
                Port::Scene(_, s) => match s.receive().map_err(|e| rx(&e))? {
                    None => return Ok(None),
                    Some(x) => {
                        let h = *x.user_header();
                        let len = x.payload().len();
                        match h.header.check::<SceneHeader>(None) {
                            Err(e) => Err(e.to_string()),
                            Ok(()) if len > MAX_SCENE_BLOB_BYTES => Err(format!(
                                "a scene blob of {len} bytes (at most {MAX_SCENE_BLOB_BYTES})"
                            )),
                            Ok(()) if h.blob_len != len as u64 => Err(format!(
                                "the header says {} blob bytes, the sample holds {len}",
                                h.blob_len
                            )),
                            Ok(()) => Ok(AnySample::Scene(h.header, x.payload().to_vec())),
                        }
                    }
                },
                Port::Mesh(_, s) => match s.receive().map_err(|e| rx(&e))? {
                    None => return Ok(None),
                    Some(x) => {
                        let h = *x.user_header();
                        let len = x.payload().len();
                        match h.header.check::<MeshHeader>(None) {
                            Err(e) => Err(e.to_string()),
                            Ok(()) if len > MAX_MESH_FLOATS => Err(format!(
                                "a mesh of {len} coordinates (at most {MAX_MESH_FLOATS})"
                            )),
                            Ok(()) if h.vertex_count as usize * 3 != len => Err(format!(
                                "the header says {} vertices, the sample holds {len} coordinates",
                                h.vertex_count
                            )),
                            Ok(()) => Ok(AnySample::Mesh(h, x.payload().to_vec())),
                        }
                    }
                },
            };
            match got {
                Ok(sample) => return Ok(Some(sample)),
                Err(why) => self.reject(&why),
            }
        }
    }
}
