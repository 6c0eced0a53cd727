//! From a config and a command line to a run plan: reading the config file, the command
//! line's overrides, and the checks a run must pass before anything is allocated.

use crate::config::{self, Config, ConfigError, System};
use crate::run;
use ar_driver::Plan;
use std::ops::Range;
use std::path::Path;

/// Read, parse and resolve a config file.
///
/// # Errors
/// [`ConfigError`] if the file cannot be read or is invalid.
pub fn load(path: &Path) -> Result<(Config, System), ConfigError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| ConfigError(format!("cannot read config {}: {e}", path.display())))?;
    let cfg = config::parse(&text)?;
    let sys = cfg.resolve()?;
    Ok((cfg, sys))
}

/// `N` means `0..N`; `A..B` is the half-open slice.
///
/// # Errors
/// [`ConfigError`] for anything else or an empty range.
pub fn parse_replicas(s: &str) -> Result<Range<u64>, ConfigError> {
    let err = || ConfigError(format!("--replicas {s}: expected N or A..B with A < B"));
    let r = match s.split_once("..") {
        Some((a, b)) => {
            a.trim().parse().map_err(|_| err())?..b.trim().parse().map_err(|_| err())?
        }
        None => 0..s.trim().parse().map_err(|_| err())?,
    };
    if r.start >= r.end {
        return Err(err());
    }
    Ok(r)
}

/// What `arsim run` takes from its command line over the config's own values.
#[derive(Debug, Clone, Default)]
pub struct RunOverrides {
    /// `--seed` (default `run.seed`).
    pub seed: Option<u64>,
    /// `--steps` (default `time.steps`).
    pub steps: Option<u64>,
    /// `--replicas` (default `0..run.replicas`).
    pub replicas: Option<Range<u64>>,
    /// `--threads` (0: all cores).
    pub threads: usize,
}

/// What `arsim check` adds to the config's own validation: the run it describes can be
/// planned (enough samples, lags within the run) and fits in memory
/// ([`crate::limits::check_run`]).
///
/// # Errors
/// As [`run_plan`].
pub fn check_runnable(cfg: &Config, sys: &System) -> Result<(), ConfigError> {
    run_plan(cfg, sys, &RunOverrides::default()).map(|_| ())
}

/// The plan of a run of `cfg` (resolved into `sys`) with the command line's overrides.
///
/// # Errors
/// [`ConfigError`] for `--steps 0`, a spectrum layout that does not fit the steps, or fewer
/// than 2 samples.
pub fn run_plan(cfg: &Config, sys: &System, over: &RunOverrides) -> Result<Plan, ConfigError> {
    if over.steps == Some(0) {
        return Err(ConfigError("--steps 0 must be at least 1".into()));
    }
    let steps = over.steps.unwrap_or(cfg.time.steps);
    let plan = Plan::default()
        .with_seed(over.seed.unwrap_or(cfg.run.seed))
        .with_replicas(over.replicas.clone().unwrap_or(0..cfg.run.replicas))
        .with_threads(over.threads)
        .with_steps(steps)
        .with_burn_in(cfg.time.burn_in)
        .with_sample_every(cfg.time.sample_every)
        .with_batches(run::BATCHES)
        .with_lags(cfg.measure.lags.clone())
        .with_spectrum(cfg.measure.spectrum(sys.cells(), steps)?)
        .with_velocities(run::has_velocities(sys));
    if plan.steps / plan.sample_every < 2 {
        return Err(ConfigError(format!(
            "time.steps = {} with sample_every = {} gives fewer than 2 samples",
            plan.steps, plan.sample_every
        )));
    }
    if let Some(&k) = plan.lags.iter().max() {
        // A lag needs a partner `k` steps earlier: beyond half the run, fewer than half the
        // samples have one (and beyond the run, none: an all-zero lag file).
        if k as u64 > plan.steps / 2 {
            return Err(ConfigError(format!(
                "measure.lags: lag {k} exceeds half the measured steps ({} of {}); lags must be at most steps / 2",
                plan.steps / 2,
                plan.steps
            )));
        }
    }
    crate::limits::check_run(sys, &plan)?;
    Ok(plan)
}
