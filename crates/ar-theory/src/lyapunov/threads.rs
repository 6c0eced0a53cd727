//! The dense products and solves of the Lyapunov paths on several threads, with the bits of
//! one thread.
//!
//! faer's matrix product (on x86-64, `private-gemm-x86`) computes every entry of `X Y` as
//! one fused multiply-add chain over the inner index in blocks of `min(k, 512)`, whatever
//! part of the output a call covers; only the tiling of the output changes with the size of
//! the part. So a product split by columns of the output into parts computed on separate
//! threads, each by faer's sequential product, gives the same bits as the product in one
//! call. The same holds for the lower triangle of a product (a triangle is split into a
//! lower block on the diagonal and a rectangle below it) and for triangular solves with
//! many right-hand sides when the columns are split the way faer itself halves them
//! (`k / 2`, recursively), because then every column meets the same kernels in the same
//! order. The tests of this module and `moments_is_bit_identical_for_any_thread_count`
//! hold that to the bit.
//!
//! faer's own parallel kernels are not used: its parallel matrix-vector product splits the
//! inner index (the partial sums are added in an order that depends on the thread count),
//! and its parallel eigendecompositions give other bits for every thread count (measured
//! with faer 0.24.4: docs/performance.md). The decompositions therefore stay on one thread.
//!
//! A part has at least [`MIN_PART`] columns and a product is split only above
//! [`MIN_FLOPS`] multiply-adds, so a split never reaches faer's small-product kernels
//! (used below `16^3` multiply-adds) and the thread start-up is a small fraction.

use faer::linalg::matmul::matmul;
use faer::linalg::matmul::triangular::{self, BlockStructure};
use faer::linalg::solvers::{PartialPivLu, Solve};
use faer::{Accum, Mat, MatMut, MatRef, Par};

/// The fewest output columns a thread is given.
pub const MIN_PART: usize = 64;

/// The fewest multiply-adds (`m n k`) worth splitting.
pub const MIN_FLOPS: usize = 1 << 24;

/// How many parts of at least [`MIN_PART`] columns `ncols` is split into for `threads`.
fn parts(threads: usize, ncols: usize, flops: usize) -> usize {
    if threads <= 1 || flops < MIN_FLOPS {
        1
    } else {
        threads.min(ncols / MIN_PART).max(1)
    }
}

/// Run `f` on each item, the first on this thread and the others on scoped threads.
fn on_threads<T: Send>(items: Vec<T>, f: impl Fn(T) + Sync) {
    let f = &f;
    std::thread::scope(|s| {
        let mut it = items.into_iter();
        let first = it.next();
        for item in it {
            s.spawn(move || f(item));
        }
        if let Some(item) = first {
            f(item);
        }
    });
}

/// Split `dst` at the column offsets `cuts` (ascending, inside `0..=ncols`).
fn split_cols<'a>(dst: MatMut<'a, f64>, cuts: &[usize]) -> Vec<(usize, MatMut<'a, f64>)> {
    let mut out = Vec::with_capacity(cuts.len() + 1);
    let mut rest = dst;
    let mut at = 0;
    for &c in cuts {
        let (l, r) = rest.split_at_col_mut(c - at);
        out.push((at, l));
        rest = r;
        at = c;
    }
    out.push((at, rest));
    out
}

/// `X Y` on up to `threads` threads (bit-identical to `x * y`).
///
/// # Panics
/// If the inner dimensions differ.
#[track_caller]
pub(crate) fn product(x: MatRef<'_, f64>, y: MatRef<'_, f64>, threads: usize) -> Mat<f64> {
    assert_eq!(x.ncols(), y.nrows(), "product shapes");
    let n = y.ncols();
    let p = parts(threads, n, x.nrows() * x.ncols() * n);
    if p == 1 {
        return x * y;
    }
    let mut out = Mat::<f64>::zeros(x.nrows(), n);
    let cuts: Vec<usize> = (1..p).map(|i| i * n / p).collect();
    let pieces = split_cols(out.as_mut(), &cuts);
    on_threads(pieces, |(j, d)| {
        let w = d.ncols();
        matmul(d, Accum::Replace, x, y.subcols(j, w), 1.0, Par::Seq);
    });
    out
}

/// The lower triangle of `dst = X Y` (square `dst`; its strict upper triangle is left
/// alone) on up to `threads` threads: column parts of equal triangle area, each a lower
/// triangle on the diagonal and the rectangle below it.
pub(crate) fn lower_product(
    dst: MatMut<'_, f64>,
    x: MatRef<'_, f64>,
    y: MatRef<'_, f64>,
    threads: usize,
) {
    let n = dst.nrows();
    let k = x.ncols();
    let p = parts(threads, n, n * n * k / 2);
    if p == 1 {
        return lower(dst, x, y);
    }
    // Columns j0..j1 hold the area (n - j0)^2 - (n - j1)^2 of the triangle: equal shares at
    // j_i = n (1 - sqrt(1 - i / p)), at least MIN_PART apart.
    let mut cuts = Vec::with_capacity(p - 1);
    let mut last = 0;
    for i in 1..p {
        let c = (n as f64 * (1.0 - (1.0 - i as f64 / p as f64).sqrt())).round() as usize;
        let c = c.max(last + MIN_PART);
        if c + MIN_PART > n {
            break;
        }
        cuts.push(c);
        last = c;
    }
    let pieces = split_cols(dst, &cuts);
    on_threads(pieces, |(j, d)| {
        let w = d.ncols();
        let (diag, below) = d.split_at_row_mut(j).1.split_at_row_mut(w);
        lower(diag, x.subrows(j, w), y.subcols(j, w));
        if below.nrows() > 0 {
            let rows = below.nrows();
            matmul(
                below,
                Accum::Replace,
                x.subrows(j + w, rows),
                y.subcols(j, w),
                1.0,
                Par::Seq,
            );
        }
    });
}

