//! Reading input files with limits: regular files only (a FIFO would block the reader
//! forever, a device such as `/dev/zero` would never end) and at most a given number of bytes
//! (a clear error instead of filling the memory). Used by the scene loader
//! (`scene::Scene::load`, [`MAX_SCENE_FILE_BYTES`]) and the mesh loaders (`mesh::io`,
//! [`MAX_MESH_FILE_BYTES`]).
use std::io::Read;
use std::path::Path;

/// Largest scene file \[bytes\]: a scene is a page of TOML.
pub const MAX_SCENE_FILE_BYTES: u64 = 1024 * 1024;
/// Largest mesh file \[bytes\]: an OBJ of about two million vertices.
pub const MAX_MESH_FILE_BYTES: u64 = 256 * 1024 * 1024;

/// Why a file could not be read by [`read_limited`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ReadLimitedError {
    /// The operating system refused (missing file, permissions). Fix: check the path.
    #[error("{0}")]
    Io(String),
    /// Not a regular file (a directory, FIFO, socket or device). Fix: give a regular file.
    #[error("not a regular file (a {kind}); give a regular file")]
    NotRegular {
        /// What it is.
        kind: &'static str,
    },
    /// Longer than the limit. Fix: give a smaller file (or one of the kind expected here).
    #[error("larger than {max} bytes; give a smaller file")]
    TooLarge {
        /// The limit \[bytes\].
        max: u64,
    },
}

fn kind(t: std::fs::FileType) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    if t.is_dir() {
        "directory"
    } else if t.is_fifo() {
        "FIFO"
    } else if t.is_socket() {
        "socket"
    } else if t.is_char_device() {
        "character device"
    } else if t.is_block_device() {
        "block device"
    } else {
        "special file"
    }
}

/// The bytes of the regular file `path` (symbolic links followed), at most `max_bytes`.
///
/// # Errors
///
/// [`ReadLimitedError`].
///
/// # Example
///
/// ```
/// use deform_core::io::{read_limited, ReadLimitedError};
/// assert!(matches!(
///     read_limited("/dev/zero".as_ref(), 1024),
///     Err(ReadLimitedError::NotRegular { .. })
/// ));
/// ```
pub fn read_limited(path: &Path, max_bytes: u64) -> Result<Vec<u8>, ReadLimitedError> {
    let io = |e: std::io::Error| ReadLimitedError::Io(e.to_string());
    // stat before open: opening a FIFO blocks until a writer appears
    let meta = std::fs::metadata(path).map_err(io)?;
    if !meta.is_file() {
        return Err(ReadLimitedError::NotRegular {
            kind: kind(meta.file_type()),
        });
    }
    if meta.len() > max_bytes {
        return Err(ReadLimitedError::TooLarge { max: max_bytes });
    }
    let file = std::fs::File::open(path).map_err(io)?;
    // the file may have been replaced or grown since: check what was opened, read one byte
    // past the limit to tell "exactly the limit" from "more"
    let meta = file.metadata().map_err(io)?;
    if !meta.is_file() {
        return Err(ReadLimitedError::NotRegular {
            kind: kind(meta.file_type()),
        });
    }
    let mut bytes = Vec::with_capacity(usize::try_from(meta.len().min(max_bytes)).unwrap_or(0));
    let _ = file
        .take(max_bytes.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() as u64 > max_bytes {
        return Err(ReadLimitedError::TooLarge { max: max_bytes });
    }
    Ok(bytes)
}

/// [`read_limited`] as UTF-8 text.
///
/// # Errors
///
/// [`ReadLimitedError`]; invalid UTF-8 is [`ReadLimitedError::Io`].
pub fn read_limited_string(path: &Path, max_bytes: u64) -> Result<String, ReadLimitedError> {
    String::from_utf8(read_limited(path, max_bytes)?)
        .map_err(|_| ReadLimitedError::Io("the file is not UTF-8 text".to_owned()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp(name: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("deform-core-io-{}-{name}", std::process::id()));
        let _ = std::fs::remove_file(&d);
        d
    }

    #[test]
    fn regular_files_within_the_limit_are_read_others_refused() {
        let f = temp("ok");
        std::fs::write(&f, b"0123456789").unwrap();
        assert_eq!(read_limited(&f, 10).unwrap(), b"0123456789");
        assert_eq!(
            read_limited(&f, 9),
            Err(ReadLimitedError::TooLarge { max: 9 })
        );
        assert_eq!(read_limited_string(&f, 100).unwrap(), "0123456789");
        let _ = std::fs::remove_file(&f);
        assert!(matches!(read_limited(&f, 10), Err(ReadLimitedError::Io(_))));
        assert_eq!(
            read_limited("/dev/zero".as_ref(), 1 << 20),
            Err(ReadLimitedError::NotRegular {
                kind: "character device"
            })
        );
        assert_eq!(
            read_limited(&std::env::temp_dir(), 1 << 20),
            Err(ReadLimitedError::NotRegular { kind: "directory" })
        );
    }

    /// A FIFO is refused at once (opening it would block until a writer came).
    #[test]
    fn a_fifo_is_refused_without_blocking() {
        let f = temp("fifo");
        let made = std::process::Command::new("mkfifo")
            .arg(&f)
            .status()
            .is_ok_and(|s| s.success());
        assert!(made, "mkfifo");
        assert_eq!(
            read_limited(&f, 1024),
            Err(ReadLimitedError::NotRegular { kind: "FIFO" })
        );
        // a symbolic link to /dev/zero is followed and refused
        let l = temp("link");
        std::os::unix::fs::symlink("/dev/zero", &l).unwrap();
        assert!(matches!(
            read_limited(&l, 1024),
            Err(ReadLimitedError::NotRegular { .. })
        ));
        let _ = std::fs::remove_file(&f);
        let _ = std::fs::remove_file(&l);
    }
}
