//! Online statistics: means and full covariances, numerically stable and mergeable, with
//! batch-means standard errors (SPEC §7).
//!
//! [`Moments`] holds a count, a mean vector and the centred second-moment matrix
//! `M2 = sum (x - mean)(x - mean)^T`. Two of them merge exactly by the pairwise formula of
//! Chan, Golub and LeVeque (1979), so blocks of samples, batches and replicas combine
//! without loss. [`CovarianceStats`] buffers samples in blocks of [`BLOCK`] rows and folds
//! each block in with one matrix product (`Xc^T Xc`), which is several times faster than a
//! rank-1 update per sample; it cuts the sample stream into batches of fixed length whose
//! spread gives standard errors that account for autocorrelation.

use ndarray::{linalg::general_mat_mul, ArrayView2, ArrayViewMut2};
use serde::{Deserialize, Serialize};

/// Samples folded in per matrix product.
pub const BLOCK: usize = 64;

/// Count, mean and centred second moments of a stream of vectors.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Moments {
    n: u64,
    mean: Vec<f64>,
    /// Row-major `dim x dim`.
    m2: Vec<f64>,
}

impl Moments {
    /// Empty moments of vectors of length `dim`.
    pub fn new(dim: usize) -> Self {
        Self {
            n: 0,
            mean: vec![0.0; dim],
            m2: vec![0.0; dim * dim],
        }
    }

    /// Vector length.
    pub fn dim(&self) -> usize {
        self.mean.len()
    }

    /// Number of samples.
    pub fn count(&self) -> u64 {
        self.n
    }

    /// Sample mean.
    pub fn mean(&self) -> &[f64] {
        &self.mean
    }

    /// Add one sample (Welford's update, rank 1).
    ///
    /// # Panics
    /// If `x.len() != dim`.
    #[track_caller]
    pub fn push(&mut self, x: &[f64]) {
        assert_eq!(x.len(), self.dim(), "sample length");
        let d = self.dim();
        self.n += 1;
        let inv = 1.0 / self.n as f64;
        let delta: Vec<f64> = x.iter().zip(&self.mean).map(|(x, m)| x - m).collect();
        for (m, dl) in self.mean.iter_mut().zip(&delta) {
            *m += dl * inv;
        }
        for (i, row) in self.m2.chunks_exact_mut(d).enumerate() {
            let a = x[i] - self.mean[i];
            for (r, dl) in row.iter_mut().zip(&delta) {
                *r += dl * a;
            }
        }
    }

    /// Merge `other` into `self` exactly (Chan, Golub, LeVeque).
    ///
    /// # Panics
    /// If the dimensions differ.
    #[track_caller]
    pub fn merge(&mut self, other: &Moments) {
        assert_eq!(self.dim(), other.dim(), "moment dimensions");
        if other.n == 0 {
            return;
        }
        if self.n == 0 {
            *self = other.clone();
            return;
        }
        let d = self.dim();
        let (na, nb) = (self.n as f64, other.n as f64);
        let n = na + nb;
        let w = na * nb / n;
        let delta: Vec<f64> = (0..d).map(|i| other.mean[i] - self.mean[i]).collect();
        for ((row, orow), di) in self
            .m2
            .chunks_exact_mut(d)
            .zip(other.m2.chunks_exact(d))
            .zip(&delta)
        {
            for ((r, o), dj) in row.iter_mut().zip(orow).zip(&delta) {
                *r += o + w * di * dj;
            }
        }
        for (m, di) in self.mean.iter_mut().zip(&delta) {
            *m += di * nb / n;
        }
        self.n += other.n;
    }

    /// Sample covariance entry `(i, j)`, normalised by `n - 1` (0 for fewer than 2 samples).
    pub fn cov(&self, i: usize, j: usize) -> f64 {
        if self.n < 2 {
            return 0.0;
        }
        self.m2[i * self.dim() + j] / (self.n - 1) as f64
    }

