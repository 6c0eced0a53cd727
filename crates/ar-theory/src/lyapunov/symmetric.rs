//! Symmetric fast path: `A = Q L Q^T`.

use super::{accept, check_finite, check_shapes, continuous_residual, discrete_residual, symmetrize_if, Lyapunov};
use crate::TheoryError;
use faer::{Mat, MatRef, Side};

fn eigen(a: MatRef<'_, f64>) -> Result<(Mat<f64>, Vec<f64>), TheoryError> {
    let evd = a.self_adjoint_eigen(Side::Lower).map_err(|_| TheoryError::NoConvergence { what: "A (symmetric)" })?;
    let s = evd.S().column_vector();
    let l = (0..a.nrows()).map(|i| s[i]).collect();
    Ok((evd.U().to_owned(), l))
}

/// `Q^T S Q`, divided entry-wise by `den(l_i, l_j)`, transformed back: `Q [.] Q^T`.
fn transformed(q: &Mat<f64>, l: &[f64], s: MatRef<'_, f64>, den: impl Fn(f64, f64) -> f64) -> Mat<f64> {
    let mut y = q.transpose() * s * q;
    let n = l.len();
    for j in 0..n {
        for i in 0..n {
            y[(i, j)] /= den(l[i], l[j]);
        }
    }
    q * &y * q.transpose()
}

/// Discrete Lyapunov equation `C = A C A^T + S` for symmetric `A` (only its lower triangle
/// is read by the eigendecomposition; the residual uses all of `A`):
/// `A = Q L Q^T`, `C = Q [ (Q^T S Q)_ij / (1 - l_i l_j) ] Q^T`.
///
/// # Errors
/// [`TheoryError::Unstable`] if `max |l_i| >= 1`; [`TheoryError::NonFinite`];
/// [`TheoryError::NoConvergence`]; [`TheoryError::Residual`] (e.g. for a non-symmetric `A`).
///
/// # Panics
/// If `A` and `S` are not square of the same size.
#[track_caller]
pub fn discrete_symmetric(a: MatRef<'_, f64>, s: MatRef<'_, f64>) -> Result<Lyapunov, TheoryError> {
    check_shapes(a, s);
    check_finite(a, "A")?;
    check_finite(s, "S")?;
    let (q, l) = eigen(a)?;
    let radius = l.iter().fold(0.0f64, |r, x| r.max(x.abs()));
    if radius >= 1.0 {
        return Err(TheoryError::Unstable { radius });
    }
    let c = symmetrize_if(transformed(&q, &l, s, |x, y| 1.0 - x * y), s);
    let residual = discrete_residual(a, s, c.as_ref());
    accept(Lyapunov { c, residual, solver: "symmetric-eigen" })
}

/// Continuous Lyapunov equation `A C + C A^T + B = 0` for symmetric `A`:
/// `C = Q [ -(Q^T B Q)_ij / (l_i + l_j) ] Q^T`.
///
/// # Errors
/// [`TheoryError::UnstableContinuous`] if `max l_i >= 0`; [`TheoryError::NonFinite`];
/// [`TheoryError::NoConvergence`]; [`TheoryError::Residual`].
///
/// # Panics
/// If `A` and `B` are not square of the same size.
#[track_caller]
pub fn continuous_symmetric(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> Result<Lyapunov, TheoryError> {
    check_shapes(a, b);
    check_finite(a, "A")?;
    check_finite(b, "B")?;
    let (q, l) = eigen(a)?;
    let abscissa = l.iter().fold(f64::NEG_INFINITY, |r, &x| r.max(x));
    if abscissa >= 0.0 {
        return Err(TheoryError::UnstableContinuous { abscissa });
    }
    let c = symmetrize_if(transformed(&q, &l, b, |x, y| -(x + y)), b);
    let residual = continuous_residual(a, b, c.as_ref());
    accept(Lyapunov { c, residual, solver: "symmetric-eigen" })
}
