//! The payloads' raw `#[repr(C)]` bytes and the schema text that describes them.
//!
//! Every payload is padding-free (each field starts where the previous one ends; the tests
//! check each offset against `core::mem::offset_of!` and the sum against `size_of`), so its
//! memory image on a little-endian machine is its fields written back to back in declaration
//! order, little-endian. [`encode_anchors`] and friends write exactly that image without
//! `unsafe`, and the `decode_*` functions read it back (refusing a wrong length).
//!
//! That image is also the ROS 1 serialisation of the message definition [`TypeLayout::schema`]
//! prints (fixed-size arrays carry no length prefix in ROS 1), so the three fixed-size topics
//! are `ros1` channels with `ros1msg` schemas: Foxglove Studio and the `mcap` Python package
//! (with `mcap-ros1-support`) decode them without any code from this project. The scene and
//! mesh samples end in a variable-length payload whose length sits in a `u64` / `u32` header
//! field, which ROS 1 cannot express; their channels use the encoding [`RAW_ENCODING`] with
//! the same kind of schema text (schema encoding [`RAW_SCHEMA_ENCODING`]), so a tool lists
//! them and a reader finds the layout in the file.
//!
//! ```text
//! topic      bytes of one MCAP message                         channel encoding
//! anchors    AnchorFrame image (4 800 bytes)                    ros1
//! device     DeviceFrame image (384 bytes)                      ros1
//! telemetry  TelemetryFrame image (1 256 bytes)                 ros1
//! scene      SceneHeader image (56 bytes) + the bincode blob    beamskel.repr_c
//! mesh       MeshHeader image (64 bytes) + 3*n f32 (LE) [m]     beamskel.repr_c
//! ```
use core::fmt::Write as _;
use core::mem::{align_of, offset_of, size_of};

use crate::payload::{
    AnchorFrame, ContactRegion, DeviceFrame, HISTOGRAM_BUCKETS, Header, MAX_ANCHORS, MAX_CONTACTS,
    MAX_TOOLS, MeshHeader, SceneHeader, TelemetryFrame, WireLayout,
};

/// Message encoding of the scene and mesh channels: a `#[repr(C)]` header image followed by
/// its variable payload (module docs).
pub const RAW_ENCODING: &str = "beamskel.repr_c";
/// Schema encoding of the scene and mesh channels: the text of [`TypeLayout::schema`].
pub const RAW_SCHEMA_ENCODING: &str = "beamskel.layout";

/// One field of a payload.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FieldLayout {
    /// Field name, as in the Rust type.
    pub name: &'static str,
    /// ROS 1 type of one element (`uint32`, `float64`, `beamskel/Vec3`, ...).
    pub ty: &'static str,
    /// Elements of a fixed-size array; 0 for a scalar.
    pub count: usize,
    /// Byte offset in the struct.
    pub offset: usize,
    /// Bytes of the whole field.
    pub size: usize,
    /// Unit or meaning, for the schema's comments.
    pub note: &'static str,
}

/// The layout of one payload type (or of a nested type).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TypeLayout {
    /// iceoryx2 type name (`beamskel.AnchorFrame.v1`), or the nested type's name.
    pub type_name: &'static str,
    /// ROS 1 name of the type (`beamskel/AnchorFrame`).
    pub ros_name: &'static str,
    /// `size_of` the type.
    pub size: usize,
    /// `align_of` the type.
    pub align: usize,
    /// [`WireLayout::LAYOUT_HASH`]; 0 for a nested type.
    pub layout_hash: u64,
    /// The fields in declaration (= memory) order.
    pub fields: &'static [FieldLayout],
    /// What follows the struct in a message (scene, mesh), if anything.
    pub tail: Option<&'static str>,
}

const fn f(
    name: &'static str,
    ty: &'static str,
    count: usize,
    offset: usize,
    size: usize,
    note: &'static str,
) -> FieldLayout {
    FieldLayout {
        name,
        ty,
        count,
        offset,
        size,
        note,
    }
}

const VEC3: usize = 24;

/// `[f64; 3]` as a ROS 1 message (x, y, z).
pub const VEC3_LAYOUT: TypeLayout = TypeLayout {
    type_name: "[f64; 3]",
    ros_name: "beamskel/Vec3",
    size: VEC3,
    align: 8,
    layout_hash: 0,
    fields: &[
        f("x", "float64", 0, 0, 8, ""),
        f("y", "float64", 0, 8, 8, ""),
        f("z", "float64", 0, 16, 8, ""),
    ],
    tail: None,
};

