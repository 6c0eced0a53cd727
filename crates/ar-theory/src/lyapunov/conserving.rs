//! Closed systems: `C = A C A^T + S` conditional on a conserved total `w^T X`.
//!
//! A closed step conserves `w^T X` exactly (`w^T A = w^T`) and its noise does not move it
//! (`S w = 0`). Then `A` has the eigenvalue 1 (left eigenvector `w`) and the unconditional
//! equation has no unique solution; the stationary law *given the total* has `C w = 0`.
//! The complement `w^perp` is invariant under `A` (`w^T A y = w^T y = 0` for `y` in it), so
//! with an orthonormal basis `Q` of `w^perp` (the last `n - 1` columns of the Householder
//! reflector that maps `e_0` to `w / |w|`, up to sign) `A Q = Q (Q^T A Q)` and
//! `C = Q Ct Q^T`, where `Ct = At Ct At^T + Q^T S Q`, `At = Q^T A Q`: an ordinary
//! `(n - 1)`-dimensional equation whose map no longer has the mass mode (spectral radius
//! below one when the mass mode is the only conserved one). Nothing is regularised: the
//! mass mode is removed exactly, and the residual is reported on the full space.

use super::{accept, check_shapes, discrete_r, discrete_with, solution, Lyapunov, Path};
use crate::TheoryError;
use faer::{Mat, MatRef};

/// Solve `C = A C A^T + S` with `C w = 0`, for `w^T A = w^T` and `S w = 0` (see the module
/// page). The solver name is that of the path used on the complement, with
/// `"-conserving"` appended.
///
/// # Errors
/// [`TheoryError::NotConserved`] if `|w^T A - w^T|` exceeds `1e-12 |w| ||A||` entry-wise;
/// [`TheoryError::NoiseNotConserving`] if `|S w| > 1e-12 |w| ||S||`; the errors of
/// [`super::discrete`] on the complement (an unstable complement: a second conserved mode).
///
/// # Panics
/// If `A` and `S` are not square of one size, `w` has another length or is zero.
#[track_caller]
pub fn discrete_conserving(
    a: MatRef<'_, f64>,
    s: MatRef<'_, f64>,
    w: &[f64],
) -> Result<Lyapunov, TheoryError> {
    discrete_conserving_with(a, s, w, 1)
}

/// [`discrete_conserving`] with the solve on the complement on up to `threads` threads
/// ([`discrete_with`]); bit-identical for any `threads`.
///
/// # Errors
/// As [`discrete_conserving`].
///
/// # Panics
/// As [`discrete_conserving`].
#[track_caller]
pub fn discrete_conserving_with(
    a: MatRef<'_, f64>,
    s: MatRef<'_, f64>,
    w: &[f64],
    threads: usize,
) -> Result<Lyapunov, TheoryError> {
    check_shapes(a, s);
    let n = a.nrows();
    assert_eq!(
        w.len(),
        n,
        "conserved direction of length {} for n = {n}",
        w.len()
    );
    let wn = w.iter().map(|x| x * x).sum::<f64>().sqrt();
    assert!(wn > 0.0, "the conserved direction is zero");
    let defect = (0..n)
        .map(|j| ((0..n).map(|i| w[i] * a[(i, j)]).sum::<f64>() - w[j]).abs())
        .fold(0.0f64, f64::max);
    if defect > 1e-12 * wn * a.norm_l2().max(1.0) {
        return Err(TheoryError::NotConserved { defect, drift: 0.0 });
    }
    let sw = (0..n)
        .map(|i| (0..n).map(|j| s[(i, j)] * w[j]).sum::<f64>().powi(2))
        .sum::<f64>()
        .sqrt()
        / wn;
    if sw > 1e-12 * s.norm_l2().max(f64::MIN_POSITIVE) {
        return Err(TheoryError::NoiseNotConserving { defect: sw });
    }
    if n == 1 {
        // Only the total: nothing fluctuates.
        let c = Mat::zeros(1, 1);
        let (r, res) = discrete_r(a, s, c.as_ref(), 1);
        return accept(solution(a, s, c, r.as_ref(), res, Path::Conserving, false));
    }
    let q = complement_basis(w);
    let at = q.transpose() * a * &q;
    let st = q.transpose() * s * &q;
    // Symmetrise the transformed noise exactly (it is symmetric up to the products'
    // round-off), so that the symmetric path sees a symmetric problem.
    let st = Mat::from_fn(n - 1, n - 1, |i, j| 0.5 * (st[(i, j)] + st[(j, i)]));
    let inner = discrete_with(at.as_ref(), st.as_ref(), threads)?;
    let c = &q * &inner.c * q.transpose();
    let c = Mat::from_fn(n, n, |i, j| 0.5 * (c[(i, j)] + c[(j, i)]));
    let (r, res) = discrete_r(a, s, c.as_ref(), 1);
    accept(solution(
        a,
        s,
        c,
        r.as_ref(),
        res,
        conserving_name(inner.solver),
        false,
    ))
}

