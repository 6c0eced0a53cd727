//! General path: real eigendecomposition `A = V D V^{-1}`, `D` block diagonal.
//!
//! With `S~ = V^{-1} S V^{-T}` the equation becomes `Y = D Y D^T + S~` (continuous:
//! `D Y + Y D^T + B~ = 0`), which splits into independent `p x q` blocks (`p, q` in
//! `{1, 2}`): `(I - D_J (x) D_I) vec Y_IJ = vec S~_IJ`. Then `C = V Y V^T`. The residual is
//! reduced by iterative refinement with the same factorisation; if it stays above
//! [`super::RESIDUAL_TOLERANCE`] the doubling iteration takes over.

use super::doubling::{cayley_doubling_from, doubling_from};
use super::threads::{lu_solve, product};
use super::Path;
use super::{
    accept, check_finite, check_shapes, continuous_r, discrete_r, refine, solution, Lyapunov,
};
use crate::TheoryError;
use faer::diag::Diag;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::evd::{evd_real, evd_scratch, ComputeEigenvectors};
use faer::linalg::solvers::PartialPivLu;
use faer::{Mat, MatRef, Par};

/// Real eigendecomposition: `V` (LAPACK packing: a complex pair `a +- i b` with eigenvector
/// `u + i w` occupies columns `j, j+1` as `u, w`) and the blocks of `D`.
pub(crate) struct RealEigen {
    v: Mat<f64>,
    lu: PartialPivLu<f64>,
    /// `(start, size, [[d00, d01], [d10, d11]])` of each diagonal block of `D`.
    blocks: Vec<(usize, usize, [[f64; 2]; 2])>,
    /// Eigenvalues `(re, im)`.
    pub(crate) values: Vec<(f64, f64)>,
}

impl RealEigen {
    pub(crate) fn new(a: MatRef<'_, f64>) -> Result<Self, TheoryError> {
        let n = a.nrows();
        let mut v = Mat::zeros(n, n);
        let mut re = Diag::<f64>::zeros(n);
        let mut im = Diag::<f64>::zeros(n);
        let par = Par::Seq;
        let req = evd_scratch::<f64>(
            n,
            ComputeEigenvectors::No,
            ComputeEigenvectors::Yes,
            par,
            Default::default(),
        );
        let mut buf = MemBuffer::new(req);
        evd_real(
            a,
            re.as_mut(),
            im.as_mut(),
            None,
            Some(v.as_mut()),
            par,
            MemStack::new(&mut buf),
            Default::default(),
        )
        .map_err(|_| TheoryError::NoConvergence {
            what: "A (general)",
        })?;
        let (re, im) = (re.column_vector(), im.column_vector());
        let mut blocks = Vec::new();
        let mut values = Vec::with_capacity(n);
        let mut j = 0;
        while j < n {
            if im[j] == 0.0 || j + 1 == n {
                blocks.push((j, 1, [[re[j], 0.0], [0.0, 0.0]]));
                values.push((re[j], 0.0));
                j += 1;
            } else {
                let (x, y) = (re[j], im[j]);
                // A u = x u - y w, A w = y u + x w.
                blocks.push((j, 2, [[x, y], [-y, x]]));
                values.push((x, y));
                values.push((x, -y));
                j += 2;
            }
        }
        let lu = v.partial_piv_lu();
        Ok(Self {
            v,
            lu,
            blocks,
            values,
        })
    }

    /// `V f(V^{-1} R V^{-T}) V^T`, with `f` the block solve; the solves with `V` and the
    /// products on up to `threads` threads (the bits of one: [`super::threads`]).
    fn apply(&self, r: MatRef<'_, f64>, continuous: bool, threads: usize) -> Mat<f64> {
        let w = lu_solve(&self.lu, r, threads);
        let wt = w.transpose().to_owned();
        let mut y = lu_solve(&self.lu, wt.as_ref(), threads)
            .transpose()
            .to_owned();
        for &(i0, p, di) in &self.blocks {
            for &(j0, q, dj) in &self.blocks {
                solve_block(&mut y, i0, p, &di, j0, q, &dj, continuous);
            }
        }
        let vy = product(self.v.as_ref(), y.as_ref(), threads);
        product(vy.as_ref(), self.v.transpose(), threads)
    }
}