/// [`Header`].
pub const HEADER_LAYOUT: TypeLayout = TypeLayout {
    type_name: "beamskel.Header.v1",
    ros_name: "beamskel/WireHeader",
    size: size_of::<Header>(),
    align: align_of::<Header>(),
    layout_hash: 0,
    fields: &[
        f(
            "protocol_version",
            "uint32",
            0,
            offset_of!(Header, protocol_version),
            4,
            "PROTOCOL_VERSION of the writer",
        ),
        f(
            "flags",
            "uint32",
            0,
            offset_of!(Header, flags),
            4,
            "bit 0: a non-finite number was replaced by 0",
        ),
        f(
            "layout_hash",
            "uint64",
            0,
            offset_of!(Header, layout_hash),
            8,
            "FNV-1a of the payload's layout",
        ),
        f(
            "scene_hash",
            "uint64",
            0,
            offset_of!(Header, scene_hash),
            8,
            "FNV-1a of the scene snapshot blob",
        ),
        f(
            "sequence",
            "uint64",
            0,
            offset_of!(Header, sequence),
            8,
            "per-publisher counter from 0",
        ),
        f(
            "device_time_ns",
            "uint64",
            0,
            offset_of!(Header, device_time_ns),
            8,
            "CLOCK_MONOTONIC [ns] of the device read",
        ),
        f(
            "publish_time_ns",
            "uint64",
            0,
            offset_of!(Header, publish_time_ns),
            8,
            "CLOCK_MONOTONIC [ns] just before sending",
        ),
    ],
    tail: None,
};

/// [`ContactRegion`].
pub const CONTACT_LAYOUT: TypeLayout = TypeLayout {
    type_name: "beamskel.ContactRegion.v1",
    ros_name: "beamskel/ContactRegion",
    size: size_of::<ContactRegion>(),
    align: align_of::<ContactRegion>(),
    layout_hash: 0,
    fields: &[
        f(
            "id",
            "uint32",
            0,
            offset_of!(ContactRegion, id),
            4,
            "region id",
        ),
        f(
            "tool",
            "uint16",
            0,
            offset_of!(ContactRegion, tool),
            2,
            "tool index",
        ),
        f(
            "rebuilt",
            "uint8",
            0,
            offset_of!(ContactRegion, rebuilt),
            1,
            "1 = skeleton rebuilt this tick",
        ),
        f(
            "reserved",
            "uint8",
            0,
            offset_of!(ContactRegion, reserved),
            1,
            "0",
        ),
        f(
            "point",
            "beamskel/Vec3",
            0,
            offset_of!(ContactRegion, point),
            VEC3,
            "contact point [m]",
        ),
        f(
            "normal",
            "beamskel/Vec3",
            0,
            offset_of!(ContactRegion, normal),
            VEC3,
            "outward unit normal",
        ),
        f(
            "depth",
            "float64",
            0,
            offset_of!(ContactRegion, depth),
            8,
            "penetration depth [m]",
        ),
        f(
            "area",
            "float64",
            0,
            offset_of!(ContactRegion, area),
            8,
            "contact area [m^2]",
        ),
        f(
            "radius",
            "float64",
            0,
            offset_of!(ContactRegion, radius),
            8,
            "contact radius [m]",
        ),
        f(
            "force",
            "beamskel/Vec3",
            0,
            offset_of!(ContactRegion, force),
            VEC3,
            "force on the object [N]",
        ),
    ],
    tail: None,
};

/// [`AnchorFrame`].
pub const ANCHORS_LAYOUT: TypeLayout = TypeLayout {
    type_name: AnchorFrame::TYPE_NAME,
    ros_name: "beamskel/AnchorFrame",
    size: size_of::<AnchorFrame>(),
    align: align_of::<AnchorFrame>(),
    layout_hash: AnchorFrame::LAYOUT_HASH,
    fields: &[
        f(
            "header",
            "beamskel/WireHeader",
            0,
            offset_of!(AnchorFrame, header),
            size_of::<Header>(),
            "common header",
        ),
        f(
            "anchor_count",
            "uint32",
            0,
            offset_of!(AnchorFrame, anchor_count),
            4,
            "valid entries of displacement and force",
        ),
        f(
            "contact_count",
            "uint32",
            0,
            offset_of!(AnchorFrame, contact_count),
            4,
            "valid entries of contacts",
        ),
        f(
            "faults",
            "uint32",
            0,
            offset_of!(AnchorFrame, faults),
            4,
            "model fault bits (0 = none)",
        ),
        f(
            "reserved",
            "uint32",
            0,
            offset_of!(AnchorFrame, reserved),
            4,
            "0",
        ),
        f(
            "displacement",
            "beamskel/Vec3",
            MAX_ANCHORS,
            offset_of!(AnchorFrame, displacement),
            MAX_ANCHORS * VEC3,
            "anchor displacement [m]",
        ),
        f(
            "force",
            "beamskel/Vec3",
            MAX_ANCHORS,
            offset_of!(AnchorFrame, force),
            MAX_ANCHORS * VEC3,
            "beam force at each anchor [N]",
        ),
        f(
            "contacts",
            "beamskel/ContactRegion",
            MAX_CONTACTS,
            offset_of!(AnchorFrame, contacts),
            MAX_CONTACTS * size_of::<ContactRegion>(),
            "contact regions in formation order",
        ),
    ],
    tail: None,
};

