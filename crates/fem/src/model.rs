//! One refinement level: the mesh, its constraints, the factorised stiffness, and the loads it
//! answers with the kept factorisation.
//!
//! Constraints `C u = g` of the indentation and of the sphere contact are enforced by Lagrange
//! multipliers on the kept factorisation: with `Z = K^{-1} C^T` (a few multi-column solves),
//! `W = C Z` (dense, one row per constrained node) and `u0 = K^{-1} f`, the multipliers solve
//! `W λ = g - C u0` and `u = u0 + Z λ`. `λ_j n_j` is the force the rigid body applies at node
//! `j`. The sphere's frictionless contact is the bound-constrained problem
//! `min ½ λ^T W λ + λ^T (C u0 + g0)`, `λ >= 0` (gap `g0 + C u >= 0`, `λ · gap = 0`), solved
//! by the Lawson-Hanson active-set method, which terminates in finitely many steps.

use std::sync::Arc;
use std::time::Instant;

use faer::Mat;
use serde::{Deserialize, Serialize};

use crate::element::tri6_shape;
use crate::error::FemError;
use crate::geometry::{Geometry, Sizing, SurfacePoint};
use crate::mesh::{Mesh, add, cross, dot, norm, scale, sub, unit};
use crate::solver::{FIXED, Factor, assemble};

/// A boundary face takes part in a load only if its outward normal has at least this cosine
/// with the direction the load comes from (the load point's normal for a patch or a punch, the
/// direction to the sphere's centre for a contact): faces of an opposite wall or at right
/// angles (symmetry planes of the test blocks) are never loaded.
pub const FACING_COS: f64 = 0.1;

/// Default radius of a load patch \[m\].
pub const DEFAULT_PATCH_RADIUS: f64 = 0.004;

/// Isotropic linear-elastic material.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Material {
    /// Young's modulus E \[Pa\].
    pub youngs_pa: f64,
    /// Poisson's ratio.
    pub poisson: f64,
}

impl Material {
    /// Lamé's `(λ, μ)` \[Pa\].
    pub fn lame(&self) -> (f64, f64) {
        let (e, nu) = (self.youngs_pa, self.poisson);
        (
            e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu)),
            e / (2.0 * (1.0 + nu)),
        )
    }

    fn validate(&self) -> Result<(), FemError> {
        if !(self.youngs_pa.is_finite()
            && self.youngs_pa > 0.0
            && self.poisson > -1.0
            && self.poisson < 0.5)
        {
            return Err(FemError::InvalidMaterial {
                detail: format!(
                    "need E > 0 and -1 < nu < 0.5 (got E = {}, nu = {})",
                    self.youngs_pa, self.poisson
                ),
            });
        }
        Ok(())
    }
}

/// A load at a surface point `at` (snapped to the surface) with the outward normal `n` there.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Load {
    /// The total force \[N\] as a uniform traction on the surface within `patch_radius` \[m\]
    /// of the point.
    Force {
        /// Load point \[m\].
        at: [f64; 3],
        /// Total force \[N\] (its resultant is exact to round-off).
        force: [f64; 3],
        /// Patch radius \[m\].
        patch_radius: f64,
    },
    /// A rigid flat frictionless punch: every boundary node within `patch_radius` of the
    /// point moves by `depth` along `-n`; tangential motion free.
    Indent {
        /// Load point \[m\].
        at: [f64; 3],
        /// Depth \[m\], along the inward normal.
        depth: f64,
        /// Patch radius \[m\].
        patch_radius: f64,
    },
    /// A rigid sphere of `radius` touching the surface at `at`, pushed `depth` along the inward
    /// normal (centre `at + (radius - depth) n`); frictionless contact.
    Sphere {
        /// Contact point \[m\].
        at: [f64; 3],
        /// Sphere radius \[m\].
        radius: f64,
        /// Depth \[m\].
        depth: f64,
    },
}

impl Load {
    /// The load point.
    pub fn at(&self) -> [f64; 3] {
        match *self {
            Load::Force { at, .. } | Load::Indent { at, .. } | Load::Sphere { at, .. } => at,
        }
    }

