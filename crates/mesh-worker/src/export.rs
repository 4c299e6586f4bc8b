//! Writing deformed meshes to files: Wavefront OBJ or ASCII PLY, one file per exported frame,
//! named `<scene>-<frame:06>.<ext>` (vertex positions in metres, triangles counter-clockwise seen
//! from outside, 1-based indices in OBJ).
use std::fmt::Write as _;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The file format of exported frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ExportFormat {
    /// Wavefront OBJ (`v x y z`, `f i j k`, 1-based).
    #[default]
    Obj,
    /// ASCII PLY 1.0 (`element vertex`, `element face`).
    Ply,
}

impl ExportFormat {
    /// The file extension.
    pub fn extension(self) -> &'static str {
        match self {
            ExportFormat::Obj => "obj",
            ExportFormat::Ply => "ply",
        }
    }
}

/// Why a frame could not be exported.
#[derive(Debug, thiserror::Error)]
pub enum MeshExportError {
    /// The file could not be written. Fix: check that the directory exists and is writable.
    #[error("could not write {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
}

/// The path of frame `frame` of scene `scene` in `dir`.
///
/// # Example
///
/// ```
/// use mesh_worker::export::{frame_path, ExportFormat};
/// let p = frame_path("/tmp/out".as_ref(), "ring", 42, ExportFormat::Ply);
/// assert_eq!(p.to_str(), Some("/tmp/out/ring-000042.ply"));
/// ```
pub fn frame_path(dir: &Path, scene: &str, frame: u64, format: ExportFormat) -> PathBuf {
    dir.join(format!("{scene}-{frame:06}.{}", format.extension()))
}

/// Renders a mesh (`positions` flattened `[x0, y0, z0, ...]` \[m\]) in `format`.
///
/// # Example
///
/// ```
/// use mesh_worker::export::{render, ExportFormat};
/// let text = render(&[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0], &[[0, 1, 2]], ExportFormat::Obj);
/// assert_eq!(text.lines().last(), Some("f 1 2 3"));
/// ```
pub fn render(positions: &[f32], triangles: &[[u32; 3]], format: ExportFormat) -> String {
    let n = positions.len() / 3;
    let mut s = String::with_capacity(40 * n + 24 * triangles.len() + 128);
    match format {
        ExportFormat::Obj => {
            let _ = writeln!(s, "# deformed mesh from mesh-worker ({n} vertices)");
            for v in positions.chunks_exact(3) {
                let _ = writeln!(s, "v {} {} {}", v[0], v[1], v[2]);
            }
            for t in triangles {
                let _ = writeln!(s, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1);
            }
        }
        ExportFormat::Ply => {
            let _ = write!(
                s,
                "ply\nformat ascii 1.0\ncomment deformed mesh from mesh-worker\n\
                 element vertex {n}\nproperty float x\nproperty float y\nproperty float z\n\
                 element face {}\nproperty list uchar int vertex_indices\nend_header\n",
                triangles.len()
            );
            for v in positions.chunks_exact(3) {
                let _ = writeln!(s, "{} {} {}", v[0], v[1], v[2]);
            }
            for t in triangles {
                let _ = writeln!(s, "3 {} {} {}", t[0], t[1], t[2]);
            }
        }
    }
    s
}

/// Writes one frame to `path`.
///
/// # Errors
///
/// [`MeshExportError::Io`].
pub fn write(
    path: &Path,
    positions: &[f32],
    triangles: &[[u32; 3]],
    format: ExportFormat,
) -> Result<(), MeshExportError> {
    let text = render(positions, triangles, format);
    std::fs::File::create(path)
        .and_then(|mut f| f.write_all(text.as_bytes()))
        .map_err(|source| MeshExportError::Io {
            path: path.to_owned(),
            source,
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    const TRI: [f32; 9] = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.5];

    #[test]
    fn ply_header_counts_match_the_body() {
        let text = render(&TRI, &[[0, 1, 2], [2, 1, 0]], ExportFormat::Ply);
        let (head, body) = text.split_once("end_header\n").unwrap();
        assert!(head.starts_with("ply\nformat ascii 1.0\n"));
        assert!(head.contains("element vertex 3\n"));
        assert!(head.contains("element face 2\n"));
        let lines: Vec<&str> = body.lines().collect();
        assert_eq!(lines.len(), 5);
        assert_eq!(lines[2], "0 1 0.5");
        assert_eq!(lines[3], "3 0 1 2"); // PLY indices are 0-based
    }

    #[test]
    fn obj_indices_are_one_based_and_write_reports_the_path() {
        let text = render(&TRI, &[[0, 1, 2]], ExportFormat::Obj);
        assert_eq!(text.lines().filter(|l| l.starts_with("v ")).count(), 3);
        assert!(text.contains("\nv 0 1 0.5\n"));
        let err = write(
            Path::new("/nonexistent-dir/x.obj"),
            &TRI,
            &[[0, 1, 2]],
            ExportFormat::Obj,
        )
        .unwrap_err();
        assert!(err.to_string().contains("/nonexistent-dir/x.obj"));
    }
}
