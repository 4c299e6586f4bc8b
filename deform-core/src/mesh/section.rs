//! Plane cross-sections of the rest mesh, allocation-free into a [`SectionWorkspace`], and the
//! curvature of a section curve.
//!
//! Model [our choice]: the plane `(x - p0) · m = 0` with unit normal `m`. Every vertex gets
//! the side `σ_v = [(x_v - p0) · m >= 0]` (a vertex exactly on the plane counts as the
//! positive side, so every crossing is a proper sign change). A triangle is crossed iff its
//! corners are not all on one side; on a closed manifold mesh each crossed triangle has
//! exactly one side going from the positive to the negative side (in its winding order),
//! its *exit* edge, and the neighbour across that edge is the next triangle of the loop. So
//! every loop is closed and all loops are oriented alike.
//!
//! ```text
//! crossing point on edge (a, b):  x = x_a + t (x_b - x_a),  t = d_a / (d_a - d_b),
//!                                 d = (x - p0) · m
//! loop kind: Hole if more of its points lie on edges with both ends Hole than with both
//!            ends Outer; else Outer
//! outer() / hole(): the longest loop of that kind
//! curvature at q (circle through three loop points):
//!     B = loop point nearest q; A, C = the first points an arc length >= h before / after B
//!     κ = 2 |(A - B) x (C - B)| / (|A - B| |C - B| |C - A|)                       [1/m]
//! ```
//!
//! `κ` is unsigned; a straight section gives 0. The chord error of the three-point circle is
//! O(h²κ³) and the tessellation error O(e²κ³) for edge length `e`, so `h` of a few edge
//! lengths is a good choice. Units: metres, 1/m.

use super::SurfaceKind;
use super::trimesh::TriMesh;
use crate::math::{Point3, Real, UnitVec3};

/// One closed loop of a [`Section`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SectionLoop {
    start: u32,
    len: u32,
    /// Whether the loop runs on the outer surface or the hole surface (module docs).
    pub kind: SurfaceKind,
    /// Perimeter of the closed polyline \[m\].
    pub length: Real,
}

/// Reusable scratch for [`ElasticObject::section`](super::ElasticObject::section), sized once
/// for one mesh; slicing then never allocates.
#[derive(Debug, Clone)]
pub struct SectionWorkspace {
    side: Vec<Real>,
    visited: Vec<bool>,
    points: Vec<Point3>,
    loops: Vec<SectionLoop>,
    triangle_count: usize,
}

impl SectionWorkspace {
    /// Sizes the scratch for `mesh` (vertex distances, triangle flags, at most one point per
    /// triangle, at most one loop per three triangles).
    pub fn new(mesh: &TriMesh) -> Self {
        let t = mesh.triangle_count();
        Self {
            side: vec![0.0; mesh.vertex_count()],
            visited: vec![false; t],
            points: Vec::with_capacity(t),
            loops: Vec::with_capacity(t / 3 + 1),
            triangle_count: t,
        }
    }
}

/// The loops of one cross-section (borrowed from the workspace).
#[derive(Debug, Clone, Copy)]
pub struct Section<'w> {
    points: &'w [Point3],
    loops: &'w [SectionLoop],
}

impl<'w> Section<'w> {
    /// All loops, in discovery order. Empty if the plane misses the object.
    pub fn loops(&self) -> &'w [SectionLoop] {
        self.loops
    }

    /// The ordered points of one loop (closed: the last connects back to the first).
    pub fn points(&self, l: &SectionLoop) -> &'w [Point3] {
        let s = l.start as usize;
        self.points.get(s..s + l.len as usize).unwrap_or(&[])
    }

    /// The longest loop of the given kind, as its points.
    pub fn longest(&self, kind: SurfaceKind) -> Option<&'w [Point3]> {
        self.loops
            .iter()
            .filter(|l| l.kind == kind)
            .max_by(|a, b| a.length.total_cmp(&b.length))
            .map(|l| self.points(l))
    }

    /// The outer loop (longest loop on the outer surface).
    pub fn outer(&self) -> Option<&'w [Point3]> {
        self.longest(SurfaceKind::Outer)
    }

    /// The hole loop (longest loop on the hole surface), if the plane cuts the hole.
    pub fn hole(&self) -> Option<&'w [Point3]> {
        self.longest(SurfaceKind::Hole)
    }
}

