//! The scene snapshot: everything a late joiner (mesh worker, inspector) needs to rebuild the
//! loaded scene, as plain arrays. It travels bincode-encoded (bincode 2, standard config) as
//! the `[u8]` payload of the `scene` topic; the [`SceneHeader`](crate::SceneHeader) carries its
//! hash = FNV-1a 64 of the encoded bytes.
use serde::{Deserialize, Serialize};

use crate::{FNV_OFFSET, fnv1a64};

/// Version of the snapshot's serde schema (independent of the wire protocol version,
/// checked on decode). 2: the typed [`SnapshotInterp`] section; 3: the typed [`SnapshotField`]
/// section.
pub const SNAPSHOT_VERSION: u32 = 3;

/// The surface field the worker draws: the anchors' motion interpolated over the surface, or the
/// `skeleton` tier's own load-path field evaluated at every vertex (`deform_core::physical::field`),
/// with what that tier needs to rebuild its load paths.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SnapshotField {
    /// 0 = interpolate the anchors (the `paper` tier), 1 = the `skeleton` tier's field, 2 = the
    /// same load-path field corrected to pass through each frame's anchor displacements (the
    /// `precomputed` tier: `deform_core::physical::anchored`). Kind 2 came after version 3 was
    /// fixed; a worker built before it refuses such a snapshot as out of range.
    pub kind: u8,
    /// Young's modulus \[Pa\].
    pub youngs_modulus: f64,
    /// Poisson's ratio.
    pub poisson_ratio: f64,
    /// The object's structure: 0 = solid, 1 = shell (wall), 2 = ring, 3 = tube.
    pub structure: u8,
    /// Shell wall thickness \[m\] (structure 1).
    pub wall: f64,
    /// Ring centre, or the tube's base centre \[m\] (structures 2, 3).
    pub centre: [f64; 3],
    /// Ring or tube axis, unit (structures 2, 3).
    pub axis: [f64; 3],
    /// Ring centre-line radius, or the tube's outer radius \[m\] (structures 2, 3).
    pub major_radius: f64,
    /// Ring tube radius, or the tube's hole radius \[m\] (structures 2, 3).
    pub minor_radius: f64,
    /// The tube's length along its axis \[m\] (structure 3).
    pub height: f64,
    /// Calibration factors: ring, shell, solid.
    pub calibration: [f64; 3],
}

impl Default for SnapshotField {
    /// Interpolate the anchors.
    fn default() -> Self {
        Self {
            kind: 0,
            youngs_modulus: 0.0,
            poisson_ratio: 0.0,
            structure: 0,
            wall: 0.0,
            centre: [0.0; 3],
            axis: [0.0, 0.0, 1.0],
            major_radius: 0.0,
            minor_radius: 0.0,
            height: 0.0,
            calibration: [1.0; 3],
        }
    }
}

/// How the surface is interpolated from the anchors: the server derives it once from the scene
/// and the worker follows it (the `effects` and `parameters` lists are for the record only).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct SnapshotInterp {
    /// Anchors that drive each vertex (k), >= 1.
    pub anchors_per_vertex: u32,
    /// Contact falloff: 0 = logarithmic (the paper's), 1 = linear ratio.
    pub falloff: u8,
    /// Distance from a contact: 0 = graph geodesic, 1 = Euclidean.
    pub contact_distance: u8,
    /// Most contact regions that dent the surface at once, >= 1.
    pub max_contacts: u32,
}

/// One anchor of the loaded scene.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SceneAnchor {
    /// Rest position \[m\].
    pub position: [f64; 3],
    /// Mesh vertex index of the anchor.
    pub vertex: u32,
    /// 0 = on the outer surface, 1 = on the hole surface.
    pub kind: u8,
    /// Outward unit normal at the anchor.
    pub normal: [f64; 3],
}