/// Solve one block in place: discrete `Y - D_I Y D_J^T = R`, continuous
/// `D_I Y + Y D_J^T = -R`, via the `pq x pq` Kronecker system (column-major `vec`).
#[allow(clippy::too_many_arguments, clippy::needless_range_loop)]
fn solve_block(
    y: &mut Mat<f64>,
    i0: usize,
    p: usize,
    di: &[[f64; 2]; 2],
    j0: usize,
    q: usize,
    dj: &[[f64; 2]; 2],
    continuous: bool,
) {
    if p == 1 && q == 1 {
        let (a, b) = (di[0][0], dj[0][0]);
        let r = y[(i0, j0)];
        y[(i0, j0)] = if continuous {
            -r / (a + b)
        } else {
            r / (1.0 - a * b)
        };
        return;
    }
    let m = p * q;
    let mut k = [[0.0f64; 4]; 4];
    let mut rhs = [0.0f64; 4];
    // vec index of (r, c) is r + p c.
    for c in 0..q {
        for r in 0..p {
            let row = r + p * c;
            rhs[row] = if continuous {
                -y[(i0 + r, j0 + c)]
            } else {
                y[(i0 + r, j0 + c)]
            };
            for c2 in 0..q {
                for r2 in 0..p {
                    let col = r2 + p * c2;
                    // (D_J (x) D_I)[(r, c), (r2, c2)] = dj[c][c2] di[r][r2]
                    let kron = dj[c][c2] * di[r][r2];
                    k[row][col] = if continuous {
                        // (I_q (x) D_I + D_J (x) I_p)
                        (if c == c2 { di[r][r2] } else { 0.0 })
                            + (if r == r2 { dj[c][c2] } else { 0.0 })
                    } else {
                        (if row == col { 1.0 } else { 0.0 }) - kron
                    };
                }
            }
        }
    }
    let x = small_solve(&mut k, &mut rhs, m);
    for c in 0..q {
        for r in 0..p {
            y[(i0 + r, j0 + c)] = x[r + p * c];
        }
    }
}

/// Gaussian elimination with partial pivoting for `m <= 4`.
#[allow(clippy::needless_range_loop)]
fn small_solve(k: &mut [[f64; 4]; 4], b: &mut [f64; 4], m: usize) -> [f64; 4] {
    for col in 0..m {
        let piv = (col..m)
            .max_by(|&x, &y| k[x][col].abs().total_cmp(&k[y][col].abs()))
            .unwrap_or(col);
        k.swap(col, piv);
        b.swap(col, piv);
        for row in col + 1..m {
            let f = k[row][col] / k[col][col];
            for c in col..m {
                k[row][c] -= f * k[col][c];
            }
            b[row] -= f * b[col];
        }
    }
    let mut x = [0.0; 4];
    for row in (0..m).rev() {
        let mut s = b[row];
        for c in row + 1..m {
            s -= k[row][c] * x[c];
        }
        x[row] = s / k[row][row];
    }
    x
}

/// Discrete Lyapunov equation `C = A C A^T + S` for any stable `A` (no symmetry assumed),
/// by the real eigendecomposition route (module page of [`super`]) with iterative
/// refinement, falling back to the doubling iteration when the residual stays above the
/// tolerance (nearly defective `A`).
///
/// # Errors
/// [`TheoryError::Unstable`] if the spectral radius is `>= 1`; [`TheoryError::NonFinite`];
/// [`TheoryError::Residual`] if neither route reaches [`super::RESIDUAL_TOLERANCE`].
///
/// # Panics
/// If `A` and `S` are not square of the same size.
#[track_caller]
pub fn discrete_general(a: MatRef<'_, f64>, s: MatRef<'_, f64>) -> Result<Lyapunov, TheoryError> {
    discrete_general_with(a, s, 1)
}

