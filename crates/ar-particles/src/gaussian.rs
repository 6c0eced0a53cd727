//! Gaussian walkers: independent walkers at real positions, the article's particle method
//! (docs/algorithms.md, "Gaussian walkers").

use crate::walkers::{FillSampler, ReactionSamplers};
use crate::{ParticleError, WalkerParams};
use ar_core::normal::{fill_standard_normal, standard_normal};
use ar_core::{Crossings, Fill, ParticleMethod, Side};
use rand::Rng;
use serde::{Deserialize, Serialize};

/// Walkers at real positions in `[0, n dx)`; each step every walker moves by
/// `sigma N(0, 1)`, `sigma = sqrt(2 D dt)`.
///
/// Each reservoir is a band of `nb = max(1, ceil(6 sigma / dx))` cells beyond its end face,
/// refilled every step: each band cell gets a count by the edge's fill rule with mean
/// `g dx`, positions uniform in the cell. Block walkers that end at `x < 0` leave left,
/// at `x >= n dx` leave right; band walkers that end inside `[0, n dx)` join, the others
/// are discarded. Counts are binned after the move (cell `floor(x / dx)`, computed as
/// `x * (1/dx)` and capped at `n - 1`).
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
/// left band cells `k = 0..nb` outwards (count, then per walker a uniform and a normal),
/// then the right band likewise (reservoir ends only), then with reactions the death gaps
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

/// What the move does with a walker that ends outside `[0, L)`.
#[derive(Debug, Clone, Copy)]
struct Ends {
    length: f64,
    left_wall: bool,
    right_wall: bool,
    ring: bool,
}

/// Where a walker that ended at `x` outside `[0, L)` (or at `-0.0`) goes.
enum Settled {
    Inside(f64),
    LeftOut,
    RightOut,
}

/// The largest double below `length` (a position that rounded up to `length`).
fn below(length: f64) -> f64 {
    f64::from_bits(length.to_bits() - 1)
}

impl Ends {
    /// Mirror at walls, wrap on a ring, or leave. Out of the hot path: only walkers that
    /// leave `[0, L)` come here.
    #[cold]
    fn settle(&self, x: f64) -> Settled {
        let l = self.length;
        if self.ring {
            let y = x.rem_euclid(l);
            // rem_euclid of a tiny negative x rounds to l.
            return Settled::Inside(if y < l { y } else { below(l) });
        }
        let mut y = x;
        loop {
            if y < 0.0 {
                if !self.left_wall {
                    return Settled::LeftOut;
                }
                y = -y;
            } else if y >= l {
                if !self.right_wall {
                    return Settled::RightOut;
                }
                y = 2.0 * l - y;
                if y >= l {
                    y = below(l);
                }
            } else {
                return Settled::Inside(y);
            }
        }
    }
}

/// Block walkers moved per chunk: their normals are drawn first in one tight loop.
const CHUNK: usize = 256;

