//! The scene as the worker sees it: rebuilt from the `scene` topic's snapshot (never from a
//! second copy of the scene file), with the interpolation weights precomputed once.
//!
//! ```text
//! snapshot (rest positions, triangles, surface tags, support flags, anchor vertices, effects)
//!   -> TriMesh::new -> ElasticObject::new -> AnchorSet::from_vertices
//!   -> SurfaceInterpolator::new (one Dijkstra per anchor; O(N_a E log V), once)
//! per frame (AnchorFrame):
//!   U_j      = frame.displacement[j]                 (snapshot order -> interpolator order)
//!   contact k: point P_k, displacement -d_k n_k, radius a_k  (frame.contacts[..contact_count])
//!   u(x)     = SurfaceInterpolator::apply(U, contacts)        (deform_core::interp)
//!   x'       = x + u(x), written as f32 \[m\] for the `mesh` topic
//! ```
//!
//! Interpolation settings follow the snapshot's effects: `log_falloff` picks the logarithmic
//! falloff (else the linear ratio), `multi_contact` lets up to [`MAX_CONTACTS`] regions act
//! (else one), exactly as `deform_core::scene` configures the server's own interpolator; a
//! parameter `interp.anchors_per_vertex = k` in the snapshot overrides k (default 8).
use deform_core::anchors::{AnchorKind, AnchorParameters};
use deform_core::anchors::{AnchorSelectError, AnchorSet};
use deform_core::interp::{
    ContactInfluence, Falloff, InterpBuildError, InterpParameters, SurfaceInterpolator,
};
use deform_core::math::{Point3, Real, Vec3};
use deform_core::mesh::GenerateError;
use deform_core::mesh::generators::{self, RingParameters};
use deform_core::mesh::{ElasticObject, MeshBuildError, ObjectBuildError, SurfaceKind, TriMesh};
use shm_protocol::scene::SNAPSHOT_VERSION;
use shm_protocol::{AnchorFrame, MAX_ANCHORS, MAX_CONTACTS, SceneAnchor, SceneSnapshot};

