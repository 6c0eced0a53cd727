//! The run folder of `arsim run` and `arsim merge --out`: who owns it, what it may hold
//! when a run starts, how the results arrive, and how checkpoints and shards prove what they
//! are.
//!
//! - **Ownership.** [`RunDir::claim`] takes the lock file [`LOCK`], created exclusively (a
//!   hard link of a file holding the owner's pid, so the lock never exists without its pid).
//!   A lock whose pid is no longer running is taken over; one whose owner lives refuses the
//!   claim. The lock is removed when the [`RunDir`] is dropped (returns, errors, panics) and
//!   by [`RunDir::release`] before a signal exit; a killed owner leaves a stale lock that the
//!   next claim takes over.
//! - **A clean start.** Under the lock, the temporary files of earlier processes (staging
//!   folders `.staging-PID`, `.NAME.tmp-PID` files here and in `checkpoint/`) are removed.
//!   A fresh run refuses a folder holding files arsim writes (results, plots, `shard.json`
//!   and its `shard-NAME.npy` arrays, `checkpoint/`) unless forced, and forcing removes
//!   exactly those, never other files.
//! - **All at once.** [`RunDir::publish`] writes the whole result set into the staging
//!   folder, then renames the files into the run folder, `summary.json` last (a folder with
//!   a `summary.json` holds a complete set); a failure removes the staging folder and any
//!   file already moved in.
//! - **Identity.** A checkpoint's run identifier ([`crate::checkpoint::run_id`]) is an
//!   FNV-1a 64-bit hash ([`fnv1a`]) of the canonical JSON of (format, config, seed,
//!   replicas, steps); it is stored in `meta.json` and in every replica state, so an edited
//!   `meta.json` or a state of another run is refused before anything runs. A shard
//!   ([`crate::shard`]) carries a digest of its own contents and is checked against the
//!   replica count its statistics hold; it lists its array files with their digests. The
//!   hashes detect edits and mix-ups, not forgery.
//!
//! For tests, `ARSIM_FAIL_WRITE_AFTER=N` makes [`RunDir::publish`] fail with an I/O error
//! after writing `N` result files into the staging folder. It is compiled into every build
//! because the command-line tests run the release binary; it can only make a run fail.

use crate::checkpoint::CHECKPOINT;
use crate::config::ConfigError;
use crate::output::Files;
use anyhow::Context;
use std::path::{Path, PathBuf};

/// The lock file inside a run folder; it holds the owner's pid.
pub const LOCK: &str = ".arsim.lock";

/// Prefix of the staging folder (`.staging-PID`) results are written into before they are
/// moved in.
pub const STAGING: &str = ".staging-";

pub use ar_core::npy::fnv1a;

/// How a folder is claimed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Claim {
    /// A new run (or merge): the folder must hold no run, unless `force`.
    Fresh {
        /// Remove an earlier run's files first.
        force: bool,
    },
    /// Continue the run whose checkpoint the folder holds.
    Resume,
}

/// A run folder owned by this process (the lock is released on drop).
#[derive(Debug)]
pub struct RunDir {
    dir: PathBuf,
    pid: u32,
    held: bool,
}

impl RunDir {
    /// Create (for [`Claim::Fresh`]) and lock `dir`, remove the temporary files of earlier
    /// processes, and check (or, forced, clear) what it holds.
    ///
    /// # Errors
    /// [`ConfigError`] (one line) when another live process owns the folder, when a fresh
    /// run finds an earlier run's files without `force`, or when a resumed folder does not
    /// exist; I/O errors otherwise.
    pub fn claim(dir: &Path, claim: Claim) -> anyhow::Result<Self> {
        if claim == Claim::Resume && !dir.is_dir() {
            return Err(ConfigError(format!(
                "--resume {}: no such folder, no checkpoint to resume",
                dir.display()
            ))
            .into());
        }
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        let me = Self {
            dir: dir.to_path_buf(),
            pid: std::process::id(),
            held: false,
        };
        let me = me.lock()?;
        me.sweep()?;
        if let Claim::Fresh { force } = claim {
            let old = run_files(dir)?;
            if !old.is_empty() && !force {
                let names: Vec<_> = old.iter().take(3).map(|p| file_name(p)).collect();
                return Err(ConfigError(format!(
                    "--out {} already holds a run ({}{}): continue it with `arsim run --resume {}`, or pass --force to remove its files first",
                    dir.display(),
                    names.join(", "),
                    if old.len() > 3 { ", ..." } else { "" },
                    dir.display()
                ))
                .into());
            }
            if !old.is_empty() {
                for p in &old {
                    remove(p)?;
                }
                eprintln!(
                    "arsim: --force: removed {} files of an earlier run from {} (other files kept)",
                    old.len(),
                    dir.display()
                );
            }
        }
        Ok(me)
    }

