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

use super::{announce, Ran, Shipped};
use crate::config::System;
use crate::output::write_atomic;
use crate::{run, theory};
use anyhow::{anyhow, Context};
use ar_core::LagCorrelations;
use ar_plot::draw::{
    Figure, Panel, Series, Style, XyPanel, C_MEASURED, C_MEASURED2, C_REFERENCE, C_THEORY,
    C_THEORY2,
};
use plotters::style::RGBColor;
use serde_json::json;
use std::fmt::Write as _;
use std::path::Path;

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

impl Quantity {
    /// The normalisation of `sys`'s entries, refusing a system without this quantity.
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

    /// The symbol in axis labels.
    fn symbol(self) -> &'static str {
        match self {
            Quantity::Density => "ρ",
            Quantity::Velocity => "v",
        }
    }

    /// The normalisation in axis labels.
    fn norm(self) -> &'static str {
        match self {
            Quantity::Density => " / (ρ/Δx)",
            Quantity::Velocity => "",
        }
    }

    /// What one entry index is called (titles, panel keys).
    fn unit(self) -> &'static str {
        match self {
            Quantity::Density => "cell",
            Quantity::Velocity => "train",
        }
    }

    /// The column prefix of the theory CSV.
    fn csv_prefix(self) -> &'static str {
        match self {
            Quantity::Density => "c",
            Quantity::Velocity => "v",
        }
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
        match self {
            Quantity::Density => {
                format!("{:.4} +- {:.4} (theory {:.4})", p.value, p.err, p.theory)
            }
            Quantity::Velocity => {
                format!("{:.3e} +- {:.1e} (theory {:.3e})", p.value, p.err, p.theory)
            }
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

/// Lags `1..=max`, about 40 per decade (for smooth theory lines).
fn dense_lags(max: usize) -> Vec<usize> {
    let mut v: Vec<usize> = (0..=200)
        .map(|q| 10f64.powf(q as f64 / 40.0).round() as usize)
        .filter(|&k| k <= max)
        .collect();
    v.dedup();
    v
}

/// A measured two-time entry `(i, j)` (1-based) at lag `lag`, with its theory, normalised.
#[derive(Debug, Clone, Copy)]
struct Point {
    lag: usize,
    i: usize,
    j: usize,
    value: f64,
    err: f64,
    theory: f64,
}

impl Point {
    /// `(value - theory) / err`.
    fn z(&self) -> f64 {
        (self.value - self.theory) / self.err
    }

    fn json(&self) -> serde_json::Value {
        json!({ "lag": self.lag, "i": self.i, "j": self.j, "measured": self.value,
                "error": self.err, "theory": self.theory, "z": self.z() })
    }
}

/// One system: its run, its normalisation and its theory at the measured and dense lags.
struct Sys {
    key: &'static str,
    label: &'static str,
    color: RGBColor,
    quantity: Quantity,
    ran: Ran,
    scale: f64,
    /// Theory at the measured lags (same order), row-major.
    lag_theory: Vec<Vec<f64>>,
    /// Theory on [`dense_lags`] of the largest measured lag.
    dense: Vec<Vec<f64>>,
}

/// Load a shipped config, run it with its `[measure] lags` and its theory.
fn run_one(
    s: Shipped,
    quick: bool,
    quantity: Quantity,
    (key, label, color): (&'static str, &'static str, RGBColor),
) -> anyhow::Result<Sys> {
    let (cfg, sys) = s.load()?;
    let scale = quantity.scale(&sys).with_context(|| s.file)?;
    let mut opt = s.options(&cfg, &sys, quick);
    opt.lags = cfg.measure.lags.clone();
    anyhow::ensure!(!opt.lags.is_empty(), "{}: no [measure] lags", s.file);
    let res = run::run(&sys, &opt).with_context(|| format!("running {}", s.file))?;
    announce(s.file, &opt, &res);
    // One theory for the measured and the dense lags.
    let max = opt.lags.iter().copied().max().unwrap_or(1);
    let all: Vec<usize> = opt.lags.iter().copied().chain(dense_lags(max)).collect();
    let th = theory::exact(&sys, &all).map_err(|e| anyhow!("theory for {key}: {e}"))?;
    anyhow::ensure!(th.lags.len() == all.len(), "{key}: no two-time theory");
    let mut dense = quantity.theory(th).with_context(|| key)?;
    let lag_theory = dense.drain(..opt.lags.len()).collect();
    let ran = Ran {
        shipped: s,
        cfg,
        sys,
        opt,
        res,
    };
    Ok(Sys {
        key,
        label,
        color,
        quantity,
        ran,
        scale,
        lag_theory,
        dense,
    })
}

impl Sys {
    /// Entry `(i, j)` (1-based) at lag `k`, normalised.
    fn point(&self, k: usize, i: usize, j: usize) -> anyhow::Result<Point> {
        let ran = &self.ran;
        let l = ran.opt.lags.iter().position(|&x| x == k);
        let l = l.ok_or_else(|| anyhow!("{}: lag {k} is not measured", ran.shipped.file))?;
        let lagged = self.quantity.measured(&ran.res);
        let lagged = lagged.ok_or_else(|| anyhow!("{}: no lagged statistics", self.key))?;
        let e = lagged.entry(l, i - 1, j - 1);
        Ok(Point {
            lag: k,
            i,
            j,
            value: e.value / self.scale,
            err: e.err / self.scale,
            theory: self.lag_theory[l][self.at(i, j)] / self.scale,
        })
    }

    /// The row-major index of entry `(i, j)` (1-based).
    fn at(&self, i: usize, j: usize) -> usize {
        (i - 1) * self.ran.sys.cells() + (j - 1)
    }

    fn dense_lags(&self) -> Vec<usize> {
        dense_lags(self.ran.opt.lags.iter().copied().max().unwrap_or(1))
    }

    /// Dense theory line of entry `(i, j)` (1-based) against `log10 k`, normalised.
    fn dense_line(&self, i: usize, j: usize) -> (Vec<f64>, Vec<f64>) {
        (
            self.dense_lags()
                .iter()
                .map(|&k| (k as f64).log10())
                .collect(),
            self.dense
                .iter()
                .map(|c| c[self.at(i, j)] / self.scale)
                .collect(),
        )
    }

    /// The points of `entries` at their lags.
    fn points(
        &self,
        entries: impl Iterator<Item = (usize, usize, usize)>,
    ) -> anyhow::Result<Vec<Point>> {
        entries.map(|(k, i, j)| self.point(k, i, j)).collect()
    }
}

fn line(
    label: Option<&str>,
    (x, y): (Vec<f64>, Vec<f64>),
    style: Style,
    color: RGBColor,
) -> Series {
    let mut s = Series::new("", x, y, style, color);
    s.label = label.map(String::from);
    s
}

/// Measured points with error bars.
fn measured(label: impl Into<String>, x: Vec<f64>, pts: &[Point], color: RGBColor) -> Series {
    let y = pts.iter().map(|p| p.value).collect();
    Series::new(label.into(), x, y, Style::Points, color)
        .with_err(pts.iter().map(|p| p.err).collect())
}

/// A panel with a zero line and an automatic y range.
fn panel(title: String, x_label: &str, y_label: String, series: Vec<Series>) -> XyPanel {
    XyPanel {
        title,
        x_label: x_label.into(),
        y_label,
        series,
        vlines: vec![],
        hlines: vec![(0.0, None)],
        x_range: None,
        y_range: None,
    }
}

/// The panels of `fig` and every plotted measured point as (system index, panel key,
/// points).
#[allow(clippy::type_complexity)]
fn draw(
    fig: &LagFigure,
    systems: &[Sys],
) -> anyhow::Result<(Vec<Panel>, Vec<(usize, String, Vec<Point>)>)> {
    let q = fig.quantity;
    let (sym, norm) = (q.symbol(), q.norm());
    let hybrid = &systems[1].ran.sys.layout().particle_cells;
    let sys0 = &systems[0].ran.sys;
    let m = sys0.cells();
    let run_lags = &systems[0].ran.opt.lags;
    let xlags: Vec<f64> = run_lags.iter().map(|&k| (k as f64).log10()).collect();
    let xr = Some((-0.1, xlags.last().copied().unwrap_or(3.0) + 0.1));
    let mut letters = ('a'..='z').map(|c| c.to_string());
    let mut letter = move || letters.next().expect("at most 26 panels");
    let (mut panels, mut all) = (vec![], vec![]);
    for group in fig.panels {
        match *group {
            Panels::Profile {
                lags,
                column,
                theory,
            } => {
                let (x_label, xs, range, interface) = q.axis(m, sys0.dx(), hybrid.end);
                let (title, key, sub) = column.names();
                for &k in lags {
                    let mut series = vec![];
                    for (si, s) in systems.iter().enumerate() {
                        let pts = s.points((1..=m).map(|i| (k, i, column.j(i))))?;
                        let th = pts.iter().map(|p| p.theory).collect();
                        let label = (si == 0).then_some(theory);
                        series.push(line(label, (xs.clone(), th), Style::Line, s.color));
                        series.push(measured(s.label, xs.clone(), &pts, s.color));
                        all.push((si, format!("{key}_k{k}"), pts));
                    }
                    let title = format!("({}) {title}, lag k = {k}", letter());
                    let y_label = format!("⟨δ{sym}ᵢ(t+k) δ{sym}{sub}(t)⟩{norm}");
                    let mut p = panel(title, x_label, y_label, series);
                    p.vlines = vec![interface];
                    p.x_range = Some(range);
                    panels.push(Panel::Xy(p));
                }
            }
            Panels::Auto { cells, theory } => {
                let unit = q.unit();
                for &c in cells {
                    let mut series = vec![];
                    for (si, s) in systems.iter().enumerate() {
                        let pts = s.points(run_lags.iter().map(|&k| (k, c, c)))?;
                        let label = (si == 0).then_some(theory);
                        series.push(line(label, s.dense_line(c, c), Style::Line, s.color));
                        series.push(measured(s.label, xlags.clone(), &pts, s.color));
                        all.push((si, format!("autocorrelation_{unit}{c}"), pts));
                    }
                    let region = if hybrid.contains(&(c - 1)) {
                        "particle region"
                    } else {
                        "continuum"
                    };
                    let title = format!("({}) {unit} {c} ({region}) vs lag", letter());
                    let y_label = format!("⟨δ{sym}_{c}(t+k) δ{sym}_{c}(t)⟩{norm}");
                    let mut p = panel(title, "log₁₀ k", y_label, series);
                    p.x_range = xr;
                    panels.push(Panel::Xy(p));
                }
            }
            Panels::Pair {
                pair: (pi, pj),
                systems: which,
            } => {
                for &si in which {
                    let s = &systems[si];
                    let reference = systems[0].dense_line(pi, pj);
                    let label = Some("particles theory (symmetric)");
                    let mut series = vec![line(label, reference, Style::Dashed, C_REFERENCE)];
                    for (n, (i, j), color) in [(0, (pi, pj), C_MEASURED), (1, (pj, pi), C_THEORY)] {
                        let pts = s.points(run_lags.iter().map(|&k| (k, i, j)))?;
                        let label = (n == 0).then_some("lines: exact theory");
                        series.push(line(label, s.dense_line(i, j), Style::Line, color));
                        let name = format!("({i}, {j}) measured");
                        series.push(measured(name, xlags.clone(), &pts, color));
                        all.push((si, format!("interface_{i}_{j}"), pts));
                    }
                    let title = format!(
                        "({}) {}: (i, j) = ({pi}, {pj}) vs ({pj}, {pi})",
                        letter(),
                        s.label
                    );
                    let y_label = format!("⟨δ{sym}ᵢ(t+k) δ{sym}ⱼ(t)⟩{norm}");
                    let mut p = panel(title, "log₁₀ k", y_label, series);
                    p.x_range = xr;
                    panels.push(Panel::Xy(p));
                }
            }
        }
    }
    Ok((panels, all))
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
        .map(|(&s, names)| run_one(s, quick, fig.quantity, names))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let (panels, all) = draw(fig, &systems)?;
    let variant = if quick { "quick" } else { "full" };
    let mut plot = Figure::new(Some(format!("{} ({variant} run)", fig.title)), 2, panels);
    plot.panel_size = (640, 500);

    let keys: Vec<&str> = systems.iter().map(|s| s.key).collect();
    let csv = points_csv(&keys, &all);
    let mut tcsv = String::from("system,lag");
    for (i, j) in fig.theory_entries {
        write!(tcsv, ",{}_{i}_{j}", fig.quantity.csv_prefix()).expect("write to string");
    }
    tcsv.push('\n');
    for s in &systems {
        for (q, k) in s.dense_lags().iter().enumerate() {
            write!(tcsv, "{},{k}", s.key).expect("write to string");
            for &(i, j) in fig.theory_entries {
                write!(tcsv, ",{}", s.dense[q][s.at(i, j)] / s.scale).expect("write to string");
            }
            tcsv.push('\n');
        }
    }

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
        let fit = agreement(
            all.iter()
                .filter(|(x, _, _)| *x == si)
                .flat_map(|(_, _, p)| p),
        );
        let key_entries: Vec<_> = s
            .points(fig.key_entries.iter().copied())?
            .iter()
            .map(Point::json)
            .collect();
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

/// Every plotted point as `system,panel,lag,i,j,measured,error,theory,z`; `all` holds
/// (system index, panel key, points) and `keys` the system names.
fn points_csv(keys: &[&str], all: &[(usize, String, Vec<Point>)]) -> String {
    let mut csv = String::from("system,panel,lag,i,j,measured,error,theory,z\n");
    for (si, key, pts) in all {
        for p in pts {
            writeln!(
                csv,
                "{},{key},{},{},{},{},{},{},{}",
                keys[*si],
                p.lag,
                p.i,
                p.j,
                p.value,
                p.err,
                p.theory,
                p.z()
            )
            .expect("write to string");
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
