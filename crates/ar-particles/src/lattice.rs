//! Lattice walkers: integer cell counts, one multinomial draw per cell and step
//! (docs/algorithms.md, "Lattice walkers").

use crate::walkers::{heads, BinomialTable, FillSampler, ReactionSamplers};
use crate::{ParticleError, WalkerParams};
use ar_core::{Crossings, Fill, ParticleMethod, Side};
use rand::Rng;
use serde::{Deserialize, Serialize};

/// Walkers on the lattice of cell centres: in one step of `dt` every walker hops right with
/// probability `lambda = D dt / dx^2`, left with probability `lambda`, or stays.
///
/// Only the counts matter, so a step draws, for each cell `i`, the hops
/// `H_i ~ Bin(N_i, 2 lambda)` and how many of them go right, `R_i ~ Bin(H_i, 1/2)` (one fair
/// coin per hop: together the multinomial `(lambda, lambda, 1 - 2 lambda)`), `L_i = H_i - R_i`,
/// and injects from each reservoir cell `E ~ Poisson(lambda g dx)` (fill `poisson`) or
/// `E ~ Bin(floor(g dx + U), lambda)` (fill `rounded`, drawn as the right hops of that many
/// walkers, as in a cell). Then
/// `N_i' = N_i - R_i - L_i + R_{i-1} + L_{i+1}` with `R_{-1} = E_L`, `L_n = E_R`. The cost of a
/// step is bounded independently of the number of walkers per cell (one binomial per cell;
/// the right hops one random bit per hop while there are at most 1024, a second binomial
/// beyond), and its mean is exactly the explicit finite-difference scheme:
/// `E[N'] = (I + lambda Lap_D) N + b` (docs/algorithms.md).
///
/// Ends: at a *wall* nothing is injected and the walkers that would hop out
/// through it stay in the end cell (`N_0' = N_0 - R_0 + L_1` on the left); on a *ring*
/// (both ends periodic) `L_0` arrives in the last cell and `R_{n-1}` in the first, and
/// nothing is injected.
///
/// Reactions, after the hops, cell by cell: `D_i ~ Bin(N_i', 1 - exp(-k2 dt))`
/// walkers die, then `B_i ~ Poisson(k1 dx dt)` are born; `N_i'' = N_i' - D_i + B_i`. Both
/// laws preserve a product-Poisson state, so with Poisson reservoirs the stationary law
/// stays product-Poisson at any `dt`. The cost is one binomial and one Poisson draw more
/// per cell-step, and nothing without reactions.
///
/// Draw order (part of the value-stability contract): `E_L`, `E_R` (reservoir ends only),
/// then `H_i, R_i` for `i = 0..n`, then with reactions `D_i, B_i` for `i = 0..n`; a draw
/// whose count or mean is `0` is skipped.
///
/// Serializes its parameters, counts and the probabilities of its binomial tables; the
/// cached samplers are rebuilt on restore and draw the same bits (see `FillSampler` and
/// `BinomialTable`), so a restored block continues exactly as the original would have.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct LatticeWalkers {
    params: WalkerParams,
    lambda: f64,
    counts: Vec<u64>,
    /// `Bin(., 2 lambda)`: the hops out of a cell.
    hops: BinomialTable,
    /// `Bin(., 1/2)`: the right hops among many hops (see [`heads`]).
    half: BinomialTable,
    left: FillSampler,
    right: FillSampler,
    /// Deaths and births (`None` without reactions).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    reactions: Option<ReactionSamplers>,
    /// `(created, destroyed)` of the last step (booked by the caller; not state).
    #[serde(skip)]
    reacted: (u64, u64),
}

impl LatticeWalkers {
    /// A block whose cell `i` holds `fill.sample(initial_density[i] * dx)` walkers.
    ///
    /// # Errors
    /// [`ParticleError::OutOfRange`] for no cells, a `dx`, `D` or `dt` that is not positive
    /// and finite, or `2 lambda > 1` (key `time.dt`, with the limit `dt_max = dx^2 / (2 D)`);
    /// [`ParticleError::InitialDensity`] for a negative or non-finite density.
    ///
    /// # Panics
    /// If `initial_density.len() != params.cells`.
    #[track_caller]
    pub fn new<R: Rng + ?Sized>(
        params: WalkerParams,
        initial_density: &[f64],
        fill: Fill,
        rng: &mut R,
    ) -> Result<Self, ParticleError> {
        params.validate()?;
        params.validate_density(initial_density)?;
        let counts = initial_density
            .iter()
            .map(|&rho| fill.sample(rho * params.dx, rng))
            .collect();
        Self::from_counts(params, counts)
    }

    /// A block with the given walker counts (one per cell).
    ///
    /// # Errors
    /// As [`LatticeWalkers::new`], except the density check.
    ///
    /// # Panics
    /// If `counts.len() != params.cells`.
    #[track_caller]
    pub fn from_counts(params: WalkerParams, counts: Vec<u64>) -> Result<Self, ParticleError> {
        params.validate()?;
        assert_eq!(
            counts.len(),
            params.cells,
            "{} counts for {} cells",
            counts.len(),
            params.cells
        );
        let lambda = params.lambda();
        if 2.0 * lambda > 1.0 {
            let dt_max = params.dx * params.dx / (2.0 * params.diffusion);
            return Err(ParticleError::OutOfRange {
                key: "dt",
                value: params.dt,
                limit: format!(
                    "exceeds the lattice-walker limit dt_max = dx^2 / (2 D) = {dt_max} (lambda = {lambda} > 1/2: hop probabilities 2 lambda must not exceed 1)"
                ),
            });
        }
        Ok(Self {
            params,
            lambda,
            counts,
            // lambda <= 1/2 keeps this in [0, 1] (at lambda = 1/2 every walker hops).
            hops: BinomialTable::new((2.0 * lambda).min(1.0)),
            half: BinomialTable::new(0.5),
            left: FillSampler::new(params.left_fill),
            right: FillSampler::new(params.right_fill),
            reactions: ReactionSamplers::new(params.reactions, params.dx, params.dt),
            reacted: (0, 0),
        })
    }

