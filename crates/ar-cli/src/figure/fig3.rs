//! Figure 3 of the article: the density variance per cell, normalised by the Poisson value
//! `rho_0/dx`, across the open equilibrium system (20 cells, `rho_0 = 1000` at both ends,
//! particles in cells 1..10, interface after cell 10, `dt = dt_max/20`), for (a) the
//! stochastic hybrid and (b) the deterministic hybrid.
//!
//! Two versions are drawn:
//!
//! - **lattice walkers** (`fig3_lattice`): both hybrids have exact theory
//!   ([`crate::theory::exact`]), overlaid as the solid red line;
//! - **Gaussian walkers** (`fig3_gaussian`, the article's method): there is no exact theory,
//!   so (a) shows the lattice-walker theory of the same layout and (b) the half-stochastic
//!   stand-in (`particle = "none"`, `continuum = "stochastic"`, `noisy_faces = 11`, the
//!   article's linear model of the particle/deterministic hybrid), with the lattice-walker
//!   theory of the deterministic hybrid dashed for comparison.
//!
//! Each panel has a dashed vertical line at the interface, a grey line at 1 (`rho_0/dx`) and
//! the measured variances with batch-means error bars.

use super::{shipped, Ran, Shipped};
use crate::config::System;
use crate::output::write_atomic;
use crate::theory;
use anyhow::Context;
use ar_plot::draw::{Figure, Panel, Series, Style, XyPanel, C_MEASURED, C_THEORY, C_THEORY2};
use serde_json::json;
use std::fmt::Write as _;
use std::path::Path;

const LATTICE_STOCHASTIC: Shipped = shipped!("fig3-lattice-stochastic.toml", 4_000_000);
const LATTICE_DETERMINISTIC: Shipped = shipped!("fig3-lattice-deterministic.toml", 4_000_000);
const GAUSSIAN_STOCHASTIC: Shipped = shipped!("fig3-gaussian-stochastic.toml", 1_200_000);
const GAUSSIAN_DETERMINISTIC: Shipped = shipped!("fig3-gaussian-deterministic.toml", 1_200_000);
const HALF_STOCHASTIC: Shipped = shipped!("fig3-half-stochastic.toml", 1_000_000);

/// The shipped configs of Figure 3 (the half-stochastic one is used for its theory only).
pub fn configs() -> [Shipped; 5] {
    [
        LATTICE_STOCHASTIC,
        LATTICE_DETERMINISTIC,
        GAUSSIAN_STOCHASTIC,
        GAUSSIAN_DETERMINISTIC,
        HALF_STOCHASTIC,
    ]
}

/// A theory curve: label and the normalised variance per cell.
struct Curve {
    label: String,
    values: Vec<f64>,
}

/// One panel's numbers.
struct PanelData {
    key: String,
    title: String,
    /// Normalised measured variance and its batch-means error.
    var: Vec<f64>,
    err: Vec<f64>,
    /// Main theory (solid) and an optional comparison (dashed).
    theory: Curve,
    compare: Option<Curve>,
    summary: serde_json::Value,
}

fn theory_curve(sys: &System, scale: f64, label: &str) -> anyhow::Result<Curve> {
    let t = theory::exact(sys, &[]).map_err(|e| anyhow::anyhow!("theory for {label}: {e}"))?;
    let m = sys.cells();
    Ok(Curve {
        label: label.to_string(),
        values: (0..m).map(|i| t.cov[i * m + i] / scale).collect(),
    })
}

/// `rho_0/dx` of an equilibrium system.
fn scale(sys: &System) -> anyhow::Result<f64> {
    match sys {
        System::Diffusion(d) => Ok(d.left_density / d.grid.dx()),
        System::Train(_) | System::Exclusion(_) => anyhow::bail!("figure 3 is a diffusion figure"),
    }
}

