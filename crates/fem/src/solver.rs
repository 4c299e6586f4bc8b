//! Assembly of the global stiffness (lower triangle, free dofs) and its sparse Cholesky
//! factorisation with faer, kept so that every further right-hand side costs one solve.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::cholesky::{
    LltRef, SymbolicCholesky, SymmetricOrdering, factorize_symbolic_cholesky,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, Mat, Par, Side};

use crate::element::{tet_rule_15, tet10_stiffness};
use crate::error::FemError;
use crate::mesh::Mesh;

/// Sentinel for a constrained dof.
pub const FIXED: usize = usize::MAX;

/// The lower triangle of the free-dof stiffness in compressed columns.
#[derive(Debug, Clone)]
pub struct LowerCsc {
    /// Order.
    pub n: usize,
    /// Column pointers.
    pub col_ptr: Vec<usize>,
    /// Row indices (sorted within a column, first = the diagonal).
    pub row_idx: Vec<usize>,
    /// Values.
    pub values: Vec<f64>,
}

/// Node-to-node adjacency (CSR, each list sorted, including the node itself).
fn node_adjacency(mesh: &Mesh) -> (Vec<usize>, Vec<usize>) {
    let nn = mesh.nodes.len();
    let mut cnt = vec![0usize; nn + 1];
    for el in &mesh.elements {
        for &a in el {
            cnt[a + 1] += 1;
        }
    }
    for i in 0..nn {
        cnt[i + 1] += cnt[i];
    }
    let mut inc = vec![0usize; cnt[nn]];
    let mut fill = cnt.clone();
    for (e, el) in mesh.elements.iter().enumerate() {
        for &a in el {
            inc[fill[a]] = e;
            fill[a] += 1;
        }
    }
    let mut ptr = Vec::with_capacity(nn + 1);
    ptr.push(0);
    let mut adj = Vec::new();
    let mut scratch = Vec::new();
    for a in 0..nn {
        scratch.clear();
        for &e in &inc[cnt[a]..cnt[a + 1]] {
            scratch.extend_from_slice(&mesh.elements[e]);
        }
        scratch.sort_unstable();
        scratch.dedup();
        adj.extend_from_slice(&scratch);
        ptr.push(adj.len());
    }
    (ptr, adj)
}

/// Assembles the lower triangle of the free-dof stiffness and the right-hand-side contribution
/// `-K_fc u_c` of the prescribed dofs (`dof[3 a + i]` = free index or [`FIXED`]).
///
/// # Errors
/// [`FemError::InvertedElement`] if an element's Jacobian is not positive.
pub fn assemble(
    mesh: &Mesh,
    dof: &[usize],
    n_free: usize,
    prescribed: &[f64],
    lambda: f64,
    mu: f64,
) -> Result<(LowerCsc, Vec<f64>), FemError> {
    let (ptr, adj) = node_adjacency(mesh);
    let mut col_ptr = Vec::with_capacity(n_free + 1);
    col_ptr.push(0);
    let mut row_idx = Vec::new();
    let nn = mesh.nodes.len();
    for a in 0..nn {
        for i in 0..3 {
            let c = dof[3 * a + i];
            if c == FIXED {
                continue;
            }
            for &b in &adj[ptr[a]..ptr[a + 1]] {
                for j in 0..3 {
                    let r = dof[3 * b + j];
                    if r != FIXED && r >= c {
                        row_idx.push(r);
                    }
                }
            }
            col_ptr.push(row_idx.len());
        }
    }
    debug_assert_eq!(col_ptr.len(), n_free + 1);
    let mut values = vec![0.0; row_idx.len()];
    let mut rhs = vec![0.0; n_free];
    let rule = tet_rule_15();
    for (e, el) in mesh.elements.iter().enumerate() {
        let x: [[f64; 3]; 10] = std::array::from_fn(|t| mesh.nodes[el[t]]);
        let k = tet10_stiffness(&x, lambda, mu, &rule)
            .map_err(|det| FemError::InvertedElement { element: e, det })?;
        for la in 0..10 {
            for i in 0..3 {
                let ga = 3 * el[la] + i;
                let c = dof[ga];
                for lb in 0..10 {
                    for j in 0..3 {
                        let gb = 3 * el[lb] + j;
                        let r = dof[gb];
                        let v = k[3 * la + i][3 * lb + j];
                        if c == FIXED {
                            // row r (free) gets -K_rc u_c: handled from the free side below
                            continue;
                        }
                        if r == FIXED {
                            rhs[c] -= v * prescribed[gb];
                            continue;
                        }
                        if r < c {
                            continue;
                        }
                        let rows = &row_idx[col_ptr[c]..col_ptr[c + 1]];
                        let p = rows
                            .binary_search(&r)
                            .expect("pattern holds every element pair");
                        values[col_ptr[c] + p] += v;
                    }
                }
            }
        }
    }
    Ok((
        LowerCsc {
            n: n_free,
            col_ptr,
            row_idx,
            values,
        },
        rhs,
    ))
}

