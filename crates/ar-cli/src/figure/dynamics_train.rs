//! Dynamic velocity correlations of the train model (`arsim figure dynamics-train`): the
//! two-time correlations `<dv_i(t + k) dv_j(t)>` (lag `k` in steps of `dt = 0.05 tau`) of 20
//! trains, `tau = 1`, platforms of 100 passengers at velocities -1 (left) and +1 (right), for
//! pure particle trains, the stochastic train hybrid and the deterministic train hybrid
//! (particle trains 1..10), measured with batch-means errors and overlaid with the exact
//! discrete-time theory `J A^k C J^T` (see `docs/dynamics.md`).
//!
//! Panels (trains 1-based, velocities unnormalised as in Figures 6 and 7):
//!
//! - (a)–(d) row `j = 6` across the trains, `<dv_i(t + k) dv_6(t)>`, at `k = 1, 10, 100,
//!   1000`;
//! - (e), (f) the autocorrelation of train 6 (particle region) and of train 15 (continuum of
//!   the hybrids) against the lag.
//!
//! Files: `dynamics_train.{png,svg}`, `dynamics_train.csv` (every plotted measured entry:
//! `system,panel,lag,i,j,measured,error,theory,z`), `dynamics_train_theory.csv` (the theory
//! lines on a dense set of lags) and `dynamics_train_summary.json` (max |z| per system and
//! key numbers).
//!
//! Theory: [`crate::theory::exact`] fills the velocity lags from the discrete-time step map
//! of the driver's own step ([`ar_theory::train::discrete_hybrid`], every layout).

use super::lagged::{self, dense_lags, measured, Point};
use super::{shipped, Ran, Shipped};
use crate::config::System;
use crate::theory;
use anyhow::{anyhow, Context};
use ar_plot::draw::{Figure, Panel, Series, Style, XyPanel, C_MEASURED, C_MEASURED2, C_THEORY2};
use plotters::style::RGBColor;
use serde_json::json;
use std::fmt::Write as _;
use std::path::Path;

const QUICK: u64 = 4_000_000;
const PARTICLES: Shipped = shipped!("dynamics-train-particles.toml", QUICK);
const STOCHASTIC: Shipped = shipped!("dynamics-train-stochastic-hybrid.toml", QUICK);
const DETERMINISTIC: Shipped = shipped!("dynamics-train-deterministic-hybrid.toml", QUICK);

/// The shipped configs of the train dynamics figure.
pub fn configs() -> [Shipped; 3] {
    [PARTICLES, STOCHASTIC, DETERMINISTIC]
}

/// Lags of the row panels.
pub const ROW_LAGS: [usize; 4] = [1, 10, 100, 1000];
/// The row `j` (1-based) of the row panels.
pub const ROW: usize = 6;
/// Trains (1-based) whose autocorrelation is drawn against the lag.
pub const AUTO_TRAINS: [usize; 2] = [6, 15];

/// Row-major `M x M` velocity lag matrices `<dv(t + k) dv(t)^T>` of `sys` at `lags`
/// (`theory::exact` builds them from the discrete-time step map for every train layout).
fn velocity_lags(sys: &System, lags: &[usize]) -> anyhow::Result<Vec<Vec<f64>>> {
    let th = theory::exact(sys, lags).map_err(|e| anyhow!("theory: {e}"))?;
    anyhow::ensure!(
        th.lags.len() == lags.len(),
        "no two-time theory for this layout"
    );
    th.lags
        .into_iter()
        .map(|l| {
            l.velocity
                .ok_or_else(|| anyhow!("no velocity theory at lag {}", l.k))
        })
        .collect()
}

/// One system: its run and its velocity theory at the measured and the dense lags.
struct Sys {
    key: &'static str,
    label: &'static str,
    color: RGBColor,
    ran: Ran,
    lag_theory: Vec<Vec<f64>>,
    dense: Vec<Vec<f64>>,
}

fn run_one(
    s: Shipped,
    quick: bool,
    key: &'static str,
    label: &'static str,
    color: RGBColor,
) -> anyhow::Result<Sys> {
    let ran = lagged::run_lagged(s, quick)?;
    anyhow::ensure!(
        matches!(ran.sys, System::Train(_)),
        "{}: not a train",
        s.file
    );
    let (sys, opt) = (&ran.sys, &ran.opt);
    let max = opt.lags.iter().copied().max().unwrap_or(1);
    // One theory for the measured and the dense lags.
    let all: Vec<usize> = opt.lags.iter().copied().chain(dense_lags(max)).collect();
    let mut dense = velocity_lags(sys, &all).with_context(|| key)?;
    let lag_theory = dense.drain(..opt.lags.len()).collect();
    Ok(Sys {
        key,
        label,
        color,
        lag_theory,
        dense,
        ran,
    })
}