/// [`DeviceFrame`].
pub const DEVICE_LAYOUT: TypeLayout = TypeLayout {
    type_name: DeviceFrame::TYPE_NAME,
    ros_name: "beamskel/DeviceFrame",
    size: size_of::<DeviceFrame>(),
    align: align_of::<DeviceFrame>(),
    layout_hash: DeviceFrame::LAYOUT_HASH,
    fields: &[
        f(
            "header",
            "beamskel/WireHeader",
            0,
            offset_of!(DeviceFrame, header),
            size_of::<Header>(),
            "common header",
        ),
        f(
            "tool_count",
            "uint32",
            0,
            offset_of!(DeviceFrame, tool_count),
            4,
            "valid entries of tool_positions",
        ),
        f(
            "buttons",
            "uint32",
            0,
            offset_of!(DeviceFrame, buttons),
            4,
            "bit i = button i pressed",
        ),
        f(
            "forces_enabled",
            "uint32",
            0,
            offset_of!(DeviceFrame, forces_enabled),
            4,
            "1 = force output on",
        ),
        f(
            "faults",
            "uint32",
            0,
            offset_of!(DeviceFrame, faults),
            4,
            "device fault bits (0 = none)",
        ),
        f(
            "position",
            "beamskel/Vec3",
            0,
            offset_of!(DeviceFrame, position),
            VEC3,
            "end-effector position, world [m]",
        ),
        f(
            "orientation",
            "float64",
            4,
            offset_of!(DeviceFrame, orientation),
            32,
            "unit quaternion [x, y, z, w]",
        ),
        f(
            "velocity",
            "beamskel/Vec3",
            0,
            offset_of!(DeviceFrame, velocity),
            VEC3,
            "velocity [m/s]",
        ),
        f(
            "commanded_force",
            "beamskel/Vec3",
            0,
            offset_of!(DeviceFrame, commanded_force),
            VEC3,
            "force written, after the limiter [N]",
        ),
        f(
            "commanded_torque",
            "beamskel/Vec3",
            0,
            offset_of!(DeviceFrame, commanded_torque),
            VEC3,
            "torque written [N m]",
        ),
        f(
            "tool_positions",
            "beamskel/Vec3",
            MAX_TOOLS,
            offset_of!(DeviceFrame, tool_positions),
            MAX_TOOLS * VEC3,
            "tool positions [m]",
        ),
    ],
    tail: None,
};

/// [`TelemetryFrame`].
pub const TELEMETRY_LAYOUT: TypeLayout = TypeLayout {
    type_name: TelemetryFrame::TYPE_NAME,
    ros_name: "beamskel/TelemetryFrame",
    size: size_of::<TelemetryFrame>(),
    align: align_of::<TelemetryFrame>(),
    layout_hash: TelemetryFrame::LAYOUT_HASH,
    fields: &[
        f(
            "header",
            "beamskel/WireHeader",
            0,
            offset_of!(TelemetryFrame, header),
            size_of::<Header>(),
            "common header",
        ),
        f(
            "ticks",
            "uint64",
            0,
            offset_of!(TelemetryFrame, ticks),
            8,
            "ticks since start",
        ),
        f(
            "overruns",
            "uint64",
            0,
            offset_of!(TelemetryFrame, overruns),
            8,
            "ticks late by more than a period",
        ),
        f(
            "fault_ticks",
            "uint64",
            0,
            offset_of!(TelemetryFrame, fault_ticks),
            8,
            "ticks with a fault bit",
        ),
        f(
            "fault_bits",
            "uint32",
            0,
            offset_of!(TelemetryFrame, fault_bits),
            4,
            "OR of every fault bit",
        ),
        f(
            "rt_granted",
            "uint32",
            0,
            offset_of!(TelemetryFrame, rt_granted),
            4,
            "bit 0 SCHED_FIFO, 1 mlockall, 2 affinity",
        ),
        f(
            "rate_hz",
            "float64",
            0,
            offset_of!(TelemetryFrame, rate_hz),
            8,
            "configured rate [Hz]",
        ),
        f(
            "achieved_rate_hz",
            "float64",
            0,
            offset_of!(TelemetryFrame, achieved_rate_hz),
            8,
            "achieved rate [Hz]",
        ),
        f(
            "max_force_n",
            "float64",
            0,
            offset_of!(TelemetryFrame, max_force_n),
            8,
            "largest force written [N]",
        ),
        f(
            "lateness_ns",
            "uint64",
            4,
            offset_of!(TelemetryFrame, lateness_ns),
            32,
            "lateness p50 p99 p99.9 max [ns]",
        ),
        f(
            "period_ns",
            "uint64",
            4,
            offset_of!(TelemetryFrame, period_ns),
            32,
            "period p50 p99 p99.9 max [ns]",
        ),
        f(
            "lateness_buckets",
            "uint64",
            HISTOGRAM_BUCKETS,
            offset_of!(TelemetryFrame, lateness_buckets),
            HISTOGRAM_BUCKETS * 8,
            "lateness histogram counts",
        ),
    ],
    tail: None,
};