    fn validate(&self) -> Result<(), FemError> {
        let bad = |d: String| Err(FemError::InvalidLoad { detail: d });
        if !self.at().iter().all(|v| v.is_finite()) {
            return bad("the load point must be finite".into());
        }
        match *self {
            Load::Force {
                force,
                patch_radius,
                ..
            } => {
                if !force.iter().all(|v| v.is_finite()) {
                    return bad("the force must be finite".into());
                }
                if !(patch_radius.is_finite() && patch_radius > 0.0) {
                    return bad(format!("patch radius must be > 0 (got {patch_radius})"));
                }
            }
            Load::Indent {
                depth,
                patch_radius,
                ..
            } => {
                if !depth.is_finite() {
                    return bad("the depth must be finite".into());
                }
                if !(patch_radius.is_finite() && patch_radius > 0.0) {
                    return bad(format!("patch radius must be > 0 (got {patch_radius})"));
                }
            }
            Load::Sphere { radius, depth, .. } => {
                if !(radius.is_finite() && radius > 0.0) {
                    return bad(format!("sphere radius must be > 0 (got {radius})"));
                }
                if !(depth.is_finite() && depth > 0.0 && depth < radius) {
                    return bad(format!("sphere depth must be in (0, radius) (got {depth})"));
                }
            }
        }
        Ok(())
    }
}

/// Wall-clock costs of building a model \[s\] and its memory.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BuildStats {
    /// Meshing.
    pub mesh_s: f64,
    /// Assembly (pattern and values).
    pub assemble_s: f64,
    /// Symbolic analysis and numeric factorisation.
    pub factor_s: f64,
    /// Free dofs.
    pub dofs: usize,
    /// Elements.
    pub elements: usize,
    /// Nodes.
    pub nodes: usize,
    /// Non-zeros of the stored lower triangle.
    pub matrix_nnz: usize,
    /// Non-zeros of the Cholesky factor.
    pub factor_nnz: usize,
    /// Estimate of the peak memory: factor and matrix values and indices, mesh \[bytes\].
    pub peak_bytes: u64,
}

/// A factorised model of one level.
#[derive(Debug)]
pub struct Model {
    mesh: Arc<Mesh>,
    geometry: Option<Geometry>,
    material: Material,
    level: usize,
    dof: Vec<usize>,
    prescribed: Vec<f64>,
    rhs_prescribed: Vec<f64>,
    factor: Factor,
    fixed_node: Vec<bool>,
    stats: BuildStats,
}

/// Contact details of a sphere or indentation solve.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ContactInfo {
    /// Nodes in contact (constraint active).
    pub active_nodes: usize,
    /// Candidate nodes considered.
    pub candidates: usize,
    /// Contact radius \[m\]: midway between the farthest active node and the nearest inactive
    /// candidate beyond it, measured in the tangent plane at the load point.
    pub radius_m: f64,
    /// Active-set steps.
    pub iterations: usize,
}

/// The displacement field of one load.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Solution {
    #[serde(skip)]
    mesh: Option<Arc<Mesh>>,
    /// Nodal displacements \[m\].
    pub u: Vec<[f64; 3]>,
    /// The load point on the surface \[m\].
    pub load_point: [f64; 3],
    /// Outward normal there.
    pub normal: [f64; 3],
    /// Displacement of the load point \[m\].
    pub load_point_u: [f64; 3],
    /// The force the load applies to the object \[N\].
    pub reaction_n: [f64; 3],
    /// Contact details (indentation and sphere).
    pub contact: Option<ContactInfo>,
    /// Time of this solve, all of it (load vector, constraints, active set) \[s\].
    pub solve_s: f64,
    /// Time of one more plain solve with the kept factorisation \[s\].
    pub resolve_s: f64,
}

impl Solution {
    /// Displacement at the surface point nearest to `x` (the face's shape functions at the
    /// located point), `None` for a solution detached from its mesh.
    pub fn displacement_at(&self, x: [f64; 3]) -> Option<[f64; 3]> {
        let mesh = self.mesh.as_ref()?;
        let bp = mesh.locate_on_boundary(x)?;
        Some(interp_face(mesh, &self.u, bp.face, bp.st))
    }

    /// Positions and displacements of the boundary nodes.
    pub fn surface(&self) -> Vec<([f64; 3], [f64; 3])> {
        match &self.mesh {
            Some(m) => m
                .boundary_nodes
                .iter()
                .map(|&i| (m.nodes[i], self.u[i]))
                .collect(),
            None => Vec::new(),
        }
    }
}

fn interp_face(mesh: &Mesh, u: &[[f64; 3]], face: usize, st: [f64; 2]) -> [f64; 3] {
    let n = tri6_shape(st);
    let mut out = [0.0; 3];
    for (k, &node) in mesh.faces[face].nodes.iter().enumerate() {
        out = add(out, scale(u[node], n[k]));
    }
    out
}

fn secs(t: Instant) -> f64 {
    t.elapsed().as_secs_f64()
}