    /// The folder.
    pub fn path(&self) -> &Path {
        &self.dir
    }

    fn lock_path(&self) -> PathBuf {
        self.dir.join(LOCK)
    }

    /// Take the lock: link a file holding our pid to [`LOCK`] (the link fails if the lock
    /// exists); a lock of a dead process is moved aside (a rename, so one taker wins) and
    /// the link retried.
    fn lock(mut self) -> anyhow::Result<Self> {
        let lock = self.lock_path();
        let mine = self.dir.join(format!("{LOCK}.{}", self.pid));
        std::fs::write(&mine, format!("{}\n", self.pid))
            .with_context(|| format!("writing {}", mine.display()))?;
        let result = (|| {
            for _ in 0..4 {
                match std::fs::hard_link(&mine, &lock) {
                    Ok(()) => return Ok(()),
                    Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
                    Err(e) => {
                        return Err(
                            anyhow::Error::new(e).context(format!("creating {}", lock.display()))
                        )
                    }
                }
                let owner = read_pid(&lock);
                match owner {
                    Some(pid) if pid != self.pid && !alive(pid) => {
                        let aside = self.dir.join(format!("{LOCK}.stale-{}", self.pid));
                        if std::fs::rename(&lock, &aside).is_ok() {
                            // Another claimant may have replaced the stale lock between
                            // the read and the rename: give a live one back.
                            match read_pid(&aside) {
                                Some(p) if p != pid && alive(p) => {
                                    let _ = std::fs::hard_link(&aside, &lock);
                                    let _ = std::fs::remove_file(&aside);
                                    return Err(busy(&self.dir, p));
                                }
                                _ => {
                                    let _ = std::fs::remove_file(&aside);
                                }
                            }
                        }
                    }
                    Some(pid) => return Err(busy(&self.dir, pid)),
                    // Just removed by its owner: try again.
                    None if !lock.exists() => {}
                    None => {
                        return Err(ConfigError(format!(
                            "{} is locked by {} without a readable pid; remove it if no arsim runs there",
                            self.dir.display(),
                            lock.display()
                        ))
                        .into())
                    }
                }
            }
            Err(busy(&self.dir, read_pid(&lock).unwrap_or(0)))
        })();
        let _ = std::fs::remove_file(&mine);
        result?;
        self.held = true;
        Ok(self)
    }

    /// Remove the lock (if it is still ours). Also done on drop; call it before
    /// `std::process::exit`, which runs no destructors.
    pub fn release(&mut self) {
        if self.held && read_pid(&self.lock_path()) == Some(self.pid) {
            let _ = std::fs::remove_file(self.lock_path());
        }
        self.held = false;
    }

    /// Remove the staging folders and temporary files of earlier processes (we hold the
    /// lock, so none of them is being written).
    fn sweep(&self) -> anyhow::Result<()> {
        for d in [self.dir.clone(), self.dir.join(CHECKPOINT)] {
            let Ok(entries) = std::fs::read_dir(&d) else {
                continue;
            };
            for e in entries {
                let p = e?.path();
                let n = file_name(&p);
                // `.arsim.lock.PID` / `.arsim.lock.stale-PID` of a claimant that died.
                let stale_lock = n
                    .strip_prefix(&format!("{LOCK}."))
                    .map(|r| r.trim_start_matches("stale-"))
                    .and_then(|r| r.parse::<u32>().ok())
                    .is_some_and(|pid| pid != self.pid && !alive(pid));
                if n.starts_with(STAGING) || is_temporary(&n) || stale_lock {
                    remove(&p)?;
                }
            }
        }
        Ok(())
    }