/// Copies of the histogram the step counts into, block walker `j` into copy `j % LANES`.
/// Storage order stays nearly sorted by position (a walker moves a fraction of a cell per
/// step), so consecutive walkers mostly share a cell, and a single histogram would chain
/// each increment on the one before (a store-to-load round trip of ~5 cycles per walker).
const LANES: usize = 4;
const _: () = assert!(LANES == 4, "move_chunk unrolls by four");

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

        // Reservoir bands: band cell k spans [-(k+1) dx, -k dx) on the left and
        // [L + k dx, L + (k+1) dx) on the right.
        for (side, g) in [(0, left), (1, right)] {
            if !open[side] {
                continue;
            }
            let sampler = if side == 0 {
                &mut self.left
            } else {
                &mut self.right
            };
            let mut joined = 0;
            for k in 0..self.band {
                let lo = if side == 0 {
                    -((k + 1) as f64)
                } else {
                    (cells + k) as f64
                };
                for _ in 0..sampler.sample(g * dx, rng) {
                    let u: f64 = rng.random();
                    let x = (lo + u) * dx + sigma * normal(rng);
                    if (0.0..length).contains(&x) {
                        self.positions.push(x);
                        bins[((x * inv_dx) as usize).min(cells)][0] += 1;
                        joined += 1;
                    }
                }
            }
            if side == 0 {
                out.left_in = joined;
            } else {
                out.right_in = joined;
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

/// Moves the block walkers `start..start + z.len()` (the end of `block`) by `sigma z`,
/// compacts the stayers to `kept..` and bins them into `bins` (walker `j` into copy
/// `j % LANES`, cell `floor(x / dx)` up to row `cells`). Returns the new `kept` and the
/// left and right leavers. Not inlined: its own register allocation keeps the loop free of
/// spills.
///
/// The new positions are written over the old ones first (a vectorised pass), and the
/// compaction then reads and writes `block` alone: its stores trail its loads by the
/// leavers so far, a few slots (a load from the normals, on the caller's stack, could
/// otherwise share its low 12 address bits with a store into `block`, and at a few hundred
/// walkers that relation would be the same every step). Stores into `block` and the
/// histogram are unchecked: 11 instructions per walker in the loop instead of 14.
#[inline(never)]
fn move_chunk(
    block: &mut [f64],
    start: usize,
    z: &[f64],
    (sigma, inv_dx): (f64, f64),
    ends: &Ends,
    bins: &mut [[u64; LANES]],
    mut kept: usize,
) -> (usize, u64, u64) {
    let length = ends.length;
    let (mut left_out, mut right_out) = (0, 0);
    let n = block.len();
    // Every row `cell_index` gives for `0 <= x < length` is below `bins.len()`: `x * inv_dx`
    // rounds to at most `fl(length * inv_dx)` (the unchecked increments below rely on it).
    assert!(bins.len() as f64 > length * inv_dx, "histogram rows");
    // First the new positions: a loop over two slices that the compiler vectorises.
    for (x, &v) in block[start..].iter_mut().zip(z) {
        *x += sigma * v;
    }
    // A macro, not a closure: LLVM would not inline a closure called five times.
    macro_rules! one {
        ($x:expr, $lane:expr) => {
            let x: f64 = $x;
            // One integer compare for 0 <= x < length: non-negative doubles order as their
            // bits, negative ones (sign bit set) compare above every positive length.
            if x.to_bits() < length.to_bits() {
                // SAFETY: `kept <= j < n = block.len()` (one store per walker read, at
                // most), and `block[kept]` is already read. `cell_index(x) <= cells` for
                // `0 <= x < length` (see `cell_index`), and `bins` has `cells + 1` rows
                // (checked once above). Unchecked: two compares and branches per walker.
                unsafe {
                    *block.get_unchecked_mut(kept) = x;
                    kept += 1;
                    bins.get_unchecked_mut(cell_index(x, inv_dx))[$lane] += 1;
                }
            } else {
                // Outside [0, L), or -0.0 (inside, like +0.0): walls and rings keep it.
                match ends.settle(x) {
                    Settled::Inside(y) => {
                        block[kept] = y;
                        kept += 1;
                        bins[cell_index(y.max(0.0), inv_dx)][$lane] += 1;
                    }
                    Settled::LeftOut => left_out += 1,
                    Settled::RightOut => right_out += 1,
                }
            }
        };
    }
    // Unrolled by LANES: the copy index is then a constant, an addressing-mode offset. The
    // group is read before any of it is written (the stores go to `kept <= j`).
    let mut j = start;
    while j + LANES <= n {
        let g: [f64; LANES] = block[j..j + LANES].try_into().expect("LANES values");
        one!(g[0], 0);
        one!(g[1], 1);
        one!(g[2], 2);
        one!(g[3], 3);
        j += LANES;
    }
    while j < n {
        one!(block[j], 0);
        j += 1;
    }
    (kept, left_out, right_out)
}

/// `floor(x / dx)` as `x * (1/dx)` truncated, for `0 <= x < length`.
#[inline(always)]
fn cell_index(x: f64, inv_dx: f64) -> usize {
    let y = x * inv_dx;
    debug_assert!((0.0..=(usize::MAX / 2) as f64).contains(&y));
    // SAFETY: `to_int_unchecked` needs `y` finite and inside `i64`. `x` is in
    // `[0, length)` (the caller checked it), `inv_dx = 1/dx` is finite and positive
    // (`WalkerParams::validate` refuses a `dx` whose `lambda = D dt / dx^2` is not finite,
    // so `dx > 1e-162`), and `y < length / dx * (1 + 4 eps) < cells + 1`, far inside `i64`
    // since `cells + 1` histogram rows of 32 bytes are allocated. (A `y` that rounds up to
    // `cells` lands in the spill row. Rounding is monotone, so `y <= fl(length / dx)`, which
    // `move_chunk` asserts is below the row count before it indexes `bins` unchecked.) This
    // saves the saturation checks of `as i64`, six instructions per walker in the hottest
    // loop.
    unsafe { y.to_int_unchecked::<i64>() as usize }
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