    /// The full sample covariance, row-major `dim x dim`.
    pub fn covariance(&self) -> Vec<f64> {
        let d = self.dim();
        let mut c = vec![0.0; d * d];
        for i in 0..d {
            for j in 0..d {
                c[i * d + j] = self.cov(i, j);
            }
        }
        c
    }

    /// Fold in a block of `rows` samples stored row-major in `block` (`rows x dim`), with one
    /// matrix product for the centred cross-products. `scratch` must hold `dim * dim`.
    fn push_block(&mut self, block: &mut [f64], rows: usize, scratch: &mut [f64]) {
        let d = self.dim();
        if rows == 0 {
            return;
        }
        let mut bm = vec![0.0; d];
        for r in 0..rows {
            for (m, x) in bm.iter_mut().zip(&block[r * d..(r + 1) * d]) {
                *m += x;
            }
        }
        let inv = 1.0 / rows as f64;
        bm.iter_mut().for_each(|m| *m *= inv);
        for r in 0..rows {
            for (x, m) in block[r * d..(r + 1) * d].iter_mut().zip(&bm) {
                *x -= m;
            }
        }
        let xc = ArrayView2::from_shape((rows, d), &block[..rows * d]).expect("block shape");
        let mut s = ArrayViewMut2::from_shape((d, d), scratch).expect("scratch shape");
        general_mat_mul(1.0, &xc.t(), &xc, 0.0, &mut s);
        let blockm = Moments {
            n: rows as u64,
            mean: bm,
            m2: s.as_slice().expect("contiguous").to_vec(),
        };
        self.merge(&blockm);
    }
}

/// An estimate with its standard error.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Estimate {
    /// The value from all samples.
    pub value: f64,
    /// Batch-means standard error (`NaN` with fewer than two batches).
    pub err: f64,
}

/// Streaming mean and covariance of a vector observable, cut into batches of `batch_len`
/// samples for batch-means errors, and mergeable across replicas.
///
/// Serializes completely, including the samples buffered but not yet folded in (the first
/// `rows` rows of the block buffer), so that a restored accumulator folds the same blocks
/// and gives bit-identical results after further pushes.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(try_from = "CovarianceState")]
pub struct CovarianceStats {
    dim: usize,
    batch_len: u64,
    /// Completed batches.
    batches: Vec<Moments>,
    /// The batch being filled.
    current: Moments,
    /// Buffered samples not yet folded into `current`, row-major: `BLOCK x dim` once the
    /// first sample arrived, of which the first `rows` rows hold data (the rest is stale).
    block: Vec<f64>,
    /// Buffered rows, `< BLOCK` between pushes.
    rows: usize,
}

/// The serialized form of [`CovarianceStats`]: the block buffer cut to its `rows` rows.
#[derive(Serialize)]
struct CovarianceView<'a> {
    dim: usize,
    batch_len: u64,
    batches: &'a [Moments],
    current: &'a Moments,
    block: &'a [f64],
    rows: usize,
}

/// What [`CovarianceStats`] is restored from (see [`CovarianceView`]).
#[derive(Deserialize)]
struct CovarianceState {
    dim: usize,
    batch_len: u64,
    batches: Vec<Moments>,
    current: Moments,
    block: Vec<f64>,
    rows: usize,
}

impl Serialize for CovarianceStats {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        CovarianceView {
            dim: self.dim,
            batch_len: self.batch_len,
            batches: &self.batches,
            current: &self.current,
            block: &self.block[..self.rows * self.dim],
            rows: self.rows,
        }
        .serialize(s)
    }
}

impl TryFrom<CovarianceState> for CovarianceStats {
    type Error = String;

