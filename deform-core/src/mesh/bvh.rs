//! A static bounding-volume hierarchy over the triangles of the rest surface, for the servo
//! thread's contact queries: nearest surface point to a point or a segment (the probe's core)
//! and the first crossing of a segment (the probe centre's path in one tick).
//!
//! # Model
//!
//! ```text
//! build (once, when the contact tracker is built, O(T log T)):
//!   a node of more than LEAF = 4 triangles splits at the median of the triangle centroids
//!   along the longest axis of their box; a node whose normals disagree (one more than 90
//!   degrees from their mean: a closed surface, both sides of a thin wall) splits at the
//!   median of the normals' component of widest spread instead, down to single triangles
//!   -> depth <= ceil(log2 T) + 1, T triangles (median split: both halves differ by at most
//!   one)
//!   bound of a node = the smaller in volume of
//!     its axis-aligned box, and
//!     its box oriented along m = the unit mean normal of its triangles (kept where the
//!     normals agree, |sum n_f A_f| >= sum A_f / 2), the tangents (t1, t2) a fixed function
//!     of m: thin along m, a patch's sagitta
//!   (an axis-aligned box of a tilted patch stands out of the surface by about its own size,
//!    so the leaves within reach of a probe would grow as ~ 1/edge as the mesh is refined;
//!    the oriented box stands out by the sagitta only, so they do not)
//! nearest(a0 a1, r):  branch and bound, nearer child first, a node is skipped when the
//!   lower bound of its distance to the segment is not below the best distance so far
//!   (initially r; by a relative 1e-12, so exact ties are not all visited)
//!     lower bound = distance of the segment's midpoint to the node's box - half its length
//!                   (and, for an axis-aligned box, the box-to-box distance to the
//!                    segment's own box)
//! first_crossing(a0 a1):  the segment against the boxes it meets (slab test in the box's
//!   frame), the least crossing parameter t in [0, 1] among the triangles of those leaves
//! ```
//!
//! Each query uses a fixed-size stack on the call stack (64 entries, more than the depth bound
//! of any mesh that fits in memory), so nothing allocates after the build, and it counts the
//! nodes and triangles it visits ([`BvhWork`]): the cost is O(log T) per query on a surface
//! whose triangles are not much larger than the probe, independent of the mesh size.
//!
//! Why not parry's BVH (the one in [`ElasticObject`](super::ElasticObject)'s queries): its
//! traversal stack is a `SmallVec` that spills to the heap past 32 entries, and it has no
//! segment-distance query nor a place to count the visited work \[our choice\].
//!
//! Units: metres.
//!
//! # Reference
//!
//! C. Ericson, *Real-Time Collision Detection* (2005), ch. 6 (bounding-volume hierarchies,
//! median split, §6.2.1) and §5.3.3 (segment against box, slab test).

use super::closest::{SegmentTriangle, closest_segment_triangle, segment_crosses_triangle};
use crate::math::{Point3, Real, Vec3};

/// Triangles per leaf at most (the split stops below it).
const LEAF: usize = 4;
/// Entries of a query's traversal stack: the depth bound of the median split for any mesh of
/// fewer than 2^60 triangles.
const STACK: usize = 64;

/// Work done by the queries of one tick: nodes whose box was tested and triangles whose exact
/// distance or crossing was computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct BvhWork {
    /// Boxes tested.
    pub nodes: u32,
    /// Triangles tested.
    pub triangles: u32,
}

#[derive(Debug, Clone, Copy)]
struct Node {
    /// The box's centre \[m\].
    centre: Point3,
    /// Its half extents along its axes \[m\].
    half: Vec3,
    /// Unit area-weighted mean normal of the node's triangles (zero when they cancel out).
    mean: Vec3,
    /// `tangents(axis)` of an oriented box's axis (the box's other two axes), computed once at
    /// the build: the queries read them for every box they test.
    frame: (Vec3, Vec3),
    /// The cosine of the widest angle between `mean` and a triangle's normal, rounded down
    /// (-1 without a mean): the normals lie in this cone.
    cone: f32,
    /// Whether the box is oriented along `mean` (else axis-aligned).
    oriented: bool,
    /// Leaf: the first index into `order`; internal: the left child (the right is `first + 1`).
    first: u32,
    /// Leaf: its triangle count (> 0); internal: 0.
    count: u32,
}

