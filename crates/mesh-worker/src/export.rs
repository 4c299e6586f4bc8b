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

/// Longest scene-name part of an exported file name (characters).
pub const MAX_NAME_CHARS: usize = 64;

/// The scene name as a file-name part: only `[A-Za-z0-9._-]` (every other character becomes
/// `_`), no leading `.` (so never `..` or a hidden file), at most [`MAX_NAME_CHARS`]
/// characters, `scene` if nothing is left. The name comes from the `scene` topic, i.e. from
/// whoever publishes there, so it is never trusted as a path.
///
/// # Example
///
/// ```
/// use mesh_worker::export::file_stem;
/// assert_eq!(file_stem("ring"), "ring");
/// assert_eq!(file_stem("/etc/passwd"), "_etc_passwd");
/// assert_eq!(file_stem("../../x"), "_.._x");
/// assert_eq!(file_stem(".."), "scene");
/// ```
pub fn file_stem(scene: &str) -> String {
    let cleaned: String = scene
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-') {
                c
            } else {
                '_'
            }
        })
        .take(MAX_NAME_CHARS)
        .collect();
    let trimmed = cleaned.trim_start_matches('.');
    if trimmed.is_empty() {
        "scene".to_owned()
    } else {
        trimmed.to_owned()
    }
}

/// The path of frame `frame` of scene `scene` in `dir`: always a file directly inside `dir`
/// (the name goes through [`file_stem`]).
///
/// # Example
///
/// ```
/// use mesh_worker::export::{frame_path, ExportFormat};
/// let p = frame_path("/tmp/out".as_ref(), "ring", 42, ExportFormat::Ply);
/// assert_eq!(p.to_str(), Some("/tmp/out/ring-000042.ply"));
/// let p = frame_path("/tmp/out".as_ref(), "/etc/cron.d/x", 1, ExportFormat::Obj);
/// assert_eq!(p.to_str(), Some("/tmp/out/_etc_cron.d_x-000001.obj"));
/// ```
pub fn frame_path(dir: &Path, scene: &str, frame: u64, format: ExportFormat) -> PathBuf {
    dir.join(format!(
        "{}-{frame:06}.{}",
        file_stem(scene),
        format.extension()
    ))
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

    /// Whatever the snapshot's name, the exported file is a plain file directly inside the
    /// export directory, named from `[A-Za-z0-9._-]` only.
    #[test]
    fn a_hostile_scene_name_never_leaves_the_export_dir() {
        let dir = Path::new("/srv/export");
        let names = [
            "/etc/passwd",
            "../../../../tmp/evil",
            "..",
            ".",
            "",
            "a/../../b",
            "C:\\windows",
            "name\0with nul",
            "ünïcödé/..",
            &"x".repeat(10_000),
        ];
        for name in names {
            let p = frame_path(dir, name, 7, ExportFormat::Obj);
            assert_eq!(p.parent(), Some(dir), "{name:?} -> {}", p.display());
            let file = p.file_name().unwrap().to_str().unwrap();
            assert!(!file.starts_with('.'), "{file}");
            assert!(
                file.chars()
                    .all(|c| c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-')),
                "{file}"
            );
            assert!(
                file.len() <= MAX_NAME_CHARS + ".000007.obj".len() + 1,
                "{file}"
            );
            assert!(
                p.components()
                    .all(|c| !matches!(c, std::path::Component::ParentDir)),
                "{}",
                p.display()
            );
        }
    }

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
