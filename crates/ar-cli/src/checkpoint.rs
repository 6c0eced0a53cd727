//! The saved state of a run in progress: `checkpoint/meta.json` (what the run was started
//! with, and its identifier) beside the replica states the driver writes, and the checks a
//! `--resume` makes on both before anything runs.

use crate::config::{Config, ConfigError, System};
use crate::run;
use crate::run_dir::{file_name, fnv1a};
use crate::shard::Shard;
use anyhow::Context;
use ar_driver::Plan;
use serde_json::json;
use std::path::{Path, PathBuf};

/// The checkpoint folder inside a run's output folder.
pub const CHECKPOINT: &str = "checkpoint";

/// Layout version of the saved replica states. 7: Gaussian walkers with a Poisson
/// reservoir draw their joiners directly, so a state saved earlier would continue on
/// another random stream; 6: the large arrays of a state (batch
/// moments, buffered samples, lag rings) in `.npy` files listed by its JSON head
/// ([`ar_driver::Checkpoints`]); 5: `meta.json` and every replica state
/// record the run identifier ([`run_id`]); 4: states written by the run driver
/// (`ar_driver`), which also record their run plan and a user observer; 3: one generic
/// coupler (`Hybrid`) for both models; 2: the lattice walkers' hops-then-coins samplers and
/// the train block without direction bits; 1: the first release.
pub const CHECKPOINT_FORMAT: u32 = 7;

fn first_format() -> u32 {
    1
}

/// What a resumed run needs besides the replica states: written when a run starts.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Meta {
    /// arsim version that started the run.
    pub version: String,
    /// Layout of the saved simulation states ([`CHECKPOINT_FORMAT`] when written by this
    /// arsim; absent, read as 1, in checkpoints of the first release).
    #[serde(default = "first_format")]
    pub format: u32,
    /// The parsed config.
    pub config: Config,
    /// Master seed.
    pub seed: u64,
    /// Replica slice.
    pub replicas: [u64; 2],
    /// Measured steps per replica.
    pub steps: u64,
    /// Steps between saves, if given.
    pub checkpoint_every: Option<u64>,
    /// The run identifier ([`run_id`] of the fields above), also in every replica
    /// state.
    #[serde(default)]
    pub run_id: String,
    /// The config file's name, for the plot titles (absent in older checkpoints).
    #[serde(default)]
    pub config_file: Option<String>,
}

impl Meta {
    fn path(dir: &Path) -> PathBuf {
        dir.join(CHECKPOINT).join("meta.json")
    }

    /// Write `dir/checkpoint/meta.json` atomically.
    ///
    /// # Errors
    /// I/O failures.
    pub fn save(&self, dir: &Path) -> anyhow::Result<()> {
        let p = Self::path(dir);
        std::fs::create_dir_all(p.parent().expect("has a parent"))
            .with_context(|| format!("creating {}", p.display()))?;
        crate::output::write_atomic(&p, serde_json::to_string_pretty(self)?.as_bytes())
    }

    /// Read and check `dir/checkpoint/meta.json`: its format and its run identifier.
    ///
    /// # Errors
    /// [`ConfigError`] naming the folder when it is missing, damaged, of another format
    /// or edited.
    pub fn load(dir: &Path) -> Result<Self, ConfigError> {
        let p = Self::path(dir);
        let text = std::fs::read_to_string(&p).map_err(|e| {
            ConfigError(format!(
                "--resume {}: no checkpoint to resume ({}: {e})",
                dir.display(),
                p.display()
            ))
        })?;
        let meta: Self = serde_json::from_str(&text).map_err(|e| {
            ConfigError(format!(
                "--resume {}: damaged {}: {e}",
                dir.display(),
                p.display()
            ))
        })?;
        if meta.format != CHECKPOINT_FORMAT {
            return Err(ConfigError(format!(
                "--resume {}: checkpoint format {} (arsim {}), this arsim reads format {CHECKPOINT_FORMAT}: the saved simulation state changed between the versions; start the run again",
                dir.display(),
                meta.format,
                meta.version
            )));
        }
        verify_meta(&meta, dir)?;
        Ok(meta)
    }

    /// What a merged shard was run with (no checkpoints).
    pub fn of_shard(shard: &Shard) -> Self {
        Meta {
            version: shard.version.clone(),
            format: CHECKPOINT_FORMAT,
            config: shard.config.clone(),
            seed: shard.seed,
            replicas: shard.replicas,
            steps: shard.steps,
            checkpoint_every: None,
            run_id: String::new(),
            config_file: None,
        }
    }

