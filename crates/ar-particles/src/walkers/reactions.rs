//! The linear reactions of both walker methods: after the hops every walker
//! dies with probability `1 - exp(-k2 dt)`, then every cell gains `Poisson(k1 dx dt)`
//! walkers (uniform in the cell for Gaussian walkers).

use super::{BinomialTable, FillSampler};
use ar_core::{Fill, Reactions};
use rand::Rng;
use serde::{Deserialize, Serialize};

/// The samplers of the reactions, built once from the rates and the step: the parameters
/// repeat every step, so nothing is rebuilt in the step.
///
/// Serializes the death probability (as its [`BinomialTable`]) and the birth mean; the
/// cached samplers are rebuilt and draw the same bits.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(crate) struct ReactionSamplers {
    /// `Bin(., 1 - exp(-k2 dt))`: the deaths among a cell's walkers (lattice).
    deaths: BinomialTable,
    /// `k2 dt = -ln(1 - p)`: the rate of the geometric gaps between deaths (Gaussian).
    rate_dt: f64,
    /// `k1 dx dt`: the mean births per cell.
    birth_mean: f64,
    births: FillSampler,
}

impl ReactionSamplers {
    /// The samplers for `reactions` over steps of `dt` in cells of width `dx`; `None`
    /// without reactions (the step then draws nothing for them).
    pub(crate) fn new(reactions: Reactions, dx: f64, dt: f64) -> Option<Self> {
        reactions.is_active().then(|| Self {
            deaths: BinomialTable::new(reactions.death_probability(dt)),
            rate_dt: reactions.degradation * dt,
            birth_mean: reactions.births(dx, dt),
            births: FillSampler::new(Fill::Poisson),
        })
    }

    /// Deaths among `n` walkers: `Bin(n, 1 - exp(-k2 dt))` (no draw for `n = 0`). Where the
    /// table would build a fresh inversion sampler (`n p < 10` beyond its cached `n`, whose
    /// `q^n` set-up costs more than a draw) the deaths are counted by geometric gaps
    /// instead ([`ReactionSamplers::survivors_before_death`]; the same law, about
    /// `n p + 1` uniforms).
    #[inline]
    pub(crate) fn deaths<R: Rng + ?Sized>(&mut self, n: u64, rng: &mut R) -> u64 {
        if !self.deaths.builds_fresh(n) {
            return self.deaths.sample(n, rng);
        }
        let mut k = 0;
        let mut at = self.survivors_before_death(rng);
        while at < n {
            k += 1;
            at = at
                .saturating_add(1)
                .saturating_add(self.survivors_before_death(rng));
        }
        k
    }

    /// Births in one cell: `Poisson(k1 dx dt)` (no draw when `k1 = 0`).
    #[inline]
    pub(crate) fn births<R: Rng + ?Sized>(&mut self, rng: &mut R) -> u64 {
        self.births.poisson(self.birth_mean, rng)
    }

    /// How many walkers survive before the next death, for walkers that each die
    /// independently with probability `p = 1 - exp(-k2 dt)`: `Geometric(p)` on `0, 1, ..`,
    /// drawn as `floor(-ln(1 - U) / (k2 dt))` (one uniform), `u64::MAX` without deaths.
    #[inline]
    pub(crate) fn survivors_before_death<R: Rng + ?Sized>(&self, rng: &mut R) -> u64 {
        if self.rate_dt == 0.0 {
            return u64::MAX;
        }
        let u: f64 = rng.random();
        // -ln(1 - U) is Exp(1); `as` saturates at u64::MAX.
        (-(-u).ln_1p() / self.rate_dt).floor() as u64
    }
}
