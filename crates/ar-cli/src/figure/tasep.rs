//! `arsim figure tasep`: the open TASEP (`p = 1`, `q = 0`, reservoirs `0.3 | 0.3`, the
//! low-density phase) of 16 cells of 16 sites, pure particles and the stochastic hybrid
//! (particles in cells 7..10), against the exact DEHP profile and current of the 256-site
//! chain.
//!
//! - (a) mean occupation per cell, measured, with the DEHP profile lumped into cells;
//! - (b) variance of the cell occupation times `S`, with the Bernoulli value
//!   `u (1 - u)` of the DEHP mean as a reference line (TASEP has no closed covariance).
//!
//! Writes `tasep.{png,svg}`, `tasep.csv`
//! (`cell,x,exact_mean,particles_mean,particles_mean_err,particles_var,particles_var_err,hybrid_mean,...`)
//! and `tasep_summary.json` (both runs, the currents through the middle face with their
//! errors and the exact `J`).

use super::exclusion_run::Measured;
use super::{shipped, Shipped};
use crate::output::write_atomic;
use anyhow::Context;
use ar_plot::draw::{Figure, Panel, Series, Style, XyPanel, C_MEASURED, C_MEASURED2, C_THEORY};
use serde_json::json;
use std::path::Path;

const PARTICLES: Shipped = shipped!("tasep-particles.toml", 20_000);
const HYBRID: Shipped = shipped!("tasep-hybrid.toml", 20_000);

/// The shipped configs of the TASEP figure.
pub fn configs() -> [Shipped; 2] {
    [PARTICLES, HYBRID]
}

/// Run the TASEP figure and write its files into `out` (see [`super::figure`]).
///
/// # Errors
/// A run, theory or write failure.
pub fn tasep(out: &Path, quick: bool) -> anyhow::Result<()> {
    let runs = [
        Measured::run(PARTICLES, quick, None)?,
        Measured::run(HYBRID, quick, None)?,
    ];
    let th = crate::theory::exact(&runs[0].sys, &[]).context("the DEHP theory")?;
    let exact_j = th.current.unwrap_or(f64::NAN);
    let m = runs[0].sys.cells();
    let s = runs[0].sys.dx();
    let x: Vec<f64> = (0..m).map(|i| (i as f64 + 0.5) * s).collect();
    let stat = |r: &Measured| {
        let st = &r.res.density;
        let t = st.total();
        let mean: Vec<f64> = (0..m).map(|i| t.mean()[i]).collect();
        let mean_err: Vec<f64> = (0..m).map(|i| st.batch_error(|b| b.mean()[i])).collect();
        let var: Vec<f64> = (0..m).map(|i| t.cov(i, i) * s).collect();
        let var_err: Vec<f64> = (0..m)
            .map(|i| st.batch_error(|b| b.cov(i, i)) * s)
            .collect();
        (mean, mean_err, var, var_err)
    };
    let (pm, pme, pv, pve) = stat(&runs[0]);
    let (hm, hme, hv, hve) = stat(&runs[1]);
    let bern: Vec<f64> = th.mean.iter().map(|u| u * (1.0 - u)).collect();
    let mut csv = String::from("cell,x,exact_mean,particles_mean,particles_mean_err,particles_var_s,particles_var_s_err,hybrid_mean,hybrid_mean_err,hybrid_var_s,hybrid_var_s_err,bernoulli_var_s\n");
    for i in 0..m {
        csv += &format!(
            "{},{},{},{},{},{},{},{},{},{},{},{}\n",
            i + 1,
            x[i],
            th.mean[i],
            pm[i],
            pme[i],
            pv[i],
            pve[i],
            hm[i],
            hme[i],
            hv[i],
            hve[i],
            bern[i]
        );
    }
    let block = runs[1].sys.layout().particle_cells.clone();
    let vlines = vec![block.start as f64 * s, block.end as f64 * s];
    let variant = if quick { "quick" } else { "full" };
    let panel_a = Panel::Xy(XyPanel {
        title: "(a) mean occupation".into(),
        x_label: "site".into(),
        y_label: "⟨u⟩".into(),
        series: vec![
            Series::new(
                "exact (DEHP)",
                x.clone(),
                th.mean.clone(),
                Style::Line,
                C_THEORY,
            ),
            Series::new(
                "particles",
                x.clone(),
                pm.clone(),
                Style::Points,
                C_MEASURED,
            )
            .with_err(pme.clone()),
            Series::new(
                "stochastic hybrid",
                x.clone(),
                hm.clone(),
                Style::Points,
                C_MEASURED2,
            )
            .with_err(hme.clone()),
        ],
        vlines: vlines.clone(),
        hlines: vec![],
        x_range: Some((0.0, m as f64 * s)),
        y_range: None,
    });
    let panel_b = Panel::Xy(XyPanel {
        title: "(b) variance of the cell occupation × S".into(),
        x_label: "site".into(),
        y_label: "S ⟨δu²⟩".into(),
        series: vec![
            Series::new(
                "Bernoulli u(1-u) of the exact mean",
                x.clone(),
                bern.clone(),
                Style::Dashed,
                C_THEORY,
            ),
            Series::new(
                "particles",
                x.clone(),
                pv.clone(),
                Style::Points,
                C_MEASURED,
            )
            .with_err(pve.clone()),
            Series::new(
                "stochastic hybrid",
                x.clone(),
                hv.clone(),
                Style::Points,
                C_MEASURED2,
            )
            .with_err(hve.clone()),
        ],
        vlines,
        hlines: vec![],
        x_range: Some((0.0, m as f64 * s)),
        y_range: None,
    });
    let mut fig = Figure::new(
        Some(format!(
            "Open TASEP, 256 sites, alpha = 0.3, beta = 0.7 ({variant} run)"
        )),
        2,
        vec![panel_a, panel_b],
    );
    fig.panel_size = (640, 480);
    let current = |r: &Measured| {
        r.measures
            .as_ref()
            .and_then(|(c, _)| c.estimate())
            .map_or(json!(null), |e| json!({ "mean": e.mean, "err": e.err }))
    };
    let max_z = |mean: &[f64], err: &[f64]| {
        mean.iter()
            .zip(err)
            .zip(&th.mean)
            .fold(0.0f64, |a, ((v, e), t)| a.max(((v - t) / e).abs()))
    };
    let summary = json!({
        "figure": "tasep",
        "variant": variant,
        "exact_current": exact_j,
        "particles": {
            "run": runs[0].json(),
            "current": current(&runs[0]),
            "max_abs_z_mean_vs_dehp": max_z(&pm, &pme),
        },
        "hybrid": {
            "run": runs[1].json(),
            "current": current(&runs[1]),
            "max_abs_z_mean_vs_dehp": max_z(&hm, &hme),
        },
    });
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    write_atomic(&out.join("tasep.csv"), csv.as_bytes())?;
    fig.save(out, "tasep")?;
    write_atomic(
        &out.join("tasep_summary.json"),
        (serde_json::to_string_pretty(&summary)? + "\n").as_bytes(),
    )?;
    for key in ["particles", "hybrid"] {
        let p = &summary[key];
        println!(
            "  {key:<10} current {:.5} +- {:.5} (exact {exact_j:.5}); max |z| of the mean vs DEHP {:.1}",
            p["current"]["mean"].as_f64().unwrap_or(f64::NAN),
            p["current"]["err"].as_f64().unwrap_or(f64::NAN),
            p["max_abs_z_mean_vs_dehp"].as_f64().unwrap_or(f64::NAN),
        );
    }
    Ok(())
}
