//! The command line: `arsim`'s subcommands and their options (clap). What each command
//! does is in [`crate::commands`].

use crate::figure::Figure;
use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;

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
    Run(RunArgs),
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
        /// Which figure.
        name: Figure,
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

/// The options of `arsim run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// Config file (TOML); not needed with --resume.
    #[arg(required_unless_present = "resume")]
    pub config: Option<PathBuf>,
    /// Continue the interrupted or killed run in this output folder, bit-identically.
    #[arg(long, conflicts_with_all = ["config", "seed", "steps", "replicas", "out", "checkpoint_every"])]
    pub resume: Option<PathBuf>,
    /// Save every replica's state every this many continuum steps (default: every 60 s
    /// of wall time, under 1 % of the run).
    #[arg(long)]
    pub checkpoint_every: Option<u64>,
    /// Output folder (default `out/CONFIG_STEM`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Master seed (overrides run.seed).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Measured steps per replica (overrides time.steps).
    #[arg(long)]
    pub steps: Option<u64>,
    /// Replicas: N (meaning 0..N) or a half-open slice A..B (overrides run.replicas).
    #[arg(long)]
    pub replicas: Option<String>,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Remove the files of an earlier run in the output folder first (results, plots,
    /// checkpoint; other files are kept).
    #[arg(long, conflicts_with = "resume")]
    pub force: bool,
}