/// [`SceneHeader`] and its blob.
pub const SCENE_LAYOUT: TypeLayout = TypeLayout {
    type_name: SceneHeader::TYPE_NAME,
    ros_name: "beamskel/SceneHeader",
    size: size_of::<SceneHeader>(),
    align: align_of::<SceneHeader>(),
    layout_hash: SceneHeader::LAYOUT_HASH,
    fields: &[
        f(
            "header",
            "beamskel/WireHeader",
            0,
            offset_of!(SceneHeader, header),
            size_of::<Header>(),
            "common header; scene_hash = FNV-1a of the blob",
        ),
        f(
            "blob_len",
            "uint64",
            0,
            offset_of!(SceneHeader, blob_len),
            8,
            "bytes of the blob that follows",
        ),
    ],
    tail: Some("uint8[blob_len] blob  # the bincode 2 SceneSnapshot (shm_protocol::scene)"),
};

/// [`MeshHeader`] and its positions.
pub const MESH_LAYOUT: TypeLayout = TypeLayout {
    type_name: MeshHeader::TYPE_NAME,
    ros_name: "beamskel/MeshHeader",
    size: size_of::<MeshHeader>(),
    align: align_of::<MeshHeader>(),
    layout_hash: MeshHeader::LAYOUT_HASH,
    fields: &[
        f(
            "header",
            "beamskel/WireHeader",
            0,
            offset_of!(MeshHeader, header),
            size_of::<Header>(),
            "common header",
        ),
        f(
            "vertex_count",
            "uint32",
            0,
            offset_of!(MeshHeader, vertex_count),
            4,
            "vertices that follow",
        ),
        f(
            "reserved",
            "uint32",
            0,
            offset_of!(MeshHeader, reserved),
            4,
            "0",
        ),
        f(
            "anchor_sequence",
            "uint64",
            0,
            offset_of!(MeshHeader, anchor_sequence),
            8,
            "sequence of the anchor frame interpolated",
        ),
    ],
    tail: Some("float32[3*vertex_count] positions  # deformed x0 y0 z0 x1 ... [m], little-endian"),
};

/// The layout of each topic's payload, in [`Topic::ALL`](crate::Topic::ALL) order.
pub const TOPIC_LAYOUTS: [TypeLayout; 5] = [
    ANCHORS_LAYOUT,
    DEVICE_LAYOUT,
    TELEMETRY_LAYOUT,
    SCENE_LAYOUT,
    MESH_LAYOUT,
];

