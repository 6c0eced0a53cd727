//! Every call from the bindings into the arsim libraries, in one place.
//!
//! The rest of this crate only moves what these functions return into Python objects, so
//! every number a Python user sees comes from the code behind `arsim run`, `arsim theory`,
//! `arsim check` and `arsim merge`: config parsing and resolution, the run plan and its
//! checks, the run driver (`ar_driver`, as `arsim run` uses it), the exact theory, the rows of `density.csv`, the summary and
//! the shard merge. Nothing here touches Python.

use ar_cli::checkpoint::Meta;
use ar_cli::commands::check::{self, CheckNumbers};
use ar_cli::commands::theory::{theory_rows, theory_summary};
use ar_cli::config::{self, Config, ConfigError, System};
use ar_cli::output::Row;
use ar_cli::plan::{self, RunOverrides};
use ar_cli::run::{self, RunResult};
use ar_cli::theory::{self, Moments};
use ar_cli::{results, shard};
use ar_core::stats::CovarianceStats;
use ar_core::LagCorrelations;
use ar_driver::{Driver, Outcome, Plan};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;

/// Where a config comes from.
#[derive(Debug, Clone)]
pub enum Source {
    /// A TOML file, read as `arsim` reads it.
    Path(PathBuf),
    /// The config's sections as a JSON object, turned into TOML text and parsed as a file is.
    Json(String),
    /// The text of a TOML file.
    Toml(String),
}

/// Read, parse and resolve a config; errors are the CLI's one line.
///
/// # Errors
/// [`ConfigError`] for an unreadable file, a dict that is no TOML document, or an invalid
/// config.
pub fn load(src: &Source) -> Result<(Config, System), ConfigError> {
    match src {
        Source::Path(p) => plan::load(p),
        Source::Json(text) => load_text(&json_to_toml(text)?),
        Source::Toml(text) => load_text(text),
    }
}

fn load_text(text: &str) -> Result<(Config, System), ConfigError> {
    let cfg = config::parse(text)?;
    let sys = cfg.resolve()?;
    Ok((cfg, sys))
}

/// The TOML text of a JSON object (sections as tables).
fn json_to_toml(text: &str) -> Result<String, ConfigError> {
    let v: serde_json::Value =
        serde_json::from_str(text).map_err(|e| ConfigError(format!("config: {e}")))?;
    if !v.is_object() {
        return Err(ConfigError(
            "config: expected a table of sections ([grid], [physics], ...)".into(),
        ));
    }
    toml::to_string(&v).map_err(|e| ConfigError(format!("config: {e}")))
}

/// What `arsim check` reports.
#[derive(Debug, Clone)]
pub struct Check {
    /// The printed text.
    pub text: String,
    /// Its numbers.
    pub numbers: CheckNumbers,
    /// The resolved system as JSON (as in `summary.json`).
    pub system: String,
    /// Particle cells, 1-based inclusive (`None` without particles).
    pub particle_cells: Option<[usize; 2]>,
    /// Cells (trains).
    pub cells: usize,
    /// `diffusion` or `train`.
    pub model: &'static str,
}

/// Validate a config and report it.
///
/// # Errors
/// As [`load`].
pub fn check(src: &Source) -> Result<Check, ConfigError> {
    let (cfg, sys) = load(src)?;
    plan::check_runnable(&cfg, &sys)?;
    let r = &sys.layout().particle_cells;
    Ok(Check {
        text: check::check_text(&sys),
        numbers: check::check_numbers(&sys),
        system: serde_json::to_string(&sys).expect("a system serializes"),
        particle_cells: (!r.is_empty()).then(|| [r.start + 1, r.end]),
        cells: sys.cells(),
        model: match sys {
            System::Diffusion(_) => "diffusion",
            System::Train(_) => "train",
            System::Exclusion(_) => "exclusion",
        },
    })
}

/// A validated run: config, system and plan.
#[derive(Debug, Clone)]
pub struct Job {
    cfg: Config,
    sys: System,
    opt: Plan,
}

impl Job {
    /// The run `arsim run CONFIG` with these command-line overrides would do.
    ///
    /// # Errors
    /// As [`load`] and [`plan::run_plan`].
    pub fn new(src: &Source, over: &RunOverrides) -> Result<Self, ConfigError> {
        let (cfg, sys) = load(src)?;
        let opt = plan::run_plan(&cfg, &sys, over)?;
        Ok(Self { cfg, sys, opt })
    }

