//! Plots of a finished run, and the plotting helpers the figures share.
//!
//! [`plot_run`] redraws a run folder written by `arsim run` (or `arsim theory`): for the
//! densities and, for the train model, the velocities, one four-panel figure each
//! (`density.png`/`.svg`, `velocity.png`/`.svg`), titled with the config file, the seed and
//! the steps from `summary.json`:
//!
//! - (a) the mean profile with batch-means error bars (and the theory mean, when present;
//!   the title gives the largest |z| and its threshold from `summary.json`);
//! - (b) the variance per cell, for densities normalised by the Poisson value `mean/dx`
//!   (so 1 is the ideal-gas equilibrium), with the theory variance overlaid when the
//!   `theory_var` column exists (and its largest |z| in the title);
//! - (c) a heat map of the covariance matrix: with a theory covariance
//!   (`density_cov_theory.csv`) the measured entries below the diagonal and the theory's
//!   above it;
//! - (d) rows `j` of the covariance matrix chosen from the layout ([`layout_rows`]): the
//!   cells on either side of each particle/continuum interface and one in the middle of the
//!   particle region (rows 5, 10 and 11 for the article's 20 cells with particles in 1–10),
//!   measured as points and the theory as a line of the same colour.
//!
//! Dashed vertical lines mark the particle/continuum interfaces (where the `region` column
//! changes).
//!
//! The modules depend one way, bottom to top: `font` (the embedded font) and `panel` (what a
//! panel shows, as data); `xy` and `heat` (drawing one panel); `draw` (a [`draw::Figure`] of
//! panels written as PNG and SVG, and the one path the figure code imports from); this file
//! (the run plots). `data` reads the run's CSV files.

#![deny(missing_docs)]

pub mod data;
pub mod draw;
mod font;
mod heat;
mod panel;
mod xy;

use anyhow::Context;
use data::{read_matrix, Table};
use draw::{
    Figure, HeatPanel, Panel, Series, Style, XyPanel, C_MEASURED, C_MEASURED2, C_REFERENCE,
    C_THEORY, C_THEORY2,
};
use plotters::style::RGBColor;
use std::path::Path;

/// The colours of the covariance rows of panel (d), in row order.
const ROW_COLORS: [RGBColor; 5] = [
    C_MEASURED,
    C_MEASURED2,
    C_THEORY2,
    RGBColor(120, 60, 160),
    RGBColor(140, 90, 40),
];

/// The covariance rows (1-based cells) panel (d) shows for a layout given by the `region`
/// of each cell: the cells on either side of every interface (where the region changes)
/// and the middle cell of the particle region; without an interface, the middle cell.
/// Ascending, without repeats.
///
/// For 20 cells with particles in 1–10 this is `[5, 10, 11]`; for a particle block in
/// 8–12 of 20 cells `[7, 8, 10, 12, 13]`; for 20 cells of one kind `[10]`.
pub fn layout_rows(regions: &[String]) -> Vec<usize> {
    let m = regions.len();
    let mut rows = Vec::new();
    for i in 1..m {
        if regions[i] != regions[i - 1] {
            rows.extend([i, i + 1]);
        }
    }
    let particle: Vec<usize> = (1..=m).filter(|&c| regions[c - 1] == "particle").collect();
    match (particle.first(), particle.last()) {
        (Some(&a), Some(&b)) if !rows.is_empty() => rows.push((a + b) / 2),
        _ => {}
    }
    if rows.is_empty() && m > 0 {
        rows.push(m.div_ceil(2));
    }
    rows.sort_unstable();
    rows.dedup();
    rows
}

/// x positions of the interfaces: midway between neighbouring rows whose region differs.
pub fn interfaces(x: &[f64], regions: Option<&[String]>) -> Vec<f64> {
    let Some(r) = regions else { return vec![] };
    (1..x.len().min(r.len()))
        .filter(|&i| r[i] != r[i - 1])
        .map(|i| 0.5 * (x[i - 1] + x[i]))
        .collect()
}

fn summary(dir: &Path) -> Option<serde_json::Value> {
    let text = std::fs::read_to_string(dir.join("summary.json")).ok()?;
    serde_json::from_str(&text).ok()
}

fn is_train(summary: Option<&serde_json::Value>) -> bool {
    summary.and_then(|v| v.pointer("/system/model")?.as_str()) == Some("train")
}