    fn try_from(c: CovarianceState) -> Result<Self, String> {
        let d = c.dim;
        if c.batch_len == 0 || c.rows >= BLOCK || c.block.len() != c.rows * d {
            return Err(format!(
                "inconsistent statistics: batch_len = {}, {} buffered rows, {} buffered values for dim {d}",
                c.batch_len,
                c.rows,
                c.block.len()
            ));
        }
        if let Some(m) = c
            .batches
            .iter()
            .chain([&c.current])
            .find(|m| m.mean.len() != d || m.m2.len() != d * d)
        {
            return Err(format!(
                "moments of dimension {} in statistics of dimension {d}",
                m.mean.len()
            ));
        }
        // `push` allocates the buffer on the first sample; rows past `rows` are scratch.
        let mut block = c.block;
        if c.rows > 0 {
            block.resize(BLOCK * d, 0.0);
        }
        Ok(Self {
            dim: d,
            batch_len: c.batch_len,
            batches: c.batches,
            current: c.current,
            block,
            rows: c.rows,
        })
    }
}

impl CovarianceStats {
    /// Statistics of vectors of length `dim`, with batches of `batch_len >= 1` samples.
    pub fn new(dim: usize, batch_len: u64) -> Self {
        Self {
            dim,
            batch_len: batch_len.max(1),
            batches: Vec::new(),
            current: Moments::new(dim),
            block: Vec::new(),
            rows: 0,
        }
    }

    /// The batch length that cuts `samples` samples into about `batches` batches.
    pub fn batch_len_for(samples: u64, batches: u64) -> u64 {
        (samples / batches.max(1)).max(1)
    }

    /// Vector length.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Add one sample.
    ///
    /// # Panics
    /// If `x.len() != dim`.
    #[track_caller]
    pub fn push(&mut self, x: &[f64]) {
        assert_eq!(x.len(), self.dim, "sample length");
        if self.block.is_empty() {
            self.block = vec![0.0; BLOCK * self.dim];
        }
        let d = self.dim;
        self.block[self.rows * d..(self.rows + 1) * d].copy_from_slice(x);
        self.rows += 1;
        let in_batch = self.current.count() + self.rows as u64;
        if self.rows == BLOCK || in_batch == self.batch_len {
            self.flush();
            if self.current.count() == self.batch_len {
                let done = std::mem::replace(&mut self.current, Moments::new(d));
                self.batches.push(done);
            }
        }
    }

    fn flush(&mut self) {
        if self.rows == 0 {
            return;
        }
        let mut scratch = vec![0.0; self.dim * self.dim];
        self.current
            .push_block(&mut self.block, self.rows, &mut scratch);
        self.rows = 0;
    }

    /// Fold buffered samples in. A partial last batch is kept as a batch of its own only if
    /// it holds at least half a batch; otherwise it is merged into the last full batch, so
    /// that batches stay comparable in length.
    pub fn finish(&mut self) {
        self.flush();
        if self.current.count() == 0 {
            return;
        }
        let cur = std::mem::replace(&mut self.current, Moments::new(self.dim));
        match self.batches.last_mut() {
            Some(last) if cur.count() * 2 < self.batch_len => last.merge(&cur),
            _ => self.batches.push(cur),
        }
    }

    /// Merge another replica's statistics: its batches are independent of ours.
    ///
    /// # Panics
    /// If the dimensions differ.
    #[track_caller]
    pub fn merge(&mut self, other: &CovarianceStats) {
        assert_eq!(self.dim, other.dim, "statistics dimensions");
        let mut o = other.clone();
        o.finish();
        self.finish();
        self.batches.extend(o.batches);
    }

    /// Completed batches (call [`finish`](Self::finish) first to include every sample).
    pub fn batches(&self) -> &[Moments] {
        &self.batches
    }

    /// All samples as one set of moments.
    pub fn total(&self) -> Moments {
        let mut t = Moments::new(self.dim);
        for b in &self.batches {
            t.merge(b);
        }
        t.merge(&self.current);
        t
    }

    /// Number of samples so far.
    pub fn count(&self) -> u64 {
        self.batches.iter().map(|b| b.count()).sum::<u64>()
            + self.current.count()
            + self.rows as u64
    }

