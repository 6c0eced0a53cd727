//! The subcommands: `run`, `theory`, `check`.

use crate::config::{self, Config, ConfigError, System};
use crate::output::{profile_csv, Files, Row};
use crate::run::{self, Outcome, RunResult};
use crate::run_dir::{Claim, RunDir};
use crate::theory::{self, Moments, TheoryError};
use anyhow::Context;
use ar_coupling::MassBalance;
use ar_driver::{Checkpoints, Plan, Spectrum};
use clap::{Parser, Subcommand};
use serde_json::json;
use std::ops::Range;
use std::path::{Path, PathBuf};

/// Algorithm-refinement hybrids with fluctuations: run, theory, check.
#[derive(Debug, Parser)]
#[command(name = "arsim", version, about)]
pub struct Cli {
    /// The command.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run a simulation and write its statistics (and the exact theory where it exists).
    Run {
        /// Config file (TOML); not needed with --resume.
        #[arg(required_unless_present = "resume")]
        config: Option<PathBuf>,
        /// Continue the interrupted or killed run in this output folder, bit-identically.
        #[arg(long, conflicts_with_all = ["config", "seed", "steps", "replicas", "out", "checkpoint_every"])]
        resume: Option<PathBuf>,
        /// Save every replica's state every this many continuum steps (default: every 60 s
        /// of wall time, under 1 % of the run).
        #[arg(long)]
        checkpoint_every: Option<u64>,
        /// Output folder (default `out/CONFIG_STEM`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Master seed (overrides run.seed).
        #[arg(long)]
        seed: Option<u64>,
        /// Measured steps per replica (overrides time.steps).
        #[arg(long)]
        steps: Option<u64>,
        /// Replicas: N (meaning 0..N) or a half-open slice A..B (overrides run.replicas).
        #[arg(long)]
        replicas: Option<String>,
        /// Worker threads (default: all cores). Results do not depend on it.
        #[arg(long, default_value_t = 0)]
        threads: usize,
        /// Remove the files of an earlier run in the output folder first (results, plots,
        /// checkpoint; other files are kept).
        #[arg(long, conflicts_with = "resume")]
        force: bool,
    },
    /// Write the exact stationary moments for a config.
    Theory {
        /// Config file (TOML).
        config: PathBuf,
        /// Output folder (default `out/CONFIG_STEM-theory`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Replace an earlier run or theory in `--out` (only arsim's files are removed).
        #[arg(long)]
        force: bool,
    },
    /// Validate a config and print its derived numbers.
    Check {
        /// Config file (TOML).
        config: PathBuf,
    },
    /// Reproduce one of the article's figures (fig3, fig6, fig7) or the dynamics figure, theory overlaid.
    Figure {
        /// `fig3`, `fig6`, `fig7`, `dynamics`, `dynamics-train`, `morphogen`, `periodic`, `tasep` or `shock`.
        name: String,
        /// Output folder (default `out/NAME`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// A short run (under a minute) instead of the full one.
        #[arg(long)]
        quick: bool,
    },
    /// Redraw the plots of a finished run from its files.
    Plot {
        /// A folder written by `arsim run`, `theory` or `merge`.
        dir: PathBuf,
    },
    /// Compare candidate designs by the exact theory's error against the pure-particle law
    /// and a cost model; write advice.csv and print the cheapest within the tolerance.
    Advise {
        /// Config file (TOML): the base design.
        config: PathBuf,
        /// A key to vary and its values, e.g. `method.substeps=1,4,16` (repeatable).
        #[arg(long = "vary", value_name = "KEY=LIST")]
        vary: Vec<String>,
        /// Largest relative error of mean and variance allowed (default 1 %).
        #[arg(long, default_value_t = 0.01)]
        tolerance: f64,
        /// Output folder (default `out/CONFIG_STEM-advice`).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Merge the output folders of runs over disjoint replica slices (`--replicas A..B`)
    /// into exactly the statistics of one run over the whole range.
    Merge {
        /// Shard folders written by `arsim run`.
        #[arg(required = true)]
        shards: Vec<PathBuf>,
        /// Output folder (not one of the shards).
        #[arg(long)]
        out: PathBuf,
        /// Remove the files of an earlier run in the output folder first.
        #[arg(long)]
        force: bool,
    },
}

/// Everything needed to merge a run with others: written as `shard.json` by every run.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Shard {
    /// arsim version that wrote it.
    pub version: String,
    /// The parsed config.
    pub config: Config,
    /// Master seed.
    pub seed: u64,
    /// Replica slice `[start, end)`.
    pub replicas: [u64; 2],
    /// Measured steps per replica.
    pub steps: u64,
    /// The raw statistics (batches), mergeable.
    pub result: RunResult,
    /// Layout of this file (`run_dir::SHARD_FORMAT`; absent, read as 0, before it).
    #[serde(default)]
    pub format: u32,
    /// Digest of the other fields (`Shard::seal`), checked by `merge`.
    #[serde(default)]
    pub digest: String,
}

