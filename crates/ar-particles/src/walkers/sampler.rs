//! Samplers that the hot loops keep between steps, so that a parameter that repeats does
//! not rebuild its distribution (docs/performance.md: a rebuild costs more than the draw).

use super::btrs::{btrs_with, BtrsSetup};
use ar_core::Fill;
use rand::Rng;
use rand_distr::{Binomial, Distribution, Poisson};
use serde::{Deserialize, Serialize};

/// `Fill::sample` with the Poisson sampler kept while the mean repeats.
///
/// Draws the same numbers from the same generator as [`Fill::sample`] (same distribution,
/// same bits): only the cost differs.
///
/// Serializes as its fill rule alone: the cached sampler is a pure function of the mean, so
/// a restored sampler that rebuilds it on its first call draws the same bits.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(from = "Fill", into = "Fill")]
pub(crate) struct FillSampler {
    fill: Fill,
    mean: f64,
    poisson: Option<Poisson<f64>>,
}

impl FillSampler {
    pub(crate) fn new(fill: Fill) -> Self {
        Self {
            fill,
            mean: f64::NAN,
            poisson: None,
        }
    }

    /// The fill rule.
    pub(crate) fn fill(&self) -> Fill {
        self.fill
    }

    /// A count with mean `mean` by the fill rule (`0` for a mean that is not positive).
    #[inline]
    pub(crate) fn sample<R: Rng + ?Sized>(&mut self, mean: f64, rng: &mut R) -> u64 {
        if mean.is_nan() || mean <= 0.0 {
            return 0;
        }
        match self.fill {
            Fill::Poisson => self.poisson(mean, rng),
            Fill::Rounded => (mean + rng.random::<f64>()).floor() as u64,
        }
    }

    /// `Poisson(mean)` whatever the fill rule (`0` for a mean that is not positive).
    #[inline]
    pub(crate) fn poisson<R: Rng + ?Sized>(&mut self, mean: f64, rng: &mut R) -> u64 {
        if mean.is_nan() || mean <= 0.0 {
            return 0;
        }
        // NaN start value: the first call always builds.
        if mean != self.mean {
            self.mean = mean;
            self.poisson = Poisson::new(mean).ok();
        }
        match &self.poisson {
            Some(p) => p.sample(rng) as u64,
            // As `Fill::sample`: rand_distr refuses means beyond ~1.8e19.
            None => mean.round() as u64,
        }
    }
}

impl From<Fill> for FillSampler {
    fn from(fill: Fill) -> Self {
        Self::new(fill)
    }
}

impl From<FillSampler> for Fill {
    fn from(s: FillSampler) -> Self {
        s.fill
    }
}

/// `Bin(n, p)` for a fixed `p` and varying `n`.
///
/// While `n min(p, 1-p) < 10` the draw is rand_distr's inversion (BINV), whose set-up
/// computes `q^n` with a `powf` that costs as much as the draw itself: for `n` below
/// [`TABLE_MAX`] those samplers are built once and looked up (table and fresh sampler are
/// the same value, so the draws are identical). Beyond, BTRS ([`btrs_with`], transformed
/// rejection, about half the cost of rand_distr's BTPE), whose set-up (a square root, two
/// divisions, and the logarithm and Stirling terms of the mode) depends on `(n, p)` and is
/// kept once built, in [`SETUP_SLOTS`] slots direct-mapped by `n mod SETUP_SLOTS` (slot `n`
/// below it), each tagged with its `n` (a set-up is a pure function of `(n, p)`, so kept and
/// fresh set-ups draw the same bits). In the lattice `n` is a cell's count, which changes
/// every step but stays within a few standard deviations of its mean (a window of a few
/// thousand values even at 1e5 walkers per cell), so after the first steps nearly every
/// draw finds its set-up built.
///
/// Serializes as `p` alone and is rebuilt by [`BinomialTable::new`] on restore: everything
/// else is a deterministic function of `p` (and `ln q/(1-q)` is `-inf` for `p` = 0 or 1,
/// which JSON could not hold).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(try_from = "f64", into = "f64")]
pub(crate) struct BinomialTable {
    p: f64,
    /// `min(p, 1 - p)` and whether `p` was flipped to it.
    q: f64,
    flipped: bool,
    /// `ln(q / (1 - q))`.
    lqq: f64,
    /// The greatest `n` with `(n as f64) * q < 10.0` (inversion up to it, BTRS beyond): an
    /// integer compare in the draw instead of a conversion and a multiply.
    inversion_max: u64,
    table: Vec<Binomial>,
    /// BTRS set-ups by `n mod SETUP_SLOTS`, built on demand (an entry whose `nf != n` is
    /// another `n`'s or not built yet), grown up to the largest slot drawn.
    setups: Vec<BtrsSetup>,
}

/// Slots for BTRS set-ups (64 bytes each: at most 512 KB, allocated up to the largest slot
/// drawn).
const SETUP_SLOTS: u64 = 1 << 13;

