//! Lyapunov solvers on faer: discrete `C = A C A^T + S` and continuous
//! `A C + C A^T + B = 0`.
//!
//! | path | method | cost | when |
//! |---|---|---|---|
//! | [`discrete_symmetric`], [`continuous_symmetric`] | `A = Q L Q^T`, `C = Q [ (Q^T S Q)_ij / (1 - l_i l_j) ] Q^T` (continuous: `-(Q^T B Q)_ij / (l_i + l_j)`) | `O(n^3)` | `A` symmetric |
//! | [`discrete_general`], [`continuous_general`] | real eigendecomposition `A = V D V^{-1}` (`D` block diagonal with `1x1` and `2x2` blocks), block-wise solve of the transformed equation, iterative refinement, fallback to [`discrete_doubling`] (continuous: Cayley transform + doubling) | `O(n^3)` | any stable `A` |
//! | [`discrete_kronecker`], [`continuous_kronecker`] | dense `n^2 x n^2` LU of `I - A (x) A` (`I (x) A + A (x) I`) | `O(n^6)` | test oracle, small `n` |
//!
//! [`discrete`] and [`continuous`] pick the symmetric path when `A` is symmetric to
//! round-off and the general path otherwise.
//!
//! Why the eigen route for the general path: faer 0.24 has no public real Schur form, so
//! Bartels–Stewart is not available without writing a QR algorithm; the real
//! eigendecomposition (`faer::linalg::evd::evd_real`, built on faer's real Schur form) gives
//! `O(n^3)` at about the cost of the symmetric path times three. Its weakness is an
//! ill-conditioned eigenvector matrix (nearly defective `A`); that is caught by the residual,
//! reduced by iterative refinement and, failing that, handed to the doubling iteration
//! `C_{k+1} = C_k + A_k C_k A_k^T`, `A_{k+1} = A_k^2`, which only multiplies matrices, is
//! backward stable for stable `A` and needs `log2(log(eps) / log(rho(A)))` iterations.
//!
//! Every solve returns its relative residual `||C - A C A^T - S||_F / ||S||_F` (continuous:
//! `||A C + C A^T + B||_F / ||B||_F`; absolute when the right-hand side is zero), and is an
//! `Err` when that exceeds [`RESIDUAL_TOLERANCE`].

mod doubling;
mod general;
mod kronecker;
mod symmetric;

pub use doubling::{continuous_cayley_doubling, discrete_doubling};
pub use general::{continuous_general, discrete_general};
pub use kronecker::{continuous_kronecker, discrete_kronecker};
pub use symmetric::{continuous_symmetric, discrete_symmetric};

use crate::TheoryError;
use faer::{Mat, MatRef};

/// Relative residual above which a solve is an error.
pub const RESIDUAL_TOLERANCE: f64 = 1e-9;

/// Residual below which the general path stops refining.
pub(crate) const REFINE_TARGET: f64 = 1e-13;

/// The solution of a Lyapunov equation.
#[derive(Debug, Clone)]
pub struct Lyapunov {
    /// The solution `C` (`n x n`).
    pub c: Mat<f64>,
    /// Relative residual of `c` (see the module page).
    pub residual: f64,
    /// Name of the path that produced `c`: `"symmetric-eigen"`, `"real-eigen"`,
    /// `"doubling"`, `"cayley-doubling"` or `"kronecker"`.
    pub solver: &'static str,
}

/// Solve the discrete Lyapunov (Stein) equation `C = A C A^T + S`, choosing the symmetric
/// path when `||A - A^T||_F <= 1e-13 ||A||_F` and the general path otherwise.
///
/// # Errors
/// [`TheoryError::Unstable`] for spectral radius `>= 1`, [`TheoryError::NonFinite`],
/// [`TheoryError::NoConvergence`], [`TheoryError::Residual`] above [`RESIDUAL_TOLERANCE`].
///
/// # Panics
/// If `A` and `S` are not square of the same size.
#[track_caller]
pub fn discrete(a: MatRef<'_, f64>, s: MatRef<'_, f64>) -> Result<Lyapunov, TheoryError> {
    if is_symmetric(a, 1e-13) {
        discrete_symmetric(a, s)
    } else {
        discrete_general(a, s)
    }
}