    /// The run plan it records for `sys` (its resolved config), with `threads` worker
    /// threads.
    pub fn options(&self, sys: &System, threads: usize) -> Plan {
        Plan {
            seed: self.seed,
            replicas: self.replicas[0]..self.replicas[1],
            threads,
            steps: self.steps,
            burn_in: self.config.time.burn_in,
            sample_every: self.config.time.sample_every,
            batches: run::BATCHES,
            lags: self.config.measure.lags.clone(),
            // Validated when the run started.
            spectrum: self
                .config
                .measure
                .spectrum(self.config.grid.cells, self.steps)
                .unwrap_or(None),
            velocities: run::has_velocities(sys),
        }
    }
}

/// The identifier of a run: [`fnv1a`] of the canonical JSON (sorted keys) of its checkpoint
/// format, config, seed, replica range and steps.
pub fn run_id(format: u32, config: &Config, seed: u64, replicas: [u64; 2], steps: u64) -> String {
    let canon = json!({
        "format": format,
        "config": config,
        "seed": seed,
        "replicas": replicas,
        "steps": steps,
    });
    fn1(&canon)
}

fn fn1(v: &serde_json::Value) -> String {
    fnv1a(
        serde_json::to_string(v)
            .expect("a JSON value serializes")
            .as_bytes(),
    )
}

/// Check that `meta` is what its run started with: its `run_id` matches its fields.
///
/// # Errors
/// [`ConfigError`] naming the folder when the identifier does not match (an edited
/// `meta.json`).
pub fn verify_meta(meta: &Meta, dir: &Path) -> Result<(), ConfigError> {
    let id = run_id(
        meta.format,
        &meta.config,
        meta.seed,
        meta.replicas,
        meta.steps,
    );
    if meta.run_id != id {
        return Err(ConfigError(format!(
            "--resume {}: checkpoint/meta.json was changed after the run started (its config, seed, replicas or steps do not match run_id {:?}); start the run again",
            dir.display(),
            meta.run_id
        )));
    }
    if meta.replicas[0] >= meta.replicas[1] {
        return Err(ConfigError(format!(
            "--resume {}: checkpoint/meta.json: replicas {}..{} is empty",
            dir.display(),
            meta.replicas[0],
            meta.replicas[1]
        )));
    }
    Ok(())
}

/// The fields of a replica state file that say whose it is and which arrays it has.
#[derive(serde::Deserialize)]
struct StateHead {
    replica: u64,
    #[serde(default)]
    run: String,
    #[serde(default)]
    arrays: Vec<ar_core::npy::ArrayFile>,
}

/// Check every replica state in `dir/checkpoint` against `meta`: the file name, the
/// replica it holds, its run identifier and its array files (each present, of its listed
/// length, digest, type and shape), before anything runs.
///
/// # Errors
/// [`ConfigError`] naming the first file that is damaged, outside the replica range or of
/// another run, or whose arrays are missing or edited.
pub fn verify_states(meta: &Meta, dir: &Path) -> anyhow::Result<()> {
    let ck = dir.join(CHECKPOINT);
    let range = meta.replicas[0]..meta.replicas[1];
    for e in std::fs::read_dir(&ck).with_context(|| format!("reading {}", ck.display()))? {
        let p = e?.path();
        let n = file_name(&p);
        let Some(r) = n
            .strip_prefix("replica-")
            .and_then(|s| s.strip_suffix(".json"))
        else {
            continue;
        };
        let bad = |why: String| -> anyhow::Error {
            ConfigError(format!(
                "--resume {}: {}: {why}; refusing to resume",
                dir.display(),
                p.display()
            ))
            .into()
        };
        let text =
            std::fs::read_to_string(&p).with_context(|| format!("reading {}", p.display()))?;
        let head: StateHead =
            serde_json::from_str(&text).map_err(|e| bad(format!("damaged replica state ({e})")))?;
        if r.parse::<u64>().ok() != Some(head.replica) {
            return Err(bad(format!("holds replica {}", head.replica)));
        }
        if !range.contains(&head.replica) {
            return Err(bad(format!(
                "replica {} is outside the run's replicas {}..{}",
                head.replica, range.start, range.end
            )));
        }
        if head.run != meta.run_id {
            return Err(bad(format!(
                "saved by run {:?}, not by this run {:?}",
                head.run, meta.run_id
            )));
        }
        if let Err(e) = ar_driver::read_state_arrays(&ck, &head.arrays) {
            return Err(bad(e.to_string()));
        }
    }
    Ok(())
}

/// The run identifier a fresh run's checkpoint records.
pub fn fresh_run_id(config: &Config, seed: u64, replicas: [u64; 2], steps: u64) -> String {
    run_id(CHECKPOINT_FORMAT, config, seed, replicas, steps)
}