impl Model {
    /// The scene's object at `level` on a uniform grid, clamped at the bottom.
    ///
    /// # Errors
    /// See [`Model::graded`].
    pub fn new(scene: &deform_core::scene::Scene, level: usize) -> Result<Self, FemError> {
        Self::graded(scene, level, None)
    }

    /// The scene's object at `level`, graded towards the scene point `focus` (e.g. a load
    /// point), clamped at the bottom: every boundary node within `support.bottom_height_m` of
    /// the lowest point has all components zero.
    ///
    /// # Errors
    /// [`FemError::UnsupportedObject`] for mesh objects, [`FemError::InvalidMaterial`],
    /// [`FemError::NoSupport`], [`FemError::Factorisation`], [`FemError::InvertedElement`].
    pub fn graded(
        scene: &deform_core::scene::Scene,
        level: usize,
        focus: Option<[f64; 3]>,
    ) -> Result<Self, FemError> {
        let geometry = Geometry::from_scene(&scene.object)?;
        let focus = focus.map(|f| geometry.snap(f).map_or(f, |s| s.x));
        Self::scene_model(scene, geometry, &geometry.default_sizing(), level, focus)
    }

    /// The scene's object at `level`, graded towards the load point with cell sizes scaled
    /// to the load ([`Geometry::sizing_for`]), clamped at the bottom as in [`Model::graded`].
    ///
    /// # Errors
    /// As [`Model::graded`].
    pub fn for_load(
        scene: &deform_core::scene::Scene,
        level: usize,
        load: &Load,
    ) -> Result<Self, FemError> {
        let geometry = Geometry::from_scene(&scene.object)?;
        let focus = geometry.snap(load.at()).map_or(load.at(), |s| s.x);
        Self::scene_model(
            scene,
            geometry,
            &geometry.sizing_for(load),
            level,
            Some(focus),
        )
    }

    fn scene_model(
        scene: &deform_core::scene::Scene,
        geometry: Geometry,
        sizing: &Sizing,
        level: usize,
        focus: Option<[f64; 3]>,
    ) -> Result<Self, FemError> {
        let material = Material {
            youngs_pa: scene.material.youngs_pa,
            poisson: scene.material.poisson,
        };
        let h = scene.support.bottom_height_m;
        let z0 = geometry.lowest_z();
        Self::from_geometry(
            geometry,
            sizing,
            level,
            focus,
            material,
            &|x, on_boundary| {
                if on_boundary && x[2] <= z0 + h + 1e-12 {
                    [Some(0.0); 3]
                } else {
                    [None; 3]
                }
            },
        )
    }

    /// A model of any [`Geometry`] with the constraint rule `bc(x, on_boundary)`: per
    /// component `Some(value)` prescribes the displacement \[m\].
    ///
    /// # Errors
    /// As [`Model::graded`].
    pub fn from_geometry(
        geometry: Geometry,
        sizing: &Sizing,
        level: usize,
        focus: Option<[f64; 3]>,
        material: Material,
        bc: &dyn Fn([f64; 3], bool) -> [Option<f64>; 3],
    ) -> Result<Self, FemError> {
        let t = Instant::now();
        let mesh = geometry.mesh(sizing, level, focus)?;
        let mesh_s = secs(t);
        let mut m = Self::from_mesh(mesh, material, bc, Some(geometry))?;
        m.level = level;
        m.stats.mesh_s = mesh_s;
        Ok(m)
    }