impl Node {
    /// `p` in the box's frame, relative to its centre.
    fn local(&self, p: &Point3) -> Vec3 {
        let d = p - self.centre;
        if self.oriented {
            let (t1, t2) = self.frame;
            Vec3::new(d.dot(&self.mean), d.dot(&t1), d.dot(&t2))
        } else {
            d
        }
    }

    /// A direction in the box's frame.
    fn local_dir(&self, v: &Vec3) -> Vec3 {
        if self.oriented {
            let (t1, t2) = self.frame;
            Vec3::new(v.dot(&self.mean), v.dot(&t1), v.dot(&t2))
        } else {
            *v
        }
    }

    /// Distance from `p` to the box (0 inside).
    fn distance(&self, p: &Point3) -> Real {
        let l = self.local(p);
        let mut d2 = 0.0;
        for k in 0..3 {
            let e = (l[k].abs() - self.half[k]).max(0.0);
            d2 += e * e;
        }
        d2.sqrt()
    }
}

/// The tangents of the unit normal `n`: a fixed function of it (the cross product with the
/// coordinate axis least aligned with it).
fn tangents(n: &Vec3) -> (Vec3, Vec3) {
    let e = if n.x.abs() <= n.y.abs() && n.x.abs() <= n.z.abs() {
        Vec3::x()
    } else if n.y.abs() <= n.z.abs() {
        Vec3::y()
    } else {
        Vec3::z()
    };
    let t1 = n.cross(&e).normalize();
    (t1, n.cross(&t1))
}

/// The bounding box of the triangles `faces`: the smaller in volume of the axis-aligned box
/// and the box along their mean normal (module docs).
fn bound(
    positions: &[Point3],
    triangles: &[[u32; 3]],
    crosses: &[(Vec3, Real)],
    faces: &[u32],
) -> Node {
    let aligned = fit(positions, triangles, faces, &Vec3::zeros());
    let mut sum = Vec3::zeros();
    let mut total = 0.0;
    for &f in faces {
        let (n, len) = crosses[f as usize];
        sum += n;
        total += len;
    }
    let mean = sum.try_normalize(1e-300).unwrap_or_else(Vec3::zeros);
    let cone = if mean == Vec3::zeros() {
        -1.0
    } else {
        faces
            .iter()
            .map(|&f| {
                let (n, len) = crosses[f as usize];
                if len > 0.0 { n.dot(&mean) / len } else { 1.0 }
            })
            .fold(1.0, Real::min)
    };
    let mut best = aligned;
    if sum.norm() >= 0.5 * total {
        let oriented = fit(positions, triangles, faces, &mean);
        let volume = |n: &Node| n.half.x * n.half.y * n.half.z;
        if volume(&oriented) < volume(&aligned) {
            best = oriented;
        }
    }
    best.mean = mean;
    // an oriented box's axes: its fit's axis is `mean`
    best.frame = if best.oriented {
        tangents(&mean)
    } else {
        (Vec3::zeros(), Vec3::zeros())
    };
    // rounded down so that the cone still holds every normal
    best.cone = ((cone as f32) - 1e-6).max(-1.0);
    best
}

