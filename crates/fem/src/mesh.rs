//! The Tet10 mesh: nodes, elements, boundary faces, and what is asked of its boundary (point
//! location on the curved faces, face integrals of a traction field).

use serde::{Deserialize, Serialize};

use crate::element::{tri_rule_6, tri6_grad_ref, tri6_shape};

/// A boundary face: a Tri6 (vertices `a b c`, mid nodes `ab bc ca`) oriented outward.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct BoundaryFace {
    /// Global node indices.
    pub nodes: [usize; 6],
    /// The element it belongs to.
    pub element: usize,
    /// Its local face index in the element (`element::TET10_FACES`).
    pub local: usize,
}

/// A point on the mesh boundary: face, face coordinates `(s, t)`, position and distance from
/// the point that was located.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoundaryPoint {
    /// Index into [`Mesh::faces`].
    pub face: usize,
    /// Face reference coordinates.
    pub st: [f64; 2],
    /// Position on the (curved) face \[m\].
    pub x: [f64; 3],
    /// Distance from the located point \[m\].
    pub dist: f64,
}

/// A quadratic tetrahedral mesh.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Mesh {
    /// Node positions \[m\].
    pub nodes: Vec<[f64; 3]>,
    /// Elements: ten node indices each (`element` module numbering), positively oriented.
    pub elements: Vec<[usize; 10]>,
    /// Boundary faces, oriented outward.
    pub faces: Vec<BoundaryFace>,
    /// Nodes on the boundary, ascending.
    pub boundary_nodes: Vec<usize>,
    face_centre: Vec<[f64; 3]>,
    face_radius: Vec<f64>,
}

/// Six times the signed volume of the straight tetrahedron `x`.
pub fn tet_volume6(x: &[[f64; 3]; 4]) -> f64 {
    let a = sub(x[1], x[0]);
    let b = sub(x[2], x[0]);
    let c = sub(x[3], x[0]);
    dot(a, cross(b, c))
}

pub(crate) fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
pub(crate) fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
pub(crate) fn scale(a: [f64; 3], s: f64) -> [f64; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}
pub(crate) fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
pub(crate) fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
pub(crate) fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}
pub(crate) fn unit(a: [f64; 3]) -> [f64; 3] {
    let n = norm(a);
    if n > 0.0 { scale(a, 1.0 / n) } else { a }
}

impl Mesh {
    /// A mesh from its parts (derives the boundary node list and the face search data).
    pub fn new(nodes: Vec<[f64; 3]>, elements: Vec<[usize; 10]>, faces: Vec<BoundaryFace>) -> Self {
        let mut on = vec![false; nodes.len()];
        for f in &faces {
            for &n in &f.nodes {
                on[n] = true;
            }
        }
        let boundary_nodes = (0..nodes.len()).filter(|&i| on[i]).collect();
        let mut face_centre = Vec::with_capacity(faces.len());
        let mut face_radius = Vec::with_capacity(faces.len());
        for f in &faces {
            let mut c = [0.0; 3];
            for &n in &f.nodes {
                c = add(c, nodes[n]);
            }
            c = scale(c, 1.0 / 6.0);
            let r = f
                .nodes
                .iter()
                .map(|&n| norm(sub(nodes[n], c)))
                .fold(0.0, f64::max);
            face_centre.push(c);
            // the curved face bulges at most a little beyond its nodes' sphere
            face_radius.push(1.25 * r);
        }
        Mesh {
            nodes,
            elements,
            faces,
            boundary_nodes,
            face_centre,
            face_radius,
        }
    }

    /// Number of nodes.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// Position on face `f` at `(s, t)`, with the two tangents `∂x/∂s`, `∂x/∂t`.
    pub fn face_point(&self, f: usize, st: [f64; 2]) -> ([f64; 3], [f64; 3], [f64; 3]) {
        let face = &self.faces[f];
        let n = tri6_shape(st);
        let g = tri6_grad_ref(st);
        let mut x = [0.0; 3];
        let mut ts = [0.0; 3];
        let mut tt = [0.0; 3];
        for k in 0..6 {
            let p = self.nodes[face.nodes[k]];
            x = add(x, scale(p, n[k]));
            ts = add(ts, scale(p, g[k][0]));
            tt = add(tt, scale(p, g[k][1]));
        }
        (x, ts, tt)
    }

    /// Closest point of face `f` to `p` (Gauss-Newton on the curved face, projected onto the
    /// reference triangle).
    pub fn project_on_face(&self, f: usize, p: [f64; 3]) -> BoundaryPoint {
        let mut st = [1.0 / 3.0, 1.0 / 3.0];
        for _ in 0..30 {
            let (x, ts, tt) = self.face_point(f, st);
            let r = sub(p, x);
            let (a, b, c) = (dot(ts, ts), dot(ts, tt), dot(tt, tt));
            let (rs, rt) = (dot(ts, r), dot(tt, r));
            let det = a * c - b * b;
            if !(det.abs() > 0.0) {
                break;
            }
            let ds = (c * rs - b * rt) / det;
            let dt = (a * rt - b * rs) / det;
            let mut ns = [st[0] + ds, st[1] + dt];
            clamp_triangle(&mut ns);
            let step = (ns[0] - st[0]).abs() + (ns[1] - st[1]).abs();
            st = ns;
            if step < 1e-13 {
                break;
            }
        }
        let (x, _, _) = self.face_point(f, st);
        BoundaryPoint {
            face: f,
            st,
            x,
            dist: norm(sub(p, x)),
        }
    }