fn panel(
    key: &str,
    title: &str,
    ran: &Ran,
    th: Curve,
    compare: Option<Curve>,
) -> anyhow::Result<PanelData> {
    let s = scale(&ran.sys)?;
    let st = &ran.res.density;
    let m = ran.sys.cells();
    let total = st.total();
    let var: Vec<f64> = (0..m).map(|i| total.cov(i, i) / s).collect();
    let err: Vec<f64> = (0..m)
        .map(|i| st.batch_error(|b| b.cov(i, i)) / s)
        .collect();
    let z: Vec<f64> = (0..m).map(|i| (var[i] - th.values[i]) / err[i]).collect();
    let part = &ran.sys.layout().particle_cells;
    // Region averages with their own batch-means errors (the cells are correlated).
    let avg = |cells: &[usize]| -> serde_json::Value {
        let n = cells.len() as f64;
        let f =
            |b: &ar_core::stats::Moments| cells.iter().map(|&i| b.cov(i, i)).sum::<f64>() / n / s;
        let th_avg = cells.iter().map(|&i| th.values[i]).sum::<f64>() / n;
        json!({ "measured": f(&total), "error": st.batch_error(f), "theory": th_avg })
    };
    let particle: Vec<usize> = (0..m).filter(|i| part.contains(i)).collect();
    let continuum: Vec<usize> = (0..m).filter(|i| !part.contains(i)).collect();
    let rel: Vec<f64> = (0..m)
        .map(|i| 100.0 * (var[i] / th.values[i] - 1.0))
        .collect();
    let max_rel = rel.iter().fold(0.0f64, |a, r| a.max(r.abs()));
    let chi2 = z.iter().map(|z| z * z).sum::<f64>() / m as f64;
    let summary = json!({
        "run": ran.json(),
        "theory": th.label,
        "max_abs_z": z.iter().fold(0.0f64, |a, z| a.max(z.abs())),
        "chi2_per_cell": chi2,
        "percent_difference_per_cell": rel,
        "max_abs_percent_difference": max_rel,
        "particle_region_average": avg(&particle),
        "continuum_region_average": avg(&continuum),
    });
    Ok(PanelData {
        key: key.into(),
        title: title.into(),
        var,
        err,
        theory: th,
        compare,
        summary,
    })
}

fn csv(sys: &System, p: &PanelData) -> String {
    let m = sys.cells();
    let dx = sys.dx();
    let part = &sys.layout().particle_cells;
    let mut s = String::from("cell,x,region,var_norm,var_norm_err,theory_norm,z");
    if p.compare.is_some() {
        s.push_str(",compare_norm");
    }
    s.push('\n');
    for i in 0..m {
        let region = if part.contains(&i) {
            "particle"
        } else {
            "continuum"
        };
        let z = (p.var[i] - p.theory.values[i]) / p.err[i];
        write!(
            s,
            "{},{},{region},{},{},{},{z}",
            i + 1,
            (i as f64 + 0.5) * dx,
            p.var[i],
            p.err[i],
            p.theory.values[i]
        )
        .expect("write to string");
        if let Some(c) = &p.compare {
            write!(s, ",{}", c.values[i]).expect("write to string");
        }
        s.push('\n');
    }
    s
}

fn xy(sys: &System, p: &PanelData) -> XyPanel {
    let m = sys.cells();
    let dx = sys.dx();
    let x: Vec<f64> = (0..m).map(|i| (i as f64 + 0.5) * dx).collect();
    let interface = sys.layout().particle_cells.end as f64 * dx;
    let mut series = vec![];
    if let Some(c) = &p.compare {
        series.push(Series::new(
            c.label.clone(),
            x.clone(),
            c.values.clone(),
            Style::Dashed,
            C_THEORY2,
        ));
    }
    series.push(Series::new(
        p.theory.label.clone(),
        x.clone(),
        p.theory.values.clone(),
        Style::Line,
        C_THEORY,
    ));
    series.push(
        Series::new(
            "measured (batch-means errors)",
            x,
            p.var.clone(),
            Style::Points,
            C_MEASURED,
        )
        .with_err(p.err.clone()),
    );
    XyPanel {
        title: p.title.clone(),
        x_label: "x".into(),
        y_label: "⟨δρᵢ²⟩ / (ρ₀/Δx)".into(),
        series,
        vlines: vec![interface],
        hlines: vec![(1.0, Some("ρ₀/Δx (Poisson)".into()))],
        x_range: Some((0.0, sys.cells() as f64 * dx)),
        y_range: None,
    }
}

