//! Two-time correlations `<dx_i(t + k) dx_j(t)>` at a list of lags, with batch-means errors.
//!
//! Each lag keeps a [`CovarianceStats`] of the stacked vector `[x(t), x(t - k)]`; the
//! off-diagonal block of its covariance is the two-time correlation. This reuses the stable,
//! mergeable accumulator (so replicas merge exactly) at the cost of a `2M x 2M` matrix per
//! lag, which is small for the grids these tests and figures use.

use crate::stats::CovarianceStats;
use serde::{Deserialize, Serialize};

/// Two-time correlations of a vector observable at fixed lags (in steps).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LagCorrelations {
    dim: usize,
    lags: Vec<usize>,
    /// The last `max_lag + 1` observations, row-major, and whether each was valid (beside
    /// the document inside [`crate::npy::split`]).
    #[serde(with = "crate::npy::vec_f64")]
    ring: Vec<f64>,
    valid: Vec<bool>,
    steps: u64,
    stats: Vec<CovarianceStats>,
    #[serde(skip)]
    stacked: Vec<f64>,
}

impl LagCorrelations {
    /// Correlations of vectors of length `dim` at `lags` (each `>= 1`), batches of
    /// `batch_len` samples.
    pub fn new(dim: usize, lags: &[usize], batch_len: u64) -> Self {
        let depth = lags.iter().copied().max().unwrap_or(0) + 1;
        Self {
            dim,
            lags: lags.to_vec(),
            ring: vec![0.0; depth * dim],
            valid: vec![false; depth],
            steps: 0,
            stats: lags
                .iter()
                .map(|_| CovarianceStats::new(2 * dim, batch_len))
                .collect(),
            stacked: vec![0.0; 2 * dim],
        }
    }

    /// Record the observation of one step (`None`: no valid observation this step). When
    /// `sample` is set, every lag whose earlier observation exists and is valid gets a sample.
    ///
    /// # Panics
    /// If `x.len() != dim`.
    #[track_caller]
    pub fn push(&mut self, x: Option<&[f64]>, sample: bool) {
        let depth = self.valid.len();
        let d = self.dim;
        let slot = (self.steps % depth as u64) as usize;
        self.valid[slot] = x.is_some();
        if let Some(x) = x {
            assert_eq!(x.len(), d, "sample length");
            self.ring[slot * d..(slot + 1) * d].copy_from_slice(x);
        }
        self.steps += 1;
        let Some(x) = x else { return };
        if !sample {
            return;
        }
        if self.stacked.len() != 2 * d {
            self.stacked = vec![0.0; 2 * d];
        }
        for (k, st) in self.lags.iter().zip(self.stats.iter_mut()) {
            if (*k as u64) >= self.steps {
                continue;
            }
            let old = (slot + depth - k % depth) % depth;
            if !self.valid[old] {
                continue;
            }
            self.stacked[..d].copy_from_slice(x);
            self.stacked[d..].copy_from_slice(&self.ring[old * d..(old + 1) * d]);
            st.push(&self.stacked);
        }
    }

    /// Fold buffered samples in (see [`CovarianceStats::finish`]).
    pub fn finish(&mut self) {
        self.stats.iter_mut().for_each(|s| s.finish());
    }

    /// Merge another replica's correlations (same dimension and lags).
    ///
    /// # Panics
    /// If the lags or dimensions differ.
    #[track_caller]
    pub fn merge(&mut self, other: &LagCorrelations) {
        assert_eq!(self.lags, other.lags, "lags");
        for (a, b) in self.stats.iter_mut().zip(&other.stats) {
            a.merge(b);
        }
    }

    /// The lags.
    pub fn lags(&self) -> &[usize] {
        &self.lags
    }

    /// The stacked statistics of lag number `l` (dimension `2 dim`).
    pub fn stats(&self, l: usize) -> &CovarianceStats {
        &self.stats[l]
    }

    /// `<dx_i(t + k) dx_j(t)>` for lag number `l`, row-major `dim x dim`.
    pub fn matrix(&self, l: usize) -> Vec<f64> {
        let d = self.dim;
        let t = self.stats[l].total();
        let mut c = vec![0.0; d * d];
        for i in 0..d {
            for j in 0..d {
                c[i * d + j] = t.cov(i, d + j);
            }
        }
        c
    }

    /// The batch-means error of every entry of [`matrix`](Self::matrix)`(l)`, row-major
    /// (`NaN`s with fewer than two batches).
    pub fn matrix_errors(&self, l: usize) -> Vec<f64> {
        let d = self.dim;
        self.stats[l].batch_errors_by(d * d, |b, c| b.cov(c / d, d + c % d))
    }

    /// Entry `(i, j)` of lag number `l` with its batch-means error.
    pub fn entry(&self, l: usize, i: usize, j: usize) -> crate::stats::Estimate {
        self.stats[l].cov(i, self.dim + j)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lag_one_of_a_ramp_pairs_consecutive_values() {
        let mut l = LagCorrelations::new(1, &[1, 3], 1000);
        for t in 0..10 {
            let x = [t as f64];
            l.push(Some(&x), true);
        }
        l.finish();
        // x(t) and x(t-1): 9 pairs, perfectly correlated, covariance = var of 1..9 = 7.5.
        assert_eq!(l.stats(0).count(), 9);
        assert!((l.matrix(0)[0] - 7.5).abs() < 1e-12);
        assert_eq!(l.stats(1).count(), 7);
    }

    #[test]
    fn invalid_observations_break_pairs() {
        let mut l = LagCorrelations::new(1, &[1], 1000);
        l.push(Some(&[1.0]), true);
        l.push(None, true);
        l.push(Some(&[2.0]), true);
        l.push(Some(&[3.0]), true);
        l.finish();
        assert_eq!(l.stats(0).count(), 1);
    }
}
