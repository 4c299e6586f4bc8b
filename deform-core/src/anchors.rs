//! Anchor points: the clamped ends of the skeleton's beams (docs/model.md §3.4).
//!
//! Model: anchors are extremal points of the undeformed surface that capture its geometric
//! character \[L&X via paper\]; they sit on the outer surface and on the hole surface
//! \[paper\]; the half shell has 5 outer + 5 inner anchors (Figs. 5, 8) \[paper\]. Selection is
//! by support-function extremes along a set of directions [our choice]:
//!
//! ```text
//! c, c_h      area-weighted centroids of the outer and the hole vertices
//! e1, e2, e3  PCA axes of the outer vertices (area-weighted covariance, by decreasing variance)
//! directions  PcaAxesAndDiagonals: ±e1, ±e2, ±e3, (±e1 ± e2 ± e3)/√3            (14)
//!             Sphere { m }:        m Fibonacci-sphere directions
//!             Fan { a, b, m, θ0, θ1 }: cos θ_i a + sin θ_i b, θ_i evenly in [θ0, θ1]
//! outer anchor for u:  argmax over non-support Outer vertices of (x - c)   · u
//! inner anchor for u:  argmax over non-support Hole  vertices of (x - c_h) · u
//! dedup:      walk the candidates in direction order; keep one unless it lies within
//!             δ = dedup_fraction · bbox diagonal of an anchor already kept of the same kind
//!             (outer and inner anchors are deduplicated separately: across a 10 mm wall
//!             they are meant to pair up)
//! count:      None -> every distinct extreme; Some(n) -> the first n distinct ones, an
//!             error if fewer exist (add directions or lower dedup_fraction)
//! exclusion:  per contact region, anchors with |A_j - P| < L_min are not used,
//!             L_min = max(3 a_c, 0.1 · bbox diagonal)                                [m]
//! ```
//!
//! Support vertices are never anchors: they are zero-displacement nodes (§3.0, step 8).
//! Explicit anchors may be given as vertex indices or as points snapped to the nearest vertex.
//! Units: metres.

use crate::math::{Mat3, Point3, Real, UnitVec3, Vec3};
use crate::mesh::{ElasticObject, SurfaceKind};

/// Which surface an anchor sits on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum AnchorKind {
    /// On the outer surface.
    Outer,
    /// On the hole (inner) surface.
    Inner,
}

impl AnchorKind {
    fn of(kind: SurfaceKind) -> Self {
        match kind {
            SurfaceKind::Outer => Self::Outer,
            SurfaceKind::Hole => Self::Inner,
        }
    }
}

/// One anchor: a rest-mesh vertex.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Anchor {
    /// Rest position \[m\] (the vertex position).
    pub position: Point3,
    /// The mesh vertex it sits on.
    pub vertex: u32,
    /// Outer or inner (hole) anchor.
    pub kind: AnchorKind,
    /// Outward unit normal of the surface at the anchor (the vertex normal).
    pub normal: UnitVec3,
}

/// A set of directions whose support-function extremes become anchors (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DirectionSet {
    /// ±e1, ±e2, ±e3 and the 8 diagonals of the PCA axes: 14 directions, for 3-D-ish objects.
    PcaAxesAndDiagonals,
    /// `count` directions spread evenly over the unit sphere (Fibonacci lattice).
    Sphere {
        /// Number of directions (>= 1).
        count: u32,
    },
    /// A fan in the plane spanned by `a` and `b` (for swept or revolved objects).
    Fan {
        /// Direction at angle 0.
        a: UnitVec3,
        /// Direction at angle π/2 (need not be exactly orthogonal to `a`; it is
        /// Gram-Schmidt-orthogonalised).
        b: UnitVec3,
        /// Number of directions (>= 1).
        count: u32,
        /// First angle \[rad\].
        start: Real,
        /// Last angle \[rad\] (inclusive when `count > 1`).
        end: Real,
    },
}