    /// A model of a given mesh (see [`Model::from_geometry`] for `bc`); `geometry` snaps load
    /// points to the exact surface (without it, to the mesh's boundary).
    ///
    /// # Errors
    /// As [`Model::graded`].
    pub fn from_mesh(
        mesh: Mesh,
        material: Material,
        bc: &dyn Fn([f64; 3], bool) -> [Option<f64>; 3],
        geometry: Option<Geometry>,
    ) -> Result<Self, FemError> {
        material.validate()?;
        let nn = mesh.nodes.len();
        let mut on_boundary = vec![false; nn];
        for &i in &mesh.boundary_nodes {
            on_boundary[i] = true;
        }
        let mut dof = vec![FIXED; 3 * nn];
        let mut prescribed = vec![0.0; 3 * nn];
        let mut fixed_node = vec![false; nn];
        let mut n_free = 0;
        let mut n_fixed = 0;
        for i in 0..nn {
            let c = bc(mesh.nodes[i], on_boundary[i]);
            for k in 0..3 {
                match c[k] {
                    Some(v) => {
                        prescribed[3 * i + k] = v;
                        n_fixed += 1;
                        fixed_node[i] = true;
                    }
                    None => {
                        dof[3 * i + k] = n_free;
                        n_free += 1;
                    }
                }
            }
        }
        if n_fixed == 0 {
            return Err(FemError::NoSupport {
                detail: "no node is constrained (the support height selects no boundary node)"
                    .into(),
            });
        }
        let (lambda, mu) = material.lame();
        let t = Instant::now();
        let (k, rhs_prescribed) = assemble(&mesh, &dof, n_free, &prescribed, lambda, mu)?;
        let assemble_s = secs(t);
        let t = Instant::now();
        let factor = Factor::new(&k)?;
        let factor_s = secs(t);
        let mesh_bytes =
            (mesh.nodes.len() * 24 + mesh.elements.len() * 80 + mesh.faces.len() * 64) as u64;
        let stats = BuildStats {
            mesh_s: 0.0,
            assemble_s,
            factor_s,
            dofs: n_free,
            elements: mesh.elements.len(),
            nodes: nn,
            matrix_nnz: k.values.len(),
            factor_nnz: factor.nnz(),
            // factor values + (its index structure, roughly a tenth) + matrix values and rows
            peak_bytes: (factor.nnz() as u64) * 8 * 11 / 10
                + (k.values.len() as u64) * 16
                + mesh_bytes,
        };
        Ok(Model {
            mesh: Arc::new(mesh),
            geometry,
            material,
            level: 0,
            dof,
            prescribed,
            rhs_prescribed,
            factor,
            fixed_node,
            stats,
        })
    }

    /// The mesh.
    pub fn mesh(&self) -> &Mesh {
        &self.mesh
    }

    /// The exact geometry, if the model was built from one.
    pub fn geometry(&self) -> Option<&Geometry> {
        self.geometry.as_ref()
    }

    /// The material.
    pub fn material(&self) -> Material {
        self.material
    }

    /// The refinement level.
    pub fn level(&self) -> usize {
        self.level
    }

    /// Build costs and sizes.
    pub fn stats(&self) -> &BuildStats {
        &self.stats
    }

    /// Whether node `i` has a constrained component.
    pub fn is_constrained(&self, i: usize) -> bool {
        self.fixed_node[i]
    }

    /// Whether every component of node `i` is constrained (it cannot touch anything).
    pub fn is_fully_constrained(&self, i: usize) -> bool {
        (0..3).all(|k| self.dof[3 * i + k] == FIXED)
    }

    /// Free dof index of node `i`, component `k` (`None` if constrained).
    pub fn dof(&self, i: usize, k: usize) -> Option<usize> {
        let d = self.dof[3 * i + k];
        (d != FIXED).then_some(d)
    }

    /// The surface point nearest to `x` with its outward normal: the exact surface when the
    /// geometry is known, else the mesh boundary.
    pub fn snap(&self, x: [f64; 3]) -> Option<SurfacePoint> {
        if let Some(s) = self.geometry.as_ref().and_then(|g| g.snap(x)) {
            return Some(s);
        }
        let bp = self.mesh.locate_on_boundary(x)?;
        let (_, ts, tt) = self.mesh.face_point(bp.face, bp.st);
        Some(SurfacePoint {
            x: bp.x,
            normal: unit(cross(ts, tt)),
        })
    }

    fn expand(&self, free: &[f64]) -> Vec<[f64; 3]> {
        (0..self.mesh.nodes.len())
            .map(|i| {
                std::array::from_fn(|k| {
                    let d = self.dof[3 * i + k];
                    if d == FIXED {
                        self.prescribed[3 * i + k]
                    } else {
                        free[d]
                    }
                })
            })
            .collect()
    }

    fn restrict(&self, nodal: &[f64]) -> Vec<f64> {
        let mut b = self.rhs_prescribed.clone();
        for (g, &d) in self.dof.iter().enumerate() {
            if d != FIXED {
                b[d] += nodal[g];
            }
        }
        b
    }

    /// Displacements for the nodal force vector `f` (3 per node, \[N\]) plus the prescribed
    /// values.
    pub fn solve_nodal(&self, f: &[f64]) -> Vec<[f64; 3]> {
        let b = self.restrict(f);
        self.expand(&self.factor.solve(&b))
    }

    /// Internal nodal forces `K u` over every node (3 per node, \[N\]): at constrained dofs
    /// this minus the applied nodal force is the support reaction.
    pub fn internal_forces(&self, u: &[[f64; 3]]) -> Vec<f64> {
        let (lambda, mu) = self.material.lame();
        let rule = crate::element::tet_rule_15();
        let mut out = vec![0.0; 3 * u.len()];
        for el in &self.mesh.elements {
            let x: [[f64; 3]; 10] = std::array::from_fn(|t| self.mesh.nodes[el[t]]);
            let Ok(k) = crate::element::tet10_stiffness(&x, lambda, mu, &rule) else {
                continue;
            };
            for a in 0..30 {
                let mut s = 0.0;
                for b in 0..30 {
                    s += k[a][b] * u[el[b / 3]][b % 3];
                }
                out[3 * el[a / 3] + a % 3] += s;
            }
        }
        out
    }