    /// Batch-means standard error of a statistic `f` of the moments: the spread of `f`
    /// over batches, weighted by batch length, divided by the square root of the number of
    /// batches. Returns `NaN` with fewer than two batches.
    pub fn batch_error<F: Fn(&Moments) -> f64>(&self, f: F) -> f64 {
        let b = self.batches.len();
        if b < 2 {
            return f64::NAN;
        }
        let total: f64 = self.batches.iter().map(|m| m.count() as f64).sum();
        let vals: Vec<f64> = self.batches.iter().map(&f).collect();
        let mean: f64 = self
            .batches
            .iter()
            .zip(&vals)
            .map(|(m, v)| m.count() as f64 * v)
            .sum::<f64>()
            / total;
        let ss: f64 = self
            .batches
            .iter()
            .zip(&vals)
            .map(|(m, v)| (m.count() as f64 * (v - mean)).powi(2))
            .sum();
        (ss / (total * total) * b as f64 / (b as f64 - 1.0)).sqrt()
    }

    /// Mean of component `i` with its error.
    pub fn mean(&self, i: usize) -> Estimate {
        Estimate {
            value: self.total().mean()[i],
            err: self.batch_error(|m| m.mean()[i]),
        }
    }

    /// Covariance entry `(i, j)` with its error.
    pub fn cov(&self, i: usize, j: usize) -> Estimate {
        Estimate {
            value: self.total().cov(i, j),
            err: self.batch_error(|m| m.cov(i, j)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn naive(xs: &[Vec<f64>]) -> (Vec<f64>, Vec<f64>) {
        let n = xs.len() as f64;
        let d = xs[0].len();
        let mut m = vec![0.0; d];
        for x in xs {
            for i in 0..d {
                m[i] += x[i] / n;
            }
        }
        let mut c = vec![0.0; d * d];
        for x in xs {
            for i in 0..d {
                for j in 0..d {
                    c[i * d + j] += (x[i] - m[i]) * (x[j] - m[j]) / (n - 1.0);
                }
            }
        }
        (m, c)
    }

    proptest! {
        #[test]
        fn blocked_batched_and_merged_agree_with_naive(
            rows in proptest::collection::vec(proptest::collection::vec(-1e3f64..1e3, 3), 2..300),
            batch in 1u64..100,
            split in 0usize..300,
        ) {
            let (m, c) = naive(&rows);
            let split = split.min(rows.len());
            let mut a = CovarianceStats::new(3, batch);
            let mut b = CovarianceStats::new(3, batch);
            let mut w = Moments::new(3);
            for (k, x) in rows.iter().enumerate() {
                if k < split { a.push(x) } else { b.push(x) }
                w.push(x);
            }
            a.merge(&b);
            let t = a.total();
            prop_assert_eq!(t.count(), rows.len() as u64);
            for i in 0..3 {
                prop_assert!((t.mean()[i] - m[i]).abs() <= 1e-9 * (1.0 + m[i].abs()));
                prop_assert!((w.mean()[i] - m[i]).abs() <= 1e-9 * (1.0 + m[i].abs()));
                for j in 0..3 {
                    let s = 1e-8 * (1.0 + c[i * 3 + j].abs() + c[i * 3 + i].abs());
                    prop_assert!((t.cov(i, j) - c[i * 3 + j]).abs() <= s);
                    prop_assert!((w.cov(i, j) - c[i * 3 + j]).abs() <= s);
                }
            }
        }
    }

    #[test]
    fn batch_error_of_iid_mean_is_about_sd_over_sqrt_n() {
        use rand::Rng;
        let mut rng = crate::seed::stream(3, 0, crate::seed::Component::Other(0));
        let n = 100_000u64;
        let mut s = CovarianceStats::new(1, n / 50);
        for _ in 0..n {
            let x: f64 = rng.random::<f64>() - 0.5; // variance 1/12
            s.push(&[x]);
        }
        s.finish();
        let e = s.mean(0).err;
        let expect = (1.0f64 / 12.0 / n as f64).sqrt();
        // With 50 batches the error estimate itself has a relative spread of 1/sqrt(98) ~ 10%.
        assert!((e / expect - 1.0).abs() < 0.5, "{e} vs {expect}");
    }
}
