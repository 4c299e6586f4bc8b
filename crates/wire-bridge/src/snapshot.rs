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
use deform_core::math::{Point3, UnitVec3, Vec3};
use deform_core::mesh::{ElasticObject, SurfaceKind};
use deform_core::physical::{
    Calibration, PhysicalParameters, RingGeometry, Structure, TubeGeometry,
};
use shm_protocol::scene::SNAPSHOT_VERSION;
use shm_protocol::{SceneAnchor, SceneSnapshot, SnapshotField, SnapshotInterp};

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
    /// The surface field the worker draws ([`field_section`]; the default interpolates).
    pub field: SnapshotField,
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
        field: record.field,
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

/// The field section of the `skeleton` tier with `p` (the worker draws its load-path field).
#[must_use]
pub fn field_section(p: &PhysicalParameters) -> SnapshotField {
    let mut f = SnapshotField {
        kind: 1,
        youngs_modulus: p.youngs_modulus,
        poisson_ratio: p.poisson_ratio,
        calibration: [p.calibration.ring, p.calibration.shell, p.calibration.solid],
        ..SnapshotField::default()
    };
    match p.structure {
        Structure::Solid => f.structure = 0,
        Structure::Shell { wall } => {
            f.structure = 1;
            f.wall = wall;
        }
        Structure::Ring(r) => {
            f.structure = 2;
            f.centre = [r.centre.x, r.centre.y, r.centre.z];
            f.axis = [r.axis.x, r.axis.y, r.axis.z];
            f.major_radius = r.major_radius;
            f.minor_radius = r.tube_radius;
        }
        Structure::Tube(t) => {
            f.structure = 3;
            f.centre = [t.base.x, t.base.y, t.base.z];
            f.axis = [t.axis.x, t.axis.y, t.axis.z];
            f.major_radius = t.outer_radius;
            f.minor_radius = t.inner_radius;
            f.height = t.height;
        }
    }
    f
}

/// The field section of the `precomputed` tier: the load paths of `p` (the `skeleton` tier's
/// parameters of the same object), which the worker corrects to each frame's anchor
/// displacements (`deform_core::physical::anchored`).
#[must_use]
pub fn anchored_field_section(p: &PhysicalParameters) -> SnapshotField {
    SnapshotField {
        kind: 2,
        ..field_section(p)
    }
}

/// Whether the snapshot's field is corrected to the anchors (kind 2,
/// [`anchored_field_section`]).
#[must_use]
pub fn field_is_anchored(s: &SceneSnapshot) -> bool {
    s.field.kind == 2
}

/// The `skeleton` tier's parameters a snapshot's field section calls for (the inverse of
/// [`field_section`] and [`anchored_field_section`]), `None` when the worker interpolates the
/// anchors. The contact capacity is the interpolation section's; tools and rebuild tolerance do
/// not enter the field.
#[must_use]
pub fn physical_of(s: &SceneSnapshot) -> Option<PhysicalParameters> {
    let f = &s.field;
    if f.kind != 1 && f.kind != 2 {
        return None;
    }
    let structure = match f.structure {
        1 => Structure::Shell { wall: f.wall },
        2 => Structure::Ring(RingGeometry {
            centre: Point3::from(f.centre),
            axis: unit(f.axis)?,
            major_radius: f.major_radius,
            tube_radius: f.minor_radius,
        }),
        3 => Structure::Tube(TubeGeometry {
            base: Point3::from(f.centre),
            axis: unit(f.axis)?,
            outer_radius: f.major_radius,
            inner_radius: f.minor_radius,
            height: f.height,
        }),
        _ => Structure::Solid,
    };
    let mut calibration = Calibration::default();
    [calibration.ring, calibration.shell, calibration.solid] = f.calibration;
    Some(PhysicalParameters {
        youngs_modulus: f.youngs_modulus,
        poisson_ratio: f.poisson_ratio,
        max_contacts: s.interp.max_contacts.max(1) as usize,
        max_tools: 1,
        rebuild_tolerance: 0.0,
        structure,
        calibration,
    })
}

/// The unit vector of `v`, the server's bit for bit when it is one already.
pub(crate) fn unit(v: [f64; 3]) -> Option<UnitVec3> {
    let v = Vec3::from(v);
    if (v.norm() - 1.0).abs() <= 1e-9 {
        Some(UnitVec3::new_unchecked(v))
    } else {
        UnitVec3::try_new(v, 1e-12)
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

    #[test]
    fn the_field_section_round_trips_for_each_structure() {
        let ring = generators::ring(&generators::RingParameters {
            major_segments: 16,
            tube_segments: 6,
            ..Default::default()
        })
        .unwrap();
        let anchors = AnchorSet::select(&ring, &AnchorParameters::default()).unwrap();
        let interp = InterpParameters::default();
        let plain = of(&ring, &anchors, &interp, SnapshotRecord::default());
        assert_eq!(physical_of(&plain), None, "the default interpolates");
        let geometry = RingGeometry {
            centre: Point3::new(0.0, 0.0, 0.075),
            axis: Vec3::y_axis(),
            major_radius: 0.065,
            tube_radius: 0.01,
        };
        for structure in [
            Structure::Solid,
            Structure::Shell { wall: 0.004 },
            Structure::Ring(geometry),
            Structure::Tube(TubeGeometry {
                base: Point3::new(0.0, 0.0, 0.0),
                axis: Vec3::z_axis(),
                outer_radius: 0.04,
                inner_radius: 0.03,
                height: 0.1,
            }),
        ] {
            let p = PhysicalParameters {
                youngs_modulus: 3.0e6,
                poisson_ratio: 0.47,
                max_contacts: interp.max_contacts,
                max_tools: 1,
                rebuild_tolerance: 0.0,
                structure,
                calibration: Calibration {
                    ring: 0.8,
                    shell: 1.1,
                    solid: 0.4,
                },
            };
            let record = SnapshotRecord {
                field: field_section(&p),
                ..SnapshotRecord::default()
            };
            let s = of(&ring, &anchors, &interp, record);
            let (blob, hash) = s.encode().unwrap();
            let back = SceneSnapshot::decode(&blob, hash).unwrap();
            assert_eq!(physical_of(&back), Some(p), "{}", structure.name());
            assert!(!field_is_anchored(&back));
            // the precomputed tier's section: the same load paths, anchored
            let record = SnapshotRecord {
                field: anchored_field_section(&p),
                ..SnapshotRecord::default()
            };
            let (blob, hash) = of(&ring, &anchors, &interp, record).encode().unwrap();
            let back = SceneSnapshot::decode(&blob, hash).unwrap();
            assert_eq!(physical_of(&back), Some(p), "{}", structure.name());
            assert!(field_is_anchored(&back));
        }
    }
}
