//! Gaussian walkers: independent walkers at real positions, the article's particle method
//! (docs/algorithms.md, "Gaussian walkers").

use crate::walkers::{FillSampler, ReactionSamplers};
use crate::{ParticleError, WalkerParams};
use ar_core::normal::{fill_standard_normal, standard_normal};
use ar_core::{Crossings, Fill, ParticleMethod, Side};
use rand::Rng;
use serde::{Deserialize, Serialize};

mod band;
mod moves;

use band::Band;
use moves::{below, move_chunk, Ends, CHUNK, LANES};

/// Walkers at real positions in `[0, n dx)`; each step every walker moves by
/// `sigma N(0, 1)`, `sigma = sqrt(2 D dt)`.
///
/// Each reservoir is a band of `nb = max(1, ceil(6 sigma / dx))` cells beyond its end face,
/// refilled every step: each band cell gets a count by the edge's fill rule with mean
/// `g dx`, positions uniform in the cell. Block walkers that end at `x < 0` leave left,
/// at `x >= n dx` leave right; band walkers that end inside `[0, n dx)` join, the others
/// are discarded. With the Poisson fill only the joiners are drawn, with the law of the
/// band walkers that join (`band.rs`: a Poisson process thinned exactly). Counts are
/// binned after the move (cell `floor(x / dx)`, computed as `x * (1/dx)` and capped at
/// `n - 1`).
///
/// Ends: a *wall* has no band and mirrors the walkers that cross it
/// (`x -> -x` on the left, `x -> 2 L - x` on the right, repeated while a walker lies
/// outside: the image construction of Brownian motion reflected at the wall, exact for one
/// step); on a *ring* (both ends periodic) a walker that leaves re-enters at the other end,
/// `x mod L`, and there are no bands. Only walkers that leave `[0, L)` take this path, so
/// the loop over the others is unchanged.
///
/// Reactions, after the move and the bands: every walker in the block dies with
/// probability `p = 1 - exp(-k2 dt)` (drawn as geometric gaps between deaths in storage
/// order, one uniform per death and one more), then each cell gains `Poisson(k1 dx dt)`
/// walkers at positions uniform in the cell.
///
/// Draw order (value stability): one normal per block walker in storage order, then the
/// left band, then the right band (reservoir ends only): with the Poisson fill the
/// proposal count and per proposal one uniform (two beyond the band's far edge) and one
/// more; with the rounded fill band cells `k = 0..nb` outwards (count, then per walker a
/// uniform and a normal). Then with reactions the death gaps
/// and, cell by cell, the birth count and a uniform per birth. Leavers and the dead are
/// removed by stable compaction, joiners and births appended, so storage order is
/// deterministic.
///
/// Serializes every walker position in storage order (the order of the normal draws), so a
/// restored block continues with the same bits; the reservoir samplers are rebuilt.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct GaussianWalkers {
    params: WalkerParams,
    sigma: f64,
    band: usize,
    length: f64,
    inv_dx: f64,
    /// Beside a checkpoint's JSON head as `.npy` (see `ar_core::npy`).
    #[serde(with = "ar_core::npy::vec_f64")]
    positions: Vec<f64>,
    counts: Vec<u64>,
    /// Scratch histograms of the step (see [`LANES`]), zero between steps; not state.
    #[serde(skip)]
    bins: Vec<[u64; LANES]>,
    left: FillSampler,
    right: FillSampler,
    /// Deaths and births (`None` without reactions).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    reactions: Option<ReactionSamplers>,
    /// `(created, destroyed)` of the last step (booked by the caller; not state).
    #[serde(skip)]
    reacted: (u64, u64),
}