impl TypeLayout {
    /// The layout of `topic`'s payload.
    pub fn of(topic: crate::Topic) -> &'static TypeLayout {
        match topic {
            crate::Topic::Anchors => &ANCHORS_LAYOUT,
            crate::Topic::Device => &DEVICE_LAYOUT,
            crate::Topic::Telemetry => &TELEMETRY_LAYOUT,
            crate::Topic::Scene => &SCENE_LAYOUT,
            crate::Topic::Mesh => &MESH_LAYOUT,
        }
    }

    /// Whether a message is exactly this struct (ROS 1-decodable), with no variable tail.
    pub fn is_fixed(&self) -> bool {
        self.tail.is_none()
    }

    fn body(&self, out: &mut String) {
        for fl in self.fields {
            let ty = if fl.count > 0 {
                format!("{}[{}]", fl.ty, fl.count)
            } else {
                fl.ty.to_owned()
            };
            let _ = writeln!(
                out,
                "{ty} {}  # offset {}, {} bytes{}{}",
                fl.name,
                fl.offset,
                fl.size,
                if fl.note.is_empty() { "" } else { ": " },
                fl.note
            );
        }
    }

    /// The schema text: a ROS 1 message definition of the struct, every field commented with
    /// its offset, size and unit, then the nested types (`MSG:` sections), then (scene, mesh)
    /// the variable tail as a comment-like last line.
    pub fn schema(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "# {}: #[repr(C)], {} bytes, align {}, no padding, little-endian; layout hash {:#018x}",
            self.type_name, self.size, self.align, self.layout_hash
        );
        let _ = writeln!(
            s,
            "# a message is the struct's memory image{}",
            if self.is_fixed() {
                " (= its ROS 1 serialisation: fixed arrays carry no length prefix)"
            } else {
                ", then the tail below (not ROS 1: the length is a header field)"
            }
        );
        self.body(&mut s);
        if let Some(tail) = self.tail {
            let _ = writeln!(s, "# tail: {tail}");
        }
        let mut nested = vec![&HEADER_LAYOUT];
        if self.fields.iter().any(|f| f.ty == CONTACT_LAYOUT.ros_name) {
            nested.push(&CONTACT_LAYOUT);
        }
        if self.fields.iter().any(|f| f.ty == VEC3_LAYOUT.ros_name) || nested.len() > 1 {
            nested.push(&VEC3_LAYOUT);
        }
        for n in nested {
            s.push_str(
                "================================================================================\n",
            );
            let _ = writeln!(s, "MSG: {}", n.ros_name);
            n.body(&mut s);
        }
        s
    }
}

/// Little-endian writer of a struct image.
struct Out(Vec<u8>);

impl Out {
    fn with_capacity(n: usize) -> Self {
        Self(Vec::with_capacity(n))
    }
    fn u8(&mut self, v: u8) {
        self.0.push(v);
    }
    fn u16(&mut self, v: u16) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn u32(&mut self, v: u32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f64s(&mut self, v: &[f64]) {
        for x in v {
            self.f64(*x);
        }
    }
    fn header(&mut self, h: &Header) {
        self.u32(h.protocol_version);
        self.u32(h.flags);
        self.u64(h.layout_hash);
        self.u64(h.scene_hash);
        self.u64(h.sequence);
        self.u64(h.device_time_ns);
        self.u64(h.publish_time_ns);
    }
}

/// Little-endian reader of a struct image; every read is bounds-checked (`None` past the end).
struct In<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> In<'a> {
    fn take<const N: usize>(&mut self) -> Option<[u8; N]> {
        let end = self.at.checked_add(N)?;
        let b = self.bytes.get(self.at..end)?;
        self.at = end;
        b.try_into().ok()
    }
    fn u8(&mut self) -> Option<u8> {
        self.take::<1>().map(|b| b[0])
    }
    fn u16(&mut self) -> Option<u16> {
        self.take().map(u16::from_le_bytes)
    }
    fn u32(&mut self) -> Option<u32> {
        self.take().map(u32::from_le_bytes)
    }
    fn u64(&mut self) -> Option<u64> {
        self.take().map(u64::from_le_bytes)
    }
    fn f64(&mut self) -> Option<f64> {
        self.take().map(f64::from_le_bytes)
    }
    fn f64s<const N: usize>(&mut self) -> Option<[f64; N]> {
        let mut v = [0.0; N];
        for x in &mut v {
            *x = self.f64()?;
        }
        Some(v)
    }
    fn header(&mut self) -> Option<Header> {
        Some(Header {
            protocol_version: self.u32()?,
            flags: self.u32()?,
            layout_hash: self.u64()?,
            scene_hash: self.u64()?,
            sequence: self.u64()?,
            device_time_ns: self.u64()?,
            publish_time_ns: self.u64()?,
        })
    }
    fn rest(&self) -> &'a [u8] {
        self.bytes.get(self.at..).unwrap_or(&[])
    }
}

/// Why a message's bytes are not the payload its channel says.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum RawDecodeError {
    /// The message is shorter or longer than the struct (or its header plus tail).
    #[error("{what}: {len} bytes, expected {expected}")]
    Length {
        /// The type.
        what: &'static str,
        /// Bytes found.
        len: usize,
        /// Bytes expected.
        expected: usize,
    },
}

