//! `arsim run` and `arsim merge`: a run folder of statistics, theory columns and plots.

use super::{default_out, Interrupted};
use crate::checkpoint::{Meta, CHECKPOINT, CHECKPOINT_FORMAT};
use crate::cli::RunArgs;
use crate::config::ConfigError;
use crate::plan::{load, parse_replicas, run_plan, RunOverrides};
use crate::results::{report_run, run_files};
use crate::run::{self, Outcome};
use crate::run_dir::{Claim, RunDir};
use crate::shard::merge_shards;
use crate::theory;
use anyhow::Context;
use ar_driver::Checkpoints;
use std::path::{Path, PathBuf};

/// `arsim run`: a fresh run into an empty or forced folder, or `--resume` of a saved one.
///
/// # Errors
/// [`ConfigError`] for invalid input, [`Interrupted`] after SIGINT/SIGTERM (the state is
/// saved), anything else for run-time failures.
pub fn run(args: RunArgs) -> anyhow::Result<()> {
    let RunArgs {
        config,
        resume,
        checkpoint_every,
        out,
        seed,
        steps,
        replicas,
        threads,
        force,
    } = args;
    let (meta, sys, opt, dir, mut owner) = match resume {
        Some(dir) => {
            let owner = RunDir::claim(&dir, Claim::Resume)?;
            let meta = Meta::load(&dir)?;
            crate::checkpoint::verify_states(&meta, &dir)?;
            let sys = meta.config.resolve()?;
            let opt = meta.options(&sys, threads);
            (meta, sys, opt, dir, owner)
        }
        None => {
            let config = config.expect("clap requires CONFIG without --resume");
            let (cfg, sys) = load(&config)?;
            let replicas = replicas.as_deref().map(parse_replicas).transpose()?;
            if checkpoint_every == Some(0) {
                return Err(ConfigError("--checkpoint-every 0 must be at least 1".into()).into());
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
                run_id: crate::checkpoint::fresh_run_id(&cfg, opt.seed, replicas, opt.steps),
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
    let signals = run::Signals::install().context("installing the SIGINT/SIGTERM handlers")?;
    // The theory is computed meanwhile; an interrupt waits for neither.
    let pending = theory::Pending::start(&sys, &opt.lags, opt.spectrum.as_ref(), opt.threads);
    let interrupted = |owner: &mut RunDir, what: String| -> anyhow::Error {
        owner.release();
        Interrupted {
            code: signals.exit_code(),
            message: format!(
                "interrupted {what}; state saved in {}; continue with `arsim run --resume {}`",
                ck_dir.display(),
                dir.display()
            ),
        }
        .into()
    };
    let (res, measures) = match run::run_with(&sys, &opt, Some(ck), Some(signals.flag.clone()))? {
        Outcome::Done(res, measures) => (res, measures),
        Outcome::Interrupted => return Err(interrupted(&mut owner, "during the run".into())),
    };
    let Some(th) = pending.wait(&signals.flag) else {
        let what = "while the theory was computed (every replica had finished)";
        return Err(interrupted(&mut owner, what.into()));
    };
    let name = meta.config_file.as_deref();
    let files = run_files(&cfg, &sys, &opt, &res, &th, &measures, name)?;
    owner.publish(&files, |d| {
        ar_plot::plot_run(d).context("drawing the plots")
    })?;
    // The results are in place: the saved states are no longer needed.
    std::fs::remove_dir_all(&ck_dir).with_context(|| format!("removing {}", ck_dir.display()))?;
    report_run(&dir, &res, &th);
    Ok(())
}

/// `arsim merge`: the statistics of shard folders over disjoint replica slices, merged into
/// exactly those of one run over the whole range.
///
/// # Errors
/// [`ConfigError`] for shards that do not fit together, anything else for I/O failures.
pub fn merge(shards: &[PathBuf], out: &Path, force: bool) -> anyhow::Result<()> {
    crate::shard::check_merge_folders(shards, out)?;
    let (shard, sys) = merge_shards(shards)?;
    let owner = RunDir::claim(out, Claim::Fresh { force })?;
    let cfg = &shard.config;
    let opt = Meta::of_shard(&shard).options(&sys, 1);
    let th = theory::exact_with(&sys, &opt.lags, opt.spectrum.as_ref(), 0);
    let files = run_files(cfg, &sys, &opt, &shard.result, &th, &None, None)?;
    owner.publish(&files, |d| {
        ar_plot::plot_run(d).context("drawing the plots")
    })?;
    report_run(out, &shard.result, &th);
    Ok(())
}
