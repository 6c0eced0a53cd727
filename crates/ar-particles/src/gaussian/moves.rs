//! The block walkers' move: displace, settle the ones that left `[0, L)` (walls, rings),
//! compact the stayers and bin them, in the hot loop of the step.

/// What the move does with a walker that ends outside `[0, L)`.
#[derive(Debug, Clone, Copy)]
pub(super) struct Ends {
    pub(super) length: f64,
    pub(super) left_wall: bool,
    pub(super) right_wall: bool,
    pub(super) ring: bool,
}

/// Where a walker that ended at `x` outside `[0, L)` (or at `-0.0`) goes.
pub(super) enum Settled {
    Inside(f64),
    LeftOut,
    RightOut,
}

/// The largest double below `length` (a position that rounded up to `length`).
pub(super) fn below(length: f64) -> f64 {
    f64::from_bits(length.to_bits() - 1)
}

impl Ends {
    /// Mirror at walls, wrap on a ring, or leave. Out of the hot path: only walkers that
    /// leave `[0, L)` come here.
    #[cold]
    pub(super) fn settle(&self, x: f64) -> Settled {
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
pub(super) const CHUNK: usize = 256;

/// Copies of the histogram the step counts into, block walker `j` into copy `j % LANES`.
/// Storage order stays nearly sorted by position (a walker moves a fraction of a cell per
/// step), so consecutive walkers mostly share a cell, and a single histogram would chain
/// each increment on the one before (a store-to-load round trip of ~5 cycles per walker).
pub(super) const LANES: usize = 4;
const _: () = assert!(LANES == 4, "move_chunk unrolls by four");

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
pub(super) fn move_chunk(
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
pub(super) fn cell_index(x: f64, inv_dx: f64) -> usize {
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