    /// Write `files` into a staging folder, let `extra` add files there (the plots), then
    /// move everything into the run folder, `summary.json` last.
    ///
    /// # Errors
    /// The first write or rename that failed; the staging folder and any file already moved
    /// in are removed before returning.
    pub fn publish(
        &self,
        files: &Files,
        extra: impl FnOnce(&Path) -> anyhow::Result<()>,
    ) -> anyhow::Result<()> {
        let staging = Staging::create(&self.dir)?;
        let fail_after = fail_after();
        for (i, (name, bytes)) in files.0.iter().enumerate() {
            let p = staging.0.join(name);
            if fail_after == Some(i) {
                return Err(anyhow::Error::new(std::io::Error::other(
                    "injected failure (ARSIM_FAIL_WRITE_AFTER)",
                ))
                .context(format!("writing {}", p.display())));
            }
            std::fs::write(&p, bytes).with_context(|| format!("writing {}", p.display()))?;
        }
        extra(&staging.0)?;
        staging.move_into(&self.dir, |n| n == "summary.json")
    }
}

impl Drop for RunDir {
    fn drop(&mut self) {
        self.release();
    }
}

/// A staging folder, removed with everything in it when dropped: results are written
/// there and then moved into their folder together.
pub struct Staging(PathBuf);

impl Staging {
    /// A fresh staging folder `.staging-PID` of this process inside `dir` (created if
    /// missing), after removing those of processes that no longer run.
    ///
    /// # Errors
    /// I/O failures.
    pub fn create(dir: &Path) -> anyhow::Result<Self> {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        for e in std::fs::read_dir(dir)? {
            let p = e?.path();
            let pid = file_name(&p)
                .strip_prefix(STAGING)
                .and_then(|r| r.parse::<u32>().ok());
            if pid.is_some_and(|pid| pid != std::process::id() && !alive(pid)) {
                remove(&p)?;
            }
        }
        let s = Staging(dir.join(format!("{STAGING}{}", std::process::id())));
        if s.0.exists() {
            remove(&s.0)?;
        }
        std::fs::create_dir(&s.0).with_context(|| format!("creating {}", s.0.display()))?;
        Ok(s)
    }

    /// The folder to write into.
    pub fn path(&self) -> &Path {
        &self.0
    }