    /// Steps of all replicas together, burn-in included (what the progress counter reaches).
    pub fn total_steps(&self) -> u64 {
        self.opt.replica_count() * (self.opt.burn_in + self.opt.steps)
    }

    /// Run the replicas through the driver, without checkpoints, storing the steps done so
    /// far (all replicas together, burn-in included) in `done` as the driver reports them;
    /// `None` when `interrupt` was raised before they finished (every replica looks at it
    /// before every step; nothing is saved).
    ///
    /// # Errors
    /// The driver's: a replica that cannot be built, a thread pool that cannot be made.
    pub fn simulate(
        &self,
        interrupt: Arc<AtomicBool>,
        done: &AtomicU64,
    ) -> anyhow::Result<Option<RunResult>> {
        let driver = Driver::new(self.opt.clone())?
            .with_interrupt(interrupt)
            .with_progress(|d, _| done.store(d, Ordering::Relaxed));
        Ok(
            match driver.run(|seed, replica| run::build(&self.sys, seed, replica))? {
                Outcome::Done(f) => Some(f.result),
                Outcome::Interrupted => None,
            },
        )
    }

    /// The serialized shard of a finished run: the bytes of the CLI's `shard.json` followed
    /// by its array files ([`shard::Shard::to_bytes`]).
    pub fn shard(&self, res: &RunResult) -> Vec<u8> {
        shard::shard(&self.cfg, &self.opt, res).to_bytes()
    }

    /// Everything the run's output files hold, as arrays, with the theory where it exists.
    pub fn outputs(&self, res: &RunResult) -> Outputs {
        let th = theory::exact(&self.sys, &self.opt.lags);
        let t = th.as_ref().ok();
        let (drows, vrows) = results::profile_rows(res, t);
        let summary = results::run_summary(
            &self.cfg,
            &self.sys,
            &self.opt,
            res,
            &th,
            results::agreement(&drows, vrows.as_deref(), res.density.batches().len()),
        );
        let (dlag, vlag) = match &res.lagged {
            Some((d, v)) => (Some(d), v.as_ref()),
            None => (None, None),
        };
        let density = Profile::measured(
            &drows,
            &res.density,
            dlag,
            t.map(|t| t.cov.clone()),
            t.map(|t| t.lags.iter().map(|l| l.density.clone()).collect()),
        );
        let velocity = match (&res.velocity, &vrows) {
            (Some(v), Some(rows)) => Some(Profile::measured(
                rows,
                v,
                vlag,
                t.and_then(|t| t.velocity.as_ref().map(|v| v.cov.clone())),
                t.and_then(|t| t.lags.iter().map(|l| l.velocity.clone()).collect()),
            )),
            _ => None,
        };
        Outputs {
            x: results::centres(&self.sys),
            region: results::regions(&self.sys),
            lags: self.opt.lags.clone(),
            step_time: self.sys.step_time(),
            density,
            velocity,
            summary: summary.to_string(),
        }
    }
}

/// Merge serialized shards (what [`Job::shard`] returns) in replica order, exactly as
/// `arsim merge` merges shard folders: the job they were run with and the merged result.
///
/// # Errors
/// [`ConfigError`] for bytes that are not a shard, shards of different configs, seeds or
/// steps, overlapping replica ranges or gaps.
pub fn merge(blobs: &[Vec<u8>]) -> Result<(Job, RunResult), ConfigError> {
    if blobs.is_empty() {
        return Err(ConfigError("merge: no shards".into()));
    }
    let mut shards = Vec::with_capacity(blobs.len());
    for (i, b) in blobs.iter().enumerate() {
        let name = PathBuf::from(format!("#{i}"));
        let s = shard::parse_shard_bytes(&name, b)?;
        shard::refuse_copies(&shards, &name, &s)?;
        shards.push((name, s));
    }
    let (shard, sys) = shard::merge_shard_set(shards)?;
    let opt = Meta::of_shard(&shard).options(&sys, 1);
    let job = Job {
        cfg: shard.config,
        sys,
        opt,
    };
    Ok((job, shard.result))
}

