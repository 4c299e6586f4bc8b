//! The scene snapshot: built from the loaded object, anchors and interpolation (the server,
//! and fake publishers in tests), and the interpolation read back from it (the worker).
//!
//! ```text
//! ElasticObject + AnchorSet + InterpParameters  --of-->  SceneSnapshot  --interp_of-->  InterpParameters
//! ```
//!
//! The interpolation travels as the snapshot's typed [`SnapshotInterp`] section, derived once
//! from the scene by `deform_core::scene::Scene::interp_parameters`; the `effects` and
//! `parameters` lists are for the record and steer nothing.
use deform_core::anchors::{AnchorKind, AnchorSet};
use deform_core::interp::{ContactDistance, Falloff, InterpParameters};
use deform_core::mesh::{ElasticObject, SurfaceKind};
use shm_protocol::scene::SNAPSHOT_VERSION;
use shm_protocol::{SceneAnchor, SceneSnapshot, SnapshotInterp};

/// What a snapshot records besides the object and its anchors.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SnapshotRecord {
    /// Scene name (the namespace component of the service names).
    pub name: String,
    /// Servo rate \[Hz\].
    pub rate_hz: f64,
    /// Enabled effects, as the scene file spells them (for the record).
    pub effects: Vec<String>,
    /// Free-form `key = value` parameters (for the record).
    pub parameters: Vec<(String, String)>,
}

/// The snapshot of `object` with `anchors` interpolated with `interp`.
#[must_use]
pub fn of(
    object: &ElasticObject,
    anchors: &AnchorSet,
    interp: &InterpParameters,
    record: SnapshotRecord,
) -> SceneSnapshot {
    SceneSnapshot {
        snapshot_version: SNAPSHOT_VERSION,
        name: record.name,
        positions: object.positions().iter().map(|p| [p.x, p.y, p.z]).collect(),
        triangles: object.mesh().triangles().to_vec(),
        surface: object
            .surface()
            .iter()
            .map(|k| match k {
                SurfaceKind::Outer => 0,
                SurfaceKind::Hole => 1,
            })
            .collect(),
        support: object.support().to_vec(),
        anchors: anchors
            .as_slice()
            .iter()
            .map(|a| SceneAnchor {
                position: [a.position.x, a.position.y, a.position.z],
                vertex: a.vertex,
                kind: match a.kind {
                    AnchorKind::Outer => 0,
                    AnchorKind::Inner => 1,
                },
                normal: [a.normal.x, a.normal.y, a.normal.z],
            })
            .collect(),
        interp: interp_section(interp),
        effects: record.effects,
        rate_hz: record.rate_hz,
        parameters: record.parameters,
    }
}

/// The wire section of `p`.
#[must_use]
pub fn interp_section(p: &InterpParameters) -> SnapshotInterp {
    SnapshotInterp {
        anchors_per_vertex: u32::try_from(p.anchors_per_vertex).unwrap_or(u32::MAX),
        falloff: match p.falloff {
            Falloff::Logarithmic => 0,
            Falloff::Linear => 1,
        },
        contact_distance: match p.contact_distance {
            ContactDistance::Geodesic => 0,
            ContactDistance::Euclidean => 1,
        },
        max_contacts: u32::try_from(p.max_contacts).unwrap_or(u32::MAX),
    }
}

/// The interpolation a snapshot calls for (the inverse of [`interp_section`]; a decoded
/// snapshot's section is range-checked by `SceneSnapshot::decode`).
#[must_use]
pub fn interp_of(s: &SceneSnapshot) -> InterpParameters {
    let w = &s.interp;
    InterpParameters {
        anchors_per_vertex: w.anchors_per_vertex.max(1) as usize,
        falloff: if w.falloff == 1 {
            Falloff::Linear
        } else {
            Falloff::Logarithmic
        },
        contact_distance: if w.contact_distance == 1 {
            ContactDistance::Euclidean
        } else {
            ContactDistance::Geodesic
        },
        max_contacts: w.max_contacts.max(1) as usize,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use deform_core::anchors::AnchorParameters;
    use deform_core::mesh::generators;

    #[test]
    fn the_interpolation_round_trips_through_the_snapshot() {
        let ring = generators::ring(&generators::RingParameters {
            major_segments: 16,
            tube_segments: 6,
            ..Default::default()
        })
        .unwrap();
        let anchors = AnchorSet::select(&ring, &AnchorParameters::default()).unwrap();
        for p in [
            InterpParameters::default(),
            InterpParameters {
                anchors_per_vertex: 3,
                falloff: Falloff::Linear,
                contact_distance: ContactDistance::Euclidean,
                max_contacts: 2,
            },
        ] {
            let s = of(&ring, &anchors, &p, SnapshotRecord::default());
            let (blob, hash) = s.encode().unwrap();
            let back = SceneSnapshot::decode(&blob, hash).unwrap();
            assert_eq!(interp_of(&back), p);
            assert_eq!(back.anchors.len(), anchors.len());
            assert_eq!(back.positions.len(), ring.positions().len());
        }
    }
}