/// The box of the triangles `faces` along `axis` (zero: axis-aligned).
fn fit(positions: &[Point3], triangles: &[[u32; 3]], faces: &[u32], axis: &Vec3) -> Node {
    let mut frame = Node {
        centre: Point3::origin(),
        half: Vec3::zeros(),
        mean: *axis,
        frame: (Vec3::zeros(), Vec3::zeros()),
        cone: -1.0,
        oriented: *axis != Vec3::zeros(),
        first: 0,
        count: 0,
    };
    let (mut lo, mut hi) = (
        Vec3::repeat(Real::INFINITY),
        Vec3::repeat(Real::NEG_INFINITY),
    );
    let aligned = *axis == Vec3::zeros();
    let (t1, t2) = if aligned {
        (Vec3::zeros(), Vec3::zeros())
    } else {
        tangents(axis)
    };
    for &f in faces {
        for &v in &triangles[f as usize] {
            let p = positions[v as usize].coords;
            let l = if aligned {
                p
            } else {
                Vec3::new(p.dot(axis), p.dot(&t1), p.dot(&t2))
            };
            lo = lo.inf(&l);
            hi = hi.sup(&l);
        }
    }
    let mid = (lo + hi) * 0.5;
    // back from the frame: centre = sum of the frame axes weighted by the local mid point
    frame.centre = if aligned {
        Point3::from(mid)
    } else {
        Point3::from(axis * mid.x + t1 * mid.y + t2 * mid.z)
    };
    // a little slack against the rounding of the frame change
    let scale = lo.abs().sup(&hi.abs()).max();
    frame.half = (hi - lo) * 0.5 + Vec3::repeat(1e-12 * scale);
    frame
}

/// The nearest surface point found by [`TriangleBvh::nearest`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BvhNearest {
    /// The triangle.
    pub face: u32,
    /// The nearest point on it \[m\].
    pub point: Point3,
    /// Its barycentric coordinates in the triangle.
    pub weights: [Real; 3],
    /// The nearest point of the query segment \[m\].
    pub core: Point3,
    /// Their distance \[m\] (0 when the segment crosses the surface).
    pub distance: Real,
}

/// A crossing found by [`TriangleBvh::first_crossing`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BvhCrossing {
    /// The triangle crossed first.
    pub face: u32,
    /// The segment parameter of the crossing, in `[0, 1]`.
    pub t: Real,
    /// The crossing point \[m\].
    pub point: Point3,
    /// Its barycentric coordinates in the triangle.
    pub weights: [Real; 3],
}

/// A static BVH over a triangle list (module docs). Built once; queries never allocate.
#[derive(Debug, Clone)]
pub struct TriangleBvh {
    nodes: Vec<Node>,
    order: Vec<u32>,
    depth: u32,
    triangle_count: usize,
}