/// Run a parsed command line.
///
/// # Errors
/// A [`ConfigError`] for invalid input (exit code 2), anything else for run-time failures.
pub fn dispatch(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Run {
            config,
            resume,
            checkpoint_every,
            out,
            seed,
            steps,
            replicas,
            threads,
            force,
        } => {
            let (meta, sys, opt, dir, mut owner) = match resume {
                Some(dir) => {
                    let owner = RunDir::claim(&dir, Claim::Resume)?;
                    let meta = Meta::load(&dir)?;
                    crate::run_dir::verify_states(&meta, &dir)?;
                    let sys = meta.config.resolve()?;
                    let opt = meta.options(&sys, threads);
                    (meta, sys, opt, dir, owner)
                }
                None => {
                    let config = config.expect("clap requires CONFIG without --resume");
                    let (cfg, sys) = load(&config)?;
                    let replicas = replicas.as_deref().map(parse_replicas).transpose()?;
                    if checkpoint_every == Some(0) {
                        return Err(
                            ConfigError("--checkpoint-every 0 must be at least 1".into()).into(),
                        );
                    }
                    let opt = run_plan(
                        &cfg,
                        &sys,
                        &RunOverrides {
                            seed,
                            steps,
                            replicas,
                            threads,
                        },
                    )?;
                    let dir = out.unwrap_or_else(|| default_out(&config, ""));
                    let owner = RunDir::claim(&dir, Claim::Fresh { force })?;
                    let replicas = [opt.replicas.start, opt.replicas.end];
                    let meta = Meta {
                        run_id: crate::run_dir::fresh_run_id(&cfg, opt.seed, replicas, opt.steps),
                        version: env!("CARGO_PKG_VERSION").into(),
                        format: CHECKPOINT_FORMAT,
                        config: cfg.clone(),
                        seed: opt.seed,
                        replicas: [opt.replicas.start, opt.replicas.end],
                        steps: opt.steps,
                        checkpoint_every,
                        config_file: config.file_name().map(|n| n.to_string_lossy().into()),
                    };
                    meta.save(&dir)?;
                    (meta, sys, opt, dir, owner)
                }
            };
            let cfg = meta.config;
            let ck = Checkpoints::new(dir.join(CHECKPOINT)).with_run(meta.run_id);
            let ck = match meta.checkpoint_every {
                Some(n) => ck.every_steps(n),
                None => ck,
            };
            let ck_dir = ck.dir.clone();
            // SIGINT or SIGTERM: every replica saves its state before its next step, then
            // we stop cleanly with 130 or 143.
            let signals =
                run::Signals::install().context("installing the SIGINT/SIGTERM handlers")?;
            let th = theory::exact_with(&sys, &opt.lags, opt.spectrum.as_ref());
            let (res, measures) = match run::run_with(
                &sys,
                &opt,
                Some(ck),
                Some(signals.flag.clone()),
            )? {
                Outcome::Done(res, measures) => (res, measures),
                Outcome::Interrupted => {
                    eprintln!(
                        "arsim: interrupted; state saved in {}; continue with `arsim run --resume {}`",
                        ck_dir.display(),
                        dir.display()
                    );
                    owner.release();
                    std::process::exit(signals.exit_code());
                }
            };
            let name = meta.config_file.as_deref();
            let files = run_files(&cfg, &sys, &opt, &res, &th, &measures, name)?;
            owner.publish(&files, |d| {
                crate::plot::plot_run(d).context("drawing the plots")
            })?;
            // The results are in place: the saved states are no longer needed.
            std::fs::remove_dir_all(&ck_dir)
                .with_context(|| format!("removing {}", ck_dir.display()))?;
            report_run(&dir, &res, &th);
            Ok(())
        }
        Command::Figure { name, out, quick } => {
            let dir = out.unwrap_or_else(|| PathBuf::from("out").join(&name));
            crate::figure::figure(&name, &dir, quick)?;
            println!("figure {name} written to {}", dir.display());
            Ok(())
        }
        Command::Plot { dir } => {
            crate::plot::plot_run(&dir)?;
            println!("plots written to {}", dir.display());
            Ok(())
        }
        Command::Merge { shards, out, force } => {
            crate::run_dir::check_merge_folders(&shards, &out)?;
            let (shard, sys) = merge_shards(&shards)?;
            let owner = RunDir::claim(&out, Claim::Fresh { force })?;
            let cfg = &shard.config;
            let opt = Meta::of_shard(&shard).options(&sys, 1);
            let th = theory::exact_with(&sys, &opt.lags, opt.spectrum.as_ref());
            let files = run_files(cfg, &sys, &opt, &shard.result, &th, &None, None)?;
            owner.publish(&files, |d| {
                crate::plot::plot_run(d).context("drawing the plots")
            })?;
            report_run(&out, &shard.result, &th);
            Ok(())
        }
        Command::Theory { config, out, force } => {
            let (cfg, sys) = load(&config)?;
            crate::limits::check_theory(&sys, cfg.measure.lags.len())?;
            let spectrum = cfg
                .measure
                .spectrum(sys.cells(), cfg.time.steps)
                .ok()
                .flatten();
            let dir = out.unwrap_or_else(|| default_out(&config, "-theory"));
            let owner = RunDir::claim(&dir, Claim::Fresh { force })?;
            let th = theory::exact_with(&sys, &cfg.measure.lags, spectrum.as_ref())
                .map_err(|r| ConfigError(format!("no exact theory for this config: {r}")))?;
            owner.publish(&theory_files(&cfg, &sys, &th)?, |_| Ok(()))?;
            println!(
                "theory written to {} (solver {}, relative residual {:.2e})",
                dir.display(),
                th.solver,
                th.residual
            );
            Ok(())
        }
        Command::Advise {
            config,
            vary,
            tolerance,
            out,
        } => crate::advise::command(&config, &vary, tolerance, out),
        Command::Check { config } => {
            let (cfg, sys) = load(&config)?;
            check_runnable(&cfg, &sys)?;
            print!("{}", check_text(&sys));
            Ok(())
        }
    }
}