/// How to choose anchors automatically. `Default`: the 14 PCA directions on both surfaces,
/// every distinct extreme kept, dedup at 0.1 × bbox diagonal (docs/model.md §3.4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AnchorParameters {
    /// Directions for the outer anchors.
    pub outer_directions: DirectionSet,
    /// Number of outer anchors (`None`: all distinct extremes).
    pub outer_count: Option<usize>,
    /// Directions for the inner (hole) anchors; ignored on an object without a hole unless
    /// `inner_count` asks for some.
    pub inner_directions: DirectionSet,
    /// Number of inner anchors (`None`: all distinct extremes; 0 anchors on a solid).
    pub inner_count: Option<usize>,
    /// Dedup radius as a fraction of the bbox diagonal. Default 0.1 (§3.4 step 5).
    pub dedup_fraction: Real,
}

impl Default for AnchorParameters {
    fn default() -> Self {
        Self {
            outer_directions: DirectionSet::PcaAxesAndDiagonals,
            outer_count: None,
            inner_directions: DirectionSet::PcaAxesAndDiagonals,
            inner_count: None,
            dedup_fraction: 0.1,
        }
    }
}

impl AnchorParameters {
    /// The paper's half-shell anchors (Fig. 5): a fan of 0°, 45°, 90°, 135°, 180° in the
    /// xz plane (the shell's section plane, axis z), 5 outer + 5 inner.
    pub fn half_shell() -> Self {
        let fan = DirectionSet::Fan {
            a: UnitVec3::new_unchecked(Vec3::x()),
            b: UnitVec3::new_unchecked(Vec3::z()),
            count: 5,
            start: 0.0,
            end: std::f64::consts::PI,
        };
        Self {
            outer_directions: fan,
            outer_count: Some(5),
            inner_directions: fan,
            inner_count: Some(5),
            dedup_fraction: 0.1,
        }
    }

    /// `outer` + `inner` anchors from `4 × count` Fibonacci directions each, dedup at
    /// `dedup_fraction` (a way to ask for many anchors, e.g. for benches).
    pub fn spread(outer: usize, inner: usize, dedup_fraction: Real) -> Self {
        let dirs = |n: usize| DirectionSet::Sphere {
            count: (4 * n.max(1)).min(u32::MAX as usize) as u32,
        };
        Self {
            outer_directions: dirs(outer),
            outer_count: Some(outer),
            inner_directions: dirs(inner),
            inner_count: Some(inner),
            dedup_fraction,
        }
    }
}

/// Why anchors could not be chosen.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum AnchorSelectError {
    /// The request yields no anchor at all (a count of 0 outer anchors, or an empty explicit
    /// list). Fix: ask for at least one.
    #[error("no anchors requested")]
    ZeroAnchors,
    /// More anchors of a kind than there are non-support vertices of that kind.
    /// Fix: lower the count.
    #[error("{requested} {kind:?} anchors requested, but only {available} candidate vertices")]
    MoreThanVertices {
        /// Which kind.
        kind: AnchorKind,
        /// The requested count.
        requested: usize,
        /// Non-support vertices of that kind.
        available: usize,
    },
    /// Inner anchors requested on an object without a hole surface. Fix: set
    /// `inner_count` to `None` or `Some(0)`, or tag the hole surface.
    #[error("inner anchors requested, but the object has no hole surface")]
    InnerOnSolid,
    /// Fewer distinct extremes than requested. Fix: add directions, or lower
    /// `dedup_fraction`.
    #[error("{requested} {kind:?} anchors requested, only {found} distinct extremes found")]
    TooFewDistinct {
        /// Which kind.
        kind: AnchorKind,
        /// The requested count.
        requested: usize,
        /// How many distinct extremes the directions gave.
        found: usize,
    },
    /// A parameter is out of range (`dedup_fraction` negative or non-finite, a direction
    /// count of 0, fan axes parallel or non-finite angles). Fix: see `name`.
    #[error("invalid anchor parameter `{name}`")]
    InvalidParameter {
        /// The offending field.
        name: &'static str,
    },
    /// An explicit vertex index is `>=` the vertex count. Fix: index the object's mesh.
    #[error("explicit anchor {index}: vertex {vertex} out of range")]
    VertexOutOfRange {
        /// Position in the explicit list.
        index: usize,
        /// The vertex given.
        vertex: u32,
    },
    /// An explicit anchor is a support vertex (support is fixed; anchors must move).
    /// Fix: pick a vertex off the support.
    #[error("explicit anchor {index}: vertex {vertex} is a support vertex")]
    SupportVertex {
        /// Position in the explicit list.
        index: usize,
        /// The vertex given or snapped to.
        vertex: u32,
    },
    /// Two explicit anchors are (or snap to) the same vertex. Fix: remove one.
    #[error("explicit anchors {first} and {second} are both vertex {vertex}")]
    DuplicateVertex {
        /// Earlier position in the list.
        first: usize,
        /// Later position in the list.
        second: usize,
        /// The shared vertex.
        vertex: u32,
    },
    /// An explicit point is farther than allowed from its nearest vertex. Fix: move the
    /// point onto the surface, or raise `max_distance`.
    #[error(
        "explicit anchor {index} is {distance} m from the nearest vertex (max {max_distance} m)"
    )]
    TooFarFromSurface {
        /// Position in the explicit list.
        index: usize,
        /// Distance to the nearest vertex \[m\].
        distance: Real,
        /// The allowed maximum \[m\].
        max_distance: Real,
    },
}