impl TriangleBvh {
    /// Builds the hierarchy over `triangles` (indices into `positions`, all in range: a
    /// validated [`TriMesh`](super::TriMesh)). O(T log T) time, O(T) memory.
    ///
    /// # Example
    ///
    /// ```
    /// use deform_core::mesh::{generators, TriangleBvh, BvhWork};
    /// use deform_core::math::Point3;
    /// let ring = generators::ring(&Default::default()).unwrap();
    /// let m = ring.mesh();
    /// let bvh = TriangleBvh::new(m.positions(), m.triangles());
    /// let mut work = BvhWork::default();
    /// let top = Point3::new(0.0, 0.0, 0.145); // 5 mm above the ring's top
    /// let hit = bvh.nearest(m.positions(), m.triangles(), &top, &top, 0.01, None, &mut work);
    /// assert!((hit.unwrap().distance - 0.005).abs() < 1e-3);
    /// assert!(work.triangles <= 64); // a few leaves of 8, not the 2 304 triangles
    /// // Degenerate case: nothing within the search radius.
    /// assert!(bvh.nearest(m.positions(), m.triangles(), &top, &top, 1e-3, None, &mut work).is_none());
    /// ```
    #[must_use]
    pub fn new(positions: &[Point3], triangles: &[[u32; 3]]) -> Self {
        let t = triangles.len();
        let mut bvh = Self {
            nodes: Vec::with_capacity(2 * t.div_ceil(LEAF).max(1)),
            order: (0..t as u32).collect(),
            depth: 0,
            triangle_count: t,
        };
        if t == 0 {
            return bvh;
        }
        let centroids: Vec<Point3> = triangles
            .iter()
            .map(|tri| {
                let [a, b, c] = tri.map(|i| positions[i as usize].coords);
                Point3::from((a + b + c) / 3.0)
            })
            .collect();
        // each face's side cross product (twice its area along its normal) and its length
        let crosses: Vec<(Vec3, Real)> = triangles
            .iter()
            .map(|tri| {
                let [a, b, c] = tri.map(|i| positions[i as usize]);
                let n = (b - a).cross(&(c - a));
                (n, n.norm())
            })
            .collect();
        bvh.nodes
            .push(bound(positions, triangles, &crosses, &bvh.order));
        // (node, lo, hi, depth) still to build
        let mut todo = vec![(0usize, 0usize, t, 1u32)]; // rt-ok: sized once in new
        while let Some((node, lo, hi, depth)) = todo.pop() {
            bvh.depth = bvh.depth.max(depth);
            // a node whose normals disagree (a closed surface, both sides of a thin wall) is
            // split by orientation, so that nodes face one way and the proxy's facing query
            // can skip the far side; the others by position
            let mixed = bvh.nodes[node].cone < 0.0;
            let by_normal = mixed;
            let key = |f: u32, k: usize| {
                if by_normal {
                    let (n, len) = crosses[f as usize];
                    if len > 0.0 { n[k] / len } else { 0.0 }
                } else {
                    centroids[f as usize][k]
                }
            };
            let (mut kmin, mut kmax) = (
                Vec3::repeat(Real::INFINITY),
                Vec3::repeat(Real::NEG_INFINITY),
            );
            for &f in &bvh.order[lo..hi] {
                for k in 0..3 {
                    kmin[k] = kmin[k].min(key(f, k));
                    kmax[k] = kmax[k].max(key(f, k));
                }
            }
            let extent = kmax - kmin;
            let axis = extent.imax();
            let small = hi - lo <= LEAF && !mixed;
            if hi - lo <= 1 || small || extent[axis].is_nan() || extent[axis] <= 0.0 {
                bvh.nodes[node].first = lo as u32;
                bvh.nodes[node].count = (hi - lo) as u32;
                continue;
            }
            let mid = lo + (hi - lo) / 2;
            let _ = bvh.order[lo..hi]
                .select_nth_unstable_by(mid - lo, |a, b| key(*a, axis).total_cmp(&key(*b, axis)));
            let left = bvh.nodes.len();
            bvh.nodes
                .push(bound(positions, triangles, &crosses, &bvh.order[lo..mid]));
            bvh.nodes
                .push(bound(positions, triangles, &crosses, &bvh.order[mid..hi]));
            bvh.nodes[node].first = left as u32;
            bvh.nodes[node].count = 0;
            todo.push((left, lo, mid, depth + 1));
            todo.push((left + 1, mid, hi, depth + 1));
        }
        bvh
    }

    /// Depth of the tree (1 for a single leaf; 0 without triangles).
    #[must_use]
    pub fn depth(&self) -> u32 {
        self.depth
    }

    /// Number of triangles it was built over.
    #[must_use]
    pub fn triangle_count(&self) -> usize {
        self.triangle_count
    }