    /// Sum of the support reactions (the forces the constraints apply to the object) for the
    /// solution `u` under the nodal load `f` \[N\].
    pub fn support_reaction(&self, u: &[[f64; 3]], f: &[f64]) -> [f64; 3] {
        let ku = self.internal_forces(u);
        let mut r = [0.0; 3];
        for (g, &d) in self.dof.iter().enumerate() {
            if d == FIXED {
                r[g % 3] += ku[g] - f[g];
            }
        }
        r
    }

    /// The nodal force vector of `force` spread as a uniform traction over the surface within
    /// `patch_radius` of the surface point `at` (faces sub-divided so the patch edge is
    /// resolved to a quarter of the radius; normalised so the resultant is `force` exactly).
    ///
    /// # Errors
    /// [`FemError::InvalidLoad`] if the patch holds no quadrature point.
    pub fn patch_force(
        &self,
        at: [f64; 3],
        force: [f64; 3],
        patch_radius: f64,
    ) -> Result<Vec<f64>, FemError> {
        let n_at = self.snap(at).map_or([0.0; 3], |s| s.normal);
        let near = self.mesh.faces_near(at, patch_radius);
        let mut sel = vec![false; self.mesh.faces.len()];
        for &f in &near {
            sel[f] = true;
        }
        let sub = |f: usize| {
            ((2.0 * self.mesh.face_size(f) / (0.25 * patch_radius)).ceil() as usize).clamp(1, 64)
        };
        // the patch: the surface within the radius on the side the load point's normal faces
        // (not an opposite wall, not a face at right angles such as a symmetry plane)
        let inside = |x: [f64; 3], n: [f64; 3]| {
            norm(sub_(x, at)) <= patch_radius && dot(n, n_at) > FACING_COS
        };
        // area first (unit traction along x), then the scaled traction
        let (_, area) = self.mesh.integrate_traction(&|f| sel[f], &sub, &|x, n| {
            if inside(x, n) {
                [1.0, 0.0, 0.0]
            } else {
                [0.0; 3]
            }
        });
        let a = area[0];
        if !(a > 0.0) {
            return Err(FemError::InvalidLoad {
                detail: format!("the patch of radius {patch_radius} m at {at:?} holds no surface"),
            });
        }
        let t = scale(force, 1.0 / a);
        let (f, _) = self.mesh.integrate_traction(&|f| sel[f], &sub, &|x, n| {
            if inside(x, n) { t } else { [0.0; 3] }
        });
        Ok(f)
    }

    /// Nodes of the boundary faces within `radius` of `around` whose outward normal (at the
    /// face centre) has a cosine above [`FACING_COS`] with `towards(x)`.
    fn facing_nodes(
        &self,
        around: [f64; 3],
        radius: f64,
        towards: &dyn Fn([f64; 3]) -> [f64; 3],
    ) -> Vec<bool> {
        let mut on = vec![false; self.mesh.nodes.len()];
        for f in self.mesh.faces_near(around, radius) {
            let (x, ts, tt) = self.mesh.face_point(f, [1.0 / 3.0, 1.0 / 3.0]);
            if dot(unit(cross(ts, tt)), unit(towards(x))) > FACING_COS {
                for &n in &self.mesh.faces[f].nodes {
                    on[n] = true;
                }
            }
        }
        on
    }

