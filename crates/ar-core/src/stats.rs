//! Online statistics: means and full covariances, numerically stable and mergeable, with
//! batch-means standard errors (SPEC §7).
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

/// How a product entry `S[i][j]` is folded into `c[i][j]`: stored (`first`), or added with
/// Chan's correction, `c[i][j] += S[i][j] + (w delta_i) delta_j`.
struct Fold<'a> {
    w: f64,
    delta: &'a [f64],
    first: bool,
}

impl Fold<'_> {
    #[inline(always)]
    fn row(&self, c: &mut [f64], i: usize, acc: &[f64], j0: usize) {
        if self.first {
            c.copy_from_slice(acc);
        } else {
            let wdi = self.w * self.delta[i];
            for ((c, s), dj) in c.iter_mut().zip(acc).zip(&self.delta[j0..]) {
                *c += s + wdi * dj;
            }
        }
    }
}

/// Folds the upper triangle (`j >= i`, and some entries just below it) of `S = x^T x`, for
/// `x` row-major `rows x d`, into `c` (row-major `d x d`) as `fold` says; the strict lower
/// triangle of `c` is left unspecified. A symmetric rank-k update by `4 x 8` register tiles
/// that read the rows of `x` directly (no packing: a block is `64 x dim` and stays in
/// cache), each tile folded in as it leaves the registers.
///
/// Every entry is the fused multiply-add chain `sum_r x[r][i] x[r][j]` in row order,
/// whatever the instruction set (`f64::mul_add` is correctly rounded everywhere), so the
/// bits do not depend on the machine; AVX2 + FMA are only used when present.
fn syrk_upper(x: &[f64], rows: usize, d: usize, c: &mut [f64], fold: &Fold) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: the features were just detected.
            unsafe { syrk_upper_avx2(x, rows, d, c, fold) };
            return;
        }
    }
    syrk_upper_generic(x, rows, d, c, fold);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn syrk_upper_avx2(x: &[f64], rows: usize, d: usize, c: &mut [f64], fold: &Fold) {
    syrk_upper_generic(x, rows, d, c, fold);
}

#[inline(always)]
fn syrk_upper_generic(x: &[f64], rows: usize, d: usize, c: &mut [f64], fold: &Fold) {
    let mut i0 = 0;
    while i0 < d {
        let mi = (d - i0).min(4);
        let mut j0 = i0 - i0 % 8;
        while j0 < d {
            let mj = (d - j0).min(8);
            match (mi, mj) {
                (4, 8) => tile::<4, 8>(x, rows, d, i0, j0, c, fold),
                (4, 4) => tile::<4, 4>(x, rows, d, i0, j0, c, fold),
                _ => {
                    for i in i0..i0 + mi {
                        for j in j0..j0 + mj {
                            let mut acc = 0.0f64;
                            for r in 0..rows {
                                acc = x[r * d + i].mul_add(x[r * d + j], acc);
                            }
                            fold.row(&mut c[i * d + j..i * d + j + 1], i, &[acc], j);
                        }
                    }
                }
            }
            j0 += mj;
        }
        i0 += mi;
    }
}

