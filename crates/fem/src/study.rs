//! The convergence study: one load on every level, and the extrapolated estimate.
//!
//! Richardson extrapolation (e.g. Roache, *Verification and Validation in Computational Science
//! and Engineering*): with the mesh size `h_L = elements_L^{-1/3}` and a scalar `f_L` on the
//! last three levels, the observed order `p` solves
//! `(f_2 - f_1) / (f_3 - f_2) = (h_1^p - h_2^p) / (h_2^p - h_3^p)` and
//! `f* = f_3 + (f_3 - f_2) h_3^p / (h_2^p - h_3^p)`. The scalar is the load point's displacement
//! magnitude for a force and the force magnitude for an indentation or a sphere; the same `p`
//! extrapolates every component of every reported vector. When the differences change sign or
//! `p` falls outside [`ORDER_BAND`], the estimate is the finest level with the error bar
//! `|f_3 - f_2| / |f_3|`; otherwise the error bar is the extrapolation's own correction
//! `|f* - f_3| / |f*|`.

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::error::FemError;
use crate::mesh::norm;
use crate::model::{Load, Model};

/// Orders of convergence accepted for the extrapolation.
pub const ORDER_BAND: (f64, f64) = (0.5, 6.0);

/// What the study reports while it works.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Progress {
    /// Level being worked on.
    pub level: usize,
    /// Position of this level in the study (0-based) and the number of levels.
    pub index: usize,
    /// Number of levels.
    pub of: usize,
    /// `"mesh+factor"` before the model is built, `"solve"` before the load, `"done"` after.
    pub stage: &'static str,
    /// Free dofs, once known.
    pub dofs: Option<usize>,
}

/// A progress callback.
pub type ProgressFn = Arc<dyn Fn(&Progress) + Send + Sync>;

/// Options of [`converge`].
#[derive(Clone, Default)]
pub struct StudyOptions {
    /// Number of levels (>= 1).
    pub levels: usize,
    /// First level.
    pub first_level: usize,
    /// Query points (snapped to the surface).
    pub queries: Vec<[f64; 3]>,
    /// Uniform grids instead of grids graded towards the load point ([`Model::for_load`]).
    pub uniform: bool,
    /// Called at each stage.
    pub progress: Option<ProgressFn>,
}

impl std::fmt::Debug for StudyOptions {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("StudyOptions")
            .field("levels", &self.levels)
            .field("first_level", &self.first_level)
            .field("queries", &self.queries)
            .field("uniform", &self.uniform)
            .field("progress", &self.progress.is_some())
            .finish()
    }
}

/// The displacement at a query point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct QueryResult {
    /// The point on the surface \[m\].
    pub x: [f64; 3],
    /// Its displacement \[m\].
    pub u: [f64; 3],
}

/// One level of the study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LevelResult {
    /// Level.
    pub level: usize,
    /// Free dofs.
    pub dofs: usize,
    /// Elements.
    pub elements: usize,
    /// Nodes.
    pub nodes: usize,
    /// Meshing time \[s\].
    pub mesh_s: f64,
    /// Assembly time \[s\].
    pub assemble_s: f64,
    /// Factorisation time (symbolic + numeric) \[s\].
    pub factor_s: f64,
    /// The load's solve \[s\] (for contact: all of the active set).
    pub solve_s: f64,
    /// One more solve with the factorisation kept \[s\].
    pub resolve_s: f64,
    /// Peak memory estimate \[bytes\].
    pub peak_bytes: u64,
    /// Non-zeros of the Cholesky factor.
    pub factor_nnz: usize,
    /// Displacement of the load point \[m\].
    pub load_point_u: [f64; 3],
    /// Force the load applies to the object \[N\].
    pub reaction_n: [f64; 3],
    /// Contact radius (sphere) \[m\].
    pub contact_radius_m: Option<f64>,
    /// Query displacements.
    pub query: Vec<QueryResult>,
}

/// The extrapolated estimate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Estimate {
    /// Displacement of the load point \[m\].
    pub load_point_u: [f64; 3],
    /// Force the load applies \[N\].
    pub reaction_n: [f64; 3],
    /// Query displacements.
    pub query: Vec<QueryResult>,
    /// Relative error bar of the estimate (`null` in JSON with a single level).
    pub rel_err: f64,
    /// Observed order, when the extrapolation was used.
    pub order: Option<f64>,
    /// `"richardson"` or `"finest"` (the fallback).
    pub method: String,
}

/// All levels and the estimate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Convergence {
    /// Per level, coarse to fine.
    pub levels: Vec<LevelResult>,
    /// The extrapolated estimate.
    pub estimate: Estimate,
}

/// One level: build, solve, query.
///
/// # Errors
/// As [`Model::graded`] and [`Model::solve`].
pub fn run_level(
    scene: &deform_core::scene::Scene,
    load: &Load,
    level: usize,
    queries: &[[f64; 3]],
    uniform: bool,
) -> Result<LevelResult, FemError> {
    let model = if uniform {
        Model::new(scene, level)?
    } else {
        Model::for_load(scene, level, load)?
    };
    let sol = model.solve(load)?;
    let mut query = Vec::with_capacity(queries.len());
    for &q in queries {
        let x = model.snap(q).map_or(q, |s| s.x);
        let u = sol.displacement_at(x).unwrap_or([f64::NAN; 3]);
        query.push(QueryResult { x, u });
    }
    let st = model.stats();
    Ok(LevelResult {
        level,
        dofs: st.dofs,
        elements: st.elements,
        nodes: st.nodes,
        mesh_s: st.mesh_s,
        assemble_s: st.assemble_s,
        factor_s: st.factor_s,
        solve_s: sol.solve_s,
        resolve_s: sol.resolve_s,
        peak_bytes: st.peak_bytes,
        factor_nnz: st.factor_nnz,
        load_point_u: sol.load_point_u,
        reaction_n: sol.reaction_n,
        contact_radius_m: sol
            .contact
            .as_ref()
            .filter(|_| matches!(load, Load::Sphere { .. }))
            .map(|c| c.radius_m),
        query,
    })
}