/// The checkpoint folder inside a run's output folder.
pub const CHECKPOINT: &str = "checkpoint";

/// Layout version of the saved replica states. 5: `meta.json` and every replica state
/// record the run identifier (`run_dir::run_id`); 4: states written by the run driver
/// (`ar_driver`), which also record their run plan and a user observer; 3: one generic
/// coupler (`Hybrid`) for both models; 2: the lattice walkers' hops-then-coins samplers and
/// the train block without direction bits; 1: the first release.
pub const CHECKPOINT_FORMAT: u32 = 5;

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
    /// The run identifier (`run_dir::run_id` of the fields above), also in every replica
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

    fn save(&self, dir: &Path) -> anyhow::Result<()> {
        let p = Self::path(dir);
        std::fs::create_dir_all(p.parent().expect("has a parent"))
            .with_context(|| format!("creating {}", p.display()))?;
        crate::output::write_atomic(&p, serde_json::to_string_pretty(self)?.as_bytes())
    }

    fn load(dir: &Path) -> Result<Self, ConfigError> {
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
        crate::run_dir::verify_meta(&meta, dir)?;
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

/// Read shard folders and merge them in replica order.
///
/// # Errors
/// [`ConfigError`] for unreadable shards, shards of different configs, seeds or step counts,
/// and replica ranges that overlap or leave gaps.
pub fn merge_shards(dirs: &[PathBuf]) -> Result<(Shard, System), ConfigError> {
    let mut shards = Vec::new();
    for d in dirs {
        let p = d.join("shard.json");
        let text = std::fs::read_to_string(&p)
            .map_err(|e| ConfigError(format!("cannot read shard {}: {e}", p.display())))?;
        let s = parse_shard(&p, &text)?;
        crate::run_dir::refuse_copies(&shards, d, &s)?;
        shards.push((d.clone(), s));
    }
    merge_shard_set(shards)
}

/// Parse and check the text of a `shard.json` (`name` says where it came from in the
/// error): its version, format and digest ([`Shard::verify`]).
///
/// # Errors
/// [`ConfigError`] if it is not a shard file or fails its checks.
pub fn parse_shard(name: &Path, text: &str) -> Result<Shard, ConfigError> {
    let s: Shard = serde_json::from_str(text)
        .map_err(|e| ConfigError(format!("shard {} is not a shard file: {e}", name.display())))?;
    s.verify(name)?;
    Ok(s)
}

/// Merge named shards in replica order (what `arsim merge` does once it has read them).
///
/// # Errors
/// As [`merge_shards`], and for an empty list.
pub fn merge_shard_set(mut shards: Vec<(PathBuf, Shard)>) -> Result<(Shard, System), ConfigError> {
    if shards.is_empty() {
        return Err(ConfigError("merge: no shards given".into()));
    }
    shards.sort_by_key(|(_, s)| s.replicas[0]);
    let (d0, first) = &shards[0];
    for (d, s) in &shards[1..] {
        let same = s.config == first.config && s.seed == first.seed && s.steps == first.steps;
        if !same {
            return Err(ConfigError(format!(
                "shards {} and {} differ in config, seed or steps: refusing to merge",
                d0.display(),
                d.display()
            )));
        }
    }
    for w in shards.windows(2) {
        let (a, b) = (&w[0].1.replicas, &w[1].1.replicas);
        if b[0] < a[1] {
            return Err(ConfigError(format!(
                "shards {} and {} have overlapping replica ranges {}..{} and {}..{}",
                w[0].0.display(),
                w[1].0.display(),
                a[0],
                a[1],
                b[0],
                b[1]
            )));
        }
        if b[0] > a[1] {
            return Err(ConfigError(format!(
                "replicas {}..{} are missing between the shards",
                a[1], b[0]
            )));
        }
    }
    let sys = first.config.resolve()?;
    let mut it = shards.into_iter().map(|(_, s)| s);
    let mut merged = it.next().expect("at least one shard");
    for s in it {
        merged.replicas[1] = s.replicas[1];
        merged.result.absorb(s.result);
    }
    Ok((merged, sys))
}

fn default_out(config: &Path, suffix: &str) -> PathBuf {
    let stem = config.file_stem().and_then(|s| s.to_str()).unwrap_or("run");
    PathBuf::from("out").join(format!("{stem}{suffix}"))
}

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

/// The derived numbers of a config that `arsim check` prints.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CheckNumbers {
    /// Cell width (1 for the train model).
    pub dx: f64,
    /// Particle time step.
    pub dt: f64,
    /// Continuum time step (`substeps * dt`).
    pub continuum_dt: f64,
    /// Largest stable particle step: the explicit bound `dx^2 / (2 D)` (diffusion), `tau`
    /// (trains).
    pub dt_max: f64,
    /// `D dt / dx^2` of the particle step (`D = 1/(2 tau)` for trains).
    pub lambda: f64,
    /// `D dt / dx^2` of the continuum step (diffusion).
    pub continuum_lambda: Option<f64>,
    /// Expected walkers per cell at the left and right reservoirs (diffusion).
    pub expected_walkers: Option<[f64; 2]>,
    /// Expected jump events per particle step per train (trains).
    pub expected_jumps: Option<f64>,
}

