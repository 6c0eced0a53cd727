//! Where and how often replicas save their state, and the atomic write they use.

use crate::DriverError;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// How often a replica saves its state (besides on an interrupt and when it finishes).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SaveEvery {
    /// Every this many steps (burn-in included), at the same steps in every run.
    Steps(u64),
    /// When at least this much wall time passed since the replica's last save (checked
    /// every 10 to 100 ms of stepping).
    WallTime(Duration),
}

/// Checkpointing: each replica keeps its whole state (simulation, streams, built-in
/// statistics, user observer, step count and the plan it runs) in
/// `dir/replica-R.json`, written atomically; a run given the same folder resumes every
/// replica from its last save and produces exactly the bits an uninterrupted run would. A
/// finished replica is saved too, so resuming after an interrupt elsewhere does not redo
/// it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Checkpoints {
    /// Folder of the per-replica state files (created if missing).
    pub dir: PathBuf,
    /// How often to save.
    pub every: SaveEvery,
}

impl Checkpoints {
    /// Save into `dir` every 60 s of wall time (a save of the article's systems takes
    /// milliseconds, so this costs far below 1 % of the run).
    pub fn new(dir: impl Into<PathBuf>) -> Self {
        Self {
            dir: dir.into(),
            every: SaveEvery::WallTime(Duration::from_secs(60)),
        }
    }

    /// Save every `n` steps instead.
    pub fn every_steps(self, n: u64) -> Self {
        Self {
            every: SaveEvery::Steps(n),
            ..self
        }
    }

    /// Save after `d` of wall time instead.
    pub fn every_wall_time(self, d: Duration) -> Self {
        Self {
            every: SaveEvery::WallTime(d),
            ..self
        }
    }

    /// The state file of replica `replica`.
    pub fn path(&self, replica: u64) -> PathBuf {
        self.dir.join(format!("replica-{replica}.json"))
    }

    /// # Errors
    /// A zero interval.
    pub(crate) fn validate(&self) -> Result<(), DriverError> {
        match self.every {
            SaveEvery::Steps(0) => Err(DriverError::CheckpointInterval { unit: "steps" }),
            SaveEvery::WallTime(d) if d.is_zero() => {
                Err(DriverError::CheckpointInterval { unit: "seconds" })
            }
            _ => Ok(()),
        }
    }
}

/// Write `bytes` to `path` through a temporary file in the same folder (`.NAME.tmp-PID`)
/// and a rename, so that a reader (or a run killed mid-write) never sees a truncated file.
///
/// # Errors
/// [`DriverError::Io`] naming the file that could not be written or renamed.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), DriverError> {
    let dir = path.parent().unwrap_or(Path::new("."));
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("out");
    let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    std::fs::write(&tmp, bytes).map_err(|source| DriverError::Io {
        action: "writing",
        path: tmp.clone(),
        source,
    })?;
    std::fs::rename(&tmp, path).map_err(|source| DriverError::Io {
        action: "renaming into",
        path: path.to_path_buf(),
        source,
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
    }

    #[test]
    fn zero_intervals_are_refused() {
        assert!(Checkpoints::new("d").validate().is_ok());
        let e = Checkpoints::new("d").every_steps(0).validate().unwrap_err();
        assert!(e.to_string().contains("every 0 steps"));
        assert!(Checkpoints::new("d")
            .every_wall_time(Duration::ZERO)
            .validate()
            .is_err());
    }
}
