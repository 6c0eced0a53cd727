//! Lyapunov solvers on faer: discrete `C = A C A^T + S` and continuous
//! `A C + C A^T + B = 0`.
//!
//! | path | method | cost | when |
//! |---|---|---|---|
//! | [`discrete_symmetric`], [`continuous_symmetric`] | `A = Q L Q^T` (tridiagonal `A`: faer's tridiagonal divide and conquer directly), `C = Q [ (Q^T S Q)_ij / (1 - l_i l_j) ] Q^T` (continuous: `-(Q^T B Q)_ij / (l_i + l_j)`) | `O(n^3)` | `A` symmetric |
//! | [`discrete_general`], [`continuous_general`] | real eigendecomposition `A = V D V^{-1}` (`D` block diagonal with `1x1` and `2x2` blocks), block-wise solve of the transformed equation, iterative refinement, fallback to [`discrete_doubling`] (continuous: Cayley transform + doubling) | `O(n^3)` | any stable `A` |
//! | [`discrete_kronecker`], [`continuous_kronecker`] | dense `n^2 x n^2` LU of `I - A (x) A` (`I (x) A + A (x) I`) | `O(n^6)` | test oracle, small `n` |
//! | [`discrete_conserving`] | the equation on the complement of a conserved direction `w` (`w^T A = w^T`, `S w = 0`), `C = Q Ct Q^T` with a Householder basis `Q` of `w^perp`, then one of the paths above | `O(n^3)` | closed systems (no reservoir, no reactions): `C w = 0`, the law conditional on the total |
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
//! `||A C + C A^T + B||_F / ||B||_F`; absolute when the right-hand side is zero) and its
//! normwise backward error, and is an `Err` when the residual exceeds
//! [`RESIDUAL_TOLERANCE`] and the backward error exceeds [`BACKWARD_TOLERANCE`]. The
//! symmetric and eigen paths refine iteratively (at most two corrections with the same
//! factorisation) while the residual is above `1e-11`; banded `A` and `S` (the diffusion
//! maps) are multiplied in `O(n^2 w)`. For `A` near `I` (or `-I`) the discrete residual is
//! formed through `B = I - A` (see [`discrete_residual`]), which resolves it about ten times
//! below the rounding noise of `C - A C A^T` for the diffusion maps.

mod band;
mod conserving;
mod doubling;
mod general;
mod kronecker;
mod symmetric;
pub mod threads;

pub use conserving::{discrete_conserving, discrete_conserving_with};
pub use doubling::{continuous_cayley_doubling, discrete_doubling};
pub use general::{
    continuous_general, continuous_general_with, discrete_general, discrete_general_with,
};
pub use kronecker::{continuous_kronecker, discrete_kronecker};
pub use symmetric::{
    continuous_symmetric, continuous_symmetric_with, discrete_symmetric, discrete_symmetric_with,
};

use crate::TheoryError;
pub(crate) use band::Band;
use faer::{Mat, MatRef};
use threads::product;

/// Relative residual above which a solve is an error.
pub const RESIDUAL_TOLERANCE: f64 = 1e-9;

/// Backward error below which a solution is accepted whatever its relative residual.
pub const BACKWARD_TOLERANCE: f64 = 1e-13;

/// Relative residual below which the eigen paths stop refining.
pub(crate) const REFINE_TARGET: f64 = 1e-11;

/// The solution of a Lyapunov equation.
#[derive(Debug, Clone)]
pub struct Lyapunov {
    /// The solution `C` (`n x n`).
    pub c: Mat<f64>,
    /// Relative residual of `c` (see the module page).
    pub residual: f64,
    /// Normwise backward error: `||R||_F / (||S||_F + (1 + ||A||_F^2) ||C||_F)` (discrete),
    /// `||R||_F / (||B||_F + 2 ||A||_F ||C||_F)` (continuous), `R` the residual matrix. For a
    /// nearly unstable `A` (`||C|| >> ||S||`) the relative residual cannot drop below about
    /// `eps ||C|| / ||S||` in floating point; a solution is also accepted when this is below
    /// [`BACKWARD_TOLERANCE`].
    pub backward_error: f64,
    /// The path that produced `c` (its [`Display`](std::fmt::Display) is the name:
    /// `symmetric-eigen`, `real-eigen`, `doubling`, `cayley-doubling` or `kronecker`).
    pub solver: Path,
}

