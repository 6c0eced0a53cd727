//! The article's figures, reproduced end to end: `arsim figure fig3|fig6|fig7`, and the
//! dynamic-correlation figure `arsim figure dynamics`.
//!
//! Each figure runs shipped configs (`configs/figures/*.toml`, embedded in the binary with
//! `include_str!` so the command works from any folder; the same files can be run with
//! `arsim run`), overlays theory, and writes PNG, SVG, the plotted numbers as CSV and a
//! JSON summary into the output folder. `quick` runs far fewer steps (each figure in under
//! a minute on two cores in release); the full variant resolves the effects the figures
//! are about.
//!
//! - [`fig3`]: density variance across the open equilibrium system, stochastic and
//!   deterministic hybrids, lattice walkers (exact theory) and Gaussian walkers (the
//!   article's method, against stand-in theories).
//! - [`train`]: Figures 6 and 7, velocity correlations of the train-model hybrids.
//! - [`dynamics`]: two-time correlations of pure particles and the stochastic and
//!   deterministic hybrids against exact theory, `<d rho_i(t + k) d rho_j(t)>` against
//!   `A^k C` (`dynamics`) and the train velocities against `J A^k C J^T`
//!   (`dynamics-train`): two descriptions of one lag figure.
//! - [`morphogen`]: a source reservoir, a wall and degradation: mean,
//!   variance/mean and a covariance row of pure particles and both hybrids.
//! - [`periodic`]: a particle patch in a periodic domain: variance/mean of lattice and
//!   Gaussian walkers with either continuum.
//! - [`tasep`]: the open TASEP's profile and current, particles and the stochastic
//!   exclusion hybrid, against the DEHP matrix product.
//! - [`shock`]: the variance of an ASEP shock's position against `D_s t`, particles and
//!   both exclusion hybrids.

pub mod bounds;
pub mod dynamics;
mod exclusion_run;
pub mod fig3;
mod lagged;
pub mod morphogen;
pub mod periodic;
pub mod shock;
pub mod tasep;
pub mod train;

use crate::config::{self, Config, ConfigError, System};
use crate::run::{self, RunResult};
use anyhow::Context;
use ar_driver::Plan;
use std::path::Path;

/// The figures [`figure`] draws; on the command line by their kebab-case names (`fig3`,
/// `dynamics-train`, ...).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Figure {
    /// The article's Figure 3: density variance of the open equilibrium system.
    Fig3,
    /// The article's Figure 6: train velocity correlations, stochastic hybrid.
    Fig6,
    /// The article's Figure 7: train velocity correlations, deterministic hybrid.
    Fig7,
    /// Two-time density correlations against `A^k C`.
    Dynamics,
    /// Two-time velocity correlations of the train model.
    DynamicsTrain,
    /// A source reservoir, a wall and degradation.
    Morphogen,
    /// A particle patch in a periodic domain.
    Periodic,
    /// The open TASEP's profile and current against the exact DEHP solution.
    Tasep,
    /// An ASEP shock's position variance against `D_s t`.
    Shock,
}

impl Figure {
    /// The name on the command line and in the output's file names.
    pub fn name(self) -> &'static str {
        match self {
            Figure::Fig3 => "fig3",
            Figure::Fig6 => "fig6",
            Figure::Fig7 => "fig7",
            Figure::Dynamics => "dynamics",
            Figure::DynamicsTrain => "dynamics-train",
            Figure::Morphogen => "morphogen",
            Figure::Periodic => "periodic",
            Figure::Tasep => "tasep",
            Figure::Shock => "shock",
        }
    }

    /// Every figure, in the order of `arsim figure --help`.
    pub fn all() -> &'static [Figure] {
        use clap::ValueEnum;
        Figure::value_variants()
    }
}

impl std::str::FromStr for Figure {
    type Err = ConfigError;

    fn from_str(s: &str) -> Result<Self, ConfigError> {
        Figure::all()
            .iter()
            .copied()
            .find(|f| f.name() == s)
            .ok_or_else(|| {
                let names: Vec<_> = Figure::all().iter().map(|f| f.name()).collect();
                ConfigError(format!(
                    "unknown figure {s:?}: expected one of {}",
                    names.join(", ")
                ))
            })
    }
}

/// A shipped config: its file name under `configs/figures/`, its text (embedded at build
/// time) and the measured steps of the `--quick` variant.
#[derive(Debug, Clone, Copy)]
pub struct Shipped {
    /// File name under `configs/figures/`.
    pub file: &'static str,
    /// The file's contents.
    pub text: &'static str,
    /// `time.steps` of the quick variant (the full variant uses the file's own).
    pub quick_steps: u64,
}

macro_rules! shipped {
    ($file:literal, $quick:expr) => {
        Shipped {
            file: $file,
            text: include_str!(concat!("../../../../configs/figures/", $file)),
            quick_steps: $quick,
        }
    };
}
pub(crate) use shipped;

/// Every shipped figure config.
pub fn shipped_configs() -> Vec<Shipped> {
    let mut v = fig3::configs().to_vec();
    v.extend_from_slice(&train::configs());
    v.extend_from_slice(&dynamics::configs());
    v.extend_from_slice(&dynamics::train_configs());
    v.extend_from_slice(&morphogen::configs());
    v.extend_from_slice(&periodic::configs());
    v.extend_from_slice(&tasep::configs());
    v.extend_from_slice(&shock::configs());
    v
}

