//! The two-time (lag) figure, written once for any system: three shipped configs (pure
//! particles, the stochastic and the deterministic hybrid) run through the driver with their
//! `[measure] lags` (`ar_driver`'s two-time statistics, batch-means errors), the exact
//! theory of each at the measured lags and on a dense lag grid from one call of
//! [`crate::theory::exact`] (`ar_theory::moments_with`), and the panels, CSVs and summary a
//! [`LagFigure`] describes. `arsim figure dynamics` and `dynamics-train` are two such
//! descriptions ([`super::dynamics`]).
//!
//! Files: `STEM.{png,svg}`, `STEM.csv` (every plotted measured entry:
//! `system,panel,lag,i,j,measured,error,theory,z`), `STEM_theory.csv` (the theory of
//! [`LagFigure::theory_entries`] on the dense lags) and `STEM_summary.json` (the runs, max
//! |z| and chi^2 per entry per system, and the [`LagFigure::key_entries`]).

mod panels;
mod system;

use super::Shipped;
use crate::config::System;
use crate::output::write_atomic;
use crate::{run, theory};
use anyhow::{anyhow, Context};
use ar_core::LagCorrelations;
use ar_plot::draw::{Figure, C_MEASURED, C_MEASURED2, C_THEORY2};
use panels::Plotted;
use plotters::style::RGBColor;
use serde_json::json;
use std::fmt::Write as _;
use std::path::Path;
use system::{Point, Sys};

/// Which two-time correlation a figure compares, and how its entries are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Quantity {
    /// Cell densities `<d rho_i(t + k) d rho_j(t)>` of a diffusion system, normalised by
    /// `rho/dx` (the left reservoir's density), drawn against the cell centres `x`.
    Density,
    /// Train velocities `<dv_i(t + k) dv_j(t)>`, unnormalised, drawn against the train
    /// number.
    Velocity,
}

/// The entries a profile panel draws across the grid: `(i, j)` for every `i`.
#[derive(Debug, Clone, Copy)]
pub(super) enum Column {
    /// `j = i`.
    Diagonal,
    /// A fixed `j` (1-based).
    Row(usize),
}

/// A group of panels, each group lettered on from the previous one.
#[derive(Debug, Clone, Copy)]
pub(super) enum Panels {
    /// One panel per lag: the [`Column`]'s entries across the grid, each system's theory a
    /// line labelled `theory` (once).
    Profile {
        lags: &'static [usize],
        column: Column,
        theory: &'static str,
    },
    /// One panel per cell (1-based): its autocorrelation against `log10 k`.
    Auto {
        cells: &'static [usize],
        theory: &'static str,
    },
    /// One panel per system of `systems` (indices into [`LagFigure::configs`]): entry
    /// `pair = (i, j)` and its transpose against `log10 k`, over the pure particles' theory
    /// (dashed grey).
    Pair {
        pair: (usize, usize),
        systems: &'static [usize],
    },
}

/// One lag figure: which runs, which quantity, which panels, which numbers in the files.
#[derive(Debug, Clone, Copy)]
pub(super) struct LagFigure {
    /// The figure's name in the summary (`"figure"`).
    pub name: &'static str,
    /// The stem of the file names.
    pub stem: &'static str,
    /// The figure's title, before ` (quick run)` / ` (full run)`.
    pub title: &'static str,
    /// Pure particles, the stochastic hybrid, the deterministic hybrid (the particle
    /// region of the second marks the interface and names the regions).
    pub configs: [Shipped; 3],
    /// What is measured and compared.
    pub quantity: Quantity,
    /// The panel groups, in order.
    pub panels: &'static [Panels],
    /// Entries `(i, j)` (1-based) of the theory CSV.
    pub theory_entries: &'static [(usize, usize)],
    /// Entries `(k, i, j)` of each system's `key_entries` in the summary.
    pub key_entries: &'static [(usize, usize, usize)],
    /// The per-system stdout line after the agreement: `(text, k, i, j)` prints `text`,
    /// then the measured entry with its error and theory.
    pub printed: &'static [(&'static str, usize, usize, usize)],
}

/// Summary key, legend label and colour of each of [`LagFigure::configs`].
const SYSTEMS: [(&str, &str, RGBColor); 3] = [
    ("particles", "particles", C_MEASURED),
    ("stochastic_hybrid", "stochastic hybrid", C_THEORY2),
    ("deterministic_hybrid", "deterministic hybrid", C_MEASURED2),
];