/// The numbers of [`check_text`].
pub fn check_numbers(sys: &System) -> CheckNumbers {
    match sys {
        System::Diffusion(d) => CheckNumbers {
            dx: d.grid.dx(),
            dt: d.dt,
            continuum_dt: d.continuum_dt(),
            dt_max: d.grid.dt_max(d.diffusion),
            lambda: d.lambda(),
            continuum_lambda: Some(d.grid.lambda(d.diffusion, d.continuum_dt())),
            expected_walkers: Some([d.left_density * d.grid.dx(), d.right_density * d.grid.dx()]),
            expected_jumps: None,
        },
        System::Train(t) => CheckNumbers {
            dx: 1.0,
            dt: t.dt,
            continuum_dt: t.continuum_dt(),
            dt_max: t.dt_max(),
            lambda: t.dt * t.rate(),
            continuum_lambda: None,
            expected_walkers: None,
            expected_jumps: Some(t.dt / t.tau * 0.5 * (t.left.passengers + t.right.passengers)),
        },
        System::Exclusion(e) => CheckNumbers {
            dx: e.dx(),
            dt: e.dt,
            continuum_dt: e.dt,
            dt_max: e.dt_max(),
            lambda: e.lambda(),
            continuum_lambda: Some(e.lambda()),
            expected_walkers: Some([e.left_density * e.dx(), e.right_density * e.dx()]),
            expected_jumps: None,
        },
    }
}