fn exact(what: &'static str, bytes: &[u8], expected: usize) -> Result<(), RawDecodeError> {
    if bytes.len() == expected {
        Ok(())
    } else {
        Err(RawDecodeError::Length {
            what,
            len: bytes.len(),
            expected,
        })
    }
}

/// The memory image of an [`AnchorFrame`].
pub fn encode_anchors(f: &AnchorFrame) -> Vec<u8> {
    let mut o = Out::with_capacity(size_of::<AnchorFrame>());
    o.header(&f.header);
    o.u32(f.anchor_count);
    o.u32(f.contact_count);
    o.u32(f.faults);
    o.u32(f.reserved);
    o.f64s(f.displacement.as_flattened());
    o.f64s(f.force.as_flattened());
    for c in &f.contacts {
        o.u32(c.id);
        o.u16(c.tool);
        o.u8(c.rebuilt);
        o.u8(c.reserved);
        o.f64s(&c.point);
        o.f64s(&c.normal);
        o.f64(c.depth);
        o.f64(c.area);
        o.f64(c.radius);
        o.f64s(&c.force);
    }
    o.0
}

/// An [`AnchorFrame`] from its memory image.
///
/// # Errors
///
/// [`RawDecodeError::Length`] unless `bytes` is exactly `size_of::<AnchorFrame>()` long.
pub fn decode_anchors(bytes: &[u8]) -> Result<AnchorFrame, RawDecodeError> {
    exact(AnchorFrame::TYPE_NAME, bytes, size_of::<AnchorFrame>())?;
    let short = RawDecodeError::Length {
        what: AnchorFrame::TYPE_NAME,
        len: bytes.len(),
        expected: size_of::<AnchorFrame>(),
    };
    let mut i = In { bytes, at: 0 };
    let mut f = AnchorFrame {
        header: i.header().ok_or(short)?,
        anchor_count: i.u32().ok_or(short)?,
        contact_count: i.u32().ok_or(short)?,
        faults: i.u32().ok_or(short)?,
        reserved: i.u32().ok_or(short)?,
        ..AnchorFrame::default()
    };
    for d in &mut f.displacement {
        *d = i.f64s().ok_or(short)?;
    }
    for d in &mut f.force {
        *d = i.f64s().ok_or(short)?;
    }
    for c in &mut f.contacts {
        *c = ContactRegion {
            id: i.u32().ok_or(short)?,
            tool: i.u16().ok_or(short)?,
            rebuilt: i.u8().ok_or(short)?,
            reserved: i.u8().ok_or(short)?,
            point: i.f64s().ok_or(short)?,
            normal: i.f64s().ok_or(short)?,
            depth: i.f64().ok_or(short)?,
            area: i.f64().ok_or(short)?,
            radius: i.f64().ok_or(short)?,
            force: i.f64s().ok_or(short)?,
        };
    }
    Ok(f)
}

/// The memory image of a [`DeviceFrame`].
pub fn encode_device(f: &DeviceFrame) -> Vec<u8> {
    let mut o = Out::with_capacity(size_of::<DeviceFrame>());
    o.header(&f.header);
    o.u32(f.tool_count);
    o.u32(f.buttons);
    o.u32(f.forces_enabled);
    o.u32(f.faults);
    o.f64s(&f.position);
    o.f64s(&f.orientation);
    o.f64s(&f.velocity);
    o.f64s(&f.commanded_force);
    o.f64s(&f.commanded_torque);
    o.f64s(f.tool_positions.as_flattened());
    o.0
}

/// A [`DeviceFrame`] from its memory image.
///
/// # Errors
///
/// [`RawDecodeError::Length`] unless `bytes` is exactly `size_of::<DeviceFrame>()` long.
pub fn decode_device(bytes: &[u8]) -> Result<DeviceFrame, RawDecodeError> {
    exact(DeviceFrame::TYPE_NAME, bytes, size_of::<DeviceFrame>())?;
    let short = RawDecodeError::Length {
        what: DeviceFrame::TYPE_NAME,
        len: bytes.len(),
        expected: size_of::<DeviceFrame>(),
    };
    let mut i = In { bytes, at: 0 };
    let mut f = DeviceFrame {
        header: i.header().ok_or(short)?,
        tool_count: i.u32().ok_or(short)?,
        buttons: i.u32().ok_or(short)?,
        forces_enabled: i.u32().ok_or(short)?,
        faults: i.u32().ok_or(short)?,
        position: i.f64s().ok_or(short)?,
        orientation: i.f64s().ok_or(short)?,
        velocity: i.f64s().ok_or(short)?,
        commanded_force: i.f64s().ok_or(short)?,
        commanded_torque: i.f64s().ok_or(short)?,
        ..DeviceFrame::default()
    };
    for t in &mut f.tool_positions {
        *t = i.f64s().ok_or(short)?;
    }
    Ok(f)
}