/// A kept sparse Cholesky factorisation `K = L L^T` (faer, AMD ordering).
#[derive(Debug)]
pub struct Factor {
    symbolic: SymbolicCholesky<usize>,
    values: Vec<f64>,
    n: usize,
}

impl Factor {
    /// Factorises the matrix (symbolic analysis and numeric factorisation).
    ///
    /// # Errors
    /// [`FemError::Factorisation`] if faer fails (not positive definite, out of memory).
    pub fn new(a: &LowerCsc) -> Result<Self, FemError> {
        let err = |e: &dyn std::fmt::Debug| FemError::Factorisation {
            detail: format!("{e:?}"),
        };
        let sym = SymbolicSparseColMatRef::new_checked(a.n, a.n, &a.col_ptr, None, &a.row_idx);
        let symbolic = factorize_symbolic_cholesky(
            sym,
            Side::Lower,
            SymmetricOrdering::Amd,
            Default::default(),
        )
        .map_err(|e| err(&e))?;
        let mut values = Vec::new();
        values
            .try_reserve_exact(symbolic.len_val())
            .map_err(|e| err(&e))?;
        values.resize(symbolic.len_val(), 0.0);
        let mat = SparseColMatRef::new(sym, &a.values);
        let par = Par::Seq;
        let mut mem = MemBuffer::try_new(
            symbolic.factorize_numeric_llt_scratch::<f64>(par, Default::default()),
        )
        .map_err(|e| err(&e))?;
        symbolic
            .factorize_numeric_llt(
                &mut values,
                mat,
                Side::Lower,
                Default::default(),
                par,
                MemStack::new(&mut mem),
                Default::default(),
            )
            .map_err(|e| err(&e))?;
        Ok(Factor {
            symbolic,
            values,
            n: a.n,
        })
    }

    /// Non-zeros stored in the factor.
    pub fn nnz(&self) -> usize {
        self.values.len()
    }

    /// Order of the matrix.
    pub fn order(&self) -> usize {
        self.n
    }

    /// Solves `K X = B` in place for the columns of `b` (n x k).
    pub fn solve_in_place(&self, b: &mut Mat<f64>) {
        let par = Par::Seq;
        let llt = LltRef::<'_, usize, f64>::new(&self.symbolic, &self.values);
        let mut mem = MemBuffer::new(self.symbolic.solve_in_place_scratch::<f64>(b.ncols(), par));
        llt.solve_in_place_with_conj(Conj::No, b.as_mut(), par, MemStack::new(&mut mem));
    }

    /// Solves `K x = b` for one vector.
    pub fn solve(&self, b: &[f64]) -> Vec<f64> {
        let mut m = Mat::<f64>::from_fn(self.n, 1, |i, _| b[i]);
        self.solve_in_place(&mut m);
        (0..self.n).map(|i| m[(i, 0)]).collect()
    }
}