/// The figure title from a run's `summary.json`: the config file (`config_file`, when the
/// run recorded it), the seed, the replicas and steps and the samples; for an
/// `arsim theory` folder, "exact theory".
pub fn run_title(summary: &serde_json::Value) -> Option<String> {
    let config = summary.get("config_file").and_then(|c| c.as_str());
    let what = if summary.get("command").and_then(|c| c.as_str()) == Some("theory") {
        "exact theory".to_string()
    } else {
        let seed = summary.get("seed")?.as_u64()?;
        let steps = summary.get("steps")?.as_u64()?;
        let r = summary.get("replicas")?.as_array()?;
        let (a, b) = (r.first()?.as_u64()?, r.get(1)?.as_u64()?);
        let replicas = match b - a {
            1 => format!("replica {a}"),
            n if a == 0 => format!("{n} replicas"),
            _ => format!("replicas {a}..{b}"),
        };
        let mut t = format!("seed {seed}, {replicas} x {steps} steps");
        if let Some(n) = summary.get("samples").and_then(|s| s.as_u64()) {
            t += &format!(", {n} samples");
        }
        t
    };
    Some(match config {
        Some(c) => format!("{c}: {what}"),
        None => what,
    })
}

/// The largest |z| of the means and of the variances against theory, and the threshold
/// they are held to, from `agreement_with_theory` in a run's `summary.json` (`key`:
/// `density` or `velocity`).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Agreement {
    mean: f64,
    var: f64,
    threshold: Option<f64>,
}

impl Agreement {
    fn of(summary: &serde_json::Value, key: &str) -> Option<Self> {
        let a = summary.get("agreement_with_theory")?;
        let q = a.get(key)?;
        Some(Self {
            mean: q.get("max_abs_z_mean")?.as_f64()?,
            var: q.get("max_abs_z_var")?.as_f64()?,
            threshold: a.get("threshold").and_then(|t| t.as_f64()),
        })
    }

    /// `, max |z| 2.25 (threshold 4.55)`, for a panel title.
    fn note(&self, z: f64) -> String {
        match self.threshold {
            Some(t) => format!(", max |z| {z:.2} (threshold {t:.2})"),
            None => format!(", max |z| {z:.2}"),
        }
    }
}

/// Which quantity a profile file holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Quantity {
    Density { train: bool },
    Velocity,
}

/// The covariance matrices of one quantity: measured (or, in a theory folder, the theory)
/// and the theory beside a measurement, each `(n, row-major)`.
struct Covariances {
    shown: (usize, Vec<f64>),
    theory: Option<(usize, Vec<f64>)>,
}