/// The text `arsim check` prints.
pub fn check_text(sys: &System) -> String {
    let l = sys.layout();
    let n = check_numbers(sys);
    let mut s = String::new();
    let region = if l.particle_cells.is_empty() {
        "none".to_string()
    } else {
        format!(
            "cells {}..={} (1-based)",
            l.particle_cells.start + 1,
            l.particle_cells.end
        )
    };
    let dt_line = format!(
        "dt         {} (particle step); continuum step {}\n",
        n.dt, n.continuum_dt
    );
    match sys {
        System::Diffusion(d) => {
            s += &format!(
                "model      diffusion, {} cells, length {}\n",
                d.grid.cells, d.grid.length
            );
            s += &format!("dx         {}\n", n.dx);
            s += &dt_line;
            s += &format!(
                "dt_max     {} (explicit stability, lambda = 1/2)\n",
                n.dt_max
            );
            s += &format!(
                "lambda     {} (continuum {})\n",
                n.lambda,
                n.continuum_lambda.unwrap_or(f64::NAN)
            );
            let [left, right] = n.expected_walkers.unwrap_or([f64::NAN; 2]);
            s += &format!(
                "expected   {left} walkers per cell at the left reservoir, {right} at the right\n"
            );
        }
        System::Train(t) => {
            s += &format!("model      train, {} trains (dx = 1)\n", t.trains);
            s += &dt_line;
            s += &format!("dt_max     {} (= tau)\n", n.dt_max);
            s += &format!("lambda     {} (D dt/dx^2 with D = 1/(2 tau))\n", n.lambda);
            s += &format!(
                "platforms  {} passengers at v = {} | {} passengers at v = {}\n",
                t.left.passengers, t.left.velocity, t.right.passengers, t.right.velocity
            );
            s += &format!(
                "expected   {:.1} jump events per particle step per train\n",
                n.expected_jumps.unwrap_or(f64::NAN)
            );
        }
        System::Exclusion(e) => s += &crate::exclusion::check_lines(e),
    }
    s += &format!(
        "methods    particle {:?}, continuum {:?}, scheme {:?}\n",
        l.particle, l.continuum, l.scheme
    );
    s += &format!("particles  {region}\n");
    s += &format!(
        "coupling   {:?}, substeps {}, handshake {}, reservoir {}\n",
        l.coupling,
        l.substeps,
        l.handshake.name(),
        l.reservoir.name()
    );
    s += "config ok\n";
    s
}

/// The `region` column: `particle` or `continuum` per cell.
pub fn regions(sys: &System) -> Vec<&'static str> {
    let r = &sys.layout().particle_cells;
    (0..sys.cells())
        .map(|i| {
            if r.contains(&i) {
                "particle"
            } else {
                "continuum"
            }
        })
        .collect()
}

/// The `x` column: cell centres.
pub fn centres(sys: &System) -> Vec<f64> {
    let dx = sys.dx();
    (0..sys.cells()).map(|i| (i as f64 + 0.5) * dx).collect()
}

/// The rows of a run's profile file: per cell the mean and variance with their batch-means
/// errors (`NaN` with fewer than two batches) and, given the theory's mean and row-major
/// covariance, the theory mean and variance.
pub fn rows_from_stats(
    stats: &ar_core::stats::CovarianceStats,
    theory: Option<(&[f64], &[f64])>,
) -> Vec<Row> {
    let m = stats.dim();
    let total = stats.total();
    (0..m)
        .map(|i| Row {
            mean: (total.mean()[i], stats.batch_error(|b| b.mean()[i])),
            var: (total.cov(i, i), stats.batch_error(|b| b.cov(i, i))),
            theory: theory.map(|(mu, c)| (mu[i], c[i * m + i])),
        })
        .collect()
}

/// The rows of a run's `density.csv` and (train model) `velocity.csv`, with the theory
/// columns where `theory` has them.
pub fn profile_rows(res: &RunResult, theory: Option<&Moments>) -> (Vec<Row>, Option<Vec<Row>>) {
    let drows = rows_from_stats(&res.density, theory.map(|t| (&t.mean[..], &t.cov[..])));
    let vrows = res.velocity.as_ref().map(|v| {
        let vt = theory.and_then(|t| t.velocity.as_ref().map(|v| (&v.mean[..], &v.cov[..])));
        rows_from_stats(v, vt)
    });
    (drows, vrows)
}

/// Largest |z| of the means and of the variances against theory.
fn max_z(rows: &[Row]) -> (f64, f64) {
    let mut zm: f64 = 0.0;
    let mut zv: f64 = 0.0;
    for r in rows {
        if let Some((m, v)) = r.theory {
            if r.mean.1 > 0.0 {
                zm = zm.max(((r.mean.0 - m) / r.mean.1).abs());
            }
            if r.var.1 > 0.0 {
                zv = zv.max(((r.var.0 - v) / r.var.1).abs());
            }
        }
    }
    (zm, zv)
}

fn summed(b: &[MassBalance]) -> (MassBalance, f64) {
    let mut s = MassBalance::default();
    let mut worst: f64 = 0.0;
    for x in b {
        s.add(x);
        worst = worst.max(x.discrepancy().abs());
    }
    (s, worst)
}

