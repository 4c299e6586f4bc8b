//! The precomputed tier's tables (`deform_core::precomputed`) from this crate's finite-element
//! model, and their disk cache.
//!
//! ```text
//! factorise K once (level `level` of the scene's object)
//! for each anchor j, k in x, y, z:   solve a unit patch load e_k at A_j       (3 N_a solves)
//!     G(A_j, v) row k = u(v)          (reciprocity: G(A_j, v) = G(v, A_j)^T)
//! for each sample vertex s (at most `self_samples`, spread over the surface, supports excluded):
//!     solve the unit patch load -n_s at x_s                                  (|S| solves)
//!     c(s) = n_s . u(x_s) ... as a positive compliance, minus the patch's own local part
//!            c_local(a) = 2 (1 - nu^2) / (pi a E)   (uniform pressure on a disc of radius a,
//!                                                    centre deflection; Johnson §3.4)
//! c(v) for every other vertex: inverse-distance weights of its 4 nearest samples; 0 on supports
//! ```
//!
//! The tables belong to one scene content (object, material, support, anchors) and one level:
//! [`cache_key`] hashes exactly those, and [`tables_cached`] reads `DIR/<key>.bin` or writes it.
//! Units SI; compliances \[m/N\].
use std::path::{Path, PathBuf};
use std::time::Instant;

use deform_core::anchors::AnchorSet;
use deform_core::mesh::ElasticObject;
use deform_core::precomputed::ResponseTables;
use deform_core::scene::Scene;
use serde::{Deserialize, Serialize};

use crate::element::tri6_shape;
use crate::error::FemError;
use crate::model::{Load, Model};

/// Knobs of the precomputation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PrecomputeOptions {
    /// Finite-element level (the scene's `[model] precompute_level`).
    pub level: usize,
    /// Radius of the unit patch loads \[m\]. Default 5 mm (a 10 mm probe pressed 1-2 mm touches
    /// a disc of 2-4 mm radius; the local part of the patch is removed analytically).
    pub patch_radius: f64,
    /// Most vertices whose self-compliance is solved for. Default 256.
    pub self_samples: usize,
}

impl Default for PrecomputeOptions {
    fn default() -> Self {
        Self {
            level: 1,
            patch_radius: 5.0e-3,
            self_samples: 256,
        }
    }
}

/// What a precomputation cost.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct PrecomputeReport {
    /// Free degrees of freedom of the model.
    pub dofs: usize,
    /// Mesh, assembly and factorisation \[s\].
    pub build_s: f64,
    /// All the solves and their evaluation at the vertices \[s\].
    pub solves_s: f64,
    /// Solves.
    pub solves: usize,
    /// Size of the tables \[bytes\].
    pub table_bytes: usize,
    /// Whether the tables came from the cache.
    pub cached: bool,
}

/// Where each vertex of the model mesh sits on the FE boundary: (face, reference coordinates).
fn locate_vertices(model: &Model, object: &ElasticObject) -> Vec<(usize, [f64; 2])> {
    object
        .positions()
        .iter()
        .map(|p| {
            model
                .mesh()
                .locate_on_boundary([p.x, p.y, p.z])
                .map_or((usize::MAX, [0.0; 2]), |bp| (bp.face, bp.st))
        })
        .collect()
}

fn eval(model: &Model, u: &[[f64; 3]], loc: (usize, [f64; 2])) -> [f64; 3] {
    let (face, st) = loc;
    let Some(f) = model.mesh().faces.get(face) else {
        return [0.0; 3];
    };
    let n = tri6_shape(st);
    let mut out = [0.0; 3];
    for (k, &node) in f.nodes.iter().enumerate() {
        for c in 0..3 {
            out[c] += u[node][c] * n[k];
        }
    }
    out
}

