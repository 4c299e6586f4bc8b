//! Structured hexahedral grids in a parameter space, split conformingly into Tet10 elements and
//! mapped node by node (vertices and mid-edge nodes) through an exact geometric map.
//!
//! Each hexahedral cell is split into six tetrahedra around one of its body diagonals (the
//! Kuhn/Freudenthal split). The diagonal's direction is chosen per axis (`mirror`): a cell whose
//! centre lies below an axis' mirror value is split in the mirrored direction. Because the
//! choice on each axis depends only on the cell's index along that axis, the two cells sharing a
//! face always cut it along the same diagonal, so the tetrahedral mesh is conforming for any
//! choice; mirroring at the centre of an O-grid keeps every tetrahedron on one side of the map's
//! sector planes `|q_x| = |q_y|`.
//!
//! All Tet10 nodes are points of the *doubled* lattice (vertices at even indices, mid-edge nodes
//! of hex edges, face diagonals and body diagonals at odd ones), which makes node numbering and
//! the merging of periodic seams exact: a periodic axis wraps its doubled index modulo `2 n`.

use crate::element::{TET10_EDGES, TET10_FACES, tet_rule_15, tet10_grad_phys};
use crate::error::FemError;
use crate::mesh::{BoundaryFace, Mesh};

/// One axis of a structured grid.
#[derive(Debug, Clone)]
pub struct Axis {
    /// Cell boundaries in parameter space, strictly increasing (`n + 1` values for `n` cells).
    pub coords: Vec<f64>,
    /// Whether the axis is periodic (then `coords[n]` is `coords[0]` plus the period and the
    /// last cell's upper nodes are the first cell's lower ones).
    pub periodic: bool,
    /// Cells whose centre lies below this value are split in the mirrored direction.
    pub mirror: Option<f64>,
}

impl Axis {
    /// `n` uniform cells on `[lo, hi]`.
    pub fn uniform(lo: f64, hi: f64, n: usize) -> Self {
        let n = n.max(1);
        Axis {
            coords: (0..=n)
                .map(|i| lo + (hi - lo) * i as f64 / n as f64)
                .collect(),
            periodic: false,
            mirror: None,
        }
    }

    /// Number of cells.
    pub fn cells(&self) -> usize {
        self.coords.len() - 1
    }

    /// Parameter value at doubled index `d` (even: a cell boundary, odd: a cell middle),
    /// unwrapped (`d` may be `2 n` on a periodic axis).
    fn value(&self, d: usize) -> f64 {
        if d.is_multiple_of(2) {
            self.coords[d / 2]
        } else {
            0.5 * (self.coords[d / 2] + self.coords[d / 2 + 1])
        }
    }
}

/// Spacing of a graded axis: cell size
/// `h(q) = min(h_max, h_focus + rate * max(0, scale * |q - focus| - plateau))` in metres, where
/// `scale` converts parameter units to metres.
#[derive(Debug, Clone, Copy)]
pub struct Grading {
    /// Largest cell size \[m\].
    pub h_max: f64,
    /// Cell size at the focus \[m\] (`h_max` when not graded).
    pub h_focus: f64,
    /// Growth of the cell size with the distance from the focus (dimensionless).
    pub rate: f64,
    /// Distance from the focus within which cells keep the focus size \[m\].
    pub plateau: f64,
    /// Focus in parameter units, `None` = uniform.
    pub focus: Option<f64>,
    /// Metres per parameter unit.
    pub scale: f64,
}

/// A graded axis on `[lo, hi]` with the cell boundaries `breaks` (strictly inside) kept as grid
/// points; `period` makes it periodic (distances to the focus wrap). At least `min_cells` per
/// segment.
pub fn graded_axis(
    lo: f64,
    hi: f64,
    breaks: &[f64],
    g: Grading,
    period: Option<f64>,
    min_cells: usize,
) -> Axis {
    let size = |q: f64| -> f64 {
        match g.focus {
            None => g.h_max,
            Some(f) => {
                let mut d = (q - f).abs();
                if let Some(p) = period {
                    d %= p;
                    d = d.min(p - d);
                }
                (g.h_focus + g.rate * (g.scale * d - g.plateau).max(0.0)).min(g.h_max)
            }
        }
    };
    let mut knots = vec![lo];
    knots.extend_from_slice(breaks);
    knots.push(hi);
    let mut coords = vec![lo];
    for w in knots.windows(2) {
        let (a, b) = (w[0], w[1]);
        // Cumulative cell count N(q) = ∫ scale / h dq on a fine sampling, then equal steps.
        let m = 2000;
        let mut cum = vec![0.0; m + 1];
        for k in 0..m {
            let q0 = a + (b - a) * k as f64 / m as f64;
            let q1 = a + (b - a) * (k + 1) as f64 / m as f64;
            let qm = 0.5 * (q0 + q1);
            cum[k + 1] = cum[k] + g.scale * (q1 - q0) / size(qm);
        }
        let total = cum[m];
        let n = (total.round() as usize).max(min_cells).max(1);
        for i in 1..n {
            let target = total * i as f64 / n as f64;
            let k = cum.partition_point(|&c| c < target).clamp(1, m);
            let (c0, c1) = (cum[k - 1], cum[k]);
            let f = if c1 > c0 {
                (target - c0) / (c1 - c0)
            } else {
                0.0
            };
            coords.push(a + (b - a) * ((k - 1) as f64 + f) / m as f64);
        }
        coords.push(b);
    }
    Axis {
        coords,
        periodic: period.is_some(),
        mirror: None,
    }
}