/// The loaded scene as plain data.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SceneSnapshot {
    /// [`SNAPSHOT_VERSION`] of the writer.
    pub snapshot_version: u32,
    /// Scene name (the namespace component of the service names).
    pub name: String,
    /// Rest vertex positions \[m\].
    pub positions: Vec<[f64; 3]>,
    /// Triangles (vertex indices, counter-clockwise seen from outside).
    pub triangles: Vec<[u32; 3]>,
    /// Per-vertex surface: 0 = outer, 1 = hole.
    pub surface: Vec<u8>,
    /// Per-vertex support flag (fixed to the ground).
    pub support: Vec<bool>,
    /// Anchors in the order of the `anchors` topic's arrays.
    pub anchors: Vec<SceneAnchor>,
    /// The surface interpolation the worker runs.
    pub interp: SnapshotInterp,
    /// The surface field the worker draws.
    pub field: SnapshotField,
    /// Effects the pipeline was assembled from, for the record (e.g. `"circular_beams"`).
    pub effects: Vec<String>,
    /// Servo rate \[Hz\].
    pub rate_hz: f64,
    /// Free-form `key = value` parameters for the record (material, force law, ...).
    pub parameters: Vec<(String, String)>,
}

/// Why a snapshot could not be encoded.
#[derive(Debug, thiserror::Error)]
pub enum SceneEncodeError {
    /// bincode failed (should not happen for this plain-data type). Fix: report a bug.
    #[error("could not encode the scene snapshot: {0}")]
    Bincode(#[from] bincode::error::EncodeError),
}

/// Why a blob could not be decoded into a snapshot.
#[derive(Debug, thiserror::Error)]
pub enum SceneDecodeError {
    /// The bytes are not a snapshot of this schema. Fix: run every process from the same build.
    #[error("the scene blob is not a valid snapshot ({0}); run every process from the same build")]
    Bincode(#[from] bincode::error::DecodeError),
    /// The blob's hash differs from the header's. Fix: the sample is corrupt; reopen the topic.
    #[error("scene blob hash {found:#018x} differs from the header's {expected:#018x}")]
    HashMismatch {
        /// Hash in the header.
        expected: u64,
        /// Hash of the bytes.
        found: u64,
    },
    /// The snapshot schema version differs. Fix: run every process from the same build.
    #[error(
        "scene snapshot v{found} but this reader speaks v{expected}; run every process from the same build"
    )]
    VersionMismatch {
        /// Our version.
        expected: u32,
        /// The blob's version.
        found: u32,
    },
    /// The blob is longer than [`MAX_SCENE_BLOB_BYTES`](crate::MAX_SCENE_BLOB_BYTES). Fix: the
    /// writer is broken or hostile; readers skip such samples.
    #[error("the scene blob holds {len} bytes, more than the {max} a reader accepts")]
    TooLarge {
        /// The blob's length.
        len: usize,
        /// [`MAX_SCENE_BLOB_BYTES`](crate::MAX_SCENE_BLOB_BYTES).
        max: usize,
    },
    /// Per-vertex arrays disagree in length or a triangle/anchor names a missing vertex.
    /// Fix: the writer is broken; report a bug.
    #[error("inconsistent scene snapshot: {0}")]
    Inconsistent(&'static str),
}

impl SceneSnapshot {
    /// Encodes to the wire blob and returns it with its hash.
    ///
    /// # Errors
    ///
    /// [`SceneEncodeError`] if bincode fails.
    pub fn encode(&self) -> Result<(Vec<u8>, u64), SceneEncodeError> {
        let blob = bincode::serde::encode_to_vec(self, bincode::config::standard())?;
        let hash = blob_hash(&blob);
        Ok((blob, hash))
    }

