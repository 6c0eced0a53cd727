//! Dynamic correlations (`arsim figure dynamics`): the two-time correlations
//! `<d rho_i(t + k) d rho_j(t)>` of the open equilibrium diffusion system (20 cells,
//! `rho = 1000` at both ends, `lambda = 0.025`, lattice walkers) for pure particles, the
//! stochastic hybrid and the deterministic hybrid (particles in cells 1..10), measured with
//! batch-means errors and overlaid with the exact theory `A^k C` (see `docs/dynamics.md`).
//!
//! Panels (entries normalised by `rho/dx`, cells 1-based):
//!
//! - (a)–(d) the diagonal `<d rho_i(t + k) d rho_i(t)>` across the grid at `k = 1, 10, 100,
//!   1000`;
//! - (e), (f) the autocorrelation of cell 5 (deep in the particle region) and of cell 15 (in
//!   the continuum) against the lag;
//! - (g), (h) the interface pair `(11, 10)` and `(10, 11)` against the lag, for the
//!   stochastic and the deterministic hybrid (equal for a time-reversible system; the pure
//!   particle theory, dashed grey, is the reference).
//!
//! Files: `dynamics.{png,svg}`, `dynamics.csv` (every plotted measured entry:
//! `system,panel,lag,i,j,measured,error,theory,z`), `dynamics_theory.csv` (the theory lines
//! on a dense set of lags) and `dynamics_summary.json` (max |z| per system and the key
//! numbers).

use super::lagged::{self, dense_lags, measured, Point};
use super::{shipped, Ran, Shipped};
use crate::config::System;
use crate::theory;
use anyhow::anyhow;
use ar_plot::draw::{
    Figure, Panel, Series, Style, XyPanel, C_MEASURED, C_MEASURED2, C_REFERENCE, C_THEORY2,
};
use plotters::style::RGBColor;
use serde_json::json;
use std::fmt::Write as _;
use std::path::Path;

const QUICK: u64 = 6_000_000;
const PARTICLES: Shipped = shipped!("dynamics-particles.toml", QUICK);
const STOCHASTIC: Shipped = shipped!("dynamics-stochastic-hybrid.toml", QUICK);
const DETERMINISTIC: Shipped = shipped!("dynamics-deterministic-hybrid.toml", QUICK);

/// The shipped configs of the dynamics figure.
pub fn configs() -> [Shipped; 3] {
    [PARTICLES, STOCHASTIC, DETERMINISTIC]
}

/// Lags of the diagonal panels.
pub const DIAGONAL_LAGS: [usize; 4] = [1, 10, 100, 1000];
/// Cells (1-based) whose autocorrelation is drawn against the lag.
pub const AUTO_CELLS: [usize; 2] = [5, 15];
/// The interface pair (1-based): `(11, 10)` and its transpose.
pub const PAIR: (usize, usize) = (11, 10);

/// One system: its run, its theory at the measured lags and on a dense set of lags.
struct Sys {
    key: &'static str,
    label: &'static str,
    color: RGBColor,
    ran: Ran,
    /// Theory `A^k C` at the measured lags (same order), row-major.
    lag_theory: Vec<Vec<f64>>,
    /// Theory on [`dense_lags`].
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
    let (sys, opt) = (&ran.sys, &ran.opt);
    let max = opt.lags.iter().copied().max().unwrap_or(1);
    // One theory for the measured and the dense lags.
    let all: Vec<usize> = opt.lags.iter().copied().chain(dense_lags(max)).collect();
    let th = theory::exact(sys, &all).map_err(|e| anyhow!("theory for {key}: {e}"))?;
    let mut lags = th.lags.into_iter().map(|l| l.density);
    let lag_theory = lags.by_ref().take(opt.lags.len()).collect();
    let dense = lags.collect();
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
    fn scale(&self) -> anyhow::Result<f64> {
        match &self.ran.sys {
            System::Diffusion(d) => Ok(d.left_density / d.grid.dx()),
            System::Train(_) | System::Exclusion(_) => {
                anyhow::bail!("the dynamics figure is a diffusion figure")
            }
        }
    }

    fn lag_index(&self, k: usize) -> anyhow::Result<usize> {
        self.ran
            .opt
            .lags
            .iter()
            .position(|&l| l == k)
            .ok_or_else(|| anyhow!("{}: lag {k} is not measured", self.ran.shipped.file))
    }