/// The memory image of a [`TelemetryFrame`].
pub fn encode_telemetry(f: &TelemetryFrame) -> Vec<u8> {
    let mut o = Out::with_capacity(size_of::<TelemetryFrame>());
    o.header(&f.header);
    o.u64(f.ticks);
    o.u64(f.overruns);
    o.u64(f.fault_ticks);
    o.u32(f.fault_bits);
    o.u32(f.rt_granted);
    o.f64(f.rate_hz);
    o.f64(f.achieved_rate_hz);
    o.f64(f.max_force_n);
    for v in f
        .lateness_ns
        .iter()
        .chain(&f.period_ns)
        .chain(&f.lateness_buckets)
    {
        o.u64(*v);
    }
    o.0
}

/// A [`TelemetryFrame`] from its memory image.
///
/// # Errors
///
/// [`RawDecodeError::Length`] unless `bytes` is exactly `size_of::<TelemetryFrame>()` long.
pub fn decode_telemetry(bytes: &[u8]) -> Result<TelemetryFrame, RawDecodeError> {
    exact(
        TelemetryFrame::TYPE_NAME,
        bytes,
        size_of::<TelemetryFrame>(),
    )?;
    let short = RawDecodeError::Length {
        what: TelemetryFrame::TYPE_NAME,
        len: bytes.len(),
        expected: size_of::<TelemetryFrame>(),
    };
    let mut i = In { bytes, at: 0 };
    let mut f = TelemetryFrame {
        header: i.header().ok_or(short)?,
        ticks: i.u64().ok_or(short)?,
        overruns: i.u64().ok_or(short)?,
        fault_ticks: i.u64().ok_or(short)?,
        fault_bits: i.u32().ok_or(short)?,
        rt_granted: i.u32().ok_or(short)?,
        rate_hz: i.f64().ok_or(short)?,
        achieved_rate_hz: i.f64().ok_or(short)?,
        max_force_n: i.f64().ok_or(short)?,
        ..TelemetryFrame::default()
    };
    for v in f
        .lateness_ns
        .iter_mut()
        .chain(&mut f.period_ns)
        .chain(&mut f.lateness_buckets)
    {
        *v = i.u64().ok_or(short)?;
    }
    Ok(f)
}

/// A scene message: the [`SceneHeader`] image, then the blob.
pub fn encode_scene(h: &Header, blob: &[u8]) -> Vec<u8> {
    let mut o = Out::with_capacity(size_of::<SceneHeader>() + blob.len());
    o.header(h);
    o.u64(blob.len() as u64);
    o.0.extend_from_slice(blob);
    o.0
}

/// The header and blob of a scene message.
///
/// # Errors
///
/// [`RawDecodeError::Length`] when the message is shorter than the header or `blob_len`
/// disagrees with the bytes that follow it.
pub fn decode_scene(bytes: &[u8]) -> Result<(Header, &[u8]), RawDecodeError> {
    let short = RawDecodeError::Length {
        what: SceneHeader::TYPE_NAME,
        len: bytes.len(),
        expected: size_of::<SceneHeader>(),
    };
    let mut i = In { bytes, at: 0 };
    let h = i.header().ok_or(short)?;
    let len = i.u64().ok_or(short)?;
    let blob = i.rest();
    if blob.len() as u64 != len {
        return Err(RawDecodeError::Length {
            what: SceneHeader::TYPE_NAME,
            len: bytes.len(),
            expected: size_of::<SceneHeader>()
                .saturating_add(usize::try_from(len).unwrap_or(usize::MAX)),
        });
    }
    Ok((h, blob))
}

/// A mesh message: the [`MeshHeader`] image, then the positions.
pub fn encode_mesh(h: &Header, anchor_sequence: u64, positions: &[f32]) -> Vec<u8> {
    let mut o = Out::with_capacity(size_of::<MeshHeader>() + 4 * positions.len());
    o.header(h);
    o.u32((positions.len() / 3) as u32);
    o.u32(0);
    o.u64(anchor_sequence);
    for p in positions {
        o.0.extend_from_slice(&p.to_le_bytes());
    }
    o.0
}

