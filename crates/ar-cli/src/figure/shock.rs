//! `arsim figure shock`: a shock in the ASEP (`p = 1`, `q = 1/16`, Bernoulli step
//! `0.2 | 0.8` at the centre of 512 sites), where the shock is a random walk at all times
//! (Belitsky–Schütz) with `Var X(t) = D_s t`, `D_s = 0.5` (Ferrari–Fontes). Three runs:
//! pure particles, the stochastic hybrid and the deterministic hybrid (particles in cells
//! 13..20 around the shock, the exclusion PDE elsewhere).
//!
//! - (a) `Var X(t)` over the replicas with its error, and the exact line `D_s t`;
//! - (b) the mean displacement `<X(t) - X(0)>` (zero drift exactly).
//!
//! The deterministic hybrid misses the current fluctuations its continuum would carry in
//! from the reservoirs, which are half of what moves the shock: its `Var X(t) / t` falls
//! well below `D_s`. Writes `shock.{png,svg}`, `shock.csv`
//! (`time,<run>_mean,<run>_var,<run>_var_err` for each run) and `shock_summary.json`
//! (per run `"shock_diffusion": {mean, err, exact}`).

use super::exclusion_run::Measured;
use super::{shipped, Shipped};
use crate::output::write_atomic;
use anyhow::{anyhow, Context};
use ar_core::system::System;
use ar_plot::draw::{
    Figure, Panel, Series, Style, XyPanel, C_MEASURED, C_MEASURED2, C_REFERENCE, C_THEORY,
};
use serde_json::json;
use std::path::Path;

const PARTICLES: Shipped = shipped!("shock-particles.toml", 1_000);
const HYBRID: Shipped = shipped!("shock-hybrid.toml", 1_000);
const DETERMINISTIC: Shipped = shipped!("shock-deterministic.toml", 1_000);

/// Replicas of the quick variant.
const QUICK_REPLICAS: u64 = 200;

/// The shipped configs of the shock figure.
pub fn configs() -> [Shipped; 3] {
    [PARTICLES, HYBRID, DETERMINISTIC]
}

/// Run the shock figure and write its files into `out` (see [`super::figure`]).
///
/// # Errors
/// A run or write failure.
pub fn shock(out: &Path, quick: bool) -> anyhow::Result<()> {
    let runs = [
        (
            "particles",
            Measured::run(PARTICLES, quick, Some(QUICK_REPLICAS))?,
        ),
        (
            "stochastic_hybrid",
            Measured::run(HYBRID, quick, Some(QUICK_REPLICAS))?,
        ),
        (
            "deterministic_hybrid",
            Measured::run(DETERMINISTIC, quick, Some(QUICK_REPLICAS))?,
        ),
    ];
    let System::Exclusion(e) = &runs[0].1.sys else {
        return Err(anyhow!("the shock figure's configs are exclusion configs"));
    };
    let d_s = ar_theory::exclusion::shock_diffusion(
        e.right_rate,
        e.left_rate,
        e.left_density,
        e.right_density,
    );
    let mut rows = Vec::new();
    for (key, r) in &runs {
        let t = r
            .measures
            .as_ref()
            .and_then(|(_, s)| s.as_ref())
            .ok_or_else(|| anyhow!("{key}: no shock tracker"))?;
        rows.push(t.rows());
    }
    let n = rows[0].len();
    let time: Vec<f64> = rows[0].iter().map(|r| r.time).collect();
    let mut csv = String::from("time");
    for (key, _) in &runs {
        csv += &format!(",{key}_mean,{key}_var,{key}_var_err");
    }
    csv.push('\n');
    for k in 0..n {
        csv += &format!("{}", time[k]);
        for r in &rows {
            csv += &format!(",{},{},{}", r[k].mean, r[k].var, r[k].var_err);
        }
        csv.push('\n');
    }
    // Every tenth point as markers, so the error bars stay readable.
    let thin = |v: Vec<f64>| -> Vec<f64> {
        v.into_iter()
            .enumerate()
            .map(|(k, x)| {
                if (k + 1) % (n / 20).max(1) == 0 {
                    x
                } else {
                    f64::NAN
                }
            })
            .collect()
    };
    let colors = [C_MEASURED, C_MEASURED2, C_REFERENCE];
    let mut var_series = vec![Series::new(
        format!("exact D_s t, D_s = {d_s:.3}"),
        time.clone(),
        time.iter().map(|t| d_s * t).collect(),
        Style::Line,
        C_THEORY,
    )];
    let mut mean_series = vec![Series::new(
        "exact: no drift",
        time.clone(),
        vec![0.0; n],
        Style::Line,
        C_THEORY,
    )];
    for (((key, _), r), c) in runs.iter().zip(&rows).zip(colors) {
        let label = key.replace('_', " ");
        var_series.push(
            Series::new(
                label.clone(),
                time.clone(),
                thin(r.iter().map(|x| x.var).collect()),
                Style::Points,
                c,
            )
            .with_err(r.iter().map(|x| x.var_err).collect()),
        );
        mean_series.push(Series::new(
            label,
            time.clone(),
            r.iter().map(|x| x.mean).collect(),
            Style::Dashed,
            c,
        ));
    }
    let variant = if quick { "quick" } else { "full" };
    let panel = |title: &str, y: &str, series| {
        Panel::Xy(XyPanel {
            title: title.into(),
            x_label: "t".into(),
            y_label: y.into(),
            series,
            vlines: vec![],
            hlines: vec![],
            x_range: None,
            y_range: None,
        })
    };
    let mut fig = Figure::new(
        Some(format!(
            "ASEP shock, p = 1, q = 1/16, 0.2 | 0.8, 512 sites ({variant} run)"
        )),
        2,
        vec![
            panel("(a) variance of the shock position", "Var X(t)", var_series),
            panel("(b) mean displacement", "⟨X(t) - X(0)⟩", mean_series),
        ],
    );
    fig.panel_size = (640, 480);
    let mut summary =
        json!({ "figure": "shock", "variant": variant, "exact_shock_diffusion": d_s, "runs": {} });
    for ((key, r), rw) in runs.iter().zip(&rows) {
        let last = rw.last().copied();
        let (m, err) = last.map_or((f64::NAN, f64::NAN), |l| {
            (l.var / l.time, l.var_err / l.time)
        });
        summary["runs"][*key] = json!({
            "run": r.json(),
            "shock_diffusion": { "mean": m, "err": err, "exact": d_s },
            "final_mean_displacement": last.map(|l| l.mean),
        });
    }
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    write_atomic(&out.join("shock.csv"), csv.as_bytes())?;
    fig.save(out, "shock")?;
    write_atomic(
        &out.join("shock_summary.json"),
        (serde_json::to_string_pretty(&summary)? + "\n").as_bytes(),
    )?;
    for (key, _) in &runs {
        let d = &summary["runs"][*key]["shock_diffusion"];
        println!(
            "  {key:<22} Var X(T)/T = {:.4} +- {:.4} (exact D_s = {d_s:.4})",
            d["mean"].as_f64().unwrap_or(f64::NAN),
            d["err"].as_f64().unwrap_or(f64::NAN),
        );
    }
    Ok(())
}
