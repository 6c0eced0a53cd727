//! The reservoir bands: the walkers that enter the block from beyond an open end in a step.
//!
//! A band is `nb` cells beyond the end face, `w = nb dx` wide, filled every step with
//! walkers at density `g`; each moves by `sigma N(0, 1)` and joins if it lands in
//! `[0, L)`. With the Poisson fill the band is a Poisson process of intensity `g` on
//! `(0, w)` (distance `d` from the face), so by the mapping and thinning theorems the
//! joiners are a Poisson process too, and [`Band::poisson`] draws them directly:
//!
//! - walker at `d = sigma s` joins with landing depth `y = sigma (xi - s)` when its normal
//!   `xi` exceeds `s`; the pairs `(s, xi)` that join have intensity
//!   `g sigma phi(xi) 1{0 <= s < beta, s < xi}`, `beta = w / sigma`;
//! - so `xi` has intensity `g sigma phi(xi) min(xi, beta)` on `xi > 0`, and given `xi`, `s`
//!   is uniform on `[0, min(xi, beta))`;
//! - `g sigma xi phi(xi)` is `g sigma phi(0)` times the Rayleigh density, drawn exactly as
//!   `xi = sqrt(-2 ln U)`; thinning it with probability `min(xi, beta) / xi` (a test only
//!   when `xi > beta`, probability `exp(-beta^2 / 2) < 2e-8` for `beta >= 6`) leaves the
//!   intensity above.
//!
//! The law of the joiners (their number and landing positions, independent of the block)
//! is the same as filling every band cell and moving every band walker, but a step draws
//! about `2.2 + 2.5 n_in` numbers instead of `nb (1 + 2 g dx)`: at 14 walkers per cell
//! and `nb = 2`, 8 instead of 58. The rounded fill is not a Poisson process, so
//! [`Band::cell_by_cell`] fills and moves every band walker.

use super::LANES;
use crate::walkers::FillSampler;
use rand::Rng;

/// `1 / sqrt(2 pi)`: the standard normal density at 0, and `E[max(N, 0)]`.
const PHI0: f64 = 0.398_942_280_401_432_7;

/// One side's band, and where its joiners go.
pub(super) struct Band<'a> {
    /// `sigma = sqrt(2 D dt)`.
    pub(super) sigma: f64,
    /// Cells in the band, `nb`.
    pub(super) cells: usize,
    /// `dx`.
    pub(super) dx: f64,
    /// Block length `L = n dx`.
    pub(super) length: f64,
    /// `1 / dx`.
    pub(super) inv_dx: f64,
    /// `true` for the band beyond `x = L`.
    pub(super) right: bool,
    /// The block's positions: joiners are appended.
    pub(super) positions: &'a mut Vec<f64>,
    /// The step's histogram copies (`n + 1` rows, the last one the spill row).
    pub(super) bins: &'a mut [[u64; LANES]],
}

impl Band<'_> {
    /// Append a walker that ended at `x`; `true` if it lands in `[0, L)` (joins).
    #[inline]
    fn land(&mut self, x: f64) -> bool {
        if !(0.0..self.length).contains(&x) {
            return false;
        }
        self.positions.push(x);
        let row = ((x * self.inv_dx) as usize).min(self.bins.len() - 1);
        self.bins[row][0] += 1;
        true
    }

    /// The joiners of a Poisson band of density `g`, drawn directly (module docs). Draws
    /// the proposal count `Poisson(g sigma phi(0))`, then per proposal a uniform `u`
    /// (`xi = sqrt(-2 ln(1 - u))`), when `xi > beta` a uniform for the thinning, and a
    /// uniform `v` for the source (`y = sigma xi (1 - v)`, or `sigma (xi - beta v)` beyond
    /// the band). Returns the joiners.
    pub(super) fn poisson<R: Rng + ?Sized>(
        &mut self,
        g: f64,
        sampler: &mut FillSampler,
        rng: &mut R,
    ) -> u64 {
        let sigma = self.sigma;
        let beta = self.cells as f64 * self.dx / sigma;
        let mut joined = 0;
        for _ in 0..sampler.poisson(g * sigma * PHI0, rng) {
            let u: f64 = rng.random();
            let xi = (-2.0 * (1.0 - u).ln()).sqrt();
            let y = if xi <= beta {
                let v: f64 = rng.random();
                sigma * xi * (1.0 - v)
            } else {
                let keep: f64 = rng.random();
                if keep * xi >= beta {
                    continue;
                }
                let v: f64 = rng.random();
                sigma * (xi - beta * v)
            };
            let x = if self.right { self.length - y } else { y };
            joined += u64::from(self.land(x));
        }
        joined
    }

    /// The joiners of a band filled cell by cell by `sampler` (mean `g dx` a cell), each
    /// walker moved by `sigma normal`: per band cell outwards the count, then per walker a
    /// uniform (its position in the cell) and a normal. Returns the joiners.
    pub(super) fn cell_by_cell<R, N>(
        &mut self,
        g: f64,
        sampler: &mut FillSampler,
        rng: &mut R,
        normal: &mut N,
    ) -> u64
    where
        R: Rng + ?Sized,
        N: FnMut(&mut R) -> f64,
    {
        let (sigma, dx) = (self.sigma, self.dx);
        let block_cells = self.bins.len() - 1;
        let mut joined = 0;
        for k in 0..self.cells {
            // Band cell k spans [-(k+1) dx, -k dx) on the left, [L + k dx, L + (k+1) dx)
            // on the right; `lo` is its lower edge in cells.
            let lo = if self.right {
                (block_cells + k) as f64
            } else {
                -((k + 1) as f64)
            };
            for _ in 0..sampler.sample(g * dx, rng) {
                let u: f64 = rng.random();
                let x = (lo + u) * dx + sigma * normal(rng);
                joined += u64::from(self.land(x));
            }
        }
        joined
    }
}

#[cfg(test)]
#[path = "band_tests.rs"]
mod tests;