fn balance_json(b: &[MassBalance]) -> serde_json::Value {
    let (s, worst) = summed(b);
    json!({
        "initial": s.initial, "final": s.current,
        "left_in": s.left_in, "left_out": s.left_out,
        "right_in": s.right_in, "right_out": s.right_out,
        "interface_to_continuum": s.interface_to_continuum,
        "interface_to_particles": s.interface_to_particles,
        "created": s.created, "destroyed": s.destroyed,
        "discrepancy": s.discrepancy(),
        "max_abs_discrepancy_per_replica": worst,
    })
}

/// The measured covariance of all samples, row-major.
pub fn cov_of(stats: &ar_core::stats::CovarianceStats) -> Vec<f64> {
    stats.total().covariance()
}

/// `structure_factor.csv` of a run: `k,S,S_err[,theory_S]`, `S(k) = phi_k^T C phi_k` on the
/// Dirichlet sine modes (`k = 1..=M`), the error by batch means over batch covariances
/// ([`theory::measured_structure_factor`]).
fn structure_factor_csv(stats: &ar_core::stats::CovarianceStats, theory: Option<&[f64]>) -> String {
    let m = stats.dim();
    let (value, err) = theory::measured_structure_factor(stats);
    let theory = theory.filter(|t| t.len() == m);
    let mut s = String::from("k,S,S_err");
    if theory.is_some() {
        s.push_str(",theory_S");
    }
    s.push('\n');
    for k in 1..=m {
        s.push_str(&format!("{k},{},{}", value[k - 1], err[k - 1]));
        if let Some(t) = theory {
            s.push_str(&format!(",{}", t[k - 1]));
        }
        s.push('\n');
    }
    s
}

/// `spectrum.csv`: `mode,m,omega,S[,S_err][,theory_S]` — the averaged periodogram of each sine
/// mode at `omega = 2 pi m / L` (per continuum step), with its error over segments.
fn spectrum_csv(
    layout: &Spectrum,
    measured: Option<&ar_core::ModeSpectrum>,
    theory: Option<&[f64]>,
) -> String {
    let (modes, freqs, l) = (&layout.modes, &layout.frequencies, &layout.segment);
    let mut s = String::from("mode,m,omega,S");
    if measured.is_some() {
        s.push_str(",S_err");
        if theory.is_some() {
            s.push_str(",theory_S");
        }
    }
    s.push('\n');
    for (km, k) in modes.iter().enumerate() {
        for (fm, m) in freqs.iter().enumerate() {
            let omega = std::f64::consts::TAU * *m as f64 / *l as f64;
            let j = km * freqs.len() + fm;
            match (measured, theory) {
                (Some(sp), th) => {
                    let e = sp.value(km, fm);
                    s.push_str(&format!("{k},{m},{omega},{},{}", e.value, e.err));
                    if let Some(t) = th {
                        s.push_str(&format!(",{}", t[j]));
                    }
                }
                (None, Some(t)) => s.push_str(&format!("{k},{m},{omega},{}", t[j])),
                (None, None) => continue,
            }
            s.push('\n');
        }
    }
    s
}

fn run_files(
    cfg: &Config,
    sys: &System,
    opt: &Plan,
    res: &RunResult,
    th: &Result<Moments, TheoryError>,
    measures: &run::Measures,
    config_file: Option<&str>,
) -> anyhow::Result<Files> {
    let m = sys.cells();
    let x = centres(sys);
    let reg = regions(sys);
    let mut f = Files::default();
    let t = th.as_ref().ok();
    let (drows, vrows) = profile_rows(res, t);
    f.text("density.csv", profile_csv(&x, &reg, &drows, true));
    f.matrix("density_cov", m, &cov_of(&res.density))?;
    if let Some(t) = t {
        f.matrix("density_cov_theory", m, &t.cov)?;
    }
    if let (Some(v), Some(vrows)) = (&res.velocity, &vrows) {
        f.text("velocity.csv", profile_csv(&x, &reg, vrows, true));
        f.matrix("velocity_cov", m, &cov_of(v))?;
        if let Some(tv) = t.and_then(|t| t.velocity.as_ref()) {
            f.matrix("velocity_cov_theory", m, &tv.cov)?;
        }
    }
    f.text(
        "structure_factor.csv",
        structure_factor_csv(&res.density, t.map(|t| &t.structure_factor[..])),
    );
    if let (Some(layout), Some(sp)) = (&opt.spectrum, &res.spectrum) {
        let th = t.and_then(|t| t.spectrum.as_deref());
        f.text("spectrum.csv", spectrum_csv(layout, Some(sp), th));
    }
    if let Some((d, v)) = &res.lagged {
        for (l, k) in d.lags().iter().enumerate() {
            f.matrix(&format!("density_lag{k}"), m, &d.matrix(l))?;
            if let Some(v) = v {
                f.matrix(&format!("velocity_lag{k}"), m, &v.matrix(l))?;
            }
        }
    }
    let agreement = agreement(&drows, vrows.as_deref(), res.density.batches().len());
    let mut summary = run_summary(cfg, sys, opt, res, th, agreement);
    if let Some(c) = config_file {
        summary["config_file"] = json!(c);
    }
    crate::exclusion::outputs(&mut f, &mut summary, sys, measures, t);
    f.text(
        "summary.json",
        serde_json::to_string_pretty(&summary)? + "\n",
    );
    f.text("shard.json", serde_json::to_string(&shard(cfg, opt, res))?);
    Ok(f)
}