/// The lower triangle of `dst = X Y` on this thread.
fn lower(dst: MatMut<'_, f64>, x: MatRef<'_, f64>, y: MatRef<'_, f64>) {
    triangular::matmul(
        dst,
        BlockStructure::TriangularLower,
        Accum::Replace,
        x,
        BlockStructure::Rectangular,
        y,
        BlockStructure::Rectangular,
        1.0,
        Par::Seq,
    );
}

/// `A^{-1} R` from the LU factors of `A`, on up to `threads` threads (bit-identical to
/// `lu.solve(r)`): the columns of `R` halved recursively as faer halves them.
pub(crate) fn lu_solve(lu: &PartialPivLu<f64>, r: MatRef<'_, f64>, threads: usize) -> Mat<f64> {
    let n = r.ncols();
    let p = parts(threads, n, r.nrows() * r.nrows() * n);
    if p == 1 {
        return lu.solve(r);
    }
    // The largest power of two <= p, by halving: offsets of the parts.
    let mut ranges = vec![(0usize, n)];
    while ranges.len() * 2 <= p && ranges.iter().all(|&(_, w)| w / 2 >= MIN_PART) {
        ranges = ranges
            .into_iter()
            .flat_map(|(s, w)| [(s, w / 2), (s + w / 2, w - w / 2)])
            .collect();
    }
    let mut out = Mat::<f64>::zeros(r.nrows(), n);
    let cuts: Vec<usize> = ranges.iter().skip(1).map(|&(s, _)| s).collect();
    let pieces = split_cols(out.as_mut(), &cuts);
    on_threads(pieces, |(j, mut d)| {
        let w = d.ncols();
        d.copy_from(lu.solve(r.subcols(j, w)));
    });
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fixed stream in `[-1, 1)` (SplitMix64).
    fn filled(r: usize, c: usize, seed: u64) -> Mat<f64> {
        let mut x = seed;
        Mat::from_fn(r, c, |_, _| {
            x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = x;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^= z >> 31;
            (z >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        })
    }

    fn same_bits(x: &Mat<f64>, y: &Mat<f64>) -> bool {
        x.nrows() == y.nrows()
            && x.ncols() == y.ncols()
            && (0..x.ncols())
                .all(|j| (0..x.nrows()).all(|i| x[(i, j)].to_bits() == y[(i, j)].to_bits()))
    }

    /// Inner dimensions below and above faer's 512 block, ragged column counts, transposed
    /// operands: every thread count gives the bits of the one-call product.
    #[test]
    fn products_have_the_bits_of_one_thread() {
        for (m, k, n) in [(300, 300, 300), (257, 1100, 331), (600, 517, 129)] {
            let x = filled(m, k, 1);
            let y = filled(k, n, 2);
            let one = &x * &y;
            let yt = y.transpose().to_owned();
            let one_t = &x * yt.transpose();
            for t in [2, 3, 4, 7] {
                assert!(parts(t, n, m * k * n) > 1, "{m} {k} {n}: not split");
                assert!(
                    same_bits(&product(x.as_ref(), y.as_ref(), t), &one),
                    "{m} {k} {n} t = {t}"
                );
                assert!(same_bits(&product(x.as_ref(), yt.transpose(), t), &one_t));
            }
        }
    }

    #[test]
    fn lower_products_have_the_bits_of_one_thread() {
        for (n, k) in [(300, 300), (517, 1030), (700, 64)] {
            let x = filled(n, k, 3);
            let y = filled(k, n, 4);
            let mut one = filled(n, n, 5);
            lower(one.as_mut(), x.as_ref(), y.as_ref());
            for t in [2, 3, 4] {
                let mut d = filled(n, n, 5);
                lower_product(d.as_mut(), x.as_ref(), y.as_ref(), t);
                assert!(same_bits(&d, &one), "n = {n} k = {k} t = {t}");
            }
            // The strict upper triangle is untouched and the lower one is the product's.
            let (full, before) = (&x * &y, filled(n, n, 5));
            for j in 0..n {
                for i in 0..n {
                    let want = if i >= j { full[(i, j)] } else { before[(i, j)] };
                    assert!((one[(i, j)] - want).abs() <= 1e-12 * k as f64, "({i}, {j})");
                }
            }
        }
    }

    #[test]
    fn lu_solves_have_the_bits_of_one_thread() {
        for n in [300, 421, 640] {
            let a = &filled(n, n, 6) + Mat::<f64>::identity(n, n) * faer::Scale(4.0);
            let lu = a.partial_piv_lu();
            let r = filled(n, n, 7);
            let one = lu_solve(&lu, r.as_ref(), 1);
            assert!(same_bits(
                &one,
                &faer::linalg::solvers::Solve::solve(&lu, r.as_ref())
            ));
            let rt = r.transpose().to_owned();
            let one_t = lu_solve(&lu, rt.transpose(), 1);
            for t in [2, 3, 4, 8] {
                assert!(
                    same_bits(&lu_solve(&lu, r.as_ref(), t), &one),
                    "n = {n} t = {t}"
                );
                assert!(same_bits(&lu_solve(&lu, rt.transpose(), t), &one_t));
            }
            let res = (&a * &one - &r).norm_l2() / r.norm_l2();
            assert!(res < 1e-12, "{res}");
        }
    }
}