/// The anchors of one object, outer ones first.
#[derive(Debug, Clone, PartialEq)]
pub struct AnchorSet {
    anchors: Vec<Anchor>,
    outer: usize,
}

/// `L_min = max(3 a_c, 0.1 · bbox diagonal)` \[m\]: anchors nearer than this to a contact point
/// are excluded for that contact (§3.4 step 7).
///
/// # Example
/// ```
/// use deform_core::anchors::exclusion_radius;
/// assert_eq!(exclusion_radius(0.005, 0.3), 0.03);
/// assert_eq!(exclusion_radius(0.02, 0.3), 0.06);
/// ```
pub fn exclusion_radius(contact_radius: Real, bbox_diagonal: Real) -> Real {
    (3.0 * contact_radius).max(0.1 * bbox_diagonal)
}

impl AnchorSet {
    /// Chooses anchors by support-function extremes (module docs).
    ///
    /// # Errors
    /// [`AnchorSelectError`]: zero outer anchors, counts above the candidate vertices,
    /// inner anchors on a solid, too few distinct extremes, bad parameters.
    ///
    /// # Example
    /// ```
    /// use deform_core::anchors::{AnchorParameters, AnchorSet};
    /// use deform_core::mesh::generators;
    /// let shell = generators::half_ellipse_shell(&Default::default()).unwrap();
    /// let a = AnchorSet::select(&shell, &AnchorParameters::half_shell()).unwrap();
    /// assert_eq!((a.outer_count(), a.inner_count()), (5, 5));
    /// ```
    pub fn select(object: &ElasticObject, p: &AnchorParameters) -> Result<Self, AnchorSelectError> {
        if !(p.dedup_fraction.is_finite() && p.dedup_fraction >= 0.0) {
            return Err(AnchorSelectError::InvalidParameter {
                name: "dedup_fraction",
            });
        }
        if p.outer_count == Some(0) {
            return Err(AnchorSelectError::ZeroAnchors);
        }
        let inner_wanted = !matches!(p.inner_count, None | Some(0));
        if inner_wanted && !object.has_hole() {
            return Err(AnchorSelectError::InnerOnSolid);
        }
        let axes = pca_axes(object);
        let delta = p.dedup_fraction * object.bbox_diagonal();
        let mut anchors = Vec::new();
        pick(
            object,
            SurfaceKind::Outer,
            &p.outer_directions,
            p.outer_count,
            &axes,
            delta,
            &mut anchors,
        )?;
        let outer = anchors.len();
        if object.has_hole() && p.inner_count != Some(0) {
            pick(
                object,
                SurfaceKind::Hole,
                &p.inner_directions,
                p.inner_count,
                &axes,
                delta,
                &mut anchors,
            )?;
        }
        if anchors.is_empty() {
            return Err(AnchorSelectError::ZeroAnchors);
        }
        Ok(Self { anchors, outer })
    }

