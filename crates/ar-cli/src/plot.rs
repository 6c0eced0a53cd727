//! Plots of a finished run, and the plotting helpers the figures share.
//!
//! [`plot_run`] redraws a run folder written by `arsim run` (or `arsim theory`): for the
//! densities and, for the train model, the velocities, one four-panel figure each
//! (`density.png`/`.svg`, `velocity.png`/`.svg`):
//!
//! - (a) the mean profile with batch-means error bars (and the theory mean, when present);
//! - (b) the variance per cell, for densities normalised by the Poisson value `mean/dx`
//!   (so 1 is the ideal-gas equilibrium), with the theory variance overlaid when the
//!   `theory_var` column exists;
//! - (c) a heat map of the covariance matrix;
//! - (d) two rows `j` of the covariance matrix, `j = round(0.3 M)` and `round(0.75 M)`
//!   (rows 6 and 15 for the article's 20 cells, the rows of its figures 6 and 7).
//!
//! Dashed vertical lines mark the particle/continuum interfaces (where the `region` column
//! changes).
//!
//! The modules depend one way, bottom to top: `font` (the embedded font) and `panel` (what a
//! panel shows, as data); `xy` and `heat` (drawing one panel); `draw` (a [`draw::Figure`] of
//! panels written as PNG and SVG, and the one path the figure code imports from); this file
//! (the run plots). `data` reads the run's CSV files.

pub mod data;
pub mod draw;
mod font;
mod heat;
mod panel;
mod xy;

use anyhow::Context;
use data::{read_matrix, Table};
use draw::{Figure, HeatPanel, Panel, Series, Style, XyPanel, C_MEASURED, C_MEASURED2, C_THEORY};
use std::path::Path;

/// The two covariance rows shown for `m` cells (1-based): `round(0.3 m)` and `round(0.75 m)`.
pub fn chosen_rows(m: usize) -> Vec<usize> {
    let pick = |f: f64| ((f * m as f64).round() as usize).clamp(1, m.max(1));
    let mut r = vec![pick(0.3), pick(0.75)];
    r.dedup();
    r
}

/// x positions of the interfaces: midway between neighbouring rows whose region differs.
pub fn interfaces(x: &[f64], regions: Option<&[String]>) -> Vec<f64> {
    let Some(r) = regions else { return vec![] };
    (1..x.len().min(r.len()))
        .filter(|&i| r[i] != r[i - 1])
        .map(|i| 0.5 * (x[i - 1] + x[i]))
        .collect()
}

fn is_train(dir: &Path) -> bool {
    let Ok(text) = std::fs::read_to_string(dir.join("summary.json")) else {
        return false;
    };
    let Ok(v) = serde_json::from_str::<serde_json::Value>(&text) else {
        return false;
    };
    v.pointer("/system/model").and_then(|m| m.as_str()) == Some("train")
}

/// Which quantity a profile file holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Quantity {
    Density { train: bool },
    Velocity,
}