    /// Decodes a blob, checking it against the header's hash.
    ///
    /// # Errors
    ///
    /// [`SceneDecodeError`] on bad bytes, hash or version mismatch or inconsistent arrays.
    pub fn decode(blob: &[u8], expected_hash: u64) -> Result<Self, SceneDecodeError> {
        if blob.len() > crate::MAX_SCENE_BLOB_BYTES {
            return Err(SceneDecodeError::TooLarge {
                len: blob.len(),
                max: crate::MAX_SCENE_BLOB_BYTES,
            });
        }
        let found = blob_hash(blob);
        if found != expected_hash {
            return Err(SceneDecodeError::HashMismatch {
                expected: expected_hash,
                found,
            });
        }
        let s = match decode_limited(blob) {
            Ok(s) => s,
            // a snapshot of another schema version does not decode as this one: name the
            // version (its first field) rather than the bytes bincode tripped over
            Err(e) => {
                let version: Option<u32> = bincode::serde::decode_from_slice(
                    blob,
                    bincode::config::standard().with_limit::<16>(),
                )
                .ok()
                .map(|(v, _)| v);
                return Err(match version {
                    Some(found) if found != SNAPSHOT_VERSION => SceneDecodeError::VersionMismatch {
                        expected: SNAPSHOT_VERSION,
                        found,
                    },
                    _ => SceneDecodeError::Bincode(e),
                });
            }
        };
        if s.snapshot_version != SNAPSHOT_VERSION {
            return Err(SceneDecodeError::VersionMismatch {
                expected: SNAPSHOT_VERSION,
                found: s.snapshot_version,
            });
        }
        let n = s.positions.len();
        if s.surface.len() != n || s.support.len() != n {
            return Err(SceneDecodeError::Inconsistent(
                "per-vertex arrays differ in length",
            ));
        }
        if s.interp.anchors_per_vertex == 0
            || s.interp.max_contacts == 0
            || s.interp.falloff > 1
            || s.interp.contact_distance > 1
        {
            return Err(SceneDecodeError::Inconsistent(
                "the interpolation section is out of range",
            ));
        }
        if s.field.kind > 2 || s.field.structure > 3 {
            return Err(SceneDecodeError::Inconsistent(
                "the field section is out of range",
            ));
        }
        if s.triangles.iter().flatten().any(|&v| v as usize >= n)
            || s.anchors.iter().any(|a| a.vertex as usize >= n)
        {
            return Err(SceneDecodeError::Inconsistent(
                "a triangle or anchor names a vertex that does not exist",
            ));
        }
        Ok(s)
    }
}

/// Decodes with bincode's byte limit set to the smallest class >= the blob's length: a string
/// or list length inside the blob that claims more than the blob holds is a `LimitExceeded`
/// error, never an allocation of that size (bincode allocates a string's bytes before reading
/// them). The allocation a blob can cause is bounded by 16 x its length.
fn decode_limited(blob: &[u8]) -> Result<SceneSnapshot, bincode::error::DecodeError> {
    use bincode::config::standard;
    use bincode::serde::decode_from_slice;
    const KB: usize = 1024;
    const MB: usize = 1024 * KB;
    let n = blob.len();
    let (s, _) = if n <= 64 * KB {
        decode_from_slice(blob, standard().with_limit::<{ 64 * KB }>())?
    } else if n <= MB {
        decode_from_slice(blob, standard().with_limit::<MB>())?
    } else if n <= 16 * MB {
        decode_from_slice(blob, standard().with_limit::<{ 16 * MB }>())?
    } else {
        decode_from_slice(
            blob,
            standard().with_limit::<{ crate::MAX_SCENE_BLOB_BYTES }>(),
        )?
    };
    Ok(s)
}

/// The scene hash of a blob: FNV-1a 64 of its bytes.
pub fn blob_hash(blob: &[u8]) -> u64 {
    fnv1a64(FNV_OFFSET, blob)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> SceneSnapshot {
        SceneSnapshot {
            snapshot_version: SNAPSHOT_VERSION,
            name: "tri".into(),
            positions: vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            triangles: vec![[0, 1, 2]],
            surface: vec![0; 3],
            support: vec![true, false, false],
            anchors: vec![SceneAnchor {
                position: [1.0, 0.0, 0.0],
                vertex: 1,
                kind: 0,
                normal: [1.0, 0.0, 0.0],
            }],
            interp: SnapshotInterp {
                anchors_per_vertex: 8,
                falloff: 0,
                contact_distance: 0,
                max_contacts: 1,
            },
            field: SnapshotField::default(),
            effects: vec!["contact_force".into()],
            rate_hz: 1000.0,
            parameters: vec![("E".into(), "3e6".into())],
        }
    }

    #[test]
    fn snapshot_round_trips_and_checks_hash() {
        let s = sample();
        let (blob, hash) = s.encode().unwrap();
        assert_eq!(SceneSnapshot::decode(&blob, hash).unwrap(), s);
        assert!(matches!(
            SceneSnapshot::decode(&blob, hash ^ 1),
            Err(SceneDecodeError::HashMismatch { .. })
        ));
    }

    /// A blob whose name claims 2^40 bytes (with a matching hash, as a hostile or broken
    /// writer would send) is an error, not an allocation that aborts the reader.
    #[test]
    fn a_huge_length_inside_the_blob_is_an_error_not_an_allocation() {
        let (blob, _) = sample().encode().unwrap();
        // snapshot_version (1 byte varint), then the name: its varint length, then its bytes
        assert_eq!(blob[1], 3, "the name's length byte");
        let mut bad = blob[..1].to_vec();
        bad.extend(bincode::encode_to_vec(1u64 << 40, bincode::config::standard()).unwrap());
        bad.extend(&blob[2..]);
        let hash = blob_hash(&bad);
        match SceneSnapshot::decode(&bad, hash) {
            Err(SceneDecodeError::Bincode(e)) => {
                assert!(format!("{e:?}").contains("LimitExceeded"), "{e:?}")
            }
            other => panic!("{other:?}"),
        }
        let huge = vec![0u8; crate::MAX_SCENE_BLOB_BYTES + 1];
        assert!(matches!(
            SceneSnapshot::decode(&huge, 0),
            Err(SceneDecodeError::TooLarge { .. })
        ));
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(256))]
        /// Any bytes with their own hash: decode returns, never panics or aborts.
        #[test]
        fn random_blobs_never_panic(bytes in proptest::collection::vec(proptest::prelude::any::<u8>(), 0..2048)) {
            let _ = SceneSnapshot::decode(&bytes, blob_hash(&bytes));
        }
    }

    /// A snapshot written by another schema version (here: version 2, before the field
    /// section) is a version mismatch naming both versions, not a bincode error.
    #[test]
    fn a_snapshot_of_another_version_names_the_version() {
        #[derive(Serialize)]
        struct V2 {
            snapshot_version: u32,
            name: String,
            positions: Vec<[f64; 3]>,
            triangles: Vec<[u32; 3]>,
            surface: Vec<u8>,
            support: Vec<bool>,
            anchors: Vec<SceneAnchor>,
            interp: SnapshotInterp,
            effects: Vec<String>,
            rate_hz: f64,
            parameters: Vec<(String, String)>,
        }
        let s = sample();
        let old = V2 {
            snapshot_version: 2,
            name: s.name,
            positions: s.positions,
            triangles: s.triangles,
            surface: s.surface,
            support: s.support,
            anchors: s.anchors,
            interp: s.interp,
            effects: s.effects,
            rate_hz: s.rate_hz,
            parameters: s.parameters,
        };
        let blob = bincode::serde::encode_to_vec(&old, bincode::config::standard()).unwrap();
        match SceneSnapshot::decode(&blob, blob_hash(&blob)) {
            Err(SceneDecodeError::VersionMismatch { expected, found }) => {
                assert_eq!((expected, found), (SNAPSHOT_VERSION, 2));
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn inconsistent_snapshot_is_rejected() {
        let mut s = sample();
        s.triangles[0][2] = 9;
        let (blob, hash) = s.encode().unwrap();
        assert!(matches!(
            SceneSnapshot::decode(&blob, hash),
            Err(SceneDecodeError::Inconsistent(_))
        ));
        let mut s = sample();
        s.field.kind = 3;
        let (blob, hash) = s.encode().unwrap();
        assert!(matches!(
            SceneSnapshot::decode(&blob, hash),
            Err(SceneDecodeError::Inconsistent(_))
        ));
        let mut s = sample();
        s.interp.anchors_per_vertex = 0;
        let (blob, hash) = s.encode().unwrap();
        assert!(matches!(
            SceneSnapshot::decode(&blob, hash),
            Err(SceneDecodeError::Inconsistent(_))
        ));
    }
}