    /// Anchors at the given vertices (kind from the vertex's surface tag).
    ///
    /// # Errors
    /// [`AnchorSelectError::ZeroAnchors`], [`VertexOutOfRange`](AnchorSelectError::VertexOutOfRange),
    /// [`SupportVertex`](AnchorSelectError::SupportVertex),
    /// [`DuplicateVertex`](AnchorSelectError::DuplicateVertex).
    pub fn from_vertices(
        object: &ElasticObject,
        vertices: &[u32],
    ) -> Result<Self, AnchorSelectError> {
        if vertices.is_empty() {
            return Err(AnchorSelectError::ZeroAnchors);
        }
        let n = object.vertex_count();
        for (index, &vertex) in vertices.iter().enumerate() {
            if vertex as usize >= n {
                return Err(AnchorSelectError::VertexOutOfRange { index, vertex });
            }
            if object.support()[vertex as usize] {
                return Err(AnchorSelectError::SupportVertex { index, vertex });
            }
            if let Some(first) = vertices[..index].iter().position(|v| *v == vertex) {
                return Err(AnchorSelectError::DuplicateVertex {
                    first,
                    second: index,
                    vertex,
                });
            }
        }
        let make = |v: u32| Anchor {
            position: object.positions()[v as usize],
            vertex: v,
            kind: AnchorKind::of(object.surface()[v as usize]),
            normal: object.normals()[v as usize],
        };
        let mut anchors: Vec<Anchor> = vertices.iter().map(|&v| make(v)).collect();
        // Outer first, keeping the given order within each kind.
        anchors.sort_by_key(|a| a.kind == AnchorKind::Inner);
        let outer = anchors
            .iter()
            .filter(|a| a.kind == AnchorKind::Outer)
            .count();
        Ok(Self { anchors, outer })
    }

    /// Anchors at the vertices nearest to the given points; each point must lie within
    /// `max_distance` \[m\] of its vertex.
    ///
    /// # Errors
    /// As [`from_vertices`](Self::from_vertices), plus
    /// [`TooFarFromSurface`](AnchorSelectError::TooFarFromSurface) and
    /// [`InvalidParameter`](AnchorSelectError::InvalidParameter) for a negative or NaN
    /// `max_distance`.
    ///
    /// # Example
    /// ```
    /// use deform_core::anchors::{AnchorSelectError, AnchorSet};
    /// use deform_core::math::Point3;
    /// use deform_core::mesh::generators;
    /// let cyl = generators::holed_cylinder(&Default::default()).unwrap();
    /// let a = AnchorSet::from_points(&cyl, &[Point3::new(0.040, 0.0, 0.1)], 1e-3).unwrap();
    /// assert_eq!(a.len(), 1);
    /// let far = AnchorSet::from_points(&cyl, &[Point3::new(0.0, 0.0, 0.05)], 1e-3);
    /// assert!(matches!(far, Err(AnchorSelectError::TooFarFromSurface { .. })));
    /// ```
    pub fn from_points(
        object: &ElasticObject,
        points: &[Point3],
        max_distance: Real,
    ) -> Result<Self, AnchorSelectError> {
        if max_distance.is_nan() || max_distance < 0.0 {
            return Err(AnchorSelectError::InvalidParameter {
                name: "max_distance",
            });
        }
        let mut vertices = Vec::with_capacity(points.len());
        for (index, q) in points.iter().enumerate() {
            let (v, d2) = object
                .positions()
                .iter()
                .enumerate()
                .map(|(v, x)| (v, (x - q).norm_squared()))
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap_or((0, Real::INFINITY));
            let distance = d2.sqrt();
            if distance.is_nan() || distance > max_distance {
                return Err(AnchorSelectError::TooFarFromSurface {
                    index,
                    distance,
                    max_distance,
                });
            }
            vertices.push(v as u32);
        }
        Self::from_vertices(object, &vertices)
    }