    /// The nearest point of the triangles to the segment `a0 a1` (a point when `a0 == a1`),
    /// closer than `max_distance` \[m\]; with `facing`, only among the triangles whose outward
    /// normal has a positive component along it (nodes whose normal cone faces away are not
    /// entered). `None` if there is none (or an input is not finite). Adds the work to
    /// `work`; allocation-free.
    #[allow(clippy::too_many_arguments)] // the mesh's two slices, the segment, the bound, the filter, the counter
    pub fn nearest(
        &self,
        positions: &[Point3],
        triangles: &[[u32; 3]],
        a0: &Point3,
        a1: &Point3,
        max_distance: Real,
        facing: Option<&Vec3>,
        work: &mut BvhWork,
    ) -> Option<BvhNearest> {
        let finite = a0.iter().chain(a1.iter()).all(|x| x.is_finite());
        if self.nodes.is_empty() || !finite || max_distance.is_nan() || max_distance <= 0.0 {
            return None;
        }
        let seg_min = a0.inf(a1);
        let seg_max = a0.sup(a1);
        let mid = Point3::from((a0.coords + a1.coords) * 0.5);
        let half = 0.5 * (a1 - a0).norm();
        let bound = |n: &Node| -> Real {
            if let Some(e) = facing
                && faces_away(n, e)
            {
                return Real::INFINITY;
            }
            let from_mid = n.distance(&mid) - half;
            if n.oriented {
                from_mid
            } else {
                let (lo, hi) = (n.centre - n.half, n.centre + n.half);
                from_mid.max(box_box_distance(&lo, &hi, &seg_min, &seg_max))
            }
        };
        let mut best_d = max_distance;
        // a box is skipped when it cannot be nearer than the best by more than this relative
        // margin: exact ties (the fan of triangles around a pole vertex, all at the same
        // distance) are not all visited, and the answer moves by at most 1e-12 of the distance
        let keep = |lb: Real, best: Real| lb < best * (1.0 - 1e-12);
        let mut best: Option<(u32, SegmentTriangle)> = None;
        let mut stack = [(0u32, 0.0); STACK];
        let mut top = 0;
        work.nodes += 1;
        let root_bound = bound(&self.nodes[0]);
        if !keep(root_bound, best_d) {
            return None;
        }
        stack[0] = (0, root_bound);
        top += 1;
        while top > 0 {
            top -= 1;
            let (i, lb) = stack[top];
            if !keep(lb, best_d) {
                continue;
            }
            let node = self.nodes[i as usize];
            if node.count > 0 {
                let (lo, hi) = (node.first as usize, (node.first + node.count) as usize);
                for &f in &self.order[lo..hi] {
                    work.triangles += 1;
                    let [a, b, c] = triangles[f as usize].map(|v| positions[v as usize]);
                    if facing.is_some_and(|e| (b - a).cross(&(c - a)).dot(e) <= 0.0) {
                        continue;
                    }
                    let st = closest_segment_triangle(a0, a1, &a, &b, &c);
                    let d = st.distance_squared.sqrt();
                    if d < best_d {
                        best_d = d;
                        best = Some((f, st));
                    }
                }
                continue;
            }
            let (l, r) = (node.first, node.first + 1);
            work.nodes += 2;
            let (bl, br) = (
                bound(&self.nodes[l as usize]),
                bound(&self.nodes[r as usize]),
            );
            // push the farther first so that the nearer is popped first
            let (near, far) = if bl <= br {
                ((l, bl), (r, br))
            } else {
                ((r, br), (l, bl))
            };
            for (child, b) in [far, near] {
                if keep(b, best_d) && top < STACK {
                    stack[top] = (child, b);
                    top += 1;
                }
            }
        }
        best.map(|(face, st)| BvhNearest {
            face,
            point: st.point,
            weights: st.weights,
            core: st.core,
            distance: best_d,
        })
    }

