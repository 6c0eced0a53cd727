//! Advancing the block by one step of `dt`: the attempt count and the reservoir and ghost
//! draws around the attempt loops of `step`, and the block as a [`ParticleMethod`].

use super::step::{self, bernoulli_threshold};
use super::{Exclusion, ExclusionBoundary};
use ar_core::{Crossings, ParticleMethod, Side};
use rand::Rng;
use rand_distr::Distribution;

impl Exclusion {
    /// Advance the block by `dt` with the occupations `left` and `right` beyond its ends
    /// (of the reservoirs or, for a ghost end, of its ghost cell and the reservoir behind
    /// it; clamped into `[0, 1]`, `NaN` as `0`; ignored on a ring). Returns what crossed the
    /// end faces, as counts ([`ParticleMethod::step`] returns them as amounts of mass).
    ///
    /// Draw order (part of the value-stability contract): the attempt count
    /// `K ~ Poisson((p + q) n dt)`; open blocks then the left and right reservoir sites, the
    /// left ghost's sites, the right ghost's sites (left to right); then per attempt the
    /// site (and, unless `p = q` or a rate is zero, the direction), and after an attempt
    /// that touched a reservoir site, that site's new content.
    pub fn step_counts<R: Rng + ?Sized>(
        &mut self,
        left: f64,
        right: f64,
        rng: &mut R,
    ) -> Crossings<u64> {
        let k = match &self.derived.attempts {
            Some(p) => p.sample(rng) as u64,
            None => unreachable!("an Exclusion is always built with its sampler"),
        };
        let (bl, br) = (self.face_bond(0), self.face_bond(self.params.cells));
        let before = [
            self.hops[2 * bl + 1],
            self.hops[2 * bl],
            self.hops[2 * br],
            self.hops[2 * br + 1],
        ];
        let picker = self.derived.picker;
        match self.params.boundary {
            ExclusionBoundary::Periodic => {
                step::ring(&mut self.occ, &mut self.hops, k, &picker, rng)
            }
            ExclusionBoundary::Open { .. } => {
                let thr = [bernoulli_threshold(left), bernoulli_threshold(right)];
                let last = self.occ.len() - 2;
                self.occ[1] = u8::from((rng.next_u64() >> 11) < thr[0]);
                self.occ[last] = u8::from((rng.next_u64() >> 11) < thr[1]);
                let s = self.params.sites_per_cell;
                let ranges = [2..2 + s, last - s..last];
                for side in 0..2 {
                    if self.derived.ghosts[side] {
                        for o in &mut self.occ[ranges[side].clone()] {
                            *o = u8::from((rng.next_u64() >> 11) < thr[side]);
                        }
                    }
                }
                step::open(&mut self.occ, &mut self.hops, k, &picker, thr, rng);
            }
        }
        self.attempts += k;
        self.recount();
        Crossings {
            left_in: self.hops[2 * bl + 1] - before[0],
            left_out: self.hops[2 * bl] - before[1],
            right_in: self.hops[2 * br] - before[2],
            right_out: self.hops[2 * br + 1] - before[3],
        }
    }
}

/// The exclusion block as a particle method of the mass: its state beyond an end is an
/// occupation, which with `a = 1` and `dx = S` is the density `n / dx`.
impl ParticleMethod for Exclusion {
    type Q = f64;

    fn cells(&self) -> usize {
        self.params.cells
    }

    fn dx(&self) -> f64 {
        Exclusion::dx(self)
    }

    fn dt(&self) -> f64 {
        self.params.dt
    }

    fn counts(&self) -> &[u64] {
        &self.counts
    }

    fn content(&self) -> f64 {
        Exclusion::total(self) as f64
    }

    /// The end cell's occupation `n / S` (its density).
    fn end_state(&self, side: Side) -> f64 {
        crate::walkers::end_density(&self.counts, Exclusion::dx(self), side)
    }

    /// Cell occupations `n_i / S` (the densities).
    fn observe(&self, out: &mut [f64], _stride: usize) -> bool {
        crate::walkers::write_densities(&self.counts, Exclusion::dx(self), out);
        true
    }

    /// [`Exclusion::step_counts`], the crossings as amounts of mass.
    fn step<R: Rng + ?Sized>(&mut self, left: f64, right: f64, rng: &mut R) -> Crossings {
        self.step_counts(left, right, rng).as_f64()
    }
}