/// Builds the Tet10 mesh of the grid `axes` mapped by `map` (parameter point to physical point).
///
/// Boundary faces are the tetrahedron faces on the non-periodic grid boundary. Every element's
/// Jacobian is checked positive at the stiffness quadrature points.
///
/// # Errors
/// [`FemError::InvertedElement`] when a Jacobian is not positive (a map or grid bug).
pub fn build_mesh(axes: &[Axis; 3], map: &dyn Fn([f64; 3]) -> [f64; 3]) -> Result<Mesh, FemError> {
    let n = [axes[0].cells(), axes[1].cells(), axes[2].cells()];
    let dn = [2 * n[0] + 1, 2 * n[1] + 1, 2 * n[2] + 1];
    let wrap = |a: usize, d: usize| -> usize {
        if axes[a].periodic && d == 2 * n[a] {
            0
        } else {
            d
        }
    };
    let key = |d: [usize; 3]| -> usize {
        (wrap(0, d[0]) * dn[1] + wrap(1, d[1])) * dn[2] + wrap(2, d[2])
    };
    let mut id = vec![u32::MAX; dn[0] * dn[1] * dn[2]];
    let mut nodes: Vec<[f64; 3]> = Vec::new();
    let mut elements: Vec<[usize; 10]> = Vec::with_capacity(6 * n[0] * n[1] * n[2]);
    let mut faces: Vec<BoundaryFace> = Vec::new();
    let perms: [[usize; 3]; 6] = [
        [0, 1, 2],
        [0, 2, 1],
        [1, 0, 2],
        [1, 2, 0],
        [2, 0, 1],
        [2, 1, 0],
    ];
    let mut node_of = |d: [usize; 3], nodes: &mut Vec<[f64; 3]>| -> usize {
        let k = key(d);
        if id[k] == u32::MAX {
            id[k] = nodes.len() as u32;
            nodes.push(map([
                axes[0].value(d[0]),
                axes[1].value(d[1]),
                axes[2].value(d[2]),
            ]));
        }
        id[k] as usize
    };
    for i in 0..n[0] {
        for j in 0..n[1] {
            for k in 0..n[2] {
                let cell = [i, j, k];
                let mirrored: [bool; 3] = std::array::from_fn(|a| {
                    let c = 0.5 * (axes[a].coords[cell[a]] + axes[a].coords[cell[a] + 1]);
                    axes[a].mirror.is_some_and(|m| c < m)
                });
                for p in perms {
                    // Path 000 -> e_p0 -> e_p0 + e_p1 -> 111 in local corner offsets.
                    let mut off = [[0usize; 3]; 4];
                    for s in 1..4 {
                        off[s] = off[s - 1];
                        off[s][p[s - 1]] = 1;
                    }
                    // Doubled lattice indices of the four vertices.
                    let v: [[usize; 3]; 4] = std::array::from_fn(|s| {
                        std::array::from_fn(|a| {
                            let o = if mirrored[a] {
                                1 - off[s][a]
                            } else {
                                off[s][a]
                            };
                            2 * (cell[a] + o)
                        })
                    });
                    let mut d10 = [[0usize; 3]; 10];
                    d10[..4].copy_from_slice(&v);
                    for (e, &(a, b)) in TET10_EDGES.iter().enumerate() {
                        d10[4 + e] = std::array::from_fn(|c| (v[a][c] + v[b][c]) / 2);
                    }
                    let mut el: [usize; 10] = std::array::from_fn(|t| node_of(d10[t], &mut nodes));
                    // Orientation from the straight-sided tetrahedron.
                    let x: [[f64; 3]; 4] = std::array::from_fn(|t| nodes[el[t]]);
                    let vol = crate::mesh::tet_volume6(&x);
                    let mut dd = d10;
                    if vol < 0.0 {
                        // swap vertices 1 and 2: mids 4(01)<->6(02), 8(13)<->9(23)
                        el.swap(1, 2);
                        el.swap(4, 6);
                        el.swap(8, 9);
                        dd.swap(1, 2);
                        dd.swap(4, 6);
                        dd.swap(8, 9);
                    }
                    let e_idx = elements.len();
                    elements.push(el);
                    // Boundary faces: all three vertices on the same non-periodic grid face.
                    for (f, lf) in TET10_FACES.iter().enumerate() {
                        let on = (0..3).any(|a| {
                            !axes[a].periodic
                                && (lf[..3].iter().all(|&t| dd[t][a] == 0)
                                    || lf[..3].iter().all(|&t| dd[t][a] == 2 * n[a]))
                        });
                        if on {
                            faces.push(BoundaryFace {
                                nodes: std::array::from_fn(|t| el[lf[t]]),
                                element: e_idx,
                                local: f,
                            });
                        }
                    }
                }
            }
        }
    }
    let mesh = Mesh::new(nodes, elements, faces);
    // Jacobian check at the quadrature points.
    let rule = tet_rule_15();
    for (e, el) in mesh.elements.iter().enumerate() {
        let x: [[f64; 3]; 10] = std::array::from_fn(|t| mesh.nodes[el[t]]);
        for q in &rule {
            if tet10_grad_phys(&x, q.p).is_none() {
                let (j, _) = crate::element::tet10_jacobian(&x, q.p);
                return Err(FemError::InvertedElement {
                    element: e,
                    det: crate::element::det3(&j),
                });
            }
        }
    }
    Ok(mesh)
}