pub(crate) fn slice<'w>(
    mesh: &TriMesh,
    surface: &[SurfaceKind],
    p0: &Point3,
    m: &UnitVec3,
    ws: &'w mut SectionWorkspace,
) -> Section<'w> {
    ws.points.clear();
    ws.loops.clear();
    if ws.triangle_count != mesh.triangle_count() || ws.side.len() != mesh.vertex_count() {
        // A workspace of another mesh: report an empty section rather than index wrongly.
        return Section {
            points: &ws.points,
            loops: &ws.loops,
        };
    }
    let pos = mesh.positions();
    for (d, x) in ws.side.iter_mut().zip(pos) {
        *d = (x - p0).dot(m);
    }
    let tris = mesh.triangles();
    let tri_edges = mesh.triangle_edges();
    let edge_tris = mesh.edge_triangles();
    ws.visited.fill(false);
    let side = &ws.side;
    let positive = |v: u32| side[v as usize] >= 0.0;
    let exit_side = |t: usize| -> Option<usize> {
        let tri = tris[t];
        (0..3).find(|&i| positive(tri[i]) && !positive(tri[(i + 1) % 3]))
    };
    for t0 in 0..tris.len() {
        if ws.visited[t0] || exit_side(t0).is_none() {
            continue;
        }
        let start = ws.points.len();
        let mut votes: i64 = 0;
        let mut t = t0;
        let mut closed = false;
        for _ in 0..tris.len() {
            ws.visited[t] = true;
            let Some(i) = exit_side(t) else { break };
            let a = tris[t][i];
            let b = tris[t][(i + 1) % 3];
            let (da, db) = (side[a as usize], side[b as usize]);
            let s = da / (da - db);
            let x = pos[a as usize] + (pos[b as usize] - pos[a as usize]) * s;
            if ws.points.len() < ws.points.capacity() {
                ws.points.push(x);
            }
            match (surface[a as usize], surface[b as usize]) {
                (SurfaceKind::Hole, SurfaceKind::Hole) => votes += 1,
                (SurfaceKind::Outer, SurfaceKind::Outer) => votes -= 1,
                _ => {}
            }
            let e = tri_edges[t][i] as usize;
            let [ta, tb] = edge_tris[e];
            let next = if ta as usize == t { tb } else { ta } as usize;
            if next == t0 {
                closed = true;
                break;
            }
            if ws.visited[next] {
                break;
            }
            t = next;
        }
        let end = ws.points.len();
        if !closed || end - start < 3 || ws.loops.len() == ws.loops.capacity() {
            ws.points.truncate(start);
            continue;
        }
        let pts = &ws.points[start..end];
        let mut length = 0.0;
        for k in 0..pts.len() {
            length += (pts[(k + 1) % pts.len()] - pts[k]).norm();
        }
        ws.loops.push(SectionLoop {
            start: start as u32,
            len: (end - start) as u32,
            kind: if votes > 0 {
                SurfaceKind::Hole
            } else {
                SurfaceKind::Outer
            },
            length,
        });
    }
    Section {
        points: &ws.points,
        loops: &ws.loops,
    }
}

/// Curvature of a closed polyline at its point nearest to `q` (module docs). `None` if it has
/// fewer than 3 points or the result is not finite.
pub(crate) fn curvature_at(points: &[Point3], q: &Point3, half_span: Real) -> Option<Real> {
    let n = points.len();
    if n < 3 {
        return None;
    }
    let b = points
        .iter()
        .enumerate()
        .min_by(|x, y| {
            (x.1 - q)
                .norm_squared()
                .total_cmp(&(y.1 - q).norm_squared())
        })
        .map(|(i, _)| i)?;
    let max_steps = ((n - 1) / 2).max(1);
    let walk = |forward: bool| -> usize {
        let mut i = b;
        let mut arc = 0.0;
        for _ in 0..max_steps {
            let j = if forward {
                (i + 1) % n
            } else {
                (i + n - 1) % n
            };
            arc += (points[j] - points[i]).norm();
            i = j;
            if arc >= half_span {
                break;
            }
        }
        i
    };
    let (a, c) = (walk(false), walk(true));
    if a == c || a == b || c == b {
        return None;
    }
    let (pa, pb, pc) = (points[a], points[b], points[c]);
    let ab = pa - pb;
    let cb = pc - pb;
    let ca = pc - pa;
    let denom = ab.norm() * cb.norm() * ca.norm();
    let k = 2.0 * ab.cross(&cb).norm() / denom;
    k.is_finite().then_some(k)
}
