//! `arsim figure morphogen`: a morphogen gradient. A source reservoir on the
//! left, a wall on the right and degradation everywhere make an exponential-like profile
//! (`cosh((L - x)/l) / cosh(L/l)`, `l = sqrt(D/k2)`); the hybrids put the continuum on the
//! left, where copy numbers are high, and lattice walkers on the right, where they are low.
//! Pure particles, the stochastic hybrid and the deterministic hybrid (Crank–Nicolson
//! continuum, particles-first) are each held against their own exact theory:
//!
//! - (a) the mean density;
//! - (b) the variance over the mean, `var dx / mean` (1 for the product-Poisson law of the
//!   particles);
//! - (c) the covariance row of the first particle cell across the interface,
//!   `<d rho_i d rho_j> dx / mean_j`.
//!
//! Writes `morphogen.{png,svg}`, `morphogen_<method>.csv` (see
//! [`super::bounds::CellStats::csv`]) and `morphogen_summary.json`.

use super::bounds::{exact, CellStats};
use super::{shipped, Ran, Shipped};
use crate::output::write_atomic;
use anyhow::Context;
use ar_plot::draw::{Figure, Panel, Series, Style, XyPanel, C_MEASURED, C_MEASURED2, C_REFERENCE};
use serde_json::json;
use std::path::Path;

const QUICK: u64 = 800_000;
const PARTICLES: Shipped = shipped!("morphogen-particles.toml", QUICK);
const STOCHASTIC: Shipped = shipped!("morphogen-stochastic-hybrid.toml", QUICK);
const DETERMINISTIC: Shipped = shipped!("morphogen-deterministic-hybrid.toml", QUICK);

/// The shipped configs of the morphogen figure.
pub fn configs() -> [Shipped; 3] {
    [PARTICLES, STOCHASTIC, DETERMINISTIC]
}

/// Run the morphogen figure and write its files into `out` (see [`super::figure`]).
///
/// # Errors
/// A run, theory or write failure.
pub fn morphogen(out: &Path, quick: bool) -> anyhow::Result<()> {
    let runs: Vec<(&str, &str, Ran)> = vec![
        ("particles", "pure particles", PARTICLES.run(quick)?),
        ("stochastic", "stochastic hybrid", STOCHASTIC.run(quick)?),
        (
            "deterministic",
            "deterministic hybrid",
            DETERMINISTIC.run(quick)?,
        ),
    ];
    // The first particle cell of the hybrids: the row across the interface.
    let j = STOCHASTIC.load()?.1.layout().particle_cells.start;
    let mut stats = Vec::new();
    for (key, label, ran) in &runs {
        let th = exact(&ran.sys, label)?;
        stats.push((*key, *label, CellStats::new(ran, &th, j), ran));
    }
    let sys = &runs[0].2.sys;
    let m = sys.cells();
    let dx = sys.dx();
    let x: Vec<f64> = (0..m).map(|i| (i as f64 + 0.5) * dx).collect();
    let colors = [C_REFERENCE, C_MEASURED, C_MEASURED2];
    let panel =
        |title: &str, y_label: &str, pick: &dyn Fn(&CellStats) -> &super::bounds::Profile| {
            let mut series = Vec::new();
            for ((_, label, st, _), &c) in stats.iter().zip(&colors) {
                let p = pick(st);
                series.push(Series::new(
                    format!("{label}: theory"),
                    x.clone(),
                    p.theory.clone(),
                    Style::Line,
                    c,
                ));
                series.push(
                    Series::new(
                        format!("{label}: measured"),
                        x.clone(),
                        p.value.clone(),
                        Style::Points,
                        c,
                    )
                    .with_err(p.err.clone()),
                );
            }
            Panel::Xy(XyPanel {
                title: title.into(),
                x_label: "x".into(),
                y_label: y_label.into(),
                series,
                vlines: vec![j as f64 * dx],
                hlines: vec![],
                x_range: Some((0.0, m as f64 * dx)),
                y_range: None,
            })
        };
    let variant = if quick { "quick" } else { "full" };
    let mut fig = Figure::new(
        Some(format!(
            "Morphogen gradient: source reservoir | wall, degradation; continuum left, particles right ({variant} run)"
        )),
        3,
        vec![
            panel("(a) mean density", "⟨ρᵢ⟩", &|s| &s.mean),
            panel("(b) variance / mean", "⟨δρᵢ²⟩ Δx / ⟨ρᵢ⟩", &|s| &s.fano),
            panel(
                &format!("(c) covariance row j = {} (first particle cell)", j + 1),
                "⟨δρᵢ δρⱼ⟩ Δx / ⟨ρⱼ⟩",
                &|s| &s.row,
            ),
        ],
    );
    fig.panel_size = (560, 460);
    let mut summary = json!({ "figure": "morphogen", "variant": variant, "panels": {} });
    let mut texts = Vec::new();
    for (key, _, st, ran) in &stats {
        summary["panels"][*key] = st.summary(ran, "exact theory of the same system");
        texts.push((format!("morphogen_{key}.csv"), st.csv(&ran.sys)));
    }
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    for (name, text) in &texts {
        write_atomic(&out.join(name), text.as_bytes())?;
    }
    fig.save(out, "morphogen")?;
    write_atomic(
        &out.join("morphogen_summary.json"),
        (serde_json::to_string_pretty(&summary)? + "\n").as_bytes(),
    )?;
    for (key, _, st, _) in &stats {
        let p = &summary["panels"][*key];
        let f = |k: &str, q: &str| p[k][q].as_f64().unwrap_or(f64::NAN);
        println!(
            "  {key:<14} var/mean particles {:.4} +- {:.4} (theory {:.4}), continuum {:.4} +- {:.4} (theory {:.4}); max |z| mean {:.1}, var/mean {:.1}, row {:.1}",
            f("var_over_mean_particle_average", "measured"),
            f("var_over_mean_particle_average", "error"),
            f("var_over_mean_particle_average", "theory"),
            f("var_over_mean_continuum_average", "measured"),
            f("var_over_mean_continuum_average", "error"),
            f("var_over_mean_continuum_average", "theory"),
            st.mean.max_abs_z(),
            st.fano.max_abs_z(),
            st.row.max_abs_z(),
        );
    }
    Ok(())
}