/// The header, anchor sequence and positions of a mesh message.
///
/// # Errors
///
/// [`RawDecodeError::Length`] when the message is shorter than the header or `vertex_count`
/// disagrees with the bytes that follow.
pub fn decode_mesh(bytes: &[u8]) -> Result<(Header, u64, Vec<f32>), RawDecodeError> {
    let short = RawDecodeError::Length {
        what: MeshHeader::TYPE_NAME,
        len: bytes.len(),
        expected: size_of::<MeshHeader>(),
    };
    let mut i = In { bytes, at: 0 };
    let h = i.header().ok_or(short)?;
    let n = i.u32().ok_or(short)? as usize;
    let _reserved = i.u32().ok_or(short)?;
    let seq = i.u64().ok_or(short)?;
    let rest = i.rest();
    if rest.len() != 12 * n {
        return Err(RawDecodeError::Length {
            what: MeshHeader::TYPE_NAME,
            len: bytes.len(),
            expected: size_of::<MeshHeader>() + 12 * n,
        });
    }
    let positions = rest
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect();
    Ok((h, seq, positions))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each field starts where the previous one ends and the last ends at `size_of`: the
    /// struct has no padding, so writing the fields back to back is its memory image.
    #[test]
    fn every_layout_is_contiguous_and_matches_offset_of() {
        for l in TOPIC_LAYOUTS
            .iter()
            .chain([&HEADER_LAYOUT, &CONTACT_LAYOUT, &VEC3_LAYOUT])
        {
            let mut at = 0;
            for fl in l.fields {
                assert_eq!(fl.offset, at, "{}.{} offset", l.type_name, fl.name);
                at += fl.size;
            }
            assert_eq!(at, l.size, "{} size", l.type_name);
        }
        assert_eq!(size_of::<AnchorFrame>(), 4800);
        assert_eq!(size_of::<DeviceFrame>(), 384);
        assert_eq!(size_of::<TelemetryFrame>(), 1256);
        assert_eq!(size_of::<SceneHeader>(), 56);
        assert_eq!(size_of::<MeshHeader>(), 64);
    }

    #[test]
    fn images_have_the_struct_size_and_round_trip() {
        let mut a = AnchorFrame::default();
        a.header.sequence = 0x0102_0304_0506_0708;
        a.force[63] = [1.0, -2.0, 1e-300];
        a.contacts[15] = ContactRegion {
            id: 7,
            tool: 3,
            rebuilt: 1,
            reserved: 0,
            depth: 0.25,
            ..ContactRegion::default()
        };
        let b = encode_anchors(&a);
        assert_eq!(b.len(), size_of::<AnchorFrame>());
        // the header's sequence sits at offset 24, little-endian
        assert_eq!(&b[24..32], &[8, 7, 6, 5, 4, 3, 2, 1]);
        assert_eq!(decode_anchors(&b), Ok(a));
        assert!(decode_anchors(&b[1..]).is_err());
        let mut d = DeviceFrame::default();
        d.tool_positions[7] = [0.5, 0.25, -1.0];
        let b = encode_device(&d);
        assert_eq!(b.len(), size_of::<DeviceFrame>());
        assert_eq!(decode_device(&b), Ok(d));
        let mut t = TelemetryFrame::default();
        t.lateness_buckets[135] = 99;
        let b = encode_telemetry(&t);
        assert_eq!(b.len(), size_of::<TelemetryFrame>());
        assert_eq!(decode_telemetry(&b), Ok(t));
        let h = Header::default();
        let b = encode_scene(&h, b"blob");
        assert_eq!(b.len(), 56 + 4);
        assert_eq!(decode_scene(&b), Ok((h, &b"blob"[..])));
        assert!(decode_scene(&b[..58]).is_err());
        let b = encode_mesh(&h, 9, &[1.0, 2.0, 3.0]);
        assert_eq!(decode_mesh(&b), Ok((h, 9, vec![1.0, 2.0, 3.0])));
        assert!(decode_mesh(&b[..70]).is_err());
    }

    #[test]
    fn schemas_name_every_field_with_its_offset() {
        let s = ANCHORS_LAYOUT.schema();
        assert!(
            s.starts_with("# beamskel.AnchorFrame.v1: #[repr(C)], 4800 bytes"),
            "{s}"
        );
        assert!(
            s.contains("beamskel/Vec3[64] force  # offset 1600, 1536 bytes"),
            "{s}"
        );
        assert!(s.contains("MSG: beamskel/ContactRegion"), "{s}");
        assert!(s.contains("MSG: beamskel/WireHeader"), "{s}");
        let s = MESH_LAYOUT.schema();
        assert!(
            s.contains("# tail: float32[3*vertex_count] positions"),
            "{s}"
        );
    }
}