/// The mergeable record of a run (`shard.json`).
pub fn shard(cfg: &Config, opt: &Plan, res: &RunResult) -> Shard {
    Shard {
        version: env!("CARGO_PKG_VERSION").into(),
        config: cfg.clone(),
        seed: opt.seed,
        replicas: [opt.replicas.start, opt.replicas.end],
        steps: opt.steps,
        result: res.clone(),
        format: 0,
        digest: String::new(),
    }
    .seal()
}

/// `agreement_with_theory` of a run's summary: the largest |z| of the means and variances
/// of the density rows (and of the velocity rows of the train model).
///
/// With at least 2 batches it also holds them to a threshold: the two-sided Student-t
/// quantile with `batches - 1` degrees of freedom at the family-wise false-positive rate
/// [`ar_core::significance::ALPHA`] over all the means and variances compared, and gives a
/// verdict, `"agrees"` or `"disagrees"` (a disagreement is expected once in a thousand
/// runs of a correct method).
pub fn agreement(drows: &[Row], vrows: Option<&[Row]>, batches: usize) -> serde_json::Value {
    let compared = |rows: &[Row]| 2 * rows.iter().filter(|r| r.theory.is_some()).count();
    let n = compared(drows) + vrows.map_or(0, compared);
    let (dm, dv) = max_z(drows);
    let mut a = json!({ "density": { "max_abs_z_mean": dm, "max_abs_z_var": dv } });
    let mut worst = dm.max(dv);
    if let Some(v) = vrows {
        let (vm, vv) = max_z(v);
        a["velocity"] = json!({ "max_abs_z_mean": vm, "max_abs_z_var": vv });
        worst = worst.max(vm).max(vv);
    }
    if batches >= 2 && n > 0 {
        let alpha = ar_core::significance::ALPHA;
        let t = ar_core::significance::threshold(alpha, n, batches);
        a["threshold"] = json!(t);
        a["false_positive_rate"] = json!(alpha);
        a["comparisons"] = json!(n);
        a["verdict"] = json!(if worst <= t { "agrees" } else { "disagrees" });
    }
    a
}

/// The warnings of a run's health report: what makes its statistics less than they seem.
pub fn warnings(res: &RunResult) -> Vec<String> {
    let mut w = Vec::new();
    if res.negative_events > 0 {
        w.push(format!(
            "{} negative-density events: the continuum's face noise was clamped, the theory's linearity does not hold there",
            res.negative_events
        ));
    }
    if res.invalid_samples > 0 {
        w.push(format!(
            "{} velocity samples skipped (an empty train)",
            res.invalid_samples
        ));
    }
    let batches = res.density.batches().len();
    if batches < 8 {
        w.push(format!(
            "only {batches} batches: the batch-means errors are rough; run more steps"
        ));
    }
    w
}

/// The `summary.json` of a run, given its [`agreement`] with theory.
pub fn run_summary(
    cfg: &Config,
    sys: &System,
    opt: &Plan,
    res: &RunResult,
    th: &Result<Moments, TheoryError>,
    agreement: serde_json::Value,
) -> serde_json::Value {
    json!({
        "version": env!("CARGO_PKG_VERSION"),
        "command": "run",
        "config": cfg,
        "system": sys,
        "seed": opt.seed,
        "replicas": [opt.replicas.start, opt.replicas.end],
        "steps": opt.steps,
        "burn_in": opt.burn_in,
        "sample_every": opt.sample_every,
        "samples": res.density.count(),
        "batches": res.density.batches().len(),
        "wall_seconds": res.wall_seconds,
        "mass_balance": balance_json(&res.balances),
        "negative_density_events": res.negative_events,
        "invalid_velocity_samples": res.invalid_samples,
        "theory": theory_json(th.as_ref()),
        "agreement_with_theory": if th.is_ok() { agreement } else { serde_json::Value::Null },
        "warnings": warnings(res),
    })
}

