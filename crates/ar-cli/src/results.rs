//! The result set of a run (`arsim run`, `arsim merge`): profile rows with errors, the
//! agreement with theory and its verdict, warnings, `summary.json` and the files.

use crate::config::{Config, System};
use crate::output::{profile_csv, Files, Row};
use crate::run::{self, RunResult};
use crate::shard::shard;
use crate::theory::{self, Moments, TheoryError};
use ar_coupling::MassBalance;
use ar_driver::{Plan, SpectrumLayout};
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

/// The rows of a run's `density.csv` and (train model) `velocity.csv`, with the theory
/// columns where `theory` has them.
pub fn profile_rows(res: &RunResult, theory: Option<&Moments>) -> (Vec<Row>, Option<Vec<Row>>) {
    let drows = ar_driver::health::rows(&res.density, theory.map(|t| (&t.mean[..], &t.cov[..])));
    let vrows = res.velocity.as_ref().map(|v| {
        let vt = theory.and_then(|t| t.velocity.as_ref().map(|v| (&v.mean[..], &v.cov[..])));
        ar_driver::health::rows(v, vt)
    });
    (drows, vrows)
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

/// `spectrum.csv`: `mode,m,omega,omega_time,S[,S_err][,theory_S]` — the averaged periodogram
/// of each sine mode at `omega = 2 pi m / L` per step of the run, `omega_time` the same
/// angular frequency per unit of the model's time (`omega / step_time`), with its error
/// over segments.
pub(crate) fn spectrum_csv(
    layout: &SpectrumLayout,
    step_time: f64,
    measured: Option<&ar_core::ModeSpectrum>,
    theory: Option<&[f64]>,
) -> String {
    let (modes, freqs, l) = (&layout.modes, &layout.frequencies, &layout.segment);
    let mut s = String::from("mode,m,omega,omega_time,S");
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
            let omega_time = omega / step_time;
            let j = km * freqs.len() + fm;
            match (measured, theory) {
                (Some(sp), th) => {
                    let e = sp.value(km, fm);
                    s.push_str(&format!(
                        "{k},{m},{omega},{omega_time},{},{}",
                        e.value, e.err
                    ));
                    if let Some(t) = th {
                        s.push_str(&format!(",{}", t[j]));
                    }
                }
                (None, Some(t)) => s.push_str(&format!("{k},{m},{omega},{omega_time},{}", t[j])),
                (None, None) => continue,
            }
            s.push('\n');
        }
    }
    s
}

/// `lags.csv`: `lag,time` — each lag of the `*_lag{k}` files in steps of the run and in the
/// model's time.
pub(crate) fn lags_csv(lags: &[usize], step_time: f64) -> String {
    let mut s = String::from("lag,time\n");
    for &k in lags {
        s.push_str(&format!("{k},{}\n", k as f64 * step_time));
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
    f.matrix("density_cov_err", m, &res.density.covariance_errors())?;
    if let Some(t) = t {
        f.matrix("density_cov_theory", m, &t.cov)?;
    }
    if let (Some(v), Some(vrows)) = (&res.velocity, &vrows) {
        f.text("velocity.csv", profile_csv(&x, &reg, vrows, true));
        f.matrix("velocity_cov", m, &cov_of(v))?;
        f.matrix("velocity_cov_err", m, &v.covariance_errors())?;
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
        f.text(
            "spectrum.csv",
            spectrum_csv(layout, sys.step_time(), Some(sp), th),
        );
    }
    if let Some((d, v)) = &res.lagged {
        for (l, k) in d.lags().iter().enumerate() {
            f.matrix(&format!("density_lag{k}"), m, &d.matrix(l))?;
            f.matrix(&format!("density_lag{k}_err"), m, &d.matrix_errors(l))?;
            if let Some(v) = v {
                f.matrix(&format!("velocity_lag{k}"), m, &v.matrix(l))?;
                f.matrix(&format!("velocity_lag{k}_err"), m, &v.matrix_errors(l))?;
            }
        }
        f.text("lags.csv", lags_csv(d.lags(), sys.step_time()));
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
    f.0.extend(shard(cfg, opt, res).files());
    Ok(f)
}

/// `agreement_with_theory` of a run's summary: [`ar_driver::health::agreement`] of the
/// density rows (and the velocity rows of the train model) as JSON.
pub fn agreement(drows: &[Row], vrows: Option<&[Row]>, batches: usize) -> serde_json::Value {
    let a = ar_driver::health::agreement(drows, vrows, batches);
    let z =
        |z: ar_driver::health::MaxZ| json!({ "max_abs_z_mean": z.mean, "max_abs_z_var": z.var });
    let mut j = json!({ "density": z(a.density) });
    if let Some(v) = a.velocity {
        j["velocity"] = z(v);
    }
    if let Some(v) = a.verdict {
        j["threshold"] = json!(v.threshold);
        j["false_positive_rate"] = json!(v.false_positive_rate);
        j["comparisons"] = json!(v.comparisons);
        j["verdict"] = json!(if v.agrees { "agrees" } else { "disagrees" });
    }
    j
}

/// The warnings of a run's health report ([`ar_driver::health::warnings`]), with the
/// system's slowest relaxation time where the theory knows it.
pub fn warnings(sys: &System, opt: &Plan, res: &RunResult) -> Vec<String> {
    ar_driver::health::warnings(res, opt.steps, theory::relaxation_steps(sys))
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
        "warnings": warnings(sys, opt, res),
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
}

/// From the run's `summary.json`: one line of agreement with theory, with the threshold and
/// the verdict, and one line per warning.
fn health(dir: &Path) {
    let Ok(text) = std::fs::read_to_string(dir.join("summary.json")) else {
        return;
    };
    let Ok(s) = serde_json::from_str::<serde_json::Value>(&text) else {
        return;
    };
    if let Some(line) = agreement_line(&s["agreement_with_theory"]) {
        println!("{line}");
    }
    for w in s["warnings"].as_array().into_iter().flatten() {
        if let Some(w) = w.as_str() {
            println!("warning: {w}");
        }
    }
}

fn agreement_line(a: &serde_json::Value) -> Option<String> {
    let (t, v) = (a["threshold"].as_f64()?, a["verdict"].as_str()?);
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
    Some(format!(
        "{line}; threshold {t:.2} (false-positive rate {} over {} comparisons): {v}",
        a["false_positive_rate"], a["comparisons"]
    ))
}
