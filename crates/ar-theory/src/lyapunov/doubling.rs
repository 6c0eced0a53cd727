//! Doubling (Smith) iteration and the Cayley transform for the continuous case.

use super::Path;
use super::{
    accept, check_finite, check_shapes, continuous_r, discrete_r, solution, symmetrize_if, Lyapunov,
};
use crate::TheoryError;
use faer::linalg::solvers::Solve;
use faer::{Mat, MatRef};

/// Discrete Lyapunov equation `C = A C A^T + S` by doubling:
/// `C_0 = S`, `A_0 = A`, `C_{k+1} = C_k + A_k C_k A_k^T`, `A_{k+1} = A_k^2`, so that
/// `C_k = sum_{t < 2^k} A^t S (A^t)^T`. Stops when the increment is below `eps ||C||`; needs
/// about `log2(37 / (1 - rho(A)))` iterations of three products each.
///
/// # Errors
/// [`TheoryError::Unstable`] if the iterates grow without bound (spectral radius `>= 1`);
/// [`TheoryError::NonFinite`]; [`TheoryError::Residual`].
///
/// # Panics
/// If `A` and `S` are not square of the same size.
#[track_caller]
pub fn discrete_doubling(a: MatRef<'_, f64>, s: MatRef<'_, f64>) -> Result<Lyapunov, TheoryError> {
    check_shapes(a, s);
    check_finite(a, "A")?;
    check_finite(s, "S")?;
    doubling_from(a, s, None)
}

pub(crate) fn doubling_from(
    a: MatRef<'_, f64>,
    s: MatRef<'_, f64>,
    radius: Option<f64>,
) -> Result<Lyapunov, TheoryError> {
    let c = iterate(a, s, radius)?;
    let c = symmetrize_if(c, s);
    let (r, residual) = discrete_r(a, s, c.as_ref(), 1);
    accept(solution(
        a,
        s,
        c,
        r.as_ref(),
        residual,
        Path::Doubling,
        false,
    ))
}

fn iterate(
    a: MatRef<'_, f64>,
    s: MatRef<'_, f64>,
    radius: Option<f64>,
) -> Result<Mat<f64>, TheoryError> {
    let mut c = s.to_owned();
    let mut ak = a.to_owned();
    for _ in 0..80 {
        let inc = &ak * &c * ak.transpose();
        let (ni, nc) = (inc.norm_l2(), c.norm_l2());
        c += &inc;
        if !c.norm_l2().is_finite() || ni > 1e150 {
            return Err(TheoryError::Unstable {
                radius: radius.unwrap_or(f64::INFINITY),
            });
        }
        let na = ak.norm_l2();
        if ni <= 1e-17 * nc || na < 1e-150 {
            return Ok(c);
        }
        ak = &ak * &ak;
    }
    // 80 doublings cover 2^80 steps: only a spectral radius of one gets here.
    Err(TheoryError::Unstable {
        radius: radius.unwrap_or(1.0),
    })
}

/// Continuous Lyapunov equation `A C + C A^T + B = 0` by the Cayley transform
/// `A_d = (pI + A)(pI - A)^{-1}`, `S_d = 2p (pI - A)^{-1} B (pI - A)^{-T}` (then
/// `C = A_d C A_d^T + S_d` has the same solution) and [`discrete_doubling`]. The shift is
/// `p = ||A||_F / sqrt(n)`.
///
/// # Errors
/// [`TheoryError::UnstableContinuous`] if the transformed map is unstable;
/// [`TheoryError::NonFinite`]; [`TheoryError::Residual`].
///
/// # Panics
/// If `A` and `B` are not square of the same size.
#[track_caller]
pub fn continuous_cayley_doubling(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
) -> Result<Lyapunov, TheoryError> {
    check_shapes(a, b);
    check_finite(a, "A")?;
    check_finite(b, "B")?;
    cayley_doubling_from(a, b, None)
}

pub(crate) fn cayley_doubling_from(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    p: Option<f64>,
) -> Result<Lyapunov, TheoryError> {
    let n = a.nrows();
    let p = p
        .filter(|p| p.is_finite() && *p > 0.0)
        .unwrap_or_else(|| a.norm_l2() / (n.max(1) as f64).sqrt());
    let p = if p > 0.0 { p } else { 1.0 };
    let minus = Mat::from_fn(n, n, |i, j| if i == j { p } else { 0.0 } - a[(i, j)]);
    let plus = Mat::from_fn(n, n, |i, j| if i == j { p } else { 0.0 } + a[(i, j)]);
    let lu = minus.partial_piv_lu();
    // A_d = (pI + A)(pI - A)^{-1} = ((pI - A)^{-T} (pI + A)^T)^T
    let ad = lu.solve_transpose(plus.transpose()).transpose().to_owned();
    let w = lu.solve(b);
    let sd = lu.solve(w.transpose()).transpose() * (2.0 * p);
    check_finite(ad.as_ref(), "Cayley transform of A")
        .map_err(|_| TheoryError::Singular { what: "pI - A" })?;
    let c = iterate(ad.as_ref(), sd.as_ref(), None)
        .map_err(|_| TheoryError::UnstableContinuous { abscissa: f64::NAN })?;
    let c = symmetrize_if(c, b);
    let (r, residual) = continuous_r(a, b, c.as_ref(), 1);
    accept(solution(
        a,
        b,
        c,
        r.as_ref(),
        residual,
        Path::CayleyDoubling,
        true,
    ))
}
