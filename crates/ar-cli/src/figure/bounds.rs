//! What the boundary figures ([`super::morphogen`], [`super::periodic`]) share: per-cell
//! statistics of a run with batch-means errors, normalised the way the figures plot them,
//! against a theory, and their CSV.

use super::Ran;
use crate::config::System;
use crate::theory;
use anyhow::anyhow;
use ar_core::stats::Moments;
use serde_json::json;
use std::fmt::Write as _;

/// One quantity per cell: measured, its batch-means error, and a theory.
#[derive(Debug, Clone)]
pub struct Profile {
    /// Measured value per cell.
    pub value: Vec<f64>,
    /// Batch-means error per cell.
    pub err: Vec<f64>,
    /// Theory per cell.
    pub theory: Vec<f64>,
}

impl Profile {
    /// Evaluate `f(moments, cell)` on the whole run and on its batches, `g(cell)` for the
    /// theory.
    pub fn of(ran: &Ran, f: impl Fn(&Moments, usize) -> f64, g: impl Fn(usize) -> f64) -> Self {
        let st = &ran.res.density;
        let total = st.total();
        let m = ran.sys.cells();
        Self {
            value: (0..m).map(|i| f(&total, i)).collect(),
            err: (0..m).map(|i| st.batch_error(|b| f(b, i))).collect(),
            theory: (0..m).map(g).collect(),
        }
    }

    /// `(value - theory) / err` per cell.
    pub fn z(&self) -> Vec<f64> {
        (0..self.value.len())
            .map(|i| (self.value[i] - self.theory[i]) / self.err[i])
            .collect()
    }

    /// The largest `|z|`.
    pub fn max_abs_z(&self) -> f64 {
        self.z().iter().fold(0.0f64, |a, z| a.max(z.abs()))
    }
}

/// The exact theory of a system, with a clear error.
pub fn exact(sys: &System, what: &str) -> anyhow::Result<theory::Moments> {
    theory::exact(sys, &[]).map_err(|e| anyhow!("theory for {what}: {e}"))
}

/// Mean, variance/mean (`var dx / mean`, 1 for Poisson) and a covariance row
/// `C_ij dx / mean_j` of a diffusion run against theory `th`.
pub struct CellStats {
    /// Mean density.
    pub mean: Profile,
    /// `var_i dx / mean_i`.
    pub fano: Profile,
    /// `C_ij dx / mean_j` for the row `j`.
    pub row: Profile,
    /// The row (0-based).
    pub j: usize,
}

impl CellStats {
    /// The statistics of `ran` against `th`, covariance row `j` (0-based).
    pub fn new(ran: &Ran, th: &theory::Moments, j: usize) -> Self {
        let m = ran.sys.cells();
        let dx = ran.sys.dx();
        let (tm, tc) = (&th.mean, &th.cov);
        Self {
            mean: Profile::of(ran, |b, i| b.mean()[i], |i| tm[i]),
            fano: Profile::of(
                ran,
                |b, i| b.cov(i, i) * dx / b.mean()[i],
                |i| tc[i * m + i] * dx / tm[i],
            ),
            row: Profile::of(
                ran,
                |b, i| b.cov(i, j) * dx / b.mean()[j],
                |i| tc[i * m + j] * dx / tm[j],
            ),
            j,
        }
    }

    /// Region averages of the variance/mean with batch-means errors, largest |z| of each
    /// quantity.
    pub fn summary(&self, ran: &Ran, theory_label: &str) -> serde_json::Value {
        let part = ran.sys.layout().particle_cells.clone();
        let m = ran.sys.cells();
        let dx = ran.sys.dx();
        let st = &ran.res.density;
        let avg = |cells: Vec<usize>| -> serde_json::Value {
            if cells.is_empty() {
                return serde_json::Value::Null;
            }
            let n = cells.len() as f64;
            let f = |b: &Moments| {
                cells
                    .iter()
                    .map(|&i| b.cov(i, i) * dx / b.mean()[i])
                    .sum::<f64>()
                    / n
            };
            let th = cells.iter().map(|&i| self.fano.theory[i]).sum::<f64>() / n;
            json!({ "measured": f(&st.total()), "error": st.batch_error(f), "theory": th })
        };
        let continuum = ran.sys.layout().continuum != ar_core::system::ContinuumKind::None;
        let (pc, cc): (Vec<usize>, Vec<usize>) = if continuum {
            (
                (0..m).filter(|i| part.contains(i)).collect(),
                (0..m).filter(|i| !part.contains(i)).collect(),
            )
        } else {
            ((0..m).collect(), vec![])
        };
        json!({
            "run": ran.json(),
            "theory": theory_label,
            "max_abs_z_mean": self.mean.max_abs_z(),
            "max_abs_z_var_over_mean": self.fano.max_abs_z(),
            "max_abs_z_cov_row": self.row.max_abs_z(),
            "cov_row": self.j + 1,
            "var_over_mean_particle_average": avg(pc),
            "var_over_mean_continuum_average": avg(cc),
        })
    }

    /// `cell,x,region,mean,mean_err,theory_mean,var_over_mean,var_over_mean_err,
    /// theory_var_over_mean,cov_row,cov_row_err,theory_cov_row` (1-based cells; region of
    /// `sys`'s layout).
    pub fn csv(&self, sys: &System) -> String {
        let m = sys.cells();
        let dx = sys.dx();
        let part = &sys.layout().particle_cells;
        let hybrid = sys.layout().is_hybrid();
        let mut s = String::from(
            "cell,x,region,mean,mean_err,theory_mean,var_over_mean,var_over_mean_err,theory_var_over_mean,cov_row,cov_row_err,theory_cov_row\n",
        );
        for i in 0..m {
            let region = if !hybrid || part.contains(&i) {
                "particle"
            } else {
                "continuum"
            };
            let p = |q: &Profile| format!("{},{},{}", q.value[i], q.err[i], q.theory[i]);
            writeln!(
                s,
                "{},{},{region},{},{},{}",
                i + 1,
                (i as f64 + 0.5) * dx,
                p(&self.mean),
                p(&self.fano),
                p(&self.row)
            )
            .expect("write to string");
        }
        s
    }
}