fn theory_json(th: Result<&Moments, &TheoryError>) -> serde_json::Value {
    match th {
        Ok(t) => {
            json!({ "available": true, "solver": t.solver.to_string(), "relative_residual": t.residual, "note": t.kind.to_string() })
        }
        Err(reason) => json!({ "available": false, "reason": reason.to_string() }),
    }
}

/// The rows of a theory profile file: the mean and the diagonal of the row-major `m x m`
/// covariance `c`, no errors.
pub fn theory_rows(m: usize, mu: &[f64], c: &[f64]) -> Vec<Row> {
    (0..m)
        .map(|i| Row {
            mean: (mu[i], f64::NAN),
            var: (c[i * m + i], f64::NAN),
            theory: None,
        })
        .collect()
}

/// The `summary.json` of `arsim theory`.
pub fn theory_summary(cfg: &Config, sys: &System, th: &Moments) -> serde_json::Value {
    json!({
        "version": env!("CARGO_PKG_VERSION"),
        "command": "theory",
        "config": cfg,
        "system": sys,
        "theory": theory_json(Ok(th)),
    })
}

fn theory_files(cfg: &Config, sys: &System, th: &Moments) -> anyhow::Result<Files> {
    let m = sys.cells();
    let x = centres(sys);
    let reg = regions(sys);
    let mut f = Files::default();
    let rows = |mu: &[f64], c: &[f64]| theory_rows(m, mu, c);
    f.text(
        "density.csv",
        profile_csv(&x, &reg, &rows(&th.mean, &th.cov), false),
    );
    f.matrix("density_cov", m, &th.cov)?;
    if let Some(v) = &th.velocity {
        f.text(
            "velocity.csv",
            profile_csv(&x, &reg, &rows(&v.mean, &v.cov), false),
        );
        f.matrix("velocity_cov", m, &v.cov)?;
    }
    let mut sf = String::from("k,S\n");
    for (k, v) in th.structure_factor.iter().enumerate() {
        sf.push_str(&format!("{},{v}\n", k + 1));
    }
    f.text("structure_factor.csv", sf);
    if let (Ok(Some(layout)), Some(t)) = (cfg.measure.spectrum(m, cfg.time.steps), &th.spectrum) {
        f.text("spectrum.csv", spectrum_csv(&layout, None, Some(t)));
    }
    for l in &th.lags {
        f.matrix(&format!("density_lag{}", l.k), m, &l.density)?;
        if let Some(v) = &l.velocity {
            f.matrix(&format!("velocity_lag{}", l.k), m, v)?;
        }
    }
    let summary = theory_summary(cfg, sys, th);
    f.text(
        "summary.json",
        serde_json::to_string_pretty(&summary).context("summary")? + "\n",
    );
    Ok(f)
}

fn report_run(dir: &Path, res: &RunResult, th: &Result<Moments, TheoryError>) {
    let (b, worst) = summed(&res.balances);
    println!(
        "wrote {} ({} samples in {:.1} s; mass discrepancy {:.3e}, worst replica {:.3e}; {} negative-density events)",
        dir.display(),
        res.density.count(),
        res.wall_seconds,
        b.discrepancy(),
        worst,
        res.negative_events
    );
    match th {
        Ok(t) => println!(
            "theory columns from {} (relative residual {:.2e})",
            t.solver, t.residual
        ),
        Err(r) => println!("no exact theory for this config: {r}"),
    }
    health(dir);
    for w in warnings(res) {
        println!("warning: {w}");
    }
}

/// One line: the run's agreement with theory from its `summary.json`, with the threshold and
/// the verdict.
fn health(dir: &Path) {
    let Ok(text) = std::fs::read_to_string(dir.join("summary.json")) else {
        return;
    };
    let Ok(s) = serde_json::from_str::<serde_json::Value>(&text) else {
        return;
    };
    let a = &s["agreement_with_theory"];
    let (Some(t), Some(v)) = (a["threshold"].as_f64(), a["verdict"].as_str()) else {
        return;
    };
    let d = &a["density"];
    let mut line = format!(
        "agreement with theory: max |z| mean {:.2}, variance {:.2}",
        d["max_abs_z_mean"].as_f64().unwrap_or(f64::NAN),
        d["max_abs_z_var"].as_f64().unwrap_or(f64::NAN)
    );
    if let Some(vel) = a.get("velocity") {
        line += &format!(
            "; velocities {:.2}, {:.2}",
            vel["max_abs_z_mean"].as_f64().unwrap_or(f64::NAN),
            vel["max_abs_z_var"].as_f64().unwrap_or(f64::NAN)
        );
    }
    println!(
        "{line}; threshold {t:.2} (false-positive rate {} over {} comparisons): {v}",
        a["false_positive_rate"], a["comparisons"]
    );
}