fn profile_figure(
    table: &Table,
    cov: Option<(usize, Vec<f64>)>,
    q: Quantity,
) -> anyhow::Result<Figure> {
    let need = |c: &str| {
        table
            .numbers(c)
            .with_context(|| format!("missing column {c}"))
    };
    let cell = need("cell")?;
    let train = matches!(q, Quantity::Density { train: true } | Quantity::Velocity);
    // The train model has dx = 1 and is plotted against the train number.
    let x = if train { cell.clone() } else { need("x")? };
    let x_label = if train { "train i" } else { "x" };
    let regions = table.text("region");
    let vlines = interfaces(&x, regions.as_deref());
    let mean = need("mean")?;
    let var = need("var")?;
    let nan = vec![f64::NAN; table.len()];
    let mean_err = table.numbers("mean_err").unwrap_or_else(|| nan.clone());
    let var_err = table.numbers("var_err").unwrap_or_else(|| nan.clone());
    let th_mean = table.numbers("theory_mean");
    let th_var = table.numbers("theory_var");
    let (name, mean_label) = match q {
        Quantity::Density { train: false } => ("density", "⟨ρᵢ⟩"),
        Quantity::Density { train: true } => ("passenger number", "⟨nᵢ⟩"),
        Quantity::Velocity => ("velocity", "⟨vᵢ⟩"),
    };

    let mut a = XyPanel {
        title: format!("(a) mean {name}"),
        x_label: x_label.into(),
        y_label: mean_label.into(),
        vlines: vlines.clone(),
        ..Default::default()
    };
    a.series.push(
        Series::new(
            "measured",
            x.clone(),
            mean.clone(),
            Style::Points,
            C_MEASURED,
        )
        .with_err(mean_err),
    );
    if let Some(t) = &th_mean {
        a.series.push(Series::new(
            "theory",
            x.clone(),
            t.clone(),
            Style::Line,
            C_THEORY,
        ));
    }

    let mut b = XyPanel {
        x_label: x_label.into(),
        vlines: vlines.clone(),
        ..Default::default()
    };
    match q {
        Quantity::Density { .. } => {
            // Poisson: var = mean/dx. dx from the first centre, x_1 = dx/2 (1 for trains).
            let dx = if train { 1.0 } else { 2.0 * need("x")?[0] };
            let norm = |v: &[f64], m: &[f64]| -> Vec<f64> {
                v.iter().zip(m).map(|(v, m)| v / (m / dx)).collect()
            };
            b.title = format!("(b) {name} variance / Poisson value");
            b.y_label = "⟨δρᵢ²⟩ / (⟨ρᵢ⟩/Δx)".into();
            if train {
                b.y_label = "⟨δnᵢ²⟩ / ⟨nᵢ⟩".into();
            }
            b.hlines.push((1.0, Some("Poisson".into())));
            b.series.push(
                Series::new(
                    "measured",
                    x.clone(),
                    norm(&var, &mean),
                    Style::Points,
                    C_MEASURED,
                )
                .with_err(norm(&var_err, &mean)),
            );
            if let (Some(tv), Some(tm)) = (&th_var, &th_mean) {
                b.series.push(Series::new(
                    "theory",
                    x.clone(),
                    norm(tv, tm),
                    Style::Line,
                    C_THEORY,
                ));
            }
        }
        Quantity::Velocity => {
            b.title = "(b) velocity variance".into();
            b.y_label = "⟨δvᵢ²⟩".into();
            b.series.push(
                Series::new(
                    "measured",
                    x.clone(),
                    var.clone(),
                    Style::Points,
                    C_MEASURED,
                )
                .with_err(var_err),
            );
            if let Some(tv) = &th_var {
                b.series.push(Series::new(
                    "theory",
                    x.clone(),
                    tv.clone(),
                    Style::Line,
                    C_THEORY,
                ));
            }
        }
    }
    let mut panels = vec![Panel::Xy(a), Panel::Xy(b)];

    if let Some((n, c)) = cov {
        let sym = if q == Quantity::Velocity {
            "v"
        } else if train {
            "n"
        } else {
            "ρ"
        };
        // A near-diagonal matrix (ideal particles) would show only its diagonal: then the
        // colour scale and the rows' y axis follow the off-diagonal entries instead.
        let diag = (0..n).fold(0.0f64, |a, i| a.max(c[i * n + i].abs()));
        let off = (0..n * n)
            .filter(|k| k / n != k % n)
            .fold(0.0f64, |a, k| a.max(c[k].abs()));
        let dominated = off > 0.0 && off < 0.25 * diag;
        let note = if dominated {
            ", diagonal off scale"
        } else {
            ""
        };
        panels.push(Panel::Heat(HeatPanel {
            title: format!("(c) covariance ⟨δ{sym}ᵢ δ{sym}ⱼ⟩{note}"),
            n,
            data: c.clone(),
            axis: if train { "train".into() } else { "cell".into() },
            scale: dominated.then_some(off),
        }));
        let mut d = XyPanel {
            title: format!("(d) covariance rows ⟨δ{sym}ᵢ δ{sym}ⱼ⟩{note}"),
            x_label: x_label.into(),
            y_label: format!("⟨δ{sym}ᵢ δ{sym}ⱼ⟩"),
            vlines,
            ..Default::default()
        };
        let xs: Vec<f64> = if x.len() == n {
            x.clone()
        } else {
            (1..=n).map(|i| i as f64).collect()
        };
        for (k, &j) in chosen_rows(n).iter().enumerate() {
            let mut y: Vec<f64> = (0..n).map(|i| c[i * n + (j - 1)]).collect();
            let mut label = format!("j = {j}");
            if dominated {
                label += &format!(" (i = j: {})", draw::tick(y[j - 1]));
                y[j - 1] = f64::NAN;
            }
            let color = if k == 0 { C_MEASURED } else { C_MEASURED2 };
            d.series
                .push(Series::new(label, xs.clone(), y, Style::PointsLine, color));
        }
        d.hlines.push((0.0, None));
        panels.push(Panel::Xy(d));
    }
    Ok(Figure::new(None, 2, panels))
}

/// Redraw a finished run folder: `density.png`/`.svg` from `density.csv` and
/// `density_cov.csv`, and `velocity.png`/`.svg` from `velocity.csv` and
/// `velocity_cov.csv` when present (train model).
///
/// A missing covariance file leaves panels (c) and (d) out; missing error or theory
/// columns (files of `arsim theory`, single-batch runs) leave out the error bars or the
/// theory lines.
///
/// # Errors
/// A missing or malformed `density.csv`, or a drawing or write failure.
pub fn plot_run(dir: &Path) -> anyhow::Result<()> {
    let train = is_train(dir);
    let mut figures = Vec::new();
    for (stem, q) in [
        ("density", Quantity::Density { train }),
        ("velocity", Quantity::Velocity),
    ] {
        let csv = dir.join(format!("{stem}.csv"));
        if q == Quantity::Velocity && !csv.exists() {
            continue;
        }
        let table = Table::read(&csv)?;
        let cov_path = dir.join(format!("{stem}_cov.csv"));
        let cov = if cov_path.exists() {
            Some(read_matrix(&cov_path)?)
        } else {
            None
        };
        figures.push((
            stem,
            profile_figure(&table, cov, q)
                .with_context(|| format!("plotting {}", csv.display()))?,
        ));
    }
    // Every input is read and checked before the first picture is written.
    for (stem, f) in figures {
        f.save(dir, stem)?;
    }
    Ok(())
}
