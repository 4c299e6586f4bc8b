//! The scene as the worker sees it: rebuilt from the `scene` topic's snapshot (never from a
//! second copy of the scene file), with the interpolation weights precomputed once.
//!
//! ```text
//! snapshot (rest positions, triangles, surface tags, support flags, anchor vertices, effects)
//!   -> TriMesh::new -> ElasticObject::new -> AnchorSet::from_vertices
//!   -> SurfaceInterpolator::new (one Dijkstra per anchor; O(N_a E log V), once)
//!   -> PhysicalSkeletonModel::new when the snapshot's field section names the `skeleton` tier
//! per frame (AnchorFrame), the `skeleton` tier:
//!   u(x)     = PhysicalSkeletonModel::surface_field(loads of frame.contacts)
//!              (deform_core::physical::field: the load paths' displacement at every vertex plus
//!              the Hertz dent; O(V K), in chunks of vertices on every core (rayon))
//! per frame, the `precomputed` tier (field section kind 2, deform_core::physical::anchored):
//!   u(x)     = the same load-path field for the frame's contacts, plus the residuals
//!              frame.displacement[j] - u(A_j) at the anchors interpolated over the surface
//!              (zero at the contacts), so the surface passes through the tier's anchors
//! per frame, the `paper` tier:
//!   U_j      = frame.displacement[j]                 (snapshot order -> interpolator order)
//!   contact k: point P_k, displacement -d_k n_k, radius a_k  (frame.contacts[..contact_count])
//!   u(x)     = SurfaceInterpolator::apply(U, contacts)        (deform_core::interp)
//!   x'       = x + u(x), written as f32 \[m\] for the `mesh` topic
//! ```
//!
//! Interpolation settings follow the snapshot's typed interpolation section
//! (`wire_bridge::snapshot::interp_of`), which the server derived once from the scene
//! (`deform_core::scene::Scene::interp_parameters`): the worker runs exactly the server's own
//! interpolation (anchors per vertex, falloff, contact distance, contact capacity).
use deform_core::anchors::{AnchorParameters, AnchorSelectError, AnchorSet};
use deform_core::interp::{
    ContactInfluence, InterpBuildError, InterpParameters, SurfaceInterpolator,
};
use deform_core::math::{Point3, Real, Vec3};
use deform_core::mesh::GenerateError;
use deform_core::mesh::generators::{self, RingParameters};
use deform_core::mesh::{ElasticObject, MeshBuildError, ObjectBuildError, SurfaceKind, TriMesh};
use deform_core::physical::{AnchoredField, FieldLoad, PhysicalBuildError, PhysicalSkeletonModel};
use rayon::prelude::*;
use shm_protocol::{AnchorFrame, MAX_ANCHORS, MAX_CONTACTS, SceneSnapshot};
use wire_bridge::snapshot::{SnapshotRecord, field_is_anchored, interp_of, physical_of};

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
    /// The `skeleton` tier's load paths could not be rebuilt from the field section. Fix: run
    /// server and worker from the same build; see the inner error.
    #[error("could not rebuild the skeleton tier's field: {0}")]
    Field(#[from] PhysicalBuildError),
    /// The interpolator could not be built. Fix: see the inner error.
    #[error("could not precompute the interpolation weights: {0}")]
    Interp(#[from] InterpBuildError),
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
    params: InterpParameters,
    anchor_disp: Vec<Vec3>,
    contacts: Vec<ContactInfluence>,
    /// The `skeleton` tier's load paths, when the snapshot's field section asks for its field.
    field: Option<PhysicalSkeletonModel>,
    /// The anchor correction of that field (the `precomputed` tier's surface).
    anchored: Option<AnchoredField>,
    /// Snapshot anchor j's vertex.
    anchor_vertices: Vec<u32>,
    loads: Vec<FieldLoad>,
    displacement: Vec<Vec3>,
}

impl DeformedScene {
    /// Rebuilds the object and precomputes the weights.
    ///
    /// `p` = `None` takes the snapshot's interpolation section
    /// (`wire_bridge::snapshot::interp_of`).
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
        let params = p.copied().unwrap_or_else(|| interp_of(s));
        let interp = SurfaceInterpolator::new(&object, &anchors, &params)?;
        let field = match physical_of(s) {
            Some(physical) => Some(PhysicalSkeletonModel::new(
                object.clone(),
                anchors.clone(),
                physical,
            )?),
            None => None,
        };
        let n = object.vertex_count();
        let anchored = (field.is_some() && field_is_anchored(s))
            .then(|| AnchoredField::new(n, anchors.len(), MAX_CONTACTS));
        Ok(Self {
            name: s.name.clone(),
            scene_hash,
            to_interp,
            params,
            anchor_disp: vec![Vec3::zeros(); anchors.len()],
            contacts: Vec::with_capacity(MAX_CONTACTS),
            field,
            anchored,
            anchor_vertices: vertices,
            loads: Vec::with_capacity(MAX_CONTACTS),
            displacement: vec![Vec3::zeros(); n],
            object,
            interp,
        })
    }

    /// The interpolation this scene runs.
    pub fn interp_parameters(&self) -> InterpParameters {
        self.params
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

    /// Whether this scene draws the `skeleton` tier's own field (else the anchors' motion
    /// interpolated over the surface).
    pub fn draws_tier_field(&self) -> bool {
        self.field.is_some()
    }

    /// Moves every vertex for `frame` (allocation-free): the `skeleton` tier's field from the
    /// frame's contact regions when the snapshot asks for it
    /// (`deform_core::physical::field`), else the interpolation of the anchors. Anchors beyond
    /// the frame's `anchor_count` and regions beyond its `contact_count` count as absent.
    pub fn apply(&mut self, frame: &AnchorFrame) {
        let regions = (frame.contact_count as usize).min(MAX_CONTACTS);
        if let Some(field) = &self.field {
            self.loads.clear();
            self.loads.extend(
                frame.contacts[..regions]
                    .iter()
                    .map(wire_bridge::region::field_load),
            );
            // the field on every core: disjoint chunks of vertices, each the same numbers as
            // the whole field there (`surface_field_range`)
            let loads = &self.loads;
            let chunk = field_chunk(self.displacement.len());
            if chunk >= self.displacement.len() {
                // one chunk: on this thread (a hand-over to the pool costs more than it saves)
                field.surface_field(loads, &mut self.displacement);
            } else {
                self.displacement
                    .par_chunks_mut(chunk)
                    .enumerate()
                    .for_each(|(i, out)| field.surface_field_range(loads, i * chunk, out));
            }
            if let Some(anchored) = &mut self.anchored {
                let count = (frame.anchor_count as usize).min(MAX_ANCHORS);
                let anchors = self
                    .to_interp
                    .iter()
                    .zip(&self.anchor_vertices)
                    .zip(&frame.displacement)
                    .take(count)
                    .map(|((&j, &v), d)| (j, v, Vec3::new(d[0], d[1], d[2])));
                anchored.correct(&mut self.interp, loads, anchors, &mut self.displacement);
            }
            return;
        }
        let count = (frame.anchor_count as usize).min(MAX_ANCHORS);
        self.anchor_disp.fill(Vec3::zeros());
        for (j, &i) in self.to_interp.iter().enumerate().take(count) {
            let d = frame.displacement[j];
            if let Some(slot) = self.anchor_disp.get_mut(i) {
                *slot = Vec3::new(d[0], d[1], d[2]);
            }
        }
        self.contacts.clear();
        self.contacts.extend(
            frame.contacts[..regions]
                .iter()
                .map(wire_bridge::region::influence),
        );
        self.interp
            .apply(&self.anchor_disp, &self.contacts, &mut self.displacement);
    }

    /// Whether every deformed coordinate `x + u` of the last [`apply`](Self::apply) is finite
    /// and fits an `f32` (what the `mesh` topic carries). A frame with huge finite anchor
    /// displacements (1e300 m) interpolates to values that are finite in `f64` but infinite
    /// in `f32`; the worker drops such a frame ([`reset`](Self::reset)) instead of publishing
    /// infinities.
    pub fn shape_is_finite(&self) -> bool {
        let max = f64::from(f32::MAX);
        self.object
            .positions()
            .iter()
            .zip(&self.displacement)
            .all(|(x, u)| (0..3).all(|c| (x[c] + u[c]).abs() <= max))
    }

    /// Back to the rest shape (zero displacement).
    pub fn reset(&mut self) {
        self.displacement.fill(Vec3::zeros());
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

/// Vertices per parallel chunk of the tier's field: about four chunks per core, at least
/// 16 384 (each chunk prepares every load again: its nearest vertex, its compliance, the ring's
/// beam table).
fn field_chunk(vertices: usize) -> usize {
    let per = vertices.div_ceil(4 * rayon::current_num_threads().max(1));
    per.max(16_384)
}

/// The snapshot of the paper's ring (default dimensions) meshed with `major_segments` x
/// `tube_segments` vertices, default anchors and the default interpolation (logarithmic falloff,
/// geodesic distance, up to 8 contacts).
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
    Ok(wire_bridge::snapshot::of(
        &ring,
        &anchors,
        &InterpParameters::default(),
        SnapshotRecord {
            name: ring.name().to_owned(),
            rate_hz: 1000.0,
            effects: vec!["contact_force=duffing".into(), "circular_beams".into()],
            parameters: Vec::new(),
            field: Default::default(),
        },
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use deform_core::interp::Falloff;

    #[test]
    fn the_worker_follows_the_snapshot_interpolation_section() {
        let mut s = ring_snapshot(16, 6).unwrap();
        s.interp.anchors_per_vertex = 3;
        s.interp.falloff = 1;
        let scene = DeformedScene::new(&s, 0, None).unwrap();
        assert_eq!(scene.interp_parameters(), interp_of(&s));
        assert_eq!(scene.interp_parameters().anchors_per_vertex, 3);
        assert_eq!(scene.interp_parameters().falloff, Falloff::Linear);
        // the record lists steer nothing
        s.effects = vec!["log_falloff".into()];
        s.parameters = vec![("interp.anchors_per_vertex".into(), "5".into())];
        assert_eq!(
            DeformedScene::new(&s, 0, None)
                .unwrap()
                .interp_parameters()
                .anchors_per_vertex,
            3
        );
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
    fn huge_finite_or_non_finite_displacements_are_not_a_finite_shape() {
        let s = ring_snapshot(16, 6).unwrap();
        let mut scene = DeformedScene::new(&s, 0, None).unwrap();
        let mut f = AnchorFrame {
            anchor_count: s.anchors.len() as u32,
            ..AnchorFrame::default()
        };
        f.displacement[0] = [1e-3, 0.0, 0.0];
        scene.apply(&f);
        assert!(scene.shape_is_finite());
        // finite in f64, infinite in f32: caught
        for bad in [1e300, 1e39] {
            f.displacement[0] = [bad, 0.0, 0.0];
            scene.apply(&f);
            assert!(!scene.shape_is_finite(), "{bad}");
            scene.reset();
            assert!(scene.shape_is_finite());
            assert_eq!(scene.max_displacement(), 0.0);
        }
        // whatever the interpolator makes of non-finite input, a shape that passes the check
        // is finite in f32
        let mut out = vec![0.0f32; 3 * scene.vertex_count()];
        for bad in [f64::INFINITY, f64::NAN, -1e300] {
            f.displacement[1] = [0.0, bad, 0.0];
            scene.apply(&f);
            if scene.shape_is_finite() {
                scene.write_positions(&mut out);
                assert!(out.iter().all(|x| x.is_finite()), "{bad}");
            }
        }
    }

    /// Any anchor frame off the wire (counts beyond the capacities, NaN, infinities, 1e300,
    /// degenerate contact regions): interpolation never panics, and a shape that passes
    /// `shape_is_finite` is finite in `f32` (what the worker publishes).
    mod hostile_frames {
        use super::*;
        use proptest::prelude::*;

        fn value() -> impl Strategy<Value = f64> {
            prop_oneof![
                Just(f64::NAN),
                Just(f64::INFINITY),
                Just(f64::NEG_INFINITY),
                Just(1e300),
                Just(-1e300),
                Just(0.0),
                Just(f64::MIN_POSITIVE),
                -0.01..0.01f64,
            ]
        }

        fn triple() -> impl Strategy<Value = [f64; 3]> {
            [value(), value(), value()]
        }

        proptest! {
            #![proptest_config(ProptestConfig::with_cases(64))]
            #[test]
            fn any_frame_interpolates_without_panic(
                anchor_count in any::<u32>(),
                contact_count in any::<u32>(),
                disp in proptest::collection::vec(triple(), 4),
                regions in proptest::collection::vec((triple(), triple(), value(), value()), 1..4),
            ) {
                let s = ring_snapshot(12, 6).unwrap();
                let mut scene = DeformedScene::new(&s, 0, None).unwrap();
                let mut f = AnchorFrame { anchor_count, contact_count, ..AnchorFrame::default() };
                for (j, d) in disp.iter().enumerate() {
                    f.displacement[j] = *d;
                }
                for (k, (p, n, depth, radius)) in regions.iter().enumerate() {
                    f.contacts[k].point = *p;
                    f.contacts[k].normal = *n;
                    f.contacts[k].depth = *depth;
                    f.contacts[k].radius = *radius;
                }
                scene.apply(&f);
                if scene.shape_is_finite() {
                    let mut out = vec![0.0f32; 3 * scene.vertex_count()];
                    scene.write_positions(&mut out);
                    prop_assert!(out.iter().all(|x| x.is_finite()));
                }
            }
        }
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

    /// A ring snapshot whose field section names the `skeleton` tier (Table I rubber).
    fn ring_snapshot_with_field(major: u32, tube: u32) -> SceneSnapshot {
        use deform_core::physical::{Calibration, PhysicalParameters, RingGeometry, Structure};
        let mut s = ring_snapshot(major, tube).unwrap();
        let g = RingParameters::default();
        s.field = wire_bridge::snapshot::field_section(&PhysicalParameters {
            youngs_modulus: 3.0e6,
            poisson_ratio: 0.47,
            max_contacts: 4,
            max_tools: 1,
            rebuild_tolerance: 0.0,
            structure: Structure::Ring(RingGeometry {
                centre: Point3::new(0.0, 0.0, g.major_radius + g.tube_radius),
                axis: Vec3::y_axis(),
                major_radius: g.major_radius,
                tube_radius: g.tube_radius,
            }),
            calibration: Calibration::default(),
        });
        s
    }

    /// A snapshot of the `skeleton` tier makes the worker draw the tier's own field from the
    /// frame's regions (the anchors' displacements play no part), the same field the tier
    /// computes; the ring pressed at its top moves down there and out at its sides.
    #[test]
    fn a_skeleton_snapshot_draws_the_tiers_field() {
        let s = ring_snapshot_with_field(32, 8);
        let mut scene = DeformedScene::new(&s, 0, None).unwrap();
        assert!(scene.draws_tier_field());
        assert!(
            !DeformedScene::new(&ring_snapshot(32, 8).unwrap(), 0, None)
                .unwrap()
                .draws_tier_field()
        );
        let g = RingParameters::default();
        let top = 2.0 * (g.major_radius + g.tube_radius);
        let mut f = AnchorFrame {
            anchor_count: 1,
            contact_count: 1,
            ..AnchorFrame::default()
        };
        f.displacement[0] = [1.0, 1.0, 1.0]; // ignored by the tier's field
        f.contacts[0].point = [0.0, 0.0, top];
        f.contacts[0].normal = [0.0, 0.0, 1.0];
        f.contacts[0].depth = 1.0e-3;
        f.contacts[0].radius = 2.0e-3;
        f.contacts[0].force = [0.0, 0.0, -0.5];
        scene.apply(&f);
        let object = scene.object();
        let centre = Point3::new(0.0, 0.0, 0.5 * top);
        let (mut down, mut out) = (0, 0);
        for (x, u) in object.positions().iter().zip(scene.displacement()) {
            let r = x - centre;
            if r.z > 0.95 * r.norm() && r.norm() > g.major_radius {
                assert!(u.z < 0.0, "top vertex {r} moved {u}");
                down += 1;
            }
            if r.z.abs() < 0.1 * r.norm() && r.x.abs() > g.major_radius {
                assert!(u.x * r.x > 0.0, "side vertex {r} moved {u}");
                out += 1;
            }
        }
        assert!(down >= 1 && out >= 2, "{down} top and {out} side vertices");
        assert!(
            scene.max_displacement() < 0.01,
            "no anchor's 1 m displacement leaks in"
        );
    }

    /// A snapshot of the `precomputed` tier (field kind 2) makes the worker draw the same
    /// load-path field corrected to the frame's anchor displacements: the drawn surface passes
    /// through every anchor the frame moves, exactly, and is the plain field where the frame
    /// moves no anchor beyond it.
    #[test]
    fn a_precomputed_snapshot_draws_the_field_through_the_frames_anchors() {
        let mut s = ring_snapshot_with_field(32, 8);
        let mut plain = DeformedScene::new(&s, 0, None).unwrap();
        s.field.kind = 2;
        let mut scene = DeformedScene::new(&s, 0, None).unwrap();
        assert!(scene.draws_tier_field());
        let g = RingParameters::default();
        let top = 2.0 * (g.major_radius + g.tube_radius);
        let mut f = AnchorFrame {
            anchor_count: s.anchors.len() as u32,
            contact_count: 1,
            ..AnchorFrame::default()
        };
        f.contacts[0].point = [0.0, 0.0, top];
        f.contacts[0].normal = [0.0, 0.0, 1.0];
        f.contacts[0].depth = 1.0e-3;
        f.contacts[0].radius = 2.0e-3;
        f.contacts[0].force = [0.0, 0.0, -0.5];
        plain.apply(&f);
        for (j, a) in s.anchors.iter().enumerate() {
            let u = plain.displacement()[a.vertex as usize];
            // the tier's anchors: the field's own motion there, 30 % larger, plus 0.1 mm along x
            f.displacement[j] = [1.3 * u.x + 1.0e-4, 1.3 * u.y, 1.3 * u.z];
        }
        scene.apply(&f);
        let p = Point3::from(f.contacts[0].point);
        let mut checked = 0;
        for (j, a) in s.anchors.iter().enumerate() {
            let got = scene.displacement()[a.vertex as usize];
            if (Point3::from(a.position) - p).norm() < 0.01 {
                // an anchor under the probe: the contact's field wins there (the drawn surface
                // meets the probe)
                let field = plain.displacement()[a.vertex as usize];
                assert!((got - field).norm() < 1e-12, "anchor {j} under the probe");
                continue;
            }
            checked += 1;
            let want = Vec3::from(f.displacement[j]);
            assert!(
                (got - want).norm() < 1e-12,
                "anchor {j}: drawn {got}, frame {want}"
            );
        }
        assert!(checked >= 4, "{checked} anchors away from the probe");
        // with the frame's anchors where the field puts them, nothing is corrected
        for (j, a) in s.anchors.iter().enumerate() {
            let u = plain.displacement()[a.vertex as usize];
            f.displacement[j] = [u.x, u.y, u.z];
        }
        scene.apply(&f);
        for (u, w) in scene.displacement().iter().zip(plain.displacement()) {
            assert!((u - w).norm() <= 1e-15 + 1e-12 * w.norm(), "{u} vs {w}");
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]
        /// Any contact regions (huge, tiny, non-finite, zero normals) give the tier's field
        /// without a panic, and a shape the check passes writes finite positions.
        #[test]
        fn any_regions_give_a_finite_tier_field(
            regions in proptest::collection::vec(
                (proptest::array::uniform3(-1.0e3..1.0e3f64),
                 proptest::array::uniform3(-1.0..1.0f64),
                 proptest::prop_oneof![proptest::prelude::Just(f64::NAN), -1.0..1.0f64],
                 proptest::array::uniform3(-1.0e4..1.0e4f64)),
                0..=MAX_CONTACTS),
        ) {
            let s = ring_snapshot_with_field(12, 6);
            let mut scene = DeformedScene::new(&s, 0, None).unwrap();
            let mut f = AnchorFrame { contact_count: regions.len() as u32, ..AnchorFrame::default() };
            for (k, (p, n, depth, force)) in regions.iter().enumerate() {
                f.contacts[k].point = *p;
                f.contacts[k].normal = *n;
                f.contacts[k].depth = *depth;
                f.contacts[k].radius = 1.0e-3;
                f.contacts[k].force = *force;
            }
            scene.apply(&f);
            proptest::prop_assert!(scene.displacement().iter().all(|u| u.iter().all(|c| c.is_finite())));
            if scene.shape_is_finite() {
                let mut out = vec![0.0f32; 3 * scene.vertex_count()];
                scene.write_positions(&mut out);
                proptest::prop_assert!(out.iter().all(|x| x.is_finite()));
            }
        }
    }
}
