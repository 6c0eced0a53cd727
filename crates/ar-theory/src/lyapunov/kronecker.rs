//! Dense Kronecker-product solves, `O(n^6)`: test oracles for small `n` only.

use super::Path;
use super::{check_finite, check_shapes, continuous_r, discrete_r, solution, Lyapunov};
use crate::TheoryError;
use faer::linalg::solvers::Solve;
use faer::{Mat, MatRef};

fn solve_vec(k: Mat<f64>, rhs: MatRef<'_, f64>, sign: f64) -> Result<Mat<f64>, TheoryError> {
    let n = rhs.nrows();
    let b = Mat::from_fn(n * n, 1, |r, _| sign * rhs[(r % n, r / n)]);
    let x = k.partial_piv_lu().solve(&b);
    check_finite(x.as_ref(), "Kronecker solve").map_err(|_| TheoryError::Singular {
        what: "Kronecker matrix",
    })?;
    Ok(Mat::from_fn(n, n, |i, j| x[(i + n * j, 0)]))
}

/// Discrete Lyapunov equation by the dense solve `(I - A (x) A) vec C = vec S` (column-major
/// `vec`, since `vec(A C A^T) = (A (x) A) vec C`). Meant for `n <= 40` (a `1600 x 1600`
/// LU).
///
/// # Errors
/// [`TheoryError::Singular`] if `1 - l_i l_j = 0` for some eigenvalues; [`TheoryError::NonFinite`].
///
/// # Panics
/// If `A` and `S` are not square of the same size.
#[track_caller]
pub fn discrete_kronecker(a: MatRef<'_, f64>, s: MatRef<'_, f64>) -> Result<Lyapunov, TheoryError> {
    check_shapes(a, s);
    check_finite(a, "A")?;
    check_finite(s, "S")?;
    let n = a.nrows();
    let k = Mat::from_fn(n * n, n * n, |r, c| {
        let (i, k) = (r % n, r / n);
        let (j, l) = (c % n, c / n);
        // (A (x) A)[(i + n k), (j + n l)] = A_kl A_ij
        f64::from(u8::from(r == c)) - a[(k, l)] * a[(i, j)]
    });
    let c = solve_vec(k, s, 1.0)?;
    let (r, residual) = discrete_r(a, s, c.as_ref(), 1);
    Ok(solution(
        a,
        s,
        c,
        r.as_ref(),
        residual,
        Path::Kronecker,
        false,
    ))
}

/// Continuous Lyapunov equation by the dense solve `(I (x) A + A (x) I) vec C = -vec B`.
/// Meant for `n <= 40`.
///
/// # Errors
/// [`TheoryError::Singular`] if `l_i + l_j = 0` for some eigenvalues; [`TheoryError::NonFinite`].
///
/// # Panics
/// If `A` and `B` are not square of the same size.
#[track_caller]
pub fn continuous_kronecker(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
) -> Result<Lyapunov, TheoryError> {
    check_shapes(a, b);
    check_finite(a, "A")?;
    check_finite(b, "B")?;
    let n = a.nrows();
    let k = Mat::from_fn(n * n, n * n, |r, c| {
        let (i, k) = (r % n, r / n);
        let (j, l) = (c % n, c / n);
        let mut v = 0.0;
        if k == l {
            v += a[(i, j)];
        }
        if i == j {
            v += a[(k, l)];
        }
        v
    });
    let c = solve_vec(k, b, -1.0)?;
    let (r, residual) = continuous_r(a, b, c.as_ref(), 1);
    Ok(solution(
        a,
        b,
        c,
        r.as_ref(),
        residual,
        Path::Kronecker,
        true,
    ))
}