/// Most table entries kept (40 bytes each).
const TABLE_MAX: usize = 512;

impl BinomialTable {
    /// # Panics
    /// If `p` is not in `[0, 1]` (the callers validate it).
    pub(crate) fn new(p: f64) -> Self {
        assert!(
            (0.0..=1.0).contains(&p),
            "binomial probability {p} outside [0, 1]"
        );
        let q = p.min(1.0 - p);
        let len = if q > 0.0 {
            ((10.0 / q).ceil() as usize).min(TABLE_MAX)
        } else {
            0
        };
        let table = (0..len as u64).map(|n| binomial(n, p)).collect();
        Self {
            p,
            q,
            flipped: p > 0.5,
            lqq: (q / (1.0 - q)).ln(),
            inversion_max: inversion_max(q),
            table,
            setups: Vec::new(),
        }
    }

    /// Whether a draw for `n` would build a fresh rand_distr sampler (inversion beyond the
    /// table, `n q < 10`): a caller with a cheaper exact method for that range may use it.
    pub(crate) fn builds_fresh(&self, n: u64) -> bool {
        n as usize >= self.table.len() && n <= self.inversion_max && self.q > 0.0
    }

    /// One draw of `Bin(n, p)`; no draw at all for `n = 0`.
    #[inline]
    pub(crate) fn sample<R: Rng + ?Sized>(&mut self, n: u64, rng: &mut R) -> u64 {
        if n == 0 {
            return 0;
        }
        if let Some(b) = self.table.get(n as usize) {
            return b.sample(rng);
        }
        // Also p = 0 or 1 (q = 0): a constant.
        if n <= self.inversion_max {
            return binomial(n, self.p).sample(rng);
        }
        let i = (n % SETUP_SLOTS) as usize;
        if self.setups.len() <= i {
            self.setups.resize(i + 1, BtrsSetup::EMPTY);
        }
        let setup = &mut self.setups[i];
        if !setup.is_for(n) {
            *setup = BtrsSetup::new(n, self.q, self.lqq);
        }
        let k = btrs_with(setup, self.lqq, rng);
        if self.flipped {
            n - k
        } else {
            k
        }
    }
}

