//! Pieces shared by the two dynamics figures (`dynamics`, `dynamics-train`): running a
//! shipped config with its lags, the measured-vs-theory point, the dense lag grid of the
//! theory lines, and the per-system agreement summary.

use super::{Ran, Shipped};
use crate::output::write_atomic;
use crate::run;
use anyhow::Context;
use ar_plot::draw::Figure;
use ar_plot::draw::{Series, Style};
use plotters::style::RGBColor;
use std::fmt::Write as _;
use std::path::Path;

/// Lags `1..=max`, about 40 per decade (for smooth theory lines).
pub(super) fn dense_lags(max: usize) -> Vec<usize> {
    let mut v: Vec<usize> = (0..=200)
        .map(|q| 10f64.powf(q as f64 / 40.0).round() as usize)
        .filter(|&k| k <= max)
        .collect();
    v.dedup();
    v
}

/// Load a shipped config, run it with its `[measure] lags`, and print one line.
pub(super) fn run_lagged(s: Shipped, quick: bool) -> anyhow::Result<Ran> {
    let (cfg, sys) = s.load()?;
    let mut opt = s.options(&cfg, &sys, quick);
    opt.lags = cfg.measure.lags.clone();
    anyhow::ensure!(!opt.lags.is_empty(), "{}: no [measure] lags", s.file);
    let res = run::run(&sys, &opt).with_context(|| format!("running {}", s.file))?;
    println!(
        "  {}: {} steps x {} replicas, {} samples, {:.1} s",
        s.file,
        opt.steps,
        opt.replicas.end - opt.replicas.start,
        res.density.count(),
        res.wall_seconds
    );
    Ok(Ran {
        shipped: s,
        cfg,
        sys,
        opt,
        res,
    })
}

/// A measured two-time entry `(i, j)` (1-based) at lag `lag`, with its theory.
#[derive(Debug, Clone, Copy)]
pub(super) struct Point {
    pub lag: usize,
    pub i: usize,
    pub j: usize,
    pub value: f64,
    pub err: f64,
    pub theory: f64,
}

impl Point {
    /// `(value - theory) / err`.
    pub fn z(&self) -> f64 {
        (self.value - self.theory) / self.err
    }
}

/// Measured points with error bars.
pub(super) fn measured(
    label: impl Into<String>,
    x: Vec<f64>,
    pts: &[Point],
    color: RGBColor,
) -> Series {
    Series::new(
        label.into(),
        x,
        pts.iter().map(|p| p.value).collect(),
        Style::Points,
        color,
    )
    .with_err(pts.iter().map(|p| p.err).collect())
}

/// Agreement of a system's points with theory: `{entries_compared, max_abs_z, chi2_per_entry}`.
pub(super) fn agreement<'a>(points: impl Iterator<Item = &'a Point>) -> serde_json::Value {
    let zs: Vec<f64> = points.map(Point::z).filter(|z| z.is_finite()).collect();
    let max_z = zs.iter().fold(0.0f64, |a, z| a.max(z.abs()));
    let chi2 = zs.iter().map(|z| z * z).sum::<f64>() / zs.len().max(1) as f64;
    serde_json::json!({ "entries_compared": zs.len(), "max_abs_z": max_z, "chi2_per_entry": chi2 })
}

/// A system's summary: its run, its agreement with theory (from [`agreement`]) and the
/// key entries.
pub(super) fn system_json(
    ran: &Ran,
    fit: &serde_json::Value,
    key_entries: Vec<serde_json::Value>,
) -> serde_json::Value {
    serde_json::json!({
        "run": ran.json(),
        "entries_compared": fit["entries_compared"],
        "max_abs_z": fit["max_abs_z"],
        "chi2_per_entry": fit["chi2_per_entry"],
        "key_entries": key_entries,
    })
}

/// The JSON of a key entry.
pub(super) fn entry_json(p: &Point) -> serde_json::Value {
    serde_json::json!({ "lag": p.lag, "i": p.i, "j": p.j, "measured": p.value, "error": p.err,
                        "theory": p.theory, "z": p.z() })
}

/// Every plotted point as `system,panel,lag,i,j,measured,error,theory,z`; `all` holds
/// (system index, panel key, points) and `keys` the system names.
pub(super) fn points_csv(keys: &[&str], all: &[(usize, String, Vec<Point>)]) -> String {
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
pub(super) fn save(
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
