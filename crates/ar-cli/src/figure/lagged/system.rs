//! One system of a lag figure: its run with the `[measure] lags`, its theory at those lags
//! and on a dense lag grid (one call of [`crate::theory::exact`]), and its measured entries
//! against the theory.

use super::Quantity;
use crate::figure::{announce, Ran, Shipped};
use crate::{run, theory};
use anyhow::{anyhow, Context};
use plotters::style::RGBColor;
use serde_json::json;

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

    /// The point as a summary's key entry.
    pub fn json(&self) -> serde_json::Value {
        json!({ "lag": self.lag, "i": self.i, "j": self.j, "measured": self.value,
                "error": self.err, "theory": self.theory, "z": self.z() })
    }
}

/// One system: its run, its normalisation and its theory at the measured and dense lags.
pub(super) struct Sys {
    /// Summary key.
    pub key: &'static str,
    /// Legend label.
    pub label: &'static str,
    pub color: RGBColor,
    quantity: Quantity,
    pub ran: Ran,
    /// What the entries are divided by ([`Quantity::scale`]).
    pub scale: f64,
    /// Theory at the measured lags (same order), row-major.
    lag_theory: Vec<Vec<f64>>,
    /// Theory on [`Sys::dense_lags`], row-major.
    pub dense: Vec<Vec<f64>>,
}

impl Sys {
    /// Load a shipped config, run it with its `[measure] lags`, print one line, and compute
    /// its theory.
    pub fn run(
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

    /// Entry `(i, j)` (1-based) at lag `k`, normalised.
    pub fn point(&self, k: usize, i: usize, j: usize) -> anyhow::Result<Point> {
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

    /// The points of `entries` `(k, i, j)`.
    pub fn points(
        &self,
        entries: impl Iterator<Item = (usize, usize, usize)>,
    ) -> anyhow::Result<Vec<Point>> {
        entries.map(|(k, i, j)| self.point(k, i, j)).collect()
    }

    /// The row-major index of entry `(i, j)` (1-based).
    pub fn at(&self, i: usize, j: usize) -> usize {
        (i - 1) * self.ran.sys.cells() + (j - 1)
    }

    /// The lags of the theory lines: about 40 per decade up to the largest measured lag.
    pub fn dense_lags(&self) -> Vec<usize> {
        dense_lags(self.ran.opt.lags.iter().copied().max().unwrap_or(1))
    }

    /// Dense theory line of entry `(i, j)` (1-based) against `log10 k`, normalised.
    pub fn dense_line(&self, i: usize, j: usize) -> (Vec<f64>, Vec<f64>) {
        let x = self.dense_lags().into_iter().map(|k| (k as f64).log10());
        let y = self.dense.iter().map(|c| c[self.at(i, j)] / self.scale);
        (x.collect(), y.collect())
    }
}