/// The exact theory of a config, as `arsim theory` writes it.
///
/// # Errors
/// As [`load`], and a [`ConfigError`] with the CLI's line when there is no exact theory.
pub fn theory(src: &Source) -> Result<Outputs, ConfigError> {
    let (cfg, sys) = load(src)?;
    let th: Moments = theory::exact(&sys, &cfg.measure.lags)
        .map_err(|r| ConfigError(format!("no exact theory for this config: {r}")))?;
    let m = sys.cells();
    let density = Profile::theory(
        &theory_rows(m, &th.mean, &th.cov),
        th.cov.clone(),
        th.lags.iter().map(|l| l.density.clone()).collect(),
    );
    let velocity = th.velocity.as_ref().map(|v| {
        Profile::theory(
            &theory_rows(m, &v.mean, &v.cov),
            v.cov.clone(),
            th.lags.iter().filter_map(|l| l.velocity.clone()).collect(),
        )
    });
    Ok(Outputs {
        x: results::centres(&sys),
        region: results::regions(&sys),
        lags: th.lags.iter().map(|l| l.k).collect(),
        step_time: sys.step_time(),
        density,
        velocity,
        summary: theory_summary(&cfg, &sys, &th).to_string(),
    })
}

/// The per-cell columns and matrices of one observable (densities or velocities).
#[derive(Debug, Clone)]
pub struct Profile {
    /// Mean per cell.
    pub mean: Vec<f64>,
    /// Its batch-means error (`NaN`: unavailable); `None` for theory.
    pub mean_err: Option<Vec<f64>>,
    /// Variance per cell.
    pub var: Vec<f64>,
    /// Its batch-means error; `None` for theory.
    pub var_err: Option<Vec<f64>>,
    /// Theory mean beside a measured one.
    pub theory_mean: Option<Vec<f64>>,
    /// Theory variance beside a measured one.
    pub theory_var: Option<Vec<f64>>,
    /// Covariance, row-major `M x M`.
    pub cov: Vec<f64>,
    /// Its batch-means errors, row-major; `None` for theory.
    pub cov_err: Option<Vec<f64>>,
    /// Theory covariance beside a measured one.
    pub theory_cov: Option<Vec<f64>>,
    /// Two-time correlations per lag, row-major.
    pub lag: Vec<Vec<f64>>,
    /// Their batch-means errors; `None` for theory.
    pub lag_err: Option<Vec<Vec<f64>>>,
    /// Their theory beside measured ones.
    pub theory_lag: Option<Vec<Vec<f64>>>,
}

impl Profile {
    fn measured(
        rows: &[Row],
        stats: &CovarianceStats,
        lagged: Option<&LagCorrelations>,
        theory_cov: Option<Vec<f64>>,
        theory_lag: Option<Vec<Vec<f64>>>,
    ) -> Self {
        let n = lagged.map_or(0, |l| l.lags().len());
        let lag: Vec<Vec<f64>> = (0..n).map(|l| lagged.expect("n > 0").matrix(l)).collect();
        let lag_err = (0..n)
            .map(|l| lagged.expect("n > 0").matrix_errors(l))
            .collect();
        let col = |f: fn(&Row) -> f64| rows.iter().map(f).collect::<Vec<f64>>();
        let has_theory = rows.iter().all(|r| r.theory.is_some());
        let theory = |f: fn((f64, f64)) -> f64| {
            has_theory.then(|| rows.iter().map(|r| f(r.theory.expect("checked"))).collect())
        };
        Self {
            mean: col(|r| r.mean.0),
            mean_err: Some(col(|r| r.mean.1)),
            var: col(|r| r.var.0),
            var_err: Some(col(|r| r.var.1)),
            theory_mean: theory(|t| t.0),
            theory_var: theory(|t| t.1),
            theory_cov: theory_cov.filter(|_| has_theory),
            cov: results::cov_of(stats),
            cov_err: Some(stats.covariance_errors()),
            lag_err: Some(lag_err),
            theory_lag: theory_lag.filter(|l| has_theory && l.len() == lag.len()),
            lag,
        }
    }

    fn theory(rows: &[Row], cov: Vec<f64>, lag: Vec<Vec<f64>>) -> Self {
        Self {
            mean: rows.iter().map(|r| r.mean.0).collect(),
            mean_err: None,
            var: rows.iter().map(|r| r.var.0).collect(),
            var_err: None,
            theory_mean: None,
            theory_var: None,
            cov,
            cov_err: None,
            theory_cov: None,
            lag,
            lag_err: None,
            theory_lag: None,
        }
    }
}