/// The greatest `n` with `(n as f64) * q < 10.0`, by bisection (the product is monotone in
/// `n`; `n = 0` always qualifies): `u64::MAX` when every `n` does (`q = 0`).
fn inversion_max(q: f64) -> u64 {
    let small = |n: u64| (n as f64) * q < 10.0;
    if small(u64::MAX) {
        return u64::MAX;
    }
    let (mut lo, mut hi) = (0u64, u64::MAX);
    while hi - lo > 1 {
        let mid = lo + (hi - lo) / 2;
        if small(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

/// Coins below which [`heads`] counts random bits; above, a BTRS draw (about as dear as 16
/// words) is cheaper.
const COIN_BITS_MAX: u64 = 1024;

/// `Bin(h, 1/2)`, the heads among `h` fair coins: for `h <=` [`COIN_BITS_MAX`] one random bit
/// per coin (the popcount of `h` bits, high bits first in the last word), exact by
/// construction; beyond, a draw from `half` (a table of `p = 1/2`). No draw for `h = 0`.
#[inline]
pub(crate) fn heads<R: Rng + ?Sized>(h: u64, half: &mut BinomialTable, rng: &mut R) -> u64 {
    if h > COIN_BITS_MAX {
        return half.sample(h, rng);
    }
    let mut coins = h;
    let mut heads = 0;
    while coins >= 64 {
        heads += u64::from(rng.next_u64().count_ones());
        coins -= 64;
    }
    if coins > 0 {
        heads += u64::from((rng.next_u64() >> (64 - coins)).count_ones());
    }
    heads
}

impl TryFrom<f64> for BinomialTable {
    type Error = String;

    fn try_from(p: f64) -> Result<Self, String> {
        if (0.0..=1.0).contains(&p) {
            Ok(Self::new(p))
        } else {
            Err(format!("binomial probability {p} outside [0, 1]"))
        }
    }
}

impl From<BinomialTable> for f64 {
    fn from(t: BinomialTable) -> Self {
        t.p
    }
}

fn binomial(n: u64, p: f64) -> Binomial {
    Binomial::new(n, p).expect("p was checked to lie in [0, 1]")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::walkers::btrs::btrs;
    use crate::walkers::chi2::assert_fits;
    use ar_core::seed;
    use rand::RngCore;

    #[test]
    fn fill_sampler_draws_the_bits_of_fill_sample() {
        for fill in [Fill::Poisson, Fill::Rounded] {
            let mut a = seed::stream(3, 0, seed::Component::Other(1));
            let mut b = a.clone();
            let mut s = FillSampler::new(fill);
            for &m in &[2.5, 2.5, 0.0, -1.0, 40.0, 40.0, 1e6, f64::NAN, 2.5] {
                assert_eq!(
                    s.sample(m, &mut a),
                    fill.sample(m, &mut b),
                    "{fill:?} m = {m}"
                );
            }
        }
    }

    #[test]
    fn table_draws_the_bits_of_rand_distr_while_n_p_is_small() {
        let mut t = BinomialTable::new(0.025);
        let mut a = seed::stream(4, 0, seed::Component::Other(1));
        let mut b = a.clone();
        for n in [1u64, 7, 398, 399, 3] {
            assert_eq!(
                t.sample(n, &mut a),
                Binomial::new(n, 0.025).unwrap().sample(&mut b)
            );
        }
        // n p >= 10: BTRS; flipped for p > 1/2.
        let mut t = BinomialTable::new(0.75);
        assert_eq!(
            t.sample(600, &mut a.clone()),
            600 - btrs(600, 0.25, (1.0f64 / 3.0).ln(), &mut a)
        );
        assert_eq!(t.sample(0, &mut a), 0);
        assert_eq!(BinomialTable::new(1.0).sample(17, &mut a), 17);
        assert_eq!(BinomialTable::new(0.0).sample(17, &mut a), 0);
        // Beyond the table but n p < 10: a fresh rand_distr sampler.
        let mut t = BinomialTable::new(0.001);
        let mut b = a.clone();
        assert_eq!(
            t.sample(5000, &mut a),
            Binomial::new(5000, 0.001).unwrap().sample(&mut b)
        );
    }

    /// `heads` has the `Bin(h, 1/2)` distribution on both sides of the coin-bit limit (chi-
    /// square against the exact pmf, expected counts >= 20 per pooled cell, false-positive
    /// rate 1e-6 per case by the Wilson–Hilferty quantile), and draws one word per 64 coins.
    #[test]
    fn heads_are_fair_binomial() {
        let mut half = BinomialTable::new(0.5);
        let mut rng = seed::stream(10, 0, seed::Component::Other(2));
        for h in [1u64, 5, 63, 64, 65, 200, 1024, 1025, 3000] {
            let draws = 100_000usize;
            let mut hist = vec![0.0f64; h as usize + 1];
            for _ in 0..draws {
                hist[heads(h, &mut half, &mut rng) as usize] += 1.0;
            }
            // ln C(h, k) 2^-h, by ratios from k = 0.
            let mut lp = -(h as f64) * std::f64::consts::LN_2;
            let expected: Vec<f64> = (0..=h)
                .map(|k| {
                    if k > 0 {
                        lp += ((h - k + 1) as f64 / k as f64).ln();
                    }
                    lp.exp() * draws as f64
                })
                .collect();
            assert_fits(&hist, &expected, &format!("h = {h}"));
        }
        // Stream use: ceil(h / 64) words up to the limit.
        let mut a = seed::stream(11, 0, seed::Component::Other(2));
        let mut b = a.clone();
        heads(129, &mut half, &mut a);
        for _ in 0..3 {
            b.next_u64();
        }
        assert_eq!(a.next_u64(), b.next_u64());
    }

    /// The integer switch from inversion to BTRS is the float rule `n q < 10` exactly.
    #[test]
    fn inversion_max_is_the_float_threshold() {
        for q in [0.5, 0.3, 0.05, 0.025, 1.0 / 3.0, 1e-3, 7e-9, 1e-17] {
            let m = inversion_max(q);
            assert!((m as f64) * q < 10.0, "q = {q}");
            assert!(((m + 1) as f64) * q >= 10.0, "q = {q}");
        }
        assert_eq!(inversion_max(0.0), u64::MAX);
        assert_eq!(inversion_max(1e-300), u64::MAX);
    }

    /// The kept BTRS set-ups are pure functions of `(n, p)`: drawing through the table with
    /// `n` repeating, growing, shrinking, beyond [`SETUP_SLOTS`] and sharing a slot gives the bits of a fresh
    /// [`btrs`] per draw (whose distribution `btrs_has_the_binomial_distribution` tests).
    #[test]
    fn kept_btrs_setups_draw_the_bits_of_fresh_ones() {
        for p in [0.025f64, 0.3, 0.8] {
            let mut t = BinomialTable::new(p);
            let q = p.min(1.0 - p);
            let lqq = (q / (1.0 - q)).ln();
            let mut a = seed::stream(9, 0, seed::Component::Other(2));
            let mut b = a.clone();
            for &n in &[
                1000u64,
                1000,
                1003,
                998,
                1000,
                5000,
                8191,
                8192,
                20_000,
                1003,
                998,
                700,
                1000,
                8192,
                20_000,
                100_000,
                100_000 + 4096,
                100_000,
                20_000,
                12_288,
                8192,
            ] {
                let k = btrs(n, q, lqq, &mut b);
                let fresh = if p > 0.5 { n - k } else { k };
                assert_eq!(t.sample(n, &mut a), fresh, "p = {p}, n = {n}");
            }
        }
    }
}