/// Why the scene could not be rebuilt from a snapshot.
#[derive(Debug, thiserror::Error)]
pub enum SceneRebuildError {
    /// The snapshot's mesh is invalid (degenerate triangle, index out of range, ...).
    /// Fix: the server published a mesh it could not have loaded; report a bug.
    #[error("the snapshot's mesh is invalid: {0}")]
    Mesh(#[from] MeshBuildError),
    /// The per-vertex tags do not make an elastic object. Fix: as for `Mesh`.
    #[error("the snapshot's object is invalid: {0}")]
    Object(#[from] ObjectBuildError),
    /// A surface tag other than 0 (outer) or 1 (hole). Fix: run server and worker from the
    /// same build.
    #[error("vertex {vertex} has surface tag {tag}; expected 0 (outer) or 1 (hole)")]
    SurfaceTag {
        /// The vertex.
        vertex: usize,
        /// Its tag.
        tag: u8,
    },
    /// The snapshot's anchors do not make an anchor set (duplicate vertex, support vertex).
    /// Fix: as for `Mesh`.
    #[error("the snapshot's anchors are invalid: {0}")]
    Anchors(#[from] AnchorSelectError),
    /// More anchors than an [`AnchorFrame`] carries. Fix: the server must refuse such a
    /// scene; report a bug.
    #[error("the snapshot has {count} anchors; an anchor frame carries at most {max}")]
    TooManyAnchors {
        /// Anchors in the snapshot.
        count: usize,
        /// [`MAX_ANCHORS`].
        max: usize,
    },
    /// A generated test object could not be made ([`ring_snapshot`] only). Fix: use a
    /// coarser or finer resolution.
    #[error("could not generate the object: {0}")]
    Generate(String),
    /// The interpolator could not be built. Fix: see the inner error.
    #[error("could not precompute the interpolation weights: {0}")]
    Interp(#[from] InterpBuildError),
}

/// The interpolation settings a snapshot calls for (module docs).
///
/// # Example
///
/// ```
/// use deform_core::interp::Falloff;
/// use mesh_worker::scene::interp_parameters;
/// let mut s = mesh_worker::scene::ring_snapshot(24, 8).unwrap();
/// s.effects = vec!["log_falloff".into()];
/// assert_eq!(interp_parameters(&s).falloff, Falloff::Logarithmic);
/// s.effects.clear(); // no log_falloff: the linear ratio, one contact
/// assert_eq!(interp_parameters(&s).falloff, Falloff::Linear);
/// assert_eq!(interp_parameters(&s).max_contacts, 1);
/// ```
pub fn interp_parameters(s: &SceneSnapshot) -> InterpParameters {
    let has = |e: &str| s.effects.iter().any(|x| x == e);
    let mut p = InterpParameters {
        falloff: if has("log_falloff") {
            Falloff::Logarithmic
        } else {
            Falloff::Linear
        },
        max_contacts: if has("multi_contact") {
            MAX_CONTACTS
        } else {
            1
        },
        ..InterpParameters::default()
    };
    if let Some(k) = s
        .parameters
        .iter()
        .find(|(k, _)| k == "interp.anchors_per_vertex")
        .and_then(|(_, v)| v.trim().parse::<usize>().ok())
        .filter(|k| *k > 0)
    {
        p.anchors_per_vertex = k;
    }
    p
}

/// The rebuilt scene and the per-frame buffers (sized once in [`DeformedScene::new`]).
#[derive(Debug)]
pub struct DeformedScene {
    name: String,
    scene_hash: u64,
    object: ElasticObject,
    interp: SurfaceInterpolator,
    /// Snapshot anchor j is interpolator anchor `to_interp[j]`.
    to_interp: Vec<usize>,
    anchor_disp: Vec<Vec3>,
    contacts: Vec<ContactInfluence>,
    displacement: Vec<Vec3>,
}

impl DeformedScene {
    /// Rebuilds the object and precomputes the weights.
    ///
    /// `p` = `None` takes [`interp_parameters`] of the snapshot.
    ///
    /// # Errors
    ///
    /// [`SceneRebuildError`].
    pub fn new(
        s: &SceneSnapshot,
        scene_hash: u64,
        p: Option<&InterpParameters>,
    ) -> Result<Self, SceneRebuildError> {
        if s.anchors.len() > MAX_ANCHORS {
            return Err(SceneRebuildError::TooManyAnchors {
                count: s.anchors.len(),
                max: MAX_ANCHORS,
            });
        }
        let positions: Vec<Point3> = s
            .positions
            .iter()
            .map(|p| Point3::new(p[0], p[1], p[2]))
            .collect();
        let mesh = TriMesh::new(positions, s.triangles.clone())?;
        let mut surface = Vec::with_capacity(s.surface.len());
        for (vertex, &tag) in s.surface.iter().enumerate() {
            surface.push(match tag {
                0 => SurfaceKind::Outer,
                1 => SurfaceKind::Hole,
                tag => return Err(SceneRebuildError::SurfaceTag { vertex, tag }),
            });
        }
        let object = ElasticObject::new(s.name.clone(), mesh, surface, s.support.clone())?;
        let vertices: Vec<u32> = s.anchors.iter().map(|a| a.vertex).collect();
        let anchors = AnchorSet::from_vertices(&object, &vertices)?;
        // from_vertices puts outer anchors first; map the wire order onto the set's order.
        let to_interp = vertices
            .iter()
            .map(|v| {
                anchors
                    .as_slice()
                    .iter()
                    .position(|a| a.vertex == *v)
                    .unwrap_or(0)
            })
            .collect();
        let params = p.copied().unwrap_or_else(|| interp_parameters(s));
        let interp = SurfaceInterpolator::new(&object, &anchors, &params)?;
        let n = object.vertex_count();
        Ok(Self {
            name: s.name.clone(),
            scene_hash,
            to_interp,
            anchor_disp: vec![Vec3::zeros(); anchors.len()],
            contacts: Vec::with_capacity(MAX_CONTACTS),
            displacement: vec![Vec3::zeros(); n],
            object,
            interp,
        })
    }

    /// The scene name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The scene hash (FNV-1a of the snapshot blob) this scene was built from.
    pub fn scene_hash(&self) -> u64 {
        self.scene_hash
    }

    /// The rebuilt object.
    pub fn object(&self) -> &ElasticObject {
        &self.object
    }

    /// Number of mesh vertices.
    pub fn vertex_count(&self) -> usize {
        self.displacement.len()
    }

    /// The displacement of every vertex from the last [`apply`](Self::apply) \[m\].
    pub fn displacement(&self) -> &[Vec3] {
        &self.displacement
    }

    /// The largest vertex displacement of the last frame \[m\].
    pub fn max_displacement(&self) -> Real {
        self.displacement
            .iter()
            .map(|u| u.norm())
            .fold(0.0, Real::max)
    }

    /// Interpolates every vertex from `frame` (allocation-free). Anchors beyond the frame's
    /// `anchor_count` and regions beyond its `contact_count` count as absent.
    pub fn apply(&mut self, frame: &AnchorFrame) {
        let count = (frame.anchor_count as usize).min(MAX_ANCHORS);
        self.anchor_disp.fill(Vec3::zeros());
        for (j, &i) in self.to_interp.iter().enumerate().take(count) {
            let d = frame.displacement[j];
            if let Some(slot) = self.anchor_disp.get_mut(i) {
                *slot = Vec3::new(d[0], d[1], d[2]);
            }
        }
        self.contacts.clear();
        let regions = (frame.contact_count as usize).min(MAX_CONTACTS);
        for c in &frame.contacts[..regions] {
            let n = Vec3::new(c.normal[0], c.normal[1], c.normal[2]);
            self.contacts.push(ContactInfluence {
                point: Point3::new(c.point[0], c.point[1], c.point[2]),
                displacement: -c.depth * n,
                radius: c.radius,
            });
        }
        self.interp
            .apply(&self.anchor_disp, &self.contacts, &mut self.displacement);
    }

    /// Writes the deformed positions `x + u` as `[x0, y0, z0, x1, ...]` `f32` \[m\] into `out`
    /// (up to its length).
    pub fn write_positions(&self, out: &mut [f32]) {
        let rest = self.object.positions();
        for (v, o) in out.chunks_exact_mut(3).enumerate().take(rest.len()) {
            let x = rest[v] + self.displacement[v];
            o[0] = x.x as f32;
            o[1] = x.y as f32;
            o[2] = x.z as f32;
        }
    }

    /// Coordinate `i` of the flattened deformed positions (for a loan's `write_from_fn`).
    #[inline]
    pub fn position_coordinate(&self, i: usize) -> f32 {
        let (v, c) = (i / 3, i % 3);
        match (self.object.positions().get(v), self.displacement.get(v)) {
            (Some(x), Some(u)) => (x[c] + u[c]) as f32,
            _ => 0.0,
        }
    }
}

/// The snapshot a server would publish for `object` with `anchors` and `effects` (the inverse
/// of [`DeformedScene::new`]; for tests, benchmarks and fake publishers).
pub fn snapshot_of(object: &ElasticObject, anchors: &AnchorSet, effects: &[&str]) -> SceneSnapshot {
    SceneSnapshot {
        snapshot_version: SNAPSHOT_VERSION,
        name: object.name().to_owned(),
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
        effects: effects.iter().map(|e| (*e).to_owned()).collect(),
        rate_hz: 1000.0,
        parameters: Vec::new(),
    }
}

/// The snapshot of the paper's ring (default dimensions) meshed with `major_segments` x
/// `tube_segments` vertices, default anchors, effects `log_falloff` and `multi_contact`.
///
/// # Errors
///
/// [`SceneRebuildError`] when the generator or the anchor selection rejects the resolution.
pub fn ring_snapshot(
    major_segments: u32,
    tube_segments: u32,
) -> Result<SceneSnapshot, SceneRebuildError> {
    let ring = generators::ring(&RingParameters {
        major_segments,
        tube_segments,
        ..RingParameters::default()
    })
    .map_err(|e: GenerateError| SceneRebuildError::Generate(e.to_string()))?;
    let anchors = AnchorSet::select(&ring, &AnchorParameters::default())?;
    Ok(snapshot_of(
        &ring,
        &anchors,
        &[
            "contact_force=duffing",
            "circular_beams",
            "multi_contact",
            "log_falloff",
        ],
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn snapshot_parameters_override_anchors_per_vertex() {
        let mut s = ring_snapshot(16, 6).unwrap();
        assert_eq!(interp_parameters(&s).anchors_per_vertex, 8);
        s.parameters
            .push(("interp.anchors_per_vertex".into(), " 3 ".into()));
        assert_eq!(interp_parameters(&s).anchors_per_vertex, 3);
        s.parameters[0].1 = "0".into(); // invalid: keep the default
        assert_eq!(interp_parameters(&s).anchors_per_vertex, 8);
        assert_eq!(interp_parameters(&s).max_contacts, MAX_CONTACTS); // multi_contact
    }

    #[test]
    fn bad_snapshots_are_typed_errors() {
        let mut s = ring_snapshot(16, 6).unwrap();
        s.surface[3] = 7;
        assert!(matches!(
            DeformedScene::new(&s, 0, None),
            Err(SceneRebuildError::SurfaceTag { vertex: 3, tag: 7 })
        ));
        let mut s = ring_snapshot(16, 6).unwrap();
        let v = s.anchors[0].vertex;
        s.anchors[1].vertex = v; // duplicate anchor vertex
        assert!(matches!(
            DeformedScene::new(&s, 0, None),
            Err(SceneRebuildError::Anchors(_))
        ));
        let mut s = ring_snapshot(16, 6).unwrap();
        s.support.fill(true);
        assert!(matches!(
            DeformedScene::new(&s, 0, None),
            Err(SceneRebuildError::Object(_))
        ));
    }

    #[test]
    fn missing_frame_entries_count_as_zero() {
        let s = ring_snapshot(16, 6).unwrap();
        let mut scene = DeformedScene::new(&s, 0, None).unwrap();
        let mut f = AnchorFrame {
            anchor_count: 0, // displacements present but not valid
            ..AnchorFrame::default()
        };
        f.displacement[0] = [1.0, 1.0, 1.0];
        scene.apply(&f);
        assert_eq!(scene.max_displacement(), 0.0);
        f.anchor_count = 1;
        scene.apply(&f);
        assert!(scene.max_displacement() > 0.0);
    }
}