impl Sys {
    /// Entry `(i, j)` (1-based) at lag `k`.
    fn point(&self, k: usize, i: usize, j: usize) -> anyhow::Result<Point> {
        let l = self
            .ran
            .opt
            .lags
            .iter()
            .position(|&x| x == k)
            .ok_or_else(|| anyhow!("{}: lag {k} is not measured", self.ran.shipped.file))?;
        let m = self.ran.sys.cells();
        let lv = self
            .ran
            .res
            .lagged
            .as_ref()
            .and_then(|(_, v)| v.as_ref())
            .ok_or_else(|| anyhow!("{}: no lagged velocity statistics", self.key))?;
        let e = lv.entry(l, i - 1, j - 1);
        Ok(Point {
            lag: k,
            i,
            j,
            value: e.value,
            err: e.err,
            theory: self.lag_theory[l][(i - 1) * m + (j - 1)],
        })
    }

    /// Dense theory line of entry `(i, j)` (1-based) against `log10 k`.
    fn dense_line(&self, i: usize, j: usize) -> (Vec<f64>, Vec<f64>) {
        let m = self.ran.sys.cells();
        let max = self.ran.opt.lags.iter().copied().max().unwrap_or(1);
        (
            dense_lags(max)
                .iter()
                .map(|&k| (k as f64).log10())
                .collect(),
            self.dense
                .iter()
                .map(|c| c[(i - 1) * m + (j - 1)])
                .collect(),
        )
    }
}

fn theory_series(first: bool, x: Vec<f64>, y: Vec<f64>, color: RGBColor) -> Series {
    let mut s = Series::new("", x, y, Style::Line, color);
    s.label = first.then(|| "lines: exact theory J A^k C J^T".to_string());
    s
}

