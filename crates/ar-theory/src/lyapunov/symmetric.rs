//! Symmetric fast path: `A = Q L Q^T`.

use super::threads::{self, product};
use super::Path;
use super::{
    accept, check_finite, check_shapes, continuous_r, discrete_r, is_symmetric, mul_left, refine,
    solution, Lyapunov,
};
use crate::TheoryError;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::evd::{self, ComputeEigenvectors};
use faer::{Col, Mat, MatRef, Par, Side};

/// `A = Q L Q^T` from the lower triangle of `A`: `Q` and the diagonal of `L`.
/// A tridiagonal `A` (the explicit diffusion maps) goes straight to faer's tridiagonal
/// divide and conquer: no Householder reduction and no back-transform, a third of the
/// dense cost at `n = 1000`.
fn eigen(a: MatRef<'_, f64>) -> Result<(Mat<f64>, Vec<f64>), TheoryError> {
    let n = a.nrows();
    let fail = |_| TheoryError::NoConvergence {
        what: "A (symmetric)",
    };
    if n > 1 && lower_tridiagonal(a) {
        let diag = Col::<f64>::from_fn(n, |i| a[(i, i)]);
        let sub = Col::<f64>::from_fn(n, |i| if i + 1 < n { a[(i + 1, i)] } else { 0.0 });
        let mut v = Col::<f64>::zeros(n);
        let mut q = Mat::<f64>::zeros(n, n);
        // The dense scratch covers the tridiagonal one (faer exposes no separate size); its
        // unused part is never touched.
        let req = evd::self_adjoint_evd_scratch::<f64>(
            n,
            ComputeEigenvectors::Yes,
            Par::Seq,
            Default::default(),
        );
        let mut buf = MemBuffer::new(req);
        evd::tridiagonal_self_adjoint_evd(
            diag.as_diagonal(),
            sub.as_diagonal(),
            v.as_diagonal_mut(),
            Some(q.as_mut()),
            Par::Seq,
            MemStack::new(&mut buf),
            Default::default(),
        )
        .map_err(fail)?;
        return Ok((q, v.iter().copied().collect()));
    }
    let evd = a.self_adjoint_eigen(Side::Lower).map_err(fail)?;
    let v = evd.S().column_vector();
    Ok((evd.U().to_owned(), (0..n).map(|i| v[i]).collect()))
}

/// Whether the strict lower triangle of `A` vanishes below the first subdiagonal.
fn lower_tridiagonal(a: MatRef<'_, f64>) -> bool {
    let n = a.nrows();
    (0..n).all(|j| (j + 2..n).all(|i| a[(i, j)] == 0.0))
}

/// `Q [ (Q^T S Q)_ij / den(i, j) ] Q^T`. With `sym` (a symmetric problem) `Q^T S Q` and the
/// result are symmetric: one triangle of each is computed by a triangular product (half the
/// flops of a full one) and mirrored. The products run on up to `threads` threads with the
/// bits of one ([`super::threads`]).
fn transformed(
    q: &Mat<f64>,
    s: MatRef<'_, f64>,
    den: impl Fn(usize, usize) -> f64,
    sym: bool,
    threads: usize,
) -> Mat<f64> {
    let n = q.nrows();
    let mut y;
    if sym {
        // Q^T (S Q), the first product banded-aware, the second the lower triangle only.
        let sq = mul_left(s, q.as_ref(), threads);
        y = Mat::<f64>::zeros(n, n);
        threads::lower_product(y.as_mut(), q.transpose(), sq.as_ref(), threads);
        for j in 0..n {
            for i in j..n {
                y[(i, j)] /= den(i, j);
            }
        }
        mirror_lower(&mut y);
    } else {
        // Q^T S Q = (S^T Q)^T Q
        let stq = mul_left(s.transpose(), q.as_ref(), threads);
        y = product(stq.transpose(), q.as_ref(), threads);
        for j in 0..n {
            for i in 0..n {
                y[(i, j)] /= den(i, j);
            }
        }
    }
    let qy = product(q.as_ref(), y.as_ref(), threads);
    if sym {
        let mut c = Mat::<f64>::zeros(n, n);
        threads::lower_product(c.as_mut(), qy.as_ref(), q.transpose(), threads);
        mirror_lower(&mut c);
        c
    } else {
        product(qy.as_ref(), q.transpose(), threads)
    }
}

fn mirror_lower(m: &mut Mat<f64>) {
    for j in 0..m.ncols() {
        for i in 0..j {
            m[(i, j)] = m[(j, i)];
        }
    }
}

/// The discrete denominators `1 - l_i l_j` without cancellation: with `m = 1 - l` and
/// `p = 1 + l`, `1 - l_i l_j = m_i + m_j - m_i m_j = p_i + p_j - p_i p_j`; the first when
/// both `l` are positive, the second when both are negative (each is then a sum of terms
/// no larger than the result), the plain product otherwise (the result is `>= 1`).
/// `1 - l_i l_j` itself would lose `eps / (1 - l^2)` relatively: 4e-10 at the slowest
/// mode of the explicit diffusion map at `n = 1000`.
struct Stein {
    l: Vec<f64>,
    m: Vec<f64>,
    p: Vec<f64>,
}