    /// Solves one load with the kept factorisation.
    ///
    /// # Errors
    /// [`FemError::InvalidLoad`] for bad parameters or a point with no surface;
    /// [`FemError::Contact`] if the contact does not settle.
    pub fn solve(&self, load: &Load) -> Result<Solution, FemError> {
        load.validate()?;
        let t0 = Instant::now();
        let sp = self.snap(load.at()).ok_or_else(|| FemError::InvalidLoad {
            detail: "the model has no surface".into(),
        })?;
        let (at, n) = (sp.x, sp.normal);
        let nn = self.mesh.nodes.len();
        let (u, reaction, contact, b_last) = match *load {
            Load::Force {
                force,
                patch_radius,
                ..
            } => {
                let f = self.patch_force(at, force, patch_radius)?;
                let b = self.restrict(&f);
                let x = self.factor.solve(&b);
                (self.expand(&x), force, None, b)
            }
            Load::Indent {
                depth,
                patch_radius,
                ..
            } => {
                let facing = self.facing_nodes(at, 2.0 * patch_radius, &|_| n);
                let mut cand: Vec<usize> = self
                    .mesh
                    .boundary_nodes
                    .iter()
                    .copied()
                    .filter(|&i| {
                        facing[i]
                            && !self.is_fully_constrained(i)
                            && norm(sub_(self.mesh.nodes[i], at)) <= patch_radius
                    })
                    .collect();
                if cand.is_empty() {
                    // coarse mesh: the nearest free boundary node carries the punch
                    if let Some(&i) = self
                        .mesh
                        .boundary_nodes
                        .iter()
                        .filter(|&&i| facing[i] && !self.is_fully_constrained(i))
                        .min_by(|&&a, &&b| {
                            norm(sub_(self.mesh.nodes[a], at))
                                .total_cmp(&norm(sub_(self.mesh.nodes[b], at)))
                        })
                    {
                        cand.push(i);
                    }
                }
                let dirs: Vec<[f64; 3]> = cand.iter().map(|_| n).collect();
                let sys = self.constraint_system(&cand, &dirs, None);
                // n . u_j = -depth
                let rhs: Vec<f64> = (0..cand.len()).map(|j| -depth - sys.cu0[j]).collect();
                let lam = dense_solve(&sys.w, &rhs).ok_or_else(|| FemError::Contact {
                    detail: "indentation constraints are dependent".into(),
                })?;
                let (u, b) = self.apply_multipliers(&cand, &dirs, &lam, None);
                let mut r = [0.0; 3];
                for (j, &l) in lam.iter().enumerate() {
                    r = add(r, scale(dirs[j], l));
                }
                let info = ContactInfo {
                    active_nodes: cand.len(),
                    candidates: cand.len(),
                    radius_m: patch_radius,
                    iterations: 1,
                };
                (u, r, Some(info), b)
            }
            Load::Sphere { radius, depth, .. } => self.sphere_contact(at, n, radius, depth)?,
        };
        let solve_s = secs(t0);
        let t1 = Instant::now();
        let _ = self.factor.solve(&b_last);
        let resolve_s = secs(t1);
        let bp = self.mesh.locate_on_boundary(at);
        let load_point_u = bp.map_or([0.0; 3], |bp| interp_face(&self.mesh, &u, bp.face, bp.st));
        debug_assert_eq!(u.len(), nn);
        Ok(Solution {
            mesh: Some(self.mesh.clone()),
            u,
            load_point: at,
            normal: n,
            load_point_u,
            reaction_n: reaction,
            contact,
            solve_s,
            resolve_s,
        })
    }

    /// `W = C K^{-1} C^T` and `C u0` for constraints `n_j . u_{node_j}` (`u0 = K^{-1} f`).
    fn constraint_system(
        &self,
        nodes: &[usize],
        dirs: &[[f64; 3]],
        f: Option<&[f64]>,
    ) -> ConstraintSystem {
        let m = nodes.len();
        let nf = self.factor.order();
        let mut w = vec![vec![0.0; m]; m];
        let row = |j: usize, x: &dyn Fn(usize) -> f64| -> f64 {
            let mut s = 0.0;
            for k in 0..3 {
                if let Some(d) = self.dof(nodes[j], k) {
                    s += dirs[j][k] * x(d);
                }
            }
            s
        };
        const BATCH: usize = 32;
        let mut start = 0;
        while start < m {
            let end = (start + BATCH).min(m);
            let mut z = Mat::<f64>::zeros(nf, end - start);
            for c in start..end {
                for k in 0..3 {
                    if let Some(d) = self.dof(nodes[c], k) {
                        z[(d, c - start)] = dirs[c][k];
                    }
                }
            }
            self.factor.solve_in_place(&mut z);
            for j in 0..m {
                for c in start..end {
                    w[j][c] = row(j, &|d| z[(d, c - start)]);
                }
            }
            start = end;
        }
        let cu0 = match f {
            Some(f) => {
                let x = self.factor.solve(&self.restrict(f));
                (0..m).map(|j| row(j, &|d| x[d])).collect()
            }
            None if self.rhs_prescribed.iter().all(|&v| v == 0.0) => vec![0.0; m],
            None => {
                let x = self.factor.solve(&self.rhs_prescribed);
                (0..m).map(|j| row(j, &|d| x[d])).collect()
            }
        };
        // symmetrise against round-off
        for j in 0..m {
            for c in 0..j {
                let a = 0.5 * (w[j][c] + w[c][j]);
                w[j][c] = a;
                w[c][j] = a;
            }
        }
        ConstraintSystem { w, cu0 }
    }