    /// Number of anchors.
    pub fn len(&self) -> usize {
        self.anchors.len()
    }

    /// Whether there are no anchors (never true for a set built by this module).
    pub fn is_empty(&self) -> bool {
        self.anchors.is_empty()
    }

    /// The anchors, outer ones first.
    pub fn as_slice(&self) -> &[Anchor] {
        &self.anchors
    }

    /// Number of outer anchors (they come first).
    pub fn outer_count(&self) -> usize {
        self.outer
    }

    /// Number of inner anchors (after the outer ones).
    pub fn inner_count(&self) -> usize {
        self.anchors.len() - self.outer
    }

    /// Appends to `out` the indices of the anchors at least `l_min` \[m\] from `p` (the
    /// admissible anchors of a contact at `p`; see [`exclusion_radius`]). No allocation
    /// beyond what `out` does.
    pub fn admissible(&self, p: &Point3, l_min: Real, out: &mut impl Extend<usize>) {
        out.extend(
            self.anchors
                .iter()
                .enumerate()
                .filter(|(_, a)| (a.position - p).norm() >= l_min)
                .map(|(j, _)| j),
        );
    }
}

/// Area-weighted centroid of the vertices of `kind` (all vertices if none).
fn centroid(object: &ElasticObject, kind: SurfaceKind) -> Point3 {
    let mut sum = Vec3::zeros();
    let mut w = 0.0;
    for ((x, k), a) in object
        .positions()
        .iter()
        .zip(object.surface())
        .zip(object.vertex_areas())
    {
        if *k == kind {
            sum += x.coords * *a;
            w += a;
        }
    }
    if w > 0.0 {
        Point3::from(sum / w)
    } else {
        Point3::origin()
    }
}

/// PCA axes of the outer vertices, by decreasing variance (right-handed).
fn pca_axes(object: &ElasticObject) -> [Vec3; 3] {
    let c = centroid(object, SurfaceKind::Outer);
    let mut cov = Mat3::zeros();
    for ((x, k), a) in object
        .positions()
        .iter()
        .zip(object.surface())
        .zip(object.vertex_areas())
    {
        if *k == SurfaceKind::Outer {
            let d = x - c;
            cov += d * d.transpose() * *a;
        }
    }
    let eig = cov.symmetric_eigen();
    let mut idx = [0usize, 1, 2];
    idx.sort_by(|&i, &j| eig.eigenvalues[j].total_cmp(&eig.eigenvalues[i]));
    let e1: Vec3 = eig.eigenvectors.column(idx[0]).into();
    let e2: Vec3 = eig.eigenvectors.column(idx[1]).into();
    let e3 = e1.cross(&e2);
    if !(e1.iter().chain(e2.iter()).chain(e3.iter())).all(|v| v.is_finite()) || e3.norm() < 0.5 {
        return [Vec3::x(), Vec3::y(), Vec3::z()];
    }
    [e1, e2, e3]
}

