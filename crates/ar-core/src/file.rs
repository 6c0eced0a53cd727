//! Whole-file writes: a reader, or a run killed mid-write, sees the old file or the new
//! one, never a truncated one. The run folders, checkpoints and plots all write through
//! [`write_atomic`].

use std::path::{Path, PathBuf};

/// A file that could not be written or renamed into place.
#[derive(Debug, thiserror::Error)]
#[error("{action} {}: {source}", path.display())]
pub struct FileError {
    /// What was done: `writing` (the temporary file) or `renaming into` (the target).
    pub action: &'static str,
    /// The path.
    pub path: PathBuf,
    /// The error.
    #[source]
    pub source: std::io::Error,
}

/// Write `bytes` to `path` through a temporary file in the same folder (`.NAME.tmp-PID`)
/// and a rename, so that a reader (or a run killed mid-write) never sees a truncated file.
/// A failed write or rename removes the temporary file.
///
/// # Errors
/// [`FileError`] naming the file that could not be written or renamed.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), FileError> {
    let dir = path.parent().unwrap_or(Path::new("."));
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("out");
    let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    if let Err(source) = std::fs::write(&tmp, bytes) {
        let _ = std::fs::remove_file(&tmp);
        return Err(FileError {
            action: "writing",
            path: tmp,
            source,
        });
    }
    std::fs::rename(&tmp, path).map_err(|source| {
        let _ = std::fs::remove_file(&tmp);
        FileError {
            action: "renaming into",
            path: path.to_path_buf(),
            source,
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atomic_write_replaces_and_leaves_no_temporary() {
        let tmp = tempfile::tempdir().unwrap();
        let p = tmp.path().join("x.json");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        assert_eq!(std::fs::read_dir(tmp.path()).unwrap().count(), 1);
        let e = write_atomic(&tmp.path().join("no/such/x"), b"").unwrap_err();
        assert!(e.to_string().starts_with("writing "), "{e}");
        // A rename onto a folder fails: the temporary file is removed.
        std::fs::create_dir(tmp.path().join("d")).unwrap();
        assert!(write_atomic(&tmp.path().join("d"), b"x").is_err());
        assert_eq!(std::fs::read_dir(tmp.path()).unwrap().count(), 2);
    }
}
