//! Where and how often replicas save their state, and the atomic write they use.
//!
//! A replica's state is `replica-R.json`, a small JSON head, and beside it one `.npy` file
//! per large array of the state ([`ar_core::npy`]): the stacked batch moments of its
//! statistics (`replica-R.STEP.statsK-m2.npy`, `B x M x M`), buffered samples, lag rings.
//! The head lists every array with its type, shape, length and digest, and a load refuses a
//! missing, edited or truncated array. A save writes the arrays of the new step first, then
//! replaces the head, then removes the arrays of the replica's earlier saves, so a process
//! killed at any point leaves a head whose arrays are all there.

use crate::DriverError;
use ar_core::npy::{Array, ArrayFile};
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
/// `dir/replica-R.json` and the array files it lists, each written atomically; a run given the same folder resumes every
/// replica from its last save and produces exactly the bits an uninterrupted run would. A
/// finished replica is saved too, so resuming after an interrupt elsewhere does not redo
/// it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Checkpoints {
    /// Folder of the per-replica state files (created if missing).
    pub dir: PathBuf,
    /// How often to save.
    pub every: SaveEvery,
    /// An identifier of the run (e.g. a hash of its config), recorded in every state file
    /// and checked when it is loaded: a state saved under another identifier is refused
    /// even where the plans agree. Empty by default.
    pub run: String,
}

impl Checkpoints {
    /// Save into `dir` every 60 s of wall time (a save of the article's systems takes
    /// milliseconds, so this costs far below 1 % of the run).
    pub fn new(dir: impl Into<PathBuf>) -> Self {
        Self {
            dir: dir.into(),
            every: SaveEvery::WallTime(Duration::from_secs(60)),
            run: String::new(),
        }
    }

    /// Record `run` in every state file and refuse to load those of another run.
    pub fn with_run(self, run: impl Into<String>) -> Self {
        Self {
            run: run.into(),
            ..self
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

    /// The file of array `name` of the state of `replica` saved after `step` steps:
    /// `replica-R.STEP.NAME.npy`.
    pub fn array_path(&self, replica: u64, step: u64, name: &str) -> PathBuf {
        self.dir
            .join(format!("replica-{replica}.{step}.{name}.npy"))
    }

    /// Remove the array files of `replica` that `keep` does not list (those of its earlier
    /// saves, or of a save killed before its head was written).
    ///
    /// # Errors
    /// [`DriverError::Io`] for a folder that cannot be listed or a file that cannot be
    /// removed.
    pub(crate) fn remove_stale_arrays(
        &self,
        replica: u64,
        keep: &[ArrayFile],
    ) -> Result<(), DriverError> {
        let io = |action, path: &Path| {
            let path = path.to_path_buf();
            move |source| DriverError::Io {
                action,
                path,
                source,
            }
        };
        let prefix = format!("replica-{replica}.");
        for e in std::fs::read_dir(&self.dir).map_err(io("reading", &self.dir))? {
            let p = e.map_err(io("reading", &self.dir))?.path();
            let Some(n) = p.file_name().and_then(|n| n.to_str()) else {
                continue;
            };
            if n.starts_with(&prefix) && n.ends_with(".npy") && !keep.iter().any(|f| f.file == n) {
                std::fs::remove_file(&p).map_err(io("removing", &p))?;
            }
        }
        Ok(())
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

/// Read and check the array files `listed` by a replica state in `dir`: each must exist and
/// match its length, digest, type and shape ([`ArrayFile::check`]). Returns the arrays by
/// their names in the state.
///
/// # Errors
/// [`DriverError::StateArray`] naming the first file that is missing or does not match.
pub fn read_state_arrays(
    dir: &Path,
    listed: &[ArrayFile],
) -> Result<Vec<(String, Array)>, DriverError> {
    let mut out = Vec::with_capacity(listed.len());
    for f in listed {
        let path = dir.join(&f.file);
        let bad = |reason: String| DriverError::StateArray {
            path: path.clone(),
            reason,
        };
        if f.file.contains(['/', '\\']) || f.file.starts_with('.') {
            return Err(bad("not a file name".into()));
        }
        let bytes = std::fs::read(&path).map_err(|e| bad(format!("cannot be read ({e})")))?;
        let a = f.check(&bytes).map_err(|e| bad(e.to_string()))?;
        out.push((f.name.clone(), a));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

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