/// How a [`Quantity`] reads in labels and files.
struct Names {
    /// The symbol in `⟨δρᵢ(t+k) δρⱼ(t)⟩`.
    symbol: &'static str,
    /// The normalisation after the axis label.
    norm: &'static str,
    /// What one entry is called (titles and panel keys: `cell 5`, `autocorrelation_cell5`).
    unit: &'static str,
    /// The column prefix of the theory CSV (`c_5_5`).
    prefix: &'static str,
}

impl Quantity {
    fn names(self) -> Names {
        match self {
            Quantity::Density => Names {
                symbol: "ρ",
                norm: " / (ρ/Δx)",
                unit: "cell",
                prefix: "c",
            },
            Quantity::Velocity => Names {
                symbol: "v",
                norm: "",
                unit: "train",
                prefix: "v",
            },
        }
    }

    /// What `sys`'s entries are divided by; an error for a system without this quantity.
    fn scale(self, sys: &System) -> anyhow::Result<f64> {
        match (self, sys) {
            (Quantity::Density, System::Diffusion(d)) => Ok(d.left_density / d.grid.dx()),
            (Quantity::Velocity, System::Train(_)) => Ok(1.0),
            (Quantity::Density, _) => anyhow::bail!("a density lag figure needs diffusion"),
            (Quantity::Velocity, _) => anyhow::bail!("a velocity lag figure needs trains"),
        }
    }

    /// The measured lag statistics of this quantity.
    fn measured(self, res: &run::RunResult) -> Option<&LagCorrelations> {
        let (density, velocity) = res.lagged.as_ref()?;
        match self {
            Quantity::Density => Some(density),
            Quantity::Velocity => velocity.as_ref(),
        }
    }

    /// The theory matrices of this quantity, one per lag of `th`.
    fn theory(self, th: theory::Moments) -> anyhow::Result<Vec<Vec<f64>>> {
        th.lags
            .into_iter()
            .map(|l| match self {
                Quantity::Density => Ok(l.density),
                Quantity::Velocity => l
                    .velocity
                    .ok_or_else(|| anyhow!("no velocity theory at lag {}", l.k)),
            })
            .collect()
    }

    /// The profile panels' x axis over `m` entries of width `dx`: label, positions, range,
    /// and the interface after `end` particle entries.
    fn axis(self, m: usize, dx: f64, end: usize) -> (&'static str, Vec<f64>, (f64, f64), f64) {
        match self {
            Quantity::Density => (
                "x",
                (0..m).map(|i| (i as f64 + 0.5) * dx).collect(),
                (0.0, m as f64 * dx),
                end as f64 * dx,
            ),
            Quantity::Velocity => (
                "train i",
                (1..=m).map(|i| i as f64).collect(),
                (0.5, m as f64 + 0.5),
                end as f64 + 0.5,
            ),
        }
    }

    /// A point on stdout.
    fn show(self, p: &Point) -> String {
        let (v, e, t) = (p.value, p.err, p.theory);
        match self {
            Quantity::Density => format!("{v:.4} +- {e:.4} (theory {t:.4})"),
            Quantity::Velocity => format!("{v:.3e} +- {e:.1e} (theory {t:.3e})"),
        }
    }
}

impl Column {
    fn j(self, i: usize) -> usize {
        match self {
            Column::Diagonal => i,
            Column::Row(j) => j,
        }
    }

    /// Panel title, panel key and the `j` subscript of the axis label.
    fn names(self) -> (String, String, String) {
        match self {
            Column::Diagonal => ("diagonal".into(), "diagonal".into(), "ᵢ".into()),
            Column::Row(j) => (format!("row j = {j}"), format!("row{j}"), format!("_{j}")),
        }
    }
}