    /// `u = K^{-1} (f + C^T λ)` (one solve), returned with its right-hand side.
    fn apply_multipliers(
        &self,
        nodes: &[usize],
        dirs: &[[f64; 3]],
        lam: &[f64],
        f: Option<&[f64]>,
    ) -> (Vec<[f64; 3]>, Vec<f64>) {
        let mut fn_ = f.map_or_else(|| vec![0.0; 3 * self.mesh.nodes.len()], |f| f.to_vec());
        for (j, &i) in nodes.iter().enumerate() {
            for k in 0..3 {
                fn_[3 * i + k] += lam[j] * dirs[j][k];
            }
        }
        let b = self.restrict(&fn_);
        (self.expand(&self.factor.solve(&b)), b)
    }

    #[allow(clippy::type_complexity)]
    fn sphere_contact(
        &self,
        at: [f64; 3],
        n: [f64; 3],
        radius: f64,
        depth: f64,
    ) -> Result<(Vec<[f64; 3]>, [f64; 3], Option<ContactInfo>, Vec<f64>), FemError> {
        let centre = add(at, scale(n, radius - depth));
        let gap0 = |x: [f64; 3]| norm(sub_(x, centre)) - radius;
        let free_boundary: Vec<usize> = self
            .mesh
            .boundary_nodes
            .iter()
            .copied()
            .filter(|&i| !self.is_fully_constrained(i))
            .collect();
        let mut margin = 1.5 * depth;
        let mut iterations = 0;
        for _round in 0..6 {
            let facing = self.facing_nodes(centre, radius + margin, &|x| sub_(centre, x));
            let cand: Vec<usize> = free_boundary
                .iter()
                .copied()
                .filter(|&i| facing[i] && gap0(self.mesh.nodes[i]) < margin)
                .collect();
            if cand.is_empty() {
                return Err(FemError::Contact {
                    detail: "no surface node lies near the sphere".into(),
                });
            }
            let dirs: Vec<[f64; 3]> = cand
                .iter()
                .map(|&i| unit(sub_(self.mesh.nodes[i], centre)))
                .collect();
            let g0: Vec<f64> = cand.iter().map(|&i| gap0(self.mesh.nodes[i])).collect();
            let sys = self.constraint_system(&cand, &dirs, None);
            // gap = g0 + C u0 + W λ >= 0, λ >= 0, λ gap = 0
            let q: Vec<f64> = (0..cand.len()).map(|j| g0[j] + sys.cu0[j]).collect();
            let (lam, it) =
                lawson_hanson(&sys.w, &q, 1e-10 * depth).ok_or_else(|| FemError::Contact {
                    detail: "the active-set method did not settle".into(),
                })?;
            iterations += it;
            let (u, b) = self.apply_multipliers(&cand, &dirs, &lam, None);
            // every other free boundary node must stay outside the sphere
            let in_cand: std::collections::HashSet<usize> = cand.iter().copied().collect();
            let violated = free_boundary.iter().any(|&i| {
                facing[i] && !in_cand.contains(&i) && {
                    let x = add(self.mesh.nodes[i], u[i]);
                    norm(sub_(x, centre)) - radius < -1e-6 * depth
                }
            });
            if violated {
                margin *= 2.0;
                continue;
            }
            let mut r = [0.0; 3];
            let mut active = 0;
            let mut rmax: f64 = 0.0;
            let tang = |x: [f64; 3]| {
                let d = sub_(x, at);
                norm(sub_(d, scale(n, dot(d, n))))
            };
            for (j, &l) in lam.iter().enumerate() {
                if l > 0.0 {
                    r = add(r, scale(dirs[j], l));
                    active += 1;
                    rmax = rmax.max(tang(self.mesh.nodes[cand[j]]));
                }
            }
            let beyond = cand
                .iter()
                .enumerate()
                .filter(|&(j, _)| lam[j] <= 0.0)
                .map(|(_, &i)| tang(self.mesh.nodes[i]))
                .filter(|&d| d > rmax)
                .fold(f64::INFINITY, f64::min);
            let radius_m = if beyond.is_finite() {
                0.5 * (rmax + beyond)
            } else {
                rmax
            };
            let info = ContactInfo {
                active_nodes: active,
                candidates: cand.len(),
                radius_m,
                iterations,
            };
            return Ok((u, r, Some(info), b));
        }
        Err(FemError::Contact {
            detail: "the contact zone kept growing past the candidate set".into(),
        })
    }
}