fn profile_figure(
    table: &Table,
    cov: Option<Covariances>,
    q: Quantity,
    title: Option<String>,
    agreement: Option<Agreement>,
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

    let z_mean = agreement.map(|a| a.note(a.mean)).unwrap_or_default();
    let z_var = agreement.map(|a| a.note(a.var)).unwrap_or_default();
    let mut a = XyPanel {
        title: format!("(a) mean {name}{z_mean}"),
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
            b.title = format!("(b) {name} variance / Poisson value{z_var}");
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
            b.title = format!("(b) velocity variance{z_var}");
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

    if let Some(cov) = cov {
        panels.extend(covariance_panels(
            cov,
            q,
            &x,
            x_label,
            regions.as_deref(),
            vlines,
        ));
    }
    Ok(Figure::new(title, 2, panels))
}

/// Panels (c) and (d): the covariance heat map (theory above the diagonal when there is
/// one) and the rows of [`layout_rows`], measured points on theory lines.
fn covariance_panels(
    cov: Covariances,
    q: Quantity,
    x: &[f64],
    x_label: &str,
    regions: Option<&[String]>,
    vlines: Vec<f64>,
) -> [Panel; 2] {
    let train = matches!(q, Quantity::Density { train: true } | Quantity::Velocity);
    let (n, c) = cov.shown;
    let th = cov.theory.filter(|(tn, _)| *tn == n).map(|(_, t)| t);
    let sym = if q == Quantity::Velocity {
        "v"
    } else if train {
        "n"
    } else {
        "ρ"
    };
    // Measured below the diagonal, theory above it (a covariance is symmetric).
    let heat: Vec<f64> = match &th {
        Some(t) => (0..n * n)
            .map(|k| if k % n > k / n { t[k] } else { c[k] })
            .collect(),
        None => c.clone(),
    };
    // A near-diagonal matrix (ideal particles) would show only its diagonal: then the
    // colour scale and the rows' y axis follow the off-diagonal entries instead.
    let diag = (0..n).fold(0.0f64, |a, i| a.max(heat[i * n + i].abs()));
    let off = (0..n * n)
        .filter(|k| k / n != k % n)
        .fold(0.0f64, |a, k| a.max(heat[k].abs()));
    let dominated = off > 0.0 && off < 0.25 * diag;
    let note = if dominated {
        ", diagonal off scale"
    } else {
        ""
    };
    let halves = if th.is_some() {
        ": measured i > j, theory i < j"
    } else {
        ""
    };
    let heat = Panel::Heat(HeatPanel {
        title: format!("(c) ⟨δ{sym}ᵢδ{sym}ⱼ⟩{halves}{note}"),
        n,
        data: heat,
        axis: if train { "train".into() } else { "cell".into() },
        scale: dominated.then_some(off),
    });
    let mut d = XyPanel {
        title: format!("(d) covariance rows ⟨δ{sym}ᵢ δ{sym}ⱼ⟩{note}"),
        x_label: x_label.into(),
        y_label: format!("⟨δ{sym}ᵢ δ{sym}ⱼ⟩"),
        vlines,
        ..Default::default()
    };
    let xs: Vec<f64> = if x.len() == n {
        x.to_vec()
    } else {
        (1..=n).map(|i| i as f64).collect()
    };
    let rows = match regions {
        Some(r) if r.len() == n => layout_rows(r),
        _ => vec![n.div_ceil(2)],
    };
    for (k, &j) in rows.iter().enumerate() {
        let color = ROW_COLORS[k % ROW_COLORS.len()];
        let column = |m: &[f64]| -> Vec<f64> { (0..n).map(|i| m[i * n + (j - 1)]).collect() };
        let mut y = column(&c);
        let mut label = format!("j = {j}");
        if dominated {
            label += &format!(" (i = j: {})", draw::tick(y[j - 1]));
            y[j - 1] = f64::NAN;
        }
        // Without a theory the measured points are joined, to follow a row by eye.
        let style = if th.is_some() {
            Style::Points
        } else {
            Style::PointsLine
        };
        d.series
            .push(Series::new(label, xs.clone(), y, style, color));
        if let Some(t) = &th {
            let ty = column(t);
            // With the diagonal off scale the line stops either side of it.
            let parts = if dominated {
                vec![(0, j - 1), (j, n)]
            } else {
                vec![(0, n)]
            };
            for (lo, hi) in parts.into_iter().filter(|(lo, hi)| hi > lo) {
                let mut line = Series::new(
                    "",
                    xs[lo..hi].to_vec(),
                    ty[lo..hi].to_vec(),
                    Style::Line,
                    color,
                );
                line.label = None;
                d.series.push(line);
            }
        }
    }
    if th.is_some() {
        // One legend entry for the theory lines, drawn in the rows' colours.
        d.series.push(Series::new(
            "lines: theory",
            vec![],
            vec![],
            Style::Line,
            C_REFERENCE,
        ));
    }
    d.hlines.push((0.0, None));
    [heat, Panel::Xy(d)]
}

/// Redraw a finished run folder: `density.png`/`.svg` from `density.csv`,
/// `density_cov.csv` and, when present, `density_cov_theory.csv`, and (train model)
/// `velocity.png`/`.svg` from the `velocity` files of the same names.
///
/// A missing covariance file leaves panels (c) and (d) out; missing error or theory
/// columns (files of `arsim theory`, single-batch runs) leave out the error bars or the
/// theory lines; a missing `summary.json` leaves out the title.
///
/// # Errors
/// A missing or malformed `density.csv`, or a drawing or write failure.
pub fn plot_run(dir: &Path) -> anyhow::Result<()> {
    let summary = summary(dir);
    let train = is_train(summary.as_ref());
    let title = summary.as_ref().and_then(run_title);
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
        let agreement = summary.as_ref().and_then(|s| Agreement::of(s, stem));
        let matrix = |name: String| -> anyhow::Result<Option<(usize, Vec<f64>)>> {
            let p = dir.join(name);
            p.exists().then(|| read_matrix(&p)).transpose()
        };
        let cov = match matrix(format!("{stem}_cov.csv"))? {
            Some(shown) => Some(Covariances {
                shown,
                theory: matrix(format!("{stem}_cov_theory.csv"))?,
            }),
            None => None,
        };
        figures.push((
            stem,
            profile_figure(&table, cov, q, title.clone(), agreement)
                .with_context(|| format!("plotting {}", csv.display()))?,
        ));
    }
    // Every input is read and checked before the first picture is written.
    for (stem, f) in figures {
        f.save(dir, stem)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests;