impl Stein {
    /// From the eigenvalues `l` of `A` (`m` and `p` are exact for `|l| >= 1/2`).
    fn new(l: Vec<f64>) -> Self {
        Self {
            m: l.iter().map(|&l| 1.0 - l).collect(),
            p: l.iter().map(|&l| 1.0 + l).collect(),
            l,
        }
    }

    fn den(&self, i: usize, j: usize) -> f64 {
        let (li, lj) = (self.l[i], self.l[j]);
        if li > 0.0 && lj > 0.0 {
            let (mi, mj) = (self.m[i], self.m[j]);
            mi + mj - mi * mj
        } else if li < 0.0 && lj < 0.0 {
            let (pi, pj) = (self.p[i], self.p[j]);
            pi + pj - pi * pj
        } else {
            1.0 - li * lj
        }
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
    discrete_symmetric_with(a, s, 1)
}

/// [`discrete_symmetric`] with its dense products on up to `threads` threads (`0` and `1`:
/// one); the result is bit-identical for any `threads` ([`super::threads`]).
///
/// # Errors
/// As [`discrete_symmetric`].
///
/// # Panics
/// As [`discrete_symmetric`].
#[track_caller]
pub fn discrete_symmetric_with(
    a: MatRef<'_, f64>,
    s: MatRef<'_, f64>,
    threads: usize,
) -> Result<Lyapunov, TheoryError> {
    check_shapes(a, s);
    check_finite(a, "A")?;
    check_finite(s, "S")?;
    let (q, l) = eigen(a)?;
    let stein = Stein::new(l);
    let radius = stein.l.iter().fold(0.0f64, |r, x| r.max(x.abs()));
    if radius >= 1.0 {
        return Err(TheoryError::Unstable { radius });
    }
    let sym = is_symmetric(s, 1e-15);
    let solve = |r: MatRef<'_, f64>| transformed(&q, r, |i, j| stein.den(i, j), sym, threads);
    let (c, r, residual) = refine(s, solve, |c| discrete_r(a, s, c, threads));
    accept(solution(
        a,
        s,
        c,
        r.as_ref(),
        residual,
        Path::SymmetricEigen,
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
    continuous_symmetric_with(a, b, 1)
}

/// [`continuous_symmetric`] with its dense products on up to `threads` threads (`0` and
/// `1`: one); the result is bit-identical for any `threads`.
///
/// # Errors
/// As [`continuous_symmetric`].
///
/// # Panics
/// As [`continuous_symmetric`].
#[track_caller]
pub fn continuous_symmetric_with(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    threads: usize,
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
    let solve = |r: MatRef<'_, f64>| transformed(&q, r, |i, j| -(l[i] + l[j]), sym, threads);
    let (c, r, residual) = refine(b, solve, |c| continuous_r(a, b, c, threads));
    accept(solution(
        a,
        b,
        c,
        r.as_ref(),
        residual,
        Path::SymmetricEigen,
        true,
    ))
}

#[cfg(test)]
mod tests {
    use super::super::band::Band;
    use super::super::{a_x_at, discrete_kronecker, discrete_residual, mul_left};
    use super::*;

    /// A fixed stream in `[-1, 1)` (SplitMix64).
    fn stream(seed: u64) -> impl FnMut() -> f64 {
        let mut x = seed;
        move || {
            x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = x;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^= z >> 31;
            (z >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        }
    }

    /// A random symmetric tridiagonal matrix with `||A||_F = radius`.
    fn tridiagonal(n: usize, radius: f64, seed: u64) -> Mat<f64> {
        let mut r = stream(seed);
        let d: Vec<f64> = (0..n).map(|_| r()).collect();
        let e: Vec<f64> = (0..n).map(|_| r()).collect();
        let a = Mat::from_fn(n, n, |i, j| match i.abs_diff(j) {
            0 => d[i],
            1 => e[i.min(j)],
            _ => 0.0,
        });
        let f = radius / a.norm_l2();
        Mat::from_fn(n, n, |i, j| f * a[(i, j)])
    }

    fn spd(n: usize, seed: u64) -> Mat<f64> {
        let mut r = stream(seed);
        let g = Mat::from_fn(n, n, |_, _| r());
        &g * g.transpose() + Mat::<f64>::identity(n, n)
    }

    fn rel(x: &Mat<f64>, y: &Mat<f64>) -> f64 {
        (x - y).norm_l2() / y.norm_l2()
    }

    #[test]
    fn tridiagonal_path_matches_the_oracles() {
        for (k, &n) in [1usize, 2, 3, 8, 21, 40].iter().enumerate() {
            let a = tridiagonal(n, 0.97, k as u64);
            let s = spd(n, 100 + k as u64);
            let sol = discrete_symmetric(a.as_ref(), s.as_ref()).unwrap();
            let oracle = discrete_kronecker(a.as_ref(), s.as_ref()).unwrap();
            assert!(rel(&sol.c, &oracle.c) < 1e-12, "n = {n}");
            let shifted = Mat::from_fn(n, n, |i, j| a[(i, j)] - f64::from(u8::from(i == j)));
            let sol = continuous_symmetric(shifted.as_ref(), s.as_ref()).unwrap();
            let oracle = super::super::continuous_kronecker(shifted.as_ref(), s.as_ref()).unwrap();
            assert!(rel(&sol.c, &oracle.c) < 1e-12, "continuous n = {n}");
        }
        // Above faer's divide-and-conquer threshold (128), against the dense route.
        let n = 300;
        let a = tridiagonal(n, 3.0, 7);
        let s = spd(n, 8);
        let sol = discrete_symmetric(a.as_ref(), s.as_ref()).unwrap();
        let general = super::super::discrete_general(a.as_ref(), s.as_ref()).unwrap();
        assert!(rel(&sol.c, &general.c) < 1e-10);
        assert!(sol.residual < 1e-13, "{}", sol.residual);
    }

    /// The explicit diffusion map at `n = 200`: spectral radius `1 - 6e-6`; the solution is
    /// `Q diag(1 / (1 - l_k^2)) Q^T` with the sine eigenvectors, known in closed form.
    #[test]
    fn diffusion_map_matches_the_closed_form() {
        let (n, lam) = (200, 0.025);
        let a = Mat::from_fn(n, n, |i, j| match i.abs_diff(j) {
            0 => 1.0 - 2.0 * lam,
            1 => lam,
            _ => 0.0,
        });
        let s = Mat::<f64>::identity(n, n);
        let sol = discrete_symmetric(a.as_ref(), s.as_ref()).unwrap();
        // The stored diagonal is 1 - 2 lam + delta (delta exact by Knuth's two-sum): the
        // eigenvalues move by delta.
        let (x, y) = (1.0, -2.0 * lam);
        let sum = x + y;
        let yy = sum - x;
        let delta = -((x - (sum - yy)) + (y - yy));
        assert_eq!(sum, a[(0, 0)]);
        let h = std::f64::consts::PI / (n + 1) as f64;
        let w = (2.0 / (n + 1) as f64).sqrt();
        let q = Mat::from_fn(n, n, |i, k| w * (((i + 1) * (k + 1)) as f64 * h).sin());
        let d: Vec<f64> = (0..n)
            .map(|k| {
                let sn = ((k + 1) as f64 * h / 2.0).sin();
                let m = 4.0 * lam * sn * sn - delta;
                1.0 / (m * (2.0 - m))
            })
            .collect();
        let exact = Mat::from_fn(n, n, |i, j| {
            (0..n).map(|k| q[(i, k)] * q[(j, k)] * d[k]).sum()
        });
        eprintln!(
            "closed form n = {n}: forward error {:e}, residual {:e}",
            rel(&sol.c, &exact),
            sol.residual
        );
        assert!(rel(&sol.c, &exact) < 1e-13, "{}", rel(&sol.c, &exact));
        assert!(sol.residual < 1e-11);
    }

    #[test]
    fn banded_products_match_dense_ones() {
        let n = 64;
        let a = tridiagonal(n, 2.0, 3);
        let mut r = stream(4);
        let x = Mat::from_fn(n, n, |_, _| r());
        let strided = x.transpose();
        let band = Band::of(a.as_ref()).unwrap();
        for y in [x.as_ref(), strided] {
            assert!(rel(&mul_left(a.as_ref(), y, 1), &(&a * y)) < 1e-15);
            assert!(rel(&band.right_t(y), &(y * a.transpose())) < 1e-15);
            assert!(
                rel(
                    &band.shifted(1.0).left(y),
                    &((Mat::<f64>::identity(n, n) - &a) * y)
                ) < 1e-15
            );
            assert!(rel(&a_x_at(a.as_ref(), y, 1), &(&a * y * a.transpose())) < 1e-15);
            assert!(rel(&mul_left(a.transpose(), y, 1), &(a.transpose() * y)) < 1e-15);
        }
    }

    /// The shifted residual form agrees with the direct one where rounding does not dominate.
    #[test]
    fn shifted_residual_is_the_residual() {
        let n = 30;
        let a = Mat::from_fn(n, n, |i, j| {
            f64::from(u8::from(i == j)) + 0.3 * tridiagonal(n, 1.0, 5)[(i, j)]
        });
        let s = spd(n, 6);
        let mut r = stream(9);
        let c = Mat::from_fn(n, n, |_, _| r());
        let direct = (&s - &c + &a * &c * a.transpose()).norm_l2() / s.norm_l2();
        let ours = discrete_residual(a.as_ref(), s.as_ref(), c.as_ref());
        assert!((ours - direct).abs() <= 1e-14 * direct, "{ours} {direct}");
        let c = &c + c.transpose();
        let direct = (&s - &c + &a * &c * a.transpose()).norm_l2() / s.norm_l2();
        let ours = discrete_residual(a.as_ref(), s.as_ref(), c.as_ref());
        assert!((ours - direct).abs() <= 1e-14 * direct, "{ours} {direct}");
    }
}