/// A solver path of this module.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Path {
    /// [`discrete_symmetric`], [`continuous_symmetric`].
    SymmetricEigen,
    /// [`discrete_general`], [`continuous_general`].
    RealEigen,
    /// [`discrete_doubling`].
    Doubling,
    /// [`continuous_cayley_doubling`].
    CayleyDoubling,
    /// [`discrete_kronecker`], [`continuous_kronecker`].
    Kronecker,
    /// [`discrete_conserving`] on a single state (only the conserved total: `C = 0`).
    Conserving,
    /// [`discrete_conserving`] with [`Path::SymmetricEigen`] on the complement.
    SymmetricEigenConserving,
    /// [`discrete_conserving`] with [`Path::RealEigen`] on the complement.
    RealEigenConserving,
    /// [`discrete_conserving`] with [`Path::Doubling`] on the complement.
    DoublingConserving,
}

impl Path {
    /// The name: `symmetric-eigen`, `real-eigen`, `doubling`, `cayley-doubling`, `kronecker`,
    /// and the conserving paths `conserving`, `symmetric-eigen-conserving`, ... .
    pub fn name(self) -> &'static str {
        match self {
            Path::SymmetricEigen => "symmetric-eigen",
            Path::RealEigen => "real-eigen",
            Path::Doubling => "doubling",
            Path::CayleyDoubling => "cayley-doubling",
            Path::Kronecker => "kronecker",
            Path::Conserving => "conserving",
            Path::SymmetricEigenConserving => "symmetric-eigen-conserving",
            Path::RealEigenConserving => "real-eigen-conserving",
            Path::DoublingConserving => "doubling-conserving",
        }
    }
}