/// An orthonormal basis of `w^perp` (`n x (n - 1)`): columns `1..n` of the Householder
/// reflector `H = I - 2 u u^T / u^T u`, `u = v + sign(v_0) e_0`, `v = w / |w|`, which maps
/// `e_0` to `-sign(v_0) v`; `H` is orthogonal, so its other columns are orthonormal and
/// orthogonal to `v`.
fn complement_basis(w: &[f64]) -> Mat<f64> {
    let n = w.len();
    let wn = w.iter().map(|x| x * x).sum::<f64>().sqrt();
    let mut u: Vec<f64> = w.iter().map(|x| x / wn).collect();
    let sign = if u[0] >= 0.0 { 1.0 } else { -1.0 };
    u[0] += sign;
    let uu: f64 = u.iter().map(|x| x * x).sum();
    Mat::from_fn(n, n - 1, |i, j| {
        let j = j + 1;
        f64::from(u8::from(i == j)) - 2.0 * u[i] * u[j] / uu
    })
}

fn conserving_name(inner: Path) -> Path {
    match inner {
        Path::SymmetricEigen => Path::SymmetricEigenConserving,
        Path::RealEigen => Path::RealEigenConserving,
        Path::Doubling => Path::DoublingConserving,
        _ => Path::Conserving,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Lattice walkers on a ring: `A = I + lambda L_per`, multinomial noise. The solve
    /// gives the multinomial covariance `(N/M)/dx^2 (I - 1 1^T / M)` in density units.
    #[test]
    fn ring_random_walk_is_multinomial() {
        let (n, lambda, m) = (7, 0.3, 50.0);
        let lap = |i: usize, j: usize| -> f64 {
            let d = (i + n - j) % n;
            match d {
                0 => -2.0,
                1 => 1.0,
                _ if d == n - 1 => 1.0,
                _ => 0.0,
            }
        };
        let a = Mat::from_fn(n, n, |i, j| {
            f64::from(u8::from(i == j)) + lambda * lap(i, j)
        });
        // Hop noise per cell: m lambda (1 - lambda) right and left, covariance -m lambda^2.
        let mut s = Mat::<f64>::zeros(n, n);
        for i in 0..n {
            let r = |k: usize| -> Vec<f64> {
                let mut g = vec![0.0; n];
                g[i] -= 1.0;
                g[k] += 1.0;
                g
            };
            let (gr, gl) = (r((i + 1) % n), r((i + n - 1) % n));
            let (v, c) = (m * lambda * (1.0 - lambda), -m * lambda * lambda);
            for p in 0..n {
                for q in 0..n {
                    s[(p, q)] +=
                        v * (gr[p] * gr[q] + gl[p] * gl[q]) + c * (gr[p] * gl[q] + gl[p] * gr[q]);
                }
            }
        }
        let sol = discrete_conserving(a.as_ref(), s.as_ref(), &vec![1.0; n]).unwrap();
        assert!(sol.residual < 1e-12, "{}", sol.residual);
        assert_eq!(sol.solver, "symmetric-eigen-conserving");
        for i in 0..n {
            for j in 0..n {
                let want = m * (f64::from(u8::from(i == j)) - 1.0 / n as f64);
                assert!((sol.c[(i, j)] - want).abs() < 1e-10 * m, "{i} {j}");
            }
        }
        // Without the mass mode removed the plain solve refuses (spectral radius 1).
        assert!(super::super::discrete(a.as_ref(), s.as_ref()).is_err());
    }

    #[test]
    fn refuses_what_is_not_conserved() {
        let a = Mat::from_fn(2, 2, |i, j| if i == j { 0.5 } else { 0.0 });
        let s = Mat::<f64>::zeros(2, 2);
        assert!(matches!(
            discrete_conserving(a.as_ref(), s.as_ref(), &[1.0, 1.0]),
            Err(TheoryError::NotConserved { .. })
        ));
        let a = Mat::<f64>::identity(2, 2);
        let s = Mat::from_fn(2, 2, |i, j| if i == j { 1.0 } else { 0.0 });
        assert!(matches!(
            discrete_conserving(a.as_ref(), s.as_ref(), &[1.0, 1.0]),
            Err(TheoryError::NoiseNotConserving { .. })
        ));
    }
}