/// Solve the continuous Lyapunov equation `A C + C A^T + B = 0`, choosing the symmetric path
/// when `||A - A^T||_F <= 1e-13 ||A||_F` and the general path otherwise.
///
/// # Errors
/// [`TheoryError::UnstableContinuous`] when some `Re l_i >= 0`, [`TheoryError::NonFinite`],
/// [`TheoryError::NoConvergence`], [`TheoryError::Residual`] above [`RESIDUAL_TOLERANCE`].
///
/// # Panics
/// If `A` and `B` are not square of the same size.
#[track_caller]
pub fn continuous(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> Result<Lyapunov, TheoryError> {
    if is_symmetric(a, 1e-13) {
        continuous_symmetric(a, b)
    } else {
        continuous_general(a, b)
    }
}

/// `||C - A C A^T - S||_F / ||S||_F` (absolute if `S = 0`).
///
/// # Panics
/// On mismatched shapes.
#[track_caller]
pub fn discrete_residual(a: MatRef<'_, f64>, s: MatRef<'_, f64>, c: MatRef<'_, f64>) -> f64 {
    let r = c - a * c * a.transpose() - s;
    relative(r.norm_l2(), s.norm_l2())
}

/// `||A C + C A^T + B||_F / ||B||_F` (absolute if `B = 0`).
///
/// # Panics
/// On mismatched shapes.
#[track_caller]
pub fn continuous_residual(a: MatRef<'_, f64>, b: MatRef<'_, f64>, c: MatRef<'_, f64>) -> f64 {
    let r = a * c + c * a.transpose() + b;
    relative(r.norm_l2(), b.norm_l2())
}

fn relative(r: f64, scale: f64) -> f64 {
    if scale > 0.0 {
        r / scale
    } else {
        r
    }
}

/// Whether `||A - A^T||_F <= tol ||A||_F`.
pub fn is_symmetric(a: MatRef<'_, f64>, tol: f64) -> bool {
    if a.nrows() != a.ncols() {
        return false;
    }
    let n = a.nrows();
    let mut d = 0.0;
    for j in 0..n {
        for i in j + 1..n {
            let e = a[(i, j)] - a[(j, i)];
            d += 2.0 * e * e;
        }
    }
    d.sqrt() <= tol * a.norm_l2()
}

#[track_caller]
pub(crate) fn check_shapes(a: MatRef<'_, f64>, s: MatRef<'_, f64>) {
    assert!(
        a.nrows() == a.ncols() && s.nrows() == a.nrows() && s.ncols() == a.ncols(),
        "Lyapunov solve: A is {}x{} and the right-hand side {}x{}; both must be square of one size",
        a.nrows(),
        a.ncols(),
        s.nrows(),
        s.ncols()
    );
}

pub(crate) fn check_finite(m: MatRef<'_, f64>, what: &'static str) -> Result<(), TheoryError> {
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            if !m[(i, j)].is_finite() {
                return Err(TheoryError::NonFinite { what });
            }
        }
    }
    Ok(())
}

/// `(C + C^T)/2` when the right-hand side is symmetric (the exact solution is then
/// symmetric too), else `C` unchanged.
pub(crate) fn symmetrize_if(c: Mat<f64>, rhs: MatRef<'_, f64>) -> Mat<f64> {
    if is_symmetric(rhs, 1e-15) {
        let n = c.nrows();
        Mat::from_fn(n, n, |i, j| 0.5 * (c[(i, j)] + c[(j, i)]))
    } else {
        c
    }
}

/// Accept a solution whose residual is within the tolerance.
pub(crate) fn accept(sol: Lyapunov) -> Result<Lyapunov, TheoryError> {
    if sol.residual.is_finite() && sol.residual <= RESIDUAL_TOLERANCE {
        Ok(sol)
    } else {
        Err(TheoryError::Residual { solver: sol.solver, residual: sol.residual, tolerance: RESIDUAL_TOLERANCE })
    }
}
