//! Online statistics: means and full covariances, numerically stable and mergeable, with
//! batch-means standard errors (docs/validation.md).
//!
//! [`Moments`] holds a count, a mean vector and the centred second-moment matrix
//! `M2 = sum (x - mean)(x - mean)^T`. Two of them merge exactly by the pairwise formula of
//! Chan, Golub and LeVeque (1979), so blocks of samples, batches and replicas combine
//! without loss. [`CovarianceStats`] buffers samples in blocks of [`BLOCK`] rows and folds
//! each block in with one symmetric rank-k update (the upper triangle of `Xc^T Xc` by
//! register tiles, mirrored after the merge), which is several times faster than a rank-1
//! update per sample; it cuts the sample stream into batches of fixed length whose spread
//! gives standard errors that account for autocorrelation.

use crate::npy;
use serde::{Deserialize, Serialize};

mod kernel;
mod persist;
#[cfg(test)]
mod tests;

use kernel::{syrk_upper, Fold};
use persist::CovarianceState;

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

    /// Fold in a block of `rows` samples stored row-major in `block` (`rows x dim`): centre
    /// the block by its own mean, form the upper triangle of `Xc^T Xc` by matrix products
    /// on row stripes (the lower triangle is never computed), and merge it in place (Chan),
    /// leaving the strict lower triangle of `m2` out of date until [`Moments::mirror`] (so
    /// that `m2` ends exactly symmetric). `work` is reused scratch.
    fn push_block(&mut self, block: &mut [f64], rows: usize, work: &mut Work) {
        let d = self.dim();
        if rows == 0 || d == 0 {
            return;
        }
        let bm = &mut work.mean;
        bm.clear();
        bm.resize(d, 0.0);
        for x in block[..rows * d].chunks_exact(d) {
            for (m, x) in bm.iter_mut().zip(x) {
                *m += x;
            }
        }
        let inv = 1.0 / rows as f64;
        bm.iter_mut().for_each(|m| *m *= inv);
        for x in block[..rows * d].chunks_exact_mut(d) {
            for (x, m) in x.iter_mut().zip(bm.iter()) {
                *x -= m;
            }
        }
        // Chan's merge of the block's moments, fused into the product's write-out:
        // `m2[i][j] += S[i][j] + w d_i d_j` with `d = block mean - mean` (the first block is
        // copied).
        let (na, nb) = (self.n as f64, rows as f64);
        let n = na + nb;
        let delta = &mut work.delta;
        delta.clear();
        delta.extend(bm.iter().zip(&self.mean).map(|(b, a)| b - a));
        let fold = Fold {
            w: na * nb / n,
            delta,
            first: self.n == 0,
        };
        let m2 = &mut self.m2;
        syrk_upper(&block[..rows * d], rows, d, m2, &fold);
        if self.n == 0 {
            self.mean.copy_from_slice(bm);
        } else {
            for (m, b) in self.mean.iter_mut().zip(bm.iter()) {
                *m += (b - *m) * nb / n;
            }
        }
        self.n += rows as u64;
    }

    /// Copy the upper triangle of `m2` onto the lower one (after [`Moments::push_block`],
    /// which leaves the lower one out of date).
    fn mirror(&mut self) {
        let d = self.dim();
        let m2 = &mut self.m2;
        // Mirror by 16 x 16 tiles (a column-order sweep would touch a cache line per entry).
        const T: usize = 16;
        for bi in (0..d).step_by(T) {
            for bj in (0..=bi).step_by(T) {
                for i in bi..(bi + T).min(d) {
                    for j in bj..(bj + T).min(i) {
                        m2[i * d + j] = m2[j * d + i];
                    }
                }
            }
        }
    }
}

/// Scratch of [`CovarianceStats`]: the block mean and its offset from the running mean, kept between
/// blocks so that a flush allocates nothing. Not part of the state: never serialized, equal
/// to any other, and cloned empty (it is rebuilt on first use).
#[derive(Debug, Default)]
struct Work {
    mean: Vec<f64>,
    delta: Vec<f64>,
}

impl Clone for Work {
    fn clone(&self) -> Self {
        Self::default()
    }
}