/// Run the train dynamics figure and write its files into `out` (see [`super::figure`]).
///
/// # Errors
/// A run, theory or write failure.
pub fn dynamics_train(out: &Path, quick: bool) -> anyhow::Result<()> {
    let systems = [
        run_one(PARTICLES, quick, "particles", "particles", C_MEASURED)?,
        run_one(
            STOCHASTIC,
            quick,
            "stochastic_hybrid",
            "stochastic hybrid",
            C_THEORY2,
        )?,
        run_one(
            DETERMINISTIC,
            quick,
            "deterministic_hybrid",
            "deterministic hybrid",
            C_MEASURED2,
        )?,
    ];
    let m = systems[0].ran.sys.cells();
    let interface = systems[1].ran.sys.layout().particle_cells.end as f64 + 0.5;
    let xtrains: Vec<f64> = (1..=m).map(|i| i as f64).collect();
    let letters = ["a", "b", "c", "d", "e", "f"];
    let mut panels = vec![];
    let mut all: Vec<(usize, String, Vec<Point>)> = vec![];

    for (p, &k) in ROW_LAGS.iter().enumerate() {
        let mut series = vec![];
        for (si, s) in systems.iter().enumerate() {
            let pts = (1..=m)
                .map(|i| s.point(k, i, ROW))
                .collect::<anyhow::Result<Vec<_>>>()?;
            series.push(theory_series(
                si == 0,
                xtrains.clone(),
                pts.iter().map(|p| p.theory).collect(),
                s.color,
            ));
            series.push(measured(s.label, xtrains.clone(), &pts, s.color));
            all.push((si, format!("row{ROW}_k{k}"), pts));
        }
        panels.push(Panel::Xy(XyPanel {
            title: format!("({}) row j = {ROW}, lag k = {k}", letters[p]),
            x_label: "train i".into(),
            y_label: format!("⟨δvᵢ(t+k) δv_{ROW}(t)⟩"),
            series,
            vlines: vec![interface],
            hlines: vec![(0.0, None)],
            x_range: Some((0.5, m as f64 + 0.5)),
            y_range: None,
        }));
    }

    let lags = systems[0].ran.opt.lags.clone();
    let xlags: Vec<f64> = lags.iter().map(|&k| (k as f64).log10()).collect();
    let xr = Some((-0.1, xlags.last().copied().unwrap_or(3.0) + 0.1));
    for (p, &c) in AUTO_TRAINS.iter().enumerate() {
        let mut series = vec![];
        for (si, s) in systems.iter().enumerate() {
            let pts = lags
                .iter()
                .map(|&k| s.point(k, c, c))
                .collect::<anyhow::Result<Vec<_>>>()?;
            let (lx, ly) = s.dense_line(c, c);
            series.push(theory_series(si == 0, lx, ly, s.color));
            series.push(measured(s.label, xlags.clone(), &pts, s.color));
            all.push((si, format!("autocorrelation_train{c}"), pts));
        }
        let region = if systems[1]
            .ran
            .sys
            .layout()
            .particle_cells
            .contains(&(c - 1))
        {
            "particle region"
        } else {
            "continuum"
        };
        panels.push(Panel::Xy(XyPanel {
            title: format!("({}) train {c} ({region}) vs lag", letters[4 + p]),
            x_label: "log₁₀ k".into(),
            y_label: format!("⟨δv_{c}(t+k) δv_{c}(t)⟩"),
            series,
            vlines: vec![],
            hlines: vec![(0.0, None)],
            x_range: xr,
            y_range: None,
        }));
    }

    let variant = if quick { "quick" } else { "full" };
    let mut fig = Figure::new(
        Some(format!(
            "Two-time velocity correlations, train model, platforms v = -1 / +1 ({variant} run)"
        )),
        2,
        panels,
    );
    fig.panel_size = (640, 500);

    let keys: Vec<&str> = systems.iter().map(|s| s.key).collect();
    let csv = lagged::points_csv(&keys, &all);
    let dense_ks = dense_lags(lags.iter().copied().max().unwrap_or(1));
    let entries = [(6, 6), (15, 15), (10, 6), (15, 6), (20, 6)];
    let mut tcsv = String::from("system,lag");
    for (i, j) in entries {
        write!(tcsv, ",v_{i}_{j}").expect("write to string");
    }
    tcsv.push('\n');
    for s in &systems {
        for (q, k) in dense_ks.iter().enumerate() {
            write!(tcsv, "{},{k}", s.key).expect("write to string");
            for (i, j) in entries {
                write!(tcsv, ",{}", s.dense[q][(i - 1) * m + (j - 1)]).expect("write to string");
            }
            tcsv.push('\n');
        }
    }

    let key_lags = [(1, 6, 6), (10, 6, 6), (100, 6, 6), (1000, 6, 6)];
    let key_lags = key_lags
        .into_iter()
        .chain([(10, 15, 15), (100, 15, 15), (1000, 15, 15)])
        .chain([(100, 15, 6), (1000, 15, 6), (1000, 20, 6)]);
    let key_lags: Vec<(usize, usize, usize)> = key_lags.collect();
    let mut summary = json!({
        "figure": "dynamics-train",
        "variant": variant,
        "row": ROW,
        "lags": lags,
        "systems": {},
    });
    for (si, s) in systems.iter().enumerate() {
        let fit = lagged::agreement(
            all.iter()
                .filter(|(x, _, _)| *x == si)
                .flat_map(|(_, _, p)| p),
        );
        let key_entries: Vec<serde_json::Value> = key_lags
            .iter()
            .map(|&(k, i, j)| s.point(k, i, j).map(|p| lagged::entry_json(&p)))
            .collect::<anyhow::Result<_>>()?;
        summary["systems"][s.key] = lagged::system_json(&s.ran, &fit, key_entries);
    }

    lagged::save(out, "dynamics_train", &csv, &tcsv, &fig, &summary)?;
    for s in &systems {
        let v = &summary["systems"][s.key];
        let f = |k: usize, i: usize, j: usize| -> String {
            match s.point(k, i, j) {
                Ok(p) => format!("{:.3e} +- {:.1e} (theory {:.3e})", p.value, p.err, p.theory),
                Err(e) => e.to_string(),
            }
        };
        println!(
            "  {:<21} max |z| {:.2} over {} entries; (6,6) k=10 {}, k=1000 {}; (15,6) k=1000 {}; (15,15) k=100 {}",
            s.key,
            v["max_abs_z"].as_f64().unwrap_or(f64::NAN),
            v["entries_compared"],
            f(10, 6, 6),
            f(1000, 6, 6),
            f(1000, 15, 6),
            f(100, 15, 15),
        );
    }
    Ok(())
}
