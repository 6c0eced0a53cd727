//! Symmetric fast path: `A = Q L Q^T`.

use super::{
    accept, check_finite, check_shapes, continuous_r, discrete_r, is_symmetric, mul_left, refine,
    solution, Lyapunov,
};
use crate::TheoryError;
use faer::{Mat, MatRef, Side};

fn eigen(a: MatRef<'_, f64>) -> Result<(Mat<f64>, Vec<f64>), TheoryError> {
    let evd = a
        .self_adjoint_eigen(Side::Lower)
        .map_err(|_| TheoryError::NoConvergence {
            what: "A (symmetric)",
        })?;
    let s = evd.S().column_vector();
    let l = (0..a.nrows()).map(|i| s[i]).collect();
    Ok((evd.U().to_owned(), l))
}

/// `Q^T S Q`, divided entry-wise by `den(l_i, l_j)`, transformed back: `Q [.] Q^T`.
/// With `sym` (a symmetric problem) `Y` is symmetrised before the division, so that the
/// back-transform can compute one triangle.
fn transformed(
    q: &Mat<f64>,
    l: &[f64],
    s: MatRef<'_, f64>,
    den: impl Fn(f64, f64) -> f64,
    sym: bool,
) -> Mat<f64> {
    // Q^T S Q = (S^T Q)^T Q, the first product banded-aware.
    let stq = mul_left(s.transpose(), q.as_ref());
    let mut y = stq.transpose() * q;
    let n = l.len();
    if sym {
        for j in 0..n {
            for i in j + 1..n {
                let v = 0.5 * (y[(i, j)] + y[(j, i)]);
                y[(i, j)] = v;
                y[(j, i)] = v;
            }
        }
    }
    for j in 0..n {
        for i in 0..n {
            y[(i, j)] /= den(l[i], l[j]);
        }
    }
    let qy = q * &y;
    if sym {
        // Q Y Q^T is symmetric: compute the lower triangle only, mirror it.
        let n = l.len();
        let mut c = Mat::<f64>::zeros(n, n);
        faer::linalg::matmul::triangular::matmul(
            c.as_mut(),
            faer::linalg::matmul::triangular::BlockStructure::TriangularLower,
            faer::Accum::Replace,
            qy.as_ref(),
            faer::linalg::matmul::triangular::BlockStructure::Rectangular,
            q.transpose(),
            faer::linalg::matmul::triangular::BlockStructure::Rectangular,
            1.0,
            faer::Par::Seq,
        );
        for j in 0..n {
            for i in 0..j {
                c[(i, j)] = c[(j, i)];
            }
        }
        c
    } else {
        qy * q.transpose()
    }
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
    let sym = is_symmetric(s, 1e-15);
    let solve = |r: MatRef<'_, f64>| transformed(&q, &l, r, |x, y| 1.0 - x * y, sym);
    let (c, r, residual) = refine(s, solve, |c| discrete_r(a, s, c));
    accept(solution(
        a,
        s,
        c,
        r.as_ref(),
        residual,
        "symmetric-eigen",
        false,
    ))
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
pub fn continuous_symmetric(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
) -> Result<Lyapunov, TheoryError> {
    check_shapes(a, b);
    check_finite(a, "A")?;
    check_finite(b, "B")?;
    let (q, l) = eigen(a)?;
    let abscissa = l.iter().fold(f64::NEG_INFINITY, |r, &x| r.max(x));
    if abscissa >= 0.0 {
        return Err(TheoryError::UnstableContinuous { abscissa });
    }
    let sym = is_symmetric(b, 1e-15);
    let solve = |r: MatRef<'_, f64>| transformed(&q, &l, r, |x, y| -(x + y), sym);
    let (c, r, residual) = refine(b, solve, |c| continuous_r(a, b, c));
    accept(solution(
        a,
        b,
        c,
        r.as_ref(),
        residual,
        "symmetric-eigen",
        true,
    ))
}