/// [`discrete_general`] with the solves and products of the eigen route on up to `threads`
/// threads (`0` and `1`: one; the eigendecomposition and the doubling fallback run on one);
/// the result is bit-identical for any `threads` ([`super::threads`]).
///
/// # Errors
/// As [`discrete_general`].
///
/// # Panics
/// As [`discrete_general`].
#[track_caller]
pub fn discrete_general_with(
    a: MatRef<'_, f64>,
    s: MatRef<'_, f64>,
    threads: usize,
) -> Result<Lyapunov, TheoryError> {
    check_shapes(a, s);
    check_finite(a, "A")?;
    check_finite(s, "S")?;
    let eig = match RealEigen::new(a) {
        Ok(e) => e,
        Err(_) => return doubling_from(a, s, None),
    };
    let radius = eig
        .values
        .iter()
        .fold(0.0f64, |r, &(x, y)| r.max(x.hypot(y)));
    if radius >= 1.0 {
        return Err(TheoryError::Unstable { radius });
    }
    let (c, r, residual) = refine(
        s,
        |r| eig.apply(r, false, threads),
        |c| discrete_r(a, s, c, threads),
    );
    let sol = solution(a, s, c, r.as_ref(), residual, Path::RealEigen, false);
    if accept(sol.clone()).is_ok() {
        return Ok(sol);
    }
    match doubling_from(a, s, Some(radius)) {
        Ok(d) => Ok(d),
        Err(e) => {
            if let TheoryError::Residual { residual, .. } = e {
                if residual > sol.residual {
                    return accept(sol);
                }
            }
            Err(e)
        }
    }
}

/// Continuous Lyapunov equation `A C + C A^T + B = 0` for any stable `A`, by the real
/// eigendecomposition route with iterative refinement, falling back to the Cayley transform
/// `A_d = (pI + A)(pI - A)^{-1}`, `S_d = 2p (pI - A)^{-1} B (pI - A)^{-T}` and doubling.
///
/// # Errors
/// [`TheoryError::UnstableContinuous`] if some `Re l_i >= 0`; [`TheoryError::NonFinite`];
/// [`TheoryError::Residual`] if neither route reaches [`super::RESIDUAL_TOLERANCE`].
///
/// # Panics
/// If `A` and `B` are not square of the same size.
#[track_caller]
pub fn continuous_general(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> Result<Lyapunov, TheoryError> {
    continuous_general_with(a, b, 1)
}

/// [`continuous_general`] with the solves and products of the eigen route on up to
/// `threads` threads (`0` and `1`: one); bit-identical for any `threads`.
///
/// # Errors
/// As [`continuous_general`].
///
/// # Panics
/// As [`continuous_general`].
#[track_caller]
pub fn continuous_general_with(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    threads: usize,
) -> Result<Lyapunov, TheoryError> {
    check_shapes(a, b);
    check_finite(a, "A")?;
    check_finite(b, "B")?;
    let eig = match RealEigen::new(a) {
        Ok(e) => e,
        Err(_) => return cayley_doubling_from(a, b, None),
    };
    let abscissa = eig
        .values
        .iter()
        .fold(f64::NEG_INFINITY, |r, &(x, _)| r.max(x));
    if abscissa >= 0.0 {
        return Err(TheoryError::UnstableContinuous { abscissa });
    }
    // The correction solves `A d + d A^T + R = 0` for the residual `R = A C + C A^T + B`.
    let (c, r, residual) = refine(
        b,
        |r| eig.apply(r, true, threads),
        |c| continuous_r(a, b, c, threads),
    );
    let sol = solution(a, b, c, r.as_ref(), residual, Path::RealEigen, true);
    if accept(sol.clone()).is_ok() {
        return Ok(sol);
    }
    let mags: Vec<f64> = eig.values.iter().map(|&(x, y)| x.hypot(y)).collect();
    let p = (mags.iter().cloned().fold(0.0, f64::max)
        * mags.iter().cloned().fold(f64::INFINITY, f64::min))
    .sqrt();
    match cayley_doubling_from(a, b, Some(p)) {
        Ok(d) => Ok(d),
        Err(e) => {
            if let TheoryError::Residual { residual, .. } = e {
                if residual > sol.residual {
                    return accept(sol);
                }
            }
            Err(e)
        }
    }
}
