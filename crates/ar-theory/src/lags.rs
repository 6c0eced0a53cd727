//! `A^k X` at many lags `k`: the two-time correlations `<dX(t + k) dX(t)^T> = A^k C`.
//!
//! The lags are visited in ascending order and each is reached from the one before, so a
//! set of lags costs the products up to the largest one, once. Each gap `d` between
//! consecutive lags is bridged by the cheaper of
//!
//! - `d` repeated products `X <- A X`: `2 n^3` flops each, or `2 (2w + 1) n^2` when `A`
//!   is banded with half-bandwidth `w <= n/16` (the diffusion maps);
//! - binary powering: `X <- A^(2^j) X` for the set bits `j` of `d`, the squares
//!   `A^(2^j)` built once and kept (`2 n^3` flops per square and per set bit).
//!
//! When all the repeated products together cost at most [`PLAIN_BUDGET`] flops they are
//! used throughout, as dense faer products: such systems are small, the work is well under
//! a second, and their files keep the same bits as the plain recursion `A (A (... C))`.

use crate::lyapunov::Band;
use faer::{Mat, MatRef};

/// Total flops below which the lags are plain repeated dense products.
pub const PLAIN_BUDGET: f64 = (1u64 << 30) as f64;

/// How the products `A X` are formed.
enum Step {
    Dense,
    Banded(Band),
}

/// `A^k X` for every `k` in `lags` (any order, repeats allowed): `visit(q, &A^{lags[q]} X)`
/// is called once per entry, in ascending order of the lag.
///
/// # Panics
/// If `A` is not square or `X` has not as many rows as `A`.
#[track_caller]
pub(crate) fn for_each_power(
    a: MatRef<'_, f64>,
    x: Mat<f64>,
    lags: &[usize],
    mut visit: impl FnMut(usize, &Mat<f64>),
) {
    let n = a.nrows();
    assert!(
        a.ncols() == n && x.nrows() == n,
        "A^k X: A is {}x{}, X has {} rows",
        n,
        a.ncols(),
        x.nrows()
    );
    let mut order: Vec<usize> = (0..lags.len()).collect();
    order.sort_by_key(|&q| lags[q]);
    let max = order.last().map_or(0, |&q| lags[q]);
    let nf = n as f64;
    let dense_flops = 2.0 * nf * nf * x.ncols() as f64;
    let plain = max as f64 * dense_flops <= PLAIN_BUDGET;
    let step = match (plain, Band::of(a)) {
        (false, Some(b)) => Step::Banded(b),
        _ => Step::Dense,
    };
    let step_flops = match &step {
        Step::Dense => dense_flops,
        Step::Banded(b) => 2.0 * (2 * b.half_width() + 1) as f64 * nf * x.ncols() as f64,
    };
    let square_flops = 2.0 * nf * nf * nf;
    // squares[j] = A^(2^j), built on demand.
    let mut squares: Vec<Mat<f64>> = Vec::new();
    let mut x = x;
    // The other half of a ping-pong pair for the banded products.
    let mut spare = match &step {
        Step::Banded(_) => Mat::<f64>::zeros(x.nrows(), x.ncols()),
        Step::Dense => Mat::<f64>::zeros(0, 0),
    };
    let mut done = 0;
    for q in order {
        let k = lags[q];
        let d = k - done;
        let bits = usize::BITS - d.leading_zeros();
        let new_squares = (bits as usize).saturating_sub(squares.len().max(1));
        let power_flops = new_squares as f64 * square_flops + d.count_ones() as f64 * dense_flops;
        if plain || d as f64 * step_flops <= power_flops {
            for _ in 0..d {
                match &step {
                    Step::Dense => x = a * &x,
                    Step::Banded(b) => {
                        b.left_into(x.as_ref(), &mut spare);
                        std::mem::swap(&mut x, &mut spare);
                    }
                }
            }
        } else {
            if squares.is_empty() {
                squares.push(a.to_owned());
            }
            while squares.len() < bits as usize {
                let last = squares.last().expect("non-empty");
                let next = last * last;
                squares.push(next);
            }
            for (j, sq) in squares.iter().enumerate().take(bits as usize) {
                if d >> j & 1 == 1 {
                    x = sq * &x;
                }
            }
        }
        done = k;
        visit(q, &x);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }

    /// A stable map near the identity (eigenvalues about `0.99`, as for the diffusion
    /// maps), dense (`w >= n`) or banded with half-bandwidth `w`.
    fn map(n: usize, w: usize, seed: &mut u64) -> Mat<f64> {
        let raw = Mat::from_fn(
            n,
            n,
            |i, j| {
                if i.abs_diff(j) <= w {
                    lcg(seed)
                } else {
                    0.0
                }
            },
        );
        let norm = (0..n)
            .map(|i| (0..n).map(|j| raw[(i, j)].abs()).sum::<f64>())
            .fold(0.0, f64::max);
        Mat::from_fn(n, n, |i, j| {
            0.005 * raw[(i, j)] / norm + if i == j { 0.985 } else { 0.0 }
        })
    }

    fn plain(a: &Mat<f64>, x: &Mat<f64>, k: usize) -> Mat<f64> {
        let mut y = x.clone();
        for _ in 0..k {
            y = a * &y;
        }
        y
    }

    fn rel(a: &Mat<f64>, b: &Mat<f64>) -> f64 {
        (a - b).norm_l2() / b.norm_l2()
    }

    #[test]
    fn small_systems_are_the_plain_recursion_bit_for_bit() {
        let mut seed = 1;
        let a = map(12, 12, &mut seed);
        let c = Mat::from_fn(12, 12, |i, j| if i == j { 1.0 } else { 0.1 });
        let lags = [50, 0, 3, 3, 1];
        let mut seen = vec![false; lags.len()];
        for_each_power(a.as_ref(), c.clone(), &lags, |q, x| {
            seen[q] = true;
            assert!(x == &plain(&a, &c, lags[q]), "lag {}", lags[q]);
        });
        assert!(seen.iter().all(|&s| s));
    }

    #[test]
    fn banded_and_powered_lags_agree_with_the_recursion() {
        let mut seed = 7;
        // n = 160 with lags up to 600: above the plain budget, so the dense map is powered
        // and the banded one (w = 2 <= n/16) stepped in O(n^2 w).
        let n = 160;
        let c = Mat::from_fn(n, n, |i, j| 1.0 / (1.0 + i.abs_diff(j) as f64));
        let lags = [600, 1, 37];
        for w in [n, 2] {
            let a = map(n, w, &mut seed);
            assert_eq!(Band::of(a.as_ref()).is_some(), w == 2);
            for_each_power(a.as_ref(), c.clone(), &lags, |q, x| {
                let want = plain(&a, &c, lags[q]);
                let err = rel(x, &want);
                // Both routes round differently from the recursion: agreement to a few
                // hundred ulps of the norm over 600 products.
                assert!(err < 1e-12, "w = {w}, lag {}: {err:e}", lags[q]);
            });
        }
    }
}
