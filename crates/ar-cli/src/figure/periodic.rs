//! `arsim figure periodic`: a hybrid on a periodic domain, the geometry of the
//! periodic hybrid codes of the literature: 100 cells, a particle patch of 22 cells
//! (cells 40..61), the continuum cells on both sides of it one block across the seam.
//! Closed (no reservoir, no reactions, exactly 100 walkers per cell at the start), so the
//! stationary law is conditional on the total: the pure-particle law is multinomial,
//! `var dx / mean = 1 - 1/M = 0.99` in every cell.
//!
//! - (a) lattice walkers with the stochastic and the deterministic continuum
//!   (Crank–Nicolson), against their exact theories;
//! - (b) Gaussian walkers with the same continua: there is no exact theory for them, so
//!   the lattice-walker theory of the same layout is drawn dashed, and the pure-particle
//!   law as the grey line in both panels.
//!
//! Writes `periodic.{png,svg}`, `periodic_<walkers>_<continuum>.csv` (see
//! [`super::bounds::CellStats::csv`]; the theory columns are the lattice theory) and
//! `periodic_summary.json`.

use super::bounds::{exact, CellStats};
use super::{shipped, Ran, Shipped};
use crate::output::write_atomic;
use anyhow::Context;
use ar_plot::draw::{
    Figure, Panel, Series, Style, XyPanel, C_MEASURED, C_MEASURED2, C_THEORY, C_THEORY2,
};
use serde_json::json;
use std::path::Path;

const LATTICE_STOCHASTIC: Shipped = shipped!("periodic-lattice-stochastic.toml", 1_000_000);
const LATTICE_DETERMINISTIC: Shipped = shipped!("periodic-lattice-deterministic.toml", 1_000_000);
const GAUSSIAN_STOCHASTIC: Shipped = shipped!("periodic-gaussian-stochastic.toml", 300_000);
const GAUSSIAN_DETERMINISTIC: Shipped = shipped!("periodic-gaussian-deterministic.toml", 300_000);

/// The shipped configs of the periodic figure.
pub fn configs() -> [Shipped; 4] {
    [
        LATTICE_STOCHASTIC,
        LATTICE_DETERMINISTIC,
        GAUSSIAN_STOCHASTIC,
        GAUSSIAN_DETERMINISTIC,
    ]
}

