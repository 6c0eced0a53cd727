//! Products with a banded square matrix in `O(n^2 w)`, on contiguous columns.

use super::bandwidth;
use faer::{Mat, MatRef};

/// A square matrix `X` of half-bandwidth `w`, stored by diagonals: `diag[(d + w) n + i]`
/// is `X[i, i + d]` (zero where `i + d` is outside `0..n`).
pub(crate) struct Band {
    n: usize,
    w: usize,
    diag: Vec<f64>,
}

impl Band {
    /// The band of `X` when `X` is square and `16 w <= n` (below that the dense product
    /// is as fast); any strides.
    pub(crate) fn of(x: MatRef<'_, f64>) -> Option<Self> {
        let n = x.nrows();
        if n != x.ncols() {
            return None;
        }
        let w = bandwidth(x);
        if 16 * w > n {
            return None;
        }
        let mut diag = vec![0.0; (2 * w + 1) * n];
        for i in 0..n {
            for k in i.saturating_sub(w)..(i + w + 1).min(n) {
                diag[(k + w - i) * n + i] = x[(i, k)];
            }
        }
        Some(Self { n, w, diag })
    }

    /// The half-bandwidth `w`.
    pub(crate) fn half_width(&self) -> usize {
        self.w
    }

    /// The band of `sigma I - X`.
    pub(crate) fn shifted(&self, sigma: f64) -> Self {
        let mut diag: Vec<f64> = self.diag.iter().map(|&x| -x).collect();
        let (n, w) = (self.n, self.w);
        for (d, &x) in diag[w * n..(w + 1) * n].iter_mut().zip(&self.diag[w * n..]) {
            *d = sigma - x;
        }
        Self { n, w, diag }
    }

    /// `X Y`: `(X Y)[i, j] = sum_d X[i, i + d] Y[i + d, j]`, `d` ascending (the order of
    /// the dense product), one contiguous pass per diagonal.
    pub(crate) fn left(&self, y: MatRef<'_, f64>) -> Mat<f64> {
        let mut out = Mat::<f64>::zeros(self.n, y.ncols());
        self.left_into(y, &mut out);
        out
    }

    /// [`left`](Self::left) into `out` (`n x y.ncols()`, overwritten), the same sums: for
    /// repeated products without a fresh allocation each.
    ///
    /// # Panics
    /// If `out` has the wrong shape.
    #[track_caller]
    pub(crate) fn left_into(&self, y: MatRef<'_, f64>, out: &mut Mat<f64>) {
        if y.row_stride() != 1 {
            return self.left_into(y.to_owned().as_ref(), out);
        }
        let (n, w) = (self.n, self.w);
        assert!(
            out.nrows() == n && out.ncols() == y.ncols() && y.nrows() == n,
            "banded product shapes"
        );
        for j in 0..y.ncols() {
            let yj = y.col(j).try_as_col_major().expect("unit row stride");
            let yj = yj.as_slice();
            let o = out.col_as_slice_mut(j);
            o.fill(0.0);
            for e in 0..2 * w + 1 {
                // d = e - w; rows i with 0 <= i + d < n
                let (lo, hi) = (w.saturating_sub(e), (n + w).saturating_sub(e).min(n));
                let dg = &self.diag[e * n + lo..e * n + hi];
                let ys = &yj[lo + e - w..hi + e - w];
                for ((oi, &x), &yv) in o[lo..hi].iter_mut().zip(dg).zip(ys) {
                    *oi += x * yv;
                }
            }
        }
    }

    /// `Y X^T`: column `j` is `sum_k X[j, k] Y[:, k]`, `k` ascending, whole contiguous
    /// columns.
    pub(crate) fn right_t(&self, y: MatRef<'_, f64>) -> Mat<f64> {
        if y.row_stride() != 1 {
            return self.right_t(y.to_owned().as_ref());
        }
        let (n, w) = (self.n, self.w);
        let mut out = Mat::<f64>::zeros(y.nrows(), n);
        for j in 0..n {
            let o = out.col_as_slice_mut(j);
            for k in j.saturating_sub(w)..(j + w + 1).min(n) {
                let xjk = self.diag[(k + w - j) * n + j];
                if xjk == 0.0 {
                    continue;
                }
                let yk = y.col(k).try_as_col_major().expect("unit row stride");
                for (oi, &yv) in o.iter_mut().zip(yk.as_slice()) {
                    *oi += xjk * yv;
                }
            }
        }
        out
    }
}