    /// Entry `(i, j)` (1-based) at lag `k`, normalised.
    fn point(&self, k: usize, i: usize, j: usize) -> anyhow::Result<Point> {
        let l = self.lag_index(k)?;
        let m = self.ran.sys.cells();
        let s = self.scale()?;
        let lagged = &self
            .ran
            .res
            .lagged
            .as_ref()
            .ok_or_else(|| anyhow!("no lagged statistics"))?
            .0;
        let e = lagged.entry(l, i - 1, j - 1);
        Ok(Point {
            lag: k,
            i,
            j,
            value: e.value / s,
            err: e.err / s,
            theory: self.lag_theory[l][(i - 1) * m + (j - 1)] / s,
        })
    }

    /// Dense theory line of entry `(i, j)` (1-based) against `log10 k`.
    fn dense_line(&self, i: usize, j: usize) -> anyhow::Result<(Vec<f64>, Vec<f64>)> {
        let m = self.ran.sys.cells();
        let s = self.scale()?;
        let max = self.ran.opt.lags.iter().copied().max().unwrap_or(1);
        let ks = dense_lags(max);
        Ok((
            ks.iter().map(|&k| (k as f64).log10()).collect(),
            self.dense
                .iter()
                .map(|c| c[(i - 1) * m + (j - 1)] / s)
                .collect(),
        ))
    }
}

fn line(label: Option<String>, x: Vec<f64>, y: Vec<f64>, style: Style, color: RGBColor) -> Series {
    let mut s = Series::new("", x, y, style, color);
    s.label = label;
    s
}

