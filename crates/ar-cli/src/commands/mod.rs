//! What each subcommand does, one file per command; [`dispatch`] only routes. The options
//! are in [`crate::cli`].

pub mod check;
pub mod run;
pub mod theory;

use crate::cli::{Cli, Command};
use std::path::{Path, PathBuf};

/// A run stopped by SIGINT or SIGTERM after every replica saved its state: the binary
/// prints the message and exits with `code` (130 or 143), not with an error's 1 or 2.
#[derive(Debug)]
pub struct Interrupted {
    /// The exit code: 128 plus the signal number.
    pub code: i32,
    /// What was saved and how to continue.
    pub message: String,
}

impl std::fmt::Display for Interrupted {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Interrupted {}

/// Run a parsed command line.
///
/// # Errors
/// A [`crate::config::ConfigError`] for invalid input (exit code 2), [`Interrupted`] after
/// a signal, anything else for run-time failures (exit code 1).
pub fn dispatch(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Run(args) => run::run(args),
        Command::Merge { shards, out, force } => run::merge(&shards, &out, force),
        Command::Theory { config, out, force } => theory::theory(&config, out, force),
        Command::Check { config } => check::check(&config),
        Command::Figure { name, out, quick } => {
            let dir = out.unwrap_or_else(|| PathBuf::from("out").join(name.name()));
            crate::figure::figure(name, &dir, quick)?;
            println!("figure {} written to {}", name.name(), dir.display());
            Ok(())
        }
        Command::Plot { dir } => {
            ar_plot::plot_run(&dir)?;
            println!("plots written to {}", dir.display());
            Ok(())
        }
        Command::Advise {
            config,
            vary,
            tolerance,
            out,
        } => crate::advise::command(&config, &vary, tolerance, out),
    }
}

/// `out/STEM` plus `suffix` for a config file `STEM.toml`.
pub(crate) fn default_out(config: &Path, suffix: &str) -> PathBuf {
    let stem = config.file_stem().and_then(|s| s.to_str()).unwrap_or("run");
    PathBuf::from("out").join(format!("{stem}{suffix}"))
}