    /// A block whose cell `i` holds exactly `walkers` walkers (the uniform start of a
    /// closed system).
    ///
    /// # Errors
    /// As [`LatticeWalkers::from_counts`].
    pub fn uniform(params: WalkerParams, walkers: u64) -> Result<Self, ParticleError> {
        params.validate()?;
        Self::from_counts(params, vec![walkers; params.cells])
    }

    /// The parameters the block was built with.
    pub fn params(&self) -> &WalkerParams {
        &self.params
    }

    /// The hop probability `lambda = D dt / dx^2`.
    pub fn lambda(&self) -> f64 {
        self.lambda
    }

    /// Walkers injected from one reservoir cell of density `g`.
    #[inline]
    fn inject<R: Rng + ?Sized>(&mut self, sampler: Side, g: f64, rng: &mut R) -> u64 {
        let (lambda, dx) = (self.lambda, self.params.dx);
        let (sampler, fill) = match sampler {
            Side::Left => (&mut self.left, self.params.left_fill),
            Side::Right => (&mut self.right, self.params.right_fill),
        };
        match fill {
            // A Poisson(g dx) reservoir thinned by lambda is Poisson(lambda g dx).
            Fill::Poisson => sampler.poisson(lambda * g * dx, rng),
            // The right hops of the reservoir cell's walkers: Bin(n, lambda).
            Fill::Rounded => {
                let n = sampler.sample(g * dx, rng);
                let h = self.hops.sample(n, rng);
                heads(h, &mut self.half, rng)
            }
        }
    }
}

impl ParticleMethod for LatticeWalkers {
    type Q = f64;

    fn cells(&self) -> usize {
        self.counts.len()
    }

    fn dx(&self) -> f64 {
        self.params.dx
    }

    fn dt(&self) -> f64 {
        self.params.dt
    }

    fn counts(&self) -> &[u64] {
        &self.counts
    }

    fn content(&self) -> f64 {
        self.total() as f64
    }

    fn end_state(&self, side: Side) -> f64 {
        crate::walkers::end_density(&self.counts, self.params.dx, side)
    }

    fn observe(&self, out: &mut [f64], _stride: usize) -> bool {
        crate::walkers::write_densities(&self.counts, self.params.dx, out);
        true
    }

    /// One step with reservoir densities `left`, `right` (negative or NaN densities inject
    /// nothing, as [`Fill::sample`]).
    fn step<R: Rng + ?Sized>(&mut self, left: f64, right: f64, rng: &mut R) -> Crossings {
        self.step_counts(left, right, rng).as_f64()
    }

    fn reacted(&self) -> (f64, f64) {
        (self.reacted.0 as f64, self.reacted.1 as f64)
    }
}

impl LatticeWalkers {
    /// One step as [`ParticleMethod::step`], the crossings as counts.
    pub fn step_counts<R: Rng + ?Sized>(
        &mut self,
        left: f64,
        right: f64,
        rng: &mut R,
    ) -> Crossings<u64> {
        let (open_l, open_r) = (self.params.is_open(0), self.params.is_open(1));
        let e_l = if open_l {
            self.inject(Side::Left, left, rng)
        } else {
            0
        };
        let e_r = if open_r {
            self.inject(Side::Right, right, rng)
        } else {
            0
        };
        // One pass, in place: cell i-1 is final once L_i is known. `arrive` is R_{i-1},
        // `pending` is stay_{i-1} + R_{i-2}, waiting for L_i.
        let mut arrive = e_l;
        let mut pending = 0;
        let mut left_out = 0;
        for i in 0..self.counts.len() {
            let n = self.counts[i];
            let h = self.hops.sample(n, rng);
            let r = heads(h, &mut self.half, rng);
            let l = h - r;
            if i == 0 {
                left_out = l;
            } else {
                self.counts[i - 1] = pending + l;
            }
            pending = n - r - l + arrive;
            arrive = r;
        }
        let last = self.counts.len() - 1;
        let mut out = Crossings {
            left_in: e_l,
            left_out,
            right_in: e_r,
            right_out: arrive,
        };
        if self.params.is_ring() {
            // L_0 arrives in the last cell, R_{n-1} in the first.
            self.counts[last] = pending + left_out;
            self.counts[0] += arrive;
            out.left_out = 0;
            out.right_out = 0;
        } else {
            self.counts[last] = pending + if open_r { e_r } else { arrive };
            if !open_r {
                // Reflected at the right wall: R_{n-1} stays.
                out.right_out = 0;
            }
            if !open_l {
                // Reflected at the left wall: L_0 stays.
                self.counts[0] += left_out;
                out.left_out = 0;
            }
        }
        if let Some(react) = &mut self.reactions {
            let (mut born, mut died) = (0, 0);
            for c in &mut self.counts {
                let d = react.deaths(*c, rng);
                let b = react.births(rng);
                *c = *c - d + b;
                died += d;
                born += b;
            }
            self.reacted = (born, died);
        }
        out
    }
}
