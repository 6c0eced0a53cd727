//! `arsim theory`: the exact stationary moments of a config, written as a run folder's files.

use super::default_out;
use crate::config::{Config, ConfigError, System};
use crate::output::{profile_csv, Files, Row};
use crate::plan::load;
use crate::results::{centres, lags_csv, regions, spectrum_csv, theory_json};
use crate::run_dir::{Claim, RunDir};
use crate::theory::{self, Moments};
use anyhow::Context;
use serde_json::json;
use std::path::{Path, PathBuf};

/// `arsim theory`.
///
/// # Errors
/// [`ConfigError`] for invalid input or a config without exact theory.
pub fn theory(config: &Path, out: Option<PathBuf>, force: bool) -> anyhow::Result<()> {
    let (cfg, sys) = load(config)?;
    crate::limits::check_theory(&sys, cfg.measure.lags.len())?;
    let spectrum = cfg
        .measure
        .spectrum(sys.cells(), cfg.time.steps)
        .ok()
        .flatten();
    let dir = out.unwrap_or_else(|| default_out(config, "-theory"));
    let owner = RunDir::claim(&dir, Claim::Fresh { force })?;
    let th = theory::exact_with(&sys, &cfg.measure.lags, spectrum.as_ref(), 0)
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
        f.text(
            "spectrum.csv",
            spectrum_csv(&layout, sys.step_time(), None, Some(t)),
        );
    }
    for l in &th.lags {
        f.matrix(&format!("density_lag{}", l.k), m, &l.density)?;
        if let Some(v) = &l.velocity {
            f.matrix(&format!("velocity_lag{}", l.k), m, v)?;
        }
    }
    if !th.lags.is_empty() {
        let ks: Vec<usize> = th.lags.iter().map(|l| l.k).collect();
        f.text("lags.csv", lags_csv(&ks, sys.step_time()));
    }
    let summary = theory_summary(cfg, sys, th);
    f.text(
        "summary.json",
        serde_json::to_string_pretty(&summary).context("summary")? + "\n",
    );
    Ok(f)
}