fn sub_(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    sub(a, b)
}

struct ConstraintSystem {
    w: Vec<Vec<f64>>,
    cu0: Vec<f64>,
}

/// Dense symmetric positive-definite solve (Cholesky), `None` if not positive definite.
pub(crate) fn dense_solve(a: &[Vec<f64>], b: &[f64]) -> Option<Vec<f64>> {
    let n = b.len();
    let mut l = vec![vec![0.0; n]; n];
    for i in 0..n {
        for j in 0..=i {
            let mut s = a[i][j];
            for k in 0..j {
                s -= l[i][k] * l[j][k];
            }
            if i == j {
                if !(s > 0.0) {
                    return None;
                }
                l[i][i] = s.sqrt();
            } else {
                l[i][j] = s / l[j][j];
            }
        }
    }
    let mut y = b.to_vec();
    for i in 0..n {
        for k in 0..i {
            y[i] -= l[i][k] * y[k];
        }
        y[i] /= l[i][i];
    }
    for i in (0..n).rev() {
        for k in i + 1..n {
            y[i] -= l[k][i] * y[k];
        }
        y[i] /= l[i][i];
    }
    Some(y)
}

/// Lawson-Hanson active set for `min ½ λ^T W λ + q^T λ`, `λ >= 0` (`W` symmetric positive
/// definite): returns `λ` and the number of outer steps. The optimality conditions are the
/// contact conditions with `gap = W λ + q`.
pub(crate) fn lawson_hanson(w: &[Vec<f64>], q: &[f64], tol: f64) -> Option<(Vec<f64>, usize)> {
    let m = q.len();
    let mut lam = vec![0.0; m];
    let mut passive = vec![false; m];
    // warm start: the initially penetrating nodes
    for j in 0..m {
        passive[j] = q[j] < 0.0;
    }
    let gap = |lam: &[f64]| -> Vec<f64> {
        (0..m)
            .map(|i| q[i] + (0..m).map(|k| w[i][k] * lam[k]).sum::<f64>())
            .collect()
    };
    let solve_passive = |passive: &[bool]| -> Option<Vec<f64>> {
        let idx: Vec<usize> = (0..m).filter(|&j| passive[j]).collect();
        let a: Vec<Vec<f64>> = idx
            .iter()
            .map(|&i| idx.iter().map(|&k| w[i][k]).collect())
            .collect();
        let b: Vec<f64> = idx.iter().map(|&i| -q[i]).collect();
        let z = dense_solve(&a, &b)?;
        let mut full = vec![0.0; m];
        for (p, &i) in idx.iter().enumerate() {
            full[i] = z[p];
        }
        Some(full)
    };
    let mut steps = 0;
    for _outer in 0..(4 * m + 20) {
        // inner loop: keep λ feasible
        for _inner in 0..(m + 5) {
            let z = solve_passive(&passive)?;
            if (0..m).all(|j| !passive[j] || z[j] > 0.0) {
                lam = z;
                break;
            }
            let mut alpha: f64 = 1.0;
            for j in 0..m {
                if passive[j] && z[j] <= 0.0 {
                    let d = lam[j] - z[j];
                    if d > 0.0 {
                        alpha = alpha.min(lam[j] / d);
                    } else {
                        alpha = 0.0;
                    }
                }
            }
            for j in 0..m {
                lam[j] += alpha * (z[j] - lam[j]);
                if passive[j] && lam[j] <= 1e-300 && z[j] <= 0.0 {
                    passive[j] = false;
                    lam[j] = 0.0;
                }
            }
        }
        steps += 1;
        let g = gap(&lam);
        // most violated inactive constraint
        let mut worst = None;
        let mut wv = -tol;
        for j in 0..m {
            if !passive[j] && g[j] < wv {
                wv = g[j];
                worst = Some(j);
            }
        }
        match worst {
            None => return Some((lam, steps)),
            Some(j) => passive[j] = true,
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lawson_hanson_solves_a_small_lcp() {
        let w = vec![vec![2.0, 1.0], vec![1.0, 2.0]];
        // unconstrained optimum λ = W^{-1}(-q) = (1, -1/2)... constrained: λ2 = 0, λ1 = 1/2
        let q = vec![-1.0, 1.0];
        let (lam, _) = lawson_hanson(&w, &q, 1e-14).unwrap();
        assert!((lam[0] - 0.5).abs() < 1e-12 && lam[1] == 0.0, "{lam:?}");
        let g1 = q[1] + w[1][0] * lam[0];
        assert!(g1 >= 0.0);
    }
}