    /// Move every finished file into `dir`, those for which `last` holds after the others.
    ///
    /// # Errors
    /// The first rename that failed; the files already moved in are removed again.
    pub fn move_into(&self, dir: &Path, last: impl Fn(&str) -> bool) -> anyhow::Result<()> {
        let mut names = Vec::new();
        for e in std::fs::read_dir(&self.0)? {
            let n = file_name(&e?.path());
            if !is_temporary(&n) {
                names.push(n);
            }
        }
        names.sort_by_key(|n| (last(n), n.clone()));
        let mut moved: Vec<PathBuf> = Vec::new();
        for n in &names {
            let to = dir.join(n);
            if let Err(e) = std::fs::rename(self.0.join(n), &to) {
                for m in &moved {
                    let _ = std::fs::remove_file(m);
                }
                return Err(
                    anyhow::Error::new(e).context(format!("renaming into {}", to.display()))
                );
            }
            moved.push(to);
        }
        Ok(())
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn fail_after() -> Option<usize> {
    std::env::var("ARSIM_FAIL_WRITE_AFTER").ok()?.parse().ok()
}

fn busy(dir: &Path, pid: u32) -> anyhow::Error {
    ConfigError(format!(
        "{} is in use by arsim process {pid} (lock {}): one run at a time per folder",
        dir.display(),
        dir.join(LOCK).display()
    ))
    .into()
}

fn read_pid(p: &Path) -> Option<u32> {
    std::fs::read_to_string(p).ok()?.trim().parse().ok()
}

/// Whether process `pid` runs (Linux: `/proc/PID`; elsewhere every pid counts as alive, so
/// a stale lock there must be removed by hand).
fn alive(pid: u32) -> bool {
    if Path::new("/proc/self").exists() {
        Path::new(&format!("/proc/{pid}")).exists()
    } else {
        true
    }
}

pub(crate) fn file_name(p: &Path) -> String {
    p.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// `.NAME.tmp-PID[.ext]`, written by [`ar_core::file::write_atomic`] and the plot writer.
fn is_temporary(n: &str) -> bool {
    n.starts_with('.') && n.contains(".tmp-")
}

fn remove(p: &Path) -> anyhow::Result<()> {
    let r = if p.is_dir() {
        std::fs::remove_dir_all(p)
    } else {
        std::fs::remove_file(p)
    };
    r.with_context(|| format!("removing {}", p.display()))
}

/// Whether arsim writes a file of this name into a run folder (results, plots, `shard.json`
/// and its arrays `shard-NAME.npy`).
pub fn is_result_file(n: &str) -> bool {
    if n == "summary.json" || n == "shard.json" || n == "lags.csv" {
        return true;
    }
    let Some((stem, ext)) = n.rsplit_once('.') else {
        return false;
    };
    if stem.starts_with("shard-") && ext == "npy" {
        return true;
    }
    let ours = [
        "density",
        "velocity",
        "structure_factor",
        "spectrum",
        "shock",
    ]
    .iter()
    .any(|s| stem == *s || stem.starts_with(&format!("{s}_")));
    ours && matches!(ext, "csv" | "npy" | "png" | "svg")
}

/// The files and folders of a run in `dir`: results, plots, `shard.json`, `checkpoint/`.
fn run_files(dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).with_context(|| format!("reading {}", dir.display()))? {
        let p = e?.path();
        let n = file_name(&p);
        if (n == CHECKPOINT && p.is_dir()) || (is_result_file(&n) && p.is_file()) {
            out.push(p);
        }
    }
    out.sort();
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv_is_pinned_and_result_names_are_recognized() {
        assert_eq!(fnv1a(b""), "cbf29ce484222325");
        assert_eq!(fnv1a(b"a"), "af63dc4c8601ec8c");
        for n in [
            "summary.json",
            "shard.json",
            "shard-stats0-m2.npy",
            "density.csv",
            "density_cov.npy",
            "density_lag10.csv",
            "density_lag10_err.npy",
            "density_cov_err.csv",
            "lags.csv",
            "velocity.svg",
            "spectrum.csv",
            "structure_factor.csv",
            "shock.csv",
        ] {
            assert!(is_result_file(n), "{n}");
        }
        for n in [
            "notes.txt",
            "density",
            "densityx.csv",
            "config.toml",
            "my.csv",
            "shard-0",
            "shard-x.json",
        ] {
            assert!(!is_result_file(n), "{n}");
        }
        assert!(is_temporary(".density.csv.tmp-12"));
        assert!(is_temporary(".density.tmp-12.png"));
        assert!(!is_temporary("density.csv"));
    }

    #[test]
    fn a_lock_is_exclusive_and_a_dead_owner_is_taken_over() {
        let tmp = tempfile::tempdir().unwrap();
        let d = tmp.path().join("run");
        let mut a = RunDir::claim(&d, Claim::Fresh { force: false }).unwrap();
        // Same pid counts as an owner too: a second claim by this process is refused.
        let e = RunDir::claim(&d, Claim::Fresh { force: false }).unwrap_err();
        assert!(e.to_string().contains("in use by arsim process"), "{e}");
        a.release();
        assert!(!d.join(LOCK).exists());
        // A pid that cannot be running (above the kernel's pid_max).
        std::fs::write(d.join(LOCK), "4294967294\n").unwrap();
        std::fs::create_dir(d.join(".staging-4294967294")).unwrap();
        std::fs::write(d.join(".summary.json.tmp-4294967294"), "x").unwrap();
        let b = RunDir::claim(&d, Claim::Fresh { force: false }).unwrap();
        assert_eq!(read_pid(&d.join(LOCK)), Some(std::process::id()));
        assert_eq!(
            std::fs::read_dir(&d).unwrap().count(),
            1,
            "only the lock left"
        );
        drop(b);
        assert_eq!(std::fs::read_dir(&d).unwrap().count(), 0);
    }
}
