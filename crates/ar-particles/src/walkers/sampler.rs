//! Samplers that the hot loops keep between steps, so that a parameter that repeats does
//! not rebuild its distribution (SPEC §9: a rebuild costs more than the draw).

use ar_core::Fill;
use rand::Rng;
use rand_distr::{Binomial, Distribution, Poisson};

/// `Fill::sample` with the Poisson sampler kept while the mean repeats.
///
/// Draws the same numbers from the same generator as [`Fill::sample`] (same distribution,
/// same bits): only the cost differs.
#[derive(Debug, Clone)]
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

    /// A count with mean `mean` by the fill rule (`0` for a mean that is not positive).
    #[inline]
    pub(crate) fn sample<R: Rng + ?Sized>(&mut self, mean: f64, rng: &mut R) -> u64 {
        if !(mean > 0.0) {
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
        if !(mean > 0.0) {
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

/// `Bin(n, p)` for a fixed `p` and varying `n`.
///
/// rand_distr's inversion method (used while `n min(p, 1-p) < 10`) computes `q^n` with a
/// `powf` at construction, which costs as much as the draw itself; for those `n` the
/// samplers are built once and looked up. Larger `n` use BTPE, whose set-up is a square
/// root. Table and fresh sampler are the same value, so the draws are identical.
#[derive(Debug, Clone)]
pub(crate) struct BinomialTable {
    p: f64,
    table: Vec<Binomial>,
}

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
            ((10.0 / q).ceil() as usize)
                .saturating_add(1)
                .min(TABLE_MAX)
        } else {
            0
        };
        let table = (0..len as u64).map(|n| binomial(n, p)).collect();
        Self { p, table }
    }

    /// One draw of `Bin(n, p)`; no draw at all for `n = 0`.
    #[inline]
    pub(crate) fn sample<R: Rng + ?Sized>(&self, n: u64, rng: &mut R) -> u64 {
        if n == 0 {
            return 0;
        }
        match self.table.get(n as usize) {
            Some(b) => b.sample(rng),
            None => binomial(n, self.p).sample(rng),
        }
    }
}

fn binomial(n: u64, p: f64) -> Binomial {
    Binomial::new(n, p).expect("p was checked to lie in [0, 1]")
}

#[cfg(test)]
mod tests {
    use super::*;
    use ar_core::seed;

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
    fn table_draws_the_bits_of_a_fresh_binomial() {
        let t = BinomialTable::new(0.025);
        let mut a = seed::stream(4, 0, seed::Component::Other(1));
        let mut b = a.clone();
        for n in [1u64, 7, 399, 400, 401, 511, 512, 10_000, 3] {
            assert_eq!(
                t.sample(n, &mut a),
                Binomial::new(n, 0.025).unwrap().sample(&mut b)
            );
        }
        assert_eq!(t.sample(0, &mut a), 0);
        assert_eq!(BinomialTable::new(1.0).sample(17, &mut a), 17);
        assert_eq!(BinomialTable::new(0.0).sample(17, &mut a), 0);
    }
}