impl GaussianWalkers {
    /// A block whose cell `i` holds `fill.sample(initial_density[i] * dx)` walkers at
    /// positions uniform in the cell.
    ///
    /// # Errors
    /// [`ParticleError::OutOfRange`] for no cells or a `dx`, `D` or `dt` that is not positive
    /// and finite; [`ParticleError::InitialDensity`] for a negative or non-finite density.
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
        let dx = params.dx;
        let length = params.length();
        let mut positions = Vec::new();
        for (i, &rho) in initial_density.iter().enumerate() {
            for _ in 0..fill.sample(rho * dx, rng) {
                // (i + U) dx can round up to (i + 1) dx; at the far end keep it inside.
                let x = (i as f64 + rng.random::<f64>()) * dx;
                positions.push(if x < length {
                    x
                } else {
                    f64::from_bits(length.to_bits() - 1)
                });
            }
        }
        Self::from_positions(params, positions)
    }

    /// A block with walkers at the given positions.
    ///
    /// # Errors
    /// As [`GaussianWalkers::new`], and [`ParticleError::Position`] for a position outside
    /// `[0, cells dx)`.
    pub fn from_positions(
        params: WalkerParams,
        mut positions: Vec<f64>,
    ) -> Result<Self, ParticleError> {
        params.validate()?;
        let length = params.length();
        if let Some(&value) = positions.iter().find(|&&x| !(0.0..length).contains(&x)) {
            return Err(ParticleError::Position { value, length });
        }
        let sigma = params.sigma();
        let band = ((6.0 * sigma / params.dx).ceil() as usize).max(1);
        // Head room for the fluctuating population, so that steps rarely reallocate.
        positions.reserve(positions.len() / 4 + 1024);
        let mut walkers = Self {
            params,
            sigma,
            band,
            length,
            inv_dx: 1.0 / params.dx,
            positions,
            counts: vec![0; params.cells],
            bins: Vec::new(),
            left: FillSampler::new(params.left_fill),
            right: FillSampler::new(params.right_fill),
            reactions: ReactionSamplers::new(params.reactions, params.dx, params.dt),
            reacted: (0, 0),
        };
        walkers.rebin();
        Ok(walkers)
    }

    /// A block with exactly `walkers` walkers in each cell, at positions uniform in the
    /// cell (the uniform start of a closed system).
    ///
    /// # Errors
    /// As [`GaussianWalkers::from_positions`].
    pub fn uniform<R: Rng + ?Sized>(
        params: WalkerParams,
        walkers: u64,
        rng: &mut R,
    ) -> Result<Self, ParticleError> {
        params.validate()?;
        let (dx, length) = (params.dx, params.length());
        let mut positions = Vec::with_capacity(params.cells * walkers as usize);
        for i in 0..params.cells {
            for _ in 0..walkers {
                let x = (i as f64 + rng.random::<f64>()) * dx;
                positions.push(if x < length { x } else { below(length) });
            }
        }
        Self::from_positions(params, positions)
    }

    fn ends(&self) -> Ends {
        let p = &self.params;
        Ends {
            length: self.length,
            left_wall: p.left_boundary == ar_core::Boundary::Wall,
            right_wall: p.right_boundary == ar_core::Boundary::Wall,
            ring: p.is_ring(),
        }
    }

    /// The parameters the block was built with.
    pub fn params(&self) -> &WalkerParams {
        &self.params
    }

    /// `sigma = sqrt(2 D dt)`.
    pub fn sigma(&self) -> f64 {
        self.sigma
    }

    /// Cells in each reservoir band, `nb = max(1, ceil(6 sigma / dx))`.
    pub fn band_cells(&self) -> usize {
        self.band
    }

    /// Walker positions, in `[0, cells dx)`.
    pub fn positions(&self) -> &[f64] {
        &self.positions
    }

    /// The cell that position `x` (inside the block) is binned into.
    #[inline]
    pub fn cell_of(&self, x: f64) -> usize {
        ((x * self.inv_dx) as usize).min(self.counts.len() - 1)
    }

    fn rebin(&mut self) {
        self.counts.iter_mut().for_each(|c| *c = 0);
        for i in 0..self.positions.len() {
            let c = self.cell_of(self.positions[i]);
            self.counts[c] += 1;
        }
    }

    /// The step with the normal deviates drawn by `normal` (tests script them).
    #[cfg(test)]
    pub(crate) fn step_with<R, N>(
        &mut self,
        left: f64,
        right: f64,
        rng: &mut R,
        normal: N,
    ) -> Crossings<u64>
    where
        R: Rng + ?Sized,
        N: FnMut(&mut R) -> f64,
    {
        self.step_impl(left, right, rng, normal, |r, z, normal| {
            z.iter_mut().for_each(|v| *v = normal(r));
        })
    }

    /// The step; `fill(rng, z, normal)` must fill `z` with what as many calls of `normal`
    /// in a row would give (the block walkers' normals are drawn a chunk at a time).
    #[inline(always)]
    fn step_impl<R, N, F>(
        &mut self,
        left: f64,
        right: f64,
        rng: &mut R,
        mut normal: N,
        mut fill: F,
    ) -> Crossings<u64>
    where
        R: Rng + ?Sized,
        N: FnMut(&mut R) -> f64,
        F: FnMut(&mut R, &mut [f64], &mut N),
    {
        let (sigma, length, inv_dx, dx) = (self.sigma, self.length, self.inv_dx, self.params.dx);
        let ends = self.ends();
        let open = [self.params.is_open(0), self.params.is_open(1)];
        let cells = self.counts.len();
        // Row `cells` catches the x * (1/dx) that round up to `cells` (folded into the last
        // cell below). Sized here, not in the constructor alone, because a restored block
        // starts without it: one allocation on its first step.
        if self.bins.len() != cells + 1 {
            self.bins = vec![[0; LANES]; cells + 1];
        }
        let bins = &mut self.bins[..];
        let mut out = Crossings::default();

        // Block walkers, in chunks: draw the chunk's normals (storage order), then move,
        // count leavers, compact the stayers in place and bin them.
        let total = self.positions.len();
        let positions = &mut self.positions[..];
        let mut z = [0.0f64; CHUNK];
        let (mut kept, mut left_out, mut right_out) = (0, 0, 0);
        let mut start = 0;
        while start < total {
            let len = CHUNK.min(total - start);
            let z = &mut z[..len];
            fill(rng, z, &mut normal);
            let (k, l, r) = move_chunk(
                &mut positions[..start + len],
                start,
                z,
                (sigma, inv_dx),
                &ends,
                bins,
                kept,
            );
            kept = k;
            left_out += l;
            right_out += r;
            start += len;
        }
        out.left_out = left_out;
        out.right_out = right_out;
        self.positions.truncate(kept);

        // Reservoir bands (band.rs): the joiners are appended and binned into copy 0.
        for (right, g) in [(false, left), (true, right)] {
            if !open[usize::from(right)] {
                continue;
            }
            let sampler = if right {
                &mut self.right
            } else {
                &mut self.left
            };
            let mut band = Band {
                sigma,
                cells: self.band,
                dx,
                length,
                inv_dx,
                right,
                positions: &mut self.positions,
                bins,
            };
            let joined = match sampler.fill() {
                Fill::Poisson => band.poisson(g, sampler, rng),
                Fill::Rounded => band.cell_by_cell(g, sampler, rng, &mut normal),
            };
            if right {
                out.right_in = joined;
            } else {
                out.left_in = joined;
            }
        }

        // Merge the copies, leaving them zero for the next step.
        for (c, b) in self.counts.iter_mut().zip(bins.iter_mut()) {
            *c = b.iter().sum();
            *b = [0; LANES];
        }
        let spill: u64 = bins[cells].iter().sum();
        bins[cells] = [0; LANES];
        self.counts[cells - 1] += spill;
        if self.reactions.is_some() {
            self.react(rng);
        }
        out
    }

    /// Deaths (geometric gaps in storage order), then births cell by cell.
    fn react<R: Rng + ?Sized>(&mut self, rng: &mut R) {
        let Some(r) = &mut self.reactions else {
            return;
        };
        let total = self.positions.len() as u64;
        let mut died = 0;
        let first = r.survivors_before_death(rng);
        if first < total {
            let (mut read, mut write) = (first as usize, first as usize);
            let total = total as usize;
            while read < total {
                // `read` dies.
                let x = self.positions[read];
                let c = ((x * self.inv_dx) as usize).min(self.counts.len() - 1);
                self.counts[c] -= 1;
                died += 1;
                let gap = r.survivors_before_death(rng);
                let start = read + 1;
                let end = start
                    .saturating_add(usize::try_from(gap).unwrap_or(usize::MAX))
                    .min(total);
                self.positions.copy_within(start..end, write);
                write += end - start;
                read = end;
            }
            self.positions.truncate(write);
        }
        let (dx, length) = (self.params.dx, self.length);
        let mut born = 0;
        for (i, c) in self.counts.iter_mut().enumerate() {
            let b = r.births(rng);
            for _ in 0..b {
                let x = (i as f64 + rng.random::<f64>()) * dx;
                self.positions
                    .push(if x < length { x } else { below(length) });
            }
            *c += b;
            born += b;
        }
        self.reacted = (born, died);
    }
}

impl ParticleMethod for GaussianWalkers {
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

    fn total(&self) -> u64 {
        self.positions.len() as u64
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

    /// One step with reservoir (or handshake) densities `left`, `right` filling the bands
    /// (negative or NaN densities send no walkers, as [`Fill::sample`]).
    fn step<R: Rng + ?Sized>(&mut self, left: f64, right: f64, rng: &mut R) -> Crossings {
        self.step_counts(left, right, rng).as_f64()
    }

    fn reacted(&self) -> (f64, f64) {
        (self.reacted.0 as f64, self.reacted.1 as f64)
    }
}

impl GaussianWalkers {
    /// One step as [`ParticleMethod::step`], the crossings as counts.
    pub fn step_counts<R: Rng + ?Sized>(
        &mut self,
        left: f64,
        right: f64,
        rng: &mut R,
    ) -> Crossings<u64> {
        self.step_impl(left, right, rng, standard_normal, |r, z, _| {
            fill_standard_normal(r, z);
        })
    }
}