impl Shipped {
    /// Parse and resolve the embedded config.
    ///
    /// # Errors
    /// A [`config::ConfigError`] (only if the shipped file is broken).
    pub fn load(&self) -> anyhow::Result<(Config, System)> {
        let cfg =
            config::parse(self.text).with_context(|| format!("shipped config {}", self.file))?;
        let sys = cfg
            .resolve()
            .with_context(|| format!("shipped config {}", self.file))?;
        Ok((cfg, sys))
    }

    /// The run plan of the quick or full variant.
    pub fn options(&self, cfg: &Config, sys: &System, quick: bool) -> Plan {
        Plan {
            seed: cfg.run.seed,
            replicas: 0..cfg.run.replicas,
            threads: 0,
            steps: if quick {
                self.quick_steps.min(cfg.time.steps)
            } else {
                cfg.time.steps
            },
            burn_in: cfg.time.burn_in,
            sample_every: cfg.time.sample_every,
            batches: run::BATCHES,
            lags: vec![],
            spectrum: None,
            velocities: run::has_velocities(sys),
        }
    }

    /// Load, run and report one line on stdout.
    ///
    /// # Errors
    /// A broken shipped config or a run failure.
    pub fn run(&self, quick: bool) -> anyhow::Result<Ran> {
        let (cfg, sys) = self.load()?;
        let opt = self.options(&cfg, &sys, quick);
        let res = run::run(&sys, &opt).with_context(|| format!("running {}", self.file))?;
        announce(self.file, &opt, &res);
        Ok(Ran {
            shipped: *self,
            cfg,
            sys,
            opt,
            res,
        })
    }
}

/// A finished run of a shipped config.
#[derive(Debug)]
pub struct Ran {
    /// Which config.
    pub shipped: Shipped,
    /// Its parsed config.
    pub cfg: Config,
    /// Its resolved system.
    pub sys: System,
    /// The plan it ran with.
    pub opt: Plan,
    /// The statistics.
    pub res: RunResult,
}

impl Ran {
    /// A JSON record of the run for a figure's summary.
    pub fn json(&self) -> serde_json::Value {
        serde_json::json!({
            "config": format!("configs/figures/{}", self.shipped.file),
            "seed": self.opt.seed,
            "replicas": self.opt.replicas.end - self.opt.replicas.start,
            "steps": self.opt.steps,
            "burn_in": self.opt.burn_in,
            "sample_every": self.opt.sample_every,
            "samples": self.res.density.count(),
            "batches": self.res.density.batches().len(),
            "wall_seconds": self.res.wall_seconds,
            "negative_density_events": self.res.negative_events,
        })
    }
}

/// Produce figure `name` (`fig3`, `fig6`, `fig7` or `dynamics`) into `out` (created if needed).
/// `quick` runs a short variant (under a minute each on two cores in release).
///
/// Files written, all computed before the first is written:
/// - `fig3`: `fig3_lattice.{png,svg}`, `fig3_gaussian.{png,svg}`, one CSV per panel
///   (`fig3_<walkers>_<hybrid>.csv`: `cell,x,region,var_norm,var_norm_err,theory_norm`...)
///   and `fig3_summary.json`;
/// - `fig6`, `fig7`: see [`train`];
/// - `dynamics`, `dynamics-train`: `STEM.{png,svg}`, `STEM.csv`, `STEM_theory.csv` and
///   `STEM_summary.json` with `STEM` = `dynamics` or `dynamics_train`, see [`dynamics`];
/// - `morphogen`, `periodic`: `NAME.{png,svg}`, one CSV per run and `NAME_summary.json`,
///   see [`morphogen`] and [`periodic`];
/// - `tasep`, `shock`: `NAME.{png,svg}`, `NAME.csv` and `NAME_summary.json`, see
///   [`tasep`] and [`shock`].
///
/// # Errors
/// A run or write failure (an unknown name is refused earlier, by clap or by
/// [`Figure`]'s `FromStr`, with a [`ConfigError`] that lists the known ones).
pub fn figure(which: Figure, out: &Path, quick: bool) -> anyhow::Result<()> {
    let name = which.name();
    let start = std::time::Instant::now();
    println!("{name}: {} variant", if quick { "quick" } else { "full" });
    // Everything is drawn in a staging folder and moved in at the end, the summary last: a
    // failed or interrupted figure leaves the folder as it was.
    let staging = crate::run_dir::Staging::create(out)?;
    let dir = staging.path();
    match which {
        Figure::Fig3 => fig3::fig3(dir, quick)?,
        Figure::Fig6 => train::fig6(dir, quick)?,
        Figure::Fig7 => train::fig7(dir, quick)?,
        Figure::Dynamics => dynamics::dynamics(dir, quick)?,
        Figure::DynamicsTrain => dynamics::dynamics_train(dir, quick)?,
        Figure::Morphogen => morphogen::morphogen(dir, quick)?,
        Figure::Periodic => periodic::periodic(dir, quick)?,
        Figure::Tasep => tasep::tasep(dir, quick)?,
        Figure::Shock => shock::shock(dir, quick)?,
    }
    staging.move_into(out, |n| n.ends_with("summary.json"))?;
    println!(
        "{name}: written to {} in {:.1} s",
        out.display(),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}

/// The line a figure prints for each of its runs.
pub(crate) fn announce(file: &str, opt: &ar_driver::Plan, res: &run::RunResult) {
    println!(
        "  {file}: {} steps x {} replicas, {} samples, {:.1} s",
        opt.steps,
        opt.replicas.end - opt.replicas.start,
        res.density.count(),
        res.wall_seconds
    );
}