/// Solves `load` on `opts.levels` levels and extrapolates.
///
/// # Errors
/// [`FemError::InvalidOptions`] for zero levels; otherwise as [`Model::graded`] and
/// [`Model::solve`].
pub fn converge(
    scene: &deform_core::scene::Scene,
    load: &Load,
    opts: &StudyOptions,
) -> Result<Convergence, FemError> {
    if opts.levels == 0 {
        return Err(FemError::InvalidOptions {
            detail: "levels must be at least 1".into(),
        });
    }
    let mut levels = Vec::with_capacity(opts.levels);
    for (index, level) in (opts.first_level..opts.first_level + opts.levels).enumerate() {
        if let Some(p) = &opts.progress {
            p(&Progress {
                level,
                index,
                of: opts.levels,
                stage: "mesh+factor",
                dofs: None,
            });
        }
        let r = run_level(scene, load, level, &opts.queries, opts.uniform)?;
        if let Some(p) = &opts.progress {
            p(&Progress {
                level,
                index,
                of: opts.levels,
                stage: "done",
                dofs: Some(r.dofs),
            });
        }
        levels.push(r);
    }
    let estimate = extrapolate(&levels, matches!(load, Load::Force { .. }));
    Ok(Convergence { levels, estimate })
}

/// Observed order from three (h, f) pairs, `h` decreasing; `None` if the differences change
/// sign or no order in (0.05, 12) fits.
pub fn observed_order(h: [f64; 3], f: [f64; 3]) -> Option<f64> {
    let e21 = f[1] - f[0];
    let e32 = f[2] - f[1];
    if e32 == 0.0 || e21 * e32 <= 0.0 {
        return None;
    }
    let r = e21 / e32;
    let phi = |p: f64| (h[0].powf(p) - h[1].powf(p)) / (h[1].powf(p) - h[2].powf(p));
    let (mut lo, mut hi) = (0.05, 12.0);
    if !(phi(lo) <= r && r <= phi(hi)) {
        return None;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if phi(mid) < r {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(0.5 * (lo + hi))
}

fn extrapolate(levels: &[LevelResult], by_displacement: bool) -> Estimate {
    let last = &levels[levels.len() - 1];
    let scalar = |l: &LevelResult| {
        if by_displacement {
            norm(l.load_point_u)
        } else {
            norm(l.reaction_n)
        }
    };
    let finest = |rel_err: f64| Estimate {
        load_point_u: last.load_point_u,
        reaction_n: last.reaction_n,
        query: last.query.clone(),
        rel_err,
        order: None,
        method: "finest".into(),
    };
    let k = levels.len();
    if k < 2 {
        return finest(f64::NAN);
    }
    let fallback_err = {
        let (a, b) = (scalar(&levels[k - 2]), scalar(last));
        if b != 0.0 {
            (b - a).abs() / b.abs()
        } else {
            f64::NAN
        }
    };
    if k < 3 {
        return finest(fallback_err);
    }
    let l = [&levels[k - 3], &levels[k - 2], &levels[k - 1]];
    let h: [f64; 3] = std::array::from_fn(|i| (l[i].elements as f64).powf(-1.0 / 3.0));
    let f: [f64; 3] = std::array::from_fn(|i| scalar(l[i]));
    let Some(p) = observed_order(h, f).filter(|p| (ORDER_BAND.0..=ORDER_BAND.1).contains(p)) else {
        return finest(fallback_err);
    };
    let c = h[2].powf(p) / (h[1].powf(p) - h[2].powf(p));
    let ex = |a: f64, b: f64| b + (b - a) * c;
    let v3 = |a: [f64; 3], b: [f64; 3]| -> [f64; 3] { std::array::from_fn(|i| ex(a[i], b[i])) };
    let fstar = ex(f[1], f[2]);
    let query = l[1]
        .query
        .iter()
        .zip(&l[2].query)
        .map(|(a, b)| crate::study::QueryResult {
            x: b.x,
            u: v3(a.u, b.u),
        })
        .collect();
    Estimate {
        load_point_u: v3(l[1].load_point_u, l[2].load_point_u),
        reaction_n: v3(l[1].reaction_n, l[2].reaction_n),
        query,
        rel_err: if fstar != 0.0 {
            (fstar - f[2]).abs() / fstar.abs()
        } else {
            f64::NAN
        },
        order: Some(p),
        method: "richardson".into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn observed_order_recovers_a_power_law() {
        let h: [f64; 3] = [0.3, 0.2, 0.13];
        let f: [f64; 3] = std::array::from_fn(|i| 2.0 + 0.7 * h[i].powf(2.5));
        let p = observed_order(h, f).unwrap();
        assert!((p - 2.5).abs() < 1e-9, "{p}");
        assert!(observed_order(h, [1.0, 2.0, 1.5]).is_none());
    }
}