#[inline(always)]
fn tile<const MI: usize, const MJ: usize>(
    x: &[f64],
    rows: usize,
    d: usize,
    i0: usize,
    j0: usize,
    c: &mut [f64],
    fold: &Fold,
) {
    let mut acc = [[0.0f64; MJ]; MI];
    for xr in x[..rows * d].chunks_exact(d) {
        let xi: &[f64; MI] = xr[i0..i0 + MI].try_into().expect("tile rows");
        let xj: &[f64; MJ] = xr[j0..j0 + MJ].try_into().expect("tile columns");
        for (acc, &a) in acc.iter_mut().zip(xi) {
            for (s, &b) in acc.iter_mut().zip(xj) {
                *s = a.mul_add(b, *s);
            }
        }
    }
    for (a, acc) in acc.iter().enumerate() {
        let i = i0 + a;
        fold.row(&mut c[i * d + j0..i * d + j0 + MJ], i, acc, j0);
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

/// The serialized form inside [`npy::split`]: the moments of the batches stacked into two
/// arrays beside the document, `NAME-means` (`K x dim`) and `NAME-m2` (`K x dim x dim`),
/// and the buffered rows as a third (`NAME-block`, `rows x dim`) when there are any.
#[derive(Serialize)]
struct StackedView<'a> {
    dim: usize,
    batch_len: u64,
    stacked: Stacked,
    block: Slot<'a>,
    rows: usize,
}

/// Numbers written inline, or the name of the array beside the document that holds them.
#[derive(Serialize)]
#[serde(untagged)]
enum Slot<'a> {
    Inline(&'a [f64]),
    Named(String),
}

/// Where the stacked moments are: the sample count of each of the `K` stacked batches (the
/// completed batches, then the batch being filled if `filling`) and the names of the arrays.
#[derive(Serialize, Deserialize)]
struct Stacked {
    counts: Vec<u64>,
    filling: bool,
    means: String,
    m2: String,
}

/// What [`CovarianceStats`] is restored from (see [`CovarianceView`] and [`StackedView`]).
#[derive(Deserialize)]
struct CovarianceState {
    dim: usize,
    batch_len: u64,
    #[serde(default)]
    batches: Option<Vec<Moments>>,
    #[serde(default)]
    current: Option<Moments>,
    #[serde(default)]
    stacked: Option<Stacked>,
    #[serde(deserialize_with = "npy::vec_f64::deserialize")]
    block: Vec<f64>,
    rows: usize,
}

impl Serialize for CovarianceStats {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let current = self.settled();
        let block = &self.block[..self.rows * self.dim];
        let Some(name) = npy::group("stats") else {
            return CovarianceView {
                dim: self.dim,
                batch_len: self.batch_len,
                batches: &self.batches,
                current: &current,
                block,
                rows: self.rows,
            }
            .serialize(s);
        };
        let filling = current.n > 0;
        let stack: Vec<&Moments> = self
            .batches
            .iter()
            .chain(filling.then_some(&*current))
            .collect();
        let (k, d) = (stack.len(), self.dim);
        let means: Vec<f64> = stack.iter().flat_map(|m| m.mean.iter().copied()).collect();
        let m2: Vec<f64> = stack.iter().flat_map(|m| m.m2.iter().copied()).collect();
        let stacked = Stacked {
            counts: stack.iter().map(|m| m.n).collect(),
            filling,
            means: format!("{name}-means"),
            m2: format!("{name}-m2"),
        };
        npy::put(stacked.means.clone(), npy::Array::f64(vec![k, d], means));
        npy::put(stacked.m2.clone(), npy::Array::f64(vec![k, d, d], m2));
        let block = match self.rows {
            0 => Slot::Inline(block),
            rows => {
                let b = format!("{name}-block");
                npy::put(b.clone(), npy::Array::f64(vec![rows, d], block.to_vec()));
                Slot::Named(b)
            }
        };
        StackedView {
            dim: self.dim,
            batch_len: self.batch_len,
            stacked,
            block,
            rows: self.rows,
        }
        .serialize(s)
    }
}

/// The batches and the batch being filled of stacked moments (see [`StackedView`]).
fn unstack(st: Stacked, d: usize) -> Result<(Vec<Moments>, Moments), String> {
    let k = st.counts.len();
    let err = |e: serde::de::value::Error| e.to_string();
    let means = npy::take_f64(&st.means, &[k, d]).map_err(err)?;
    let m2 = npy::take_f64(&st.m2, &[k, d, d]).map_err(err)?;
    let mut all: Vec<Moments> = st
        .counts
        .iter()
        .zip(means.chunks_exact(d.max(1)))
        .zip(m2.chunks_exact((d * d).max(1)))
        .map(|((&n, mean), m2)| Moments {
            n,
            mean: mean[..d].to_vec(),
            m2: m2[..d * d].to_vec(),
        })
        .collect();
    all.resize(k, Moments::new(d));
    let current = match st.filling {
        true => all.pop().ok_or("a batch being filled among no batches")?,
        false => Moments::new(d),
    };
    Ok((all, current))
}

impl TryFrom<CovarianceState> for CovarianceStats {
    type Error = String;