/// What a run or a theory writes, as arrays.
#[derive(Debug, Clone)]
pub struct Outputs {
    /// Cell centres.
    pub x: Vec<f64>,
    /// `particle` or `continuum` per cell.
    pub region: Vec<&'static str>,
    /// Lags of the two-time correlations (steps).
    pub lags: Vec<usize>,
    /// The time one step advances (lags in time are `lags * step_time`).
    pub step_time: f64,
    /// Densities (passengers per train for the train model).
    pub density: Profile,
    /// Velocities (train model).
    pub velocity: Option<Profile>,
    /// `summary.json`, compact.
    pub summary: String,
}

#[cfg(test)]
mod tests {
    use super::*;

    const BASE: &str = r#"
[grid]
cells = 6
[physics]
model = "diffusion"
diffusion = 1.0
left_density = 200.0
right_density = 100.0
[method]
particle = "lattice-walkers"
continuum = "stochastic"
interface = 3
[time]
dt_fraction = 0.1
steps = 2000
sample_every = 2
[run]
replicas = 3
"#;

    fn json_of(toml_text: &str) -> String {
        let v: toml::Value = toml::from_str(toml_text).unwrap();
        serde_json::to_string(&v).unwrap()
    }

    #[test]
    fn a_dict_parses_to_the_config_of_the_file() {
        let (a, _) = load(&Source::Json(json_of(BASE))).unwrap();
        assert_eq!(a, config::parse(BASE).unwrap());
    }

    #[test]
    fn dict_errors_are_the_parser_s() {
        let bad = BASE.replace("cells = 6", "cells = 6\ncelss = 2");
        let e = load(&Source::Json(json_of(&bad))).unwrap_err();
        let f = config::parse(&bad).unwrap_err();
        assert!(e.0.contains("grid.celss"), "{e}");
        assert_eq!(e.0.split(" (line").next(), f.0.split(" (line").next());
        assert!(load(&Source::Json("[1]".into())).is_err());
    }

    /// Run a job to the end with a flag of its own.
    fn finish(job: &Job) -> RunResult {
        let done = AtomicU64::new(0);
        let res = job
            .simulate(Arc::new(AtomicBool::new(false)), &done)
            .unwrap()
            .expect("nothing raised the flag");
        assert!(done.load(Ordering::Relaxed) <= job.total_steps());
        res
    }

    #[test]
    fn a_raised_flag_stops_only_its_own_run() {
        let src = Source::Json(json_of(BASE));
        let job = Job::new(&src, &RunOverrides::default()).unwrap();
        let alone = finish(&job);
        let (stopped, beside) = std::thread::scope(|s| {
            let a = s.spawn(|| {
                job.simulate(Arc::new(AtomicBool::new(true)), &AtomicU64::new(0))
                    .unwrap()
            });
            let b = s.spawn(|| finish(&job));
            (a.join().unwrap(), b.join().unwrap())
        });
        assert!(stopped.is_none());
        let (x, y) = (job.outputs(&alone), job.outputs(&beside));
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&x.density.cov), bits(&y.density.cov));
        assert_eq!(bits(&x.density.mean), bits(&y.density.mean));
    }

    #[test]
    fn shards_merge_into_the_whole_run() {
        let src = Source::Json(json_of(BASE));
        let whole = Job::new(&src, &RunOverrides::default()).unwrap();
        let res = finish(&whole);
        let blobs: Vec<Vec<u8>> = [1..3, 0..1]
            .into_iter()
            .map(|r| {
                let over = RunOverrides {
                    replicas: Some(r),
                    ..Default::default()
                };
                let j = Job::new(&src, &over).unwrap();
                j.shard(&finish(&j))
            })
            .collect();
        let (job, merged) = merge(&blobs).unwrap();
        let (a, b) = (whole.outputs(&res), job.outputs(&merged));
        assert_eq!(a.density.mean, b.density.mean);
        assert_eq!(a.density.cov, b.density.cov);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(
            bits(a.density.var_err.as_ref().unwrap()),
            bits(b.density.var_err.as_ref().unwrap())
        );
        assert!(a.density.theory_cov.is_some());
        assert!(merge(&blobs[..1]).is_ok());
        assert!(merge(&[b"{}".to_vec()]).is_err());
    }
}