/// Run the figure `fig` and write its files into `out` (see [`super::figure`]).
///
/// # Errors
/// A run, theory or write failure.
pub(super) fn lag_figure(fig: &LagFigure, out: &Path, quick: bool) -> anyhow::Result<()> {
    let systems = fig
        .configs
        .iter()
        .zip(SYSTEMS)
        .map(|(&s, names)| Sys::run(s, quick, fig.quantity, names))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let (panels, plotted) = panels::draw(fig, &systems)?;
    let variant = if quick { "quick" } else { "full" };
    let mut plot = Figure::new(Some(format!("{} ({variant} run)", fig.title)), 2, panels);
    plot.panel_size = (640, 500);
    let csv = points_csv(&systems, &plotted);
    let tcsv = theory_csv(fig, &systems);

    let lags = &systems[0].ran.opt.lags;
    let mut summary =
        json!({ "figure": fig.name, "variant": variant, "lags": lags, "systems": {} });
    if fig.quantity == Quantity::Density {
        summary["normalisation"] = json!(systems[0].scale);
    }
    for group in fig.panels {
        if let Panels::Profile {
            column: Column::Row(j),
            ..
        } = group
        {
            summary["row"] = json!(j);
        }
    }
    for (si, s) in systems.iter().enumerate() {
        let mine = plotted.iter().filter(|p| p.system == si);
        let fit = agreement(mine.flat_map(|p| &p.points));
        let key_entries = s.points(fig.key_entries.iter().copied())?;
        let key_entries: Vec<_> = key_entries.iter().map(Point::json).collect();
        summary["systems"][s.key] = json!({
            "run": s.ran.json(),
            "entries_compared": fit["entries_compared"],
            "max_abs_z": fit["max_abs_z"],
            "chi2_per_entry": fit["chi2_per_entry"],
            "key_entries": key_entries,
        });
    }

    save(out, fig.stem, &csv, &tcsv, &plot, &summary)?;
    for s in &systems {
        let v = &summary["systems"][s.key];
        let mut text = format!(
            "  {:<21} max |z| {:.2} over {} entries; ",
            s.key,
            v["max_abs_z"].as_f64().unwrap_or(f64::NAN),
            v["entries_compared"],
        );
        for &(label, k, i, j) in fig.printed {
            text.push_str(label);
            match s.point(k, i, j) {
                Ok(p) => text.push_str(&fig.quantity.show(&p)),
                Err(e) => text.push_str(&e.to_string()),
            }
        }
        println!("{text}");
    }
    Ok(())
}

/// Agreement of a system's points with theory: `{entries_compared, max_abs_z, chi2_per_entry}`.
fn agreement<'a>(points: impl Iterator<Item = &'a Point>) -> serde_json::Value {
    let zs: Vec<f64> = points.map(Point::z).filter(|z| z.is_finite()).collect();
    let max_z = zs.iter().fold(0.0f64, |a, z| a.max(z.abs()));
    let chi2 = zs.iter().map(|z| z * z).sum::<f64>() / zs.len().max(1) as f64;
    json!({ "entries_compared": zs.len(), "max_abs_z": max_z, "chi2_per_entry": chi2 })
}

/// Every plotted point as `system,panel,lag,i,j,measured,error,theory,z`.
fn points_csv(systems: &[Sys], plotted: &[Plotted]) -> String {
    let mut csv = String::from("system,panel,lag,i,j,measured,error,theory,z\n");
    for Plotted {
        system,
        panel,
        points,
    } in plotted
    {
        let key = systems[*system].key;
        for p in points {
            let (lag, i, j, z) = (p.lag, p.i, p.j, p.z());
            let (value, err, theory) = (p.value, p.err, p.theory);
            writeln!(
                csv,
                "{key},{panel},{lag},{i},{j},{value},{err},{theory},{z}"
            )
            .expect("write to string");
        }
    }
    csv
}

/// The theory of [`LagFigure::theory_entries`] on each system's dense lags:
/// `system,lag,PREFIX_i_j,...`.
fn theory_csv(fig: &LagFigure, systems: &[Sys]) -> String {
    let mut csv = String::from("system,lag");
    for (i, j) in fig.theory_entries {
        write!(csv, ",{}_{i}_{j}", fig.quantity.names().prefix).expect("write to string");
    }
    csv.push('\n');
    for s in systems {
        for (q, k) in s.dense_lags().iter().enumerate() {
            write!(csv, "{},{k}", s.key).expect("write to string");
            for &(i, j) in fig.theory_entries {
                write!(csv, ",{}", s.dense[q][s.at(i, j)] / s.scale).expect("write to string");
            }
            csv.push('\n');
        }
    }
    csv
}

/// Write `STEM.csv`, `STEM_theory.csv`, `STEM.{png,svg}` and `STEM_summary.json` into `out`,
/// each atomically.
fn save(
    out: &Path,
    stem: &str,
    csv: &str,
    theory_csv: &str,
    fig: &Figure,
    summary: &serde_json::Value,
) -> anyhow::Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    write_atomic(&out.join(format!("{stem}.csv")), csv.as_bytes())?;
    write_atomic(
        &out.join(format!("{stem}_theory.csv")),
        theory_csv.as_bytes(),
    )?;
    fig.save(out, stem)?;
    write_atomic(
        &out.join(format!("{stem}_summary.json")),
        (serde_json::to_string_pretty(summary)? + "\n").as_bytes(),
    )
}