    fn try_from(c: CovarianceState) -> Result<Self, String> {
        let d = c.dim;
        let (batches, current) = match (c.stacked, c.batches, c.current) {
            (Some(st), None, None) => unstack(st, d)?,
            (None, Some(b), Some(cur)) => (b, cur),
            _ => return Err("statistics need either batches and current or stacked".into()),
        };
        if c.batch_len == 0 || c.rows >= BLOCK || c.block.len() != c.rows * d {
            return Err(format!(
                "inconsistent statistics: batch_len = {}, {} buffered rows, {} buffered values for dim {d}",
                c.batch_len,
                c.rows,
                c.block.len()
            ));
        }
        if let Some(m) = batches
            .iter()
            .chain([&current])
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
            batches,
            current,
            block,
            rows: c.rows,
            stale: false,
            work: Work::default(),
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

    /// Dimensions that exercise every tile shape of `syrk_upper` (full `4 x 8` tiles, the
    /// `4 x 4` edge and the scalar edges), partial blocks and several blocks per batch.
    #[test]
    fn blocked_agrees_with_naive_for_tiled_dimensions() {
        use rand::Rng;
        let mut rng = crate::seed::stream(5, 0, crate::seed::Component::Other(0));
        for d in [1usize, 4, 7, 8, 12, 13, 37, 100] {
            for n in [2usize, 63, 64, 65, 200] {
                let xs: Vec<Vec<f64>> = (0..n)
                    .map(|_| (0..d).map(|_| 5.0 + rng.random::<f64>()).collect())
                    .collect();
                let (m, c) = naive(&xs);
                let mut s = CovarianceStats::new(d, 150);
                for x in &xs {
                    s.push(x);
                }
                s.finish();
                let t = s.total();
                for i in 0..d {
                    assert!((t.mean()[i] - m[i]).abs() <= 1e-12, "d {d} n {n} mean {i}");
                    for j in 0..d {
                        assert!(
                            (t.cov(i, j) - c[i * d + j]).abs() <= 1e-12,
                            "d {d} n {n} cov ({i}, {j}): {} vs {}",
                            t.cov(i, j),
                            c[i * d + j]
                        );
                        // One batch: no general `Moments::merge` (whose `w di dj` rounds
                        // differently from `w dj di`), so exactly symmetric.
                        if n <= 150 {
                            assert_eq!(t.cov(i, j).to_bits(), t.cov(j, i).to_bits());
                        }
                    }
                }
            }
        }
    }

    /// The deferred mirror is invisible: a stale accumulator equals, totals and continues
    /// bit-identically as a settled copy of it.
    #[test]
    fn deferred_mirror_is_invisible() {
        let d = 13;
        let x =
            |k: usize| -> Vec<f64> { (0..d).map(|i| ((k * d + i) as f64 * 0.61).sin()).collect() };
        let mut a = CovarianceStats::new(d, 1000);
        for k in 0..100 {
            a.push(&x(k));
        }
        assert!(a.stale);
        let mut b = a.clone();
        b.settle();
        assert!(!b.stale);
        assert_eq!(a, b);
        assert_eq!(a.total(), b.total());
        for k in 100..1300 {
            a.push(&x(k));
            b.push(&x(k));
            if k % 97 == 0 {
                b.settle();
            }
        }
        assert_eq!(a, b);
        a.finish();
        b.finish();
        assert_eq!(a.batches(), b.batches());
        let t = a.total();
        for i in 0..d {
            for j in 0..d {
                assert_eq!(t.cov(i, j).to_bits(), t.cov(j, i).to_bits());
            }
        }
    }

    #[test]
    fn vector_batch_errors_are_the_scalar_ones_bit_for_bit() {
        let mut st = CovarianceStats::new(3, 7);
        let mut x = 0.3f64;
        for t in 0..100 {
            x = (x * 3.7 * (1.0 - x)).abs();
            st.push(&[x, x * x, t as f64 * 0.01]);
        }
        st.finish();
        let f = |m: &Moments| vec![m.mean()[0], m.cov(0, 1), m.cov(2, 2)];
        let errs = st.batch_errors(3, f);
        let one = [
            st.batch_error(|m| m.mean()[0]),
            st.batch_error(|m| m.cov(0, 1)),
            st.batch_error(|m| m.cov(2, 2)),
        ];
        for (a, b) in errs.iter().zip(&one) {
            assert_eq!(a.to_bits(), b.to_bits());
        }
        let few = CovarianceStats::new(2, 10);
        assert!(few
            .batch_errors(2, |_| vec![0.0; 2])
            .iter()
            .all(|e| e.is_nan()));
    }

    #[test]
    fn covariance_errors_are_the_batch_errors_of_every_entry() {
        use rand::Rng;
        let mut rng = crate::seed::stream(4, 0, crate::seed::Component::Other(0));
        let mut st = CovarianceStats::new(3, 50);
        for _ in 0..1000 {
            let a: f64 = rng.random();
            st.push(&[a, a + rng.random::<f64>(), rng.random()]);
        }
        let e = st.covariance_errors();
        for i in 0..3 {
            for j in 0..3 {
                assert_eq!(e[i * 3 + j], st.batch_error(|b| b.cov(i, j)), "({i}, {j})");
            }
        }
        assert!(e.iter().all(|x| x.is_finite() && *x > 0.0));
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