impl std::fmt::Display for Path {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// `path == "symmetric-eigen"` compares the name.
impl PartialEq<&str> for Path {
    fn eq(&self, other: &&str) -> bool {
        self.name() == *other
    }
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
    discrete_with(a, s, 1)
}

/// [`discrete`] with the dense products and solves on up to `threads` threads (`0` and `1`:
/// one); the result is bit-identical for any `threads` ([`threads`](mod@threads)).
///
/// # Errors
/// As [`discrete`].
///
/// # Panics
/// As [`discrete`].
#[track_caller]
pub fn discrete_with(
    a: MatRef<'_, f64>,
    s: MatRef<'_, f64>,
    threads: usize,
) -> Result<Lyapunov, TheoryError> {
    if is_symmetric(a, 1e-13) {
        discrete_symmetric_with(a, s, threads)
    } else {
        discrete_general_with(a, s, threads)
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
    continuous_with(a, b, 1)
}

/// [`continuous`] with the dense products and solves on up to `threads` threads (`0` and
/// `1`: one); bit-identical for any `threads`.
///
/// # Errors
/// As [`continuous`].
///
/// # Panics
/// As [`continuous`].
#[track_caller]
pub fn continuous_with(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    threads: usize,
) -> Result<Lyapunov, TheoryError> {
    if is_symmetric(a, 1e-13) {
        continuous_symmetric_with(a, b, threads)
    } else {
        continuous_general_with(a, b, threads)
    }
}

/// `||C - A C A^T - S||_F / ||S||_F` (absolute if `S = 0`), with `C - A C A^T` formed as
/// `sigma (B C + C B^T) - B C B^T`, `B = sigma I - A`, when `A` is nearer `sigma I`
/// (`sigma = +-1`) than `0` in the Frobenius norm.
///
/// # Panics
/// On mismatched shapes.
#[track_caller]
pub fn discrete_residual(a: MatRef<'_, f64>, s: MatRef<'_, f64>, c: MatRef<'_, f64>) -> f64 {
    discrete_r(a, s, c, 1).1
}

/// `||A C + C A^T + B||_F / ||B||_F` (absolute if `B = 0`).
///
/// # Panics
/// On mismatched shapes.
#[track_caller]
pub fn continuous_residual(a: MatRef<'_, f64>, b: MatRef<'_, f64>, c: MatRef<'_, f64>) -> f64 {
    continuous_r(a, b, c, 1).1
}

/// `R = S - (C - A C A^T)` and its relative norm.
///
/// For `A` near `sigma I` (`sigma = +-1`, see [`shift`]) the difference `C - A C A^T` is
/// formed as `sigma (B C + C B^T) - B C B^T` with `B = sigma I - A`: algebraically the same,
/// but its rounding error is `eps ||B|| ||C||` instead of `eps ||A|| ||C||`, so the
/// residual of a nearly unstable map (the explicit diffusion map: `||B|| = 4 lambda`,
/// `||C|| >> ||S||`) is resolved below the noise of the direct form and iterative refinement
/// can act on it. Dense products run on up to `threads` threads (bit-identical).
pub(crate) fn discrete_r(
    a: MatRef<'_, f64>,
    s: MatRef<'_, f64>,
    c: MatRef<'_, f64>,
    threads: usize,
) -> (Mat<f64>, f64) {
    let sigma = shift(a);
    let r = if sigma == 0.0 {
        // (S - C) + A C A^T, in place in A C A^T (addition commutes bit for bit).
        let mut r = a_x_at(a, c, threads);
        for j in 0..r.ncols() {
            for (i, rij) in r.col_as_slice_mut(j).iter_mut().enumerate() {
                *rij += s[(i, j)] - c[(i, j)];
            }
        }
        r
    } else {
        // B = sigma I - A, exact when sigma a_ii is in [1/2, 2] (Sterbenz), as for every
        // diffusion map.
        let (bc, cbt, mut r) = if let Some(band) = Band::of(a) {
            let b = band.shifted(sigma);
            let bc = b.left(c);
            let cbt = b.right_t(c);
            let bcbt = b.right_t(bc.as_ref());
            (bc, cbt, bcbt)
        } else {
            let n = a.nrows();
            let b = Mat::from_fn(n, n, |i, j| {
                if i == j {
                    sigma - a[(i, j)]
                } else {
                    -a[(i, j)]
                }
            });
            let bc = product(b.as_ref(), c, threads);
            // C B^T = (B C)^T when C is symmetric (the symmetric problems): one product fewer.
            let cbt = if exactly_symmetric(c) {
                bc.transpose().to_owned()
            } else {
                product(c, b.transpose(), threads)
            };
            let bcbt = product(bc.as_ref(), b.transpose(), threads);
            (bc, cbt, bcbt)
        };
        let n = a.nrows();
        for j in 0..n {
            for (i, rij) in r.col_as_slice_mut(j).iter_mut().enumerate() {
                let d = sigma * (bc[(i, j)] + cbt[(i, j)]) - *rij;
                *rij = s[(i, j)] - d;
            }
        }
        r
    };
    let n = r.norm_l2();
    (r, relative(n, s.norm_l2()))
}

/// The `sigma` in `{-1, 0, 1}` minimising `||A - sigma I||_F`
/// (`= ||A||^2 - 2 sigma tr A + n sigma^2`): `1` when `tr A > n/2`, `-1` when
/// `tr A < -n/2`, else `0`.
pub(crate) fn shift(a: MatRef<'_, f64>) -> f64 {
    let n = a.nrows().min(a.ncols());
    let trace: f64 = (0..n).map(|i| a[(i, i)]).sum();
    if trace > 0.5 * n as f64 {
        1.0
    } else if trace < -0.5 * n as f64 {
        -1.0
    } else {
        0.0
    }
}

fn exactly_symmetric(c: MatRef<'_, f64>) -> bool {
    let n = c.nrows();
    n == c.ncols() && (0..n).all(|j| (j + 1..n).all(|i| c[(i, j)] == c[(j, i)]))
}

/// `R = A C + C A^T + B` and its relative norm.
pub(crate) fn continuous_r(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    c: MatRef<'_, f64>,
    threads: usize,
) -> (Mat<f64>, f64) {
    let (ac, cat) = match Band::of(a) {
        Some(band) => (band.left(c), band.right_t(c)),
        None => (product(a, c, threads), product(c, a.transpose(), threads)),
    };
    let r = &ac + cat + b;
    let n = r.norm_l2();
    (r, relative(n, b.norm_l2()))
}

/// Half-bandwidth `max |i - j|` over the non-zero entries.
pub(crate) fn bandwidth(a: MatRef<'_, f64>) -> usize {
    // The bandwidth of `A^T` is that of `A`: scan in memory order.
    let a = if a.row_stride() == 1 {
        a
    } else {
        a.transpose()
    };
    let mut w = 0;
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            if a[(i, j)] != 0.0 {
                w = w.max(i.abs_diff(j));
            }
        }
    }
    w
}