/// Computes the tables of `scene`'s object (as `object`, the model's own mesh) for `anchors`.
/// `progress(done, total)` is called after each solve.
///
/// # Errors
/// [`FemError`] when the model cannot be built or a load has no surface.
pub fn response_tables(
    scene: &Scene,
    object: &ElasticObject,
    anchors: &AnchorSet,
    opts: &PrecomputeOptions,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<(ResponseTables, PrecomputeReport), FemError> {
    let t0 = Instant::now();
    let model = Model::new(scene, opts.level)?;
    let build_s = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let nv = object.vertex_count();
    let na = anchors.len();
    let loc = locate_vertices(&model, object);
    let support = object.support();
    let samples = spread_samples(object, opts.self_samples);
    let total = 3 * na + samples.len();
    let mut done = 0;
    let mut anchor_response = vec![[0.0; 9]; na * nv];
    for (j, a) in anchors.as_slice().iter().enumerate() {
        for k in 0..3 {
            let mut force = [0.0; 3];
            force[k] = 1.0;
            let sol = model.solve(&Load::Force {
                at: [a.position.x, a.position.y, a.position.z],
                force,
                patch_radius: opts.patch_radius,
            })?;
            for v in 0..nv {
                if support[v] {
                    continue;
                }
                let u = eval(&model, &sol.u, loc[v]);
                let g = &mut anchor_response[j * nv + v];
                g[3 * k..3 * k + 3].copy_from_slice(&u);
            }
            done += 1;
            progress(done, total);
        }
    }
    let m = model.material();
    let c_local = 2.0 * (1.0 - m.poisson * m.poisson)
        / (std::f64::consts::PI * opts.patch_radius * m.youngs_pa);
    let mut sampled = Vec::with_capacity(samples.len());
    for &s in &samples {
        let n = object.normals()[s];
        let p = object.positions()[s];
        let sol = model.solve(&Load::Force {
            at: [p.x, p.y, p.z],
            force: [-n.x, -n.y, -n.z],
            patch_radius: opts.patch_radius,
        })?;
        let u = eval(&model, &sol.u, loc[s]);
        let c_patch = -(u[0] * n.x + u[1] * n.y + u[2] * n.z);
        sampled.push((s, (c_patch - c_local).max(0.0)));
        done += 1;
        progress(done, total);
    }
    let normal_compliance = spread_compliance(object, &sampled);
    let tables = ResponseTables {
        vertices: nv,
        anchors: na,
        normal_compliance,
        anchor_response,
    };
    let report = PrecomputeReport {
        dofs: model.stats().dofs,
        build_s,
        solves_s: t1.elapsed().as_secs_f64(),
        solves: total,
        table_bytes: nv * 8 + na * nv * 72,
        cached: false,
    };
    Ok((tables, report))
}

/// At most `count` non-support vertices spread over the surface (farthest-point sampling from
/// the highest vertex, deterministic).
fn spread_samples(object: &ElasticObject, count: usize) -> Vec<usize> {
    let pos = object.positions();
    let support = object.support();
    let free: Vec<usize> = (0..pos.len()).filter(|&v| !support[v]).collect();
    if free.len() <= count {
        return free;
    }
    let first = *free
        .iter()
        .max_by(|&&a, &&b| pos[a].z.total_cmp(&pos[b].z))
        .unwrap_or(&free[0]);
    let mut chosen = vec![first];
    let mut dist: Vec<f64> = free.iter().map(|&v| (pos[v] - pos[first]).norm()).collect();
    while chosen.len() < count {
        let (i, _) = dist
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1))
            .unwrap_or((0, &0.0));
        let v = free[i];
        chosen.push(v);
        for (d, &w) in dist.iter_mut().zip(&free) {
            *d = d.min((pos[w] - pos[v]).norm());
        }
    }
    chosen
}

/// `c(v)` for every vertex from the sampled values: inverse-distance weights of the 4 nearest
/// samples; 0 on support vertices.
fn spread_compliance(object: &ElasticObject, sampled: &[(usize, f64)]) -> Vec<f64> {
    let pos = object.positions();
    let support = object.support();
    (0..pos.len())
        .map(|v| {
            if support[v] || sampled.is_empty() {
                return 0.0;
            }
            let mut near: Vec<(f64, f64)> = sampled
                .iter()
                .map(|&(s, c)| ((pos[s] - pos[v]).norm(), c))
                .collect();
            near.sort_by(|a, b| a.0.total_cmp(&b.0));
            if near[0].0 < 1e-12 {
                return near[0].1;
            }
            let (mut sw, mut sc) = (0.0, 0.0);
            for &(d, c) in near.iter().take(4) {
                let w = 1.0 / (d * d);
                sw += w;
                sc += w * c;
            }
            sc / sw
        })
        .collect()
}