impl PartialEq for Work {
    fn eq(&self, _: &Self) -> bool {
        true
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
#[derive(Debug, Clone, Deserialize)]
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
    /// Whether the lower triangle of `current.m2` is out of date (blocks folded in since the
    /// last [`Moments::mirror`]); every reader sees `current` mirrored
    /// ([`CovarianceStats::settled`]), so this is invisible from outside.
    stale: bool,
    /// Scratch of the block fold (not serialized, ignored by `==`).
    work: Work,
}

impl PartialEq for CovarianceStats {
    fn eq(&self, o: &Self) -> bool {
        self.dim == o.dim
            && self.batch_len == o.batch_len
            && self.batches == o.batches
            && *self.settled() == *o.settled()
            && self.block == o.block
            && self.rows == o.rows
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
            stale: false,
            work: Work::default(),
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
                self.settle();
                let done = std::mem::replace(&mut self.current, Moments::new(d));
                self.batches.push(done);
            }
        }
    }

    fn flush(&mut self) {
        if self.rows == 0 {
            return;
        }
        self.current
            .push_block(&mut self.block, self.rows, &mut self.work);
        self.rows = 0;
        self.stale = true;
    }

    /// Bring the lower triangle of `current.m2` up to date.
    fn settle(&mut self) {
        if self.stale {
            self.current.mirror();
            self.stale = false;
        }
    }

    /// `current` with its lower triangle up to date (a mirrored copy if it is stale).
    fn settled(&self) -> std::borrow::Cow<'_, Moments> {
        if self.stale {
            let mut m = self.current.clone();
            m.mirror();
            std::borrow::Cow::Owned(m)
        } else {
            std::borrow::Cow::Borrowed(&self.current)
        }
    }

    /// Fold buffered samples in. A partial last batch is kept as a batch of its own only if
    /// it holds at least half a batch; otherwise it is merged into the last full batch, so
    /// that batches stay comparable in length.
    pub fn finish(&mut self) {
        self.flush();
        self.settle();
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
        t.merge(&self.settled());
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
        if self.batches.len() < 2 {
            return f64::NAN;
        }
        let vals: Vec<f64> = self.batches.iter().map(&f).collect();
        self.batch_error_of(&vals)
    }

    /// [`batch_error`](Self::batch_error) of each component of a vector statistic `f` of
    /// length `len`, evaluated once per batch: for statistics that are cheaper all at once,
    /// such as a structure factor. `len` `NaN`s with fewer than two batches.
    ///
    /// # Panics
    /// If `f` returns a vector whose length is not `len`.
    #[track_caller]
    pub fn batch_errors<F: Fn(&Moments) -> Vec<f64>>(&self, len: usize, f: F) -> Vec<f64> {
        if self.batches.len() < 2 {
            return vec![f64::NAN; len];
        }
        let vals: Vec<Vec<f64>> = self.batches.iter().map(&f).collect();
        assert!(
            vals.iter().all(|v| v.len() == len),
            "a statistic of length {len} for every batch"
        );
        (0..len)
            .map(|c| {
                let col: Vec<f64> = vals.iter().map(|v| v[c]).collect();
                self.batch_error_of(&col)
            })
            .collect()
    }

    /// The batch-means error of every entry of the covariance of all samples, row-major
    /// `dim x dim` (`NaN`s with fewer than two batches).
    pub fn covariance_errors(&self) -> Vec<f64> {
        let d = self.dim();
        self.batch_errors_by(d * d, |b, c| b.cov(c / d, c % d))
    }

    /// [`batch_error`](Self::batch_error) of `len` statistics at once, `entry(batch, c)`
    /// giving statistic `c` of a batch: two passes over the batches and two vectors of
    /// `len`, so the errors of a whole `M x M` matrix cost no copy of the batches.
    pub fn batch_errors_by<F: Fn(&Moments, usize) -> f64>(&self, len: usize, entry: F) -> Vec<f64> {
        let b = self.batches.len();
        if b < 2 {
            return vec![f64::NAN; len];
        }
        let total: f64 = self.batches.iter().map(|m| m.count() as f64).sum();
        let mut mean = vec![0.0; len];
        for m in &self.batches {
            let w = m.count() as f64;
            for (c, x) in mean.iter_mut().enumerate() {
                *x += w * entry(m, c);
            }
        }
        mean.iter_mut().for_each(|x| *x /= total);
        let mut ss = vec![0.0; len];
        for m in &self.batches {
            let w = m.count() as f64;
            for (c, (x, mu)) in ss.iter_mut().zip(&mean).enumerate() {
                *x += (w * (entry(m, c) - mu)).powi(2);
            }
        }
        // The arithmetic of `batch_error_of`, so the diagonal equals the variances' errors.
        ss.into_iter()
            .map(|x| (x / (total * total) * b as f64 / (b as f64 - 1.0)).sqrt())
            .collect()
    }

    /// The batch-means error of per-batch values `vals[b]` of batch `b`.
    fn batch_error_of(&self, vals: &[f64]) -> f64 {
        let b = self.batches.len();
        if b < 2 {
            return f64::NAN;
        }
        let total: f64 = self.batches.iter().map(|m| m.count() as f64).sum();
        let mean: f64 = self
            .batches
            .iter()
            .zip(vals)
            .map(|(m, v)| m.count() as f64 * v)
            .sum::<f64>()
            / total;
        let ss: f64 = self
            .batches
            .iter()
            .zip(vals)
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