fn directions(set: &DirectionSet, axes: &[Vec3; 3]) -> Result<Vec<Vec3>, AnchorSelectError> {
    let invalid = |name| Err(AnchorSelectError::InvalidParameter { name });
    match *set {
        DirectionSet::PcaAxesAndDiagonals => {
            let [e1, e2, e3] = *axes;
            let mut d = vec![e1, -e1, e2, -e2, e3, -e3];
            for s1 in [1.0, -1.0] {
                for s2 in [1.0, -1.0] {
                    for s3 in [1.0, -1.0] {
                        d.push((e1 * s1 + e2 * s2 + e3 * s3) / 3f64.sqrt());
                    }
                }
            }
            Ok(d)
        }
        DirectionSet::Sphere { count } => {
            if count == 0 {
                return invalid("count");
            }
            let n = count as Real;
            let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
            Ok((0..count)
                .map(|i| {
                    let z = 1.0 - 2.0 * (i as Real + 0.5) / n;
                    let r = (1.0 - z * z).max(0.0).sqrt();
                    let phi = golden * i as Real;
                    Vec3::new(r * phi.cos(), r * phi.sin(), z)
                })
                .collect())
        }
        DirectionSet::Fan {
            a,
            b,
            count,
            start,
            end,
        } => {
            if count == 0 {
                return invalid("count");
            }
            if !(start.is_finite() && end.is_finite()) {
                return invalid("start/end");
            }
            let a = a.into_inner();
            let b = b.into_inner() - a * a.dot(&b);
            let Some(b) = b.try_normalize(1e-9) else {
                return invalid("a/b");
            };
            Ok((0..count)
                .map(|i| {
                    let t = if count == 1 {
                        start
                    } else {
                        start + (end - start) * i as Real / (count - 1) as Real
                    };
                    a * t.cos() + b * t.sin()
                })
                .collect())
        }
    }
}

fn pick(
    object: &ElasticObject,
    kind: SurfaceKind,
    set: &DirectionSet,
    count: Option<usize>,
    axes: &[Vec3; 3],
    delta: Real,
    out: &mut Vec<Anchor>,
) -> Result<(), AnchorSelectError> {
    let akind = AnchorKind::of(kind);
    let candidates: Vec<u32> = (0..object.vertex_count() as u32)
        .filter(|&v| object.surface()[v as usize] == kind && !object.support()[v as usize])
        .collect();
    if let Some(n) = count
        && n > candidates.len()
    {
        return Err(AnchorSelectError::MoreThanVertices {
            kind: akind,
            requested: n,
            available: candidates.len(),
        });
    }
    if candidates.is_empty() {
        return Ok(());
    }
    let c = centroid(object, kind);
    let first = out.len();
    let pos = object.positions();
    // Every distinct extreme first; a requested count then keeps a well-spread subset
    // (farthest-point sampling), so a count smaller than the directions does not keep only
    // the first directions' extremes (the Fibonacci lattice starts at a pole).
    for u in directions(set, axes)? {
        let best = candidates
            .iter()
            .copied()
            .max_by(|&i, &j| {
                (pos[i as usize] - c)
                    .dot(&u)
                    .total_cmp(&(pos[j as usize] - c).dot(&u))
                    .then(j.cmp(&i)) // ties: the lower index wins
            })
            .unwrap_or(candidates[0]);
        let x = pos[best as usize];
        let duplicate = out[first..]
            .iter()
            .any(|a| a.vertex == best || (a.position - x).norm() < delta);
        if !duplicate {
            out.push(Anchor {
                position: x,
                vertex: best,
                kind: akind,
                normal: object.normals()[best as usize],
            });
        }
    }
    if let Some(n) = count
        && out.len() - first > n
    {
        let distinct = out.split_off(first);
        let mut keep = vec![false; distinct.len()];
        keep[0] = true;
        let mut gap: Vec<Real> = distinct
            .iter()
            .map(|a| (a.position - distinct[0].position).norm())
            .collect();
        for _ in 1..n {
            let (far, _) = gap.iter().enumerate().filter(|(i, _)| !keep[*i]).fold(
                (0, Real::NEG_INFINITY),
                |b, (i, &g)| if g > b.1 { (i, g) } else { b },
            );
            keep[far] = true;
            for (g, a) in gap.iter_mut().zip(&distinct) {
                *g = g.min((a.position - distinct[far].position).norm());
            }
        }
        out.extend(
            distinct
                .into_iter()
                .zip(keep)
                .filter(|(_, k)| *k)
                .map(|(a, _)| a),
        );
    }
    let found = out.len() - first;
    if let Some(n) = count
        && found < n
    {
        return Err(AnchorSelectError::TooFewDistinct {
            kind: akind,
            requested: n,
            found,
        });
    }
    Ok(())
}
