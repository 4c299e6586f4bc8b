//! Loading (and, for round trips and exports, writing) triangle meshes: OBJ through `tobj`,
//! STL (ASCII or binary) through `stl_io`. No hand-written parser.
//!
//! Model: a file holds one closed surface. OBJ polygons are triangulated by tobj (fan);
//! all OBJ objects/groups are concatenated and positions shared between them are merged when
//! bit-identical (tobj re-indexes each object separately). STL triangles are indexed by
//! stl_io, which merges bit-identical vertices; STL stores `f32`, so a round trip rounds
//! coordinates to about 6e-8 relative. The result is validated by [`TriMesh::new`].
//!
//! ```text
//! units: whatever the file holds is read as metres (scale on the caller's side)
//! errors: every MeshLoadError names the file (the path, or the name given with the bytes)
//! ```
//! \[our choice\]

use std::collections::HashMap;
use std::fmt::Write as _;
use std::io::Cursor;
use std::path::Path;

use super::{MeshBuildError, TriMesh};
use crate::io::{MAX_MESH_FILE_BYTES, read_limited};
use crate::math::Point3;

/// Why a mesh file could not be loaded.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MeshLoadError {
    /// The file could not be read from disk. Fix: check the path and permissions.
    #[error("{file}: cannot read the file: {message}")]
    Read {
        /// The path as given.
        file: String,
        /// The operating system's reason.
        message: String,
    },
    /// The parser rejected the contents. Fix: the file is malformed or not of this format.
    #[error("{file}: not a valid {format} file: {message}")]
    Parse {
        /// The path, or the name given with the bytes.
        file: String,
        /// `"OBJ"` or `"STL"`.
        format: &'static str,
        /// The parser's reason.
        message: String,
    },
    /// The file parsed but holds no triangles. Fix: export the surface, not just points/lines.
    #[error("{file}: contains no triangles")]
    NoTriangles {
        /// The path, or the name given with the bytes.
        file: String,
    },
    /// The triangles do not form a valid closed mesh. Fix: see the inner error.
    #[error("{file}: {source}")]
    Invalid {
        /// The path, or the name given with the bytes.
        file: String,
        /// What the validation found.
        source: MeshBuildError,
    },
}

fn validate(file: &str, pos: Vec<Point3>, tris: Vec<[u32; 3]>) -> Result<TriMesh, MeshLoadError> {
    if tris.is_empty() {
        return Err(MeshLoadError::NoTriangles {
            file: file.to_owned(),
        });
    }
    TriMesh::new(pos, tris).map_err(|source| MeshLoadError::Invalid {
        file: file.to_owned(),
        source,
    })
}

fn read(path: &Path) -> Result<Vec<u8>, MeshLoadError> {
    read_limited(path, MAX_MESH_FILE_BYTES).map_err(|e| MeshLoadError::Read {
        file: path.display().to_string(),
        message: e.to_string(),
    })
}

/// Loads an OBJ file from disk (see [`load_obj_bytes`]).
///
/// # Errors
/// [`MeshLoadError::Read`] if the file cannot be read, otherwise as [`load_obj_bytes`].
pub fn load_obj(path: impl AsRef<Path>) -> Result<TriMesh, MeshLoadError> {
    let path = path.as_ref();
    load_obj_bytes(&read(path)?, &path.display().to_string())
}