/// Run the dynamics figure and write its files into `out` (see [`super::figure`]).
///
/// # Errors
/// A run, theory or write failure.
pub fn dynamics(out: &Path, quick: bool) -> anyhow::Result<()> {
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
    let sys0 = &systems[0].ran.sys;
    let m = sys0.cells();
    let dx = sys0.dx();
    let interface = systems[1].ran.sys.layout().particle_cells.end as f64 * dx;
    let xcells: Vec<f64> = (0..m).map(|i| (i as f64 + 0.5) * dx).collect();
    let letters = ["a", "b", "c", "d", "e", "f", "g", "h"];
    let mut panels = vec![];
    // (system index, panel key, points) for the CSV and the z summary.
    let mut all: Vec<(usize, String, Vec<Point>)> = vec![];

    for (p, &k) in DIAGONAL_LAGS.iter().enumerate() {
        let mut series = vec![];
        for (si, s) in systems.iter().enumerate() {
            let pts = (1..=m)
                .map(|i| s.point(k, i, i))
                .collect::<anyhow::Result<Vec<_>>>()?;
            series.push(line(
                (si == 0).then(|| "lines: exact theory A^k C".to_string()),
                xcells.clone(),
                pts.iter().map(|p| p.theory).collect(),
                Style::Line,
                s.color,
            ));
            series.push(measured(s.label, xcells.clone(), &pts, s.color));
            all.push((si, format!("diagonal_k{k}"), pts));
        }
        panels.push(Panel::Xy(XyPanel {
            title: format!("({}) diagonal, lag k = {k}", letters[p]),
            x_label: "x".into(),
            y_label: "⟨δρᵢ(t+k) δρᵢ(t)⟩ / (ρ/Δx)".into(),
            series,
            vlines: vec![interface],
            hlines: vec![(0.0, None)],
            x_range: Some((0.0, m as f64 * dx)),
            y_range: None,
        }));
    }

    let lags = systems[0].ran.opt.lags.clone();
    let xlags: Vec<f64> = lags.iter().map(|&k| (k as f64).log10()).collect();
    let xr = Some((-0.1, xlags.last().copied().unwrap_or(3.0) + 0.1));
    for (p, &c) in AUTO_CELLS.iter().enumerate() {
        let mut series = vec![];
        for (si, s) in systems.iter().enumerate() {
            let pts = lags
                .iter()
                .map(|&k| s.point(k, c, c))
                .collect::<anyhow::Result<Vec<_>>>()?;
            let (lx, ly) = s.dense_line(c, c)?;
            series.push(line(
                (si == 0).then(|| "lines: exact theory".to_string()),
                lx,
                ly,
                Style::Line,
                s.color,
            ));
            series.push(measured(s.label, xlags.clone(), &pts, s.color));
            all.push((si, format!("autocorrelation_cell{c}"), pts));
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
            title: format!("({}) cell {c} ({region}) vs lag", letters[4 + p]),
            x_label: "log₁₀ k".into(),
            y_label: format!("⟨δρ_{c}(t+k) δρ_{c}(t)⟩ / (ρ/Δx)"),
            series,
            vlines: vec![],
            hlines: vec![(0.0, None)],
            x_range: xr,
            y_range: None,
        }));
    }

    let (pi, pj) = PAIR;
    for (p, si) in [1usize, 2].into_iter().enumerate() {
        let s = &systems[si];
        let mut series = vec![];
        let (lx, ly) = systems[0].dense_line(pi, pj)?;
        series.push(line(
            Some("particles theory (symmetric)".into()),
            lx,
            ly,
            Style::Dashed,
            C_REFERENCE,
        ));
        for (n, (i, j), color) in [
            (0, (pi, pj), C_MEASURED),
            (1, (pj, pi), ar_plot::draw::C_THEORY),
        ] {
            let pts = lags
                .iter()
                .map(|&k| s.point(k, i, j))
                .collect::<anyhow::Result<Vec<_>>>()?;
            let (lx, ly) = s.dense_line(i, j)?;
            series.push(line(
                (n == 0).then(|| "lines: exact theory".to_string()),
                lx,
                ly,
                Style::Line,
                color,
            ));
            series.push(measured(
                format!("({i}, {j}) measured"),
                xlags.clone(),
                &pts,
                color,
            ));
            all.push((si, format!("interface_{i}_{j}"), pts));
        }
        panels.push(Panel::Xy(XyPanel {
            title: format!(
                "({}) {}: (i, j) = ({pi}, {pj}) vs ({pj}, {pi})",
                letters[6 + p],
                s.label
            ),
            x_label: "log₁₀ k".into(),
            y_label: "⟨δρᵢ(t+k) δρⱼ(t)⟩ / (ρ/Δx)".into(),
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
            "Two-time correlations, open equilibrium diffusion, lattice walkers ({variant} run)"
        )),
        2,
        panels,
    );
    fig.panel_size = (640, 500);

    let keys: Vec<&str> = systems.iter().map(|s| s.key).collect();
    let csv = lagged::points_csv(&keys, &all);
    let dense_ks = dense_lags(lags.iter().copied().max().unwrap_or(1));
    let mut tcsv = String::from("system,lag");
    let entries = [(5, 5), (10, 10), (15, 15), (15, 5), (pi, pj), (pj, pi)];
    for (i, j) in entries {
        write!(tcsv, ",c_{i}_{j}").expect("write to string");
    }
    tcsv.push('\n');
    for s in &systems {
        let sc = s.scale()?;
        for (q, k) in dense_ks.iter().enumerate() {
            write!(tcsv, "{},{k}", s.key).expect("write to string");
            for (i, j) in entries {
                write!(tcsv, ",{}", s.dense[q][(i - 1) * m + (j - 1)] / sc)
                    .expect("write to string");
            }
            tcsv.push('\n');
        }
    }

    let mut summary = json!({
        "figure": "dynamics",
        "variant": variant,
        "normalisation": systems[0].scale()?,
        "lags": lags,
        "systems": {},
    });
    for (si, s) in systems.iter().enumerate() {
        let fit = lagged::agreement(
            all.iter()
                .filter(|(x, _, _)| *x == si)
                .flat_map(|(_, _, p)| p),
        );
        let key_entries: Vec<serde_json::Value> = [
            (1000, 5, 5),
            (1000, 10, 10),
            (1000, 15, 5),
            (100, 5, 5),
            (10, 15, 15),
            (10, pi, pj),
            (10, pj, pi),
            (1, pi, pj),
            (1, pj, pi),
        ]
        .iter()
        .map(|&(k, i, j)| s.point(k, i, j).map(|p| lagged::entry_json(&p)))
        .collect::<anyhow::Result<_>>()?;
        summary["systems"][s.key] = lagged::system_json(&s.ran, &fit, key_entries);
    }

    lagged::save(out, "dynamics", &csv, &tcsv, &fig, &summary)?;
    for s in &systems {
        let v = &summary["systems"][s.key];
        let f = |k: usize, i: usize, j: usize| -> String {
            match s.point(k, i, j) {
                Ok(p) => format!("{:.4} +- {:.4} (theory {:.4})", p.value, p.err, p.theory),
                Err(e) => e.to_string(),
            }
        };
        println!(
            "  {:<21} max |z| {:.2} over {} entries; k=1000 (5,5) {}, (10,10) {}; k=10 (11,10) {}, (10,11) {}",
            s.key,
            v["max_abs_z"].as_f64().unwrap_or(f64::NAN),
            v["entries_compared"],
            f(1000, 5, 5),
            f(1000, 10, 10),
            f(10, pi, pj),
            f(10, pj, pi),
        );
    }
    Ok(())
}