    /// The first crossing of the segment `a0 a1` with a triangle (least parameter `t`);
    /// `None` if it crosses none or an input is not finite. Adds the work to `work`;
    /// allocation-free.
    pub fn first_crossing(
        &self,
        positions: &[Point3],
        triangles: &[[u32; 3]],
        a0: &Point3,
        a1: &Point3,
        work: &mut BvhWork,
    ) -> Option<BvhCrossing> {
        let finite = a0.iter().chain(a1.iter()).all(|x| x.is_finite());
        if self.nodes.is_empty() || !finite || a0 == a1 {
            return None;
        }
        let dir = a1 - a0;
        let entry = |n: &Node| segment_box_entry(&n.local(a0), &n.local_dir(&dir), &n.half);
        let mut best_t = Real::INFINITY;
        let mut best: Option<BvhCrossing> = None;
        // (node, where the segment enters its box): the earlier entry is popped first
        let mut stack = [(0u32, 0.0); STACK];
        work.nodes += 1;
        let t0 = entry(&self.nodes[0])?;
        stack[0] = (0, t0);
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let (i, t_in) = stack[top];
            if t_in > best_t {
                continue;
            }
            let node = self.nodes[i as usize];
            if node.count > 0 {
                let (lo, hi) = (node.first as usize, (node.first + node.count) as usize);
                for &f in &self.order[lo..hi] {
                    work.triangles += 1;
                    let [a, b, c] = triangles[f as usize].map(|v| positions[v as usize]);
                    if let Some((t, w)) = segment_crosses_triangle(a0, a1, &a, &b, &c)
                        && t < best_t
                    {
                        best_t = t;
                        best = Some(BvhCrossing {
                            face: f,
                            t,
                            point: a0 + dir * t,
                            weights: w,
                        });
                    }
                }
                continue;
            }
            let (l, r) = (node.first, node.first + 1);
            work.nodes += 2;
            let (tl, tr) = (
                entry(&self.nodes[l as usize]),
                entry(&self.nodes[r as usize]),
            );
            let mut children = [(l, tl), (r, tr)];
            if tl.unwrap_or(Real::INFINITY) < tr.unwrap_or(Real::INFINITY) {
                children.swap(0, 1);
            }
            for (child, t) in children {
                if let Some(t) = t
                    && t <= best_t
                    && top < STACK
                {
                    stack[top] = (child, t);
                    top += 1;
                }
            }
        }
        best
    }
}

/// Whether every triangle of `n` has its outward normal at 90 degrees or more from `e` (the
/// node's normal cone lies in the half space `x . e <= 0`).
fn faces_away(n: &Node, e: &Vec3) -> bool {
    if n.cone <= -1.0 {
        return false;
    }
    let to_e = (n.mean.dot(e) / e.norm()).clamp(-1.0, 1.0).acos();
    let widest = Real::from(n.cone).clamp(-1.0, 1.0).acos();
    to_e - widest >= std::f64::consts::FRAC_PI_2
}

/// Distance between the boxes `[a0, a1]` and `[b0, b1]` (0 if they overlap).
fn box_box_distance(a0: &Point3, a1: &Point3, b0: &Point3, b1: &Point3) -> Real {
    let mut d2 = 0.0;
    for k in 0..3 {
        let e = (a0[k] - b1[k]).max(b0[k] - a1[k]).max(0.0);
        d2 += e * e;
    }
    d2.sqrt()
}

/// The parameter in `[0, 1]` where the segment `p + t dir` (in a box's frame, relative to
/// its centre) enters the box of half extents `half` (slab test, Ericson §5.3.3); `None` if it
/// misses it.
fn segment_box_entry(p: &Vec3, dir: &Vec3, half: &Vec3) -> Option<Real> {
    let (min, max) = (-half, *half);
    let (mut t0, mut t1) = (0.0 as Real, 1.0 as Real);
    for k in 0..3 {
        if dir[k].abs() < 1e-300 {
            if p[k] < min[k] || p[k] > max[k] {
                return None;
            }
        } else {
            let inv = 1.0 / dir[k];
            let (mut ta, mut tb) = ((min[k] - p[k]) * inv, (max[k] - p[k]) * inv);
            if ta > tb {
                std::mem::swap(&mut ta, &mut tb);
            }
            t0 = t0.max(ta);
            t1 = t1.min(tb);
            if t0 > t1 {
                return None;
            }
        }
    }
    Some(t0)
}