/// Parses OBJ text; `name` labels errors. Materials are ignored.
///
/// # Errors
/// [`MeshLoadError::Parse`], [`MeshLoadError::NoTriangles`], [`MeshLoadError::Invalid`].
///
/// # Example
/// ```
/// use deform_core::mesh::io::{load_obj_bytes, MeshLoadError};
/// let tet = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
/// assert_eq!(load_obj_bytes(tet, "tet.obj").unwrap().triangle_count(), 4);
/// let bad = load_obj_bytes(b"v 0 0 x\n", "bad.obj").unwrap_err();
/// assert!(bad.to_string().starts_with("bad.obj"));
/// ```
pub fn load_obj_bytes(bytes: &[u8], name: &str) -> Result<TriMesh, MeshLoadError> {
    let options = tobj::LoadOptions {
        triangulate: true,
        ignore_points: true,
        ignore_lines: true,
        ..Default::default()
    };
    let mut reader = Cursor::new(bytes);
    let (models, _materials) = tobj::load_obj_buf(&mut reader, &options, |_| {
        Err(tobj::LoadError::OpenFileFailed)
    })
    .map_err(|e| MeshLoadError::Parse {
        file: name.to_owned(),
        format: "OBJ",
        message: e.to_string(),
    })?;
    let mut pos: Vec<Point3> = Vec::new();
    let mut tris: Vec<[u32; 3]> = Vec::new();
    let mut seen: HashMap<[u64; 3], u32> = HashMap::new();
    for model in &models {
        let m = &model.mesh;
        let mut local = Vec::with_capacity(m.positions.len() / 3);
        for c in m.positions.chunks_exact(3) {
            let p = Point3::new(c[0] as f64, c[1] as f64, c[2] as f64);
            let key = [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()];
            let next = pos.len() as u32;
            let id = *seen.entry(key).or_insert(next);
            if id == next {
                pos.push(p);
            }
            local.push(id);
        }
        for t in m.indices.chunks_exact(3) {
            let g = |i: u32| local.get(i as usize).copied();
            match (g(t[0]), g(t[1]), g(t[2])) {
                (Some(a), Some(b), Some(c)) => tris.push([a, b, c]),
                _ => {
                    return Err(MeshLoadError::Parse {
                        file: name.to_owned(),
                        format: "OBJ",
                        message: "face vertex index out of bounds".to_owned(),
                    });
                }
            }
        }
    }
    validate(name, pos, tris)
}

/// Loads an STL file (ASCII or binary) from disk (see [`load_stl_bytes`]).
///
/// # Errors
/// [`MeshLoadError::Read`] if the file cannot be read, otherwise as [`load_stl_bytes`].
pub fn load_stl(path: impl AsRef<Path>) -> Result<TriMesh, MeshLoadError> {
    let path = path.as_ref();
    load_stl_bytes(&read(path)?, &path.display().to_string())
}

/// Parses STL (ASCII or binary); `name` labels errors.
///
/// # Errors
/// [`MeshLoadError::Parse`], [`MeshLoadError::NoTriangles`], [`MeshLoadError::Invalid`].
pub fn load_stl_bytes(bytes: &[u8], name: &str) -> Result<TriMesh, MeshLoadError> {
    let mut reader = Cursor::new(bytes);
    let indexed = stl_io::read_stl(&mut reader).map_err(|e| MeshLoadError::Parse {
        file: name.to_owned(),
        format: "STL",
        message: e.to_string(),
    })?;
    let pos = indexed
        .vertices
        .iter()
        .map(|v| Point3::new(v[0] as f64, v[1] as f64, v[2] as f64))
        .collect();
    let tris = indexed
        .faces
        .iter()
        .map(|f| f.vertices.map(|i| i as u32))
        .collect();
    validate(name, pos, tris)
}

/// Writes `mesh` as OBJ text (`v` and `f` lines, full `f64` precision, 1-based indices).
pub fn to_obj_string(mesh: &TriMesh) -> String {
    let mut s = String::with_capacity(mesh.vertex_count() * 64 + mesh.triangle_count() * 24);
    for p in mesh.positions() {
        let _ = writeln!(s, "v {:e} {:e} {:e}", p.x, p.y, p.z);
    }
    for t in mesh.triangles() {
        let _ = writeln!(s, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    s
}

/// Writes `mesh` as binary STL (coordinates rounded to `f32`, face normals included).
pub fn to_stl_bytes(mesh: &TriMesh) -> Vec<u8> {
    let p = mesh.positions();
    let v = |i: u32| {
        let q = p[i as usize];
        stl_io::Vector::new([q.x as f32, q.y as f32, q.z as f32])
    };
    let tris: Vec<stl_io::Triangle> = mesh
        .triangles()
        .iter()
        .map(|t| {
            let n = super::trimesh::triangle_cross(p, t).normalize();
            stl_io::Triangle {
                normal: stl_io::Vector::new([n.x as f32, n.y as f32, n.z as f32]),
                vertices: [v(t[0]), v(t[1]), v(t[2])],
            }
        })
        .collect();
    let mut out = Vec::with_capacity(84 + 50 * tris.len());
    // Writing into a Vec cannot fail.
    let _ = stl_io::write_stl(&mut out, tris.iter());
    out
}
