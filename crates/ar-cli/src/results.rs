//! The result set of a run (`arsim run`, `arsim merge`): profile rows with errors, the
//! agreement with theory and its verdict, warnings, `summary.json` and the files.

use crate::config::{Config, System};
use crate::output::{profile_csv, Files, Row};
use crate::run::{self, RunResult};
use crate::shard::shard;
use crate::theory::{self, Moments, TheoryError};
use ar_coupling::MassBalance;
use ar_driver::{Plan, Spectrum};
use serde_json::json;
use std::path::Path;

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
pub(crate) fn spectrum_csv(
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

/// Every file of a run's result set, `summary.json` and `shard.json` included.
pub(crate) fn run_files(
    cfg: &Config,
    sys: &System,
    opt: &Plan,
    res: &RunResult,
    th: &Result<Moments, TheoryError>,
    measures: &run::Measures,
) -> anyhow::Result<Files> {
    let m = sys.cells();
    let x = centres(sys);
    let reg = regions(sys);
    let mut f = Files::default();
    let t = th.as_ref().ok();
    let (drows, vrows) = profile_rows(res, t);
    f.text("density.csv", profile_csv(&x, &reg, &drows, true));
    f.matrix("density_cov", m, &cov_of(&res.density))?;
    if let (Some(v), Some(vrows)) = (&res.velocity, &vrows) {
        f.text("velocity.csv", profile_csv(&x, &reg, vrows, true));
        f.matrix("velocity_cov", m, &cov_of(v))?;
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
    crate::exclusion::outputs(&mut f, &mut summary, sys, measures, t);
    f.text(
        "summary.json",
        serde_json::to_string_pretty(&summary)? + "\n",
    );
    f.0.extend(shard(cfg, opt, res).files());
    Ok(f)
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

/// The `theory` entry of a summary.
pub(crate) fn theory_json(th: Result<&Moments, &TheoryError>) -> serde_json::Value {
    match th {
        Ok(t) => {
            json!({ "available": true, "solver": t.solver.to_string(), "relative_residual": t.residual, "note": t.kind.to_string() })
        }
        Err(reason) => json!({ "available": false, "reason": reason.to_string() }),
    }
}

/// What a finished run prints: where it wrote, the mass balance, the theory, the health
/// line and the warnings.
pub(crate) fn report_run(dir: &Path, res: &RunResult, th: &Result<Moments, TheoryError>) {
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