/// `X Y`, in `O(n^2 w)` when `X` is banded with half-bandwidth `w <= n/16`, else dense on
/// up to `threads` threads (bit-identical).
pub(crate) fn mul_left(x: MatRef<'_, f64>, y: MatRef<'_, f64>, threads: usize) -> Mat<f64> {
    match Band::of(x) {
        Some(band) => band.left(y),
        None => product(x, y, threads),
    }
}

/// `A X A^T`, banded-aware, column by column (no strided passes); dense on up to `threads`
/// threads.
pub(crate) fn a_x_at(a: MatRef<'_, f64>, x: MatRef<'_, f64>, threads: usize) -> Mat<f64> {
    match Band::of(a) {
        Some(band) => band.right_t(band.left(x).as_ref()),
        None => {
            let ax = product(a, x, threads);
            product(ax.as_ref(), a.transpose(), threads)
        }
    }
}

/// Iterative refinement: `C_0 = solve(rhs)`, `C_{k+1} = C_k + solve(R_k)` while the
/// relative residual is above [`REFINE_TARGET`] and decreasing (at most two corrections).
pub(crate) fn refine(
    rhs: MatRef<'_, f64>,
    solve: impl Fn(MatRef<'_, f64>) -> Mat<f64>,
    residual: impl Fn(MatRef<'_, f64>) -> (Mat<f64>, f64),
) -> (Mat<f64>, Mat<f64>, f64) {
    let mut c = symmetrize_if(solve(rhs), rhs);
    let (mut r, mut res) = residual(c.as_ref());
    for _ in 0..2 {
        if res.is_nan() || res <= REFINE_TARGET {
            break;
        }
        let c2 = symmetrize_if(&c + solve(r.as_ref()), rhs);
        let (r2, res2) = residual(c2.as_ref());
        if res2.is_nan() || res2 >= res {
            break;
        }
        (c, r, res) = (c2, r2, res2);
    }
    (c, r, res)
}

/// Package a solution with its residuals.
pub(crate) fn solution(
    a: MatRef<'_, f64>,
    rhs: MatRef<'_, f64>,
    c: Mat<f64>,
    r: MatRef<'_, f64>,
    residual: f64,
    solver: Path,
    continuous: bool,
) -> Lyapunov {
    let (na, nc) = (a.norm_l2(), c.norm_l2());
    let scale = if continuous {
        rhs.norm_l2() + 2.0 * na * nc
    } else {
        rhs.norm_l2() + (1.0 + na * na) * nc
    };
    let backward_error = relative(r.norm_l2(), scale);
    Lyapunov {
        c,
        residual,
        backward_error,
        solver,
    }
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

/// Accept a solution whose residual or backward error is within its tolerance.
pub(crate) fn accept(sol: Lyapunov) -> Result<Lyapunov, TheoryError> {
    if sol.residual.is_finite()
        && (sol.residual <= RESIDUAL_TOLERANCE || sol.backward_error <= BACKWARD_TOLERANCE)
    {
        Ok(sol)
    } else {
        Err(TheoryError::Residual {
            solver: sol.solver,
            residual: sol.residual,
            tolerance: RESIDUAL_TOLERANCE,
        })
    }
}