    /// The boundary point nearest to `p` (searches every face whose bounding sphere could hold
    /// a nearer point than the best found).
    pub fn locate_on_boundary(&self, p: [f64; 3]) -> Option<BoundaryPoint> {
        let mut order: Vec<(f64, usize)> = (0..self.faces.len())
            .map(|f| {
                (
                    (norm(sub(p, self.face_centre[f])) - self.face_radius[f]).max(0.0),
                    f,
                )
            })
            .collect();
        order.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut best: Option<BoundaryPoint> = None;
        for (lower, f) in order {
            if best.as_ref().is_some_and(|b| lower > b.dist) {
                break;
            }
            let bp = self.project_on_face(f, p);
            if best.is_none_or(|b| bp.dist < b.dist) {
                best = Some(bp);
            }
        }
        best
    }

    /// Consistent nodal forces of the traction field `t(x, n)` \[Pa\] over the faces for which
    /// `select(face)` holds, each face integrated with the degree-4 rule on `sub x sub`
    /// sub-triangles (`sub(face)`; 1 = the face itself). `n` is the outward unit normal of the
    /// curved face. Returns the nodal force vector (3 per node) and the integrated resultant.
    pub fn integrate_traction(
        &self,
        select: &dyn Fn(usize) -> bool,
        sub: &dyn Fn(usize) -> usize,
        t: &dyn Fn([f64; 3], [f64; 3]) -> [f64; 3],
    ) -> (Vec<f64>, [f64; 3]) {
        let mut f = vec![0.0; 3 * self.nodes.len()];
        let mut total = [0.0; 3];
        let rule = tri_rule_6();
        for fi in 0..self.faces.len() {
            if !select(fi) {
                continue;
            }
            let s = sub(fi).max(1);
            let h = 1.0 / s as f64;
            for (c, a0, b0, up) in sub_triangles(s) {
                for q in &rule {
                    // map the sub-triangle's reference point into the face's coordinates
                    let (u, v) = (q.p[0], q.p[1]);
                    let st = if up {
                        [(a0 + u) * h, (b0 + v) * h]
                    } else {
                        [(a0 + 1.0 - u) * h, (b0 + 1.0 - v) * h]
                    };
                    let _ = c;
                    let (x, ts, tt) = self.face_point(fi, st);
                    let nrm = cross(ts, tt);
                    let da = norm(nrm);
                    if da == 0.0 {
                        continue;
                    }
                    let tr = t(x, scale(nrm, 1.0 / da));
                    if tr == [0.0; 3] {
                        continue;
                    }
                    let w = q.w * da * h * h;
                    let n6 = tri6_shape(st);
                    for k in 0..6 {
                        let node = self.faces[fi].nodes[k];
                        for d in 0..3 {
                            f[3 * node + d] += w * n6[k] * tr[d];
                        }
                    }
                    total = add(total, scale(tr, w));
                }
            }
        }
        (f, total)
    }

    /// Faces whose bounding sphere meets the ball of radius `r` about `p`.
    pub fn faces_near(&self, p: [f64; 3], r: f64) -> Vec<usize> {
        (0..self.faces.len())
            .filter(|&f| norm(sub(p, self.face_centre[f])) <= r + self.face_radius[f])
            .collect()
    }

    /// Bounding radius of face `f` about its node centroid.
    pub fn face_size(&self, f: usize) -> f64 {
        self.face_radius[f]
    }

    /// Total volume (by the 4-point rule on the curved elements).
    pub fn volume(&self) -> f64 {
        let rule = crate::element::tet_rule_4();
        let mut v = 0.0;
        for el in &self.elements {
            let x: [[f64; 3]; 10] = std::array::from_fn(|t| self.nodes[el[t]]);
            for q in &rule {
                let (j, _) = crate::element::tet10_jacobian(&x, q.p);
                v += q.w * crate::element::det3(&j);
            }
        }
        v
    }

    /// Total boundary area.
    pub fn boundary_area(&self) -> f64 {
        let rule = tri_rule_6();
        let mut a = 0.0;
        for f in 0..self.faces.len() {
            for q in &rule {
                let (_, ts, tt) = self.face_point(f, q.p);
                a += q.w * norm(cross(ts, tt));
            }
        }
        a
    }
}

/// The sub-triangles of a reference triangle cut into `s x s`: (index, a, b, upright) where an
/// upright one has corners `(a,b),(a+1,b),(a,b+1)` and an inverted one `(a+1,b+1),(a,b+1),
/// (a+1,b)` in units of `1/s`.
fn sub_triangles(s: usize) -> Vec<(usize, f64, f64, bool)> {
    let mut v = Vec::with_capacity(s * s);
    for a in 0..s {
        for b in 0..s - a {
            v.push((v.len(), a as f64, b as f64, true));
            if a + b + 1 < s {
                v.push((v.len(), a as f64, b as f64, false));
            }
        }
    }
    v
}

fn clamp_triangle(st: &mut [f64; 2]) {
    st[0] = st[0].max(0.0);
    st[1] = st[1].max(0.0);
    let s = st[0] + st[1];
    if s > 1.0 {
        // project onto s + t = 1
        let d = 0.5 * (s - 1.0);
        st[0] -= d;
        st[1] -= d;
        st[0] = st[0].clamp(0.0, 1.0);
        st[1] = st[1].clamp(0.0, 1.0);
        let s2 = st[0] + st[1];
        if s2 > 1.0 {
            st[0] /= s2;
            st[1] /= s2;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sub_triangles_tile_the_reference_triangle() {
        for s in 1..5 {
            assert_eq!(sub_triangles(s).len(), s * s);
        }
    }
}