/// Run Figure 3 and write its files into `out` (see [`super::figure`]).
///
/// # Errors
/// A run, theory or write failure.
pub fn fig3(out: &Path, quick: bool) -> anyhow::Result<()> {
    let (_, half) = HALF_STOCHASTIC.load()?;
    let ls = LATTICE_STOCHASTIC.run(quick)?;
    let ld = LATTICE_DETERMINISTIC.run(quick)?;
    let gs = GAUSSIAN_STOCHASTIC.run(quick)?;
    let gd = GAUSSIAN_DETERMINISTIC.run(quick)?;
    let s = scale(&ls.sys)?;
    let exact = "exact theory (lattice walkers)";
    let lattice_layout = "lattice-walker theory, same layout";
    let standin = "half-stochastic stand-in theory";

    let lattice = [
        panel(
            "lattice_stochastic",
            "(a) stochastic hybrid",
            &ls,
            theory_curve(&ls.sys, s, exact)?,
            None,
        )?,
        panel(
            "lattice_deterministic",
            "(b) deterministic hybrid",
            &ld,
            theory_curve(&ld.sys, s, exact)?,
            None,
        )?,
    ];
    let gaussian = [
        panel(
            "gaussian_stochastic",
            "(a) stochastic hybrid",
            &gs,
            theory_curve(&ls.sys, s, lattice_layout)?,
            None,
        )?,
        panel(
            "gaussian_deterministic",
            "(b) deterministic hybrid",
            &gd,
            theory_curve(&half, s, standin)?,
            Some(theory_curve(&ld.sys, s, lattice_layout)?),
        )?,
    ];

    let variant = if quick { "quick" } else { "full" };
    let fig = |walkers: &str, ps: &[PanelData; 2]| {
        let mut f = Figure::new(
            Some(format!(
                "Figure 3, {walkers}: density variance, open equilibrium system ({variant} run)"
            )),
            2,
            ps.iter().map(|p| Panel::Xy(xy(&ls.sys, p))).collect(),
        );
        f.panel_size = (640, 500);
        f
    };
    let figures = [
        ("fig3_lattice", fig("lattice walkers", &lattice)),
        ("fig3_gaussian", fig("Gaussian walkers", &gaussian)),
    ];
    let mut summary =
        json!({ "figure": "fig3", "variant": variant, "normalisation": s, "panels": {} });
    let mut texts = vec![];
    for p in lattice.iter().chain(&gaussian) {
        summary["panels"][&p.key] = p.summary.clone();
        texts.push((format!("fig3_{}.csv", p.key), csv(&ls.sys, p)));
    }
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    for (name, text) in &texts {
        write_atomic(&out.join(name), text.as_bytes())?;
    }
    for (stem, f) in &figures {
        f.save(out, stem)?;
    }
    write_atomic(
        &out.join("fig3_summary.json"),
        (serde_json::to_string_pretty(&summary)? + "\n").as_bytes(),
    )?;
    for p in lattice.iter().chain(&gaussian) {
        let c = &p.summary["continuum_region_average"];
        let q = &p.summary["particle_region_average"];
        println!(
            "  {:<24} particle avg {:.4} (theory {:.4}), continuum avg {:.4} +- {:.4} (theory {:.4}), max |z| {:.1}",
            p.key,
            q["measured"].as_f64().unwrap_or(f64::NAN),
            q["theory"].as_f64().unwrap_or(f64::NAN),
            c["measured"].as_f64().unwrap_or(f64::NAN),
            c["error"].as_f64().unwrap_or(f64::NAN),
            c["theory"].as_f64().unwrap_or(f64::NAN),
            p.summary["max_abs_z"].as_f64().unwrap_or(f64::NAN),
        );
    }
    Ok(())
}