/// The cache key of the tables of `scene` with `anchors` at `opts`: FNV-1a 64 over the object,
/// material, support, anchor vertices and the options (not the tools, device, rates or effects,
/// which do not change the tables).
#[must_use]
pub fn cache_key(scene: &Scene, anchors: &AnchorSet, opts: &PrecomputeOptions) -> u64 {
    #[derive(Serialize)]
    struct Key<'a> {
        version: u32,
        object: &'a deform_core::scene::ObjectSpec,
        material: &'a deform_core::scene::MaterialSpec,
        support: &'a deform_core::scene::SupportSpec,
        anchors: Vec<u32>,
        opts: &'a PrecomputeOptions,
    }
    let key = Key {
        version: 1,
        object: &scene.object,
        material: &scene.material,
        support: &scene.support,
        anchors: anchors.as_slice().iter().map(|a| a.vertex).collect(),
        opts,
    };
    let bytes =
        bincode::serde::encode_to_vec(&key, bincode::config::standard()).unwrap_or_default();
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in &bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// The cache file of `key` in `dir`.
#[must_use]
pub fn cache_path(dir: &Path, key: u64) -> PathBuf {
    dir.join(format!("tables-{key:016x}.bin"))
}

/// [`response_tables`], read from `dir` when a file of the same [`cache_key`] is there, else
/// computed and written there (a write failure only loses the cache).
///
/// # Errors
/// As [`response_tables`].
pub fn tables_cached(
    scene: &Scene,
    object: &ElasticObject,
    anchors: &AnchorSet,
    opts: &PrecomputeOptions,
    dir: &Path,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<(ResponseTables, PrecomputeReport), FemError> {
    let path = cache_path(dir, cache_key(scene, anchors, opts));
    let config = bincode::config::standard().with_limit::<{ 1 << 30 }>();
    if let Ok(bytes) = std::fs::read(&path)
        && let Ok(((tables, mut report), _)) = bincode::serde::decode_from_slice::<
            (ResponseTables, PrecomputeReport),
            _,
        >(&bytes, config)
        && tables.vertices == object.vertex_count()
        && tables.anchors == anchors.len()
    {
        report.cached = true;
        return Ok((tables, report));
    }
    let (tables, report) = response_tables(scene, object, anchors, opts, progress)?;
    if std::fs::create_dir_all(dir).is_ok()
        && let Ok(bytes) = bincode::serde::encode_to_vec((&tables, &report), config)
    {
        let tmp = path.with_extension("tmp");
        if std::fs::write(&tmp, bytes).is_ok() {
            let _ = std::fs::rename(&tmp, &path);
        }
    }
    Ok((tables, report))
}

/// Why a scene's model tier could not be built.
#[derive(Debug, thiserror::Error)]
pub enum SceneModelError {
    /// The object or the model could not be built. Fix: see the message.
    #[error(transparent)]
    Scene(#[from] deform_core::scene::SceneBuildError),
    /// The finite-element precomputation failed. Fix: see the message.
    #[error("precomputing the response tables: {0}")]
    Fem(#[from] FemError),
}

/// The default cache folder of the response tables: `$BEAMSKEL_CACHE_DIR`, else
/// `$XDG_CACHE_HOME/beamskel`, else `$HOME/.cache/beamskel`, else `./.beamskel-cache`.
#[must_use]
pub fn default_cache_dir() -> PathBuf {
    if let Some(d) = std::env::var_os("BEAMSKEL_CACHE_DIR") {
        return PathBuf::from(d);
    }
    if let Some(d) = std::env::var_os("XDG_CACHE_HOME") {
        return PathBuf::from(d).join("beamskel");
    }
    if let Some(d) = std::env::var_os("HOME") {
        return PathBuf::from(d).join(".cache").join("beamskel");
    }
    PathBuf::from(".beamskel-cache")
}

/// The response tables `scene` needs: `None` unless it asks for `[model] kind =
/// "precomputed"`, else precomputed for its object and anchors (or read from `cache_dir`). With
/// them, `Scene::build_model` (or `HeadlessRun::with_tables`) builds the scene's model tier: the
/// one way a scene file becomes its model in every process that runs one.
///
/// # Errors
/// [`SceneModelError`].
pub fn scene_tables(
    scene: &Scene,
    base_dir: &Path,
    cache_dir: &Path,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Option<(ResponseTables, PrecomputeReport)>, SceneModelError> {
    if scene.model.kind != deform_core::scene::ModelKind::Precomputed {
        return Ok(None);
    }
    let object = scene.build_object(base_dir)?;
    let anchors = scene.anchor_set(&object)?;
    let opts = PrecomputeOptions {
        level: scene.model.precompute_level as usize,
        ..PrecomputeOptions::default()
    };
    Ok(Some(tables_cached(
        scene, &object, &anchors, &opts, cache_dir, progress,
    )?))
}