/// Run the periodic figure and write its files into `out` (see [`super::figure`]).
///
/// # Errors
/// A run, theory or write failure.
pub fn periodic(out: &Path, quick: bool) -> anyhow::Result<()> {
    let ls = LATTICE_STOCHASTIC.run(quick)?;
    let ld = LATTICE_DETERMINISTIC.run(quick)?;
    let gs = GAUSSIAN_STOCHASTIC.run(quick)?;
    let gd = GAUSSIAN_DETERMINISTIC.run(quick)?;
    let th_s = exact(&ls.sys, "the lattice stochastic hybrid")?;
    let th_d = exact(&ld.sys, "the lattice deterministic hybrid")?;
    let m = ls.sys.cells();
    let dx = ls.sys.dx();
    let block = ls.sys.layout().particle_cells.clone();
    let j = block.start;
    let runs: [(&str, &Ran, &crate::theory::Moments); 4] = [
        ("lattice_stochastic", &ls, &th_s),
        ("lattice_deterministic", &ld, &th_d),
        ("gaussian_stochastic", &gs, &th_s),
        ("gaussian_deterministic", &gd, &th_d),
    ];
    let stats: Vec<CellStats> = runs
        .iter()
        .map(|(_, r, th)| CellStats::new(r, th, j))
        .collect();
    let particle_law = 1.0 - 1.0 / m as f64;
    let x: Vec<f64> = (0..m).map(|i| (i as f64 + 0.5) * dx).collect();
    let panel = |title: &str, k: usize, style: Style, theory: &str| {
        let mut series = Vec::new();
        for (off, (label, cm, ct)) in [
            (0, ("stochastic", C_MEASURED, C_THEORY)),
            (1, ("deterministic", C_MEASURED2, C_THEORY2)),
        ] {
            let st = &stats[k + off];
            series.push(Series::new(
                format!("{label}: {theory}"),
                x.clone(),
                st.fano.theory.clone(),
                style,
                ct,
            ));
            series.push(
                Series::new(
                    format!("{label}: measured"),
                    x.clone(),
                    st.fano.value.clone(),
                    Style::Points,
                    cm,
                )
                .with_err(st.fano.err.clone()),
            );
        }
        Panel::Xy(XyPanel {
            title: title.into(),
            x_label: "x".into(),
            y_label: "⟨δρᵢ²⟩ Δx / ⟨ρᵢ⟩".into(),
            series,
            vlines: vec![block.start as f64 * dx, block.end as f64 * dx],
            hlines: vec![(particle_law, Some("pure particles, 1 - 1/M".into()))],
            x_range: Some((0.0, m as f64 * dx)),
            y_range: None,
        })
    };
    let variant = if quick { "quick" } else { "full" };
    let mut fig = Figure::new(
        Some(format!(
            "Periodic domain, 100 cells, particle patch of 22 cells: variance / mean ({variant} run)"
        )),
        2,
        vec![
            panel("(a) lattice walkers", 0, Style::Line, "exact theory"),
            panel(
                "(b) Gaussian walkers",
                2,
                Style::Dashed,
                "lattice theory, same layout",
            ),
        ],
    );
    fig.panel_size = (640, 480);
    let mut summary = json!({
        "figure": "periodic",
        "variant": variant,
        "pure_particle_var_over_mean": particle_law,
        "panels": {},
    });
    let mut texts = Vec::new();
    for ((key, ran, _), st) in runs.iter().zip(&stats) {
        let label = if key.starts_with("lattice") {
            "exact theory"
        } else {
            "lattice-walker theory of the same layout (no exact theory for Gaussian walkers)"
        };
        let mut p = st.summary(ran, label);
        // Against the pure-particle law: the largest |z| of var/mean over the cells.
        let z = st
            .fano
            .value
            .iter()
            .zip(&st.fano.err)
            .fold(0.0f64, |a, (v, e)| a.max(((v - particle_law) / e).abs()));
        p["max_abs_z_var_over_mean_vs_pure_particle_law"] = json!(z);
        summary["panels"][*key] = p;
        texts.push((format!("periodic_{key}.csv"), st.csv(&ran.sys)));
    }
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    for (name, text) in &texts {
        write_atomic(&out.join(name), text.as_bytes())?;
    }
    fig.save(out, "periodic")?;
    write_atomic(
        &out.join("periodic_summary.json"),
        (serde_json::to_string_pretty(&summary)? + "\n").as_bytes(),
    )?;
    for (key, _, _) in &runs {
        let p = &summary["panels"][*key];
        let f = |k: &str, q: &str| p[k][q].as_f64().unwrap_or(f64::NAN);
        println!(
            "  {key:<24} var/mean patch {:.4} +- {:.4} (theory {:.4}), continuum {:.4} +- {:.4} (theory {:.4}); max |z| vs theory {:.1}, vs 1 - 1/M {:.1}",
            f("var_over_mean_particle_average", "measured"),
            f("var_over_mean_particle_average", "error"),
            f("var_over_mean_particle_average", "theory"),
            f("var_over_mean_continuum_average", "measured"),
            f("var_over_mean_continuum_average", "error"),
            f("var_over_mean_continuum_average", "theory"),
            p["max_abs_z_var_over_mean"].as_f64().unwrap_or(f64::NAN),
            p["max_abs_z_var_over_mean_vs_pure_particle_law"]
                .as_f64()
                .unwrap_or(f64::NAN),
        );
    }
    Ok(())
}
