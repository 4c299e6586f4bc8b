//! The JSON twin channels of an MCAP recording: for `anchors`, `device` and `telemetry`, each
//! sample again as a small JSON object (encoding `json`, schema encoding `jsonschema`), so any
//! MCAP tool plots the forces without a ROS 1 decoder: in Foxglove Studio a Plot panel on
//! `/beamskel/ring/anchors/json.contact_force_n` or `.anchor_force_n[0]`.
//!
//! ```text
//! anchors    sequence, device_time_ns, anchor_count, contact_count, faults,
//!            contact_force_n  sum over regions of |F_region| [N]
//!            anchor_force_n   |F_J| per valid anchor [N]
//!            force            [[fx, fy, fz], ...] per valid anchor [N]
//!            displacement     [[ux, uy, uz], ...] per valid anchor [m]
//!            contacts         [{id, tool, point, normal, depth, area, radius, force}, ...]
//! device     sequence, device_time_ns, position [m], velocity [m/s], commanded_force [N],
//!            commanded_force_n |F| [N], buttons, forces_enabled, faults
//! telemetry  sequence, ticks, overruns, fault_ticks, rate_hz, achieved_rate_hz, max_force_n,
//!            lateness_ns [p50, p99, p99.9, max], period_ns [same]
//! ```
//!
//! Arrays are cut to the valid counts. The twins are derived data: readers of this crate use
//! the raw channels and skip these.
use serde_json::{Value, json};

use crate::payload::{AnchorFrame, DeviceFrame, TelemetryFrame};

fn norm(v: &[f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// Non-finite numbers (never on the wire: writers scrub) become `null` in JSON; keep them
/// representable by writing 0 instead, as the wire would.
fn fin(x: f64) -> f64 {
    if x.is_finite() { x } else { 0.0 }
}

fn v3(v: &[f64; 3]) -> [f64; 3] {
    [fin(v[0]), fin(v[1]), fin(v[2])]
}

/// The `anchors` twin.
pub fn anchors(f: &AnchorFrame) -> Value {
    let na = (f.anchor_count as usize).min(f.force.len());
    let nc = (f.contact_count as usize).min(f.contacts.len());
    let contacts: Vec<Value> = f.contacts[..nc]
        .iter()
        .map(|c| {
            json!({ "id": c.id, "tool": c.tool, "point": v3(&c.point), "normal": v3(&c.normal),
                    "depth": fin(c.depth), "area": fin(c.area), "radius": fin(c.radius),
                    "force": v3(&c.force) })
        })
        .collect();
    json!({
        "sequence": f.header.sequence,
        "device_time_ns": f.header.device_time_ns,
        "anchor_count": f.anchor_count,
        "contact_count": f.contact_count,
        "faults": f.faults,
        "contact_force_n": fin(f.contacts[..nc].iter().map(|c| norm(&c.force)).sum()),
        "anchor_force_n": f.force[..na].iter().map(|v| fin(norm(v))).collect::<Vec<_>>(),
        "force": f.force[..na].iter().map(v3).collect::<Vec<_>>(),
        "displacement": f.displacement[..na].iter().map(v3).collect::<Vec<_>>(),
        "contacts": contacts,
    })
}

/// The `device` twin.
pub fn device(f: &DeviceFrame) -> Value {
    json!({
        "sequence": f.header.sequence,
        "device_time_ns": f.header.device_time_ns,
        "position": v3(&f.position),
        "velocity": v3(&f.velocity),
        "commanded_force": v3(&f.commanded_force),
        "commanded_force_n": fin(norm(&f.commanded_force)),
        "buttons": f.buttons,
        "forces_enabled": f.forces_enabled,
        "faults": f.faults,
    })
}

/// The `telemetry` twin.
pub fn telemetry(f: &TelemetryFrame) -> Value {
    json!({
        "sequence": f.header.sequence,
        "ticks": f.ticks,
        "overruns": f.overruns,
        "fault_ticks": f.fault_ticks,
        "rate_hz": fin(f.rate_hz),
        "achieved_rate_hz": fin(f.achieved_rate_hz),
        "max_force_n": fin(f.max_force_n),
        "lateness_ns": f.lateness_ns,
        "period_ns": f.period_ns,
    })
}

fn vec3_schema(what: &str) -> Value {
    json!({ "type": "array", "items": { "type": "number" }, "minItems": 3, "maxItems": 3,
            "description": what })
}

fn num(what: &str) -> Value {
    json!({ "type": "number", "description": what })
}

fn int(what: &str) -> Value {
    json!({ "type": "integer", "description": what })
}

/// The JSON schema of the `anchors` twin.
pub fn anchors_schema() -> Value {
    json!({
        "title": "beamskel.AnchorFrame.v1 (JSON twin)",
        "type": "object",
        "properties": {
            "sequence": int("per-publisher sequence"),
            "device_time_ns": int("CLOCK_MONOTONIC [ns] of the device read"),
            "anchor_count": int("valid anchors"),
            "contact_count": int("valid contact regions"),
            "faults": int("model fault bits"),
            "contact_force_n": num("sum over regions of |F_region| [N]"),
            "anchor_force_n": { "type": "array", "items": num("|F_J| [N]") },
            "force": { "type": "array", "items": vec3_schema("beam force at the anchor [N]") },
            "displacement": { "type": "array", "items": vec3_schema("anchor displacement [m]") },
            "contacts": { "type": "array", "items": { "type": "object", "properties": {
                "id": int("region id"), "tool": int("tool index"),
                "point": vec3_schema("contact point [m]"), "normal": vec3_schema("unit normal"),
                "depth": num("depth [m]"), "area": num("area [m^2]"), "radius": num("radius [m]"),
                "force": vec3_schema("force on the object [N]") } } }
        }
    })
}

/// The JSON schema of the `device` twin.
pub fn device_schema() -> Value {
    json!({
        "title": "beamskel.DeviceFrame.v1 (JSON twin)",
        "type": "object",
        "properties": {
            "sequence": int("per-publisher sequence"),
            "device_time_ns": int("CLOCK_MONOTONIC [ns] of the device read"),
            "position": vec3_schema("end-effector position, world [m]"),
            "velocity": vec3_schema("velocity [m/s]"),
            "commanded_force": vec3_schema("force written after the limiter [N]"),
            "commanded_force_n": num("|commanded_force| [N]"),
            "buttons": int("button bits"),
            "forces_enabled": int("1 = force output on"),
            "faults": int("device fault bits")
        }
    })
}

/// The JSON schema of the `telemetry` twin.
pub fn telemetry_schema() -> Value {
    json!({
        "title": "beamskel.TelemetryFrame.v1 (JSON twin)",
        "type": "object",
        "properties": {
            "sequence": int("per-publisher sequence"),
            "ticks": int("ticks since start"),
            "overruns": int("ticks late by more than a period"),
            "fault_ticks": int("ticks with a fault bit"),
            "rate_hz": num("configured rate [Hz]"),
            "achieved_rate_hz": num("achieved rate [Hz]"),
            "max_force_n": num("largest force written [N]"),
            "lateness_ns": { "type": "array", "items": int("p50, p99, p99.9, max [ns]") },
            "period_ns": { "type": "array", "items": int("p50, p99, p99.9, max [ns]") }
        }
    })
}
